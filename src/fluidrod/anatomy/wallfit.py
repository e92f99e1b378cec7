r"""Walls from segmented points (CT): the lowest-order curvature model within a tolerance.

A real basal turn starts with a nearly straight entry (the hook region, which the stylet
holds straight), then curls with a growing curvature (docs/model.md, cochlea; docs/model.md, design for insertability). The wall model is
a straight entry of length :math:`e \ge 0` followed by a curvature polynomial of the
arc length after it,

.. math:: \kappa(s) = 0 \;(s < e), \qquad \kappa(s) = \sum_k c_k (s - e)^k \;(s \ge e),

fitted to the points by nonlinear least squares (pose, coefficients, entry length and an
arc-length stretch; the entry from several starts, one of them none). Degrees 0, 1, ...
are tried in turn; the first whose curve stays within the tolerance of every point and
whose curvature after the entry is positive everywhere (an inner wall turns one way: a
polynomial that rings below zero near the base is refused, never passed on) is
returned.

The points may be given base first or apex first: the curvature grows towards the apex,
so a wall whose first third is clearly more curved than its last third is reordered,
and the fit says so in its notes. Walls turning right are mirrored to a left turn.

Frame: the fitted wall is moved to the anatomy frame, the origin at the end of the
straight entry (where the stylet tip sits) with the tangent along +x there, turning
left; the entry lies on the negative x axis. Lengths in mm, curvature in 1/mm.

The work is linear in the number of points: a fit uses at most :data:`FIT_POINTS` means
of consecutive points (by arc length), and the deviation is measured from every point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from fluidrod.anatomy.cochlea import Anatomy, polynomial_wall, scala_tympani_width
from fluidrod.errors import AnatomyError, InputError
from fluidrod.numerics.curves import PlanarCurve, WallDistance, first_crossing, integrate_tangent

__all__ = [
    "FIT_POINTS",
    "MAX_POINTS",
    "PlaneFit",
    "WallFit",
    "anatomy_from_points",
    "fit_wall",
    "plane_of_points",
]

FloatArray = NDArray[np.float64]

#: The fit works on at most this many means of consecutive points.
FIT_POINTS = 2000
#: Most points a wall may have (a CT segmentation has some 10^4-10^5).
MAX_POINTS = 5_000_000
#: Samples of the smoothed polyline that gives the first pose and the arc lengths.
_SMOOTH_SAMPLES = 4001
#: Samples of a fitted curve for the deviations and the anatomy.
_CURVE_SAMPLES = 4001


# --------------------------------------------------------------------------- checks
def check_points(points: ArrayLike, what: str, min_points: int = 8) -> FloatArray:
    """The points ``(N, 2)`` (mm) without repeated ones, or an error naming ``what``:
    not finite, too few, too many, back-tracking or crossing itself."""
    try:
        p = np.asarray(points, dtype=float)
    except (TypeError, ValueError):
        raise AnatomyError(f"{what}: expected points as an (N, 2) array of x, y in mm") from None
    if p.ndim != 2 or p.shape[1] != 2:
        raise AnatomyError(f"{what}: expected points as an (N, 2) array of x, y in mm")
    if len(p) > MAX_POINTS:
        raise AnatomyError(f"{what}: {len(p)} points; at most {MAX_POINTS}")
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
            f"y = {p[i, 1]:.4g} mm); points must be ordered along the wall"
        )
    _check_self_intersection(p, what)
    return p


def _check_self_intersection(p: FloatArray, what: str) -> None:
    # judged on a decimated polyline (as back-tracking), so noise is not a crossing
    step = max(1, len(p) // 25)
    q = p[::step]
    if len(p) - 1 - (len(q) - 1) * step:
        q = np.vstack([q, p[-1]])
    a = q[:-1]
    d = q[1:] - a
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


# --------------------------------------------------------------------------- the fit
@dataclass(frozen=True, repr=False)
class WallFit:
    """A wall model (straight entry + curvature polynomial) fitted to segmented points.

    Attributes
    ----------
    degree : int
        Degree of the curvature polynomial of the model returned.
    coefficients : tuple
        ``kappa(s) = sum c_k s^k`` (mm^-(k+1)) with ``s`` (mm) from the end of the entry.
    entry_length : float
        Length of the straight entry before the polynomial (mm; 0 without one).
    max_deviation, rms_deviation : float
        Largest and root-mean-square distance of the points from the model (mm).
    tolerance : float
        The tolerance asked for (mm).
    curve : PlanarCurve
        The curved part in the anatomy frame (from the origin at the entry's end, tangent
        +x, turning left), mm.
    points : ndarray
        The input points moved to the anatomy frame (mm), in the order given.
    rotation, translation, mirrored
        The pose: frame = mirror?(R(rotation) · input + translation).
    reversed : bool
        The points were given apex first and were reordered.
    smoothed : PlanarCurve
        The smoothed polyline of the points (anatomy frame), for plots.
    deviations_by_degree : dict
        Smallest max deviation (mm) reached at each degree tried (with or without entry).
    models : tuple of dict
        Every model tried: ``degree``, ``entry``, ``max_deviation_mm``, ``accepted`` and
        why a model that met the tolerance was refused.
    notes : tuple of str
        What the fit did that a user should know (reordered points, refused models).
    """

    degree: int
    coefficients: tuple[float, ...]
    entry_length: float
    max_deviation: float
    rms_deviation: float
    tolerance: float
    curve: PlanarCurve
    points: FloatArray
    rotation: float
    translation: tuple[float, float]
    mirrored: bool
    reversed: bool
    smoothed: PlanarCurve
    deviations_by_degree: dict[int, float]
    models: tuple[dict, ...] = ()
    notes: tuple[str, ...] = ()

    def __repr__(self) -> str:
        entry = f", entry {self.entry_length:.3g} mm" if self.entry_length > 0 else ""
        return (
            f"WallFit(degree {self.degree}{entry}, {len(self.points)} points, max deviation "
            f"{self.max_deviation:.3g} mm of {self.tolerance:g} mm, length "
            f"{self.curve.length:.4g} mm)"
        )

    def to_canonical(self, points: ArrayLike) -> FloatArray:
        """Move other points (e.g. the outer wall) into this fit's frame (mm)."""
        return _apply_pose(
            np.asarray(points, dtype=float), self.rotation, self.translation, self.mirrored
        )

    def to_dict(self) -> dict:
        return {
            "degree": self.degree,
            "coefficients_per_mm": list(self.coefficients),
            "entry_length_mm": self.entry_length,
            "max_deviation_mm": self.max_deviation,
            "rms_deviation_mm": self.rms_deviation,
            "tolerance_mm": self.tolerance,
            "length_mm": self.curve.length,
            "points": len(self.points),
            "reversed": self.reversed,
            "pose": {
                "rotation_rad": self.rotation,
                "translation_mm": list(self.translation),
                "mirrored": self.mirrored,
            },
            "max_deviation_by_degree_mm": {str(k): v for k, v in self.deviations_by_degree.items()},
            "models": list(self.models),
            "notes": list(self.notes),
        }


