r"""Design for insertability: a patient's carrier that inserts without touching (docs/model.md, design for insertability).

The paper chooses the offset ``a`` between the inner wall and the fibre by hand. Here
it is chosen so that the insertion plan (docs/model.md, insertion) has an admissible pressure at every
step with the **largest smallest margin**: over all steps and both walls, the smallest
clearance less the required one, each step at its centred pressure (the pressure with
the largest smallest margin, :func:`fluidrod.planning.insertion.plan_insertion` with
``rule="centred"``),

.. math:: F(a) = \min_{\text{steps}}\ \max_{p \in [0, p_{max}]}\ \min(c_{in}(p), c_{out}(p)) - c.

The carrier for each ``a`` is the synthesis (docs/model.md, synthesis: paper Eq. 6 and its mouldable
approximation, the shape-optimal cone by default). Two bounds follow from the base,
where the stylet holds the carrier parallel to the wall: for a curved carrier (fibre on
the convex side, the axis at ``a - h`` from the inner wall)

.. math:: a - h - r(0) \ge c, \qquad w - (a - h + r(0)) \ge c

(``+h`` for a straight carrier, whose fibre faces the inner wall), with ``r(0)`` from
Eq. 6 at the stylet tip, which itself grows with ``a``. ``F`` is searched over that
interval (:func:`bounded_maximum`): five evenly spaced offsets bracket its maximum, and bounded
Brent's method (:func:`scipy.optimize.minimize_scalar`) finds it between the best one's
neighbours to the offset tolerance (1e-3 L by default, above the wall tables' ripple of
``F``). Each offset tried is one synthesis and the last step's best margin from the wall
tables (:func:`fluidrod.planning.insertion.best_margins`); the chosen offset is planned in full
and every step checked there; where an earlier step binds, the search is repeated on
every step's margin (the public objective, :meth:`DesignResult.best_margin_at`).
Where no offset makes every step admissible the result is ``feasible = False`` with the
binding constraint in one sentence, not an error.

Lengths in mm, pressures and moduli in MPa.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq, minimize_scalar

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.design.synthesis import SynthesisResult, exact_radius, synthesize
from fluidrod.errors import InputError, UnreachableTargetError
from fluidrod.model.design import Design
from fluidrod.model.material import ConstantModulus, Material
from fluidrod.planning.insertion import InsertionPlan, InsertionStep, best_margins, plan_insertion
from fluidrod.planning.walls import WallTables
from fluidrod.units import BAR, as_internal, as_length

__all__ = ["PAPER_INPUTS", "DesignResult", "design_carrier"]

FloatArray = NDArray[np.float64]

#: The paper's inputs at its 9.5:1 scale (lengths mm, pressure MPa, modulus MPa).
PAPER_INPUTS = {
    "scale": 9.5,
    "length": 126.0,
    "cavity_radius": 0.95,
    "fibre_offset": 1.65,
    "modulus": 0.826,
    "pressure": 6 * BAR,
}

#: The mouldable profiles a design can take.
PROFILES = ("cone-shape-optimal", "cone-least-squares", "exact")


@dataclass(frozen=True, repr=False)
class DesignResult:
    """A carrier designed for insertability, its plan and how it was found.

    Attributes
    ----------
    design : Design
        The carrier (``target_offset`` = the chosen offset ``a``).
    plan : InsertionPlan
        Its insertion plan with the centred rule.
    synthesis : SynthesisResult
        The synthesis at the chosen offset.
    feasible : bool
        Every step has an admissible pressure.
    offset : float
        The chosen ``a`` (mm).
    min_margin : float
        Smallest clearance less the required one over all steps and both walls at the
        chosen (centred) pressures (mm); negative when infeasible.
    best_margin : float
        What the search maximised: the smallest over the steps of each step's largest
        smallest margin over all pressures (mm; the centred pressures keep each step
        within 10 % of its own).
    binding_constraint : str or None
        None when feasible; else what makes it impossible, and by how much.
    offset_range : tuple of float
        The interval of ``a`` the base bounds allow (mm); ``(lo, hi)`` with lo > hi
        when the base alone is too narrow.
    evaluations : tuple of (float, float)
        Every offset tried (mm) with its smallest margin (mm).
    inputs : dict
        The design's inputs (lengths mm, pressure bar, modulus MPa).
    """

    design: Design
    plan: InsertionPlan
    synthesis: SynthesisResult
    feasible: bool
    offset: float
    min_margin: float
    best_margin: float
    binding_constraint: str | None
    offset_range: tuple[float, float]
    evaluations: tuple[tuple[float, float], ...]
    inputs: dict = field(default_factory=dict)
    problem: _Problem | None = field(default=None, repr=False, compare=False)

    def best_margin_at(self, offset: float) -> float:
        """The search's objective (mm) at another offset (mm): the smallest of the steps'
        best margins of the carrier synthesised with the same inputs."""
        if self.problem is None:
            raise InputError("best_margin_at: this result does not keep its inputs")
        return self.problem.search_margin(float(offset))[0]

    def __repr__(self) -> str:
        state = "feasible" if self.feasible else "NOT feasible"
        return (
            f"DesignResult({self.design.name!r}, {self.design.kind}, a = {self.offset:.4g} mm, "
            f"{state}, smallest margin {self.min_margin:.3g} mm)"
        )

    def to_frame(self) -> Any:
        """The chosen carrier's plan, one row per step (as :meth:`InsertionPlan.to_frame`),
        with the design's offset (mm) and feasibility in every row: a pandas DataFrame."""
        frame = self.plan.to_frame()
        frame.insert(0, "design", self.design.name)
        frame["offset_mm"] = self.offset
        frame["feasible"] = self.feasible
        return frame

    def to_dict(self) -> dict:
        """JSON-ready summary (see ``fluidrod design --json``)."""
        g = self.design.geometry
        plan = self.plan
        return {
            "design": self.design.name,
            "anatomy": plan.anatomy,
            "kind": self.design.kind,
            "feasible": self.feasible,
            "steps": len(plan.steps),
            "feasible_steps": sum(s.pressure_exact is not None for s in plan.steps),
            "offset_mm": self.offset,
            "min_margin_mm": self.min_margin,
            "best_margin_mm": self.best_margin,
            "binding_constraint": self.binding_constraint,
            "offset_range_mm": list(self.offset_range),
            "required_clearance_mm": plan.required_clearance,
            "scale": self.design.scale,
            "length_mm": g.length,
            "cavity_radius_mm": g.cavity_radius,
            "fibre_offset_mm": g.fibre_offset,
            "base_radius_mm": float(g.radius(0.0)),
            "tip_radius_mm": float(g.radius(g.length)),
            "profile": self.inputs.get("profile"),
            "design_pressure_bar": (self.design.design_pressure or 0.0) / BAR,
            "pressures_bar": [
                None if s.pressure_exact is None else s.pressure_exact / BAR for s in plan.steps
            ],
            "margins_mm": [s.margin for s in plan.steps],
            "evaluations": [{"offset_mm": a, "min_margin_mm": m} for a, m in self.evaluations],
            "inputs": self.inputs,
        }


