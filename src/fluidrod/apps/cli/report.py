"""``fluidrod report``: the patient page and the schedule of a design made earlier."""

from __future__ import annotations

import argparse
from pathlib import Path

from fluidrod.apps.cli._common import (
    add_tolerance_args,
    count_in,
    load_design_argument,
    parse_probability,
    print_json,
    tolerances_from,
)
from fluidrod.units import parse_fraction_or_length


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``report`` and its options."""
    p = sub.add_parser(
        "report",
        help="the patient page (HTML), the schedule (CSV, one-page PDF) of a design",
        description="For a design file (fluidrod design --out writes one) and its anatomy: "
        "the insertion schedule, how likely the plan stays clear under the tolerances, "
        "which tolerance limits it (--advice) and the patient page, a self-contained HTML "
        "file with a slider over the steps (in 3D where the anatomy has a lumen).",
    )
    p.add_argument("design")
    p.add_argument("--anatomy", help="default: the design's, else paper-basal-turn")
    p.add_argument("--steps", type=count_in(1, 1000), default=10)
    p.add_argument("--clearance", default="1%", help="'1%%' of L or a length ('1.2mm')")
    p.add_argument("--perturbations", type=count_in(0, 100_000), default=1000)
    p.add_argument("--seed", type=count_in(0, 2**32 - 1), default=0, help="of the perturbations")
    p.add_argument("--advice", action="store_true", help="the tolerance advice for --target")
    p.add_argument("--target", default="95%", help="with --advice: the P(clear) to reach")
    add_tolerance_args(p)
    p.add_argument("--out", required=True, metavar="DIR", help="the folder to write")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.cli._common import in_its_own_anatomy, load_anatomy_argument
    from fluidrod.apps.report import write_patient_files
    from fluidrod.io.outputs import ensure_folder, write_manifest
    from fluidrod.planning.schedule import operating_schedule, schedule_plan
    from fluidrod.planning.uncertainty import plan_robustness
    from fluidrod.planning.walls import WallTables

    design = load_design_argument(args.design)
    anatomy_ref = args.anatomy or design.anatomy or "paper-basal-turn"
    anatomy = load_anatomy_argument(anatomy_ref)
    clearance = parse_fraction_or_length(args.clearance, "--clearance", design.length)
    uncertainty = tolerances_from(args)
    target = parse_probability(args.target, "--target")
    tables = WallTables()
    plan = schedule_plan(design, anatomy, steps=args.steps, clearance=clearance, tables=tables)
    robust = None
    if args.perturbations:
        robust = plan_robustness(
            design,
            anatomy,
            plan,
            uncertainty=uncertainty,
            count=args.perturbations,
            rng=args.seed,
            tables=tables,
        )
    schedule = operating_schedule(
        design, anatomy, plan, robustness=robust, perturbations=0, tables=tables
    )
    advice = None
    if args.advice and args.perturbations:
        from fluidrod.planning.sensitivity import tolerance_advice

        advice = tolerance_advice(
            design,
            anatomy,
            plan,
            target=target,
            uncertainty=uncertainty,
            count=args.perturbations,
            seed=args.seed,
            tables=tables,
        )
    three_d = None
    if anatomy.lumen is not None:  # in the design's plane, else the best one
        from fluidrod.anatomy.lumen import InsertionPlane
        from fluidrod.planning.clearance3d import best_insertion_plane, plan_clearance_3d

        if design.insertion_plane is not None and in_its_own_anatomy(design, args.anatomy):
            plane = InsertionPlane(*design.insertion_plane)
            three_d = plan_clearance_3d(design, anatomy, plan, plane)
        else:
            three_d = best_insertion_plane(design, anatomy, plan)
    folder = ensure_folder(args.out)
    files = write_patient_files(folder, design, anatomy, schedule, advice=advice, three_d=three_d)
    inputs = [p for p in (args.design, anatomy_ref) if Path(p).is_file()]
    write_manifest(folder, files, inputs=inputs, extra={"what": "fluidrod report"})
    summary = {
        **schedule.to_dict(),
        "tolerance_advice": None if advice is None else advice.to_dict(),
        "files": files,
    }
    if args.json:
        print_json(summary)
    else:
        from fluidrod.apps.cli.schedule import schedule_text

        print(schedule_text(schedule))
        if advice is not None:
            for sentence in advice.sentences():
                print("  " + sentence)
        print(f"wrote {args.out}/ ({', '.join(files)})")
    return 0
