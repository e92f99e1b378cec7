r"""Insertion planning with a stylet and fluidic actuation (docs/model.md, insertion).

The stylet holds the proximal part straight and stays put at the stylet tip while the
carrier is pushed on, so at step ``i`` of ``n`` a distal free length
``Lf = i L / n`` has left it. The free part is clamped at the stylet tip, tangent to the
stylet axis, with the carrier's own radius and intrinsic curvature at each material
point (:func:`fluidrod.model.rod.shape`). For each step fluidrod finds

1. the pressure of the paper's procedure: raise ``p`` from 0 in steps ``dp``; at the
   first violation of the clearance take the previous step. A straight carrier takes
   the **highest** admissible pressure so reached, a curved carrier the **lowest**
   admissible one. (When ``p = 0`` itself is not admissible, the search first raises
   ``p`` until it is; the paper's text does not cover that case.)
2. the exact admissible window ``[p_min, p_max]`` from both walls, by Brent root
   finding on the clearances bracketed on the same grid, and the exact pressure at
   its edge (``p_max`` straight, ``p_min`` curved).

The clearance is the smallest signed distance from the carrier's outline in the plane
(both sides along the whole free part and the tip face) to each wall; penetration is
negative. Inner and outer stylets are modelled alike (both clamp the carrier at the
stylet tip, tangent to its axis); the choice is recorded. Lengths in mm, pressures in
MPa (reported also in bar).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.model.rod import FreePart, Shape, resolutions
from fluidrod.numerics.curves import WallDistance
from fluidrod.planning.contact import (
    DEFAULT_FRICTION,
    ContactEquilibrium,
    ContactWall,
    check_friction,
    contact_equilibrium,
    forces_at_scale,
)
from fluidrod.planning.stylet import facing_walls, stylet_tip
from fluidrod.planning.walls import WallTables, walls_key
from fluidrod.schema import check_count
from fluidrod.units import BAR, as_internal, as_length

__all__ = [
    "MAX_GRID",
    "MAX_STEPS",
    "InsertionPlan",
    "InsertionStep",
    "WallClearance",
    "best_margins",
    "plan_insertion",
    "plan_walls",
]

#: Most steps of a plan.
MAX_STEPS = 1000
#: Most pressures of a step's scan (the pressure limit over the pressure step).
MAX_GRID = 100_000

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class WallClearance:
    """Smallest clearance to one wall and where it occurs.

    Attributes
    ----------
    clearance : float
        Signed smallest distance (mm); negative means penetration.
    carrier_s : float
        Free coordinate (mm from the stylet tip) of the carrier point where it occurs.
    side : str
        ``"left"``, ``"right"`` or ``"tip"`` of the carrier's outline.
    point : tuple
        That point (mm).
    wall_s : float
        Arc length of the nearest wall point (mm, negative on the straight part).
    """

    clearance: float
    carrier_s: float
    side: str
    point: tuple[float, float]
    wall_s: float

    def to_dict(self) -> dict:
        return {
            "clearance_mm": self.clearance,
            "carrier_s_mm": self.carrier_s,
            "side": self.side,
            "point_mm": list(self.point),
            "wall_s_mm": self.wall_s,
        }


@dataclass(frozen=True, repr=False)
class InsertionStep:
    """One step of an insertion plan (pressures in MPa, lengths in mm)."""

    index: int
    free_length: float
    free_length_fraction: float
    pressure_grid: float | None
    pressure_exact: float | None
    window: tuple[float, float] | None
    windows: tuple[tuple[float, float], ...]
    window_reason: str
    inner: WallClearance
    outer: WallClearance | None
    inner_at_grid: float | None
    outer_at_grid: float | None
    outline: FloatArray = field(repr=False)
    fibre: FloatArray = field(repr=False)
    #: smallest clearance to both walls less the required one (mm) at ``pressure_exact``
    #: (with the centred rule where there is no window: at the least bad pressure)
    margin: float | None = None
    #: the pressure (MPa) of ``margin``: ``pressure_exact``, or with the centred rule and
    #: no window the pressure of the largest (negative) margin
    margin_pressure: float | None = None
    #: with the centred rule: the largest smallest margin (mm) over all pressures (the
    #: centred pressure's ``margin`` is within 10 % of it)
    best_margin: float | None = None
    #: with contact: the equilibrium against the walls at ``contact_pressure`` (None for a
    #: step with a window, whose force is 0, or without contact at that pressure)
    contact: ContactEquilibrium | None = field(default=None, repr=False)
    #: with contact: the pressure (MPa) of the step: ``pressure_exact`` where there is a
    #: window, else the one with the smallest largest contact force
    contact_pressure: float | None = None
    contact_checked: bool = False

    @property
    def clearance_pressure(self) -> float:
        """The pressure (MPa) of :attr:`inner` and :attr:`outer`, the step's exact
        clearances: its pressure where it has a window, else the least bad one (centred
        rule) or 0 (paper rule)."""
        for p in (self.margin_pressure, self.pressure_exact):
            if p is not None:
                return float(p)
        return 0.0

    @property
    def contact_force(self) -> float:
        """Sum of the normal contact forces (N, model scale); 0 without contact."""
        return 0.0 if self.contact is None else self.contact.normal_force

    @property
    def max_contact_force(self) -> float:
        """The largest contact force (N, model scale); 0 without contact."""
        return 0.0 if self.contact is None else self.contact.max_force

    def __repr__(self) -> str:
        p = "no pressure" if self.pressure_exact is None else f"{self.pressure_exact / BAR:.3g} bar"
        window = (
            "no window"
            if self.window is None
            else f"window {self.window[0] / BAR:.3g}-{self.window[1] / BAR:.3g} bar"
        )
        margin = "" if self.margin is None else f", margin {self.margin:.3g} mm"
        return (
            f"InsertionStep({self.index}, free length {self.free_length:.4g} mm, {p}, "
            f"{window}{margin})"
        )

    def to_dict(self, with_contour: bool = False, scale: float = 1.0) -> dict:
        """JSON-ready (``scale``: the plan's model scale, for the forces at 1:1)."""

        def bar(p: float | None) -> float | None:
            return None if p is None else p / BAR

        out: dict = {
            "step": self.index,
            "free_length_mm": self.free_length,
            "free_length_fraction": self.free_length_fraction,
            "pressure_bar": bar(self.pressure_grid),
            "pressure_exact_bar": bar(self.pressure_exact),
            "window_bar": None if self.window is None else [bar(v) for v in self.window],
            "windows_bar": [[bar(a), bar(b)] for a, b in self.windows],
            "window_reason": self.window_reason,
            "clearance_inner_mm": self.inner.clearance,
            "clearance_outer_mm": None if self.outer is None else self.outer.clearance,
            "clearance_pressure_bar": bar(self.clearance_pressure),
            "inner": self.inner.to_dict(),
            "outer": None if self.outer is None else self.outer.to_dict(),
            "clearance_inner_at_grid_pressure_mm": self.inner_at_grid,
            "clearance_outer_at_grid_pressure_mm": self.outer_at_grid,
            "margin_mm": self.margin,
            "margin_pressure_bar": bar(self.margin_pressure),
            "best_margin_mm": self.best_margin,
        }
        if self.contact_checked:
            out["contact_pressure_bar"] = bar(self.contact_pressure)
            out["contact_force_N"] = self.contact_force
            out["max_contact_force_N"] = self.max_contact_force
            out["contact_force_at_1to1_mN"] = 1e3 * forces_at_scale(self.contact_force, scale)
            out["max_contact_force_at_1to1_mN"] = 1e3 * forces_at_scale(
                self.max_contact_force, scale
            )
            out["insertion_force_N"] = 0.0 if self.contact is None else self.contact.insertion_force
            out["contacts"] = (
                [] if self.contact is None else [c.to_dict(scale) for c in self.contact.contacts]
            )
        if with_contour:
            out["outline_mm"] = self.outline.tolist()
            out["fibre_mm"] = self.fibre.tolist()
        return out


def _bar_list(pressures: FloatArray) -> str:
    """``[0.54, 1.02, -, ...]``: pressures (MPa) in bar, '-' where there is none."""
    return "[" + ", ".join("-" if np.isnan(p) else f"{p / BAR:.3g}" for p in pressures) + "]"


_HTML_COLUMNS = (
    "step",
    "free_length_mm",
    "pressure_exact_bar",
    "window_min_bar",
    "window_max_bar",
    "clearance_inner_mm",
    "clearance_outer_mm",
    "margin_mm",
)


@dataclass(frozen=True, repr=False)
class InsertionPlan:
    """A whole insertion plan (see module docstring)."""

    design: str
    anatomy: str
    kind: str
    stylet: str
    length: float
    required_clearance: float
    pressure_step: float
    max_pressure: float
    stylet_position: float
    scale: float
    steps: tuple[InsertionStep, ...]
    warnings: tuple[str, ...] = ()
    #: how each step's pressure is chosen: ``"paper"`` (the window's edge) or
    #: ``"centred"`` (the largest smallest margin to both walls)
    rule: str = "paper"
    #: the fibre-to-inner-wall offset at the stylet tip (mm) and the quadrature's
    #: tolerance the plan used (to rebuild its steps: :func:`plan_walls`)
    offset: float | None = None
    tolerance: float = 3e-4
    field_spacing: float = 1 / 80

    @property
    def feasible(self) -> bool:
        """Whether every step has an admissible pressure."""
        return all(s.pressure_exact is not None for s in self.steps)

    @property
    def min_margin(self) -> float | None:
        """Smallest margin (mm) over the steps (``None`` if some step has none)."""
        margins = [s.margin for s in self.steps]
        return None if any(m is None for m in margins) else min(margins)  # type: ignore[type-var]

    @property
    def pressures_grid(self) -> FloatArray:
        return np.array(
            [np.nan if s.pressure_grid is None else s.pressure_grid for s in self.steps]
        )

    @property
    def pressures_exact(self) -> FloatArray:
        return np.array(
            [np.nan if s.pressure_exact is None else s.pressure_exact for s in self.steps]
        )

    def to_dict(self, with_contour: bool = False) -> dict:
        return {
            "design": self.design,
            "anatomy": self.anatomy,
            "kind": self.kind,
            "stylet": self.stylet,
            "length_mm": self.length,
            "required_clearance_mm": self.required_clearance,
            "required_clearance_percent_of_L": 100 * self.required_clearance / self.length,
            "pressure_step_bar": self.pressure_step / BAR,
            "max_pressure_bar": self.max_pressure / BAR,
            "stylet_position_mm": self.stylet_position,
            "scale": self.scale,
            "rule": self.rule,
            "feasible": self.feasible,
            "feasible_steps": sum(s.pressure_exact is not None for s in self.steps),
            "min_margin_mm": self.min_margin,
            "warnings": list(self.warnings),
            "steps": [s.to_dict(with_contour, self.scale) for s in self.steps],
        }

    def __repr__(self) -> str:
        feasible = sum(s.pressure_exact is not None for s in self.steps)
        margin = "" if self.min_margin is None else f", smallest margin {self.min_margin:.3g} mm"
        return (
            f"InsertionPlan({self.design!r} in {self.anatomy!r}, {self.rule} rule, "
            f"{feasible}/{len(self.steps)} steps feasible{margin}, "
            f"pressures {_bar_list(self.pressures_exact)} bar)"
        )

    def _repr_html_(self) -> str:
        from fluidrod.display import html_table

        header, rows = self.csv_rows()
        keep = [header.index(k) for k in _HTML_COLUMNS]
        return html_table(
            [header[i] for i in keep],
            ([r[i] for i in keep] for r in rows),
            caption=repr(self),
        )

    def to_frame(self) -> Any:
        """One row per step (the columns of the plan's CSV): a pandas DataFrame."""
        from fluidrod.display import data_frame

        return data_frame(*self.csv_rows())

    def csv_rows(self) -> tuple[list[str], list[list[object]]]:
        header = [
            "step",
            "free_length_mm",
            "free_length_fraction",
            "pressure_bar",
            "pressure_exact_bar",
            "window_min_bar",
            "window_max_bar",
            "clearance_inner_mm",
            "inner_at_s_mm",
            "clearance_outer_mm",
            "outer_at_s_mm",
            "clearance_pressure_bar",
            "margin_mm",
            "window_reason",
        ]
        rows = []
        for s in self.steps:
            d = s.to_dict()
            rows.append(
                [
                    s.index,
                    s.free_length,
                    s.free_length_fraction,
                    d["pressure_bar"],
                    d["pressure_exact_bar"],
                    None if s.window is None else s.window[0] / BAR,
                    None if s.window is None else s.window[1] / BAR,
                    s.inner.clearance,
                    s.inner.carrier_s,
                    None if s.outer is None else s.outer.clearance,
                    None if s.outer is None else s.outer.carrier_s,
                    s.clearance_pressure / BAR,
                    s.margin,
                    s.window_reason,
                ]
            )
        return header, rows


class _StepModel:
    """Clearances of one step's free part as a function of pressure (vectorised)."""

    def __init__(
        self,
        design: Design,
        free_length: float,
        origin: tuple[float, float],
        direction: float,
        inner: WallDistance,
        outer: WallDistance | None,
        tolerance: float,
        max_pressure: float,
        tip_points: int = 5,
        free_part: FreePart | None = None,
    ) -> None:
        self.inner = inner
        self.outer = outer
        #: the walls present (the inner one, and the outer one if the anatomy has it)
        self._walls = [w for w in (inner, outer) if w is not None]
        self.tip_points = tip_points
        #: exact smallest clearances (mm) by (wall's index in ``_walls``, pressure in MPa)
        self._exact: dict[tuple[int, float], float] = {}
        #: :meth:`exact`'s results by pressure (MPa)
        self._records: dict[float, tuple] = {}
        if free_part is None:
            free_part = _free_parts(
                design, [free_length], origin, direction, tolerance, max_pressure
            )[0]
        self.free_part = free_part

    def shape(self, pressures: FloatArray) -> Shape:
        return self.free_part(pressures)

    def clearances(self, pressures: FloatArray, required: float) -> tuple[FloatArray, FloatArray]:
        """Smallest signed clearance (mm) to the inner and the outer wall (``inf``
        without one) per pressure (MPa).

        Taken from the tabulated distances, except that every value within the table's
        error of ``required`` (mm) is recomputed exactly, so that no decision against
        the required clearance depends on the table.
        """
        rows = self.rows(pressures, required)
        inf = np.full(len(pressures), np.inf)
        return rows[0], (rows[1] if self.outer is not None else inf)

    def rows(self, pressures: FloatArray, required: float) -> FloatArray:
        """The clearances (mm) of :meth:`clearances`, one row per wall present (W, P);
        the exact ones are kept (Brent's method starts from them)."""
        outlines = self.shape(pressures).outline(self.tip_points)
        rows = []
        for i, wall in enumerate(self._walls):
            c = wall.signed(outlines).min(axis=1)
            near = np.abs(c - required) <= wall.table_error
            if np.any(near):
                c[near] = wall.smallest(outlines[near])[0]
                for p, value in zip(pressures[near], c[near], strict=True):
                    self._exact[(i, float(p))] = float(value)
            rows.append(c)
        return np.array(rows)

    def smallest(self, pressures: FloatArray, required: float) -> FloatArray:
        """The smallest clearance (mm) to both walls at ``pressures`` (MPa), from the
        tables, exact within their error of ``required`` (mm)."""
        return np.asarray(self.rows(pressures, required).min(axis=0), dtype=float)

    def edges(
        self, pressures: FloatArray, wall: WallDistance, required: float, xtol: float
    ) -> Callable[[int], float]:
        """The window edges of one wall: for a change of side of its scanned clearance
        between ``pressures`` k-1 and k (MPa), the pressure where its exact clearance
        equals ``required`` (mm; :func:`scipy.optimize.brentq` to ``xtol`` MPa on
        :meth:`clearance`, from the scan's exact values at the ends), as a function of k."""

        def excess(p: float) -> float:
            return self.clearance(p, wall) - required

        def search(k: int) -> float:
            return float(brentq(excess, pressures[k - 1], pressures[k], xtol=xtol))

        return search

    def tabulated(self, pressures: FloatArray) -> FloatArray:
        """The smallest clearance (mm) to each wall (W, P) at ``pressures`` (MPa) from the
        walls' tables (within their ``table_error``), none recomputed (no value is near
        a required clearance of -inf)."""
        return self.rows(pressures, -math.inf)

    def smallest_exact(self, pressure: float) -> float:
        """Smallest exact clearance (mm) to both walls at one pressure (MPa)."""
        return min(self.clearance(pressure, wall) for wall in self._walls)

    def clearance(self, pressure: float, wall: WallDistance) -> float:
        """Smallest exact signed clearance (mm) to one of the walls at one pressure (MPa)."""
        index = next(i for i, w in enumerate(self._walls) if w is wall)
        key = (index, float(pressure))
        if key not in self._exact:
            outline = self.shape(np.array([pressure])).outline(self.tip_points)
            self._exact[key] = float(wall.smallest(outline)[0][0])
        return self._exact[key]

    def exact(
        self, pressure: float
    ) -> tuple[FloatArray, FloatArray, WallClearance, WallClearance | None]:
        """Fibre (N, 2) mm, outline (M, 2) mm and exact clearances (distance to the wall
        polylines from every outline point: the reported clearance is exact however deep
        the outline lies beyond the wall) at one pressure."""
        key = float(pressure)
        if key in self._records:
            return self._records[key]
        sh = self.shape(np.array([pressure]))
        outline = sh.outline(self.tip_points)[0]
        fibre = sh.fibre(0)
        distances = [wall(outline) for wall in self._walls]
        inner = self._nearest(outline, *distances[0])
        outer = None if self.outer is None else self._nearest(outline, *distances[1])
        self._records[key] = (fibre, outline, inner, outer)
        return fibre, outline, inner, outer

    def _nearest(self, outline: FloatArray, signed: FloatArray, foot: FloatArray) -> WallClearance:
        """The smallest of the outline's signed distances ``signed`` (mm) to a wall, with
        the foot arc lengths ``foot`` (mm), and where it occurs."""
        k = int(np.argmin(signed))
        s = self.free_part.s
        n = len(s)
        if k < n:
            side, carrier_s = "left", float(s[k])
        elif k < n + self.tip_points:
            side, carrier_s = "tip", float(s[-1])
        else:
            side, carrier_s = "right", float(s[2 * n + self.tip_points - 1 - k])
        return WallClearance(
            float(signed[k]),
            carrier_s,
            side,
            (float(outline[k, 0]), float(outline[k, 1])),
            float(foot[k]),
        )


def _free_parts(
    design: Design,
    free_lengths: list[float],
    origin: tuple[float, float],
    direction: float,
    tolerance: float,
    max_pressure: float,
) -> list[FreePart]:
    """The steps' free parts (set up in one pass), each at the resolution that meets
    ``tolerance`` over the whole pressure range up to ``max_pressure`` (MPa)."""
    g, material = design.geometry, design.material
    intervals = resolutions(g, material, [0.0, max_pressure], free_lengths, tolerance)
    return FreePart.of_lengths(g, material, free_lengths, intervals, origin, direction)


def _feasible_intervals(
    g: FloatArray, edge: Callable[[int], float], top: float
) -> list[tuple[float, float]]:
    """Intervals of ``[0, top]`` (MPa) where the clearance is at least the required one,
    from its excess ``g`` (mm) on the scanned pressures and ``edge(k)``, the pressure
    where it changes side between pressures k-1 and k."""
    intervals = []
    ok = g >= 0
    start = 0.0 if ok[0] else None
    for k in np.nonzero(ok[1:] != ok[:-1])[0] + 1:  # where the sign changes
        root = edge(int(k))
        if ok[k]:
            start = root
        else:
            intervals.append((start if start is not None else 0.0, root))
            start = None
    if start is not None:
        intervals.append((start, top))
    return intervals


def _intersect(
    a: list[tuple[float, float]], b: list[tuple[float, float]]
) -> list[tuple[float, float]]:
    out = []
    for lo1, hi1 in a:
        for lo2, hi2 in b:
            lo, hi = max(lo1, lo2), min(hi1, hi2)
            if lo <= hi:
                out.append((lo, hi))
    return sorted(out)


def _describe_sets(name: str, intervals: list[tuple[float, float]], top: float) -> str:
    if not intervals:
        return f"the {name} wall admits no pressure up to {top / BAR:.4g} bar"
    parts = [f"{lo / BAR:.4g}-{hi / BAR:.4g} bar" for lo, hi in intervals]
    return f"the {name} wall admits {', '.join(parts)}"


def _wall_distances(
    anat: Anatomy,
    length: float,
    foot: tuple[float, float],
    reach: float,
    spacing: float,
    band: float,
    tables: WallTables,
) -> tuple[WallDistance, WallDistance | None]:
    """Distance to both walls, tabulated once per anatomy, scale, carrier length and
    stylet position (kept in ``tables``).

    The grid covers every place the carrier can reach (``reach`` mm around ``foot``,
    the stylet's foot on the inner wall, rounded up to a quarter of ``length`` and
    widened to a lattice of ten spacings) at a spacing of ``spacing`` × L within
    ``band`` mm of the walls; there the
    tabulated distance is within √2 spacing of the exact one (bilinear
    interpolation of a 1-Lipschitz function), and about spacing²/(8R) for a smooth wall
    (R: distance to the wall's centre of curvature; measured in benchmarks/results.md).
    Centred on the foot, not the stylet tip, and with the reach rounded up, the box is
    the same for the offsets and radii a design search tries: one table per patient.
    """
    # the tables' corners on a lattice of their coarse step: a foot moved by a rounding
    # error (an offset read back from a file) gives the same tables
    step = 10.0 * spacing * length
    # (at least 1.5 L: a carrier's offset and four radii are less than half its length)
    quarter = 0.25 * length
    reach = max(1.5 * length, math.ceil(reach / quarter - 1e-9) * quarter)
    lower = np.floor((np.asarray(foot) - reach) / step) * step
    upper = np.ceil((np.asarray(foot) + reach) / step) * step
    key = (
        "distances",
        walls_key(anat),
        length,
        tuple(lower.tolist()),
        tuple(upper.tolist()),
        spacing,
        band,
    )

    def build() -> tuple[WallDistance, WallDistance | None]:
        inner = anat.inner_distance(extension=length)
        outer = None if anat.outer is None else anat.outer_distance(extension=length)
        for wall in (inner, outer):
            if wall is not None:
                wall.build_field(lower, upper, spacing=spacing * length, band=band)
        return inner, outer

    return tables.get(key, build)


def _design_walls(
    design: Design,
    anat: Anatomy,
    offset: float,
    stylet_position: float,
    required: float,
    field_spacing: float,
    tables: WallTables,
) -> tuple[tuple[float, float], float, Anatomy, float, WallDistance, WallDistance | None]:
    """A plan's stylet tip (mm), clamp angle (rad), facing walls, target length (mm) and
    the walls' tabulated distances, for a carrier at ``offset`` (mm) from the inner wall
    with the stylet at ``stylet_position`` (mm) and ``required`` clearance (mm)."""
    length = design.length
    origin, direction = stylet_tip(anat, offset, stylet_position)
    foot, _ = stylet_tip(anat, 0.0, stylet_position)
    radius = float(np.max(design.geometry.radius(design.geometry.sample_points(65))))
    reach = length + abs(offset) + 4.0 * radius
    facing, target_length = facing_walls(anat, offset, stylet_position, length, tables)
    # the table is exact-noded to well past the required clearance; any scanned value
    # within the table's error of the required clearance is recomputed exactly
    band = max(0.03 * length, required + 4.0 * field_spacing * length)
    inner, outer = _wall_distances(facing, length, foot, reach, field_spacing, band, tables)
    return origin, direction, facing, target_length, inner, outer


@dataclass(frozen=True)
class _PlanSetup:
    """What every step of a plan shares (lengths mm, pressures MPa)."""

    anat: Anatomy
    facing: Anatomy
    offset: float
    length: float
    required: float
    top: float
    pressure_step: float
    xtol: float
    tolerance: float
    free_lengths: list[float]
    grid: FloatArray
    grid_exact: FloatArray
    origin: tuple[float, float]
    direction: float
    inner: WallDistance
    outer: WallDistance | None
    parts: list[FreePart]
    warnings: list[str]


def _plan_setup(
    design: Design,
    anatomy: Anatomy,
    steps: int,
    free_lengths: Sequence[float] | None,
    pressure_step: float,
    clearance: float | None,
    max_pressure: float | None,
    stylet: str,
    stylet_position: float,
    offset: float | None,
    tolerance: float,
    field_spacing: float,
    pressure_tolerance: float | None,
    tables: WallTables | None,
) -> _PlanSetup:
    """The inputs of :func:`plan_insertion` checked and converted, and what its steps
    share: the pressure grid, the walls' tables and the steps' free parts."""
    if stylet not in ("inner", "outer"):
        raise InputError(f"stylet: {stylet!r}; expected 'inner' or 'outer'")
    pressure_step = _finite(
        as_internal(pressure_step, "pressure", "pressure_step"), "pressure_step"
    )
    clearance = (
        None
        if clearance is None
        else _finite(as_length(clearance, "clearance", design.length), "clearance")
    )
    max_pressure = (
        None
        if max_pressure is None
        else _finite(as_internal(max_pressure, "pressure", "max_pressure"), "max_pressure")
    )
    stylet_position = _finite(
        as_internal(stylet_position, "length", "stylet_position"), "stylet_position"
    )
    offset = None if offset is None else _finite(as_internal(offset, "length", "offset"), "offset")
    length = design.length
    anat = anatomy.at_scale(design.scale)
    a = design.target_offset if offset is None else offset
    if a is None:
        raise InputError(
            f"design {design.name!r} has no target_offset; give the fibre-to-inner-wall offset"
        )
    req = 0.01 * length if clearance is None else float(clearance)
    if not req >= 0:
        raise InputError(f"clearance: {req!r} mm; expected >= 0")
    top = max_pressure if max_pressure is not None else (design.design_pressure or 6 * BAR)
    if not top > 0:
        raise InputError(f"max_pressure: {top!r}; expected > 0")
    if not pressure_step > 0:
        raise InputError(f"pressure_step: {pressure_step!r}; expected > 0")
    if not 0 < field_spacing <= 0.1:
        raise InputError(f"field_spacing: {field_spacing!r}; expected a fraction of L in (0, 0.1]")
    xtol = 1e-4 * BAR if pressure_tolerance is None else float(pressure_tolerance)
    if not xtol > 0:
        raise InputError(f"pressure_tolerance: {pressure_tolerance!r}; expected > 0")
    if free_lengths is None:
        steps = check_count(steps, "steps", 1, MAX_STEPS)
        lfs = [length * (i + 1) / steps for i in range(steps)]
    else:
        lfs = [float(v) for v in np.atleast_1d(as_internal(free_lengths, "length", "free_lengths"))]
        # (``L i / n`` may exceed L by a rounding error, as the steps' own free lengths)
        if not 0 < len(lfs) <= MAX_STEPS or any(not (0 < v <= length * (1 + 1e-12)) for v in lfs):
            raise InputError(f"free_lengths: expected 1-{MAX_STEPS} values in (0, {length:g}] mm")
    if top / pressure_step > MAX_GRID:
        raise InputError(
            f"pressure_step: {pressure_step / BAR:g} bar up to {top / BAR:g} bar is "
            f"{top / pressure_step:.3g} pressures; at most {MAX_GRID}"
        )
    anat.check_offset(a)
    anat.check_clearance(req)
    origin, direction, facing, target_length, inner, outer = _design_walls(
        design,
        anat,
        a,
        stylet_position,
        req,
        field_spacing,
        WallTables() if tables is None else tables,
    )
    count = math.floor(top / pressure_step + 1e-9)
    # (not above the limit by a rounding error: 120 x 0.005 is 0.6000000000000001)
    grid = np.minimum(np.arange(count + 1) * pressure_step, top)
    if grid[-1] < top - 1e-12:
        grid_exact = np.append(grid, top)
    else:
        grid_exact = grid
    warnings: list[str] = []
    if anat.outer is None:
        warnings.append(f"anatomy {anat.name} has no outer wall: only the inner wall is checked")
    # the walls are clipped a quarter turn past the carrier's reach (never more than three
    # quarters of a turn past the stylet, where in the plane they come back over the
    # start), which needs no word; where the carrier's target reaches beyond the walls
    # used, or the carrier is longer than its target along them, it does (a step whose
    # nearest wall point is a wall's end is warned of by itself)
    used = float(facing.inner.theta[-1])
    # (the turn the fibre reaches along its target, the inner wall's parallel at a)
    target = anat.fibre_target(a)
    start = float(np.interp(stylet_position, anat.inner.s, target.s))
    reach = float(np.interp(start + length, target.s, target.theta))
    if target_length < length or used < reach - 1e-9:
        warnings.append(
            f"the walls are used up to {math.degrees(used):.0f}° of turn (at most three quarters "
            f"of a turn past the stylet) and the carrier's target reaches "
            f"{math.degrees(reach):.0f}°: beyond the walls used, it is not checked"
        )
    parts = _free_parts(design, lfs, origin, direction, tolerance, top)
    return _PlanSetup(
        anat,
        facing,
        a,
        length,
        req,
        top,
        pressure_step,
        xtol,
        tolerance,
        lfs,
        grid,
        grid_exact,
        origin,
        direction,
        inner,
        outer,
        parts,
        warnings,
    )


def plan_insertion(
    design: Design,
    anatomy: Anatomy,
    *,
    steps: int = 10,
    free_lengths: Sequence[float] | None = None,
    pressure_step: float = 0.05 * BAR,
    clearance: float | None = None,
    max_pressure: float | None = None,
    stylet: str = "inner",
    stylet_position: float = 0.0,
    offset: float | None = None,
    tolerance: float = 3e-4,
    field_spacing: float = 1 / 80,
    pressure_tolerance: float | None = None,
    progress: Callable[[int, int], None] | None = None,
    rule: str = "paper",
    contact: bool = False,
    friction: float = DEFAULT_FRICTION,
    tables: WallTables | None = None,
) -> InsertionPlan:
    """Plan a stylet-assisted insertion (docs/model.md, insertion).

    Parameters
    ----------
    design
        The carrier; its ``target_offset`` places the stylet tip (or give ``offset``).
    anatomy
        The walls; brought to the design's scale.
    steps
        Number of steps ``n`` (``Lf = i L / n``), unless ``free_lengths`` (mm) is given.
    pressure_step
        Step of the paper's search (MPa); default 0.05 bar.
    clearance
        Required clearance (mm); default 1 % of ``L``.
    max_pressure
        Upper bound of the pressure (MPa); default the design pressure, else 6 bar.
    stylet
        ``"inner"`` (hollow stylet) or ``"outer"`` (sheath); modelled alike.
    stylet_position
        Arc length of the inner wall (mm, at the design's scale) where the stylet tip sits.
    offset
        Fibre-to-inner-wall distance at the stylet tip (mm); default the design's.
    tolerance
        Position accuracy of the rod quadrature, relative to the free length (the
        default 3e-4 keeps clearances within 0.01 % of L: benchmarks/results.md).
    field_spacing
        Spacing of the tabulated wall distances the pressure scan uses, relative to
        ``L`` (default 1/80). It sets the speed, not the decisions: every scanned
        clearance within the table's measured error of the required clearance, every
        window edge and the clearances at the chosen pressure are computed exactly; only
        the clearances reported at the paper's grid pressure (``inner_at_grid``,
        ``outer_at_grid``) are the scan's tabulated ones, within the table's error.
    pressure_tolerance
        Accuracy (MPa) of the window edges found by Brent's method; default 1e-4 bar
        (0.1 mbar, finer than a pressure controller sets).
    progress
        Called as ``progress(done, total)`` after each step.
    rule
        How a step's pressure is chosen within its admissible window: ``"paper"`` (the
        paper's: the highest for a straight carrier, the lowest for a curved one; on the
        window's edge, so one wall is exactly at the required clearance) or
        ``"centred"`` (the pressure with the largest smallest margin to both walls:
        every clearance as far above the required one as the window allows; where there
        is no window, the step's ``margin`` is the largest negative one and
        ``margin_pressure`` where it is reached).
    contact
        Also the contact forces (:mod:`fluidrod.planning.contact`): a step with an admissible
        window has none (0 N); a step without one gets the pressure with the smallest
        largest contact force (``contact_pressure``; among pressures without contact,
        the one with the largest clearance), its equilibrium and forces.
    friction
        Coulomb's coefficient for the contact's insertion force (default 0.3).
    tables
        The walls' tables to read and keep (:class:`fluidrod.planning.walls.WallTables`):
        pass one to several plans of a patient to build them once; default a plan's own.

    Notes
    -----
    Quantities may be given as pint Quantities (converted); plain numbers are in mm
    and MPa.
    """
    if rule not in ("paper", "centred"):
        raise InputError(f"rule: {rule!r}; expected 'paper' or 'centred'")
    check_friction(friction)
    setup = _plan_setup(
        design,
        anatomy,
        steps,
        free_lengths,
        pressure_step,
        clearance,
        max_pressure,
        stylet,
        stylet_position,
        offset,
        tolerance,
        field_spacing,
        pressure_tolerance,
        tables,
    )
    warnings = setup.warnings
    results = []
    for i, (lf, part) in enumerate(zip(setup.free_lengths, setup.parts, strict=True)):
        results.append(_plan_step(design, setup, i, lf, part, rule, contact, friction, warnings))
        if progress is not None:
            progress(i + 1, len(setup.free_lengths))
    return InsertionPlan(
        design=design.name,
        anatomy=setup.anat.name,
        kind=design.kind,
        stylet=stylet,
        length=setup.length,
        required_clearance=setup.required,
        pressure_step=setup.pressure_step,
        max_pressure=setup.top,
        stylet_position=stylet_position,
        scale=design.scale,
        steps=tuple(results),
        warnings=tuple(warnings),
        rule=rule,
        offset=setup.offset,
        tolerance=tolerance,
        field_spacing=field_spacing,
    )


def _plan_step(
    design: Design,
    setup: _PlanSetup,
    i: int,
    lf: float,
    part: FreePart,
    rule: str,
    contact: bool,
    friction: float,
    warnings: list[str],
) -> InsertionStep:
    """Step ``i`` (from 0) of a plan, free length ``lf`` (mm): the paper's grid pressure,
    the exact windows, the pressure by ``rule``, the contact forces (with ``contact``)
    and the exact clearances there. Warnings are appended to ``warnings``."""
    req, top, xtol = setup.required, setup.top, setup.xtol
    grid, grid_exact, inner, outer = setup.grid, setup.grid_exact, setup.inner, setup.outer
    model = _StepModel(
        design, lf, setup.origin, setup.direction, inner, outer, setup.tolerance, top, 5, part
    )
    c_in, c_out = model.clearances(grid_exact, req)
    ok_grid = ((c_in >= req) & (c_out >= req))[: len(grid)]
    k_grid = _paper_rule(ok_grid, design.kind)
    p_grid = None if k_grid is None else float(grid[k_grid])
    windows, set_in, set_out = _windows(model, c_in, c_out, setup)
    window, p_exact, reason = _chosen_window(windows, set_in, set_out, design.kind, top)
    at = p_exact if p_exact is not None else 0.0
    best_margin = None
    if rule == "centred":
        m = np.minimum(c_in, c_out)
        at, best, peak = _centred_pressure(model, grid_exact, m, windows, req)
        best_margin = peak - req
        if windows and best >= req:
            window = next((w for w in windows if w[0] <= at <= w[1]), window)
            p_exact = at
            reason += "; centred: the largest smallest margin"
            inside = grid[(grid >= window[0]) & (grid <= window[1])]  # type: ignore[index]
            p_grid = float(inside[np.argmin(np.abs(inside - at))]) if inside.size else None
            k_grid = None if p_grid is None else round(p_grid / setup.pressure_step)
        else:
            p_exact, window, p_grid, k_grid = None, None, None, None
    contact_eq = None
    contact_p = None
    if contact:
        if windows:
            contact_p = p_exact
        else:
            contact_p, contact_eq = _least_force(
                model, part, grid_exact, req, xtol, friction, design.scale, (inner, outer)
            )
    # exact clearances at the chosen pressure (or at 0 when there is none; with the
    # centred rule at the least bad one)
    fibre_e, outline_e, inner_c, outer_c = model.exact(at)
    margin = min(inner_c.clearance, math.inf if outer_c is None else outer_c.clearance) - req
    inner_g, outer_g = _grid_clearances(setup, k_grid, c_in, c_out)
    for wc, wall in ((inner_c, setup.facing.inner), (outer_c, setup.facing.outer)):
        if wc is not None and wall is not None and wc.wall_s >= wall.s[-1] - 1e-9:
            warnings.append(
                f"step {i + 1}: the nearest wall point is the end of the modelled wall; "
                "the carrier reaches beyond the anatomy's extent"
            )
    return InsertionStep(
        index=i + 1,
        free_length=lf,
        free_length_fraction=lf / setup.length,
        pressure_grid=p_grid,
        pressure_exact=p_exact,
        window=window,
        windows=tuple(windows),
        window_reason=reason,
        inner=inner_c,
        outer=outer_c,
        inner_at_grid=inner_g,
        outer_at_grid=outer_g,
        outline=outline_e,
        fibre=fibre_e,
        margin=margin,
        margin_pressure=at,
        best_margin=best_margin,
        contact=contact_eq,
        contact_pressure=contact_p,
        contact_checked=contact,
    )


def _paper_rule(ok_grid: NDArray[np.bool_], kind: str) -> int | None:
    """The paper's procedure (docs/model.md, insertion) on the grid: the index of the first admissible
    pressure for a curved carrier; for a straight one, raised from there while the next
    is admissible. None where no grid pressure is admissible."""
    if not np.any(ok_grid):
        return None
    k0 = int(np.argmax(ok_grid))
    if kind == "curved":
        return k0
    bad_after = np.nonzero(~ok_grid[k0:])[0]
    return k0 + (int(bad_after[0]) - 1 if bad_after.size else len(ok_grid) - 1 - k0)


def _windows(
    model: _StepModel, c_in: FloatArray, c_out: FloatArray, setup: _PlanSetup
) -> tuple[list[tuple[float, float]], list[tuple[float, float]], list[tuple[float, float]]]:
    """The exact admissible windows (MPa) of a step, and each wall's admissible set: the
    scan's changes of side refined to the exact edges (Brent's method)."""
    req, top, xtol, grid_exact = setup.required, setup.top, setup.xtol, setup.grid_exact
    set_in = _feasible_intervals(c_in - req, model.edges(grid_exact, setup.inner, req, xtol), top)
    set_out = (
        _feasible_intervals(c_out - req, model.edges(grid_exact, setup.outer, req, xtol), top)
        if setup.outer is not None
        else [(0.0, top)]
    )
    return _intersect(set_in, set_out), set_in, set_out


def _chosen_window(
    windows: list[tuple[float, float]],
    set_in: list[tuple[float, float]],
    set_out: list[tuple[float, float]],
    kind: str,
    top: float,
) -> tuple[tuple[float, float] | None, float | None, str]:
    """The first window, the paper rule's exact pressure in it (its upper edge for a
    straight carrier, its lower one for a curved one; MPa) and what sets its edges, or
    why there is none."""
    if not windows:
        reason = "no admissible pressure: " + "; ".join(
            [_describe_sets("inner", set_in, top), _describe_sets("outer", set_out, top)]
        )
        return None, None, reason
    window = windows[0]
    p_exact = window[1] if kind == "straight" else window[0]
    lo_by = (
        "0 bar"
        if window[0] == 0.0
        else "inner wall"
        if any(abs(window[0] - lo) < 1e-12 for lo, _ in set_in)
        else "outer wall"
    )
    hi_by = (
        "pressure limit"
        if window[1] >= top
        else "inner wall"
        if any(abs(window[1] - hi) < 1e-12 for _, hi in set_in)
        else "outer wall"
    )
    return window, p_exact, f"p_min set by {lo_by}, p_max by {hi_by}"


def _grid_clearances(
    setup: _PlanSetup, k_grid: int | None, c_in: FloatArray, c_out: FloatArray
) -> tuple[float | None, float | None]:
    """The scan's clearances (mm) to the inner and the outer wall at the grid pressure
    ``k_grid`` (None without one)."""
    if k_grid is None:
        return None, None
    return float(c_in[k_grid]), (None if setup.outer is None else float(c_out[k_grid]))


def best_margins(
    design: Design,
    anatomy: Anatomy,
    *,
    steps: int = 10,
    free_lengths: Sequence[float] | None = None,
    pressure_step: float = 0.25 * BAR,
    clearance: float | None = None,
    max_pressure: float | None = None,
    stylet: str = "inner",
    stylet_position: float = 0.0,
    offset: float | None = None,
    tolerance: float = 3e-4,
    field_spacing: float = 1 / 80,
    tables: WallTables | None = None,
) -> FloatArray:
    """Each step's largest smallest margin (mm): over the pressures up to the limit, the
    largest of the smaller clearance to the two walls, less the required one, as
    :func:`plan_insertion` with ``rule="centred"`` finds the best pressure (the scan on
    ``pressure_step``, MPa, then twice 9 pressures between the best one's neighbours,
    as the plan does on its own grid), but read from the walls' tables (within their
    measured error, ``table_error``), with no windows, edges or exact clearances: what a
    design search maximises (:func:`fluidrod.design.designer.design_carrier`). The largest
    tabulated value, unlike the exact clearance where it lies, does not depend on which
    of two nearly equal peaks the round-off of the tables favours. The arguments are
    :func:`plan_insertion`'s (lengths mm, pressures MPa)."""
    setup = _plan_setup(
        design,
        anatomy,
        steps,
        free_lengths,
        pressure_step,
        clearance,
        max_pressure,
        stylet,
        stylet_position,
        offset,
        tolerance,
        field_spacing,
        None,
        tables,
    )
    margins = np.empty(len(setup.parts))
    for i, (lf, part) in enumerate(zip(setup.free_lengths, setup.parts, strict=True)):
        model = _StepModel(
            design,
            lf,
            setup.origin,
            setup.direction,
            setup.inner,
            setup.outer,
            tolerance,
            setup.top,
            5,
            part,
        )
        m = model.smallest(setup.grid_exact, -math.inf)
        # refined twice on 9 pressures (a quarter of a grid step apart, then a 16th)
        peak = _tabulated_peak(model, setup.grid_exact, m)[1]
        margins[i] = peak - setup.required
    return margins


def plan_walls(
    design: Design, anatomy: Anatomy, plan: InsertionPlan, tables: WallTables | None = None
) -> tuple[list[WallDistance | None], list[FreePart], tuple[float, float], float]:
    """What a plan was computed with, rebuilt (the walls' tables from ``tables`` where it
    has them, :class:`fluidrod.planning.walls.WallTables`): the walls' distances
    ``[inner, outer or None]`` (mm), each step's free part, the stylet tip (mm) and the
    clamp's angle (rad)."""
    anat = anatomy.at_scale(design.scale)
    a = plan.offset if plan.offset is not None else design.target_offset
    if a is None:
        raise InputError("plan_walls: the plan has no offset")
    origin, direction, _, _, inner, outer = _design_walls(
        design,
        anat,
        a,
        plan.stylet_position,
        plan.required_clearance,
        plan.field_spacing,
        WallTables() if tables is None else tables,
    )
    lfs = [s.free_length for s in plan.steps]
    parts = _free_parts(design, lfs, origin, direction, plan.tolerance, plan.max_pressure)
    return [inner, outer], parts, origin, direction


def _least_force(
    model: _StepModel,
    part: FreePart,
    pressures: FloatArray,
    required: float,
    xtol: float,
    friction: float,
    scale: float,
    walls: tuple[WallDistance, WallDistance | None],
) -> tuple[float, ContactEquilibrium | None]:
    """A step without a window: the pressure (MPa) with the smallest largest contact force
    and the equilibrium there (None if it does not touch). First the pressure of the
    largest smallest clearance: if the carrier does not touch there, that one (0 N, the
    most clearance there is). Else the grid pressures from there towards the smaller
    largest force, then Brent's bounded search between the best one's neighbours (none
    where the best is an end of the grid)."""
    from scipy.optimize import minimize_scalar

    m = model.smallest(pressures, required)
    at, smallest, _ = _centred_pressure(model, pressures, m, [], required)
    if smallest >= 0.0:
        return at, None
    contact_walls = [ContactWall("inner", walls[0])]
    if walls[1] is not None:
        contact_walls.append(ContactWall("outer", walls[1]))
    cache: dict[float, ContactEquilibrium] = {}

    def solve(p: float) -> ContactEquilibrium:
        p = float(min(max(p, 0.0), pressures[-1]))
        if p not in cache:
            # from the equilibrium at the nearest pressure solved (fewer iterations)
            near = min(cache, key=lambda q: abs(q - p)) if cache else None
            cache[p] = contact_equilibrium(
                part,
                p,
                contact_walls,
                friction=friction,
                scale=scale,
                start=None if near is None else cache[near],
            )
        return cache[p]

    k = int(np.argmin(np.abs(pressures - at)))
    best = k
    for direction in (-1, 1):
        j = k
        while 0 <= j + direction < len(pressures):
            if solve(pressures[j + direction]).max_force < solve(pressures[j]).max_force:
                j += direction
            else:
                break
        if solve(pressures[j]).max_force < solve(pressures[best]).max_force:
            best = j
    # refined between the best grid pressure's neighbours; at an end of the grid (the
    # force falling towards 0 bar or the pressure limit) the end is the best
    if 0 < best < len(pressures) - 1:
        lo, hi = float(pressures[best - 1]), float(pressures[best + 1])
        minimize_scalar(
            lambda p: solve(p).max_force,
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": xtol},
        )
    p_best = min(cache, key=lambda p: (cache[p].max_force, p))
    eq = cache[p_best]
    return p_best, (eq if eq.contacts else None)


def _finite(value: object, field: str) -> float:
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        raise InputError(f"{field}: {value!r}; expected a finite number")
    return number


def _tabulated_peak(
    model: _StepModel, pressures: FloatArray, m: FloatArray, points: int = 9, rounds: int = 2
) -> tuple[float, float]:
    """Where the smallest clearance ``m`` (mm) scanned on ``pressures`` (MPa) is largest,
    refined ``rounds`` times on ``points`` pressures between the best one's neighbours,
    and its value there (mm), both from the walls' tables."""
    for _ in range(rounds):
        k = int(np.argmax(m))
        lo = float(pressures[max(k - 1, 0)])
        hi = float(pressures[min(k + 1, len(pressures) - 1)])
        pressures = np.linspace(lo, hi, points)
        m = model.tabulated(pressures).min(axis=0)
    j = int(np.argmax(m))
    return float(pressures[j]), float(m[j])


def _centred_pressure(
    model: _StepModel,
    pressures: FloatArray,
    m: FloatArray,
    windows: list[tuple[float, float]],
    required: float,
) -> tuple[float, float, float]:
    """The centred pressure (MPa) of a step, its smallest clearance to both walls (mm,
    exact), and the largest smallest clearance over all pressures (mm, exact at the
    best pressure the tables show).

    Searched on the walls' tables (the smallest clearance ``m`` on ``pressures``, as
    :meth:`_StepModel.smallest` gives it, then twice 9 pressures between the best
    one's neighbours: a quarter, then a 16th of a grid step apart); where the
    smallest clearance stays within 10 % of its best margin over ``required`` (mm) on a
    range of scanned pressures (it is often flat: a point near the clamp, which
    pressure hardly moves, is the nearest), the middle between the lowest and the
    highest such pressure, which is as far from both window edges as that allows and
    does not jump between two nearly equal peaks. The clearance returned is computed exactly;
    should it fall short of ``required`` although a window exists (one narrower than
    the tables resolve), the middle of the best window is taken instead.
    """
    p_best, v_best = _tabulated_peak(model, pressures, m)
    window = next((w for w in windows if w[0] <= p_best <= w[1]), None)
    chosen = p_best
    if window is not None and v_best > required:
        target = v_best - 0.1 * (v_best - required)
        slack = 1e-9 * max(window[1], 1.0)
        within = (pressures >= window[0] - slack) & (pressures <= window[1] + slack)
        inside = np.flatnonzero((m >= target) & within)
        if inside.size:
            ends = []
            for end, beyond in ((inside[0], inside[0] - 1), (inside[-1], inside[-1] + 1)):
                if beyond < 0 or beyond >= len(m) or not within[beyond] or m[beyond] >= target:
                    ends.append(float(pressures[end]))
                    continue
                # where the scanned margin crosses the target between the two pressures
                w = (m[end] - target) / (m[end] - m[beyond])
                ends.append(float(pressures[end] + w * (pressures[beyond] - pressures[end])))
            middle = min(max(0.5 * (ends[0] + ends[1]), window[0]), window[1])
            # the middle of the pressures within 10 % of the best margin, if it is one of
            # them (they need not be one range)
            if float(np.interp(middle, pressures, m)) >= target:
                chosen = middle
    value = model.smallest_exact(chosen)
    peak = value if chosen == p_best else max(value, model.smallest_exact(p_best))
    if windows and value < required:
        middles = [0.5 * (a + b) for a, b in windows]
        exact = [model.smallest_exact(p) for p in middles]
        best = int(np.argmax(exact))
        if exact[best] > value:
            return middles[best], exact[best], max(peak, exact[best])
    return chosen, value, peak