def design_carrier(
    anatomy: Anatomy,
    *,
    kind: str = "curved",
    scale: float = PAPER_INPUTS["scale"],
    length: float | None = None,
    clearance: float | None = None,
    pressure: float = PAPER_INPUTS["pressure"],
    cavity_radius: float | None = None,
    fibre_offset: float | None = None,
    material: Material | None = None,
    profile: str = "cone-shape-optimal",
    steps: int = 10,
    stylet: str = "inner",
    min_wall_thickness: float = 0.0,
    radius_range: tuple[float, float] | None = None,
    name: str | None = None,
    offset_tolerance: float | None = None,
    tables: WallTables | None = None,
    offset: float | None = None,
) -> DesignResult:
    """Design a carrier for ``anatomy`` that inserts at every step (see module docstring).

    Parameters
    ----------
    anatomy
        The patient's walls (brought to ``scale``); it needs an outer wall for the
        outer bound (without one only the inner wall is checked).
    kind
        ``"curved"`` or ``"straight"``.
    scale
        Model scale of the carrier (9.5 for the paper's demonstrator, 1 for the implant).
    length
        Carrier length ``L`` (mm); default 126 mm at 9.5:1 scaled to ``scale``, or the
        inner wall's length where that is shorter.
    clearance
        Required clearance (mm); default 1 % of ``L``.
    pressure
        Design pressure (MPa), also the pressure limit of the plan; default 6 bar.
    cavity_radius, fibre_offset
        ``ri`` and ``h`` (mm); default the paper's 0.95 and 1.65 mm at 9.5:1, scaled.
    material
        Default the paper's E = 0.826 MPa.
    profile
        The mouldable profile: ``cone-shape-optimal`` (default), ``cone-least-squares``
        or ``exact``.
    steps, stylet
        The plan's steps and stylet (as :func:`fluidrod.plan_insertion`).
    min_wall_thickness, radius_range
        Manufacturing bounds (mm): the smallest ``r - ri`` and the outer radii that can
        be moulded; a carrier outside them is not admissible.
    name
        Name of the design (default ``designed-<kind>``).
    offset_tolerance
        Accuracy of the offset (mm); default 1e-3 of ``L``.
    tables
        The walls' tables (:class:`fluidrod.planning.walls.WallTables`), shared by every
        offset's plan (the walls are the same for all); default the design's own. Pass
        the patient's to reuse them in later plans (a trial does).
    offset
        The offset ``a`` (mm) to take instead of searching one (a robust design chooses
        its own, :func:`fluidrod.design.robust.design_robust`); its plan and checks as
        for a searched one.
    """
    if kind not in ("curved", "straight"):
        raise InputError(f"kind: {kind!r}; expected 'curved' or 'straight'")
    if profile not in PROFILES:
        raise InputError(f"profile: {profile!r}; expected one of {', '.join(PROFILES)}")
    scale = float(scale)
    if not (math.isfinite(scale) and scale > 0):
        raise InputError(f"scale: {scale!r}; expected a positive number")
    factor = scale / PAPER_INPUTS["scale"]
    anat = anatomy.at_scale(scale)
    pressure = float(as_internal(pressure, "pressure", "pressure"))
    if not (math.isfinite(pressure) and pressure > 0):
        raise InputError(f"pressure: {pressure / BAR:.4g} bar; expected a positive pressure")
    ri = PAPER_INPUTS["cavity_radius"] * factor if cavity_radius is None else cavity_radius
    h = PAPER_INPUTS["fibre_offset"] * factor if fibre_offset is None else fibre_offset
    ri = float(as_internal(ri, "length", "cavity_radius"))
    h = float(as_internal(h, "length", "fibre_offset"))
    if not (math.isfinite(ri) and ri > 0):
        raise InputError(f"cavity_radius: {ri!r} mm; expected a positive length")
    if not (math.isfinite(h) and h > ri):
        raise InputError(f"fibre_offset: {h:g} mm must exceed cavity_radius {ri:g} mm")
    wall_length = anat.inner.length
    if length is None:
        length = min(PAPER_INPUTS["length"] * factor, wall_length)
    length = float(as_internal(length, "length", "length"))
    if not (math.isfinite(length) and length > 0):
        raise InputError(f"length: {length!r} mm; expected a positive length")
    if length > wall_length * (1 + 1e-9):
        raise InputError(
            f"length: {length:.4g} mm is longer than the inner wall of {anat.name} "
            f"({wall_length:.4g} mm at {scale:g}:1); give a shorter --length"
        )
    req = 0.01 * length if clearance is None else as_length(clearance, "clearance", length)
    if not (math.isfinite(req) and req >= 0):
        raise InputError(f"clearance: {req!r} mm; expected a non-negative length")
    material = material or ConstantModulus(PAPER_INPUTS["modulus"], "E = 0.826 MPa (paper)")
    modulus = float(material.modulus(np.array([pressure]))[0])
    xatol = 1e-3 * length if offset_tolerance is None else float(offset_tolerance)
    name = name or f"designed-{kind}"
    sigma = -1.0 if kind == "curved" else 1.0  # the axis lies at a + sigma h from the wall
    width = anat.width_at_start()
    if width is None:
        raise InputError(
            f"anatomy {anat.name}: no outer wall, so nothing bounds the offset; give the "
            "outer wall (fr.anatomy_from_points and anatomy files without one take the "
            "published scala tympani width)"
        )
    anat.check_clearance(req)

    kappa_wall = float(anat.inner.curvature[0])

    def base_radius(a: float) -> float:
        """Eq. 6's radius (mm) at the carrier's base for offset ``a`` (mm): the fibre
        target's curvature there is the wall's, kappa / (1 + a kappa) (the first point of
        ``anat.fibre_target(a)``, the same arithmetic)."""
        kappa = kappa_wall / (1.0 - (-a) * kappa_wall)
        return float(exact_radius([kappa], ri, h, pressure, modulus)[0])

    def inner_gap(a: float) -> float:
        return a + sigma * h - base_radius(a) - req

    def outer_gap(a: float) -> float:
        return width - (a + sigma * h + base_radius(a)) - req

    lowest = max(h * 1.001 if kind == "curved" else 1e-6 * length, 1e-9)
    highest = width + h
    a_lo = _root_or_end(inner_gap, lowest, highest)
    a_hi = _root_or_end(outer_gap, lowest, highest)
    inputs = {
        "kind": kind,
        "scale": scale,
        "length_mm": length,
        "clearance_mm": req,
        "pressure_bar": pressure / BAR,
        "cavity_radius_mm": ri,
        "fibre_offset_mm": h,
        "modulus": material.to_dict(),
        "profile": profile,
        "steps": steps,
        "stylet": stylet,
        "min_wall_thickness_mm": min_wall_thickness,
        "radius_range_mm": None if radius_range is None else list(radius_range),
        "scala_width_at_base_mm": width,
    }
    problem = _Problem(
        anat,
        kind,
        pressure,
        ri,
        h,
        material,
        length,
        scale,
        profile,
        steps,
        req,
        stylet,
        min_wall_thickness,
        radius_range,
        name,
        WallTables() if tables is None else tables,
    )
    if a_lo <= a_hi:
        lo, hi = a_lo, a_hi
    else:  # the base alone is too narrow: search around where the two gaps are equal
        middle = _root_or_end(lambda a: inner_gap(a) - outer_gap(a), lowest, highest)
        half = max(0.05 * middle, 10 * xatol)
        lo, hi = max(lowest, middle - half), middle + half
    # the last step (the longest free part) nearly always binds: the search watches it
    # alone, then the chosen offset is planned in full; where another step binds there,
    # the search is repeated on every step's margin
    if offset is not None:
        a_best = float(as_internal(offset, "length", "offset"))
        tried: dict[float, float] = {}
        if not (math.isfinite(a_best) and a_best > 0):
            raise InputError(f"offset: {a_best!r} mm; expected a positive length")
    else:
        a_best, tried = _search_offsets(problem, [steps - 1], lo, hi, xatol)
    margin, built, reason = problem.evaluate(a_best)
    if offset is None and built is not None and _binds_before_the_last(built[1]):
        a_best, tried = _search_offsets(problem, range(steps), lo, hi, xatol)
        margin, built, reason = problem.evaluate(a_best)
    tried[a_best] = margin
    if built is None:
        raise UnreachableTargetError(
            f"design: no carrier can be synthesised for {anat.name} at any offset "
            f"({lo:.4g}-{hi:.4g} mm): {reason}"
        )
    design, plan, synthesis = built
    feasible = plan.feasible and margin >= 0.0 and reason is None
    binding = None
    if not feasible:
        binding = reason or _binding(plan, design, width, sigma, a_best)
        if a_lo > a_hi and width is not None:
            r0 = float(design.geometry.radius(0.0))
            binding = (
                f"at the stylet tip the scala is {width:.3g} mm wide, "
                f"{2 * r0 + 2 * req - width:.3g} mm narrower than the carrier's base "
                f"({2 * r0:.3g} mm) plus twice the clearance ({2 * req:.3g} mm); " + binding
            )
    return DesignResult(
        design=design,
        plan=plan,
        synthesis=synthesis,
        feasible=feasible,
        offset=a_best,
        min_margin=min(margin, plan.min_margin if plan.min_margin is not None else margin),
        best_margin=margin,
        binding_constraint=binding,
        offset_range=(a_lo, a_hi),
        evaluations=tuple(sorted(tried.items())),
        inputs=inputs,
        problem=problem,
    )


