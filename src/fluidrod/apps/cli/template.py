"""``fluidrod template``: true-scale templates."""

from __future__ import annotations

import argparse

from fluidrod.apps.cli._common import count_in, load_design_argument, print_json
from fluidrod.errors import InputError
from fluidrod.units import BAR, parse_fraction_or_length, parse_pressure_list


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``template`` and its options."""
    p = sub.add_parser("template", help="true-scale template of the fibre lines (PDF/SVG/DXF)")
    p.add_argument("design")
    p.add_argument("--pressures", help="e.g. '0,3,4,4.6,5.1,5.6,6bar'")
    p.add_argument(
        "--count", type=count_in(2, 100), help="choose this many evenly spaced pressures"
    )
    p.add_argument(
        "--range", help="with --count: 'LOW,HIGH' with a unit (default 0 to the design pressure)"
    )
    p.add_argument("--free-length", help="fraction of L or a length")
    p.add_argument(
        "--insertion",
        action="store_true",
        help="draw an insertion sequence (each step at its exact pressure)",
    )
    p.add_argument("--anatomy", help="with --insertion (default: the design's)")
    p.add_argument("--steps", type=count_in(1, 1000), default=10, help="with --insertion")
    p.add_argument(
        "--rule",
        choices=["centred", "paper"],
        default="centred",
        help="with --insertion: each step's pressure, by the rule of fluidrod design and "
        "fluidrod schedule (centred, the default) or the window's edge (paper)",
    )
    p.add_argument(
        "--clearance", default="1%", help="with --insertion: '1%%' of L or a length ('1.2mm')"
    )
    p.add_argument("--page", default="a4", help="a4, a3, a2, letter or WxHmm")
    p.add_argument("--out", required=True, metavar="FILE", help=".pdf, .svg or .dxf")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=run, out_is=(".pdf", ".svg", ".dxf"))


def _template_insertion(args: argparse.Namespace, design) -> int:
    """A template of an insertion sequence: each step's fibre at its exact pressure, with
    the walls, in the stylet's frame (clamp at the origin along +x)."""
    import datetime

    from fluidrod.apps.cli._common import load_anatomy_argument
    from fluidrod.apps.experiment import make_template
    from fluidrod.planning.schedule import RULES, schedule_plan

    anatomy = load_anatomy_argument(args.anatomy or design.anatomy or "paper-basal-turn")
    clearance = parse_fraction_or_length(args.clearance, "--clearance", design.length)
    plan = schedule_plan(design, anatomy, steps=args.steps, clearance=clearance, rule=args.rule)
    shift = plan.steps[0].fibre[0]
    lines = []
    for s in plan.steps:
        label = f"{s.free_length:.0f} mm: " + (
            "—" if s.pressure_exact is None else f"{s.pressure_exact / BAR:.2f} bar"
        )
        lines.append((label, s.pressure_exact, s.fibre - shift))
    walls = anatomy.at_scale(design.scale)
    lines.append(("inner wall", None, walls.inner.points - shift))
    if walls.outer is not None:
        lines.append(("outer wall", None, walls.outer.points - shift))
    title = (
        f"{design.name} ({design.kind}), scale {design.scale:g}:1, insertion in {plan.anatomy}; "
        f"pressures by the {args.rule} rule ({RULES[args.rule]}), as fluidrod schedule; "
        f"{datetime.date.today().isoformat()}"
    )
    template = make_template(design, lines=lines, page=args.page, title=title)
    files = template.write(args.out)
    info = {
        "files": [str(f) for f in files],
        "page_mm": list(template.page),
        "pages": len(template.tiles),
        "steps": len(plan.steps),
        "rule": args.rule,
        "pressures_bar": [
            None if s.pressure_exact is None else s.pressure_exact / BAR for s in plan.steps
        ],
    }
    if args.json:
        print_json(info)
    else:
        print(
            f"wrote {', '.join(str(f) for f in files)} ({len(template.tiles)} page(s)): "
            f"{len(plan.steps)} insertion steps and the walls; pressures by the {args.rule} rule"
        )
    return 0


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.experiment import evenly_spaced_pressures, make_template

    design = load_design_argument(args.design)
    if args.insertion:
        return _template_insertion(args, design)
    lf = None
    if args.free_length is not None:
        lf = parse_fraction_or_length(
            args.free_length, "--free-length", design.length, bare_fraction=True
        )
    if (args.pressures is None) == (args.count is None):
        raise InputError("template: give either --pressures, --count or --insertion")
    if args.pressures is not None:
        pressures = parse_pressure_list(args.pressures, "--pressures")
    else:
        if args.range:
            bounds = parse_pressure_list(args.range, "--range")
            if len(bounds) != 2:
                raise InputError("--range: expected LOW,HIGH with a unit, e.g. '0,6bar'")
            low, high = bounds
        else:
            low, high = 0.0, design.design_pressure or 6 * BAR
        pressures = list(evenly_spaced_pressures(design, args.count, low, high, lf))
    template = make_template(design, pressures, free_length=lf, page=args.page)
    files = template.write(args.out)
    info = {
        "files": [str(f) for f in files],
        "page_mm": list(template.page),
        "pages": len(template.tiles),
        "pressures_bar": [p / BAR for p in pressures],
    }
    if args.json:
        print_json(info)
    else:
        print(
            f"wrote {', '.join(str(f) for f in files)} ({len(template.tiles)} page(s) of "
            f"{template.page[0]:g} x {template.page[1]:g} mm); pressures "
            + ", ".join(f"{p / BAR:.3g}" for p in pressures)
            + " bar"
        )
    return 0
