"""``fluidrod export``: moulding geometry."""

from __future__ import annotations

import argparse
import sys

from fluidrod.apps.cli._common import load_design_argument, print_json
from fluidrod.errors import InputError
from fluidrod.units import parse_fraction_or_length, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``export`` and its options."""
    p = sub.add_parser("export", help="manufacturing geometry: carrier, mould, core form, film")
    p.add_argument("design")
    p.add_argument("--what", choices=["carrier", "mould", "core", "film", "all"], default="all")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument(
        "--tolerance",
        default="1%",
        help="chordal tolerance of the meshes: a length, or a percentage of the carrier's "
        "smallest radius (cavity or outer tip)",
    )
    p.add_argument(
        "--film-thickness",
        help="slot film (= slot width); default 7.6 %% of the fibre offset h (the paper's "
        "0.125 mm at h = 1.65 mm)",
    )
    p.add_argument("--mould-wall", default="8mm", help="mould wall around the carrier")
    p.add_argument(
        "--sprue-diameter", help="default 56 %% of the carrier's base diameter, at most all of it"
    )
    p.add_argument(
        "--vent-diameter", help="default 20 %% of the carrier's tip diameter, at most all of it"
    )
    p.add_argument(
        "--dowel-diameter", help="dowel pins; default half the mould wall (holes 0.2 mm wider)"
    )
    p.add_argument("--shrinkage", type=float, default=0.0, help="allowance, e.g. 0.01 for 1 %%")
    p.add_argument(
        "--process",
        choices=["printed", "milled", "micro"],
        help="how the moulds are made, for the features they can make: printed (resin, "
        "smallest feature 0.1 mm; the default at 2:1 and above), milled (0.2 mm) or micro "
        "(micro-moulding, 0.01 mm; the default below 2:1)",
    )
    p.add_argument("--smallest-feature", help="the mould shop's own smallest feature (a length)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
    from fluidrod.io.export import MouldOptions, export, smallest_radius

    design = load_design_argument(args.design)

    def diameter(text: str | None, option: str) -> float | None:
        return None if text is None else parse_quantity(text, "length", option) / 2

    options = MouldOptions(
        wall=parse_quantity(args.mould_wall, "length", "--mould-wall"),
        shrinkage=args.shrinkage,
        sprue_radius=diameter(args.sprue_diameter, "--sprue-diameter"),
        vent_radius=diameter(args.vent_diameter, "--vent-diameter"),
        dowel_radius=diameter(args.dowel_diameter, "--dowel-diameter"),
    )
    film = args.film_thickness
    from fluidrod.io.export import PROCESSES, MouldingProcess, default_process

    process = PROCESSES[args.process or default_process(design)]
    if args.smallest_feature is not None:
        smallest = parse_quantity(args.smallest_feature, "length", "--smallest-feature")
        if not 0 < smallest <= 10.0:
            raise InputError(
                f"--smallest-feature: {args.smallest_feature!r}; expected > 0 and at most 10 mm"
            )
        process = MouldingProcess(process.name, smallest, process.description + " (given limit)")
    manifest = export(
        design,
        args.what,
        args.out,
        tolerance=parse_fraction_or_length(args.tolerance, "--tolerance", smallest_radius(design)),
        slot_width=None if film is None else parse_quantity(film, "length", "--film-thickness"),
        options=options,
        process=process,
    )
    for warning in manifest["process"]["warnings"]:
        print(f"warning: {warning}", file=sys.stderr)
    if args.json:
        print_json(manifest)
    else:
        proc = manifest["process"]
        print(
            f"wrote {len(manifest['files'])} files and manifest.json to {args.out} (moulds: "
            f"{proc['description']}; smallest feature {proc['smallest_feature_mm']:g} mm, "
            f"{len(proc['warnings'])} feature(s) below it)"
        )
        for name, what in manifest["files"].items():
            print(f"  {name:<18} {what}")
    return 0
