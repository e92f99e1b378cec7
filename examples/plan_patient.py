"""Plan an insertion for a patient without segmentation, from the A-value of a clinical CT.

Run:  python examples/plan_patient.py [A-value in mm] [output folder]

Builds the basal turn from Escudé et al. (2006), designs a curved carrier for it at 1:1
(the offset chosen so that every step keeps the required clearance with the largest
margin, ``fr.design_carrier``), plans the 10-step insertion with the design's (centred)
rule, and writes the design file, the schedule for the operating room (CSV), the plan
(JSON) and a figure. It ends with the verdict: whether every step has an admissible
pressure, and how likely the plan stays clear under the lab's tolerances.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import fluidrod as fr
from fluidrod.apps.plots import plot_insertion
from fluidrod.io.tables import write_csv


def main(a_value: float = 9.23, out: str = "patient-plan") -> fr.InsertionPlan:
    anatomy = fr.escude_anatomy(a_value)
    result = fr.design_carrier(anatomy, kind="curved", scale=1.0, name=f"curved-A{a_value:g}")
    schedule = fr.operating_schedule(result.design, anatomy, result.plan, perturbations=1000)
    plan = schedule.plan
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "plan.json").write_text(json.dumps(plan.to_dict(), indent=2))
    write_csv(folder / "schedule.csv", schedule.header(), schedule.rows())
    plot_insertion(plan, anatomy, folder / "plan.png")
    fr.save_design(result.design, folder / "design.toml")
    print(
        f"{result.design.name}: offset a = {result.offset:.3f} mm, length {result.design.length:.2f} mm"
    )
    for step in schedule.steps:
        print(
            f"  step {step.step:2d}: free {step.free_length:5.2f} mm, tip at {step.depth:3.0f}°, "
            + ("no admissible pressure" if step.window is None else f"set {step.pressure:.2f} bar")
            + ("" if step.clearance is None else f", clearance {step.clearance:.3f} mm")
        )
    verdict = (
        "feasible: every step keeps the required clearance"
        if result.feasible
        else f"NOT feasible: {result.binding_constraint}"
    )
    lo, hi = schedule.robustness.intervals()["clear"]
    print(
        f"verdict: {verdict} ({result.plan.required_clearance:.3f} mm), smallest margin "
        f"{result.min_margin:.3f} mm; under the lab's tolerances it stays clear in "
        f"{100 * schedule.p_clear:.1f} % of 1000 perturbed insertions ({100 * lo:.1f}-{100 * hi:.1f} %)"
    )
    return plan


if __name__ == "__main__":
    main(*(float(sys.argv[1]),) if len(sys.argv) > 1 else (), *sys.argv[2:3])
