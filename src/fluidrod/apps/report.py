"""``fluidrod reproduce``: the paper's method end to end on the built-in cases.

Writes a report folder with figures in the style of the paper's Figs. 7, 8, 10-13, the
insertion plans as CSV, a ``summary.json`` and a ``report.md`` that states the paper's
claims next to our numbers.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.design.designer import DesignResult
from fluidrod.design.robust import RobustDesign
from fluidrod.io.anatomy_file import get_anatomy
from fluidrod.io.designfile import builtin_synthesis, load_design, save_design
from fluidrod.io.outputs import ensure_folder, write_manifest
from fluidrod.io.tables import atomic_write_text, write_csv, write_json
from fluidrod.model.design import Design
from fluidrod.model.rod import shape
from fluidrod.planning.clearance3d import PlanClearance3D, add_3d_keys
from fluidrod.planning.insertion import InsertionPlan, plan_insertion
from fluidrod.planning.schedule import Schedule
from fluidrod.planning.sensitivity import ToleranceAdvice
from fluidrod.planning.uncertainty import Robustness
from fluidrod.planning.walls import WallTables
from fluidrod.units import BAR

__all__ = ["REPORT_FILES", "reproduce"]

log = logging.getLogger(__name__)

CASES = ("paper-curved", "synth-curved", "synth-straight", "synth-curved-a5.7")

#: Every file ``reproduce`` writes (relative to the output folder).
REPORT_FILES = (
    "report.md",
    "summary.json",
    "cochlea.png",
    "fig07_radius_curved.png",
    "fig07_radius_straight.png",
    "fig08_shapes_curved.png",
    "fig08_shapes_straight.png",
    "fig10_insertion_synth-straight.png",
    "fig11_insertion_paper-curved.png",
    "fig11_insertion_synth-curved.png",
    "fig11_insertion_synth-curved-a5.7.png",
    "fig12_13_pressures.png",
    "contact_forces_synth-curved-a5.7.png",
    "contact_synth-curved-a5.7.png",
    "insertion_paper-curved.gif",
    "plan_paper-curved.csv",
    "plan_synth-curved.csv",
    "plan_synth-straight.csv",
    "designs/paper-curved.toml",
    "designs/synth-curved.toml",
    "designs/synth-straight.toml",
    "designs/synth-curved-a5.7.toml",
)


def _fmt(p: float | None, digits: int = 2) -> str:
    return "—" if p is None or (isinstance(p, float) and np.isnan(p)) else f"{p:.{digits}f}"


def reproduce(
    out: str | Path, *, steps: int = 10, progress: Callable[[str], None] | None = None
) -> dict:
    """Run synthesis, shapes and insertions of the built-in cases; write the report to ``out``.

    Returns the summary (also written as ``summary.json``).
    """
    from fluidrod.apps import plots

    out = ensure_folder(out)
    ensure_folder(out / "designs")
    say = progress or (lambda msg: log.info(msg))
    # the stages below: the cochlea, two syntheses, figures 7-8, each case's insertion,
    # figures 10-13, contact, the animation, the summary
    total = 8 + len(CASES)
    k = 0

    def tick(msg: str) -> None:
        nonlocal k
        k += 1
        say(f"[{k}/{total}] {msg}")

    anatomy = get_anatomy("paper-basal-turn")
    tick("cochlea: paper-basal-turn (Eq. 3 at 1:1) and its walls")
    paper = load_design("paper-curved")
    plots.plot_cochlea(
        anatomy.at_scale(paper.scale), out / "cochlea.png", offset=paper.target_offset
    )
    tick("synthesis: curved carrier (paper Eq. 6) for the paper's inputs and its cones")
    syn_c = builtin_synthesis("curved", "paper")
    tick(
        "synthesis: the carriers designed for insertability (docs/model.md, design for insertability)"
    )
    syn_s = builtin_synthesis("straight")
    syn_d = builtin_synthesis("curved")
    designs = {name: load_design(name) for name in CASES}
    for name, d in designs.items():
        save_design(d, out / "designs" / f"{name}.toml")
    tick("figures 7-8: radius profiles and shapes")
    plots.plot_synthesis_profile(
        syn_c,
        out / "fig07_radius_curved.png",
        extra=[
            ("paper's stated cone (2.0/2.7 mm)", paper),
            (f"synth-curved (a = {syn_d.offset:.3g} mm)", designs["synth-curved"]),
        ],
    )
    plots.plot_synthesis_profile(syn_s, out / "fig07_radius_straight.png")
    plots.plot_synthesis_shapes(
        syn_c, out / "fig08_shapes_curved.png", extra=[("paper's stated cone", paper)]
    )
    plots.plot_synthesis_shapes(syn_s, out / "fig08_shapes_straight.png")
    # the paper's cone against our synthesis at the design pressure
    sh_paper = shape(paper.geometry, paper.material, [0.0, paper.design_pressure or 0.6])
    paper_straightness = float(np.max(np.abs(sh_paper.y[1])))
    plans: dict[str, InsertionPlan] = {}
    tables = WallTables()  # the built-in cochlea's walls, for every plan of the report
    for name in CASES:
        tick(f"insertion: {name}, {steps} steps")
        plans[name] = plan_insertion(designs[name], anatomy, steps=steps, tables=tables)
        header, rows = plans[name].csv_rows()
        write_csv(out / f"plan_{name}.csv", header, rows)
    tick("figures 10-13: insertion steps and pressures")
    plots.plot_insertion(
        plans["synth-straight"], anatomy, out / "fig10_insertion_synth-straight.png"
    )
    plots.plot_insertion(plans["paper-curved"], anatomy, out / "fig11_insertion_paper-curved.png")
    plots.plot_insertion(plans["synth-curved"], anatomy, out / "fig11_insertion_synth-curved.png")
    plots.plot_insertion(
        plans["synth-curved-a5.7"], anatomy, out / "fig11_insertion_synth-curved-a5.7.png"
    )
    plots.plot_pressures(list(plans.values()), out / "fig12_13_pressures.png")
    tick("contact: least-force plans of synth-curved-a5.7 with a weak pump")
    weak = {
        limit: plan_insertion(
            designs["synth-curved-a5.7"],
            anatomy,
            steps=steps,
            contact=True,
            max_pressure=limit * BAR,
            tables=tables,
        )
        for limit in (1.0, 0.5)
    }
    plots.plot_contact_forces(
        [(f"synth-curved-a5.7, pump limit {limit:g} bar", plan) for limit, plan in weak.items()],
        out / "contact_forces_synth-curved-a5.7.png",
    )
    plots.plot_insertion(weak[1.0], anatomy, out / "contact_synth-curved-a5.7.png")
    tick("animation of the paper-curved insertion")
    plots.animate_insertion(plans["paper-curved"], anatomy, out / "insertion_paper-curved.gif")
    tick("summary and report")
    summary = _summary(designs, syn_c, syn_s, plans, paper_straightness)
    summary["contact"] = {
        f"pump_limit_{limit:g}_bar": {
            "max_contact_force_N": [s.max_contact_force for s in plan.steps],
            "contact_force_N": [s.contact_force for s in plan.steps],
            "contact_pressure_bar": [
                None if s.contact_pressure is None else s.contact_pressure / BAR for s in plan.steps
            ],
            "largest_N": max(s.max_contact_force for s in plan.steps),
            "largest_at_1to1_mN": 1e3 * max(s.max_contact_force for s in plan.steps) / 9.5**2,
        }
        for limit, plan in weak.items()
    }
    summary["centred_min_margin_mm"] = {
        name: plan_insertion(
            designs[name], anatomy, steps=steps, rule="centred", tables=tables
        ).min_margin
        for name in ("synth-curved", "synth-straight")
    }
    write_json(out / "summary.json", summary)
    atomic_write_text(out / "report.md", _report(summary))
    write_manifest(out, {name: "fluidrod reproduce" for name in REPORT_FILES})
    return summary


def _plan_stats(plan: InsertionPlan) -> dict:
    p = plan.pressures_exact / BAR
    feasible = ~np.isnan(p)
    return {
        "steps_with_admissible_pressure": int(feasible.sum()),
        "steps": len(p),
        "min_margin_mm": min(s.margin for s in plan.steps if s.margin is not None),
        "max_pressure_bar": float(np.nanmax(p)) if feasible.any() else None,
        "mean_pressure_bar": float(np.nanmean(p)) if feasible.any() else None,
        "final_pressure_bar": None if np.isnan(p[-1]) else float(p[-1]),
        "max_grid_minus_exact_bar": float(np.nanmax(np.abs(plan.pressures_grid / BAR - p)))
        if feasible.any()
        else None,
    }


def _summary(designs, syn_c, syn_s, plans, paper_straightness) -> dict:
    paper = designs["paper-curved"]
    return {
        "anatomy": "paper-basal-turn",
        "scale": paper.scale,
        "designs": {name: d.summary() for name, d in designs.items()},
        "synthesis": {
            "curved": syn_c.to_dict() | {"exact_profile": None},
            "straight": syn_s.to_dict() | {"exact_profile": None},
        },
        "paper_cone_vs_synthesis": {
            "paper_cone_mm": {"tip": 2.0, "base": 2.7},
            "synthesis_exact_mm": {
                "tip": float(syn_c.exact_radius[-1]),
                "base": float(syn_c.exact_radius[0]),
            },
            "synthesis_cone_mm": syn_c.get("cone-least-squares").parameters,
            "paper_cone_max_distance_from_straight_at_6bar_mm": paper_straightness,
            "paper_cone_max_distance_from_straight_at_6bar_percent_of_L": 100
            * paper_straightness
            / paper.length,
            "synthesis_cone_max_distance_from_straight_at_6bar_percent_of_L": 100
            * syn_c.get("cone-least-squares").deviation_design_mm
            / paper.length,
        },
        "insertion": {name: plan.to_dict() for name, plan in plans.items()},
        "insertion_stats": {name: _plan_stats(plan) for name, plan in plans.items()},
    }


def _trend(name: str, plan: dict) -> str:
    pts = [
        (s["free_length_fraction"], s["pressure_exact_bar"])
        for s in plan["steps"]
        if s["pressure_exact_bar"] is not None
    ]
    if not pts:
        return f"{name}: no admissible pressure at any step"
    peak = max(pts, key=lambda v: v[1])
    return (
        f"{name}: {pts[0][1]:.2f} bar at {pts[0][0]:.1f}, highest {peak[1]:.2f} bar at "
        f"{peak[0]:.1f}, {pts[-1][1]:.2f} bar at {pts[-1][0]:.1f}"
    )


def _report(summary: dict) -> str:
    cmp_ = summary["paper_cone_vs_synthesis"]
    stats = summary["insertion_stats"]
    lines = [
        "# fluidrod reproduce: the paper's method on the built-in cases",
        "",
        "Zentner, Griebel, Hügl, *Fluid-mechanical compliant actuator for the insertion of a "
        "cochlear implant electrode carrier*, Mechanism and Machine Theory 142 (2019) 103590.",
        "",
        f"Anatomy `paper-basal-turn` (Eq. 3 read at 1:1, `s` in mm) at {summary['scale']:g}:1; "
        "outer wall at a published scala-tympani width (see the docs). Required clearance "
        "1 % of L, pressure step 0.05 bar, pressure limit 6 bar.",
        "",
        "![cochlea](cochlea.png)",
        "",
        "## Designs",
        "",
        "| design | kind | r tip (mm) | r base (mm) | a (mm) |",
        "|---|---|---|---|---|",
    ]
    for name, d in summary["designs"].items():
        lines.append(
            f"| {name} | {d['kind']} | {d['tip_radius_mm']:.3f} | "
            f"{d['base_radius_mm']:.3f} | {d['target_offset_mm']:.3f} |"
        )
    lines += [
        "",
        "## Synthesis (paper Eq. 6) and the paper's stated cone",
        "",
        f"Our exact profile for the paper's curved inputs runs from "
        f"{cmp_['synthesis_exact_mm']['base']:.2f} mm at the base to "
        f"{cmp_['synthesis_exact_mm']['tip']:.2f} mm at the tip; its least-squares cone is "
        f"r1 = {cmp_['synthesis_cone_mm']['tip_radius_mm']:.2f} mm, "
        f"r2 = {cmp_['synthesis_cone_mm']['base_radius_mm']:.2f} mm. The paper states "
        "r1 = 2.0 mm, r2 = 2.7 mm. At 6 bar the paper's cone is "
        f"{cmp_['paper_cone_max_distance_from_straight_at_6bar_percent_of_L']:.1f} % of L "
        "from straight (it is too thin, so it over-bends), ours "
        f"{cmp_['synthesis_cone_max_distance_from_straight_at_6bar_percent_of_L']:.2f} % of L. "
        "Nothing was tuned to make them agree; the difference comes from the units of Eq. 3 "
        "(docs/model.md, cochlea), which the paper does not state.",
        "",
        "| approximation | kind | deviation at design pressure (% of L) | unpressurised (% of L) |",
        "|---|---|---|---|",
    ]
    for kind in ("curved", "straight"):
        for a in summary["synthesis"][kind]["approximations"]:
            lines.append(
                f"| {a['label']} | {kind} | {a['deviation_at_design_pressure_percent_of_L']:.3f} | "
                f"{a['deviation_unpressurised_percent_of_L']:.3f} |"
            )
    lines += [
        "",
        "![radius](fig07_radius_curved.png) ![radius](fig07_radius_straight.png)",
        "",
        "![shapes](fig08_shapes_curved.png) ![shapes](fig08_shapes_straight.png)",
        "",
        "## Insertion",
        "",
        "Exact pressure (bar) per step, with the paper's 0.05-bar procedure in brackets and "
        "the admissible window:",
        "",
        "| Lf/L | " + " | ".join(summary["insertion"]) + " |",
        "|---" * (1 + len(summary["insertion"])) + "|",
    ]
    plans = summary["insertion"]
    n = len(next(iter(plans.values()))["steps"])
    for i in range(n):
        cells = []
        for plan in plans.values():
            st = plan["steps"][i]
            w = st["window_bar"]
            cells.append(
                f"{_fmt(st['pressure_exact_bar'])} ({_fmt(st['pressure_bar'])}) "
                + ("[—]" if w is None else f"[{w[0]:.2f}, {w[1]:.2f}]")
            )
        frac = next(iter(plans.values()))["steps"][i]["free_length_fraction"]
        lines.append(f"| {frac:.1f} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "![pressures](fig12_13_pressures.png)",
        "",
        "![straight](fig10_insertion_synth-straight.png) "
        "![curved](fig11_insertion_paper-curved.png) "
        "![curved](fig11_insertion_synth-curved.png)",
        "",
        "## The paper's questions about the insertion, answered in our numbers",
        "",
    ]
    pc, ss = stats["paper-curved"], stats["synth-straight"]
    sc, s57 = stats["synth-curved"], stats["synth-curved-a5.7"]
    lines.append(
        "* *Which carrier needs less pressure.* Straight stand-in (synth-straight): up to "
        f"{_fmt(ss['max_pressure_bar'])} bar, mean {_fmt(ss['mean_pressure_bar'])} bar over "
        f"{ss['steps_with_admissible_pressure']}/{ss['steps']} feasible steps; paper-curved: up to "
        f"{_fmt(pc['max_pressure_bar'])} bar, mean {_fmt(pc['mean_pressure_bar'])} bar over "
        f"{pc['steps_with_admissible_pressure']}/{pc['steps']} steps; synth-curved: up to "
        f"{_fmt(sc['max_pressure_bar'])} bar over {sc['steps_with_admissible_pressure']}/"
        f"{sc['steps']} steps."
    )
    lines.append(
        "* *How the pressure develops* (exact pressure against Lf/L): "
        + "; ".join(_trend(name, plan) for name, plan in plans.items())
        + "."
    )
    lines.append(
        "* *Does the curved carrier need pressure at the end?* The paper's design claim "
        "(docs/model.md, synthesis): unpressurised it rests in the target. paper-curved at full insertion: "
        f"{_fmt(pc['final_pressure_bar'])} bar; synth-curved: {_fmt(sc['final_pressure_bar'])} bar."
    )
    lines.append(
        "* The two procedures agree to within one pressure step: largest |grid − exact| "
        + ", ".join(f"{k}: {_fmt(v['max_grid_minus_exact_bar'], 3)} bar" for k, v in stats.items())
        + "."
    )
    d57 = summary["designs"]["synth-curved-a5.7"]
    dd = summary["designs"]["synth-curved"]
    lines += [
        "",
        "## Design for insertability (docs/model.md, design for insertability)",
        "",
        "The paper chooses the offset a by hand (5.7 mm). With our synthesis the carrier is "
        f"thicker (base radius {d57['base_radius_mm']:.2f} mm), so with a = 5.7 mm its gap to "
        f"the inner wall at the stylet tip, a - h - r2, is "
        f"{5.7 - 1.65 - d57['base_radius_mm']:.2f} mm, below the 1 % clearance (1.26 mm) at "
        f"every pressure: synth-curved-a5.7 has an admissible pressure at "
        f"{s57['steps_with_admissible_pressure']} of {s57['steps']} steps. `fluidrod design` "
        f"chooses a = {dd['target_offset_mm']:.2f} mm for the same inputs (the largest "
        "smallest margin over all steps and both walls): synth-curved has an admissible "
        f"pressure at {sc['steps_with_admissible_pressure']} of {sc['steps']} steps, its base "
        f"radius {dd['base_radius_mm']:.2f} mm; at the centred pressures (the largest smallest "
        "margin at each step, `fluidrod insert --rule centred`) every clearance is at least "
        f"{summary['centred_min_margin_mm']['synth-curved']:.2f} mm above the required one. "
        "The straight stand-in synth-straight likewise: a = "
        f"{summary['designs']['synth-straight']['target_offset_mm']:.2f} mm, "
        f"{ss['steps_with_admissible_pressure']}/{ss['steps']} steps, smallest margin "
        f"{summary['centred_min_margin_mm']['synth-straight']:.2f} mm. With the paper's "
        "procedure the pressures lie on a window's edge, where one wall is at exactly the "
        "required clearance.",
        "",
        "![curved](fig11_insertion_synth-curved-a5.7.png)",
        "",
        "## Contact (docs/model.md, contact)",
        "",
        "synth-curved-a5.7 does not meet the 1 % clearance, but it does not touch either: at "
        "every step some pressure keeps it off both walls (`insert --contact` reports 0 N). "
        "With a weaker pump it does touch, and `fluidrod insert --contact` gives each step "
        "the pressure with the smallest largest contact force (the frictionless "
        "equilibrium of the free part against rigid walls):",
        "",
    ]
    for name, c in summary["contact"].items():
        lines.append(
            f"* {name.replace('_', ' ').replace('pump limit', 'pump limit').replace(' bar', ' bar')}"
            f": largest force {c['largest_N']:.3g} N at 9.5:1, "
            f"{c['largest_at_1to1_mN']:.3g} mN for the 1:1 carrier (forces scale with the "
            "square of the scale); conventional electrode arrays reach 17-44 mN in vivo "
            "(Front. Neurol. 2024)."
        )
    lines += [
        "",
        "![forces](contact_forces_synth-curved-a5.7.png) ![contact](contact_synth-curved-a5.7.png)",
        "",
    ]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- a patient's design
def _report_3d(check: PlanClearance3D) -> str:
    """The design report's section on the 3D lumen."""
    import math

    p, d = check.plane, check.default_plane
    lines = [
        "",
        "## In the 3D lumen",
        "",
        f"The carrier's bending plane passes through the stylet tip at z = {p.height:.3f} mm "
        f"(1:1, along the modiolar axis), rolled {math.degrees(p.roll):.1f}° about the "
        "trajectory"
        + (
            ""
            if d is None
            else f"; chosen for the largest smallest 3D clearance (the lumen's centre line "
            f"there is at z = {d.height:.3f} mm)"
        )
        + f". With the required clearance of {check.required_clearance:.3f} mm the plan is "
        f"{check.verdict()}.",
        "",
        "| step | 3D clearance (mm) | binds at | s (mm) | depth (°) |",
        "|---:|---:|:--|---:|---:|",
    ]
    for st in check.steps:
        if st is None:
            continue
        lines.append(
            f"| {st.step} | {st.clearance:.3f} | {st.binding} | {st.carrier_s:.3f} | "
            f"{math.degrees(st.depth):.0f} |"
        )
    lines += [
        "",
        "The roof is the basilar membrane's side of the scala tympani. "
        "![3D clearance](clearance3d.png)",
        "",
        "![the carrier in the lumen](lumen3d.png)",
        "",
    ]
    return "\n".join(lines)