def _apply_pose(
    p: FloatArray, rotation: float, translation: tuple[float, float], mirrored: bool
) -> FloatArray:
    c, s = math.cos(rotation), math.sin(rotation)
    q = np.column_stack([c * p[:, 0] - s * p[:, 1], s * p[:, 0] + c * p[:, 1]]) + translation
    if mirrored:
        q[:, 1] = -q[:, 1]
    return q


def smooth_polyline(p: FloatArray) -> PlanarCurve:
    """The points (mm) resampled uniformly by arc length (at most 4001 samples) and
    smoothed with a cubic Savitzky-Golay filter (window about 1/15 of the samples)."""
    from scipy.signal import savgol_filter

    seg = np.hypot(*np.diff(p, axis=0).T)
    s_raw = np.concatenate([[0.0], np.cumsum(seg)])
    spacing = max(seg.mean() / 2, 1e-9)
    n = min(max(math.ceil(s_raw[-1] / spacing), 16) + 1, _SMOOTH_SAMPLES)
    s = np.linspace(0.0, s_raw[-1], n)
    x = np.interp(s, s_raw, p[:, 0])
    y = np.interp(s, s_raw, p[:, 1])
    window = min(max(round(n / 15) | 1, 7), n - (1 - n % 2))
    x = savgol_filter(x, window, 3, mode="interp")
    y = savgol_filter(y, window, 3, mode="interp")
    return PlanarCurve.from_points(x, y)


