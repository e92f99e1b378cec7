"""``fluidrod reproduce``: the paper's method end to end."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fluidrod.apps.cli._common import count_in, print_json


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``reproduce`` and its options."""
    p = sub.add_parser("reproduce", help="the paper's method end to end; writes a report")
    p.add_argument("--out", default="fluidrod-report", help="report folder")
    p.add_argument("--steps", type=count_in(1, 1000), default=10)
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.report import reproduce

    out = Path(args.out)
    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    summary = reproduce(out, steps=args.steps, progress=say)
    stats = summary["insertion_stats"]
    if args.json:
        print_json(stats)
    else:
        print(f"report written to {out / 'report.md'}")
        for name, st in stats.items():
            top = "—" if st["max_pressure_bar"] is None else f"{st['max_pressure_bar']:.2f} bar"
            end = "—" if st["final_pressure_bar"] is None else f"{st['final_pressure_bar']:.2f} bar"
            print(
                f"  {name:<15} feasible steps {st['steps_with_admissible_pressure']}/"
                f"{st['steps']}, highest pressure {top}, at full insertion {end}"
            )
    return 0
