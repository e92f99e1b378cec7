"""``fluidrod insert``: the insertion plan."""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from typing import TYPE_CHECKING

from fluidrod.apps.cli._common import (
    count_in,
    in_its_own_anatomy,
    is_terminal,
    load_design_argument,
    print_json,
)
from fluidrod.errors import InputError

if TYPE_CHECKING:
    from fluidrod.anatomy.cochlea import Anatomy
    from fluidrod.model.design import Design
    from fluidrod.planning.clearance3d import PlanClearance3D
    from fluidrod.planning.insertion import InsertionPlan
from fluidrod.units import BAR, parse_angle, parse_fraction_or_length, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``insert`` and its options."""
    p = sub.add_parser("insert", help="plan a stylet-assisted insertion")
    p.add_argument("design")
    p.add_argument("--anatomy", help="default: the design's, else paper-basal-turn")
    p.add_argument("--steps", type=count_in(1, 1000), default=10)
    p.add_argument("--pressure-step", default="0.05bar")
    p.add_argument("--clearance", default="1%", help="'1%%' of L or a length ('1.2mm')")
    p.add_argument("--max-pressure", help="pressure limit (default: design pressure)")
    p.add_argument("--stylet", choices=["inner", "outer"], default="inner")
    p.add_argument("--stylet-position", default="0mm", help="along the inner wall")
    p.add_argument("--offset", help="fibre to inner wall at the stylet tip (default: design's)")
    p.add_argument(
        "--rule",
        choices=["paper", "centred"],
        default="paper",
        help="a step's pressure: the window's edge (paper) or the largest smallest margin "
        "to both walls (centred)",
    )
    p.add_argument(
        "--contact",
        action="store_true",
        help="also the contact forces: a step without an admissible window gets the "
        "pressure with the smallest largest contact force",
    )
    p.add_argument(
        "--friction",
        type=float,
        default=0.3,  # contact.DEFAULT_FRICTION (not imported here: startup; tested equal)
        help="with --contact: Coulomb's coefficient for the insertion force (default 0.3, "
        "Dohr et al. 2021)",
    )
    add_plane_args(p)
    p.add_argument(
        "--export-3d",
        metavar="DIR",
        help="with a 3D anatomy: each step's carrier as an STL in the source file's frame",
    )
    p.add_argument("--json", action="store_true")
    p.add_argument("--contours", action="store_true", help="with --json: include outlines")
    p.add_argument("--csv", metavar="FILE")
    p.add_argument("--plot", metavar="FILE")
    p.add_argument("--animate", metavar="FILE.gif")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=run)


def add_plane_args(p: argparse.ArgumentParser) -> None:
    """The insertion plane's options (a 3D anatomy), for ``insert`` and ``contact``."""
    p.add_argument(
        "--plane-height",
        help="with a 3D anatomy: the insertion plane's height z at the stylet tip (mm at 1:1 "
        "in the CCS; default: the lumen's centre line there)",
    )
    p.add_argument(
        "--plane-roll",
        default="0deg",
        help="with a 3D anatomy: the plane's roll about the trajectory (default 0deg; "
        "positive lifts the modiolar side)",
    )
    p.add_argument(
        "--best-plane",
        action="store_true",
        help="with a 3D anatomy: choose the plane's height and roll for the largest 3D clearance",
    )