def _report_robust(rd: RobustDesign) -> str:
    """The report's robust-design section (markdown)."""
    lo, hi = rd.robustness.intervals()["clear"]
    state = "reaches" if rd.feasible_robust else "does not reach"
    return "\n".join(
        [
            "",
            "## Robust design",
            "",
            f"The offset was chosen for the largest probability of staying clear over "
            f"{rd.robustness.count} perturbed insertions (the same ones for every offset): "
            f"a = {rd.result.offset:.4g} mm, P(clear) {100 * rd.robustness.probability_clear:.1f} % "
            f"(95 % interval {100 * lo:.1f}-{100 * hi:.1f} %), which {state} the target of "
            f"{100 * rd.target:.0f} %. The nominal design (the largest smallest margin, "
            f"a = {rd.nominal.offset:.4g} mm, margin {rd.nominal.min_margin:.3g} mm) stays clear in "
            f"{100 * rd.nominal_robustness.probability_clear:.1f} %; the robust one's margin is "
            f"{rd.result.min_margin:.3g} mm.",
            "",
        ]
    )


def _report_advice(advice: ToleranceAdvice) -> str:
    """The report's tolerance section (markdown): a table and the advice."""
    from fluidrod.planning.sensitivity import PERTURBATIONS

    lines = [
        "",
        f"## Tolerances for {100 * advice.target:.0f} %",
        "",
        f"With every tolerance as now, P(clear) is {100 * advice.p_clear:.1f} % "
        f"({advice.count} perturbed insertions, seed {advice.seed}); the limiting one is "
        f"{PERTURBATIONS[advice.limiting][0]} (leaving it out raises P(clear) the most). "
        "Each row: P(clear) with that tolerance alone and with it left out, and the "
        "largest SD that reaches the target with the others as now.",
        "",
        "| tolerance | SD now | P(clear) alone | P(clear) without | SD for the target |",
        "|---|---|---|---|---|",
    ]
    for i in advice.inputs:
        what, unit = PERTURBATIONS[i.name]
        need = "not by this alone" if i.sd_for_target is None else f"{i.sd_for_target:.2g} {unit}"
        lines.append(
            f"| {what} | {i.sd:.3g} {unit} | {100 * i.p_alone:.1f} % | "
            f"{100 * i.p_without:.1f} % | {need} |"
        )
    lines += ["", *[f"- {s}" for s in advice.sentences()], "", "![tolerances](tolerances.png)", ""]
    return "\n".join(lines)


