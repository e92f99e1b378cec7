"""The insertion schedule for the operating room: the plan in the surgeon's terms.

One row per step, every length at 1:1 whatever the model's scale: how far the carrier
is pushed off the stylet (the free length), how deep round the cochlea its tip then lies
(the angular depth, degrees from the round window, :mod:`fluidrod.anatomy.depth`), the
pressure to set and the window of pressures that keep the required clearance, the
clearance to expect at that pressure and the wall it is nearest to, the contact force
where no pressure keeps clear, and how likely the step stays clear under the lab's
tolerances (:func:`fluidrod.planning.uncertainty.plan_robustness`).

The plan is made with the rule the design used (``centred``: each step's pressure has
the largest smallest margin to both walls) unless asked otherwise; ``fluidrod design``,
``fluidrod schedule`` and ``fluidrod template --insertion`` all plan through
:func:`schedule_plan`, so that their pressures agree. Lengths in mm, pressures in MPa
inside, bar in the rows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.anatomy.depth import angular_depth, duct_length
from fluidrod.model.design import Design
from fluidrod.planning.contact import forces_at_scale
from fluidrod.planning.insertion import InsertionPlan, plan_insertion
from fluidrod.planning.uncertainty import Robustness, plan_robustness
from fluidrod.planning.walls import WallTables
from fluidrod.units import BAR

__all__ = ["SCHEDULE_COLUMNS", "Schedule", "ScheduleStep", "operating_schedule", "schedule_plan"]

#: The rules a schedule's pressures can follow, and what each means on the sheet.
RULES = {
    "centred": "each step's pressure has the largest smallest margin to both walls",
    "paper": "each step's pressure is the edge of its window nearest 0 bar (the paper's)",
}

#: The columns of a schedule's table (CSV header; units in every name).
SCHEDULE_COLUMNS = (
    "step",
    "free_length_mm",
    "depth_deg",
    "pressure_bar",
    "window_min_bar",
    "window_max_bar",
    "clearance_mm",
    "nearest_wall",
    "contact_force_mN",
    "p_clear",
)


@dataclass(frozen=True)
class ScheduleStep:
    """One step of the schedule (lengths mm at 1:1, pressures bar, forces mN at 1:1).

    Attributes
    ----------
    step : int
        From 1.
    free_length : float
        How far the carrier stands off the stylet (mm at 1:1).
    depth : float
        Angular depth of the carrier's tip (degrees from the round window).
    pressure : float or None
        The pressure to set (bar); None where no pressure is admissible and no contact
        force was computed.
    window : tuple of float or None
        The admissible pressures around it (bar), None where there are none.
    clearance : float or None
        The smallest clearance to either wall at that pressure (mm at 1:1; negative: the
        model's carrier would overlap the wall by that much, i.e. it touches); None where
        the contact model gives the step's force instead.
    nearest_wall : str
        ``inner`` (modiolar) or ``outer`` (lateral): the nearest wall, or where the step
        touches, the wall of its largest contact force.
    contact_force : float or None
        The largest contact force (mN at 1:1) where the step touches at its pressure
        (computed with the contact model), else None.
    p_clear : float or None
        Fraction of the perturbed insertions in which this step keeps the required
        clearance (None without perturbations).
    """

    step: int
    free_length: float
    depth: float
    pressure: float | None
    window: tuple[float, float] | None
    clearance: float | None
    nearest_wall: str
    contact_force: float | None
    p_clear: float | None

    def cells(self) -> list[str]:
        """The step as the text a person reads, one per column of :data:`SCHEDULE_COLUMNS`
        (2 decimals for lengths and pressures, 3 for the clearance, whole degrees; ``-``
        where there is no value, ``none`` for no window): the printed table, the PDF
        sheet and the patient page show these."""

        def number(value: float | None, digits: int) -> str:
            return "-" if value is None else f"{value:.{digits}f}"

        window = "none" if self.window is None else f"{self.window[0]:.2f}-{self.window[1]:.2f}"
        return [
            str(self.step),
            f"{self.free_length:.2f}",
            f"{self.depth:.0f}",
            number(self.pressure, 2),
            window,
            number(self.clearance, 3),
            self.nearest_wall,
            number(self.contact_force, 2),
            number(self.p_clear, 2),
        ]

    def row(self) -> list[object]:
        """The step as a row of :data:`SCHEDULE_COLUMNS`."""
        return [
            self.step,
            self.free_length,
            self.depth,
            self.pressure,
            None if self.window is None else self.window[0],
            None if self.window is None else self.window[1],
            self.clearance,
            self.nearest_wall,
            self.contact_force,
            self.p_clear,
        ]


@dataclass(frozen=True, repr=False)
class Schedule:
    """A design's insertion schedule (see module docstring).

    Attributes
    ----------
    design, anatomy : str
        Their names.
    rule : str
        How each step's pressure was chosen (a key of :data:`RULES`).
    scale : float
        The model's scale (the rows are at 1:1).
    required_clearance : float
        mm at 1:1.
    duct_length : float or None
        The cochlear duct length (mm at 1:1) and ``duct_length_source``, what it was
        measured on.
    steps : tuple of ScheduleStep
    robustness : Robustness or None
        The plan under the lab's tolerances (None with no perturbations).
    plan : InsertionPlan
        The plan the rows come from (at the model's scale).
    """

    design: str
    anatomy: str
    rule: str
    scale: float
    required_clearance: float
    duct_length: float | None
    duct_length_source: str
    steps: tuple[ScheduleStep, ...]
    robustness: Robustness | None
    plan: InsertionPlan = field(compare=False)

    def __repr__(self) -> str:
        p = "" if self.robustness is None else f", P(clear) {self.p_clear:.2f}"
        return (
            f"Schedule({self.design!r} in {self.anatomy!r}, {len(self.steps)} steps to "
            f"{self.steps[-1].depth:.0f}°{p})"
        )

    @property
    def p_clear(self) -> float | None:
        """Fraction of the perturbed insertions in which every step keeps the required
        clearance (None without perturbations)."""
        return None if self.robustness is None else self.robustness.probability_clear

    @property
    def feasible(self) -> bool:
        """Every step has an admissible pressure."""
        return all(s.window is not None for s in self.steps)

    def header(self) -> list[str]:
        """The table's column names (units in every name)."""
        return list(SCHEDULE_COLUMNS)

    def rows(self) -> list[list[object]]:
        return [s.row() for s in self.steps]

    def to_frame(self) -> Any:
        """The schedule's table (:data:`SCHEDULE_COLUMNS`): a pandas DataFrame."""
        from fluidrod.display import data_frame

        return data_frame(self.header(), self.rows())

    def to_dict(self) -> dict:
        """JSON-ready (lengths mm at 1:1, pressures bar, forces mN at 1:1)."""
        r = self.robustness
        ci = None if r is None else list(r.intervals()["clear"])
        return {
            "design": self.design,
            "anatomy": self.anatomy,
            "rule": self.rule,
            "rule_means": RULES[self.rule],
            "model_scale": self.scale,
            "lengths_at": "1:1",
            "required_clearance_mm": self.required_clearance,
            "duct_length_mm": self.duct_length,
            "duct_length_source": self.duct_length_source,
            "depth_deg": self.steps[-1].depth,
            "feasible": self.feasible,
            "p_clear": self.p_clear,
            "p_clear_ci": ci,
            "perturbations": 0 if r is None else r.count,
            "steps": [dict(zip(SCHEDULE_COLUMNS, s.row(), strict=True)) for s in self.steps],
        }


def schedule_plan(
    design: Design,
    anatomy: Anatomy,
    *,
    steps: int = 10,
    clearance: float | None = None,
    rule: str = "centred",
    contact: bool = False,
    tables: WallTables | None = None,
) -> InsertionPlan:
    """The plan a schedule (and a design, and an insertion template) is made from: ``steps``
    steps, the required ``clearance`` (mm at the design's scale; default 1 % of L) and the
    pressure ``rule`` (default the design's ``centred``)."""
    return plan_insertion(
        design,
        anatomy,
        steps=steps,
        clearance=clearance,
        rule=rule,
        contact=contact,
        tables=tables,
    )


def operating_schedule(
    design: Design,
    anatomy: Anatomy,
    plan: InsertionPlan | None = None,
    *,
    steps: int = 10,
    clearance: float | None = None,
    rule: str = "centred",
    perturbations: int = 1000,
    seed: int = 0,
    robustness: Robustness | None = None,
    tables: WallTables | None = None,
) -> Schedule:
    """The schedule of ``design`` in ``anatomy`` (module docstring).

    ``plan`` is planned with :func:`schedule_plan` (with the contact model for the steps
    that have no window) unless given; its robustness from ``perturbations`` perturbed
    insertions drawn with ``seed`` unless ``robustness`` is given (0: none).
    """
    tables = WallTables() if tables is None else tables
    if plan is None:
        plan = schedule_plan(
            design,
            anatomy,
            steps=steps,
            clearance=clearance,
            rule=rule,
            contact=True,
            tables=tables,
        )
    if robustness is None and perturbations:
        robustness = plan_robustness(
            design, anatomy, plan, count=perturbations, rng=seed, tables=tables
        )
    scale = plan.scale
    rows = []
    depths = schedule_depths(anatomy, plan)
    for i, (st, depth) in enumerate(zip(plan.steps, depths, strict=True)):
        walls = [("inner", st.inner.clearance)]
        if st.outer is not None:
            walls.append(("outer", st.outer.clearance))
        nearest, clear = min(walls, key=lambda w: w[1])
        pressure = st.pressure_exact
        force: float | None = None
        clearance_1to1: float | None = clear / scale
        if st.contact is not None and st.contact.contacts:
            # it touches: its force at its pressure, not a clearance
            pressure = st.contact_pressure
            force = 1e3 * forces_at_scale(st.max_contact_force, scale)
            nearest = max(st.contact.contacts, key=lambda c: c.force).wall
            clearance_1to1 = None
        elif pressure is None:
            pressure = st.margin_pressure
        rows.append(
            ScheduleStep(
                step=st.index,
                free_length=st.free_length / scale,
                depth=depth,
                pressure=None if pressure is None else pressure / BAR,
                window=None if st.window is None else (st.window[0] / BAR, st.window[1] / BAR),
                clearance=clearance_1to1,
                nearest_wall=nearest,
                contact_force=force,
                p_clear=None
                if robustness is None or not robustness.count
                else float(robustness.step_probability[i]),
            )
        )
    length, source = duct_length(anatomy)
    return Schedule(
        design=design.name,
        anatomy=plan.anatomy,
        rule=plan.rule,
        scale=scale,
        required_clearance=plan.required_clearance / scale,
        duct_length=length,
        duct_length_source=source,
        steps=tuple(rows),
        robustness=robustness,
        plan=plan,
    )


def schedule_depths(anatomy: Anatomy, plan: InsertionPlan) -> list[float]:
    """The angular depth (degrees) of the carrier's tip at every step of ``plan``."""
    anat = anatomy.at_scale(plan.scale)
    return [math.degrees(float(angular_depth(anat, st.fibre)[-1])) for st in plan.steps]
