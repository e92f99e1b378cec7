r"""The 3D clearance of an insertion plan in a 3D lumen (docs/model3d.md).

A plan is planar: each step's free part bends in the fibre's plane. Placed in the real
scala tympani (:class:`fluidrod.anatomy.lumen.Lumen`) by its **insertion plane**
(:class:`fluidrod.anatomy.lumen.InsertionPlane`: through the stylet tip at a height,
rolled about the trajectory), the free part's axis :math:`x(s)` and radius :math:`r(s)`
give the **3D clearance**

.. math:: c_{3D} = \min_s \big( d(x(s)) - r(s) \big),

:math:`d` the signed distance to the lumen's surface (positive inside), and the part of
the wall that binds there (modiolar, lateral, floor, roof: the roof is the basilar
membrane's side), at which ``s`` and angular depth. The carrier is taken as the tube of
its radius about its axis (its end face within the tip's sphere: conservative there by
at most the radius). A plan at any model scale is placed at 1:1 and its clearances are
given back at the plan's scale, as the planar ones are. Lengths in mm, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.anatomy.lumen import InsertionPlane, Lumen, PlanarPose, place_in_plane
from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.model.rod import shape
from fluidrod.planning.insertion import InsertionPlan
from fluidrod.planning.stylet import stylet_tip

__all__ = [
    "PLAN_3D_KEYS",
    "PlanClearance3D",
    "StepClearance3D",
    "add_3d_keys",
    "best_insertion_plane",
    "lumen_of",
    "plan_3d_keys",
    "plan_clearance_3d",
    "stylet_placement",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Largest spacing (mm, 1:1) of the points checked along a free part's axis.
_AXIS_SPACING = 0.1
#: The insertion plane's search: heights (mm, 1:1) about the default and rolls (deg).
_HEIGHT_SPAN = 0.6
_ROLL_SPAN_DEG = 20.0
#: The plane search's grid ranks its nodes on every eighth axis point (0.8 mm apart at
#: 1:1), a quarter of the search's points: on the mean model it leads to the same planes.
_GRID_STRIDE = 8


@dataclass(frozen=True, repr=False)
class StepClearance3D:
    """One step's 3D clearance (mm at the plan's scale) and where it binds.

    ``clearance_along`` (n,): ``d - r`` along the free part (mm, plan scale), exact
    where it could be the smallest, an upper bound elsewhere.
    ``centreline_ccs`` (n, 3): the free part's axis in the lumen's CCS at the plan's
    scale (mm), ``radius`` (n,) its radius there (mm), ``s`` (n,) mm from the stylet tip.
    """

    step: int
    pressure: float
    clearance: float
    binding: str
    carrier_s: float
    depth: float
    clearance_along: FloatArray = field(repr=False)
    s: FloatArray = field(repr=False)
    centreline_ccs: FloatArray = field(repr=False)
    radius: FloatArray = field(repr=False)

    def __repr__(self) -> str:
        return (
            f"StepClearance3D({self.step}, {self.clearance:.3g} mm at the {self.binding}, "
            f"s = {self.carrier_s:.3g} mm, {math.degrees(self.depth):.0f}°)"
        )

    def to_dict(self, with_centreline: bool = True) -> dict:
        out = {
            "step": self.step,
            "pressure_bar": 10.0 * self.pressure,
            "clearance_3d_mm": self.clearance,
            "binding_3d": {
                "part": self.binding,
                "carrier_s_mm": self.carrier_s,
                "depth_deg": math.degrees(self.depth),
            },
        }
        if with_centreline:
            out["centreline_ccs_mm"] = self.centreline_ccs.tolist()
            out["radius_mm"] = self.radius.tolist()
            out["s_mm"] = self.s.tolist()
        return out


@dataclass(frozen=True, repr=False)
class PlanClearance3D:
    """A plan's 3D clearances per step (None where a step has no pressure)."""

    plane: InsertionPlane
    required_clearance: float
    scale: float
    steps: tuple[StepClearance3D | None, ...]
    default_plane: InsertionPlane | None = None
    #: the unit normal (3,) of the carrier's bending plane in the CCS: the image of the
    #: planar frame's z axis (positive out-of-plane deflections point along it)
    plane_normal: FloatArray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]), repr=False)
    #: per step, the floor's and roof's contact forces where the step touches
    #: (:func:`fluidrod.planning.out_of_plane.plan_out_of_plane_contact`), if computed
    out_of_plane: tuple[Any, ...] | None = None

    @property
    def clearance(self) -> float | None:
        """The smallest 3D clearance over the steps (mm, plan scale), None if a step has
        none."""
        if any(s is None for s in self.steps) or not self.steps:
            return None
        return min(s.clearance for s in self.steps if s is not None)

    @property
    def binding(self) -> StepClearance3D | None:
        """The step where the smallest 3D clearance is."""
        done = [s for s in self.steps if s is not None]
        return min(done, key=lambda s: s.clearance) if done else None

    @property
    def feasible(self) -> bool:
        """Every step keeps the required clearance in 3D."""
        c = self.clearance
        return c is not None and c >= self.required_clearance

    @property
    def contact_free(self) -> bool:
        """No step touches the lumen in 3D."""
        c = self.clearance
        return c is not None and c > 0.0

    def verdict(self) -> str:
        """One sentence: whether the plan is clear in 3D, its smallest 3D clearance (mm,
        plan scale) and where it binds (the command line's and the report's words)."""
        c, b = self.clearance, self.binding
        if c is None:
            text = "no 3D verdict (a step has no pressure)"
        else:
            text = ("clear in 3D at every step" if self.feasible else "NOT clear in 3D") + (
                f": smallest 3D clearance {c:.3f} mm"
                + ("" if self.contact_free else " (touches the lumen)")
            )
        if b is not None:
            text += f", at step {b.step} on the {b.binding} ({math.degrees(b.depth):.0f}°)"
        return text

    def __repr__(self) -> str:
        c = "—" if self.clearance is None else f"{self.clearance:.3g} mm"
        return (
            f"PlanClearance3D(smallest {c}, required {self.required_clearance:.3g} mm, "
            f"plane at z = {self.plane.height:.3g} mm rolled {math.degrees(self.plane.roll):.1f}°)"
        )

    def to_dict(self, with_centreline: bool = True) -> dict:
        b = self.binding
        return {
            "plane": self.plane.to_dict(),
            "default_plane": None if self.default_plane is None else self.default_plane.to_dict(),
            "clearance_3d_mm": self.clearance,
            "feasible_3d": self.feasible,
            "contact_free_3d": self.contact_free,
            "binding_3d": None
            if b is None
            else {
                "step": b.step,
                "part": b.binding,
                "carrier_s_mm": b.carrier_s,
                "depth_deg": math.degrees(b.depth),
            },
            "steps": [
                None if s is None else {**s.to_dict(with_centreline), **self._contact_dict(k)}
                for k, s in enumerate(self.steps)
            ],
        }

    def _contact_dict(self, k: int) -> dict:
        if self.out_of_plane is None:
            return {}
        c = self.out_of_plane[k]
        if c is None:
            return {"out_of_plane_contact": None}
        return {
            "out_of_plane_contact": {
                "fits_between_floor_and_roof": c.feasible,
                "total_force_N": c.total_force,
                "max_force_at_1to1_mN": 1e3 * c.max_force / self.scale**2,
                "largest_deflection_mm": float(np.abs(c.w_mm).max()),
                "contacts": c.contacts(self.scale),
            }
        }


