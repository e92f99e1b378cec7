r"""How likely a plan is to stay clear when the carrier, the pump or the anatomy are a
little off (docs/trial.md).

A plan is computed with nominal numbers; the real insertion differs. The robustness of
a plan is the probability, over random perturbations, that every step keeps the
required clearance from both walls at the plan's pressures (no re-planning), and the
distribution of its smallest margin. The perturbations, each Gaussian and independent:

* the modulus, relative (batch and cure): ``E (1 + e)``;
* the applied pressure, absolute (pump and gauge): ``p + q``, not below 0;
* the stylet's stop along the inner wall (mm): the stylet tip moved along the wall
  (straight back before the origin), the free part clamped there, tangent to it;
* the moulded outer radius (mm): ``r + d`` along the whole carrier (its outline and its
  stiffness: a thicker rod bends less), ``d`` not below nine tenths of the thinnest wall
  over the fibre and the cavity (a mould that thin makes no carrier);
* the walls (mm): each displaced along its normal (towards the lumen for ``w > 0``) by a
  smooth random field of the direction seen from the cochlea's centre (the mean of the
  inner wall's points), ``w(phi) = sd * (sum of cos/sin of k phi,
  k = 0..3, with N(0, 1) weights) / 2`` (so its SD is ``sd`` at every angle), the inner
  and the outer wall independently.

Lengths are at 1:1 and scaled to the plan's scale. The defaults follow the lab's tolerances: 10 %
(modulus), 0.1 bar (the upper end of 0.05-0.1 bar), 0.5 mm (stylet), 0.03 mm (the
middle of 0.02-0.05 mm for the radius), 0.1 mm (the walls: the paper's fit tolerance).

Evaluation is vectorised over the perturbations: each step's free part at all of them
in one pass (its shape is linear in the load ratio ``sigma p / E``), the walls' signed
distance from the planner's tables; exactly for every perturbation whose smallest
tabulated clearance is within the tables' error of the required one or below it, or
beyond the tables' band. A wall displaced by ``w`` along its normal changes an outline
point's clearance by ``-w`` evaluated **at the wall point nearest to it** (its direction
from the centre; the nearest point from the tables' gradient, or exactly on the rows
computed exactly): the error is second order, in ``w``'s slope along the wall times the
distance (an earlier version evaluated ``w`` at the outline point's own direction, an
error of first order in ``w' d / R``). Units: mm, MPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.model.rod import FreePart
from fluidrod.numerics.curves import integrate_tangent
from fluidrod.numerics.kernels import rod_outline
from fluidrod.planning.insertion import InsertionPlan, plan_walls
from fluidrod.planning.walls import WallTables
from fluidrod.units import BAR

__all__ = ["DEFAULT_UNCERTAINTY", "Robustness", "Uncertainty", "plan_robustness", "wilson_interval"]

FloatArray = NDArray[np.float64]

#: Fourier modes of a wall's displacement field (k = 0..WALL_MODES-1).
WALL_MODES = 4
#: Most perturbations one evaluation takes.
MAX_PERTURBATIONS = 1_000_000


#: the largest SD of each tolerance (internal units, lengths at 1:1): beyond them the
#: number is no tolerance but a typing error (name, SD, unit shown, why)
_LARGEST_SD = (
    ("pressure", 1.0, "bar", "a pump's error, not its range"),
    ("stylet", 5.0, "mm", "the scala tympani is about 30 mm long"),
    ("radius", 0.5, "mm", "the carrier is about 1 mm across at 1:1"),
    ("walls", 0.5, "mm", "the scala is 0.9-1.9 mm wide"),
)


@dataclass(frozen=True)
class Uncertainty:
    """Standard deviations of the perturbations (lengths at 1:1, mm; pressure MPa).

    Attributes
    ----------
    modulus : float
        Relative SD of the effective modulus (batch and cure, the lab's tolerances: some 10 %).
    pressure : float
        SD of the applied pressure (MPa; pump and gauge, the lab's tolerances: 0.05-0.1 bar).
    stylet : float
        SD of the stylet's stop along the inner wall (mm at 1:1; the lab's tolerances: ~0.5 mm).
    radius : float
        SD of the moulded outer radius (mm at 1:1; the lab's tolerances: 0.02-0.05 mm).
    walls : float
        SD of the segmented walls' position (mm at 1:1; the lab's tolerances: ~0.1 mm, the fit's
        tolerance).
    """

    modulus: float = 0.10
    # 0.1 bar: the float the command line reads "0.1bar" as (0.1 * BAR is one bit more),
    # so that the API's default trial is the command line's (one digest)
    pressure: float = 0.01
    stylet: float = 0.5
    radius: float = 0.03
    walls: float = 0.1

    def __post_init__(self) -> None:
        for name in ("modulus", "pressure", "stylet", "radius", "walls"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise InputError(f"uncertainty {name}: {value!r}; expected a number")
            if not (math.isfinite(value) and value >= 0):
                raise InputError(f"uncertainty {name}: {value!r}; expected an SD >= 0")
        if self.modulus >= 0.5:
            raise InputError(
                f"uncertainty modulus: {self.modulus:g}; a relative SD of 50 % or more "
                "would give negative moduli"
            )
        for name, largest, unit, why in _LARGEST_SD:
            value = getattr(self, name)
            if value > largest:
                per = 1.0 / BAR if unit == "bar" else 1.0  # (the internal unit shown)
                raise InputError(
                    f"uncertainty {name}: SD {value * per:.4g} {unit}; at most "
                    f"{largest * per:g} {unit} ({why})"
                )

    def to_dict(self) -> dict:
        return {
            "modulus_relative_sd": self.modulus,
            "pressure_sd_bar": self.pressure / BAR,
            "stylet_sd_mm_at_1to1": self.stylet,
            "radius_sd_mm_at_1to1": self.radius,
            "walls_sd_mm_at_1to1": self.walls,
        }


DEFAULT_UNCERTAINTY = Uncertainty()


@dataclass(frozen=True)
class Perturbations:
    """K perturbations, each a row (lengths at the plan's scale, mm; pressure MPa)."""

    modulus: FloatArray  # relative
    pressure: FloatArray  # MPa
    stylet: FloatArray  # mm
    radius: FloatArray  # mm
    walls: FloatArray  # (K, 2, 2 * WALL_MODES) N(0, 1) weights, scaled by sd

    @property
    def count(self) -> int:
        return len(self.modulus)

    @classmethod
    def sample(
        cls, uncertainty: Uncertainty, count: int, rng: np.random.Generator, scale: float
    ) -> Perturbations:
        """``count`` perturbations drawn from ``rng`` (in a fixed order, so that the same
        generator state gives the same perturbations)."""
        if isinstance(count, bool) or not isinstance(count, (int, np.integer)):
            raise InputError(f"perturbations: {count!r}; expected a whole number")
        if not 0 <= count <= MAX_PERTURBATIONS:
            raise InputError(f"perturbations: {count}; expected 0-{MAX_PERTURBATIONS}")
        u = uncertainty
        draws = rng.standard_normal((count, 4 + 2 * 2 * WALL_MODES))
        weights = draws[:, 4:].reshape(count, 2, 2 * WALL_MODES)
        return cls(
            modulus=u.modulus * draws[:, 0],
            pressure=u.pressure * draws[:, 1],
            stylet=u.stylet * scale * draws[:, 2],
            radius=u.radius * scale * draws[:, 3],
            # SD sd at every angle: the 2 M unit weights of cos and sin of k phi
            walls=u.walls * scale * weights / math.sqrt(WALL_MODES),
        )


@dataclass(frozen=True, repr=False)
class Robustness:
    """A plan under perturbations.

    Attributes
    ----------
    count : int
        Perturbations evaluated.
    probability_clear : float
        Fraction of them at which every step keeps the required clearance from both walls.
    step_probability : ndarray
        The same per step.
    smallest_margin : ndarray (K,)
        Each perturbation's smallest margin over all steps and both walls (mm).
    step_margins : ndarray (K, steps)
        Each step's (mm).
    nominal_margin : float
        The unperturbed plan's smallest margin (mm), evaluated the same way.
    uncertainty : Uncertainty
    max_force : float or None
        With contact: the largest contact force over the perturbations that touch (N, at
        the model's scale), else None.
    forces_evaluated : int
        Perturbations whose contact forces were computed.
    required_clearance : float
        The plan's required clearance (mm): a margin above minus it is contact-free.
    """

    count: int
    probability_clear: float
    step_probability: FloatArray = field(repr=False)
    smallest_margin: FloatArray = field(repr=False)
    step_margins: FloatArray = field(repr=False)
    nominal_margin: float
    uncertainty: Uncertainty
    max_force: float | None = None
    forces_evaluated: int = 0
    required_clearance: float = 0.0

    @property
    def probability_contact_free(self) -> float:
        """Fraction of the perturbations at which no step touches a wall (every clearance
        at least 0, not the required clearance); nan without perturbations."""
        if self.count == 0:
            return float("nan")
        free = np.all(self.step_margins + self.required_clearance >= 0.0, axis=1)
        return float(np.mean(free))

    def intervals(self, confidence: float = 0.95) -> dict[str, tuple[float, float]]:
        """Wilson score intervals of :attr:`probability_clear` and
        :attr:`probability_contact_free` at ``confidence`` (binomial, the perturbations
        independent)."""
        return {
            "clear": wilson_interval(self.probability_clear, self.count, confidence),
            "contact_free": wilson_interval(self.probability_contact_free, self.count, confidence),
        }

    def __repr__(self) -> str:
        return (
            f"Robustness({self.count} perturbations, {100 * self.probability_clear:.1f} % "
            f"clear, smallest margin median {self.margin_percentiles()[2]:.3g} mm)"
        )

    def margin_percentiles(self, q=(0, 5, 50, 95, 100)) -> list[float]:
        """Percentiles of the smallest margin (mm); nan without perturbations."""
        if self.count == 0:
            return [float("nan")] * len(q)
        return [float(v) for v in np.percentile(self.smallest_margin, q)]

    def to_dict(self) -> dict:
        p = self.margin_percentiles()
        ci = self.intervals()
        return {
            "perturbations": self.count,
            "probability_clear": self.probability_clear,
            "step_probability_clear": [float(v) for v in self.step_probability],
            "nominal_margin_mm": self.nominal_margin,
            "smallest_margin_mm": {
                "min": p[0],
                "p05": p[1],
                "median": p[2],
                "p95": p[3],
                "max": p[4],
            },
            "max_force_N": self.max_force,
            "forces_evaluated": self.forces_evaluated,
            "uncertainty": self.uncertainty.to_dict(),
            "probability_clear_ci95": list(ci["clear"]),
            "probability_contact_free": self.probability_contact_free,
            "probability_contact_free_ci95": list(ci["contact_free"]),
        }


def wilson_interval(fraction: float, count: int, confidence: float = 0.95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion ``fraction`` of ``count`` trials
    at ``confidence`` (within [0, 1], also at 0 and 1; nan, nan without trials)."""
    if count == 0 or not math.isfinite(fraction):
        return float("nan"), float("nan")
    from scipy.stats import norm

    z = float(norm.ppf(0.5 + 0.5 * confidence))
    z2n = z * z / count
    centre = (fraction + 0.5 * z2n) / (1.0 + z2n)
    half = z * math.sqrt(fraction * (1.0 - fraction) / count + 0.25 * z2n / count) / (1.0 + z2n)
    return max(0.0, centre - half), min(1.0, centre + half)


def plan_robustness(
    design: Design,
    anatomy: Anatomy,
    plan: InsertionPlan,
    *,
    uncertainty: Uncertainty = DEFAULT_UNCERTAINTY,
    count: int = 1000,
    rng: np.random.Generator | int | None = 0,
    perturbations: Perturbations | None = None,
    forces: int = 0,
    tables: WallTables | None = None,
) -> Robustness:
    """The plan's robustness (see module docstring).

    Parameters
    ----------
    design, anatomy, plan
        The carrier, its walls and its plan (the pressures evaluated: each step's
        ``pressure_exact``, or where there is none its ``margin_pressure``).
    uncertainty
        The SDs (default the lab's tolerances of docs/trial.md).
    count
        Number of perturbations (0-1,000,000).
    rng
        A NumPy Generator, or a seed (default 0).
    perturbations
        Given perturbations instead of ``count`` and ``rng``.
    forces
        With the contact model: for up to this many perturbations that touch a wall,
        the largest contact force (each is one equilibrium per touching step; the walls
        as segmented, their perturbation left out).
    tables
        The walls' tables the plan was made with, where they are kept
        (:class:`fluidrod.planning.walls.WallTables`); default built again.

    Notes
    -----
    For a constant modulus the relative perturbation of E acts as a pressure divided by
    ``1 + e``; for a tabulated E(p) the modulus at the perturbed pressure is scaled.
    """
    scale = plan.scale
    if perturbations is None:
        generator = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        perturbations = Perturbations.sample(uncertainty, count, generator, scale)
    g = design.geometry
    thinnest = float(np.min(g.radius(np.linspace(0.0, g.length, 257)))) - max(
        g.fibre_offset, g.cavity_radius
    )
    perturbations = replace(perturbations, radius=np.maximum(perturbations.radius, -0.9 * thinnest))
    walls, parts, origin, direction = plan_walls(design, anatomy, plan, tables)
    anat = anatomy.at_scale(scale)
    centre = np.mean(anat.inner.points, axis=0)
    required = plan.required_clearance
    pressures = [
        s.pressure_exact if s.pressure_exact is not None else (s.margin_pressure or 0.0)
        for s in plan.steps
    ]
    k = perturbations.count
    # the stylet tip moved along the inner wall (extended straight back before its start)
    tip, tangent = _stylet_tips(anat, design, plan, perturbations.stylet)
    margins = np.empty((k, len(plan.steps)))
    nominal = np.empty(len(plan.steps))
    zero = Perturbations(
        *(
            np.zeros((1,) + a.shape[1:])
            for a in (
                perturbations.modulus,
                perturbations.pressure,
                perturbations.stylet,
                perturbations.radius,
                perturbations.walls,
            )
        )
    )
    nominal_tip, nominal_tangent = np.array([origin]), np.array([direction])
    for i, (part, p) in enumerate(zip(parts, pressures, strict=True)):
        margins[:, i] = _step_margins(
            part, p, perturbations, tip, tangent, walls, centre, required, origin, direction
        )
        nominal[i] = _step_margins(
            part,
            p,
            zero,
            nominal_tip,
            nominal_tangent,
            walls,
            centre,
            required,
            origin,
            direction,
        )[0]
    clear = margins >= 0.0
    smallest = margins.min(axis=1) if k else np.zeros(0)
    max_force = None
    evaluated = 0
    if forces > 0 and k:
        max_force, evaluated = _forces(
            design,
            plan,
            parts,
            pressures,
            perturbations,
            margins,
            walls,
            tip,
            tangent,
            direction,
            forces,
        )
    return Robustness(
        count=k,
        probability_clear=float(np.mean(clear.all(axis=1))) if k else float("nan"),
        step_probability=clear.mean(axis=0) if k else np.full(len(plan.steps), np.nan),
        smallest_margin=smallest,
        step_margins=margins,
        nominal_margin=float(nominal.min()),
        uncertainty=uncertainty,
        max_force=max_force,
        forces_evaluated=evaluated,
        required_clearance=required,
    )


def _stylet_tips(
    anat: Anatomy, design: Design, plan: InsertionPlan, shifts: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Stylet tips (K, 2) mm and clamp angles (K,) rad for the stylet moved by ``shifts``
    (mm) along the inner wall from the plan's stylet position."""
    a = float(design.target_offset or 0.0)
    wall = anat.inner.extended(design.length)
    s = plan.stylet_position + shifts
    x, y, t = wall.at(s)
    tips = np.column_stack([x + a * np.sin(t), y - a * np.cos(t)])
    return tips, np.asarray(t, dtype=float)


def _pressure_angles(part: FreePart, shifts: FloatArray) -> FloatArray:
    """The free part's pressure angle per unit load ratio (K, N) rad with the outer
    radius shifted by ``shifts`` (K,) mm along the whole carrier: a thicker rod bends
    less (``I3`` grows with ``r^4``). Exact: the rod's own quadrature of each shifted
    profile."""
    from fluidrod.model.geometry import ConicalProfile, TabulatedProfile
    from fluidrod.model.rod import pressure_angle

    g = part.geometry
    profile = g.outer_radius
    if isinstance(profile, ConicalProfile):  # (every shift in one pass)
        angles = pressure_angle(g, part.material_s, shift=shifts)
        return np.asarray(angles - angles[:, :1], dtype=float)
    out = np.empty((len(shifts), len(part.s)))
    for k, shift in enumerate(shifts):
        moved: ConicalProfile | TabulatedProfile
        if isinstance(profile, ConicalProfile):
            moved = ConicalProfile(
                profile.tip_radius + shift, profile.base_radius + shift, profile.length
            )
        else:
            table = profile.to_dict()
            moved = TabulatedProfile(
                np.asarray(table["arc_length_mm"]), np.asarray(table["radius_mm"]) + shift
            )
        angle = pressure_angle(g, part.material_s, moved)
        out[k] = angle - angle[0]
    return out


def _angle(points: FloatArray, centre: FloatArray) -> FloatArray:
    """Direction (rad) of points (…, 2) mm seen from ``centre`` (2,) mm."""
    return np.arctan2(points[..., 1] - centre[1], points[..., 0] - centre[0])


def _wall_shift(weights: FloatArray, angle: FloatArray) -> FloatArray:
    """The walls' displacement (K, P) mm at directions ``angle`` (K, P) from the centre:
    ``weights`` (K, 2 M) of cos(k phi) and sin(k phi), k = 0..M-1."""
    # cos(k phi) + i sin(k phi) = (e^{i phi})^k, by repeated multiplication
    unit = np.exp(1j * angle)
    power = np.ones_like(unit)
    out = np.zeros_like(angle)
    for mode in range(WALL_MODES):
        out += weights[:, mode, None] * power.real
        out += weights[:, WALL_MODES + mode, None] * power.imag
        power = power * unit
    return out


def _step_margins(
    part: FreePart,
    pressure: float,
    pert: Perturbations,
    tips: FloatArray,
    tangents: FloatArray,
    walls: list,
    centre: FloatArray,
    required: float,
    origin: tuple[float, float],
    direction: float,
) -> FloatArray:
    """One step's smallest margin (mm) at each perturbation (K,)."""
    g = part.geometry
    p = np.maximum(pressure + pert.pressure, 0.0)
    e = part.material.modulus(p) * (1.0 + pert.modulus)
    ratio = g.fibre_side * p / e
    # the free part's shape in its own frame (clamp at the origin along +x), moved to
    # each perturbed stylet tip; a thicker rod bends less: the pressure angle's change
    # with the radius to second order
    base = part.angle0 - direction
    per_load = part.angle_per_load[None, :]
    if np.any(pert.radius):
        per_load = _pressure_angles(part, pert.radius)
    theta = base[None, :] + ratio[:, None] * per_load
    x, y = integrate_tangent(part.s, theta)
    c, s = np.cos(tangents)[:, None], np.sin(tangents)[:, None]
    fx = tips[:, :1] + c * x - s * y
    fy = tips[:, 1:] + s * x + c * y
    outline = rod_outline(
        fx, fy, theta + tangents[:, None], part.radius, g.fibre_offset, g.fibre_side, 5
    )
    # the moulded radius: the sides move out by d along their normals
    if np.any(pert.radius):
        plain = rod_outline(
            fx, fy, theta + tangents[:, None], part.radius + 1.0, g.fibre_offset, g.fibre_side, 5
        )
        outline = outline + pert.radius[:, None, None] * (plain - outline)
    smallest = np.full(len(p), np.inf)
    for index, wall in enumerate(walls):
        if wall is None:
            continue
        weights = pert.walls[:, index, :]
        signed = wall.signed(outline)
        # the wall moves at the wall point nearest each outline point: the field there
        shift = _wall_shift(weights, _angle(wall.nearest_points(outline, signed), centre))
        clearance = signed - shift
        # exact: every row the tables leave within their error of the required clearance
        # or below it (a penetration deeper than the tables' band is not tabulated
        # accurately), or beyond their band (beyond a wall's end the tabulated side
        # can be wrong)
        low = clearance.min(axis=1)
        near = (low <= required + 2.0 * wall.table_error) | (np.abs(low) >= wall.band)
        if np.any(near):
            exact, foot_s = wall(outline[near])
            wx, wy, _ = wall.curve.at(foot_s)
            foot = np.stack([wx, wy], axis=-1)
            clearance[near] = exact - _wall_shift(weights[near], _angle(foot, centre))
        smallest = np.minimum(smallest, clearance.min(axis=1))
    return smallest - required


def _forces(design, plan, parts, pressures, pert, margins, walls, tips, tangents, direction, limit):
    """The largest contact force (N) over up to ``limit`` perturbations that touch a wall
    (with the walls as segmented: the contact model's rigid walls are not displaced)."""
    import copy

    from fluidrod.planning.contact import ContactWall, contact_equilibrium

    touching = np.flatnonzero((margins + plan.required_clearance < 0.0).any(axis=1))[:limit]
    if not touching.size:
        return 0.0, 0
    contact_walls = [
        ContactWall(name, w)
        for name, w in zip(("inner", "outer"), walls, strict=True)
        if w is not None
    ]
    largest = 0.0
    for k in touching:
        for i, (part, p) in enumerate(zip(parts, pressures, strict=True)):
            if margins[k, i] + plan.required_clearance >= 0.0:
                continue
            moved = copy.copy(part)
            moved.origin = (float(tips[k, 0]), float(tips[k, 1]))
            moved.angle0 = part.angle0 - direction + float(tangents[k])
            moved.radius = part.radius + float(pert.radius[k])
            # a modulus (1 + e) times the nominal: the shape of the nominal modulus at the
            # pressure divided by (1 + e), its forces (1 + e) times those
            factor = 1.0 + float(pert.modulus[k])
            q = max(p + float(pert.pressure[k]), 0.0) / factor
            eq = contact_equilibrium(moved, q, contact_walls, scale=plan.scale)
            largest = max(largest, eq.max_force * factor)
    return largest, int(touching.size)
