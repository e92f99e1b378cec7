r"""The target: walls of the scala tympani and the fibre's target curve (SPEC §4).

Frame: the anatomy's origin is the inner (modiolar) wall's point at the end of the
straight part of the basal turn, with the wall's tangent along +x there; the cochlea
turns **left** (counter-clockwise), so the inner wall's curvature is positive and the
outer (lateral) wall lies to the right of it. A carrier's stylet tip sits on the normal
through the origin, at the design's offset ``a`` lateral of the inner wall.

Lengths in mm, curvature in 1/mm. ``scale`` is the model scale of the anatomy relative
to the patient (1.0 is 1:1; 9.5 the paper's demonstrator).

Sources
-------
* Zentner, Griebel, Hügl, Mechanism and Machine Theory 142 (2019) 103590, Eq. 3: the
  curvature polynomial of the inner wall of the basal turn (read at 1:1 with ``s`` in mm,
  SPEC §4).
* Escudé et al., *The size of the cochlea and predictions of insertion depth angles for
  cochlear implant electrodes*, Audiol. Neurotol. 11 Suppl. 1 (2006) 27-33: lateral-wall
  length :math:`L(\theta) = 2.62\,A\,\ln(1 + \theta/235°)`, with the basal-turn diameter
  ``A`` from CT (42 patients: mean 9.23 mm, SD 0.53 mm, range 7.9-10.8 mm).
* Scala-tympani width: *Morphometric analysis and linear measurements of the scala
  tympani and implications in cochlear implant electrodes*, Otol. Neurotol. (2023),
  PMID 36893208: cross-sectional area 2.29 mm² at 0° and 1.38 mm² at 180°, perimodiolar /
  lateral heights 1.20/1.28 mm and 0.85/0.88 mm. fluidrod takes the in-plane width as
  area over mean height (a rectangle of equal area): 1.85 mm at 0° and 1.60 mm at 180°,
  linear in the turn angle between and held beyond. This derivation is ours.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares
from scipy.signal import savgol_filter

from .curves import PlanarCurve, WallDistance, integrate_tangent, point_to_polyline_distance
from .errors import AnatomyError, InputError
from .geometry import TabulatedCurvature
from .tables import read_columns

__all__ = [
    "PAPER_EQ3_COEFFICIENTS",
    "Anatomy",
    "WallFit",
    "anatomy_from_points",
    "builtin_anatomies",
    "escude_anatomy",
    "fit_wall",
    "get_anatomy",
    "polynomial_wall",
    "read_wall_points",
    "scala_tympani_width",
]

FloatArray = NDArray[np.float64]

#: Paper Eq. 3, coefficients of kappaC(s) in mm^-(k+1), s in mm, at 1:1 (SPEC §4 reading).
PAPER_EQ3_COEFFICIENTS = (1.16e-1, 1.09e-2, 6.27e-4, 2.04e-5)
#: Length of inner wall over which Eq. 3 is taken as valid (mm, 1:1): 126 mm / 9.5.
PAPER_EQ3_VALID_LENGTH = 126.0 / 9.5
#: Extent of the built-in inner wall (mm, 1:1); beyond the validity, for clearance checks.
PAPER_WALL_LENGTH = 14.5

#: Escudé et al. (2006): A-value range of the 42 patients (mm) and its mean and SD.
ESCUDE_A_RANGE = (7.9, 10.8)
ESCUDE_A_MEAN_SD = (9.23, 0.53)

_ST_WIDTH_ANGLES = np.radians([0.0, 180.0])
_ST_WIDTH_VALUES = np.array([2.29 / 1.24, 1.38 / 0.865])


def scala_tympani_width(turn_angle: ArrayLike) -> FloatArray:
    """In-plane scala-tympani width (mm, 1:1) at a turn angle (rad); see module sources."""
    return np.interp(np.asarray(turn_angle, dtype=float), _ST_WIDTH_ANGLES, _ST_WIDTH_VALUES)


def polynomial_wall(
    coefficients: ArrayLike, length: float, *, spacing: float | None = None
) -> PlanarCurve:
    """A wall whose curvature is a polynomial of its arc length (paper Eq. 3, mm).

    ``coefficients[k]`` is in mm^-(k+1). Starts at the origin along +x.
    """
    c = np.asarray(coefficients, dtype=float)
    if c.ndim != 1 or c.size == 0 or not np.all(np.isfinite(c)):
        raise AnatomyError("polynomial: expected a non-empty list of finite coefficients")
    if not length > 0:
        raise AnatomyError(f"length: {length!r} mm; expected > 0")
    spacing = spacing or length / 2000.0
    s = np.linspace(0.0, length, max(math.ceil(length / spacing), 16) + 1)
    P = np.polynomial.polynomial
    theta = P.polyval(s, P.polyint(c))
    return PlanarCurve.from_angle(s, theta, P.polyval(s, c))


@dataclass(frozen=True)
class Anatomy:
    """Walls of the scala tympani in the anatomy frame (see module docstring).

    Attributes
    ----------
    name : str
    inner : PlanarCurve
        Inner (modiolar) wall from the origin towards the apex (mm).
    outer : PlanarCurve or None
        Outer (lateral) wall (mm), or None when not known.
    scale : float
        Model scale relative to the patient (1.0 = 1:1).
    valid_length : float
        Inner-wall arc length (mm, at this scale) over which the description is valid.
    description, source : str
    inner_polynomial : tuple or None
        Curvature coefficients of the inner wall at this scale (mm^-(k+1)), if known.
    """

    name: str
    inner: PlanarCurve
    outer: PlanarCurve | None
    scale: float = 1.0
    valid_length: float = math.inf
    description: str = ""
    source: str = ""
    inner_polynomial: tuple[float, ...] | None = None
    extra: dict = field(default_factory=dict)

    def scaled(self, factor: float) -> Anatomy:
        """The anatomy with all lengths times ``factor`` (SPEC §3)."""
        if not (factor > 0 and math.isfinite(factor)):
            raise AnatomyError(f"factor: {factor!r}; expected a positive finite number")
        poly = None
        if self.inner_polynomial is not None:
            poly = tuple(c / factor ** (k + 1) for k, c in enumerate(self.inner_polynomial))
        return replace(
            self,
            inner=self.inner.scaled(factor),
            outer=None if self.outer is None else self.outer.scaled(factor),
            scale=self.scale * factor,
            valid_length=self.valid_length * factor,
            inner_polynomial=poly,
        )

    def at_scale(self, scale: float) -> Anatomy:
        """The anatomy brought to model scale ``scale`` (e.g. 9.5 for 9.5:1)."""
        return self if scale == self.scale else self.scaled(scale / self.scale)

    def fibre_target(self, offset: float) -> PlanarCurve:
        r"""The fibre's target: the inner wall's parallel curve at ``offset`` = ``a`` (mm) laterally.

        Curvature :math:`\kappa_{0D} = \kappa_C/(1 + a\,\kappa_C)` (paper Eq. 4) as a
        function of the target's **own** arc length :math:`s_D = s_C + a\,\theta_C(s_C)`,
        so the curve is an exact offset (SPEC §4: "that of an offset curve").
        """
        if not offset >= 0:
            raise AnatomyError(f"offset: {offset!r} mm; expected >= 0")
        return self.inner.offset(-offset)

    def target_curvature(self, offset: float) -> TabulatedCurvature:
        """Target curvature of the fibre against its arc length, as a table (1/mm over mm)."""
        target = self.fibre_target(offset)
        return TabulatedCurvature(target.s, target.curvature)

    def inner_distance(self, extension: float) -> WallDistance:
        """Signed distance to the inner wall (positive on the lumen side), extended straight back."""
        return WallDistance(
            self.inner.extended(extension, step=self._extension_step()), free_side=-1.0
        )

    def outer_distance(self, extension: float) -> WallDistance:
        """Signed distance to the outer wall (positive on the lumen side), extended straight back."""
        if self.outer is None:
            raise AnatomyError(f"anatomy {self.name!r} has no outer wall")
        return WallDistance(
            self.outer.extended(extension, step=self._extension_step()), free_side=1.0
        )

    def _extension_step(self) -> float:
        # the straight extension needs no fine sampling; 1/100 of the inner wall is plenty
        return self.inner.length / 100.0

    def to_dict(self) -> dict:
        """JSON-ready summary with the wall points."""
        out = {
            "name": self.name,
            "scale": self.scale,
            "description": self.description,
            "source": self.source,
            "valid_length_mm": None if math.isinf(self.valid_length) else self.valid_length,
            "inner_polynomial_per_mm": None
            if self.inner_polynomial is None
            else list(self.inner_polynomial),
            "inner": {"x_mm": self.inner.x.tolist(), "y_mm": self.inner.y.tolist()},
        }
        if self.outer is not None:
            out["outer"] = {"x_mm": self.outer.x.tolist(), "y_mm": self.outer.y.tolist()}
        out.update(self.extra)
        return out


def _outer_from_inner(inner: PlanarCurve, width: FloatArray) -> PlanarCurve:
    return inner.offset(-np.asarray(width, dtype=float))


def paper_basal_turn() -> Anatomy:
    """The built-in ``paper-basal-turn``: paper Eq. 3 at 1:1 with the derived ST width."""
    inner = polynomial_wall(PAPER_EQ3_COEFFICIENTS, PAPER_WALL_LENGTH)
    outer = _outer_from_inner(inner, scala_tympani_width(inner.theta))
    return Anatomy(
        name="paper-basal-turn",
        inner=inner,
        outer=outer,
        scale=1.0,
        valid_length=PAPER_EQ3_VALID_LENGTH,
        description=(
            "Inner wall of the basal turn from paper Eq. 3 read at 1:1, s in mm "
            f"(valid over {PAPER_EQ3_VALID_LENGTH:.2f} mm, drawn to {PAPER_WALL_LENGTH} mm); "
            "outer wall at the scala-tympani width 1.85 mm (0°) to 1.60 mm (180°)"
        ),
        source="Zentner, Griebel, Hügl (2019) Eq. 3; ST width from PMID 36893208 (area/height)",
        inner_polynomial=PAPER_EQ3_COEFFICIENTS,
    )


def escude_anatomy(a_value: float, turn: float = math.radians(360.0)) -> Anatomy:
    r"""A basal turn from the A-value of a clinical CT (Escudé et al. 2006).

    The lateral wall follows :math:`L(\theta) = 2.62\,A\ln(1 + \theta/\theta_0)`,
    :math:`\theta_0 = 235°`, i.e. a curvature
    :math:`\kappa(s) = \theta_0/(2.62A)\,e^{s/(2.62A)}` (rad/mm); the inner wall is its
    parallel curve at the scala-tympani width (see :func:`scala_tympani_width`).

    Parameters
    ----------
    a_value
        Basal-turn diameter ``A`` (mm, 1:1); the model is enforced on the range of
        Escudé's 42 patients, 7.9-10.8 mm.
    turn
        How far the walls are drawn (rad), at most two turns (720°, Escudé's use).
    """
    lo, hi = ESCUDE_A_RANGE
    if not (lo <= a_value <= hi):
        raise AnatomyError(
            f"a_value: {a_value:g} mm is outside the range the Escudé model was fitted on "
            f"({lo}-{hi} mm)"
        )
    if not (0 < turn <= 4 * math.pi + 1e-12):
        raise AnatomyError(f"turn: {math.degrees(turn):g}°; expected 0-720°")
    c = 2.62 * a_value
    theta0 = math.radians(235.0)
    length = c * math.log1p(turn / theta0)
    s = np.linspace(0.0, length, 2001)
    theta = theta0 * np.expm1(s / c)
    outer = PlanarCurve.from_angle(s, theta, theta0 / c * np.exp(s / c))
    width = scala_tympani_width(theta)
    if np.any(width * outer.curvature >= 0.95):
        raise AnatomyError(
            f"turn: {math.degrees(turn):g}° takes the lateral wall's radius of curvature below "
            "the scala-tympani width; draw fewer turns"
        )
    inner = outer.offset(width)
    shift = (-inner.x[0], -inner.y[0])
    inner = inner.transformed(0.0, shift)
    outer = outer.transformed(0.0, shift)
    return Anatomy(
        name=f"escude-A{a_value:g}",
        inner=inner,
        outer=outer,
        scale=1.0,
        valid_length=inner.length,
        description=f"Escudé (2006) lateral wall for A = {a_value:g} mm, {math.degrees(turn):g}°",
        source="Escudé et al., Audiol Neurotol 11 Suppl 1 (2006) 27-33",
        extra={"a_value_mm": a_value},
    )


def builtin_anatomies() -> dict[str, str]:
    """Names of the built-in anatomies with a one-line description."""
    return {
        "paper-basal-turn": "paper Eq. 3 inner wall at 1:1 with a published ST width",
        "escude-A<value>": "Escudé (2006) spiral from the A-value, e.g. escude-A9.23",
    }


def get_anatomy(name_or_path: str) -> Anatomy:
    """A built-in anatomy by name, or one read from a TOML anatomy file or a wall CSV."""
    if name_or_path == "paper-basal-turn":
        return paper_basal_turn()
    if name_or_path.startswith("escude-A"):
        try:
            a_value = float(name_or_path[len("escude-A") :])
        except ValueError:
            raise InputError(f"anatomy: {name_or_path!r}; expected e.g. 'escude-A9.23'") from None
        return escude_anatomy(a_value)
    path = Path(name_or_path)
    if path.suffix.lower() == ".toml" and path.is_file():
        from .anatomy_file import load_anatomy_file

        return load_anatomy_file(path)
    if path.suffix.lower() == ".csv" and path.is_file():
        return anatomy_from_points(read_wall_points(path), name=path.stem)
    raise InputError(
        f"anatomy: {name_or_path!r} is neither a built-in anatomy "
        f"({', '.join(builtin_anatomies())}) nor an existing .toml or .csv file"
    )


# --------------------------------------------------------------------------- segmented walls
def read_wall_points(path: str | Path) -> FloatArray:
    """Wall points ``(N, 2)`` in mm from a CSV with columns ``x, y`` (unit in the header)."""
    cols = read_columns(path, ["x", "y"], length_columns=["x", "y"])
    return np.column_stack([cols["x"], cols["y"]])


def _check_points(points: ArrayLike, what: str, min_points: int) -> FloatArray:
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2:
        raise AnatomyError(f"{what}: expected points as an (N, 2) array of x, y in mm")
    if not np.all(np.isfinite(p)):
        i = int(np.argmax(~np.all(np.isfinite(p), axis=1)))
        raise AnatomyError(f"{what}: point {i + 1} is not finite (NaN or inf)")
    keep = np.concatenate([[True], np.hypot(*np.diff(p, axis=0).T) > 0])
    p = p[keep]
    if len(p) < min_points:
        raise AnatomyError(
            f"{what}: {len(p)} distinct points; at least {min_points} are needed for a fit"
        )
    # back-tracking is judged on chords spanning several points, so that segmentation
    # noise between close points is not mistaken for a wall that turns back
    w = max(1, len(p) // 25)
    chords = p[w:] - p[:-w]
    lengths = np.maximum(np.hypot(chords[:, 0], chords[:, 1]), 1e-300)
    cos = np.einsum("ij,ij->i", chords[:-w], chords[w:]) / (lengths[:-w] * lengths[w:])
    if np.any(cos < 0.0):
        i = int(np.argmax(cos < 0.0)) + w
        raise AnatomyError(
            f"{what}: the wall back-tracks near point {i + 1} (x = {p[i, 0]:.4g}, "
            f"y = {p[i, 1]:.4g} mm); points must be ordered from base to apex"
        )
    _check_self_intersection(p, what)
    return p


def _check_self_intersection(p: FloatArray, what: str) -> None:
    # judged on a decimated polyline (as back-tracking), so noise is not a crossing
    step = max(1, len(p) // 25)
    q = p[::step]
    if len(p) - 1 - (len(q) - 1) * step:
        q = np.vstack([q, p[-1]])
    a, b = q[:-1], q[1:]
    d = b - a
    n = len(a)
    if n < 3:
        return

    def cross(u: FloatArray, v: FloatArray) -> FloatArray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    r = a[None, :, :] - a[:, None, :]
    denom = cross(d[:, None, :], d[None, :, :])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(r, d[None, :, :]) / denom
        u = cross(r, d[:, None, :]) / denom
    hit = (t > 0) & (t < 1) & (u > 0) & (u < 1)
    hit &= np.abs(np.arange(n)[:, None] - np.arange(n)[None, :]) > 1
    if np.any(hit):
        i, j = np.argwhere(hit)[0]
        raise AnatomyError(
            f"{what}: the wall crosses itself (segments near points {i * step + 1} and "
            f"{j * step + 1})"
        )


@dataclass(frozen=True)
class WallFit:
    """A curvature polynomial fitted to segmented wall points.

    Attributes
    ----------
    degree : int
        Lowest degree that met the tolerance.
    coefficients : tuple
        ``kappa(s) = sum c_k s^k`` (mm^-(k+1), s in mm from the first point).
    max_deviation : float
        Largest distance of a point from the fitted curve (mm).
    rms_deviation : float
        Root-mean-square distance (mm).
    tolerance : float
        The tolerance asked for (mm).
    curve : PlanarCurve
        The fitted wall in the canonical frame (start at origin, tangent +x, turning left).
    points : ndarray
        The input points moved to the canonical frame (mm).
    rotation, translation, mirrored
        The pose: canonical = mirror? (R(rotation) · input + translation).
    smoothed : PlanarCurve
        The Savitzky–Golay-smoothed resampled points (canonical frame).
    deviations_by_degree : dict
        Max deviation (mm) reached at each degree tried.
    """

    degree: int
    coefficients: tuple[float, ...]
    max_deviation: float
    rms_deviation: float
    tolerance: float
    curve: PlanarCurve
    points: FloatArray
    rotation: float
    translation: tuple[float, float]
    mirrored: bool
    smoothed: PlanarCurve
    deviations_by_degree: dict[int, float]

    def to_canonical(self, points: ArrayLike) -> FloatArray:
        """Move other points (e.g. the outer wall) into this fit's canonical frame (mm)."""
        return _apply_pose(
            np.asarray(points, dtype=float), self.rotation, self.translation, self.mirrored
        )

    def to_dict(self) -> dict:
        return {
            "degree": self.degree,
            "coefficients_per_mm": list(self.coefficients),
            "max_deviation_mm": self.max_deviation,
            "rms_deviation_mm": self.rms_deviation,
            "tolerance_mm": self.tolerance,
            "length_mm": self.curve.length,
            "pose": {
                "rotation_rad": self.rotation,
                "translation_mm": list(self.translation),
                "mirrored": self.mirrored,
            },
            "max_deviation_by_degree_mm": {str(k): v for k, v in self.deviations_by_degree.items()},
        }


def _apply_pose(
    p: FloatArray, rotation: float, translation: tuple[float, float], mirrored: bool
) -> FloatArray:
    c, s = math.cos(rotation), math.sin(rotation)
    q = np.column_stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]]) + translation
    if mirrored:
        q[:, 1] = -q[:, 1]
    return q