@dataclass(frozen=True)
class _Placed:
    """A plan's free parts as points to place: per step the axis in the anatomy frame at
    1:1 (mm), the radius at 1:1 (mm), s at the plan's scale (mm), the pressure (MPa)."""

    steps: tuple[tuple[int, float, FloatArray, FloatArray, FloatArray] | None, ...]
    tip: tuple[float, float]
    direction: float
    scale: float


def lumen_of(anatomy: Anatomy) -> tuple[Lumen, PlanarPose]:
    """An anatomy's lumen and its planar walls' pose in the CCS, or an error naming the
    anatomy that has none."""
    if anatomy.lumen is None or anatomy.lumen_pose is None:
        raise InputError(
            f"anatomy {anatomy.name!r} has no 3D lumen (import one: fluidrod cochlea import)"
        )
    return anatomy.lumen, anatomy.lumen_pose


def _step_pressure(step: object) -> float | None:
    for name in ("pressure_exact", "margin_pressure", "contact_pressure"):
        p = getattr(step, name, None)
        if p is not None:
            return float(p)
    return None


def stylet_placement(
    design: Design, anatomy: Anatomy, plan: InsertionPlan
) -> tuple[tuple[float, float], float, float]:
    """A plan's stylet tip (mm, in the anatomy frame at the plan's scale), the clamp's
    angle (rad) and the plan's scale."""
    anat = anatomy.at_scale(design.scale)
    offset = plan.offset if plan.offset is not None else design.target_offset
    if offset is None:
        raise InputError("plan_clearance_3d: the plan has no offset")
    tip, direction = stylet_tip(anat, offset, plan.stylet_position)
    return tip, direction, anat.scale