def _progress(args: argparse.Namespace):
    """Progress on a terminal (none in a log or a pipe, none with -q)."""
    if getattr(args, "quiet", False) or not is_terminal(sys.stderr):
        return None

    def report(done: int, total: int) -> None:
        sys.stderr.write(f"\r  step {done}/{total}")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return report


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.cli._common import load_anatomy_argument
    from fluidrod.io.tables import write_csv
    from fluidrod.planning.insertion import plan_insertion

    design = load_design_argument(args.design)
    anatomy_name = args.anatomy or design.anatomy or "paper-basal-turn"
    anatomy = load_anatomy_argument(anatomy_name)
    clearance = parse_fraction_or_length(args.clearance, "--clearance", design.length)
    plan = plan_insertion(
        design,
        anatomy,
        steps=args.steps,
        pressure_step=parse_quantity(args.pressure_step, "pressure", "--pressure-step"),
        clearance=clearance,
        max_pressure=None
        if args.max_pressure is None
        else parse_quantity(args.max_pressure, "pressure", "--max-pressure"),
        stylet=args.stylet,
        stylet_position=parse_quantity(args.stylet_position, "length", "--stylet-position"),
        offset=None if args.offset is None else parse_quantity(args.offset, "length", "--offset"),
        progress=_progress(args),
        rule=args.rule,
        contact=args.contact,
        friction=args.friction,
    )
    if args.csv:
        header, rows = plan.csv_rows()
        write_csv(args.csv, header, rows)
    if args.plot:
        from fluidrod.apps.plots import plot_insertion

        plot_insertion(plan, anatomy, args.plot)
    if args.animate:
        from fluidrod.apps.plots import animate_insertion

        animate_insertion(plan, anatomy, args.animate)
    for w in plan.warnings:
        print(f"warning: {w}", file=sys.stderr)
    check = three_d(args, design, anatomy, plan)
    if check is not None and design.insertion_plane is not None and args.rule != "centred":
        # (a design's own plan and its 3D check are centred: fluidrod design)
        print(
            "note: the design's plan and its 3D clearance are with --rule centred; this "
            f"plan's pressures follow --rule {args.rule} (the window's edge)",
            file=sys.stderr,
        )
    if args.json:
        from fluidrod.planning.clearance3d import add_3d_keys

        print_json(add_3d_keys(plan.to_dict(with_contour=args.contours), check))
    else:
        print(
            f"{design.name} ({design.kind}) in {plan.anatomy}: clearance "
            f"{plan.required_clearance:.4g} mm, step {plan.pressure_step / BAR:g} bar, "
            f"limit {plan.max_pressure / BAR:g} bar"
        )
        print(
            " step  Lf (mm)  Lf/L   p paper  p exact  window (bar)      c_in (mm)  c_out (mm)"
            "  at (bar)  margin (mm)"
        )
        if plan.rule == "paper":
            print("  (paper rule: a step's pressure is its window's edge, margin 0 there)")
        for s in plan.steps:
            d = s.to_dict()
            w = "—" if s.window is None else f"[{s.window[0] / BAR:.3f}, {s.window[1] / BAR:.3f}]"
            pg = "—" if d["pressure_bar"] is None else f"{d['pressure_bar']:.2f}"
            pe = "—" if d["pressure_exact_bar"] is None else f"{d['pressure_exact_bar']:.3f}"
            co = "—" if s.outer is None else f"{s.outer.clearance:.3f}"
            margin = "—" if s.margin is None else f"{s.margin:.3f}"
            if at_edge(s, plan):
                margin = "0 (edge)"
            print(
                f" {s.index:4d} {s.free_length:8.3f} {s.free_length_fraction:5.2f} {pg:>8} "
                f"{pe:>8}  {w:<17} {s.inner.clearance:9.3f} {co:>10} "
                f"{s.clearance_pressure / BAR:9.3f} {margin:>12}"
            )
            if s.window is None:
                print(f"       {s.window_reason}")
            if s.contact_checked and s.window is None:
                cp = "—" if s.contact_pressure is None else f"{s.contact_pressure / BAR:.3f} bar"
                print(
                    f"       least contact force at {cp}: total {s.contact_force:.4g} N, "
                    f"largest {s.max_contact_force:.4g} N "
                    f"({1e3 * s.max_contact_force / plan.scale**2:.4g} mN at 1:1)"
                )
        print_3d(check)
    return 0