def _smooth(p: FloatArray, spacing: float) -> tuple[PlanarCurve, FloatArray]:
    seg = np.hypot(*np.diff(p, axis=0).T)
    s_raw = np.concatenate([[0.0], np.cumsum(seg)])
    n = max(math.ceil(s_raw[-1] / spacing), 16) + 1
    s = np.linspace(0.0, s_raw[-1], n)
    x = np.interp(s, s_raw, p[:, 0])
    y = np.interp(s, s_raw, p[:, 1])
    window = min(max(round(n / 15) | 1, 7), n - (1 - n % 2))
    x = savgol_filter(x, window, 3, mode="interp")
    y = savgol_filter(y, window, 3, mode="interp")
    smoothed = PlanarCurve.from_points(x, y)
    return smoothed, s_raw


def fit_wall(
    points: ArrayLike, tolerance: float = 0.1, *, max_degree: int = 8, what: str = "wall"
) -> WallFit:
    """Fit the lowest-degree curvature polynomial whose curve stays within ``tolerance`` (mm).

    Method: the points are resampled uniformly by arc length and smoothed with a cubic
    Savitzky–Golay filter (window ≈ 1/15 of the points), which gives the pose, a first
    curvature estimate and each point's arc length. For degree 0, 1, … the pose, the
    coefficients and an arc-length stretch are fitted by nonlinear least squares to the
    points (scipy ``least_squares``); the first degree whose largest point-to-curve
    distance is within ``tolerance`` is returned.

    Raises
    ------
    AnatomyError
        Bad points (NaN, too few, back-tracking, self-intersecting), or no degree up to
        ``max_degree`` meets the tolerance (the message gives the best reached).
    """
    if not tolerance > 0:
        raise InputError(f"tolerance: {tolerance!r} mm; expected > 0")
    p = _check_points(points, what, min_points=max(8, 3))
    smoothed, _s_raw = _smooth(p, spacing=max(np.hypot(*np.diff(p, axis=0).T).mean() / 2, 1e-6))
    # canonical pose from the smoothed start
    rotation = -float(smoothed.theta[0])
    c, s = math.cos(rotation), math.sin(rotation)
    x0, y0 = smoothed.x[0], smoothed.y[0]
    translation = (-(c * x0 - s * y0), -(s * x0 + c * y0))
    q = _apply_pose(p, rotation, translation, False)
    turn = float(smoothed.theta[-1] - smoothed.theta[0])
    mirrored = turn < 0
    if mirrored:
        q[:, 1] = -q[:, 1]
    smooth_q = PlanarCurve.from_points(
        *_apply_pose(smoothed.points, rotation, translation, mirrored).T
    )
    _, _, s_points = point_to_polyline_distance(q, smooth_q.points)
    length = float(s_points.max())
    order = np.argsort(s_points, kind="stable")
    s_sorted, q_sorted = s_points[order], q[order]
    deviations: dict[int, float] = {}
    best: WallFit | None = None
    for degree in range(0, max_degree + 1):
        guess_c = np.polynomial.polynomial.polyfit(smooth_q.s, smooth_q.curvature, degree)
        scale_s = np.array([length ** -(k + 1) for k in range(degree + 1)])

        def curve_of(
            params: FloatArray, n: int, scale_s: FloatArray = scale_s
        ) -> tuple[FloatArray, FloatArray]:
            px, py, pt, stretch = params[:4]
            coeffs = params[4:] * scale_s
            sg = np.linspace(0.0, length * (1 + stretch) * 1.02, n)
            P = np.polynomial.polynomial
            theta = pt + P.polyval(sg, P.polyint(coeffs))
            x, y = integrate_tangent(sg, theta, px, py)
            return sg, np.column_stack([x, y])

        def residual(params: FloatArray, scale_s: FloatArray = scale_s) -> FloatArray:
            # the model is integrated on the points' own arc lengths (no interpolation),
            # so the residual is smooth in the parameters
            px, py, pt, stretch = params[:4]
            coeffs = params[4:] * scale_s
            nodes = np.concatenate([[0.0], s_sorted * (1 + stretch)])
            P = np.polynomial.polynomial
            x, y = integrate_tangent(nodes, pt + P.polyval(nodes, P.polyint(coeffs)), px, py)
            return np.concatenate([x[1:] - q_sorted[:, 0], y[1:] - q_sorted[:, 1]])

        x_start = np.concatenate([[0.0, 0.0, 0.0, 0.0], guess_c / scale_s])
        result = least_squares(
            residual, x_start, method="lm", x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12
        )
        params = result.x
        sg, xy = curve_of(params, 2000)
        dist, _, _ = point_to_polyline_distance(q, xy)
        deviations[degree] = float(dist.max())
        if dist.max() <= tolerance:
            coeffs = params[4:] * scale_s
            # express in the canonical frame: arc length from the fitted curve's start point
            fitted = PlanarCurve.from_angle(
                sg,
                params[2]
                + np.polynomial.polynomial.polyval(sg, np.polynomial.polynomial.polyint(coeffs)),
                np.polynomial.polynomial.polyval(sg, coeffs),
                origin=(params[0], params[1]),
            )
            # re-pose so the fitted curve starts at the origin along +x
            rot2 = -float(fitted.theta[0])
            c2, s2 = math.cos(rot2), math.sin(rot2)
            t2 = (-(c2 * fitted.x[0] - s2 * fitted.y[0]), -(s2 * fitted.x[0] + c2 * fitted.y[0]))
            fitted = fitted.transformed(rot2, t2)
            keep = fitted.s <= length * (1 + params[3])
            fitted = PlanarCurve(
                *(getattr(fitted, a)[keep] for a in ("s", "x", "y", "theta", "curvature"))
            )
            q2 = _apply_pose(q, rot2, t2, False)
            # the pose that maps the input points to q2 is fitted by _with_pose below
            best = WallFit(
                degree=degree,
                coefficients=tuple(float(v) for v in coeffs),
                max_deviation=float(dist.max()),
                rms_deviation=float(np.sqrt(np.mean(dist**2))),
                tolerance=tolerance,
                curve=fitted,
                points=q2,
                rotation=0.0,
                translation=(0.0, 0.0),
                mirrored=mirrored,
                smoothed=PlanarCurve.from_points(*_apply_pose(smooth_q.points, rot2, t2, False).T),
                deviations_by_degree=deviations,
            )
            best = _with_pose(best, p)
            break
    if best is None:
        reached = ", ".join(f"degree {k}: {v:.3g} mm" for k, v in deviations.items())
        raise AnatomyError(
            f"{what}: no curvature polynomial up to degree {max_degree} stays within "
            f"{tolerance:g} mm of the points (best: {reached}); loosen the tolerance, raise "
            "the degree or check the segmentation"
        )
    return best


