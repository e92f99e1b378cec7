"""``fluidrod schedule``: the insertion schedule for the operating room."""

from __future__ import annotations

import argparse
from pathlib import Path

from fluidrod.apps.cli._common import count_in, load_design_argument, print_json
from fluidrod.errors import InputError
from fluidrod.units import parse_fraction_or_length

#: What ``--out`` can write, by suffix.
FORMATS = (".csv", ".json", ".pdf")


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``schedule`` and its options."""
    p = sub.add_parser(
        "schedule",
        help="the insertion schedule for the operating room (free length, depth, pressure)",
        description="Per step: the free length (mm at 1:1), the angular depth of the tip "
        "(degrees from the round window), the pressure to set, its admissible window, the "
        "clearance to expect (or the contact force where the step touches) and the "
        "probability that the step keeps the required clearance under the lab's "
        "tolerances. The plan follows the rule fluidrod design used (centred) unless "
        "--rule says otherwise; fluidrod template --insertion draws the same pressures.",
    )
    p.add_argument("design")
    p.add_argument("--anatomy", help="default: the design's, else paper-basal-turn")
    p.add_argument("--steps", type=count_in(1, 1000), default=10)
    p.add_argument("--clearance", default="1%", help="'1%%' of L or a length ('1.2mm')")
    p.add_argument("--rule", choices=["centred", "paper"], default="centred")
    p.add_argument(
        "--perturbations",
        type=count_in(0, 100_000),
        default=1000,
        help="perturbed insertions for each step's P(clear) (0: none)",
    )
    p.add_argument("--seed", type=count_in(0, 2**32 - 1), default=0, help="of the perturbations")
    p.add_argument(
        "--out",
        action="append",
        metavar="FILE",
        help="write the schedule: .csv (a table), .json or .pdf (a one-page sheet); repeat "
        "for several",
    )
    p.add_argument("--json", action="store_true", help="print the schedule as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.cli._common import load_anatomy_argument
    from fluidrod.io.outputs import check_output
    from fluidrod.io.tables import write_csv, write_json
    from fluidrod.planning.schedule import operating_schedule

    outs = [Path(o) for o in args.out or []]
    for out in outs:
        if out.suffix.lower() not in FORMATS:
            raise InputError(f"--out {out}: expected a file ending in {', '.join(FORMATS)}")
        check_output(str(out), FORMATS)
    design = load_design_argument(args.design)
    anatomy = load_anatomy_argument(args.anatomy or design.anatomy or "paper-basal-turn")
    clearance = parse_fraction_or_length(args.clearance, "--clearance", design.length)
    schedule = operating_schedule(
        design,
        anatomy,
        steps=args.steps,
        clearance=clearance,
        rule=args.rule,
        perturbations=args.perturbations,
        seed=args.seed,
    )
    for out in outs:
        suffix = out.suffix.lower()
        if suffix == ".csv":
            write_csv(out, schedule.header(), schedule.rows())
        elif suffix == ".json":
            write_json(out, schedule.to_dict())
        else:
            from fluidrod.apps.plots import plot_schedule

            plot_schedule(schedule, anatomy, out)
    if args.json:
        print_json(schedule.to_dict())
        return 0
    print(schedule_text(schedule))
    for out in outs:
        print(f"wrote {out}")
    return 0


def schedule_text(schedule) -> str:
    """The schedule as a fixed-width table with a heading (what ``fluidrod schedule``
    prints)."""
    d = schedule.to_dict()
    lines = [
        f"{d['design']} in {d['anatomy']}: insertion schedule (lengths at 1:1; model at "
        f"{d['model_scale']:g}:1), pressures by the {d['rule']} rule ({d['rule_means']})",
    ]
    if d["duct_length_mm"] is not None:
        lines.append(
            f"cochlear duct length {d['duct_length_mm']:.1f} mm ({d['duct_length_source']}); "
            f"full insertion reaches {d['depth_deg']:.0f}°"
        )
    lines.append(
        f"{'step':>4} {'free (mm)':>9} {'depth (°)':>9} {'set (bar)':>9} "
        f"{'window (bar)':>13} {'clear (mm)':>10} {'wall':>5} {'force (mN)':>10} {'P(clear)':>8}"
    )
    widths = (4, 9, 9, 9, 13, 10, 5, 10, 8)
    for s in schedule.steps:
        lines.append(" ".join(c.rjust(w) for c, w in zip(s.cells(), widths, strict=True)))
    if schedule.robustness is not None and schedule.robustness.count:
        lo, hi = d["p_clear_ci"]
        lines.append(
            f"every step keeps the required clearance ({d['required_clearance_mm']:.3g} mm) in "
            f"{100 * d['p_clear']:.1f} % of {d['perturbations']} perturbed insertions "
            f"(95 % interval {100 * lo:.1f}-{100 * hi:.1f} %)"
        )
    if not d["feasible"]:
        lines.append("not every step has an admissible pressure: see the window column")
    return "\n".join(lines)
