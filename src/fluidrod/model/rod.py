r"""The rod model: large-deflection shape of a pressurised carrier (docs/model.md, rod model; docs/model.md, insertion).

With no load on the free part but the pressure on the cavity's end cap, the bending
moment about the fibre is constant (paper Eqs. 1, 7), so the curvature is explicit:

.. math:: \kappa(S, p) = \kappa_0(S) + \sigma\,\frac{p}{E(p)}\,
          \frac{4 h r_i^2}{r(S)^4 - r_i^4 + 4 h^2 (r(S)^2 - r_i^2)}
          \qquad\text{(paper Eqs. 2, 11)}

with :math:`\sigma = \pm 1` the fibre side (see :mod:`fluidrod.model.geometry`). The angle is
its integral (closed form for a cone, Simpson quadrature otherwise) and the coordinates
are a quadrature of the angle (paper Eqs. 9-10): no ODE, no iteration.

The **free length** ``Lf`` (docs/model.md, insertion) is the distal part of the carrier that has left the
stylet; it is clamped at its proximal end. The free coordinate ``s`` runs from the clamp
(``s = 0``) to the tip (``s = Lf``) and meets the material coordinate at
``S = L - Lf + s``. Units: mm, MPa, rad.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.errors import InputError
from fluidrod.model.geometry import (
    CarrierGeometry,
    ConicalProfile,
    RadiusProfile,
    pressure_curvature_coefficient,
)
from fluidrod.model.material import Material
from fluidrod.numerics.curves import integrate_tangent
from fluidrod.numerics.kernels import rod_outline
from fluidrod.units import BAR, as_internal

__all__ = [
    "FreePart",
    "ProfileFibre",
    "Shape",
    "conical_pressure_angle",
    "pressure_angle",
    "resolution",
    "resolutions",
    "shape",
]

FloatArray = NDArray[np.float64]


def conical_pressure_angle(
    s: ArrayLike,
    profile: ConicalProfile,
    cavity_radius: float,
    fibre_offset: float,
    shift: ArrayLike | None = None,
) -> FloatArray:
    r"""Closed-form :math:`G(S) = \int_0^S c(r(S'))\,dS'` for a conical rod (1, per p/E).

    With :math:`r` linear in :math:`S`, the denominator of the curvature factors as
    :math:`r^4 - r_i^4 + 4h^2(r^2 - r_i^2) = (r^2 - r_i^2)(r^2 + b^2)` with
    :math:`b^2 = r_i^2 + 4h^2`, and partial fractions give

    .. math:: G(S) = \frac{F(r(S)) - F(r(0))}{dr/dS},\qquad
        F(r) = \frac{4 h r_i^2}{2 r_i^2 + 4 h^2}\left[\frac{1}{2 r_i}
        \ln\frac{r - r_i}{r + r_i} - \frac{1}{b}\arctan\frac{r}{b}\right]

    (the paper's Eq. 11 integrated; ``tests/test_rod.py`` checks it against quadrature).
    The pressure part of the angle is :math:`\sigma\,(p/E)\,G`. With ``shift`` (K,) mm,
    ``G`` (K, N) of the cones moved out by each (a moulded radius ``r + d``), in one pass.
    """
    s = np.asarray(s, dtype=float)
    ri, h = cavity_radius, fibre_offset
    b = math.sqrt(ri**2 + 4.0 * h**2)
    pre = 4.0 * h * ri**2 / (2.0 * ri**2 + 4.0 * h**2)

    def antiderivative(r: FloatArray) -> FloatArray:
        return pre * (np.log((r - ri) / (r + ri)) / (2.0 * ri) - np.arctan(r / b) / b)

    slope = profile.slope
    d = 0.0 if shift is None else np.asarray(shift, dtype=float)[:, None]
    r0 = profile.base_radius + d
    r = profile.radius(s) + d
    if abs(slope) * profile.length < 1e-6 * profile.base_radius:
        # A (nearly) uniform rod: the divided difference would cancel; use Simpson,
        # which for c(r) smooth over a tiny radius change is exact to rounding.
        mid = profile.radius(0.5 * s) + d
        return (
            s
            / 6.0
            * (
                pressure_curvature_coefficient(r0, ri, h)
                + 4.0 * pressure_curvature_coefficient(mid, ri, h)
                + pressure_curvature_coefficient(r, ri, h)
            )
        )
    return (antiderivative(r) - antiderivative(np.asarray(r0))) / slope


def pressure_angle(
    geometry: CarrierGeometry,
    s: ArrayLike,
    profile: RadiusProfile | None = None,
    shift: ArrayLike | None = None,
) -> FloatArray:
    r"""``G(S)``: integral of the pressure curvature per unit ``p/E`` from the base (rad·MPa/MPa).

    Closed form for a conical profile, composite Simpson on the given points otherwise
    (then ``s`` must be increasing and start at 0). Rigid segments contribute nothing.
    ``profile`` (mm over mm) replaces the geometry's outer radius if given; it is not
    validated (it must keep ``r > h``). ``shift`` (K,) mm, for a conical profile: ``G``
    (K, N) of the profile moved out by each (:func:`conical_pressure_angle`).
    """
    s = np.asarray(s, dtype=float)
    ri, h = geometry.cavity_radius, geometry.fibre_offset
    outer = geometry.outer_radius if profile is None else profile
    if isinstance(outer, ConicalProfile):
        cone = outer

        def integral(u: FloatArray) -> FloatArray:
            return conical_pressure_angle(u, cone, ri, h, shift)
    elif shift is not None:
        raise ValueError("pressure_angle: shift needs a conical profile")
    else:
        rigid_ends = [np.array(segment) for segment in geometry.rigid_segments]
        samples = np.linspace(0.0, geometry.length, 2049)
        samples = np.concatenate([samples, outer.breakpoints(), *rigid_ends])
        samples = np.clip(samples, 0.0, geometry.length)

        def integral(u: FloatArray) -> FloatArray:
            grid = np.unique(np.concatenate([[0.0], samples, u.ravel()]))
            mid = 0.5 * (grid[1:] + grid[:-1])
            c = pressure_curvature_coefficient(outer.radius(grid), ri, h)
            cm = pressure_curvature_coefficient(outer.radius(mid), ri, h)
            steps = np.diff(grid) / 6.0 * (c[:-1] + 4.0 * cm + c[1:])
            cumulative = np.concatenate([[0.0], np.cumsum(steps)])
            return np.interp(u, grid, cumulative)

    total = integral(s)
    for a, b in geometry.rigid_segments:
        inside = integral(np.clip(s, a, b)) - integral(np.array(a))
        total = total - inside
    return total


def resolution(
    geometry: CarrierGeometry,
    material: Material,
    pressures: ArrayLike,
    free_length: float,
    tolerance: float,
) -> int:
    r"""Number of intervals for the shape quadrature to meet ``tolerance``.

    The tangent-angle rule of :func:`fluidrod.numerics.curves.integrate_tangent` is exact for
    arcs; its error per unit length is about :math:`\Delta s^2 |\kappa'|/12`. Sampling
    the contour for clearances adds a chord error :math:`\Delta s^2 |\kappa|/8`. The step
    is chosen so that both stay below ``tolerance`` (relative to ``free_length``), from
    the curvature and its slope on 257 points of the free part at the largest ``p/E``
    of ``pressures`` (MPa).
    """
    return resolutions(geometry, material, pressures, [free_length], tolerance)[0]


def resolutions(
    geometry: CarrierGeometry,
    material: Material,
    pressures: ArrayLike,
    free_lengths: Sequence[float],
    tolerance: float,
) -> list[int]:
    """:func:`resolution` for each of ``free_lengths`` (mm), in one pass."""
    p = np.atleast_1d(np.asarray(pressures, dtype=float))
    lf = np.asarray(free_lengths, dtype=float)
    # one row of 257 pilot points per free length (np.linspace's values along the rows,
    # without its overhead for array bounds)
    start = geometry.length - lf
    pilot = np.arange(257.0) * ((geometry.length - start) / 256.0)[:, None] + start[:, None]
    pilot[:, -1] = geometry.length
    c = pressure_curvature_coefficient(
        geometry.radius(pilot), geometry.cavity_radius, geometry.fibre_offset
    )
    ratio = np.max(np.abs(p / material.modulus(p))) if p.size else 0.0
    k0 = geometry.intrinsic_curvature.curvature(pilot)
    kappa_max = np.max(np.abs(k0), axis=-1) + ratio * np.max(c, axis=-1)
    # |dc/dS| by central differences on the uniform pilot (one-sided at its ends)
    h = pilot[:, 1] - pilot[:, 0]
    dc = np.maximum(
        np.max(np.abs(c[:, 2:] - c[:, :-2]), axis=-1) / (2.0 * h),
        np.maximum(np.abs(c[:, 1] - c[:, 0]), np.abs(c[:, -1] - c[:, -2])) / h,
    )
    slope_bound = geometry.intrinsic_curvature.derivative_bound(geometry.length)
    out = []
    for length, kappa, slope in zip(lf, kappa_max, slope_bound + ratio * dc, strict=True):
        steps = [float(length) / 16.0]
        if slope > 0:
            steps.append(math.sqrt(12.0 * tolerance / float(slope)))
        if kappa > 0:
            steps.append(math.sqrt(8.0 * tolerance * float(length) / float(kappa)))
        step = min(steps)
        out.append(int(min(max(math.ceil(float(length) / step), 16), 400_000)))
    return out


@dataclass(frozen=True, repr=False)
class Shape:
    """Shapes of a carrier's free part at one or more pressures.

    Arrays with a leading axis of length ``P`` hold one row per pressure.

    Attributes
    ----------
    pressures : ndarray (P,)
        Pressures (MPa).
    free_length : float
        Free length ``Lf`` (mm).
    s : ndarray (N,)
        Free coordinate from the clamp (mm).
    material_s : ndarray (N,)
        Material coordinate from the carrier's base (mm).
    x, y : ndarray (P, N)
        Fibre coordinates (mm).
    theta : ndarray (P, N)
        Tangent angle of the fibre (rad).
    curvature : ndarray (P, N)
        Curvature of the fibre (1/mm).
    radius : ndarray (N,)
        Outer radius (mm).
    fibre_offset : float
        ``h`` (mm).
    fibre_side : float
        +1 (straight carrier) or −1 (curved carrier).
    """

    pressures: FloatArray
    free_length: float
    s: FloatArray
    material_s: FloatArray
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    curvature: FloatArray
    radius: FloatArray
    fibre_offset: float
    fibre_side: float

    def __repr__(self) -> str:
        turns = ", ".join(f"{math.degrees(t):.0f}" for t in self.tip_angle[:8])
        more = ", ..." if len(self.pressures) > 8 else ""
        return (
            f"Shape({len(self.pressures)} pressures {self.pressures.min() / BAR:g}-"
            f"{self.pressures.max() / BAR:g} bar, free length {self.free_length:.4g} mm, "
            f"{self.x.shape[1]} points, tip angles [{turns}{more}]°)"
        )

    @property
    def tip(self) -> FloatArray:
        """Tip position of the fibre, ``(P, 2)`` (mm)."""
        return np.stack([self.x[:, -1], self.y[:, -1]], axis=-1)

    @property
    def tip_angle(self) -> FloatArray:
        """Tangent angle at the tip (rad), ``(P,)``."""
        return self.theta[:, -1]

    def fibre(self, index: int = 0) -> FloatArray:
        """Fibre points ``(N, 2)`` (mm) at pressure number ``index``."""
        return np.column_stack([self.x[index], self.y[index]])

    def axis(self, index: int = 0) -> FloatArray:
        """The rod's axis ``(N, 2)`` (mm) at pressure number ``index``: the fibre moved
        ``h`` away from its side, ``fibre - sigma h n`` (n the fibre's left normal)."""
        shift = self.fibre_side * self.fibre_offset
        theta = self.theta[index]
        return np.column_stack(
            [self.x[index] + shift * np.sin(theta), self.y[index] - shift * np.cos(theta)]
        )

    def sides(self) -> tuple[FloatArray, FloatArray]:
        """Outer contour of the rod in the plane, left and right side, each ``(P, N, 2)`` (mm).

        The axis lies at ``h`` from the fibre, away from the fibre side; the surface at
        ``r`` from the axis: left = fibre + (r − σh) n, right = fibre − (r + σh) n, with
        n the fibre's left normal.
        """
        n = self.x.shape[-1]
        both = self.outline(tip_points=0)
        return both[:, :n], both[:, n:][:, ::-1]

    def outline(self, tip_points: int = 5) -> FloatArray:
        """Closed outline ``(P, M, 2)`` (mm): left side base→tip, the tip face, right side back."""
        return rod_outline(
            self.x,
            self.y,
            self.theta,
            self.radius,
            self.fibre_offset,
            self.fibre_side,
            tip_points,
        )

    def to_dict(self, index: int | None = None) -> dict:
        """JSON-ready description of the shape at pressure number ``index``; of all the
        pressures (``{"free_length_mm", "shapes": [...]}``) if ``index`` is None."""
        if index is None:
            return {
                "free_length_mm": float(self.free_length),
                "shapes": [self.to_dict(i) for i in range(len(self.pressures))],
            }
        left, right = self.sides()
        return {
            "pressure_bar": float(self.pressures[index] * 10.0),
            "free_length_mm": float(self.free_length),
            "s_mm": self.s.tolist(),
            "material_s_mm": self.material_s.tolist(),
            "x_mm": self.x[index].tolist(),
            "y_mm": self.y[index].tolist(),
            "theta_rad": self.theta[index].tolist(),
            "curvature_per_mm": self.curvature[index].tolist(),
            "radius_mm": self.radius.tolist(),
            "left_contour_mm": left[index].tolist(),
            "right_contour_mm": right[index].tolist(),
            "tip_mm": self.tip[index].tolist(),
            "tip_angle_rad": float(self.tip_angle[index]),
        }

    def to_frame(self) -> Any:
        """One row per pressure and point of the fibre (pressure_bar, s_mm,
        material_s_mm, x_mm, y_mm, theta_rad, curvature_per_mm, radius_mm): a pandas
        DataFrame in long form."""
        from fluidrod.display import data_frame

        count, n = self.x.shape
        columns = {
            "pressure_bar": np.repeat(self.pressures / BAR, n),
            "s_mm": np.tile(self.s, count),
            "material_s_mm": np.tile(self.material_s, count),
            "x_mm": self.x.ravel(),
            "y_mm": self.y.ravel(),
            "theta_rad": self.theta.ravel(),
            "curvature_per_mm": self.curvature.ravel(),
            "radius_mm": np.tile(self.radius, count),
        }
        return data_frame(list(columns), columns=columns)


def shape(
    geometry: CarrierGeometry,
    material: Material,
    pressures: ArrayLike,
    free_length: float | None = None,
    *,
    tolerance: float = 1e-6,
    origin: tuple[float, float] = (0.0, 0.0),
    direction: float = 0.0,
    intervals: int | None = None,
) -> Shape:
    """Shape of the free part of a carrier at one or many pressures (docs/model.md, rod model; docs/model.md, insertion).

    Parameters
    ----------
    geometry
        The carrier.
    material
        Gives ``E(p)`` (MPa).
    pressures
        A pressure or an array of pressures (MPa, or a pint Quantity); evaluated in one
        vectorised pass.
    free_length
        Free length ``Lf`` (mm or a Quantity), ``0 < Lf <= L``; default the whole carrier.
    tolerance
        Target position accuracy relative to ``Lf``; sets the resolution.
    origin, direction
        Clamp position (mm) and clamp tangent angle (rad).
    intervals
        Force the number of quadrature intervals (for convergence studies).

    Returns
    -------
    Shape
    """
    p = np.atleast_1d(np.asarray(as_internal(pressures, "pressure", "pressures"), dtype=float))
    if p.ndim != 1 or not np.all(np.isfinite(p)):
        raise InputError("pressures: expected finite numbers (MPa)")
    if np.any(p < 0):
        raise InputError(f"pressure: {p.min() * 10:g} bar; expected >= 0")
    if p.size > 100_000:
        raise InputError(f"pressures: {p.size} values; at most 100000 in one call")
    length = geometry.length
    lf = length if free_length is None else float(as_internal(free_length, "length", "free_length"))
    if not (0.0 < lf <= length * (1 + 1e-12)):
        raise InputError(
            f"free_length: {lf:g} mm; expected 0 < free length <= carrier length {length:g} mm"
        )
    lf = min(lf, length)
    if not 0 < tolerance <= 0.1:
        raise InputError(
            f"tolerance: {tolerance!r}; expected > 0 and at most 0.1 (of the free length)"
        )
    n = intervals or resolution(geometry, material, p, lf, tolerance)
    return FreePart(geometry, material, lf, n, origin, direction, refine=intervals is None)(p)


class ProfileFibre:
    """A whole carrier's fibre at one pressure as a function of its outer-radius profile.

    The profile-independent arrays (the grid, the intrinsic angle, the load ratio) are
    computed once, so that a profile costs its pressure angle and one quadrature: the
    synthesis's shape fits evaluate many. The same arrays and steps as :func:`shape`
    with ``intervals`` given, so the same fibre.

    Parameters
    ----------
    geometry
        The carrier (all but its outer radius are used).
    material
        Gives ``E(p)`` (MPa).
    pressure
        ``p`` (MPa).
    intervals
        Number of uniform quadrature intervals over ``L``.
    """

    def __init__(
        self, geometry: CarrierGeometry, material: Material, pressure: float, intervals: int
    ) -> None:
        self.geometry = geometry
        #: material coordinate (mm)
        self.s = np.linspace(0.0, geometry.length, intervals + 1)
        a0 = geometry.intrinsic_curvature.angle(self.s)
        self.angle0 = a0 - a0[0]
        p = np.array([float(pressure)])
        self.load_ratio = float((geometry.fibre_side * p / material.modulus(p))[0])

    def __call__(self, profile: RadiusProfile) -> tuple[FloatArray, FloatArray]:
        """Fibre coordinates ``x, y`` (N,) (mm) of the carrier with outer radius ``profile``
        (mm over mm; not validated: it must keep ``r > h``)."""
        g = pressure_angle(self.geometry, self.s, profile)
        theta = self.angle0 + self.load_ratio * (g - g[0])
        x, y = integrate_tangent(self.s, theta[None, :])
        return x[0], y[0]


class FreePart:
    """The free part of a carrier with its pressure-independent arrays precomputed.

    Evaluating it at pressures costs one multiply-add and one quadrature per pressure;
    the insertion planner evaluates each step's free part at many pressures.

    Parameters
    ----------
    geometry, material
        The carrier.
    free_length
        ``Lf`` (mm).
    intervals
        Number of quadrature intervals (breakpoints of the profile and rigid segments
        are added when ``refine``).
    origin, direction
        Clamp position (mm) and tangent angle (rad).
    """

    def __init__(
        self,
        geometry: CarrierGeometry,
        material: Material,
        free_length: float,
        intervals: int,
        origin: tuple[float, float] = (0.0, 0.0),
        direction: float = 0.0,
        refine: bool = True,
    ) -> None:
        s = self._grid(geometry, free_length, intervals, refine)
        material_s = geometry.length - free_length + s
        arrays = self._profile_arrays(geometry, material_s)
        self._set(geometry, material, free_length, s, origin, direction, material_s, *arrays)

    @classmethod
    def of_lengths(
        cls,
        geometry: CarrierGeometry,
        material: Material,
        free_lengths: Sequence[float],
        intervals: Sequence[int],
        origin: tuple[float, float] = (0.0, 0.0),
        direction: float = 0.0,
    ) -> list[FreePart]:
        """Free parts of ``free_lengths`` (mm) with ``intervals`` each, their profile's
        arrays evaluated in one pass (the insertion planner's steps). For a conical
        profile each is the one :class:`FreePart` makes; for a tabulated one the
        pressure angle's Simpson grid holds all their points, so it agrees to rounding."""
        grids = [
            cls._grid(geometry, lf, n, True) for lf, n in zip(free_lengths, intervals, strict=True)
        ]
        material_s = np.concatenate(
            [geometry.length - lf + s for lf, s in zip(free_lengths, grids, strict=True)]
        )
        arrays = (material_s, *cls._profile_arrays(geometry, material_s))
        stops = np.cumsum([len(s) for s in grids]).tolist()
        parts = []
        for lf, s, start, stop in zip(free_lengths, grids, [0, *stops[:-1]], stops, strict=True):
            part = cls.__new__(cls)
            part._set(
                geometry, material, lf, s, origin, direction, *(a[start:stop] for a in arrays)
            )
            parts.append(part)
        return parts

    @staticmethod
    def _grid(
        geometry: CarrierGeometry, free_length: float, intervals: int, refine: bool
    ) -> FloatArray:
        """The free coordinate's nodes (mm): uniform, with the profile's breakpoints and
        the rigid segments' ends added when ``refine``."""
        length = geometry.length
        start = length - free_length
        s = np.linspace(0.0, free_length, intervals + 1)
        if not refine:
            return s
        ends = np.concatenate(
            [geometry.outer_radius.breakpoints(), np.ravel(geometry.rigid_segments)]
        )
        inner = ends[(ends > start) & (ends < length)] - start
        if inner.size:
            s = np.unique(np.concatenate([s, inner]))
        return s

    @staticmethod
    def _profile_arrays(
        geometry: CarrierGeometry, material_s: FloatArray
    ) -> tuple[FloatArray, ...]:
        """At material coordinates ``material_s`` (mm): the intrinsic angle (rad), the
        pressure angle per unit load ratio (rad), the pressure curvature per unit ratio
        outside rigid parts (1/mm), the intrinsic curvature (1/mm), the outer radius (mm)."""
        radius = geometry.radius(material_s)
        c = pressure_curvature_coefficient(radius, geometry.cavity_radius, geometry.fibre_offset)
        return (
            geometry.intrinsic_curvature.angle(material_s),
            pressure_angle(geometry, material_s),
            np.where(geometry.rigid_mask(material_s), 0.0, c),
            geometry.intrinsic_curvature.curvature(material_s),
            np.array(np.broadcast_to(radius, material_s.shape), dtype=float),
        )

    def _set(
        self,
        geometry: CarrierGeometry,
        material: Material,
        free_length: float,
        s: FloatArray,
        origin: tuple[float, float],
        direction: float,
        material_s: FloatArray,
        a0: FloatArray,
        g: FloatArray,
        curvature_per_load: FloatArray,
        curvature0: FloatArray,
        radius: FloatArray,
    ) -> None:
        self.geometry = geometry
        self.material = material
        self.free_length = free_length
        self.origin = origin
        self.s = s
        self.material_s = material_s
        self.angle0 = direction + a0 - a0[0]
        self.angle_per_load = g - g[0]
        self.curvature0 = curvature0
        self.curvature_per_load = curvature_per_load
        self.radius = radius

    def load_ratio(self, pressures: ArrayLike) -> FloatArray:
        """``σ p / E(p)`` (dimensionless) at ``pressures`` (MPa): the tangent angle is
        ``angle0 + ratio · angle_per_load`` (rad), σ the fibre side."""
        p = np.atleast_1d(np.asarray(pressures, dtype=float))
        ratio: FloatArray = self.geometry.fibre_side * p / self.material.modulus(p)
        return ratio

    def __call__(self, pressures: ArrayLike) -> Shape:
        """The shapes at ``pressures`` (MPa)."""
        p = np.atleast_1d(np.asarray(pressures, dtype=float))
        ratio = self.load_ratio(p)
        theta = self.angle0[None, :] + ratio[:, None] * self.angle_per_load[None, :]
        curvature = self.curvature0[None, :] + ratio[:, None] * self.curvature_per_load[None, :]
        x, y = integrate_tangent(self.s, theta, *self.origin)
        return Shape(
            pressures=p,
            free_length=self.free_length,
            s=self.s,
            material_s=self.material_s,
            x=x,
            y=y,
            theta=theta,
            curvature=curvature,
            radius=self.radius,
            fibre_offset=self.geometry.fibre_offset,
            fibre_side=self.geometry.fibre_side,
        )