def _with_pose(fit: WallFit, original: FloatArray) -> WallFit:
    """Store the exact rigid pose that maps the original points to fit.points."""
    src = original.copy()
    if fit.mirrored:
        src[:, 1] = -src[:, 1]
    dst = fit.points
    # Procrustes without scaling: rotation angle and translation
    cs, cd = src.mean(axis=0), dst.mean(axis=0)
    a, b = src - cs, dst - cd
    angle = math.atan2(
        float(np.sum(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])),
        float(np.sum(a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1])),
    )
    c, s = math.cos(angle), math.sin(angle)
    t = cd - np.array([c * cs[0] - s * cs[1], s * cs[0] + c * cs[1]])
    if fit.mirrored:
        # canonical = R(angle) M p + t = M (R(-angle) p + M t)
        return replace(fit, rotation=-angle, translation=(float(t[0]), float(-t[1])))
    return replace(fit, rotation=angle, translation=(float(t[0]), float(t[1])))


def anatomy_from_points(
    inner_points: ArrayLike,
    outer_points: ArrayLike | None = None,
    *,
    tolerance: float = 0.1,
    name: str = "segmented",
    scale: float = 1.0,
    max_degree: int = 8,
) -> Anatomy:
    """An anatomy from segmented wall points (mm): the inner wall fitted, the outer resampled.

    Both walls are moved into the inner wall's canonical frame. The outer wall is used
    as its Savitzky–Golay-smoothed polyline (it needs no polynomial), clipped to start on
    the inner wall's normal at the origin.
    """
    fit = fit_wall(inner_points, tolerance, max_degree=max_degree, what="inner wall")
    outer = None
    if outer_points is not None:
        po = _check_points(outer_points, "outer wall", min_points=8)
        smoothed, _ = _smooth(po, spacing=max(np.hypot(*np.diff(po, axis=0).T).mean() / 2, 1e-6))
        q = fit.to_canonical(smoothed.points)
        if q[len(q) // 2, 1] > np.interp(q[len(q) // 2, 0], fit.curve.x, fit.curve.y):
            raise AnatomyError("outer wall: lies on the modiolar side of the inner wall")
        keep = q[:, 0] >= 0.0
        if keep.sum() < 8:
            raise AnatomyError("outer wall: fewer than 8 points beyond the inner wall's start")
        q = q[np.argmax(keep) :]
        outer = PlanarCurve.from_points(q[:, 0], q[:, 1])
    return Anatomy(
        name=name,
        inner=fit.curve,
        outer=outer,
        scale=scale,
        valid_length=fit.curve.length,
        description=(
            f"segmented inner wall fitted by a degree-{fit.degree} curvature polynomial "
            f"(max deviation {fit.max_deviation:.3g} mm)"
        ),
        source="segmented points",
        inner_polynomial=fit.coefficients,
        extra={"fit": fit.to_dict()},
    )
