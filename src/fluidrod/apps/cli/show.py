"""``fluidrod show``: a design's key numbers."""

from __future__ import annotations

import argparse

from fluidrod.apps.cli._common import load_design_argument, print_json
from fluidrod.io.tables import meaningful


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``show`` and its options."""
    p = sub.add_parser("show", help="key numbers of a design")
    p.add_argument("design")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Print the design's summary: ``key: value`` lines, or JSON."""
    design = load_design_argument(args.design)
    summary = design.summary()
    if args.json:
        print_json(summary)
    else:  # (the numbers as in the JSON: 12 significant digits, no float noise)
        for key, value in summary.items():
            print(f"{key}: {meaningful(value)}")
    return 0