def _placed(design: Design, anatomy: Anatomy, plan: InsertionPlan) -> _Placed:
    tip, direction, scale = stylet_placement(design, anatomy, plan)
    steps: list[tuple[int, float, FloatArray, FloatArray, FloatArray] | None] = []
    for st in plan.steps:
        p = _step_pressure(st)
        if p is None:
            steps.append(None)
            continue
        sh = shape(
            design.geometry,
            design.material,
            p,
            st.free_length,
            tolerance=plan.tolerance,
            origin=tip,
            direction=direction,
        )
        axis = sh.axis(0)
        # the axis between the quadrature's points: a polyline at most 0.1 mm (1:1)
        # apart, whose chord error at the carrier's curvatures (below 1/0.7 mm) is under 2 um
        n = max(math.ceil(st.free_length / scale / _AXIS_SPACING), 2) + 1
        fine = np.linspace(sh.s[0], sh.s[-1], n)
        axis = np.column_stack(
            [np.interp(fine, sh.s, axis[:, 0]), np.interp(fine, sh.s, axis[:, 1])]
        )
        radius = np.interp(fine, sh.s, sh.radius)
        steps.append((st.index, p, axis / scale, radius / scale, fine))
    return _Placed(tuple(steps), (tip[0] / scale, tip[1] / scale), direction, scale)


class _Points(NamedTuple):
    """A plan's placed steps' axis points stacked for one query of the lumen: the steps
    kept (index, pressure, axis, radius, s), their axis points (n, 2) and radii (n,) at
    1:1 (mm), each point's step (n,) and each step's first point."""

    done: list[tuple[int, float, FloatArray, FloatArray, FloatArray]]
    axis: FloatArray
    radius: FloatArray
    groups: IntArray
    bounds: IntArray


def _stacked(placed: _Placed, stride: int = 1) -> _Points | None:
    """The placed steps' axis points (every ``stride``-th and each step's last) in one
    stack (:class:`_Points`), or None where no step has a pressure."""
    done = []
    for item in placed.steps:
        if item is None:
            continue
        index, p, axis, radius, s = item
        if stride > 1:
            keep = np.unique(np.r_[np.arange(0, len(s), stride), len(s) - 1])
            axis, radius, s = axis[keep], radius[keep], s[keep]
        done.append((index, p, axis, radius, s))
    if not done:
        return None
    sizes = [len(d[4]) for d in done]
    return _Points(
        done,
        np.vstack([d[2] for d in done]),
        np.concatenate([d[3] for d in done]),
        np.repeat(np.arange(len(done)), sizes),
        np.r_[0, np.cumsum(sizes)],
    )


