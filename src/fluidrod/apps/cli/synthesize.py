"""``fluidrod synthesize``: the outer radius for a target (synthesis)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fluidrod.apps.cli._common import count_in, length_range, parse_factor, print_json
from fluidrod.errors import InputError
from fluidrod.units import BAR, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``synthesize`` and its options."""
    p = sub.add_parser(
        "synthesize",
        aliases=["synthesise"],
        help="outer-radius profile for a target shape (paper Eq. 6)",
    )
    p.add_argument("anatomy")
    p.add_argument("--kind", choices=["curved", "straight"], required=True)
    p.add_argument("--pressure", required=True, help="design pressure, e.g. 6bar")
    p.add_argument("--cavity-radius", required=True)
    p.add_argument("--fibre-offset", required=True)
    p.add_argument("--offset", required=True, help="fibre to inner wall, a")
    p.add_argument("--modulus", required=True, help="e.g. '0.826 MPa'")
    p.add_argument("--length", required=True, help="carrier length, e.g. '126 mm'")
    p.add_argument("--scale", help="model scale of the carrier (the anatomy is brought to it)")
    p.add_argument("--min-wall", default="0mm", help="smallest wall thickness r - ri")
    p.add_argument("--radius-range", help="manufacturable MIN,MAX outer radius")
    p.add_argument(
        "--segments", type=count_in(0, 200), default=0, help="also a piecewise cone (2-200)"
    )
    p.add_argument(
        "--approximation",
        default="cone-least-squares",
        help="which design --out writes (exact, cone-least-squares, "
        "cone-shape-optimal, piecewise-N)",
    )
    p.add_argument("--name", default="synthesized")
    p.add_argument("--out", metavar="FILE", help="design file to write (.toml)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--plot", metavar="FILE")
    p.set_defaults(func=run, out_is=(".toml",))


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.cli._common import load_anatomy_argument
    from fluidrod.design.synthesis import synthesize
    from fluidrod.io.designfile import save_design
    from fluidrod.model.material import ConstantModulus

    anatomy = load_anatomy_argument(args.anatomy)
    radius_range = length_range(args.radius_range, "--radius-range")
    result = synthesize(
        anatomy,
        kind=args.kind,
        pressure=parse_quantity(args.pressure, "pressure", "--pressure"),
        cavity_radius=parse_quantity(args.cavity_radius, "length", "--cavity-radius"),
        fibre_offset=parse_quantity(args.fibre_offset, "length", "--fibre-offset"),
        offset=parse_quantity(args.offset, "length", "--offset"),
        material=ConstantModulus(parse_quantity(args.modulus, "modulus", "--modulus")),
        length=parse_quantity(args.length, "length", "--length"),
        scale=None if args.scale is None else parse_factor(args.scale),
        min_wall_thickness=parse_quantity(args.min_wall, "length", "--min-wall"),
        radius_range=radius_range,
        segments=args.segments,
        name=args.name,
    )
    for w in result.warnings:
        print(f"warning: {w}", file=sys.stderr)
    labels = [a.label for a in result.approximations]
    if args.approximation not in labels:
        raise InputError(
            f"--approximation: {args.approximation!r}; expected one of {', '.join(labels)}"
        )
    chosen = result.get(args.approximation).design
    if args.out:
        save_design(chosen, args.out)
    if args.plot:
        from fluidrod.apps.plots import plot_synthesis_profile, plot_synthesis_shapes

        plot_synthesis_profile(result, args.plot)
        p = Path(args.plot)
        plot_synthesis_shapes(result, p.with_name(p.stem + "-shapes" + p.suffix))
    if args.json:
        print_json(result.to_dict())
    else:
        print(
            f"{args.kind} carrier at {result.pressure / BAR:g} bar: exact r from "
            f"{result.exact_radius[0]:.4g} mm (base) to {result.exact_radius[-1]:.4g} mm (tip)"
        )
        for a in result.approximations:
            d = a.to_dict()
            print(
                f"  {a.label:<20} deviation at design pressure "
                f"{d['deviation_at_design_pressure_percent_of_L']:.3f} % of L "
                f"({a.deviation_design_mm:.4g} mm); unpressurised "
                f"{d['deviation_unpressurised_percent_of_L']:.3f} % of L"
            )
        if args.out:
            print(f"wrote {args.out} ({args.approximation})")
    return 0