def offsets_around(result: DesignResult) -> tuple[float, float]:
    """The offsets (mm) a search that starts from the design ``result`` tries (a robust
    one, or one with the insertion plane): the base's range, or where the base alone is
    too narrow for any offset, 10 % either side of the design's."""
    lo, hi = result.offset_range
    if not lo < hi:
        lo, hi = 0.9 * result.offset, 1.1 * result.offset
    return lo, hi


def bounded_maximum(
    objective: Callable[[float], float], lo: float, hi: float, xatol: float, points: int = 5
) -> tuple[float, dict[float, float]]:
    """The offset (mm) in ``[lo, hi]`` with the largest ``objective`` (mm), to ``xatol``.

    The objective (a smallest margin) is a kink between a rising and a falling branch
    near its maximum, with a sawtooth of a few hundredths of a mm from the wall tables.
    ``points`` evenly spaced interior offsets bracket the maximum; bounded Brent's method
    (golden section and parabolas, :func:`scipy.optimize.minimize_scalar`) then finds it
    within the best point's neighbours to ``xatol``, which is above the ripple. Returns
    the best offset evaluated and every offset evaluated with its objective.
    """
    values: dict[float, float] = {}

    def f(a: float) -> float:
        a = float(a)
        if a not in values:
            values[a] = objective(a)
        return values[a]

    grid = np.linspace(lo, hi, points + 2)
    for a in grid[1:-1]:
        f(a)
    b = int(np.argmax([values[a] for a in grid[1:-1]])) + 1
    if math.isfinite(values[grid[b]]):
        # (a carrier that cannot be made counts as far below every margin)
        minimize_scalar(
            lambda a: -f(a) if math.isfinite(f(a)) else 1e9,
            bounds=(grid[b - 1], grid[b + 1]),
            method="bounded",
            options={"xatol": xatol},
        )
    return max(values, key=lambda a: values[a]), values


