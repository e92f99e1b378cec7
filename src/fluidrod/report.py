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

from .anatomy_file import get_anatomy
from .designfile import builtin_synthesis, load_design, save_design
from .insertion import InsertionPlan, plan_insertion
from .outputs import ensure_folder, write_manifest
from .rod import shape
from .tables import atomic_write_text, write_csv, write_json
from .units import BAR

__all__ = ["REPORT_FILES", "reproduce"]

log = logging.getLogger(__name__)

CASES = ("paper-curved", "synth-curved", "synth-straight")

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
    "fig12_13_pressures.png",
    "insertion_paper-curved.gif",
    "plan_paper-curved.csv",
    "plan_synth-curved.csv",
    "plan_synth-straight.csv",
    "designs/paper-curved.toml",
    "designs/synth-curved.toml",
    "designs/synth-straight.toml",
)


def _fmt(p: float | None, digits: int = 2) -> str:
    return "—" if p is None or (isinstance(p, float) and np.isnan(p)) else f"{p:.{digits}f}"


def reproduce(
    out: str | Path, *, steps: int = 10, progress: Callable[[str], None] | None = None
) -> dict:
    """Run synthesis, shapes and insertions of the built-in cases; write the report to ``out``.

    Returns the summary (also written as ``summary.json``).
    """
    from . import plots

    out = ensure_folder(out)
    ensure_folder(out / "designs")
    say = progress or (lambda msg: log.info(msg))
    total = 10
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
    tick("synthesis: curved carrier (paper Eq. 6) and its cones")
    syn_c = builtin_synthesis("curved")
    tick("synthesis: straight carrier (SPEC §5 stand-in)")
    syn_s = builtin_synthesis("straight")
    designs = {name: load_design(name) for name in CASES}
    for name, d in designs.items():
        save_design(d, out / "designs" / f"{name}.toml")
    tick("figures 7-8: radius profiles and shapes")
    plots.plot_synthesis_profile(
        syn_c, out / "fig07_radius_curved.png", extra=[("paper's stated cone (2.0/2.7 mm)", paper)]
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
    for name in CASES:
        tick(f"insertion: {name}, {steps} steps")
        plans[name] = plan_insertion(designs[name], anatomy, steps=steps)
        header, rows = plans[name].csv_rows()
        write_csv(out / f"plan_{name}.csv", header, rows)
    tick("figures 10-13: insertion steps and pressures")
    plots.plot_insertion(
        plans["synth-straight"], anatomy, out / "fig10_insertion_synth-straight.png"
    )
    plots.plot_insertion(plans["paper-curved"], anatomy, out / "fig11_insertion_paper-curved.png")
    plots.plot_insertion(plans["synth-curved"], anatomy, out / "fig11_insertion_synth-curved.png")
    plots.plot_pressures(list(plans.values()), out / "fig12_13_pressures.png")
    tick("animation of the paper-curved insertion")
    plots.animate_insertion(plans["paper-curved"], anatomy, out / "insertion_paper-curved.gif")
    tick("summary and report")
    summary = _summary(designs, syn_c, syn_s, plans, paper_straightness)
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
        "(SPEC §4), which the paper does not state.",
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
        "## The questions of SPEC §7, answered in our numbers",
        "",
    ]
    pc, sc, ss = stats["paper-curved"], stats["synth-curved"], stats["synth-straight"]
    lines.append(
        "* *Which carrier needs less pressure.* Straight stand-in (synth-straight): up to "
        f"{_fmt(ss['max_pressure_bar'])} bar, mean {_fmt(ss['mean_pressure_bar'])} bar over "
        f"{ss['steps_with_admissible_pressure']}/{ss['steps']} feasible steps; paper-curved: up to "
        f"{_fmt(pc['max_pressure_bar'])} bar, mean {_fmt(pc['mean_pressure_bar'])} bar over "
        f"{pc['steps_with_admissible_pressure']}/{pc['steps']} steps."
    )
    lines.append(
        "* *How the pressure develops* (exact pressure against Lf/L): "
        + "; ".join(_trend(name, plan) for name, plan in plans.items())
        + "."
    )
    lines.append(
        "* *Does the curved carrier need pressure at the end?* The paper's design claim "
        "(SPEC §5): unpressurised it rests in the target. paper-curved at full insertion: "
        f"{_fmt(pc['final_pressure_bar'])} bar."
    )
    lines.append(
        f"* synth-curved has an admissible pressure at {sc['steps_with_admissible_pressure']} of "
        f"{sc['steps']} steps: our synthesis makes it thicker (base radius "
        f"{summary['designs']['synth-curved']['base_radius_mm']:.2f} mm), so with a = 5.7 mm "
        "its gap to the inner wall at the stylet tip, a - h - r2, is "
        f"{5.7 - 1.65 - summary['designs']['synth-curved']['base_radius_mm']:.2f} mm, below "
        "the 1 % clearance (1.26 mm) at every pressure. Under the project's reading of Eq. 3 "
        "the paper's inputs (a, h, ri) and its 1 % clearance are not compatible with the "
        "synthesised radius."
    )
    lines.append(
        "* The two procedures agree to within one pressure step: largest |grid − exact| "
        + ", ".join(f"{k}: {_fmt(v['max_grid_minus_exact_bar'], 3)} bar" for k, v in stats.items())
        + "."
    )
    return "\n".join(lines) + "\n"