def at_edge(step: object, plan: InsertionPlan) -> bool:
    """Whether a paper-rule step's pressure is its window's edge, where the margin is 0
    to the edge's root tolerance (printed as such, not as -0.000)."""
    margin = getattr(step, "margin", None)
    return (
        plan.rule == "paper"
        and getattr(step, "window", None) is not None
        and margin is not None
        and abs(margin) < 5e-3 * max(plan.required_clearance, 1e-9)
    )


def three_d(
    args: argparse.Namespace, design: Design, anatomy: Anatomy, plan: InsertionPlan
) -> PlanClearance3D | None:
    """The plan's 3D clearance where the anatomy has a lumen (None otherwise; the 3D
    options are refused without one), and its STL files with ``--export-3d``: in the
    plane given, or searched (``--best-plane``), or else the plane the design's 3D search
    chose where the plan is in the design's own anatomy, or else the default one."""
    roll = parse_angle(args.plane_roll, "--plane-roll")
    export = getattr(args, "export_3d", None)
    asked = args.plane_height is not None or args.best_plane or export or roll != 0.0
    if anatomy.lumen is None:
        if asked:
            raise InputError(
                f"--plane-height/--plane-roll/--best-plane/--export-3d: anatomy "
                f"{anatomy.name!r} has no 3D lumen (import one: fluidrod cochlea import)"
            )
        return None
    from fluidrod.anatomy.lumen import InsertionPlane
    from fluidrod.planning.clearance3d import best_insertion_plane, plan_clearance_3d

    if args.best_plane:
        if args.plane_height is not None or roll != 0.0:
            raise InputError("--best-plane: chooses the height and roll; give neither")
        check = best_insertion_plane(design, anatomy, plan)
    else:
        plane = None
        if args.plane_height is not None:
            height = parse_quantity(args.plane_height, "length", "--plane-height")
            plane = InsertionPlane(height, roll)
        elif roll == 0.0 and design.insertion_plane is not None:
            if in_its_own_anatomy(design, args.anatomy):
                plane = InsertionPlane(*design.insertion_plane)
                print(
                    f"note: in the design's insertion plane (z = {plane.height:.3f} mm at 1:1, "
                    f"roll {math.degrees(plane.roll):.2f}°; --plane-height or --best-plane "
                    "for another)",
                    file=sys.stderr,
                )
            else:
                print(
                    f"note: the design's insertion plane is that of its anatomy "
                    f"({design.anatomy}); this plan is in the default plane",
                    file=sys.stderr,
                )
        check = plan_clearance_3d(design, anatomy, plan, plane, roll=roll)
    if export:
        from fluidrod.io.export import export_plan_3d

        export_plan_3d(check, anatomy, export)
    if args.contact:
        from fluidrod.planning.out_of_plane import plan_out_of_plane_contact

        contacts = plan_out_of_plane_contact(design, anatomy, plan, check)
        check = replace(check, out_of_plane=tuple(contacts))
    return check


def print_3d(check: PlanClearance3D | None) -> None:
    if check is None:
        return
    p = check.plane
    print(
        f"3D (the lumen): plane through the stylet tip at z = {p.height:.3f} mm (1:1), roll "
        f"{math.degrees(p.roll):.1f}°; required {check.required_clearance:.3f} mm"
    )
    print(" step  c_3D (mm)  binding    s (mm)  depth (°)")
    for st in check.steps:
        if st is None:
            continue
        print(
            f" {st.step:4d} {st.clearance:10.3f}  {st.binding:<9} {st.carrier_s:7.3f} "
            f"{math.degrees(st.depth):9.0f}"
        )
    print(check.verdict())
    if check.out_of_plane is None:
        return
    for st, contact in zip(check.steps, check.out_of_plane, strict=True):
        if st is None or contact is None:
            continue
        fits = "" if contact.feasible else " (no room at some height: an in-plane wall binds)"
        print(
            f"  step {st.step}: out of plane, floor and roof push {contact.total_force:.4g} N in "
            f"all, largest {1e3 * contact.max_force / check.scale**2:.3g} mN at 1:1, deflection "
            f"up to {abs(contact.w_mm).max():.3g} mm{fits}"
        )
