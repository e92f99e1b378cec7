r"""Design for insertability: a patient's carrier that inserts without touching (SPEC §9).

The paper chooses the offset ``a`` between the inner wall and the fibre by hand. Here
it is chosen so that the insertion plan (SPEC §7) has an admissible pressure at every
step with the **largest smallest margin**: over all steps and both walls, the smallest
clearance less the required one, each step at its centred pressure (the pressure with
the largest smallest margin, :func:`fluidrod.insertion.plan_insertion` with
``rule="centred"``),

.. math:: F(a) = \min_{\text{steps}}\ \max_{p \in [0, p_{max}]}\ \min(c_{in}(p), c_{out}(p)) - c.

The carrier for each ``a`` is the synthesis of SPEC §5 (paper Eq. 6 and its mouldable
approximation, the shape-optimal cone by default). Two bounds follow from the base,
where the stylet holds the carrier parallel to the wall: for a curved carrier (fibre on
the convex side, the axis at ``a - h`` from the inner wall)

.. math:: a - h - r(0) \ge c, \qquad w - (a - h + r(0)) \ge c

(``+h`` for a straight carrier, whose fibre faces the inner wall), with ``r(0)`` from
Eq. 6 at the stylet tip, which itself grows with ``a``. ``F`` is searched over that
interval: from its middle (the base centred in the scala), where the lines of the two
branches of its kink meet (or golden-section steps) until the lines' height is
confirmed, or where the binding step's clearances at an end of the pressure range
balance (its best pressure leaves that end there), or until the bracket is within the
tolerance (:func:`_search`). Each offset tried is one synthesis and the best margins
from the wall tables (:func:`fluidrod.insertion.best_margins`) of the steps that bind
(at first the last one, :class:`_WatchedSteps`); the chosen offset is planned in full
and every step checked there (a step that binds there is watched too and the search
repeated).
Where no offset makes every step admissible the result is ``feasible = False`` with the
binding constraint in one sentence, not an error.

Lengths in mm, pressures and moduli in MPa.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .cochlea import Anatomy
from .curves import PlanarCurve, WallDistance
from .design import Design
from .errors import InputError, UnreachableTargetError
from .insertion import InsertionPlan, InsertionStep, best_margins, plan_insertion
from .material import ConstantModulus, Material
from .synthesis import SynthesisResult, exact_radius, synthesize
from .units import BAR, as_internal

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

#: The least-squares cone and the shape-optimal one (a synthesis's labels).
_CONES = ("cone-least-squares", "cone-shape-optimal")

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


def _base_width(anatomy: Anatomy) -> float | None:
    """Width of the scala (mm) at the origin: the distance to the outer wall's first
    quarter turn (a wall drawn over a whole turn passes the origin again)."""
    outer = anatomy.outer
    if outer is None:
        return None
    near = outer.theta <= outer.theta[0] + math.pi / 2
    points = outer.points[near]
    if len(points) < 2:
        points = outer.points[:2]
    wall = WallDistance(PlanarCurve.from_points(*points.T).extended(anatomy.inner.length), 1.0)
    return float(wall(np.zeros((1, 2)))[0][0])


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
        raise InputError(f"pressure: {pressure!r} MPa; expected a positive pressure")
    ri = PAPER_INPUTS["cavity_radius"] * factor if cavity_radius is None else cavity_radius
    h = PAPER_INPUTS["fibre_offset"] * factor if fibre_offset is None else fibre_offset
    ri = float(as_internal(ri, "length", "cavity_radius"))
    h = float(as_internal(h, "length", "fibre_offset"))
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
    req = (
        0.01 * length if clearance is None else float(as_internal(clearance, "length", "clearance"))
    )
    if not (math.isfinite(req) and req >= 0):
        raise InputError(f"clearance: {req!r} mm; expected a non-negative length")
    material = material or ConstantModulus(PAPER_INPUTS["modulus"], "E = 0.826 MPa (paper)")
    modulus = float(material.modulus(np.array([pressure]))[0])
    xatol = 1e-3 * length if offset_tolerance is None else float(offset_tolerance)
    name = name or f"designed-{kind}"
    sigma = -1.0 if kind == "curved" else 1.0  # the axis lies at a + sigma h from the wall
    width = _base_width(anat)
    if width is not None and not width > 2 * req:
        raise InputError(
            f"anatomy {anat.name}: the scala is {width:.4g} mm wide at the stylet tip, "
            f"not more than twice the clearance ({2 * req:.4g} mm)"
        )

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
        assert width is not None
        return width - (a + sigma * h + base_radius(a)) - req

    lowest = max(h * 1.001 if kind == "curved" else 1e-6 * length, 1e-9)
    highest = (width if width is not None else 4.0 * length) + h
    a_lo = _root_or_end(inner_gap, lowest, highest)
    a_hi = highest if width is None else _root_or_end(outer_gap, lowest, highest)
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
    )
    if a_lo <= a_hi:
        lo, hi = a_lo, a_hi
    else:  # the base alone is too narrow: search around where the two gaps are equal
        middle = _root_or_end(lambda a: inner_gap(a) - outer_gap(a), lowest, highest)
        half = max(0.05 * middle, 10 * xatol)
        lo, hi = max(lowest, middle - half), middle + half
    # a gain of a quarter of the offset's tolerance (2.5e-4 L by default): below the
    # wall tables' error (up to 3.6e-4 L, benchmarks/results.md)
    watch = _WatchedSteps(problem)
    a_best, (margin, built, reason), cache = _watched_search(
        watch, problem.evaluate, lo, hi, xatol, 0.25 * xatol, CHECK_BAND * length
    )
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
        evaluations=tuple(sorted(cache.items())),
        inputs=inputs,
        problem=problem,
    )


def _watched_search(
    watch: _WatchedSteps,
    plan_of: Callable[[float], tuple[float, tuple | None, str | None]],
    lo: float,
    hi: float,
    xatol: float,
    gain_tolerance: float,
    band: float,
) -> tuple[float, tuple[float, tuple | None, str | None], dict[float, float]]:
    """:func:`_search` of the watched steps' smallest margin over ``[lo, hi]`` (mm), the
    best offset then planned in full (``plan_of(a)``: its margin, carrier and reason);
    repeated with any step the plan shows that the search should have watched
    (:meth:`_WatchedSteps.missed`, ``band`` mm). Returns the best offset (mm), its plan
    and the margin (mm) at every offset tried (the plan's at the best one)."""
    cache: dict[float, float] = {}

    def evaluate(a: float) -> float:
        a = float(a)
        if a not in cache:
            cache[a] = watch.margin(a)
        return cache[a]

    planned: dict[float, tuple[float, tuple | None, str | None]] = {}
    while True:
        _search(evaluate, lo, hi, xatol, gain_tolerance, balance=watch.balance)
        a_best = max(cache, key=lambda a: cache[a])
        # the chosen offset's plan on the plan's own pressure grid (the search's is
        # coarser), every step
        if a_best not in planned:
            planned[a_best] = plan_of(a_best)
        built = planned[a_best][1]
        missed = watch.missed(a_best, cache[a_best], built[1] if built else None, band)
        if not missed:
            break
        # a step the search did not watch is below the watched ones' smallest margin
        # there: watched too, and the search repeated (carriers and margins kept)
        watch.add(missed)
        cache.clear()
    cache[a_best] = planned[a_best][0]
    return a_best, planned[a_best], cache


def _search(
    evaluate,
    lo: float,
    hi: float,
    xatol: float,
    gain_tolerance: float,
    rounds: int = 16,
    balance: Callable[[float], FloatArray | None] | None = None,
) -> None:
    """Maximise the smallest margin ``evaluate(a)`` over ``[lo, hi]`` (mm) to ``xatol``.

    The smallest margin is the least of many margins, each smooth and nearly linear in
    the offset, so near its maximum it is a kink between a rising and a falling branch
    (the inner and the outer wall, say). It starts where the base is centred in the
    scala (the middle of ``[lo, hi]``, which the base bounds set) and a twentieth of the
    interval on either side (on the side of the kink only, where ``balance`` tells it:
    :func:`_kink_side`). Each round models the two branches by lines through the
    evaluated offsets on either side of the best one (two points on a side) and
    evaluates where they meet, if that lies between the best offset and a neighbour; it
    stops when the margin found there is the best and within ``gain_tolerance`` (mm) of
    the lines' height (where the branches are linear, no offset gains more; the
    tolerance is below the wall tables' error, which the margins read).

    ``balance(a)`` (if given, :meth:`_WatchedSteps.balance`) tells where the kink lies:
    the walls' clearances at an end of the pressure range are equal there. With it the
    search also stops where the lines meet within half ``xatol`` of the best offset, its
    margin is within ``gain_tolerance`` of their height and the balance confirms that
    each line's points lie on one side of the kink (:func:`_on_two_branches`), or where
    the balance places the kink so near the best offset that it gains less than a
    quarter of ``gain_tolerance`` (:func:`_kink_at_best`); and where the lines give no
    new offset it evaluates where the balance changes sign next to the best offset,
    interpolated linearly (:func:`_sign_changes`).

    Else, with fewer than two points on a side, it evaluates where a side's line meets
    the best point's line of that slope reversed (the inner and the outer gap change
    alike with the offset). Without any of these it steps beyond a best offset at the
    end of those evaluated, or takes a golden-section point of the larger part of the
    bracket, and stops when the bracket is narrower than ``2 xatol``.
    """
    values: dict[float, float] = {}
    balances: dict[float, FloatArray | None] = {}

    def f(a: float) -> float:
        a = float(min(max(a, lo), hi))
        if a not in values:
            values[a] = evaluate(a)
            balances[a] = None if balance is None else balance(a)
        return a

    middle = 0.5 * (lo + hi)
    spread = max(0.05 * (hi - lo), 2.0 * xatol)
    f(middle)
    side = _kink_side(balances[middle])
    if side:  # one step towards the kink the ends' balance points to
        f(middle + side * spread)
    else:
        f(middle - spread)
        f(middle + spread)
    golden = 0.381966011250105
    for _ in range(rounds):
        xs = sorted(values)
        ys = [values[x] if math.isfinite(values[x]) else -1e300 for x in xs]
        points = list(zip(xs, ys, strict=True))
        b = int(np.argmax(ys))
        n = len(xs)
        lines = _two_line_meetings(points, b)
        near = [
            m for m in lines if abs(m[0] - xs[b]) <= 0.5 * xatol and ys[b] >= m[1] - gain_tolerance
        ]
        balanced = [balances[x] for x in xs]
        if any(_on_two_branches(balanced, m[2], m[3]) for m in near):
            return
        if _kink_at_best(xs, ys, balanced, b, 0.5 * xatol, 0.25 * gain_tolerance):
            return
        meetings = [m[:2] for m in lines if min(abs(m[0] - v) for v in xs) > 0.5 * xatol]
        if not meetings:
            kinks = _sign_changes(xs, balanced, b)
            # (nearer the offsets tried than the lines' points may be: the kink is
            # where the margin is largest, if the best offset is not close enough)
            kinks = [k for k in kinks if min(abs(k - v) for v in xs) > 0.05 * xatol]
            if kinks:
                f(kinks[0])
                continue
        if not lines:
            meetings = _one_line_meetings(points, b)
            meetings = [m for m in meetings if min(abs(m[0] - v) for v in xs) > 0.5 * xatol]
        if meetings:
            x, height = meetings[0]
            a = f(x)
            if values[a] >= ys[b] and values[a] >= height - gain_tolerance:
                return
            continue
        if (b == 0 and xs[0] > lo) or (b == n - 1 and xs[-1] < hi):
            if n == 1:
                return
            step = xs[1] - xs[0] if b == 0 else xs[-1] - xs[-2]
            f(xs[b] - step if b == 0 else xs[b] + step)
            continue
        left = xs[b - 1] if b > 0 else lo
        right = xs[b + 1] if b < n - 1 else hi
        if right - left < 2 * xatol:
            return
        # golden section into the larger part of the bracket
        x_b = xs[b]
        x = (
            x_b + golden * (right - x_b)
            if right - x_b > x_b - left
            else x_b - golden * (x_b - left)
        )
        if min(abs(x - v) for v in xs) <= 0.5 * xatol:
            return
        f(x)


#: The best pressure sits at an end of the range where the step's best margin is the
#: smaller of the walls' clearances there to within this (mm): the same tabulated row,
#: so equal but for rounding; off the end the margin gains (near the kink, with the
#: square of the distance to it).
AT_END = 1e-9


def _kink_at_best(
    xs: list[float],
    ys: list[float],
    balances: list[FloatArray | None],
    b: int,
    distance: float,
    gain_tolerance: float,
) -> bool:
    """Whether the kink lies at the best offset, number ``b`` of the sorted ``xs`` (mm,
    margins ``ys`` mm), as ``balances`` (:meth:`_WatchedSteps.balance`) tell it: at an
    end of the pressure range, the walls' difference has opposite signs at the two
    neighbours and changes sign within ``distance`` (mm) of the best offset
    (interpolated linearly); the best pressure sits at that end at a neighbour
    (:data:`AT_END`: on that side the margin is the end's smaller clearance, whose kink
    is where the two are equal) and nearly so at the best offset (its margin within
    ``gain_tolerance`` of that clearance); and the kink is so close that along the
    steeper of the chords to the neighbours no margin is more than ``gain_tolerance``
    (mm) above the best's."""
    if not 0 < b < len(xs) - 1:
        return False
    near = balances[b - 1 : b + 2]
    if any(v is None for v in near):
        return False
    left, best, right = (v for v in near if v is not None)
    slope = max(
        abs((ys[b] - ys[b - 1]) / (xs[b] - xs[b - 1])),
        abs((ys[b + 1] - ys[b]) / (xs[b + 1] - xs[b])),
    )
    for e in range(best.shape[0]):
        d_left, d_best, d_right = float(left[e, 0]), float(best[e, 0]), float(right[e, 0])
        at_end = [bool(v[e, 1] >= -AT_END) for v in (left, best, right)]
        # (the best offset, found next to the kink, may lie a little off the end's
        # branch: its margin then exceeds the end's clearance by the square of that)
        near_end = bool(best[e, 1] >= -gain_tolerance)
        if not (d_left * d_right < 0 and near_end and (at_end[0] or at_end[2])):
            continue
        i = b - 1 if d_left * d_best <= 0 else b  # the pair the sign changes between
        d0, d1 = (d_left, d_best) if i == b - 1 else (d_best, d_right)
        kink = xs[i] + (xs[i + 1] - xs[i]) * d0 / (d0 - d1)
        gap = abs(kink - xs[b])
        if gap <= distance and gap * slope <= gain_tolerance:
            return True
    return False


def _kink_side(balance: FloatArray | None) -> int:
    """Which way (-1, +1; 0 if it does not tell) the kink lies from an offset where the
    best pressure sits at an end of the range (:meth:`_WatchedSteps.balance`): where the
    inner less the outer wall's clearance at that end is positive, towards smaller
    offsets (the difference grows with the offset: the carrier's base moves away from the
    inner wall towards the outer one), else towards larger ones."""
    if balance is None:
        return 0
    for d, gap in balance.tolist():
        if gap >= -AT_END and math.isfinite(d) and d != 0.0:
            return -1 if d > 0 else 1
    return 0


def _sign_changes(xs: list[float], balances: list[FloatArray | None], b: int) -> list[float]:
    """Where the walls' difference at an end of the pressure range (``balances``,
    :meth:`_WatchedSteps.balance`, at the sorted offsets ``xs``, mm) changes sign
    between the best offset, number ``b``, and a neighbour, interpolated linearly (mm)."""
    out = []
    for i in (b - 1, b):
        if not 0 <= i < len(xs) - 1:
            continue
        u, v = balances[i], balances[i + 1]
        if u is None or v is None:
            continue
        for du, dv in zip(u[:, 0].tolist(), v[:, 0].tolist(), strict=True):
            if math.isfinite(du) and math.isfinite(dv) and du * dv < 0:
                out.append(xs[i] + (xs[i + 1] - xs[i]) * du / (du - dv))
    return out


def _two_line_meetings(
    points: list[tuple[float, float]], b: int
) -> list[tuple[float, float, tuple[int, int], tuple[int, int]]]:
    """Where the rising and the falling branch's lines meet, and their height there,
    between the best of ``points`` (sorted offsets mm, margins mm), number ``b``, and a
    neighbour, each line through two points of its side; with the numbers of the
    rising line's points and of the falling line's."""
    n = len(points)
    xs = [p[0] for p in points]
    out = []
    # the best offset on the rising branch: the kink lies to its right
    if b >= 1 and b + 2 < n:
        m = _meeting(points[b - 1], points[b], points[b + 1], points[b + 2])
        if m is not None and xs[b] < m[0] < xs[b + 1]:
            out.append((*m, (b - 1, b), (b + 1, b + 2)))
    # ... or on the falling branch: to its left
    if b >= 2 and b + 1 < n:
        m = _meeting(points[b - 2], points[b - 1], points[b], points[b + 1])
        if m is not None and xs[b - 1] < m[0] < xs[b]:
            out.append((*m, (b - 2, b - 1), (b, b + 1)))
    return out


def _on_two_branches(
    balances: list[FloatArray | None], rising: tuple[int, int], falling: tuple[int, int]
) -> bool:
    """Whether the points numbered ``rising`` and ``falling`` lie on the two branches,
    as ``balances`` (:meth:`_WatchedSteps.balance`) tell it: at an end of the pressure
    range the walls' difference has one sign at both ``rising`` and the other at both
    ``falling``, and the best pressure sits at that end (:data:`AT_END`) at both of one
    pair and at neither of the other (the kink between them, not a chord
    across it taken for a branch)."""
    values = [balances[i] for i in (*rising, *falling)]
    if any(v is None for v in values):
        return False
    rows = [v for v in values if v is not None]
    for e in range(rows[0].shape[0]):
        d = [float(v[e, 0]) for v in rows]
        at_end = [bool(v[e, 1] >= -AT_END) for v in rows]
        sides = d[0] * d[1] > 0 and d[2] * d[3] > 0 and d[1] * d[2] < 0
        ends = at_end[0] == at_end[1] and at_end[2] == at_end[3] and at_end[1] != at_end[2]
        if sides and ends:
            return True
    return False


def _one_line_meetings(points: list[tuple[float, float]], b: int) -> list[tuple[float, float]]:
    """As :func:`_two_line_meetings` where a side has a single point: through the best
    point, a line of the other side's slope reversed."""
    n = len(points)
    xs = [p[0] for p in points]
    out = []
    left = (points[b - 2], points[b - 1]) if b >= 2 else None
    right = (points[b + 1], points[b + 2]) if b + 2 < n else None
    # one side with a single point: through the best point, a line of the other side's
    # slope reversed
    x_b, y_b = points[b]
    for far, near in ((right, b + 1), (left, b - 1)):
        if far is None or not 0 <= near < n:
            continue
        (x1, y1), (x2, y2) = far
        m = _meeting((x_b, y_b), (x_b + 1.0, y_b - (y2 - y1) / (x2 - x1)), *far)
        if m is not None and min(x_b, xs[near]) < m[0] < max(x_b, xs[near]):
            out.append(m)
    if out or not 0 < b < n - 1:
        return out
    # one point on each side: the chord to one of them, and through the other a line of
    # that chord's slope reversed
    for i_near, i_far in ((b - 1, b + 1), (b + 1, b - 1)):
        (x_n, y_n), (x_f, y_f) = points[i_near], points[i_far]
        slope = (y_b - y_n) / (x_b - x_n)
        m = _meeting((x_n, y_n), (x_b, y_b), (x_f, y_f), (x_f + 1.0, y_f - slope))
        if m is not None and min(x_b, x_f) < m[0] < max(x_b, x_f):
            out.append(m)
    return out


def _meeting(
    p1: tuple[float, float],
    p2: tuple[float, float],
    q1: tuple[float, float],
    q2: tuple[float, float],
) -> tuple[float, float] | None:
    """Where the line through ``p1, p2`` meets the one through ``q1, q2``, and its height."""
    s1 = (p2[1] - p1[1]) / (p2[0] - p1[0])
    s2 = (q2[1] - q1[1]) / (q2[0] - q1[0])
    if not (math.isfinite(s1) and math.isfinite(s2)) or s1 == s2:
        return None
    x = (q1[1] - p1[1] + s1 * p1[0] - s2 * q1[0]) / (s1 - s2)
    return x, p1[1] + s1 * (x - p1[0])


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
    #: the carriers made so far, by offset (the chosen one is planned again)
    made: dict = field(default_factory=dict, compare=False, repr=False)
    #: the last synthesis's shape-optimal cone less its least-squares cone (mm)
    made_shift: dict = field(default_factory=dict, compare=False, repr=False)

    def carrier(self, a: float) -> tuple[Design | None, SynthesisResult | None, str | None]:
        """The carrier synthesised for offset ``a`` (mm) and its synthesis, or the reason
        it cannot be made (kept: the search's best offset is then planned in full)."""
        if a not in self.made:
            if len(self.made) > 64:
                self.made.clear()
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
                cone_start_shift=self.made_shift.get("cone"),
            )
        except UnreachableTargetError as exc:
            return None, None, str(exc)
        # the shape-optimal cone less the least-squares one: where the next offset's fit
        # starts (nearly the same at a neighbouring offset)
        fitted = [synthesis.get(label).parameters for label in _CONES]
        self.made_shift["cone"] = tuple(
            fitted[1][key] - fitted[0][key] for key in ("tip_radius_mm", "base_radius_mm")
        )
        design = replace(
            synthesis.get(self.profile).design,
            name=self.name,
            description=f"{self.kind} carrier designed for insertability in {anat.name} "
            f"(a = {a:.4g} mm, {self.profile})",
        )
        return design, synthesis, None

    def search_margin(self, a: float) -> tuple[float, str | None]:
        """What the search maximises at offset ``a`` (mm): the smallest of the steps' best
        margins (mm; :func:`fluidrod.insertion.best_margins`, from the walls' tables on
        the search's pressure grid), and a reason when the carrier cannot be made or
        leaves the mouldable radii."""
        design, _, reason = self.carrier(a)
        if design is None:
            return -math.inf, reason
        margins = self.step_margins(a, range(self.steps))
        return self._mouldable(design, float(np.min(margins)))

    def step_margins(self, a: float, steps: Iterable[int]) -> FloatArray:
        """The best margins (mm) of the plan's steps numbered ``steps`` (from 0) for the
        carrier of offset ``a`` (mm), as :meth:`search_margin` reads them (each step's
        alone: the same values whichever others are asked for); -inf where the carrier
        cannot be made."""
        return self.step_peaks(a, steps)[0]

    def step_peaks(self, a: float, steps: Iterable[int]) -> tuple[FloatArray, FloatArray | None]:
        """:meth:`step_margins` (mm) and the steps' clearances to each wall at 0 and at
        the pressure limit (mm, ``(steps, walls, 2)``; None where the carrier cannot be
        made)."""
        indices = list(steps)
        design, _, _ = self.carrier(a)
        if design is None:
            return np.full(len(indices), -math.inf), None
        length = design.length
        return best_margins(
            design,
            self.anatomy,
            free_lengths=[length * (j + 1) / self.steps for j in indices],
            clearance=self.clearance,
            stylet=self.stylet,
            pressure_step=SEARCH_PRESSURE_STEP,
            end_clearances=True,
        )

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


