"""``fluidrod compare``: measured against model."""

from __future__ import annotations

import argparse

from fluidrod.apps.cli._common import load_design_argument, print_json
from fluidrod.errors import InputError
from fluidrod.units import BAR, parse_pressure_list, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``compare`` and its options."""
    p = sub.add_parser("compare", help="measured against model pressures")
    p.add_argument("design")
    p.add_argument(
        "measurements", help="CSV: demonstrator, line or model_pressure [unit], measured [unit]"
    )
    p.add_argument("--pressures", help="the template's pressures, for a 'line' column")
    p.add_argument(
        "--points",
        action="append",
        metavar="PRESSURE=FILE",
        help="digitised fibre points (x, y in template mm) at a pressure",
    )
    p.add_argument("--out", metavar="DIR", help="write comparison.csv, .json and .png")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.experiment import (
        compare_measurements,
        read_measurements,
        read_points,
        shape_deviation,
    )
    from fluidrod.io.tables import write_csv, write_json

    design = load_design_argument(args.design)
    template = (
        None if args.pressures is None else parse_pressure_list(args.pressures, "--pressures")
    )
    _, model, measured = read_measurements(args.measurements, template)
    result = compare_measurements(design, model, measured)
    deviations = {}
    for item in args.points or []:
        if "=" not in item:
            raise InputError(f"--points: {item!r}; expected PRESSURE=FILE, e.g. 4.6bar=line3.csv")
        p_text, file = item.split("=", 1)
        p = parse_quantity(p_text, "pressure", "--points")
        deviations[f"{p / BAR:g} bar"] = shape_deviation(design, p, read_points(file))
    if deviations:
        from dataclasses import replace

        result = replace(result, shape_deviations=deviations)
    if args.out:
        from fluidrod.io.outputs import ensure_folder, write_manifest

        out = ensure_folder(args.out)
        header, rows = result.csv_rows()
        write_csv(out / "comparison.csv", header, rows)
        write_json(out / "comparison.json", result.to_dict())
        result.plot(out / "comparison.png")
        write_manifest(
            out,
            {
                "comparison.csv": "model and measured pressures per line",
                "comparison.json": "the comparison with its statistics",
                "comparison.png": "measured against model pressures",
            },
            inputs=[args.measurements],
        )
    if args.json:
        print_json(result.to_dict())
    else:
        print(" model (bar)  mean (bar)  SD (bar)   n  diff (bar)  rel. diff")
        for ln in result.lines:
            rel = (
                "—" if ln.relative_difference is None else f"{100 * ln.relative_difference:+.1f} %"
            )
            print(
                f" {ln.model_pressure / BAR:11.3f} {ln.mean / BAR:11.3f} {ln.std / BAR:9.3f} "
                f"{ln.count:3d} {ln.difference / BAR:+11.3f}  {rel}"
            )
        print(f"largest difference: {result.largest_difference / BAR:.3f} bar")
        for k, v in deviations.items():
            print(f"shape deviation at {k}: {v:.2f} % of L")
    return 0