def write_patient_files(
    folder: Path,
    design: Design,
    anatomy: Anatomy,
    schedule: Schedule | None,
    *,
    advice: ToleranceAdvice | None = None,
    robust_design: RobustDesign | None = None,
    three_d: PlanClearance3D | None = None,
) -> dict[str, str]:
    """Into ``folder``: the operating room's ``schedule.csv`` and ``schedule.pdf`` and the
    patient page ``patient.html`` (where ``schedule`` is given), and ``tolerances.png``
    (where ``advice`` is); returns the files written with their descriptions (what
    ``fluidrod design --out`` and ``fluidrod report`` write alike)."""
    from fluidrod.apps import plots

    files: dict[str, str] = {}
    if schedule is not None:
        from fluidrod.apps.patient_page import write_patient_page

        write_csv(folder / "schedule.csv", schedule.header(), schedule.rows())
        plots.plot_schedule(schedule, anatomy, folder / "schedule.pdf")
        write_patient_page(
            folder / "patient.html",
            design,
            anatomy,
            schedule,
            advice=advice,
            robust_design=robust_design,
            three_d=three_d,
        )
        files["schedule.csv"] = "the insertion schedule for the operating room (lengths at 1:1)"
        files["schedule.pdf"] = "the insertion schedule on one page"
        files["patient.html"] = (
            "the patient page: schedule, verdict and the insertion to step through"
        )
    if advice is not None:
        plots.plot_tolerances(advice, folder / "tolerances.png")
        files["tolerances.png"] = "P(clear) with each tolerance alone and left out"
    return files