def _apex_first(smoothed: PlanarCurve) -> bool:
    """Whether the wall's curvature falls along the points (so they run apex to base):
    its mean curvature over 5-30 % of its length (the turn there over the length) is
    more than 1.25 times that over 70-95 %. Turns, not the pointwise curvature, so that
    segmentation noise does not decide."""
    length = smoothed.length
    theta = np.interp(np.array([0.05, 0.3, 0.7, 0.95]) * length, smoothed.s, smoothed.theta)
    first, last = abs(theta[1] - theta[0]), abs(theta[3] - theta[2])
    return bool(first > 1.25 * last)


def _bin_means(s: FloatArray, q: FloatArray, count: int) -> tuple[FloatArray, FloatArray]:
    """Arc lengths and points sorted by arc length; at most ``count`` means of runs of
    consecutive ones when there are more."""
    order = np.argsort(s, kind="stable")
    s, q = s[order], q[order]
    if len(s) <= count:
        return s, q
    edges = np.linspace(0, len(s), count + 1).astype(int)
    sums_s = np.add.reduceat(s, edges[:-1])
    sums_q = np.add.reduceat(q, edges[:-1], axis=0)
    sizes = np.diff(edges).astype(float)
    return sums_s / sizes, sums_q / sizes[:, None]


class _Model:
    """The wall model (pose, stretch, entry, coefficients) and its residuals."""

    def __init__(self, degree: int, entry: bool, length: float, s: FloatArray, q: FloatArray):
        self.degree, self.entry, self.length = degree, entry, length
        self.s, self.q = s, q
        #: coefficients are fitted scaled by length^(k+1) (all of order 1)
        self.scale = np.array([length ** -(k + 1) for k in range(degree + 1)])
        # integration nodes: at least FIT_POINTS, the points among them
        sub = max(1, math.ceil(FIT_POINTS / max(len(s), 1)))
        nodes = np.concatenate([[0.0], s])
        steps = np.linspace(0.0, 1.0, sub + 1)[:-1]
        fine = (nodes[:-1, None] + np.diff(nodes)[:, None] * steps[None, :]).ravel()
        self.nodes = np.append(fine, nodes[-1])
        self.at_points = np.arange(1, len(s) + 1) * sub

    def unpack(self, params: FloatArray) -> tuple[float, float, float, float, float, FloatArray]:
        px, py, pt, stretch = params[:4]
        e = float(params[4] ** 2) if self.entry else 0.0
        coeffs = params[5 if self.entry else 4 :] * self.scale
        return float(px), float(py), float(pt), float(stretch), e, coeffs

    def angle(self, sigma: FloatArray, pt: float, e: float, coeffs: FloatArray) -> FloatArray:
        P = np.polynomial.polynomial
        return np.asarray(
            pt + P.polyval(np.maximum(sigma - e, 0.0), P.polyint(coeffs)), dtype=np.float64
        )

    def residual(self, params: FloatArray) -> FloatArray:
        px, py, pt, stretch, e, coeffs = self.unpack(params)
        sigma = self.nodes * (1.0 + stretch)
        x, y = integrate_tangent(sigma, self.angle(sigma, pt, e, coeffs), px, py)
        k = self.at_points
        return np.concatenate([x[k] - self.q[:, 0], y[k] - self.q[:, 1]])

    def curve(self, params: FloatArray, extend: float = 1.02) -> PlanarCurve:
        """The whole fitted wall from its first point (entry included), mm."""
        px, py, pt, stretch, e, coeffs = self.unpack(params)
        total = self.length * (1.0 + stretch) * extend
        sigma = np.unique(np.concatenate([np.linspace(0.0, total, _CURVE_SAMPLES), [e]]))
        sigma = sigma[sigma <= total]
        P = np.polynomial.polynomial
        kappa = np.where(sigma < e, 0.0, P.polyval(np.maximum(sigma - e, 0.0), coeffs))
        return PlanarCurve.from_angle(sigma, self.angle(sigma, pt, e, coeffs), kappa, (px, py))


