"""Robust design and tolerance advice on the Escudé patients and the mean 3D model (1:1).

Run:  python benchmarks/robust_design.py --out benchmarks/robust_design.md
      python benchmarks/robust_design.py --quick          (two patients, 200 perturbations)

For each patient and kind: the nominal design (the largest smallest margin) and the
robust one (``design_robust``: the largest P(clear) over the same perturbations), each
one's P(clear) with its 95 % interval, the limiting tolerance and the tolerance advice for
95 % (``tolerance_advice``), and the time of the robust design on one core (the median of
``--repeat`` runs; the plan's robustness of 1,000 perturbations alone is timed too, the
baseline a robust design is made of). The lab's default tolerances (docs/trial.md);
1,000 perturbations, seed 0.
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

import numpy as np
from lumen3d import timed

import fluidrod as fr
from fluidrod.planning.sensitivity import PERTURBATIONS, tolerance_advice
from fluidrod.planning.uncertainty import plan_robustness
from fluidrod.planning.walls import WallTables

MEAN = (
    Path(__file__).resolve().parents[1]
    / "examples/scala-tympani-mean-model/ST_mean_model_2024_MHH_Froehlich.stl"
)


def case(name: str, anatomy: fr.Anatomy, kind: str, count: int, repeat: int) -> dict:
    tables = WallTables()
    t_design, rd = timed(
        lambda: fr.design_robust(anatomy, kind=kind, scale=1.0, count=count, tables=tables),
        repeat,
    )
    nominal = rd.nominal
    t_robustness, _ = timed(
        lambda: plan_robustness(nominal.design, anatomy, nominal.plan, count=count, tables=tables),
        repeat,
    )
    advice = tolerance_advice(rd.result.design, anatomy, rd.result.plan, count=count, tables=tables)
    ci_n = rd.nominal_robustness.intervals()["clear"]
    ci_r = rd.robustness.intervals()["clear"]
    return {
        "patient": name,
        "kind": kind,
        "nominal_offset_mm": nominal.offset,
        "nominal_margin_mm": nominal.min_margin,
        "nominal_p_clear": rd.nominal_robustness.probability_clear,
        "nominal_p_clear_ci": list(ci_n),
        "robust_offset_mm": rd.result.offset,
        "robust_margin_mm": rd.result.min_margin,
        "robust_p_clear": rd.robustness.probability_clear,
        "robust_p_clear_ci": list(ci_r),
        "feasible_robust": rd.feasible_robust,
        "limiting": advice.limiting,
        "limiting_p_without": max(i.p_without for i in advice.inputs),
        "common_factor_for_95": advice.common_factor,
        "single_tolerance_for_95": {
            i.name: i.sd_for_target for i in advice.inputs if i.sd_for_target is not None
        },
        "robust_design_s": t_design,
        "robustness_1000_s": t_robustness,
        "offsets_tried": len(rd.evaluations),
    }


def table(rows: list[dict], count: int) -> str:
    out = [
        "# Robust design on the Escudé patients and the mean 3D model (1:1)",
        "",
        f"`python benchmarks/robust_design.py` on {platform.machine()}, Python "
        f"{platform.python_version()}, numpy {np.__version__}; one core; {count} perturbations "
        "(seed 0) under the lab's default tolerances (modulus 10 %, pressure 0.1 bar, stylet "
        "stop 0.5 mm, radius 0.03 mm, walls 0.1 mm, at 1:1); times are medians.",
        "",
        "| patient | kind | nominal a (mm) | nominal P(clear) | robust a (mm) | robust P(clear) "
        "| limiting | P(clear) without it | all SDs at x for 95 % | robust design (s) "
        "| robustness, 1000 (s) |",
        "|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lo, hi = r["robust_p_clear_ci"]
        factor = "-" if r["common_factor_for_95"] is None else f"{r['common_factor_for_95']:.2f}"
        out.append(
            f"| {r['patient']} | {r['kind']} | {r['nominal_offset_mm']:.3f} | "
            f"{r['nominal_p_clear']:.3f} | {r['robust_offset_mm']:.3f} | "
            f"{r['robust_p_clear']:.3f} ({lo:.3f}-{hi:.3f}) | "
            f"{PERTURBATIONS[r['limiting']][0]} | {r['limiting_p_without']:.3f} | {factor} | "
            f"{r['robust_design_s']:.2f} | {r['robustness_1000_s']:.2f} |"
        )
    single = [r for r in rows if r["single_tolerance_for_95"]]
    out += [
        "",
        "No single tolerance reaches 95 % on any case above"
        if not single
        else "Single tolerances that reach 95 % with the others as now: "
        + "; ".join(
            f"{r['patient']} {r['kind']}: "
            + ", ".join(
                f"{PERTURBATIONS[n][0]} {sd:.2g} {PERTURBATIONS[n][1]} SD"
                for n, sd in r["single_tolerance_for_95"].items()
            )
            for r in single
        )
        + ".",
        "",
        "P(clear) is planar (the perturbed plan against the planar walls, for the mean 3D "
        "model the walls projected from its lumen); the 3D clearance is checked for the "
        "nominal plan only (benchmarks/lumen3d.md).",
        "",
        "Goal: a robust design of one patient under 10 s on one core; the robustness of one "
        "plan (1,000 perturbations) under 1 s.",
    ]
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="two cases, 200 perturbations, once")
    ap.add_argument("--out", help="write the table (markdown)")
    ap.add_argument("--json", help="write the rows (JSON)")
    args = ap.parse_args(argv)
    count, repeat = (200, 1) if args.quick else (1000, args.repeat)
    patients = [(f"escude-A{a}", fr.escude_anatomy(a)) for a in (7.9, 9.23, 10.8)]
    kinds = ("curved", "straight")
    if args.quick:
        patients, kinds = patients[1:2], ("curved", "straight")
    else:
        patients.append(("mean 3D model", fr.import_cochlea(MEAN)))
    rows = [case(name, anat, kind, count, repeat) for name, anat in patients for kind in kinds]
    text = table(rows, count)
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2), encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