#: At the chosen offset every step is planned; one the search did not watch whose best
#: margin there is within this fraction of L of the smallest (2e-3 L, five times the
#: tables' largest measured error, which separates the plan's exact margins from the
#: search's tabulated ones) is watched too and the search repeated.
CHECK_BAND = 2e-3


class _WatchedSteps:
    """The design search's objective over the steps that can bind: the smallest margin
    is a minimum over the plan's steps, nearly always the last one's (the longest free
    part), so the search computes only the last step, and :meth:`missed` checks the
    others at the chosen offset (any that binds there is watched too and the search
    repeated)."""

    def __init__(self, problem: _Problem) -> None:
        self.problem = problem
        #: the steps watched (indices from 0)
        self.watched: list[int] = [problem.steps - 1]
        #: each step's best margin (mm) by offset (mm) and step
        self.known: dict[float, dict[int, float]] = {}
        #: each step's clearances to the walls at the ends of the pressure range (mm,
        #: ``(walls, 2)``) by offset (mm) and step
        self.ends: dict[float, dict[int, FloatArray]] = {}
        #: the offsets (mm) whose carrier leaves the mouldable radii (as :meth:`margin`
        #: found)
        self.unmouldable: set[float] = set()

    def margin(self, a: float) -> float:
        """The smallest best margin (mm) over the watched steps at offset ``a`` (mm),
        lowered where the carrier leaves the mouldable radii."""
        known = self._margins(a, self.watched)
        value = min(known[j] for j in self.watched)
        if not math.isfinite(value):
            return value
        design = self.problem.carrier(a)[0]
        assert design is not None
        value, reason = self.problem._mouldable(design, value)
        if reason is not None:
            self.unmouldable.add(a)
        return value

    def missed(
        self, a: float, smallest: float, plan: InsertionPlan | None, band: float
    ) -> list[int]:
        """The steps (indices from 0) not watched whose best margin at offset ``a`` (mm)
        is below ``smallest`` (mm, the watched steps' there): none, and ``a`` is the
        optimum of all the steps as of the watched ones, as every step's margin is at
        least the smallest. The steps checked are those whose best margin in ``plan``
        (``a``'s, every step with exact clearances) is within ``band`` (mm) of the plan's
        smallest; the others cannot be below it (the plan's margins and the search's
        differ by the tables' error, a fraction of ``band``)."""
        if plan is None or not math.isfinite(smallest):
            return []
        margins = [s.best_margin for s in plan.steps]
        finite = [m for m in margins if m is not None]
        if not finite:
            return []
        lowest = min(finite)
        near = [
            j
            for j, m in enumerate(margins)
            if j not in self.watched and m is not None and m <= lowest + band
        ]
        if not near:
            return []
        known = self._margins(a, near)
        return [j for j in near if known[j] < smallest]

    def balance(self, a: float) -> FloatArray | None:
        """Where the search's objective has its kink, as the ends of the pressure range
        tell it, for the watched step at offset ``a`` (mm, after :meth:`margin`): for 0
        and for the pressure limit (rows), the inner less the outer wall's clearance
        there (mm) and the smaller of the two less the required clearance less the
        step's best margin (mm, at most 0; 0 where the best pressure sits at that end),
        ``(2, 2)``. None without an outer wall or a carrier, with more than one step
        watched or outside the mouldable radii: the objective is then not that step's
        margin alone, and its kinks may be others. Where the best pressure leaves an end
        as the offset changes, the margin's branches meet (one side balances the walls
        at a pressure inside the range, on the other one wall binds at the end), and the
        two walls' clearances at that end are equal there."""
        known, ends = self.known.get(a, {}), self.ends.get(a, {})
        if len(self.watched) != 1 or self.watched[0] not in known or self.watched[0] not in ends:
            return None
        j = self.watched[0]
        walls = ends[j]
        if walls.shape[0] < 2 or a in self.unmouldable:
            return None
        smaller = walls.min(axis=0) - self.problem.clearance - known[j]
        return np.stack([walls[0] - walls[1], smaller], axis=1)

    def _margins(self, a: float, steps: list[int]) -> dict[int, float]:
        """The best margins (mm) by step at offset ``a`` (mm), ``steps`` computed where
        they are not known yet."""
        known = self.known.setdefault(a, {})
        todo = [j for j in steps if j not in known]
        if todo:
            margins, ends = self.problem.step_peaks(a, todo)
            known.update(zip(todo, margins.tolist(), strict=True))
            if ends is not None:
                self.ends.setdefault(a, {}).update(zip(todo, ends, strict=True))
        return known

    def add(self, steps: list[int]) -> None:
        """Watch ``steps`` (indices from 0) too."""
        self.watched = sorted(set(self.watched) | set(steps))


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
