r"""Insertion planning with a stylet and fluidic actuation (SPEC §7).

The stylet holds the proximal part straight and stays put at the stylet tip while the
carrier is pushed on, so at step ``i`` of ``n`` a distal free length
``Lf = i L / n`` has left it. The free part is clamped at the stylet tip, tangent to the
stylet axis, with the carrier's own radius and intrinsic curvature at each material
point (:func:`fluidrod.rod.shape`). For each step fluidrod finds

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

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from .cochlea import Anatomy
from .curves import WallDistance
from .design import Design
from .errors import InputError
from .rod import Shape, shape
from .units import BAR

__all__ = ["InsertionPlan", "InsertionStep", "WallClearance", "plan_insertion"]

log = logging.getLogger(__name__)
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


@dataclass(frozen=True)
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
    inner_at_grid: WallClearance | None
    outer_at_grid: WallClearance | None
    outline: FloatArray = field(repr=False)
    fibre: FloatArray = field(repr=False)

    def to_dict(self, with_contour: bool = False) -> dict:
        def bar(p: float | None) -> float | None:
            return None if p is None else p / BAR

        out = {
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
            "inner": self.inner.to_dict(),
            "outer": None if self.outer is None else self.outer.to_dict(),
            "clearance_inner_at_grid_pressure_mm": None
            if self.inner_at_grid is None
            else self.inner_at_grid.clearance,
            "clearance_outer_at_grid_pressure_mm": None
            if self.outer_at_grid is None
            else self.outer_at_grid.clearance,
        }
        if with_contour:
            out["outline_mm"] = self.outline.tolist()
            out["fibre_mm"] = self.fibre.tolist()
        return out


@dataclass(frozen=True)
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
            "warnings": list(self.warnings),
            "steps": [s.to_dict(with_contour) for s in self.steps],
        }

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
    ) -> None:
        self.design = design
        self.free_length = free_length
        self.origin = origin
        self.direction = direction
        self.inner = inner
        self.outer = outer
        self.tolerance = tolerance
        self.tip_points = tip_points
        self.evaluations = 0
        # fix the resolution once for the whole pressure range
        from .rod import resolution

        self.intervals = resolution(
            design.geometry, design.material, [0.0, max_pressure], free_length, tolerance
        )

    def shape(self, pressures: FloatArray) -> Shape:
        return shape(
            self.design.geometry,
            self.design.material,
            pressures,
            self.free_length,
            tolerance=self.tolerance,
            origin=self.origin,
            direction=self.direction,
            intervals=self.intervals,
        )

    def clearances(self, pressures: FloatArray) -> tuple[FloatArray, FloatArray, Shape, tuple]:
        sh = self.shape(pressures)
        self.evaluations += len(pressures)
        outline = sh.outline(self.tip_points)
        d_in, s_in = self.inner(outline)
        k_in = np.argmin(d_in, axis=1)
        rows = np.arange(len(pressures))
        c_in = d_in[rows, k_in]
        if self.outer is not None:
            d_out, s_out = self.outer(outline)
            k_out = np.argmin(d_out, axis=1)
            c_out = d_out[rows, k_out]
        else:
            k_out = s_out = None
            c_out = np.full(len(pressures), np.inf)
        return c_in, c_out, sh, (outline, k_in, s_in, k_out, s_out)

    def describe(self, sh: Shape, extra: tuple, row: int, which: str) -> WallClearance | None:
        outline, k_in, s_in, k_out, s_out = extra
        if which == "outer" and k_out is None:
            return None
        k = int((k_in if which == "inner" else k_out)[row])
        wall_s = float((s_in if which == "inner" else s_out)[row, k])
        dist = (self.inner if which == "inner" else self.outer)(outline[row, k])[0]  # type: ignore[misc]
        n = len(sh.s)
        if k < n:
            side, carrier_s = "left", float(sh.s[k])
        elif k < n + self.tip_points:
            side, carrier_s = "tip", float(sh.s[-1])
        else:
            side, carrier_s = "right", float(sh.s[2 * n + self.tip_points - 1 - k])
        return WallClearance(
            float(dist),
            carrier_s,
            side,
            (float(outline[row, k, 0]), float(outline[row, k, 1])),
            wall_s,
        )


def _feasible_intervals(
    grid: FloatArray, g: FloatArray, func: Callable[[float], float], top: float
) -> list[tuple[float, float]]:
    """Intervals of ``[0, top]`` where ``func >= 0``, from grid values ``g`` refined by Brent."""
    intervals = []
    ok = g >= 0
    start = 0.0 if ok[0] else None
    for k in range(1, len(grid)):
        if ok[k] != ok[k - 1]:
            root = brentq(func, grid[k - 1], grid[k], xtol=1e-12 * max(top, 1e-12), rtol=1e-12)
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
    tolerance: float = 1e-4,
    progress: Callable[[int, int], None] | None = None,
) -> InsertionPlan:
    """Plan a stylet-assisted insertion (SPEC §7).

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
        Position accuracy of the rod quadrature, relative to the free length.
    progress
        Called as ``progress(done, total)`` after each step.
    """
    if stylet not in ("inner", "outer"):
        raise InputError(f"stylet: {stylet!r}; expected 'inner' or 'outer'")
    length = design.length
    anat = anatomy.at_scale(design.scale)
    a = design.target_offset if offset is None else offset
    if a is None:
        raise InputError(
            f"design {design.name!r} has no target_offset; give the fibre-to-inner-wall offset"
        )
    if anat.outer is None:
        log.warning("anatomy %s has no outer wall: only the inner wall is checked", anat.name)
    req = 0.01 * length if clearance is None else float(clearance)
    if not req >= 0:
        raise InputError(f"clearance: {req!r} mm; expected >= 0")
    top = max_pressure if max_pressure is not None else (design.design_pressure or 6 * BAR)
    if not top > 0:
        raise InputError(f"max_pressure: {top!r}; expected > 0")
    if not pressure_step > 0:
        raise InputError(f"pressure_step: {pressure_step!r}; expected > 0")
    if free_lengths is None:
        if steps < 1:
            raise InputError(f"steps: {steps}; expected >= 1")
        lfs = [length * (i + 1) / steps for i in range(steps)]
    else:
        lfs = [float(v) for v in free_lengths]
        if not lfs or any(not (0 < v <= length) for v in lfs):
            raise InputError(f"free_lengths: expected values in (0, {length:g}] mm")
    if not (anat.inner.s[0] <= stylet_position < anat.inner.s[-1]):
        raise InputError(f"stylet_position: {stylet_position:g} mm is outside the inner wall")
    x0, y0, t0 = anat.inner.at(stylet_position)
    origin = (float(x0 + a * math.sin(t0)), float(y0 - a * math.cos(t0)))
    direction = float(t0)
    inner = anat.inner_distance(extension=length)
    outer = anat.outer_distance(extension=length) if anat.outer is not None else None
    count = math.floor(top / pressure_step + 1e-9)
    grid = np.arange(count + 1) * pressure_step
    if grid[-1] < top - 1e-12:
        grid_exact = np.append(grid, top)
    else:
        grid_exact = grid
    warnings: list[str] = []
    results = []
    for i, lf in enumerate(lfs):
        model = _StepModel(design, lf, origin, direction, inner, outer, tolerance, top)
        c_in, c_out, sh, extra = model.clearances(grid_exact)
        ok = (c_in >= req) & (c_out >= req)
        ok_grid = ok[: len(grid)]
        # 1. the paper's procedure
        p_grid: float | None = None
        k_grid: int | None = None
        if np.any(ok_grid):
            k0 = int(np.argmax(ok_grid))
            if design.kind == "curved":
                k_grid = k0
            else:
                bad_after = np.nonzero(~ok_grid[k0:])[0]
                k_grid = k0 + (int(bad_after[0]) - 1 if bad_after.size else len(ok_grid) - 1 - k0)
            p_grid = float(grid[k_grid])

        # 2. exact windows
        def g_in(p: float, model: _StepModel = model) -> float:
            return float(model.clearances(np.array([p]))[0][0] - req)

        def g_out(p: float, model: _StepModel = model) -> float:
            return float(model.clearances(np.array([p]))[1][0] - req)

        set_in = _feasible_intervals(grid_exact, c_in - req, g_in, top)
        set_out = (
            _feasible_intervals(grid_exact, c_out - req, g_out, top)
            if outer is not None
            else [(0.0, top)]
        )
        windows = _intersect(set_in, set_out)
        if windows:
            window = windows[0]
            p_exact = window[1] if design.kind == "straight" else window[0]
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
            reason = f"p_min set by {lo_by}, p_max by {hi_by}"
        else:
            window, p_exact = None, None
            reason = "no admissible pressure: " + "; ".join(
                [_describe_sets("inner", set_in, top), _describe_sets("outer", set_out, top)]
            )
        # clearances at the exact pressure (or at 0 when there is none)
        p_eval = np.array([p_exact if p_exact is not None else 0.0])
        _, _, sh_e, extra_e = model.clearances(p_eval)
        inner_c = model.describe(sh_e, extra_e, 0, "inner")
        outer_c = model.describe(sh_e, extra_e, 0, "outer")
        assert inner_c is not None  # inner wall is always present
        inner_g = outer_g = None
        if k_grid is not None:
            inner_g = model.describe(sh, extra, k_grid, "inner")
            outer_g = model.describe(sh, extra, k_grid, "outer")
        for wc, wall in ((inner_c, anat.inner), (outer_c, anat.outer)):
            if wc is not None and wall is not None and wc.wall_s >= wall.s[-1] - 1e-9:
                warnings.append(
                    f"step {i + 1}: the nearest wall point is the end of the modelled wall; "
                    "the carrier reaches beyond the anatomy's extent"
                )
        results.append(
            InsertionStep(
                index=i + 1,
                free_length=lf,
                free_length_fraction=lf / length,
                pressure_grid=p_grid,
                pressure_exact=p_exact,
                window=window,
                windows=tuple(windows),
                window_reason=reason,
                inner=inner_c,
                outer=outer_c,
                inner_at_grid=inner_g,
                outer_at_grid=outer_g,
                outline=sh_e.outline(model.tip_points)[0],
                fibre=sh_e.fibre(0),
            )
        )
        if progress is not None:
            progress(i + 1, len(lfs))
    return InsertionPlan(
        design=design.name,
        anatomy=anat.name,
        kind=design.kind,
        stylet=stylet,
        length=length,
        required_clearance=req,
        pressure_step=pressure_step,
        max_pressure=top,
        stylet_position=stylet_position,
        scale=design.scale,
        steps=tuple(results),
        warnings=tuple(warnings),
    )