def write_design_folder(
    result: DesignResult,
    anatomy: Anatomy,
    anatomy_ref: str,
    out: str | Path,
    robustness: Robustness | None = None,
    three_d: PlanClearance3D | None = None,
    schedule: Schedule | None = None,
    advice: ToleranceAdvice | None = None,
    robust_design: RobustDesign | None = None,
) -> dict[str, str]:
    """Write a designed carrier to ``out``: ``design.toml`` (its anatomy by path,
    relative to the folder, or by built-in name), ``plan.json``, ``plan.csv``,
    ``insertion.png``, ``report.md`` (with how likely the plan stays clear, where
    ``robustness`` is given; with its 3D clearance in the lumen and ``clearance3d.png``
    where ``three_d`` is), the operating room's ``schedule.csv`` and ``schedule.pdf``
    (where ``schedule`` is given), ``tolerances.png`` and the report's tolerance section
    (where ``advice`` is) and, last, ``manifest.json``. Returns the files with their
    descriptions."""
    from dataclasses import replace

    from fluidrod.anatomy.cochlea import is_builtin_anatomy
    from fluidrod.apps import plots

    folder = ensure_folder(out)
    reference = anatomy_ref if is_builtin_anatomy(anatomy_ref) else str(Path(anatomy_ref).resolve())
    design = replace(result.design, anatomy=reference)
    save_design(design, folder / "design.toml")
    plan = result.plan
    summary = result.to_dict()
    if robustness is not None:
        summary["robustness"] = robustness.to_dict()
    plan_json = add_3d_keys(plan.to_dict(), three_d)
    write_json(folder / "plan.json", {**plan_json, "design_summary": summary})
    header, rows = plan.csv_rows()
    write_csv(folder / "plan.csv", header, rows)
    plots.plot_insertion(plan, anatomy, folder / "insertion.png")
    report = _design_report(result, robustness)
    files = {
        "design.toml": "the carrier (design file; its anatomy by path)",
        "plan.json": "the insertion plan (centred pressures) and the design summary",
        "plan.csv": "the insertion plan, one row per step",
        "insertion.png": "the carrier at every step inside the walls",
        "report.md": "the design report",
    }
    files.update(
        write_patient_files(
            folder,
            design,
            anatomy,
            schedule,
            advice=advice,
            robust_design=robust_design,
            three_d=three_d,
        )
    )
    if robust_design is not None:
        report += _report_robust(robust_design)
    if advice is not None:
        report += _report_advice(advice)
    if three_d is not None:
        plots.plot_clearance_3d(three_d, folder / "clearance3d.png")
        plots.plot_carrier_in_lumen(three_d, anatomy, folder / "lumen3d.png")
        files["lumen3d.png"] = (
            "the carrier in the 3D lumen, and unrolled against the floor and roof where it "
            "comes closest"
        )
        files["clearance3d.png"] = "each step's 3D clearance along the carrier in the lumen"
        report += _report_3d(three_d)
    atomic_write_text(folder / "report.md", report)
    inputs = [] if is_builtin_anatomy(anatomy_ref) else [anatomy_ref]
    write_manifest(folder, files, inputs=inputs, extra={"what": "fluidrod design"})
    return files