#: A fit whose deviation is this many times the tolerance and improved by less than
#: :data:`LEVEL_GAIN` (relative) at each of the last two degrees is not continued: the
#: deviation has levelled off at the points' scatter, far above the tolerance.
HOPELESS = 100.0
LEVEL_GAIN = 0.1


def _levelled_off(deviations: dict[int, float], tolerance: float) -> bool:
    """Whether the deviations (mm) by degree have levelled off far above ``tolerance``."""
    if len(deviations) < 3:
        return False
    d = [deviations[k] for k in sorted(deviations)][-3:]
    gains = [1.0 - d[1] / d[0], 1.0 - d[2] / d[1]]
    return d[2] > HOPELESS * tolerance and all(g < LEVEL_GAIN for g in gains)


def fit_wall(
    points: ArrayLike,
    tolerance: float = 0.1,
    *,
    max_degree: int = 8,
    entry: bool = True,
    what: str = "wall",
) -> WallFit:
    """Fit the lowest-order wall model whose curve stays within ``tolerance`` (mm).

    Parameters
    ----------
    points
        Wall points ``(N, 2)`` (mm), ordered along the wall (base first or apex first).
    tolerance
        Largest distance (mm) of any point from the fitted curve (the paper: 0.1 mm).
    max_degree
        Highest degree of the curvature polynomial tried (0-12).
    entry
        Fit a straight entry before the polynomial (default; its length may come out 0).
    what
        Name of the wall in messages.

    Raises
    ------
    AnatomyError
        Bad points (NaN, too few, back-tracking, self-intersecting), or no model up to
        ``max_degree`` meets the tolerance with a positive curvature (the message gives
        the best reached).
    """
    if not (isinstance(tolerance, (int, float)) and math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance: {tolerance!r} mm; expected a positive length")
    if not (isinstance(max_degree, int) and 0 <= max_degree <= 12):
        raise InputError(f"max_degree: {max_degree!r}; expected 0-12")
    given = check_points(points, what, min_points=8)
    notes: list[str] = []
    smoothed = smooth_polyline(given)
    reversed_ = _apex_first(smoothed)
    p = given
    if reversed_:
        p = given[::-1]
        smoothed = smooth_polyline(p)
        notes.append(
            f"{what}: the points run from apex to base (the curvature falls along them); "
            "they were reordered base first"
        )
    # first pose: the smoothed start at the origin along +x, turning left
    rotation = -float(smoothed.theta[0])
    c, s = math.cos(rotation), math.sin(rotation)
    x0, y0 = smoothed.x[0], smoothed.y[0]
    translation = (-(c * x0 - s * y0), -(s * x0 + c * y0))
    mirrored = float(smoothed.theta[-1] - smoothed.theta[0]) < 0
    if mirrored:
        notes.append(
            f"{what}: the points turn clockwise (a right ear seen from above, or a left one "
            "from below): mirrored to the anatomy frame's counter-clockwise turn (recorded)"
        )
    q = _apply_pose(p, rotation, translation, mirrored)
    smooth_q = PlanarCurve.from_points(
        *_apply_pose(smoothed.points, rotation, translation, mirrored).T
    )
    _, s_points = WallDistance(smooth_q, free_side=1.0)(q)
    length = float(s_points.max())
    if not length > 10 * tolerance:
        raise AnatomyError(
            f"{what}: the points span {length:.3g} mm, too short for a fit within {tolerance:g} mm"
        )
    s_fit, q_fit = _bin_means(s_points, q, FIT_POINTS)
    turn = smooth_q.theta - smooth_q.theta[0]
    total_turn = max(float(turn[-1]), 1e-9)
    entry_guesses = sorted(
        {
            0.0,
            float(np.interp(0.02 * total_turn, turn, smooth_q.s)),
            0.05 * length,
            0.15 * length,
            0.3 * length,
        }
    )
    models: list[dict] = []
    deviations: dict[int, float] = {}
    chosen: tuple[_Model, FloatArray, FloatArray] | None = None
    for degree in range(max_degree + 1):
        model = _Model(degree, entry, length, s_fit, q_fit)
        params = _fit_model(model, smooth_q, entry_guesses)
        curve = model.curve(params)
        dist = np.abs(WallDistance(curve, free_side=1.0)(q)[0])
        dev = float(dist.max())
        deviations[degree] = dev
        record: dict = {"degree": degree, "entry": entry, "max_deviation_mm": dev}
        accepted = dev <= tolerance
        if accepted:
            _, _, _, _, e, coeffs = model.unpack(params)
            u = np.linspace(0.0, curve.s[-1] - e, 401)
            kappa = np.polynomial.polynomial.polyval(u, coeffs)
            if kappa.min() <= 0.0:
                i = int(np.argmin(kappa))
                reason = (
                    f"its curvature changes sign ({kappa[i]:.3g} 1/mm at "
                    f"{u[i] + e:.3g} mm from the base)"
                )
                record["refused"] = reason
                notes.append(f"{what}: degree {degree} meets the tolerance but {reason}; not used")
                accepted = False
        record["accepted"] = accepted
        models.append(record)
        if accepted:
            chosen = (model, params, dist)
            break
        if _levelled_off(deviations, tolerance):
            break
    if chosen is None:
        reached = ", ".join(f"degree {k}: {v:.3g} mm" for k, v in deviations.items())
        last = max(deviations)
        hopeless = (
            f" (the deviation levels off at {deviations[last]:.3g} mm, "
            f"{deviations[last] / tolerance:.3g} times the tolerance; "
            "higher degrees were not tried)"
            if last < max_degree
            else ""
        )
        raise AnatomyError(
            f"{what}: no wall model (straight entry + curvature polynomial) up to degree "
            f"{last if hopeless else max_degree} stays within {tolerance:g} mm of the points "
            f"with a positive curvature (best: {reached}){hopeless}; loosen the tolerance, "
            "raise the degree or check the segmentation"
        )
    model, params, dist = chosen
    _, _, _, _, e, coeffs = model.unpack(params)
    whole = model.curve(params, extend=1.0)
    # the anatomy frame: origin at the end of the entry, tangent +x there
    xe, ye, te = (float(v) for v in whole.at(e))
    rot2 = -te
    c2, s2 = math.cos(rot2), math.sin(rot2)
    t2 = (-(c2 * xe - s2 * ye), -(s2 * xe + c2 * ye))
    moved = whole.transformed(rot2, t2)
    part = moved.s >= e
    curve = PlanarCurve(
        moved.s[part] - e,
        moved.x[part],
        moved.y[part],
        moved.theta[part],
        moved.curvature[part],
    )
    q2 = _apply_pose(q, rot2, t2, False)
    fit = WallFit(
        degree=model.degree,
        coefficients=tuple(float(v) for v in coeffs),
        entry_length=e,
        max_deviation=float(dist.max()),
        rms_deviation=float(np.sqrt(np.mean(dist**2))),
        tolerance=float(tolerance),
        curve=curve,
        points=q2[::-1] if reversed_ else q2,
        rotation=0.0,
        translation=(0.0, 0.0),
        mirrored=mirrored,
        reversed=reversed_,
        smoothed=PlanarCurve.from_points(*_apply_pose(smooth_q.points, rot2, t2, False).T),
        deviations_by_degree=deviations,
        models=tuple(models),
        notes=tuple(notes),
    )
    return _with_pose(fit, given)


def _fit_model(model: _Model, smooth: PlanarCurve, entry_guesses: list[float]) -> FloatArray:
    """The least-squares parameters of ``model`` (from each entry guess; the best)."""
    best: FloatArray | None = None
    best_cost = math.inf
    for e0 in entry_guesses if model.entry else [0.0]:
        after = smooth.s >= e0
        u = smooth.s[after] - e0
        guess = np.polynomial.polynomial.polyfit(u, smooth.curvature[after], model.degree)
        start = [0.0, 0.0, 0.0, 0.0] + ([math.sqrt(e0)] if model.entry else [])
        x0 = np.concatenate([start, guess / model.scale])
        result = least_squares(
            model.residual, x0, method="lm", x_scale="jac", ftol=1e-12, xtol=1e-12, gtol=1e-12
        )
        if result.cost < best_cost:
            best, best_cost = result.x, float(result.cost)
    assert best is not None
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
        # frame = R(angle) M p + t = M (R(-angle) p + M t)
        return replace(fit, rotation=-angle, translation=(float(t[0]), float(-t[1])))
    return replace(fit, rotation=angle, translation=(float(t[0]), float(t[1])))


# --------------------------------------------------------------------------- the anatomy
#: Samples of an outer wall taken from points (kept in the anatomy and its file).
OUTER_SAMPLES = 401


def _rounded(values: FloatArray, decimals: int = 6) -> FloatArray:
    """Values rounded to ``decimals`` as their decimal text reads back (so that an
    anatomy written to a file and read again has the same walls to the bit)."""
    return np.array([float(f"{v:.{decimals}f}") for v in values])


def outer_wall_from_points(
    points: FloatArray, fit: WallFit, what: str = "outer wall"
) -> tuple[PlanarCurve, list[str]]:
    """The outer wall in the inner wall's frame from its points (mm): ordered base
    first (its first point nearest the inner wall's base), smoothed, started on the
    normal at the origin and resampled uniformly; checked to lie on the lumen side of
    the inner wall everywhere. Returns the wall and notes."""
    po = check_points(points, what, min_points=8)
    notes = []
    q_all = fit.to_canonical(po)
    base = np.array([-fit.entry_length, 0.0])
    if np.hypot(*(q_all[-1] - base)) < np.hypot(*(q_all[0] - base)):
        po = po[::-1]
        notes.append(f"{what}: the points run from apex to base; they were reordered base first")
    q = fit.to_canonical(smooth_polyline(po).points)
    keep = q[:, 0] >= 0.0
    if keep.sum() < 8:
        raise AnatomyError(f"{what}: fewer than 8 points beyond the start of the inner wall")
    q = q[int(np.argmax(keep)) :]
    seg = np.hypot(*np.diff(q, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    u = np.linspace(0.0, s[-1], OUTER_SAMPLES)
    x = _rounded(np.interp(u, s, q[:, 0]))
    y = _rounded(np.interp(u, s, q[:, 1]))
    outer = PlanarCurve.from_points(x, y)
    # the walls must not cross (exact segment intersection: beyond about one turn the
    # nearest inner-wall point of an apical outer-wall point lies in the basal turn), and
    # the outer wall starts on the lumen side
    inner_line = fit.curve.extended(max(fit.entry_length, 1.0))
    crossing = first_crossing(outer.points, inner_line.points)
    start_gap = WallDistance(inner_line, free_side=-1.0)(outer.points[:1])[0][0]
    if crossing is not None or start_gap <= 0.0:
        i = 0 if crossing is None else crossing[0]
        raise AnatomyError(
            f"{what}: crosses the inner wall (near x = {x[i]:.4g}, y = {y[i]:.4g} mm in the "
            "anatomy frame); the walls must not cross"
        )
    return outer, notes


#: the note of an anatomy whose outer wall stands in for one not given
OUTER_STAND_IN = (
    "no outer wall given: the inner wall offset by the published scala tympani width "
    "stands in for it (give the outer wall's points for the patient's own)"
)


def anatomy_from_points(
    inner_points: ArrayLike,
    outer_points: ArrayLike | None = None,
    *,
    tolerance: float = 0.1,
    name: str = "segmented",
    scale: float = 1.0,
    max_degree: int = 8,
    sources: dict | None = None,
) -> Anatomy:
    """An anatomy from segmented wall points (mm): the inner wall fitted
    (:func:`fit_wall`), the outer smoothed and resampled in the inner wall's frame;
    without outer points, the inner wall offset by the published scala tympani width
    (:func:`fluidrod.anatomy.cochlea.scala_tympani_width`, at ``scale``), as an anatomy
    file without ``[outer]`` takes it (said in the anatomy's notes).

    ``sources`` (e.g. the files' names and SHA-256) is kept in the anatomy's record.
    """
    fit = fit_wall(inner_points, tolerance, max_degree=max_degree, what="inner wall")
    notes = list(fit.notes)
    inner = polynomial_wall(fit.coefficients, fit.curve.length)
    if outer_points is not None:
        outer, outer_notes = outer_wall_from_points(np.asarray(outer_points, dtype=float), fit)
        notes += outer_notes
    else:
        outer = inner.offset(-scala_tympani_width(inner.theta) * scale)
        notes.append(OUTER_STAND_IN)
    entry = f" after a straight entry of {fit.entry_length:.3g} mm" if fit.entry_length else ""
    # the inner wall as its polynomial draws it, so that the anatomy file (which keeps
    # the polynomial) reads back to the same wall
    return Anatomy(
        name=name,
        inner=inner,
        outer=outer,
        scale=scale,
        valid_length=fit.curve.length,
        description=(
            f"segmented inner wall fitted by a degree-{fit.degree} curvature polynomial{entry} "
            f"(max deviation {fit.max_deviation:.3g} mm of {fit.tolerance:g} mm)"
        ),
        source="segmented points",
        inner_polynomial=fit.coefficients,
        entry_length=fit.entry_length,
        extra={"fit": fit.to_dict(), "sources": dict(sources or {}), "notes": notes},
    )


@dataclass(frozen=True)
class PlaneFit:
    """The best-fit plane of 3D wall points (mm) and how far they leave it.

    ``origin`` (3,) the points' centroid, ``normal`` (3,) the plane's unit normal (the
    direction of the points' least spread, its sign making its largest component
    positive), ``axes`` (2, 3) the in-plane unit axes (the first towards the first point,
    the second ``normal x first``: a right-handed frame, so that a wall's winding, and
    with it the ear's side, is kept); ``rms`` and ``largest`` the points' distances from
    the plane (mm).
    """

    origin: FloatArray
    normal: FloatArray
    axes: FloatArray
    rms: float
    largest: float

    def project(self, points: ArrayLike) -> FloatArray:
        """Points (N, 3) mm in the plane's coordinates (N, 2) mm."""
        return (np.asarray(points, dtype=float) - self.origin) @ self.axes.T

    def to_dict(self) -> dict:
        return {
            "origin_mm": self.origin.tolist(),
            "normal": self.normal.tolist(),
            "axes": self.axes.tolist(),
            "rms_out_of_plane_mm": self.rms,
            "max_out_of_plane_mm": self.largest,
        }


def plane_of_points(points: ArrayLike) -> PlaneFit:
    """The least-squares plane of ``points`` (N, 3) mm (:class:`PlaneFit`); an error where
    they span no plane (on a line)."""
    p = np.asarray(points, dtype=float)
    if p.ndim != 2 or p.shape[1] != 3 or len(p) < 3 or not np.all(np.isfinite(p)):
        raise AnatomyError(f"points: shape {p.shape}; expected at least 3 finite (x, y, z)")
    origin = p.mean(axis=0)
    _, sv, vt = np.linalg.svd(p - origin, full_matrices=False)
    if sv[1] <= 1e-9 * max(sv[0], 1e-300):
        raise AnatomyError("points: they lie on a line; a wall needs a curve")
    normal = vt[2] if vt[2][np.argmax(np.abs(vt[2]))] > 0 else -vt[2]
    first = p[0] - origin
    first = first - (first @ normal) * normal
    if np.linalg.norm(first) < 1e-12:
        first = vt[0]
    e1 = first / np.linalg.norm(first)
    e2 = np.cross(normal, e1)
    d = (p - origin) @ normal
    return PlaneFit(
        origin=origin,
        normal=normal,
        axes=np.stack([e1, e2]),
        rms=float(np.sqrt(np.mean(d**2))),
        largest=float(np.max(np.abs(d))),
    )
