r"""Synthesis: the outer-radius profile that makes a carrier take a target shape (docs/model.md, synthesis).

Solving the curvature equation of the rod model for the outer radius at every point gives
(paper Eq. 6)

.. math:: r(S) = \sqrt{\sqrt{\frac{4 h p r_i^2}{|\kappa_{0D}(S)|\,E}
          + (r_i^2 + 2h^2)^2} - 2h^2}

* straight carrier (``kappa0 = 0``): at ``p`` it takes the target shape;
* curved carrier (``kappa0 = kappa0D``): unpressurised it rests in the target, at ``p``
  it is straight.

The exact profile is approximated for moulding by a cone fitted to the radius (the
paper's least squares), by a cone that minimises the **shape** error instead, and
optionally by a piecewise-linear (piecewise-conical) profile. Lengths in mm, pressure
and modulus in MPa, curvature in 1/mm.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import brentq, least_squares, leastsq

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import DesignError, InputError, UnreachableTargetError
from fluidrod.model.design import Design
from fluidrod.model.geometry import (
    CarrierGeometry,
    ConicalProfile,
    RadiusProfile,
    TabulatedCurvature,
    TabulatedProfile,
    ZeroCurvature,
)
from fluidrod.model.material import Material
from fluidrod.model.rod import ProfileFibre, shape
from fluidrod.numerics.curves import PlanarCurve, WallDistance
from fluidrod.units import as_internal

__all__ = [
    "Approximation",
    "SynthesisResult",
    "exact_radius",
    "max_reachable_curvature",
    "straight_offset_for_gap",
    "synthesize",
]

FloatArray = NDArray[np.float64]


def exact_radius(
    target_curvature: ArrayLike,
    cavity_radius: float,
    fibre_offset: float,
    pressure: float,
    modulus: float,
) -> FloatArray:
    """Outer radius (mm) that gives the curvature ``target_curvature`` (1/mm) at
    ``pressure`` (MPa) with the modulus ``modulus`` (MPa) (paper Eq. 6).

    The curvature is that of the pressure's bending, towards the fibre: it must be
    positive. A zero or negative curvature (a straight target, or one turning the other
    way, which no pressure can give) is refused, never passed through ``abs()``.

    Raises
    ------
    UnreachableTargetError
        Some curvature is not positive (the message says which and its value).
    """
    k = np.asarray(target_curvature, dtype=float)
    if not np.all(np.isfinite(k)):
        raise InputError("target_curvature: expected finite numbers (1/mm)")
    if np.any(k <= 0):
        i = int(np.argmin(k))
        raise UnreachableTargetError(
            f"target unreachable: curvature {k.flat[i]:.4g} 1/mm (value {i + 1}) is not "
            "positive; pressure bends the carrier towards its fibre only, so Eq. 6 has no "
            "radius for a straight target or one that turns the other way"
        )
    ri, h = cavity_radius, fibre_offset
    with np.errstate(divide="ignore"):
        inner = 4.0 * h * pressure * ri**2 / (k * modulus) + (ri**2 + 2.0 * h**2) ** 2
    return np.sqrt(np.sqrt(inner) - 2.0 * h**2)


def max_reachable_curvature(
    cavity_radius: float,
    fibre_offset: float,
    pressure: float,
    modulus: float,
    min_radius: float | None = None,
) -> float:
    """Largest curvature (1/mm) reachable with an outer radius above ``min_radius`` (default ``h``).

    From Eq. 6, ``r > r_min`` iff ``|kappa| < 4 h p ri^2 / (E ((r_min^2 + 2h^2)^2 - (ri^2 + 2h^2)^2))``.
    """
    ri, h = cavity_radius, fibre_offset
    rmin = h if min_radius is None else max(min_radius, h)
    denom = (rmin**2 + 2 * h**2) ** 2 - (ri**2 + 2 * h**2) ** 2
    return 4.0 * h * pressure * ri**2 / (modulus * denom)


@dataclass(frozen=True)
class Approximation:
    """A design with its shape error against the target.

    Attributes
    ----------
    label : str
        ``"exact"``, ``"cone-least-squares"``, ``"cone-shape-optimal"``, ``"piecewise-N"``.
    design : Design
    deviation_design_mm : float
        Largest distance (mm) of the fibre at the design pressure from where it should
        be (the target for a straight carrier, the straight line for a curved one).
    deviation_rest_mm : float
        Largest distance (mm) of the unpressurised fibre from the target (curved carrier;
        0 for a straight carrier, which should be straight then and is).
    parameters : dict
    """

    label: str
    design: Design
    deviation_design_mm: float
    deviation_rest_mm: float
    parameters: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        length = self.design.length
        return {
            "label": self.label,
            "parameters": self.parameters,
            "deviation_at_design_pressure_mm": self.deviation_design_mm,
            "deviation_at_design_pressure_percent_of_L": 100 * self.deviation_design_mm / length,
            "deviation_unpressurised_mm": self.deviation_rest_mm,
            "deviation_unpressurised_percent_of_L": 100 * self.deviation_rest_mm / length,
        }


@dataclass(frozen=True)
class SynthesisResult:
    """Result of :func:`synthesize`.

    Attributes
    ----------
    kind : str
    target : PlanarCurve
        The fibre's target curve (mm), from the clamp.
    arc_length, exact_radius, target_curvature : ndarray
        The exact profile ``r(S)`` (mm) on its grid (mm from the base) with ``kappa0D``.
    approximations : tuple of Approximation
        ``exact`` first, then the mouldable ones.
    warnings : tuple of str
        Realisability flags (e.g. radii outside the manufacturable range), with where.
    pressure, cavity_radius, fibre_offset, offset : float
    """

    kind: str
    target: PlanarCurve
    arc_length: FloatArray
    exact_radius: FloatArray
    target_curvature: FloatArray
    approximations: tuple[Approximation, ...]
    warnings: tuple[str, ...]
    pressure: float
    cavity_radius: float
    fibre_offset: float
    offset: float

    def get(self, label: str) -> Approximation:
        for a in self.approximations:
            if a.label == label:
                return a
        raise KeyError(label)

    @property
    def exact(self) -> Design:
        return self.get("exact").design

    @property
    def cone(self) -> Design:
        return self.get("cone-least-squares").design

    @property
    def best_cone(self) -> Design:
        return self.get("cone-shape-optimal").design

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "design_pressure_bar": self.pressure * 10,
            "cavity_radius_mm": self.cavity_radius,
            "fibre_offset_mm": self.fibre_offset,
            "target_offset_mm": self.offset,
            "exact_profile": {
                "arc_length_mm": self.arc_length.tolist(),
                "radius_mm": self.exact_radius.tolist(),
                "target_curvature_per_mm": self.target_curvature.tolist(),
            },
            "approximations": [a.to_dict() for a in self.approximations],
            "warnings": list(self.warnings),
        }


def _shape_deviation(design: Design, dist: WallDistance, pressure: float) -> tuple[float, float]:
    """(at design pressure, unpressurised) largest fibre deviations (mm) from the target
    whose distance is ``dist`` and from the straight line."""
    g = design.geometry
    sh = shape(g, design.material, [0.0, pressure], tolerance=1e-6)
    # a straight carrier is on the target at p and straight at 0; a curved one the reverse
    on_target = 1 if g.kind == "straight" else 0
    fibre = np.stack([sh.x[on_target], sh.y[on_target]], axis=-1)
    to_target = float(np.abs(dist(fibre)[0]).max())
    to_straight = float(np.abs(sh.y[1 - on_target]).max())
    if g.kind == "straight":
        return to_target, to_straight
    return to_straight, to_target


def _shape_residuals(
    fibre_of: ProfileFibre, profile: RadiusProfile, kind: str, dist: WallDistance | None
) -> FloatArray:
    """The fibre's deviations (mm) at the design pressure from its aim: from the target
    (straight carrier; ``dist`` its distance) or from the straight line (curved carrier)."""
    x, y = fibre_of(profile)
    if kind == "straight":
        assert dist is not None
        return dist(np.stack([x, y], axis=-1))[0]
    return y


def synthesize(
    anatomy: Anatomy,
    *,
    kind: str,
    pressure: float,
    cavity_radius: float,
    fibre_offset: float,
    offset: float,
    material: Material,
    length: float,
    scale: float | None = None,
    min_wall_thickness: float = 0.0,
    radius_range: tuple[float, float] | None = None,
    segments: int = 0,
    name: str = "synthesized",
    points: int = 401,
    deviations: bool = True,
) -> SynthesisResult:
    """Synthesise a carrier for a target (docs/model.md, synthesis).

    Parameters
    ----------
    anatomy
        Gives the target (its inner wall, brought to ``scale``).
    kind
        ``"straight"`` or ``"curved"``.
    pressure
        Design pressure (MPa).
    cavity_radius, fibre_offset
        ``ri`` and ``h`` (mm).
    offset
        ``a``: fibre to inner wall (mm).
    material
        ``E`` or ``E(p)`` (evaluated at the design pressure).
    length
        Carrier length ``L`` (mm).
    scale
        Model scale of the carrier (the anatomy is brought to it); default the anatomy's.
    min_wall_thickness
        Smallest ``r - ri`` allowed (mm).
    radius_range
        Manufacturable ``(min, max)`` outer radius (mm); radii outside are flagged.
    segments
        If > 1, also a piecewise-conical approximation with this many segments (at
        most 200).
    points
        Points of the exact profile (16-100,000).
    deviations
        Compute each approximation's shape error (two shapes each); without, they are
        nan (for searches that only need the designs).

    Raises
    ------
    UnreachableTargetError
        The target needs ``r <= h`` (or a wall thinner than the minimum) somewhere; the
        message says where and by how much.
    """
    if kind not in ("straight", "curved"):
        raise InputError(f"kind: {kind!r}; expected 'straight' or 'curved'")
    pressure = float(as_internal(pressure, "pressure", "pressure"))
    cavity_radius = float(as_internal(cavity_radius, "length", "cavity_radius"))
    fibre_offset = float(as_internal(fibre_offset, "length", "fibre_offset"))
    offset = float(as_internal(offset, "length", "offset"))
    length = float(as_internal(length, "length", "length"))
    min_wall_thickness = float(as_internal(min_wall_thickness, "length", "min_wall_thickness"))
    for label, value in (
        ("pressure", pressure),
        ("cavity_radius", cavity_radius),
        ("fibre_offset", fibre_offset),
        ("length", length),
    ):
        if not (value > 0 and math.isfinite(value)):
            raise InputError(f"{label}: {value!r}; expected a positive number")
    if not fibre_offset > cavity_radius:
        raise InputError(
            f"fibre_offset: {fibre_offset:g} mm must exceed cavity_radius {cavity_radius:g} mm"
        )
    if isinstance(segments, bool) or not isinstance(segments, int) or not 0 <= segments <= 200:
        raise InputError(f"segments: {segments!r}; expected 0 (none) or 2-200")
    if segments == 1:
        raise InputError("segments: 1 is the cone itself; expected 0 (none) or 2-200")
    if isinstance(points, bool) or not isinstance(points, int) or not 16 <= points <= 100_000:
        raise InputError(f"points: {points!r}; expected 16-100000")
    if radius_range is not None:
        lo_r, hi_r = radius_range
        if not (math.isfinite(lo_r) and math.isfinite(hi_r) and 0 <= lo_r < hi_r):
            raise InputError(
                f"radius_range: {lo_r:g}, {hi_r:g} mm; expected MIN < MAX, both finite and >= 0"
            )
    if not (math.isfinite(min_wall_thickness) and min_wall_thickness >= 0):
        raise InputError(f"min_wall_thickness: {min_wall_thickness!r} mm; expected >= 0")
    if not (math.isfinite(offset) and offset >= 0):
        raise InputError(f"offset: {offset!r} mm; expected a non-negative length")
    scale = anatomy.scale if scale is None else scale
    anatomy = anatomy.at_scale(scale)
    if offset > 0:  # (0: the inner wall itself, a target for tests)
        anatomy.check_offset(offset)
    target = _clamp_frame(anatomy.fibre_target(offset))
    if target.length < length * (1 - 1e-9):
        raise InputError(
            f"length: the target curve is {target.length:.4g} mm long at this scale, "
            f"shorter than the carrier ({length:g} mm)"
        )
    s = np.linspace(0.0, length, points)
    modulus = float(material.modulus(np.array([pressure]))[0])
    kappa, r = _profile(target, s, cavity_radius, fibre_offset, pressure, modulus)
    _check_reachable(
        s, r, kappa, cavity_radius, fibre_offset, pressure, modulus, min_wall_thickness
    )
    warnings: list[str] = []
    if radius_range is not None:
        lo, hi = radius_range
        for test, what, bound in ((r < lo, "below", lo), (r > hi, "above", hi)):
            if np.any(test):
                i = int(np.argmax(np.abs(r - bound) * test))
                warnings.append(
                    f"outer radius {r[i]:.4g} mm at s = {s[i]:.4g} mm from the base is {what} "
                    f"the manufacturable range by {abs(r[i] - bound):.3g} mm"
                )
    kappa0 = TabulatedCurvature(target.s, target.curvature) if kind == "curved" else ZeroCurvature()

    def make(profile, label: str) -> Design:
        try:
            geometry = CarrierGeometry(
                length=length,
                cavity_radius=cavity_radius,
                fibre_offset=fibre_offset,
                outer_radius=profile,
                intrinsic_curvature=kappa0,
                kind=kind,  # type: ignore[arg-type]
                min_wall_thickness=min_wall_thickness,
            )
        except DesignError as exc:  # the profile the target needs is no valid carrier
            raise UnreachableTargetError(f"target unreachable ({label} profile): {exc}") from exc
        return Design(
            name=name if label == "exact" else f"{name}-{label}",
            geometry=geometry,
            material=material,
            scale=scale,
            design_pressure=pressure,
            target_offset=offset,
            anatomy=anatomy.name,
            description=f"{kind} carrier synthesised for {anatomy.name} at "
            f"{pressure * 10:g} bar ({label})",
        )

    approximations = []
    # the target's distance: the straight carrier's residuals and the shape errors
    dist = (
        WallDistance(target.extended(0.0, after=length), free_side=1.0)
        if kind == "straight" or deviations
        else None
    )

    def _deviation(
        design: Design, dist: WallDistance | None, pressure: float
    ) -> tuple[float, float]:
        if dist is None or not deviations:
            return math.nan, math.nan
        return _shape_deviation(design, dist, pressure)

    exact = make(TabulatedProfile(s, r), "exact")
    approximations.append(
        Approximation("exact", exact, *_deviation(exact, dist, pressure), {"points": points})
    )
    # the paper's cone: least squares on the radius, r(S) = r2 + (r1 - r2) S / L
    r1, r2 = _least_squares_cone(s, r)
    cone = make(ConicalProfile(r1, r2, length), "cone-least-squares")
    approximations.append(
        Approximation(
            "cone-least-squares",
            cone,
            *_deviation(cone, dist, pressure),
            {"tip_radius_mm": r1, "base_radius_mm": r2},
        )
    )
    # the cone that minimises the shape error at the design pressure; every radius
    # within the bounds gives a valid carrier (r > h, wall no thinner than the minimum)
    fibre_of = ProfileFibre(cone.geometry, material, pressure, intervals=199)
    smallest = max(fibre_offset * (1 + 1e-6), cavity_radius + min_wall_thickness)
    start = np.array([r1, r2])
    best = _fit_radii(
        lambda q: _shape_residuals(fibre_of, ConicalProfile(q[0], q[1], length), kind, dist),
        np.maximum(start, smallest),
        smallest,
    )
    optimal = make(ConicalProfile(float(best[0]), float(best[1]), length), "cone-shape-optimal")
    approximations.append(
        Approximation(
            "cone-shape-optimal",
            optimal,
            *_deviation(optimal, dist, pressure),
            {"tip_radius_mm": float(best[0]), "base_radius_mm": float(best[1])},
        )
    )
    if segments > 1:
        knots = np.linspace(0.0, length, segments + 1)
        basis = np.stack(
            [np.interp(s, knots, np.eye(segments + 1)[j]) for j in range(segments + 1)], axis=1
        )
        radii, *_ = np.linalg.lstsq(basis, r, rcond=None)

        fit = _fit_radii(
            lambda q: _shape_residuals(fibre_of, TabulatedProfile(knots, q), kind, dist),
            np.maximum(radii, smallest),
            smallest,
        )
        piece = make(TabulatedProfile(knots, fit), f"piecewise-{segments}")
        approximations.append(
            Approximation(
                f"piecewise-{segments}",
                piece,
                *_deviation(piece, dist, pressure),
                {"knots_mm": knots.tolist(), "radius_mm": fit.tolist()},
            )
        )
    return SynthesisResult(
        kind=kind,
        target=target,
        arc_length=s,
        exact_radius=r,
        target_curvature=kappa,
        approximations=tuple(approximations),
        warnings=tuple(warnings),
        pressure=pressure,
        cavity_radius=cavity_radius,
        fibre_offset=fibre_offset,
        offset=offset,
    )


def _fit_radii(
    residuals: Callable[[FloatArray], FloatArray], start: FloatArray, smallest: float
) -> FloatArray:
    """Radii (mm) that minimise the sum of the squared ``residuals`` (mm), none below
    ``smallest`` (mm), from ``start``.

    MINPACK's Levenberg-Marquardt (:func:`scipy.optimize.leastsq`), which has no bounds
    but a quarter of the bounded trust-region method's overhead, when its optimum keeps
    every radius above ``smallest`` (the usual case); else the bounded trust-region
    least squares (:func:`scipy.optimize.least_squares`). Both stop at relative changes
    of about 1e-8.
    """
    scale = 0.1 * np.asarray(start, dtype=float)
    # a trial step may take a radius inside the cavity: nan residuals, then rejected (or
    # a profile that refuses non-finite radii: then the bounded method)
    try:
        with np.errstate(invalid="ignore", divide="ignore"):
            found, _, _, _, status = leastsq(residuals, start, diag=1.0 / scale, full_output=True)
    except DesignError:
        status = 0
    if status in (1, 2, 3, 4) and np.all(np.isfinite(found)) and np.all(found > smallest):
        return np.asarray(found, dtype=float)
    fit = least_squares(residuals, start, x_scale=scale, bounds=(smallest, np.inf))
    return np.asarray(fit.x, dtype=float)


def _profile(
    target: PlanarCurve, s: FloatArray, ri: float, h: float, pressure: float, modulus: float
) -> tuple[FloatArray, FloatArray]:
    """Target curvature (1/mm) and exact radius (mm, Eq. 6) at material coordinates ``s``.

    Raises UnreachableTargetError where the target's curvature is not positive (a
    straight stretch, or one that turns the other way), with the arc-length range."""
    kappa = np.interp(s, target.s, target.curvature)
    bad = kappa <= 0.0
    if np.any(bad):
        where = np.flatnonzero(bad)
        raise UnreachableTargetError(
            f"target unreachable: the fibre target's curvature is not positive from "
            f"s = {s[where[0]]:.4g} to {s[where[-1]]:.4g} mm from the base (lowest "
            f"{kappa.min():.4g} 1/mm at s = {s[int(np.argmin(kappa))]:.4g} mm); pressure "
            "bends towards the fibre only, so Eq. 6 has no radius there. Check the wall "
            "(its fit, its straight entry) or shorten the carrier"
        )
    return kappa, exact_radius(kappa, ri, h, pressure, modulus)


def _least_squares_cone(s: FloatArray, radius: FloatArray) -> tuple[float, float]:
    """Tip and base radius (mm) of the line fitted to ``radius`` over ``s`` (the paper's cone)."""
    # (the normal equations of the line, centred: polyfit's result to rounding)
    ds = s - s.mean()
    slope = float(ds @ (radius - radius.mean()) / (ds @ ds))
    base = float(radius.mean() - slope * s.mean())
    return base + slope * float(s[-1]), base


def _clamp_frame(target: PlanarCurve) -> PlanarCurve:
    """The target moved so that it starts at the origin (the clamp) along +x."""
    rotation = -float(target.theta[0])
    moved = target.transformed(rotation, (0.0, 0.0))
    return moved.transformed(0.0, (-float(moved.x[0]), -float(moved.y[0])))


def _check_reachable(
    s: FloatArray,
    r: FloatArray,
    kappa: FloatArray,
    ri: float,
    h: float,
    p: float,
    e: float,
    min_wall: float,
) -> None:
    bad = r <= h
    if np.any(bad):
        i = int(np.argmin(r - h))
        kmax = max_reachable_curvature(ri, h, p, e)
        raise UnreachableTargetError(
            f"target unreachable: at s = {s[i]:.4g} mm from the base the target curvature "
            f"{abs(kappa[i]):.4g} 1/mm needs an outer radius of {r[i]:.4g} mm, "
            f"{h - r[i]:.3g} mm inside the fibre offset h = {h:g} mm (fibre outside the "
            f"wall); with ri = {ri:g} mm and {p * 10:g} bar the largest reachable curvature is "
            f"{kmax:.4g} 1/mm ({int(bad.sum())} of {len(s)} points fail). Raise the pressure, "
            "lower h or enlarge the cavity"
        )
    thin = r - ri < min_wall
    if np.any(thin):
        i = int(np.argmin(r - ri))
        raise UnreachableTargetError(
            f"target unreachable: at s = {s[i]:.4g} mm from the base the wall would be "
            f"{r[i] - ri:.4g} mm thick, {min_wall - (r[i] - ri):.3g} mm below the minimum "
            f"{min_wall:g} mm"
        )


def straight_offset_for_gap(
    anatomy: Anatomy,
    gap: float,
    *,
    pressure: float,
    cavity_radius: float,
    fibre_offset: float,
    material: Material,
    length: float,
    scale: float | None = None,
    points: int = 401,
) -> float:
    """Offset ``a`` (mm) of a straight carrier whose base gap to the inner wall is ``gap`` (mm).

    For a straight carrier the fibre faces the inner wall, so the gap at the base is
    ``a - (r2 - h)``, with ``r2`` the base radius of the least-squares cone synthesised for
    that very ``a``. The equation ``a - r2(a) + h = gap`` is solved by Brent's method;
    each evaluation synthesises the exact profile on ``points`` points and fits the cone
    (docs/model.md, synthesis); use the same ``points`` as the synthesis that follows.
    """
    scale = anatomy.scale if scale is None else scale
    anat = anatomy.at_scale(scale)
    modulus = float(material.modulus(np.array([pressure]))[0])
    s = np.linspace(0.0, length, points)

    def residual(a: float) -> float:
        _, r = _profile(anat.fibre_target(a), s, cavity_radius, fibre_offset, pressure, modulus)
        _, r2 = _least_squares_cone(s, r)
        return a - r2 + fibre_offset - gap

    lo = max(gap, 0.0) + 1e-9
    hi = lo + 10.0 * length
    if residual(lo) > 0:
        raise InputError(f"gap: {gap:g} mm is too small for any offset")
    return float(brentq(residual, lo, hi, xtol=1e-10))
