"""Plan an insertion for a patient without segmentation, from the A-value of a clinical CT.

Run:  python examples/plan_patient.py [A-value in mm] [output folder]

Builds the basal turn from Escudé et al. (2006), synthesises a curved carrier for it at
the paper's 9.5:1 demonstrator scale with the paper's cavity, fibre and material, plans a
10-step insertion and writes the plan (CSV, JSON) and a figure.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import fluidrod as fr
from fluidrod.apps.plots import plot_insertion


def main(a_value: float = 9.23, out: str = "patient-plan") -> fr.InsertionPlan:
    anatomy = fr.escude_anatomy(a_value)
    result = fr.synthesize(
        anatomy,
        kind="curved",
        pressure=6 * fr.BAR,
        cavity_radius=0.95,
        fibre_offset=1.65,
        offset=5.7,
        material=fr.ConstantModulus(0.826),
        length=100.0,
        scale=9.5,
        name=f"curved-A{a_value:g}",
    )
    design = result.best_cone
    plan = fr.plan_insertion(design, anatomy, steps=10)
    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "plan.json").write_text(json.dumps(plan.to_dict(), indent=2))
    plot_insertion(plan, anatomy, folder / "plan.png")
    fr.save_design(design, folder / "design.toml")
    for step in plan.steps:
        p = step.pressure_exact
        print(
            f"Lf = {step.free_length:6.1f} mm: "
            + ("no admissible pressure" if p is None else f"{p / fr.BAR:.2f} bar")
        )
    return plan


if __name__ == "__main__":
    main(*(float(sys.argv[1]),) if len(sys.argv) > 1 else (), *sys.argv[2:3])