def _step_clearances(
    placed: _Placed,
    lumen: Lumen,
    pose: PlanarPose,
    plane: InsertionPlane,
) -> list[StepClearance3D | None]:
    """Every step's exact 3D clearance, all steps' points in one query of the lumen."""
    points = _stacked(placed)
    if points is None:
        return [None] * len(placed.steps)
    done, bounds = points.done, points.bounds
    centre = place_in_plane(points.axis, pose, placed.tip, placed.direction, plane)
    tube = lumen.smallest_clearance(centre, points.radius, points.groups)
    results = {}
    for g, (index, p, _, rad, s) in enumerate(done):
        lo, hi = bounds[g], bounds[g + 1]
        k = int(tube.point[g]) - lo  # type: ignore[index]
        c = centre[lo:hi]
        results[index] = StepClearance3D(
            step=index,
            pressure=p,
            clearance=float(tube.clearance[g]) * placed.scale,  # type: ignore[index]
            binding=str(lumen.binding_part(c[k], tube.nearest[lo + k])[0]),
            carrier_s=float(s[k]),
            depth=float(tube.depth[lo + k]),
            clearance_along=tube.along[lo:hi] * placed.scale,
            s=s,
            centreline_ccs=c * placed.scale,
            radius=rad * placed.scale,
        )
    return [None if item is None else results[item[0]] for item in placed.steps]


def _plane_at_tip(lumen: Lumen, pose: PlanarPose, placed: _Placed) -> InsertionPlane:
    """The plane through the stylet tip at the height of the lumen's centre line there
    (the nearest centre-line point of the first half turn), not rolled."""
    tip = pose.to_ccs_xy(np.asarray(placed.tip))
    prof = lumen.profile
    half = prof["theta_rad"] <= math.pi
    line = lumen.wall_points("centre")[half]
    k = int(np.argmin(np.hypot(line[:, 0] - tip[0], line[:, 1] - tip[1])))
    return InsertionPlane(float(line[k, 2]), 0.0)


def plan_clearance_3d(
    design: Design,
    anatomy: Anatomy,
    plan: InsertionPlan,
    plane: InsertionPlane | None = None,
    roll: float = 0.0,
) -> PlanClearance3D:
    """The 3D clearance of every step of ``plan`` (module docstring) with its carrier in
    ``plane``; by default the plane through the stylet tip at the height of the lumen's
    centre line there (``default_plane`` of the result), rolled by ``roll`` (rad). The
    anatomy must carry a lumen."""
    lumen, pose = lumen_of(anatomy)
    placed = _placed(design, anatomy, plan)
    default = _plane_at_tip(lumen, pose, placed)
    chosen = InsertionPlane(default.height, roll) if plane is None else plane
    return _result(placed, lumen, pose, chosen, plan, default)


def _result(
    placed: _Placed,
    lumen: Lumen,
    pose: PlanarPose,
    plane: InsertionPlane,
    plan: InsertionPlan,
    default: InsertionPlane,
) -> PlanClearance3D:
    steps = _step_clearances(placed, lumen, pose, plane)
    # the plane's normal: the image of the planar frame's z axis
    tip = np.asarray(placed.tip)
    corner = np.array([tip, tip + [1.0, 0.0], tip + [0.0, 1.0]])
    a, b, c = place_in_plane(corner, pose, placed.tip, placed.direction, plane)
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal)
    return PlanClearance3D(
        plane, plan.required_clearance, placed.scale, tuple(steps), default, normal
    )