def _search_offsets(
    problem: _Problem, steps: Iterable[int], lo: float, hi: float, xatol: float
) -> tuple[float, dict[float, float]]:
    """:func:`bounded_maximum` of the smallest best margin of ``steps`` (indices from 0) over the
    offsets ``[lo, hi]`` (mm): the best offset (mm) and every offset tried with its
    margin (mm)."""
    indices = list(steps)
    return bounded_maximum(lambda a: problem.search_margin(a, indices)[0], lo, hi, xatol)


def _binds_before_the_last(plan: InsertionPlan) -> bool:
    """Whether a step before the last has a smaller best margin in ``plan``."""
    margins = [s.best_margin for s in plan.steps]
    last, earlier = margins[-1], [m for m in margins[:-1] if m is not None]
    return last is not None and bool(earlier) and min(earlier) < last


def _root_or_end(f, lo: float, hi: float) -> float:
    """The root of ``f`` in ``[lo, hi]``, or the end nearer one where it has no sign change."""
    f_lo, f_hi = f(lo), f(hi)
    if f_lo * f_hi > 0:
        return lo if abs(f_lo) < abs(f_hi) else hi
    return float(brentq(f, lo, hi, xtol=1e-9 * max(hi, 1.0)))


#: The pressure step (MPa) of the best-margin scans while searching the offset; the
#: chosen offset's plan has the paper's 0.05 bar. Where a step's smallest margin is
#: largest is found to about the same accuracy either way (the search refines between
#: grid pressures); a peak narrower than this step can be missed by the search only.
SEARCH_PRESSURE_STEP = 0.25 * BAR