def robustness_sentence(robustness: Robustness, seed: int | None = None) -> str:
    """How likely a plan stays clear, in one sentence: both probabilities and their 95 %
    intervals (the design report's, and ``fluidrod design``'s line)."""
    ci = robustness.intervals()
    drawn = "seeded" if seed is None else f"seed {seed}"
    return (
        f"Under the lab's tolerances ({robustness.count} perturbed insertions of the plan: "
        f"modulus, pump pressure, stylet stop, moulded radius and walls at random, {drawn}), "
        f"every step keeps the required clearance in {100 * robustness.probability_clear:.1f} % "
        f"of them (95 % interval {100 * ci['clear'][0]:.1f}-{100 * ci['clear'][1]:.1f} %), "
        f"and no step touches a wall in {100 * robustness.probability_contact_free:.1f} % "
        f"({100 * ci['contact_free'][0]:.1f}-{100 * ci['contact_free'][1]:.1f} %)."
    )


def _design_report(result: DesignResult, robustness: Robustness | None = None) -> str:
    d = result.to_dict()
    plan = result.plan
    state = (
        "**feasible**: every step has an admissible pressure"
        if result.feasible
        else ("**not feasible**: " + (result.binding_constraint or ""))
    )
    lines = [
        f"# {d['design']}: a {d['kind']} carrier for {d['anatomy']}",
        "",
        state + ".",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| scale | {d['scale']:g}:1 |",
        f"| length L | {d['length_mm']:.4g} mm |",
        f"| offset a (fibre to inner wall at the stylet tip) | {d['offset_mm']:.4g} mm |",
        f"| allowed by the base (docs/model.md, design for insertability) | {d['offset_range_mm'][0]:.4g} to "
        f"{d['offset_range_mm'][1]:.4g} mm |",
        f"| outer radius, base to tip ({d['profile']}) | {d['base_radius_mm']:.4g} to "
        f"{d['tip_radius_mm']:.4g} mm |",
        f"| cavity radius ri, fibre offset h | {d['cavity_radius_mm']:.4g} mm, "
        f"{d['fibre_offset_mm']:.4g} mm |",
        f"| required clearance | {d['required_clearance_mm']:.4g} mm |",
        f"| smallest margin (clearance less the required, all steps, both walls) | "
        f"{d['min_margin_mm']:.3g} mm |",
        f"| design pressure and limit | {d['design_pressure_bar']:g} bar |",
        "",
        "Each step's pressure is the centred one: the pressure with the largest smallest "
        "margin to both walls (the middle of a flat range), not the window's edge the "
        "paper's procedure takes.",
        "",
        "| step | free length (mm) | pressure (bar) | window (bar) | inner clearance (mm) "
        "| outer clearance (mm) | margin (mm) |",
        "|---|---|---|---|---|---|---|",
    ]
    for s in plan.steps:
        window = "-" if s.window is None else f"{s.window[0] / BAR:.2f}-{s.window[1] / BAR:.2f}"
        outer = "-" if s.outer is None else f"{s.outer.clearance:.3f}"
        lines.append(
            f"| {s.index} | {s.free_length:.4g} | {_fmt(None if s.pressure_exact is None else s.pressure_exact / BAR)} "
            f"| {window} | {s.inner.clearance:.3f} | {outer} | {_fmt(s.margin, 3)} |"
        )
    if robustness is not None:
        lines += ["", robustness_sentence(robustness)]
    lines += [
        "",
        "![insertion](insertion.png)",
        "",
        f"Offsets tried: {len(result.evaluations)} (from "
        f"{min(a for a, _ in result.evaluations):.4g} to "
        f"{max(a for a, _ in result.evaluations):.4g} mm).",
        "",
        "Next: `fluidrod export design.toml --out moulds/` writes the carrier, the mould "
        "halves, the core form and the slot film; `fluidrod template design.toml "
        "--insertion --out template.pdf` a true-scale template of the steps.",
    ]
    if plan.warnings:
        lines += ["", "Warnings:", *[f"- {w}" for w in plan.warnings]]
    return "\n".join(lines) + "\n"