def best_insertion_plane(
    design: Design,
    anatomy: Anatomy,
    plan: InsertionPlan,
    start: InsertionPlane | None = None,
    stride: int = 2,
) -> PlanClearance3D:
    """The insertion plane (height within ±0.6 mm of the default, roll within ±20°) with
    the largest smallest 3D clearance over the plan's steps: a 9 x 9 grid (on every
    eighth axis point), then Nelder-Mead from its best node (to 0.005 mm in the height
    and in the arc the roll moves the axis point farthest from the trajectory, 1:1) on
    every other axis point, each point's distance to the nearest triangle of its two
    nearest patches of the surface (an upper bound, exact on almost every point: tests);
    then the plan's exact 3D clearance in the plane found, on all points. ``start``: a
    plane to start Nelder-Mead from instead of the grid (a nearby carrier's best one);
    ``stride``: the search reads every ``stride``-th axis point (0.1 mm apart at 1:1)."""
    from scipy.optimize import minimize

    lumen, pose = lumen_of(anatomy)
    placed = _placed(design, anatomy, plan)
    default = _plane_at_tip(lumen, pose, placed)
    points = _stacked(placed, stride)
    if points is None:  # (no step has a pressure)
        steps = _step_clearances(placed, lumen, pose, default)
        return PlanClearance3D(
            default, plan.required_clearance, placed.scale, tuple(steps), default
        )

    # the search's coordinates, both mm at 1:1: the height about the default and the
    # roll as the arc it moves the axis point farthest from the trajectory (its
    # tolerance then the height's)
    tip, u = np.asarray(placed.tip), (math.cos(placed.direction), math.sin(placed.direction))
    lever = max(float(np.max(np.abs((points.axis - tip) @ (-u[1], u[0])))), 1e-3)

    def plane_at(params: FloatArray) -> InsertionPlane:
        return InsertionPlane(default.height + float(params[0]), float(params[1]) / lever)

    def smallest(params: FloatArray, points: _Points = points) -> float:
        # less the steps' smallest upper bound (mm, at the plan's scale)
        centre = place_in_plane(points.axis, pose, placed.tip, placed.direction, plane_at(params))
        tube = lumen.smallest_clearance(centre, points.radius, points.groups, exact=False)
        return -float(np.min(tube.clearance)) * placed.scale

    span = np.array([_HEIGHT_SPAN, lever * math.radians(_ROLL_SPAN_DEG)])
    if start is not None:
        first = np.array([start.height - default.height, lever * start.roll])
    else:
        coarse = _stacked(placed, max(stride, _GRID_STRIDE)) or points  # (never None here)
        nodes = np.linspace(-span, span, 9)
        values = np.array(
            [[smallest(np.array([h, r]), coarse) for r in nodes[:, 1]] for h in nodes[:, 0]]
        )
        i, j = np.unravel_index(int(np.argmin(values)), values.shape)
        first = nodes[[i, j], [0, 1]]
    res = minimize(
        smallest,
        first,
        method="Nelder-Mead",
        options={
            "xatol": 0.005,
            "fatol": 1e-4,
            "initial_simplex": [first, first + [0.075, 0], first + [0, span[1] / 8]],
        },
    )
    plane = plane_at(np.clip(res.x, -span, span))
    return _result(placed, lumen, pose, plane, plan, default)


#: the 3D keys of a whole plan (JSON)
PLAN_3D_KEYS = ("clearance_3d_mm", "feasible_3d", "contact_free_3d", "binding_3d", "plane")


def plan_3d_keys(check: PlanClearance3D | None) -> dict:
    """The plan-level 3D keys (:data:`PLAN_3D_KEYS`), all null without a 3D lumen."""
    d = {} if check is None else check.to_dict(with_centreline=False)
    return {key: d.get(key) for key in PLAN_3D_KEYS}


def add_3d_keys(plan: dict, check: PlanClearance3D | None) -> dict:
    """A plan's JSON (:meth:`fluidrod.planning.insertion.InsertionPlan.to_dict`) with the
    3D keys for the plan and per step: ``clearance_3d_mm``, ``feasible_3d``,
    ``contact_free_3d``, ``binding_3d``, ``plane``; per step also ``centreline_ccs_mm``,
    ``radius_mm`` (and ``out_of_plane_contact`` where computed). All null without a 3D
    lumen (``check`` None): no guess."""
    d = None if check is None else check.to_dict()
    plan.update({key: None if d is None else d[key] for key in PLAN_3D_KEYS})
    keys = ["clearance_3d_mm", "binding_3d", "centreline_ccs_mm", "radius_mm"]
    if check is not None and check.out_of_plane is not None:
        keys.append("out_of_plane_contact")
    for k, step in enumerate(plan["steps"]):
        s3 = None if d is None else d["steps"][k]
        for key in keys:
            step[key] = None if s3 is None else s3.get(key)
    return plan