@dataclass(frozen=True)
class _Problem:
    """The fixed inputs of a design search (lengths mm, pressures MPa)."""

    anatomy: Anatomy
    kind: str
    pressure: float
    cavity_radius: float
    fibre_offset: float
    material: Material
    length: float
    scale: float
    profile: str
    steps: int
    clearance: float
    stylet: str
    min_wall_thickness: float
    radius_range: tuple[float, float] | None
    name: str
    #: the walls' tables of every offset's plan (the same walls for all)
    tables: WallTables = field(compare=False, repr=False)
    #: the carriers made so far, by offset (the chosen one is planned again)
    made: dict = field(default_factory=dict, compare=False, repr=False)

    def carrier(self, a: float) -> tuple[Design | None, SynthesisResult | None, str | None]:
        """The carrier synthesised for offset ``a`` (mm) and its synthesis, or the reason
        it cannot be made (kept: the search's best offset is then planned in full)."""
        if a not in self.made:
            self.made[a] = self._synthesise(a)
        return self.made[a]

    def _synthesise(self, a: float) -> tuple[Design | None, SynthesisResult | None, str | None]:
        anat = self.anatomy
        try:
            synthesis = synthesize(
                anat,
                kind=self.kind,
                pressure=self.pressure,
                cavity_radius=self.cavity_radius,
                fibre_offset=self.fibre_offset,
                offset=a,
                material=self.material,
                length=self.length,
                scale=self.scale,
                min_wall_thickness=self.min_wall_thickness,
                name=self.name,
                deviations=False,
            )
        except UnreachableTargetError as exc:
            return None, None, str(exc)
        design = replace(
            synthesis.get(self.profile).design,
            name=self.name,
            description=f"{self.kind} carrier designed for insertability in {anat.name} "
            f"(a = {a:.4g} mm, {self.profile})",
        )
        return design, synthesis, None

    def search_margin(
        self, a: float, steps: Iterable[int] | None = None
    ) -> tuple[float, str | None]:
        """What the search maximises at offset ``a`` (mm): the smallest of the best margins
        (mm) of ``steps`` (indices from 0, default all; :func:`fluidrod.planning.insertion.best_margins`,
        from the walls' tables on the search's pressure grid), and a reason when the
        carrier cannot be made or leaves the mouldable radii."""
        design, _, reason = self.carrier(a)
        if design is None:
            return -math.inf, reason
        indices = range(self.steps) if steps is None else list(steps)
        margins = best_margins(
            design,
            self.anatomy,
            free_lengths=[design.length * (j + 1) / self.steps for j in indices],
            clearance=self.clearance,
            stylet=self.stylet,
            pressure_step=SEARCH_PRESSURE_STEP,
            tables=self.tables,
        )
        return self._mouldable(design, float(np.min(margins)))

    def evaluate(self, a: float) -> tuple[float, tuple | None, str | None]:
        """The smallest best margin (mm) of the carrier synthesised for offset ``a`` (mm)
        from its centred plan (exact clearances, the plan's 0.05 bar grid), the carrier
        (design, centred plan, synthesis) and a reason when it cannot be made or leaves
        the mouldable radii."""
        design, synthesis, reason = self.carrier(a)
        if design is None:
            return -math.inf, None, reason
        plan = plan_insertion(
            design,
            self.anatomy,
            steps=self.steps,
            clearance=self.clearance,
            rule="centred",
            stylet=self.stylet,
            tables=self.tables,
        )
        # the smallest of the steps' best margins (each step's largest smallest margin
        # over all pressures): unlike the margins at the centred pressures (within 10 %
        # of those), it does not depend on the pressure grid
        margin = float(min(s.best_margin for s in plan.steps if s.best_margin is not None))
        margin, reason = self._mouldable(design, margin)
        return margin, (design, plan, synthesis), reason

    def _mouldable(self, design: Design, margin: float) -> tuple[float, str | None]:
        """``margin`` (mm), lowered by how far the carrier's radius leaves the mouldable
        range (if one is set), and the reason when it does."""
        if self.radius_range is None:
            return margin, None
        r = design.geometry.radius(design.geometry.sample_points(257))
        lo, hi = self.radius_range
        outside = min(float(r.min()) - lo, hi - float(r.max()))
        if outside >= 0:
            return margin, None
        reason = (
            f"the carrier's radius {r.min():.3g}-{r.max():.3g} mm leaves the "
            f"mouldable range {lo:g}-{hi:g} mm by {-outside:.3g} mm"
        )
        return min(margin, outside), reason


def _binding(
    plan: InsertionPlan, design: Design, width: float | None, sigma: float, a: float
) -> str:
    """One sentence: the step and wall that make the plan impossible, and by how much."""
    worst: InsertionStep = min(plan.steps, key=lambda s: s.margin if s.margin is not None else 0.0)
    clearances = [("inner", worst.inner)] + ([("outer", worst.outer)] if worst.outer else [])
    wall, nearest = min(clearances, key=lambda c: c[1].clearance)
    p = worst.margin_pressure if worst.margin_pressure is not None else 0.0
    short = plan.required_clearance - nearest.clearance
    where = (
        "at the stylet tip"
        if nearest.carrier_s <= 1e-9
        else f"{nearest.carrier_s:.3g} mm from the stylet tip"
    )
    return (
        f"step {worst.index} (free length {worst.free_length:.4g} mm) has no admissible "
        f"pressure: at the best one, {p / BAR:.3g} bar, the carrier comes within "
        f"{nearest.clearance:.3g} mm of the {wall} wall {where}, {short:.3g} mm less "
        f"than the required {plan.required_clearance:.3g} mm"
    )
