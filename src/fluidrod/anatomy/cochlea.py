r"""The target: walls of the scala tympani and the fibre's target curve (docs/model.md, cochlea).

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
  the cochlea model).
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
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.errors import AnatomyError, InputError
from fluidrod.model.geometry import TabulatedCurvature
from fluidrod.numerics.curves import PlanarCurve, WallDistance, point_to_polyline_distance

if TYPE_CHECKING:
    from fluidrod.anatomy.lumen import Lumen, PlanarPose

__all__ = [
    "PAPER_EQ3_COEFFICIENTS",
    "Anatomy",
    "builtin_anatomies",
    "builtin_anatomy",
    "escude_anatomy",
    "is_builtin_anatomy",
    "polynomial_wall",
    "scala_tympani_width",
]

FloatArray = NDArray[np.float64]

#: Paper Eq. 3, coefficients of kappaC(s) in mm^-(k+1), s in mm, at 1:1 (our reading: docs/model.md, cochlea).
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


@dataclass(frozen=True, repr=False)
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
    entry_length : float
        Length (mm, at this scale) of the straight entry of the segmented inner wall
        before the origin (the hook region the stylet holds straight; 0 if not known).
        The walls are extended straight back from the origin in every clearance check.
    extra : dict
        The record of how the anatomy was made (its fit, source files, notes).
    lumen : Lumen or None
        The 3D scala tympani (CCS, mm at 1:1) where the anatomy was made from one
        (:func:`fluidrod.anatomy.lumen_anatomy.anatomy_from_lumen`), else None.
    lumen_pose : PlanarPose or None
        How the planar walls' frame (at 1:1) lies in the lumen's CCS.
    """

    name: str
    inner: PlanarCurve
    outer: PlanarCurve | None
    scale: float = 1.0
    valid_length: float = math.inf
    description: str = ""
    source: str = ""
    inner_polynomial: tuple[float, ...] | None = None
    entry_length: float = 0.0
    extra: dict = field(default_factory=dict)
    lumen: Lumen | None = field(default=None, compare=False)
    lumen_pose: PlanarPose | None = field(default=None, compare=False)
    #: the fibre targets computed so far, by offset (a design search asks for each one
    #: several times: its synthesis and its plan); not copied by ``replace``
    _targets: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def __repr__(self) -> str:
        outer = "no outer wall" if self.outer is None else f"outer {self.outer.length:.4g} mm"
        turn = math.degrees(float(self.inner.theta[-1] - self.inner.theta[0]))
        lumen = "" if self.lumen is None else f", 3D lumen of {len(self.lumen.faces)} triangles"
        return (
            f"Anatomy({self.name!r}, scale {self.scale:g}:1, inner {self.inner.length:.4g} mm "
            f"turning {turn:.0f}°, {outer}{lumen})"
        )

    def scaled(self, factor: float) -> Anatomy:
        """The anatomy with all lengths times ``factor`` (docs/model.md, scaling)."""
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
            entry_length=self.entry_length * factor,
        )

    def at_scale(self, scale: float) -> Anatomy:
        """The anatomy brought to model scale ``scale`` (e.g. 9.5 for 9.5:1)."""
        return self if scale == self.scale else self.scaled(scale / self.scale)

    def fibre_target(self, offset: float) -> PlanarCurve:
        r"""The fibre's target: the inner wall's parallel curve at ``offset`` = ``a`` (mm) laterally.

        Curvature :math:`\kappa_{0D} = \kappa_C/(1 + a\,\kappa_C)` (paper Eq. 4) as a
        function of the target's **own** arc length :math:`s_D = s_C + a\,\theta_C(s_C)`,
        so the curve is an exact offset (docs/model.md, cochlea: "that of an offset curve").
        """
        if not offset >= 0:
            raise AnatomyError(f"offset: {offset!r} mm; expected >= 0")
        key = float(offset)
        target = self._targets.get(key)
        if target is None:
            if len(self._targets) > 32:
                self._targets.clear()
            target = self._targets[key] = self.inner.offset(-offset)
        return target

    def target_curvature(self, offset: float) -> TabulatedCurvature:
        """Target curvature of the fibre against its arc length, as a table (1/mm over mm)."""
        target = self.fibre_target(offset)
        return TabulatedCurvature(target.s, target.curvature)

    def width_at_start(self) -> float | None:
        """Width of the scala (mm) at the inner wall's start: the distance to the outer
        wall's first quarter turn (a wall drawn over a whole turn passes the start
        again); None without an outer wall. (Computed once per anatomy: a design asks
        for it at every offset.)"""
        return self._width_at_start

    @cached_property
    def _width_at_start(self) -> float | None:
        outer = self.outer
        if outer is None:
            return None
        near = outer.theta <= outer.theta[0] + math.pi / 2
        points = outer.points[near]
        if len(points) < 2:
            points = outer.points[:2]
        wall = PlanarCurve.from_points(*points.T).extended(self.inner.length)
        x0, y0, _ = self.inner.at(0.0)
        # (brute force over its segments: one point, a few hundred segments)
        distance, side, _ = point_to_polyline_distance([[x0, y0]], wall.points)
        return float(side[0] * distance[0])

    def check_offset(self, offset: float, field: str = "offset") -> None:
        """Refuse a fibre-to-inner-wall offset (mm) that is not positive or that puts the
        fibre beyond the outer wall at the start."""
        if not (math.isfinite(offset) and offset > 0):
            raise InputError(f"{field}: {offset!r} mm; expected a positive offset")
        width = self.width_at_start()
        if width is not None and offset >= width:
            raise InputError(
                f"{field}: {offset:.4g} mm puts the fibre beyond the outer wall (the scala "
                f"of {self.name} is {width:.4g} mm wide at its start)"
            )

    def check_clearance(self, clearance: float) -> None:
        """Refuse a required clearance (mm) that no carrier can keep: not less than half
        the scala's width at its start."""
        width = self.width_at_start()
        if width is not None and not width > 2 * clearance:
            raise InputError(
                f"anatomy {self.name}: the scala is {width:.4g} mm wide at the stylet tip, "
                f"not more than twice the clearance ({2 * clearance:.4g} mm)"
            )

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
            "entry_length_mm": self.entry_length,
            "inner": {"x_mm": self.inner.x.tolist(), "y_mm": self.inner.y.tolist()},
        }
        if self.outer is not None:
            out["outer"] = {"x_mm": self.outer.x.tolist(), "y_mm": self.outer.y.tolist()}
        out.update(self.extra)
        out["lumen"] = None if self.lumen is None else self.lumen.to_dict()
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


def is_builtin_anatomy(name: str) -> bool:
    """Whether ``name`` names a built-in anatomy (not a file)."""
    return name == "paper-basal-turn" or name.startswith("escude-A")


def builtin_anatomy(name: str) -> Anatomy:
    """A built-in anatomy by name (``paper-basal-turn``, ``escude-A<value>``)."""
    if name == "paper-basal-turn":
        return paper_basal_turn()
    if name.startswith("escude-A"):
        try:
            a_value = float(name[len("escude-A") :])
        except ValueError:
            raise InputError(f"anatomy: {name!r}; expected e.g. 'escude-A9.23'") from None
        return escude_anatomy(a_value)
    raise InputError(
        f"anatomy: {name!r} is not a built-in anatomy ({', '.join(builtin_anatomies())})"
    )
