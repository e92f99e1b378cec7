"""``fluidrod shape``: a carrier's shape at given pressures."""

from __future__ import annotations

import argparse
import math

from fluidrod.apps.cli._common import load_design_argument, print_json
from fluidrod.units import BAR, parse_fraction_or_length, parse_pressure_list


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``shape`` and its options."""
    p = sub.add_parser("shape", help="shape of a carrier at one or more pressures")
    p.add_argument("design")
    p.add_argument("--pressure", required=True, help="e.g. '6bar', '0,3,6bar' or '0:6:1bar'")
    p.add_argument("--free-length", help="fraction of L (0.5, 50%%) or a length (63mm)")
    p.add_argument(
        "--tolerance",
        type=float,
        default=1e-6,
        help="position accuracy relative to the free length (default 1e-6)",
    )
    out = p.add_mutually_exclusive_group()
    out.add_argument("--json", action="store_true", help="print the shape as JSON")
    out.add_argument("--csv", metavar="FILE", help="write the shape as CSV")
    p.add_argument("--plot", metavar="FILE", help="figure (.png, .svg, .pdf)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fluidrod.io.tables import write_csv
    from fluidrod.model.rod import shape

    design = load_design_argument(args.design)
    pressures = parse_pressure_list(args.pressure, "--pressure")
    lf = None
    if args.free_length is not None:
        lf = parse_fraction_or_length(
            args.free_length, "--free-length", design.length, bare_fraction=True
        )
    sh = shape(design.geometry, design.material, pressures, lf, tolerance=args.tolerance)
    if args.csv:
        header = [
            "pressure_bar",
            "s_mm",
            "x_mm",
            "y_mm",
            "theta_rad",
            "curvature_per_mm",
            "radius_mm",
        ]
        rows = [
            [p / BAR, s, x, y, t, k, r]
            for i, p in enumerate(sh.pressures)
            for s, x, y, t, k, r in zip(
                sh.s, sh.x[i], sh.y[i], sh.theta[i], sh.curvature[i], sh.radius, strict=False
            )
        ]
        write_csv(args.csv, header, rows)
    if args.plot:
        from fluidrod.apps.plots import plot_shape

        plot_shape(sh, args.plot, title=f"{design.name}: free length {sh.free_length:.4g} mm")
    if args.json:
        data = (
            sh.to_dict(0)
            if len(pressures) == 1
            else {"design": design.name, "shapes": [sh.to_dict(i) for i in range(len(pressures))]}
        )
        if len(pressures) == 1:
            data["design"] = design.name
        print_json(data)
    elif not args.csv:
        for i, p in enumerate(sh.pressures):
            tip = sh.tip[i]
            print(
                f"{design.name}: {p / BAR:g} bar, free length {sh.free_length:.4g} mm: tip at "
                f"({tip[0]:.4f}, {tip[1]:.4f}) mm, tip angle "
                f"{math.degrees(sh.tip_angle[i]):.3f} deg ({len(sh.s)} points)"
            )
    return 0
