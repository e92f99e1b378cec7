"""``fluidrod scale``: scaling a design."""

from __future__ import annotations

import argparse
import sys

from fluidrod.apps.cli._common import load_design_argument, parse_factor


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``scale`` and its options."""
    p = sub.add_parser("scale", help="scale a design by a factor")
    p.add_argument("design")
    p.add_argument("--factor", required=True, help="e.g. 1/9.5, 3/9.5 or 2")
    p.add_argument("--out", required=True, metavar="FILE", help="design file to write (.toml)")
    p.add_argument("--name", help="name of the scaled design")
    p.set_defaults(func=run, out_is=(".toml",))


def run(args: argparse.Namespace) -> int:
    from fluidrod.io.designfile import save_design

    design = load_design_argument(args.design)
    factor = parse_factor(args.factor)
    scaled = design.scaled(factor, name=args.name or f"{design.name}-x{factor:.6g}")
    save_design(scaled, args.out)
    print(
        f"wrote {args.out}: {scaled.name}, scale {scaled.scale:.6g}:1, length {scaled.length:.6g} mm",
        file=sys.stderr,
    )
    return 0
