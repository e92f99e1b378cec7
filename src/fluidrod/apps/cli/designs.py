"""``fluidrod designs``: the built-in designs."""

from __future__ import annotations

import argparse

from fluidrod.apps.cli._common import print_json


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``designs`` and its options."""
    p = sub.add_parser("designs", help="list the built-in designs")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run)


# --------------------------------------------------------------------------- commands
def run(args: argparse.Namespace) -> int:
    from fluidrod.io.designfile import builtin_designs

    designs = builtin_designs()
    if args.json:
        print_json(designs)
    else:
        width = max(map(len, designs))
        for name, text in designs.items():
            print(f"{name:<{width}}  {text}")
    return 0
