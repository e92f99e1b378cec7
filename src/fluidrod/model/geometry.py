"""Geometry of a carrier: outer-radius profile, intrinsic curvature, section properties.

Conventions (used throughout fluidrod):

* lengths in mm; the material coordinate ``S`` runs along the fibre from the
  **base** (proximal end, ``S = 0``) to the **tip** (distal end, ``S = L``);
* curvature is signed in the plane of bending, **positive turning left
  (counter-clockwise)**, which in an anatomy frame is towards the modiolus (the inner
  wall). Pressure bends the rod towards its fibre (docs/model.md), so its curvature
  increment has the sign :attr:`CarrierGeometry.fibre_side`: ``+1`` for a straight
  carrier (fibre on the modiolar side: pressure curls it), ``-1`` for a curved carrier
  (fibre on the convex side of its pre-curve: pressure straightens it). In the paper's
  own convention (positive towards the fibre) a curved carrier's ``kappa0`` is
  negative; here it is positive and the pressure term is negative: the same physics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.errors import DesignError
from fluidrod.units import as_internal

__all__ = [
    "CarrierGeometry",
    "ConicalProfile",
    "ConstantCurvature",
    "CurvatureLaw",
    "PolynomialCurvature",
    "RadiusProfile",
    "TabulatedCurvature",
    "TabulatedProfile",
    "ZeroCurvature",
    "pressure_curvature_coefficient",
    "pressure_moment",
    "second_moment_of_area",
]

FloatArray = NDArray[np.float64]
Kind = Literal["straight", "curved"]

#: Longest rod (mm) and largest length over outer radius that fluidrod accepts.
MAX_LENGTH = 10_000.0
MAX_SLENDERNESS = 10_000.0


def second_moment_of_area(outer_radius: ArrayLike, cavity_radius: float, fibre_offset: float):
    r"""Second moment of area of the annulus about the fibre (paper Eq. 8), mm⁴.

    .. math:: I_3 = \frac{\pi}{4}(r^4 - r_i^4) + \pi (r^2 - r_i^2) h^2
    """
    r = np.asarray(outer_radius, dtype=float)
    ri, h = cavity_radius, fibre_offset
    return np.pi / 4.0 * (r**4 - ri**4) + np.pi * (r**2 - ri**2) * h**2


def pressure_moment(pressure: ArrayLike, cavity_radius: float, fibre_offset: float):
    r"""Bending moment of the pressure on the cavity's end cap about the fibre, N·mm.

    .. math:: M = h\,p\,\pi r_i^2 \qquad\text{(paper Eqs. 1, 7; p in MPa, lengths in mm)}
    """
    return fibre_offset * np.asarray(pressure, dtype=float) * np.pi * cavity_radius**2


def pressure_curvature_coefficient(
    outer_radius: ArrayLike, cavity_radius: float, fibre_offset: float
):
    r"""Curvature per unit ``p/E`` (1/mm): :math:`M/(I_3)` divided by :math:`p/E`.

    .. math:: c(s) = \frac{4 h r_i^2}{r^4 - r_i^4 + 4 h^2 (r^2 - r_i^2)}
        \qquad\text{(paper Eqs. 2, 11)}

    so that the curvature increment is :math:`\Delta\kappa = c\,p/E`.
    """
    r = np.asarray(outer_radius, dtype=float)
    ri, h = cavity_radius, fibre_offset
    return 4.0 * h * ri**2 / (r**4 - ri**4 + 4.0 * h**2 * (r**2 - ri**2))


# --------------------------------------------------------------------------- profiles
class RadiusProfile(Protocol):
    """Outer radius ``r(S)`` (mm) as a function of the material coordinate ``S`` (mm)."""

    @property
    def length(self) -> float: ...

    def radius(self, s: ArrayLike) -> FloatArray: ...

    def scaled(self, factor: float) -> RadiusProfile: ...

    def breakpoints(self) -> FloatArray: ...

    def to_dict(self) -> dict: ...


@dataclass(frozen=True)
class ConicalProfile:
    """Conical outer surface: radius ``tip_radius`` at the tip and ``base_radius`` at the base (mm)."""

    tip_radius: float
    base_radius: float
    length: float

    def __post_init__(self) -> None:
        for name in ("tip_radius", "base_radius", "length"):
            value = as_internal(getattr(self, name), "length", f"outer_radius.{name}")
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
                raise DesignError(f"outer_radius.{name}: {value!r}; expected a length in mm")
            object.__setattr__(self, name, float(value))

    def radius(self, s: ArrayLike) -> FloatArray:
        """Outer radius (mm) at material coordinate ``s`` from the base (mm)."""
        s = np.asarray(s, dtype=float)
        return self.base_radius + (self.tip_radius - self.base_radius) * s / self.length

    @property
    def slope(self) -> float:
        """``dr/dS`` (dimensionless)."""
        return (self.tip_radius - self.base_radius) / self.length

    def scaled(self, factor: float) -> ConicalProfile:
        """All lengths times ``factor``."""
        return ConicalProfile(
            self.tip_radius * factor, self.base_radius * factor, self.length * factor
        )

    def breakpoints(self) -> FloatArray:
        """Material coordinates (mm) where the profile is not smooth: its ends."""
        return np.array([0.0, self.length])

    def to_dict(self) -> dict:
        return {
            "shape": "conical",
            "tip": f"{self.tip_radius:.12g} mm",
            "base": f"{self.base_radius:.12g} mm",
        }


@dataclass(frozen=True)
class TabulatedProfile:
    """Outer radius given at points, linearly interpolated (mm over mm from the base)."""

    arc_length: FloatArray
    radii: FloatArray

    def __post_init__(self) -> None:
        s = np.asarray(self.arc_length, dtype=float)
        r = np.asarray(self.radii, dtype=float)
        object.__setattr__(self, "arc_length", s)
        object.__setattr__(self, "radii", r)
        if s.ndim != 1 or s.shape != r.shape or len(s) < 2:
            raise DesignError(
                "outer_radius: a table needs arc_length_mm and radius_mm of equal length >= 2"
            )
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(r))):
            raise DesignError("outer_radius: the table has non-finite numbers")
        if s[0] != 0.0 or np.any(np.diff(s) <= 0):
            raise DesignError("outer_radius: arc_length_mm must start at 0 and increase strictly")

    @property
    def length(self) -> float:
        return float(self.arc_length[-1])

    def radius(self, s: ArrayLike) -> FloatArray:
        """Outer radius (mm) at material coordinate ``s`` from the base (mm)."""
        return np.interp(np.asarray(s, dtype=float), self.arc_length, self.radii)

    def scaled(self, factor: float) -> TabulatedProfile:
        return TabulatedProfile(self.arc_length * factor, self.radii * factor)

    def breakpoints(self) -> FloatArray:
        return self.arc_length

    def to_dict(self) -> dict:
        return {
            "shape": "table",
            "arc_length_mm": [float(v) for v in self.arc_length],
            "radius_mm": [float(v) for v in self.radii],
        }


# --------------------------------------------------------------------------- curvature laws
class CurvatureLaw(Protocol):
    """Intrinsic (unpressurised) curvature ``kappa0(S)`` (1/mm) and its integral (rad)."""

    def curvature(self, s: ArrayLike) -> FloatArray: ...

    def angle(self, s: ArrayLike) -> FloatArray: ...

    def derivative_bound(self, length: float) -> float: ...

    def scaled(self, factor: float) -> CurvatureLaw: ...

    def to_dict(self) -> dict: ...


@dataclass(frozen=True)
class PolynomialCurvature:
    r"""``kappa0(S) = sum_k c_k S^k`` with ``S`` in mm and ``c_k`` in mm^-(k+1)."""

    coefficients: tuple[float, ...]

    def curvature(self, s: ArrayLike) -> FloatArray:
        return np.polynomial.polynomial.polyval(np.asarray(s, dtype=float), self.coefficients)

    def angle(self, s: ArrayLike) -> FloatArray:
        r""":math:`\int_0^S \kappa_0\,dS` in closed form (rad)."""
        integral = np.polynomial.polynomial.polyint(self.coefficients)
        return np.polynomial.polynomial.polyval(np.asarray(s, dtype=float), integral)

    def derivative_bound(self, length: float) -> float:
        d = (
            np.polynomial.polynomial.polyder(self.coefficients)
            if len(self.coefficients) > 1
            else [0.0]
        )
        s = np.linspace(0.0, length, 257)
        return float(np.max(np.abs(np.polynomial.polynomial.polyval(s, d))))

    def scaled(self, factor: float) -> PolynomialCurvature:
        return PolynomialCurvature(
            tuple(c / factor ** (k + 1) for k, c in enumerate(self.coefficients))
        )

    def to_dict(self) -> dict:
        return {"shape": "polynomial", "coefficients_per_mm": [float(c) for c in self.coefficients]}


@dataclass(frozen=True)
class ConstantCurvature(PolynomialCurvature):
    """A constant intrinsic curvature (1/mm)."""

    def __init__(self, value: float) -> None:
        object.__setattr__(self, "coefficients", (float(value),))

    def scaled(self, factor: float) -> ConstantCurvature:
        return ConstantCurvature(self.coefficients[0] / factor)


@dataclass(frozen=True)
class ZeroCurvature(PolynomialCurvature):
    """No intrinsic curvature (a straight carrier)."""

    def __init__(self) -> None:
        object.__setattr__(self, "coefficients", (0.0,))

    def scaled(self, factor: float) -> ZeroCurvature:
        return ZeroCurvature()

    def to_dict(self) -> dict:
        return {"shape": "zero"}


@dataclass(frozen=True)
class TabulatedCurvature:
    """Intrinsic curvature given at points (1/mm over mm from the base), piecewise linear.

    Its angle is the exact integral of the piecewise-linear interpolant. Beyond the
    table the curvature is held at the end values.
    """

    arc_length: FloatArray
    values: FloatArray

    def __post_init__(self) -> None:
        s = np.asarray(self.arc_length, dtype=float)
        k = np.asarray(self.values, dtype=float)
        object.__setattr__(self, "arc_length", s)
        object.__setattr__(self, "values", k)
        if s.ndim != 1 or s.shape != k.shape or len(s) < 2:
            raise DesignError(
                "intrinsic_curvature: a table needs arc_length_mm and curvature_per_mm "
                "of equal length >= 2"
            )
        if not (np.all(np.isfinite(s)) and np.all(np.isfinite(k))):
            raise DesignError("intrinsic_curvature: the table has non-finite numbers")
        if s[0] > 0.0 or np.any(np.diff(s) <= 0):
            raise DesignError(
                "intrinsic_curvature: arc_length_mm must start at or before 0 and increase"
            )
        ds = np.diff(s)
        cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (k[1:] + k[:-1]) * ds)])
        slope = np.diff(k) / ds
        object.__setattr__(self, "_cumulative", cumulative)
        object.__setattr__(self, "_steps", ds)
        object.__setattr__(self, "_slopes", slope)
        object.__setattr__(self, "_angle_at_base", self._raw_angle(np.zeros(())))
        object.__setattr__(self, "_slope_bound", float(np.max(np.abs(slope))))

    def curvature(self, s: ArrayLike) -> FloatArray:
        return np.interp(np.asarray(s, dtype=float), self.arc_length, self.values)

    def _raw_angle(self, s: FloatArray) -> FloatArray:
        tab_s, tab_k = self.arc_length, self.values
        cumulative: FloatArray = self._cumulative  # type: ignore[attr-defined]
        steps: FloatArray = self._steps  # type: ignore[attr-defined]
        slopes: FloatArray = self._slopes  # type: ignore[attr-defined]
        # the interval of each point (the first or last one beyond the table)
        i = np.minimum(np.maximum(np.searchsorted(tab_s, s, side="right") - 1, 0), len(steps) - 1)
        u = np.minimum(np.maximum(s - tab_s[i], 0.0), steps[i])
        inside = cumulative[i] + tab_k[i] * u + 0.5 * slopes[i] * u**2
        beyond = np.maximum(s - tab_s[-1], 0.0) * tab_k[-1]
        before = np.minimum(s - tab_s[0], 0.0) * tab_k[0]
        return inside + beyond + before

    def angle(self, s: ArrayLike) -> FloatArray:
        r""":math:`\int_0^S \kappa_0\,dS` (rad), exact for the interpolant."""
        s = np.asarray(s, dtype=float)
        base: FloatArray = self._angle_at_base  # type: ignore[attr-defined]
        return self._raw_angle(s) - base

    def derivative_bound(self, length: float) -> float:
        bound: float = self._slope_bound  # type: ignore[attr-defined]
        return bound

    def scaled(self, factor: float) -> TabulatedCurvature:
        return TabulatedCurvature(self.arc_length * factor, self.values / factor)

    def to_dict(self) -> dict:
        return {
            "shape": "table",
            "arc_length_mm": [float(v) for v in self.arc_length],
            "curvature_per_mm": [float(v) for v in self.values],
        }


# --------------------------------------------------------------------------- the carrier
@dataclass(frozen=True)
class CarrierGeometry:
    """The geometry of a fluidic bending actuator (docs/model.md).

    Parameters
    ----------
    length
        Length ``L`` of the carrier along the fibre (mm).
    cavity_radius
        Cavity radius ``ri`` (mm).
    fibre_offset
        Distance ``h`` of the fibre from the rod's axis (mm); ``ri < h < r(S)``.
    outer_radius
        Outer-radius profile ``r(S)`` (mm), e.g. :class:`ConicalProfile`.
    intrinsic_curvature
        Unpressurised curvature ``kappa0(S)`` (1/mm, positive turning left).
    kind
        ``"straight"`` (fibre on the side that becomes concave; pressure curls) or
        ``"curved"`` (fibre on the convex side of the pre-curve; pressure straightens).
    rigid_segments
        ``(start, end)`` pairs of material coordinates (mm) of rigid parts (electrode
        contacts): there the curvature stays ``kappa0``.
    min_wall_thickness
        Smallest admissible ``r - ri`` (mm).
    """

    length: float
    cavity_radius: float
    fibre_offset: float
    outer_radius: RadiusProfile
    intrinsic_curvature: CurvatureLaw = field(default_factory=ZeroCurvature)
    kind: Kind = "straight"
    rigid_segments: tuple[tuple[float, float], ...] = ()
    min_wall_thickness: float = 0.0

    def __post_init__(self) -> None:
        for name in ("length", "cavity_radius", "fibre_offset", "min_wall_thickness"):
            object.__setattr__(self, name, as_internal(getattr(self, name), "length", name))
        object.__setattr__(
            self, "rigid_segments", tuple((float(a), float(b)) for a, b in self.rigid_segments)
        )
        self._validate()

    # ------------------------------------------------------------------ validation
    def _validate(self) -> None:
        for name in ("length", "cavity_radius", "fibre_offset", "min_wall_thickness"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or not math.isfinite(value):
                raise DesignError(f"{name}: {value!r} is not a finite number")
        for name in ("length", "cavity_radius", "fibre_offset"):
            if getattr(self, name) <= 0:
                raise DesignError(f"{name}: {getattr(self, name):g} mm; expected a positive length")
        if self.length > MAX_LENGTH:
            raise DesignError(
                f"length: {self.length:g} mm; fluidrod's rods are at most {MAX_LENGTH:g} mm long"
            )
        if self.min_wall_thickness < 0:
            raise DesignError(f"min_wall_thickness: {self.min_wall_thickness:g} mm; expected >= 0")
        if self.kind not in ("straight", "curved"):
            raise DesignError(f"kind: {self.kind!r}; expected 'straight' or 'curved'")
        if abs(self.outer_radius.length - self.length) > 1e-9 * self.length:
            raise DesignError(
                f"outer_radius: the profile is {self.outer_radius.length:g} mm long but "
                f"length is {self.length:g} mm"
            )
        ri, h = self.cavity_radius, self.fibre_offset
        if not h > ri:
            raise DesignError(
                f"fibre_offset: {h:g} mm is not larger than cavity_radius = {ri:g} mm; "
                "the fibre must lie in the wall (ri < h < r)"
            )
        s = self.sample_points(513)
        r = self.outer_radius.radius(s)
        # (scalar tests of the extremes first: the element that fails is looked up only
        # when one does; nan propagates into both)
        r_min, r_max = float(r.min()), float(r.max())
        if not (math.isfinite(r_min) and math.isfinite(r_max)):
            raise DesignError("outer_radius: the profile has non-finite values")
        if self.length > MAX_SLENDERNESS * r_max:
            raise DesignError(
                f"length: {self.length:g} mm is more than {MAX_SLENDERNESS:g} times the outer "
                f"radius ({r_max:.4g} mm); not a rod this model is for"
            )
        if r_min <= h or r_min - ri < self.min_wall_thickness - 1e-12:
            for test, what in (
                (r <= 0, "is not positive"),
                (r <= h, f"is not larger than fibre_offset = {h:g} mm (fibre outside the wall)"),
                (
                    r - ri < self.min_wall_thickness - 1e-12,
                    "leaves a wall thinner than min_wall_thickness = "
                    f"{self.min_wall_thickness:g} mm",
                ),
            ):
                if np.any(test):
                    i = int(np.argmax(test))
                    raise DesignError(
                        f"outer_radius: {r[i]:.4g} mm at s = {s[i]:.4g} mm from the base {what}"
                    )
        k = self.intrinsic_curvature.curvature(s)
        # a thin rod: its section must not overlap itself where it is curved (the outer
        # surface on the concave side lies at r + h from the fibre at most)
        reach = np.abs(k) * (r + h)
        largest = float(reach.max())
        if not math.isfinite(largest):
            raise DesignError("intrinsic_curvature: non-finite values")
        if largest >= 1.0:
            i = int(np.argmax(reach))
            raise DesignError(
                f"intrinsic_curvature: {k[i]:.4g} 1/mm at s = {s[i]:.4g} mm from the base is a "
                f"radius of curvature of {1 / abs(k[i]):.4g} mm, inside the rod's section "
                f"(r + h = {r[i] + h:.4g} mm): curvature x (r + h) must stay below 1"
            )
        for a, b in self.rigid_segments:
            if not (0.0 <= a < b <= self.length):
                raise DesignError(
                    f"rigid_segments: ({a:g}, {b:g}) mm; expected 0 <= start < end <= length"
                )

    # ------------------------------------------------------------------ properties
    @property
    def fibre_side(self) -> float:
        """Sign of the pressure's curvature increment: +1 straight, −1 curved."""
        return 1.0 if self.kind == "straight" else -1.0

    @property
    def is_conical(self) -> bool:
        return isinstance(self.outer_radius, ConicalProfile)

    def sample_points(self, count: int) -> FloatArray:
        """Material coordinates (mm): ``count`` uniform points plus profile breakpoints."""
        s = np.linspace(0.0, self.length, count)
        extra = np.concatenate(
            [self.outer_radius.breakpoints(), *(np.array(seg) for seg in self.rigid_segments)]
        )
        extra = np.clip(extra, 0.0, self.length)
        # (a cone's breakpoints are its ends, which the uniform points hold already)
        inside = extra[(extra > 0.0) & (extra < self.length)]
        if count >= 2 and not inside.size:
            return s
        return np.unique(np.concatenate([s, extra]))

    def radius(self, s: ArrayLike) -> FloatArray:
        """Outer radius (mm) at material coordinate ``s`` (mm from the base)."""
        return self.outer_radius.radius(s)

    def second_moment(self, s: ArrayLike) -> FloatArray:
        """``I3(S)`` about the fibre (mm⁴, paper Eq. 8)."""
        return second_moment_of_area(self.radius(s), self.cavity_radius, self.fibre_offset)

    def pressure_moment(self, pressure: ArrayLike):
        """``h p pi ri^2`` (N·mm) for pressure in MPa."""
        return pressure_moment(pressure, self.cavity_radius, self.fibre_offset)

    def rigid_mask(self, s: ArrayLike) -> NDArray[np.bool_]:
        """True where material coordinate ``s`` (mm) lies inside a rigid segment."""
        s = np.asarray(s, dtype=float)
        mask = np.zeros(s.shape, dtype=bool)
        for a, b in self.rigid_segments:
            mask |= (s > a) & (s < b)
        return mask

    def scaled(self, factor: float) -> CarrierGeometry:
        """The geometrically similar carrier, all lengths times ``factor`` (docs/model.md, scaling)."""
        if not (factor > 0 and math.isfinite(factor)):
            raise DesignError(f"factor: {factor!r}; expected a positive finite number")
        return CarrierGeometry(
            length=self.length * factor,
            cavity_radius=self.cavity_radius * factor,
            fibre_offset=self.fibre_offset * factor,
            outer_radius=self.outer_radius.scaled(factor),
            intrinsic_curvature=self.intrinsic_curvature.scaled(factor),
            kind=self.kind,
            rigid_segments=tuple((a * factor, b * factor) for a, b in self.rigid_segments),
            min_wall_thickness=self.min_wall_thickness * factor,
        )
