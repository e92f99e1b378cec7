"""``fluidrod contact``: the forces where the carrier touches."""

from __future__ import annotations

import argparse

from fluidrod.apps.cli._common import load_design_argument, print_json
from fluidrod.apps.cli.insert import add_plane_args
from fluidrod.errors import InputError
from fluidrod.units import BAR, parse_fraction_or_length, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``contact`` and its options."""
    p = sub.add_parser(
        "contact",
        help="the free part's equilibrium against the walls: contact points and forces",
        description="The carrier's free part, clamped at the stylet tip, in frictionless "
        "equilibrium against rigid walls at one pressure (docs/model.md, contact): contact points, normal "
        "forces (N at the model's scale, mN at 1:1), their Coulomb bound on the insertion "
        "force. Planar, quasi-static, rigid walls; with a 3D anatomy also the free part's "
        "3D clearance in its insertion plane and, where it touches the floor or the roof, "
        "their out-of-plane contact forces.",
    )
    p.add_argument("design")
    p.add_argument("--anatomy", help="default: the design's, else paper-basal-turn")
    p.add_argument(
        "--free-length", required=True, help="fraction of L (0.5, 50%%) or a length (63mm)"
    )
    p.add_argument("--pressure", required=True, help="e.g. 2bar")
    p.add_argument(
        "--friction",
        type=float,
        default=0.3,  # contact.DEFAULT_FRICTION (tested equal)
        help="Coulomb's coefficient (default 0.3: Dohr et al., Appl. Sci. 11 (2021) 5162, "
        "mu = 0.24-0.59)",
    )
    p.add_argument("--offset", help="fibre to inner wall at the stylet tip (default: design's)")
    p.add_argument("--stylet-position", default="0mm", help="along the inner wall")
    add_plane_args(p)
    p.add_argument("--json", action="store_true")
    p.add_argument("--plot", metavar="FILE")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.cli._common import load_anatomy_argument
    from fluidrod.planning.contact import carrier_contact, check_friction

    design = load_design_argument(args.design)
    anatomy = load_anatomy_argument(args.anatomy or design.anatomy or "paper-basal-turn")
    free_length = parse_fraction_or_length(
        args.free_length, "--free-length", design.length, bare_fraction=True
    )
    pressure = parse_quantity(args.pressure, "pressure", "--pressure")
    check_friction(args.friction, "--friction")
    eq = carrier_contact(
        design,
        anatomy,
        free_length,
        pressure,
        offset=None if args.offset is None else parse_quantity(args.offset, "length", "--offset"),
        stylet_position=parse_quantity(args.stylet_position, "length", "--stylet-position"),
        friction=args.friction,
    )
    check = None
    if anatomy.lumen is not None:
        from dataclasses import replace

        from fluidrod.apps.cli.insert import three_d
        from fluidrod.planning.insertion import plan_insertion

        # the free part as a one-step plan at the given pressure, in its insertion plane
        plan = plan_insertion(
            design,
            anatomy,
            free_lengths=[free_length],
            offset=None
            if args.offset is None
            else parse_quantity(args.offset, "length", "--offset"),
            stylet_position=parse_quantity(args.stylet_position, "length", "--stylet-position"),
        )
        plan = replace(plan, steps=(replace(plan.steps[0], pressure_exact=pressure),))
        args.contact = True
        check = three_d(args, design, anatomy, plan)
    elif args.plane_height is not None or args.best_plane or args.plane_roll != "0deg":
        raise InputError(
            f"--plane-height/--plane-roll/--best-plane: anatomy {anatomy.name!r} has no 3D "
            "lumen (import one: fluidrod cochlea import)"
        )
    three = None
    if check is not None:
        step = check.to_dict(with_centreline=False)["steps"][0]
        three = {
            "plane": check.plane.to_dict(),
            "clearance_3d_mm": step["clearance_3d_mm"],
            "binding_3d": step["binding_3d"],
            "out_of_plane_contact": step.get("out_of_plane_contact"),
        }
    if args.plot:
        from fluidrod.apps.plots import plot_contact

        plot_contact(eq, anatomy.at_scale(design.scale), args.plot, title=design.name)
    if args.json:
        print_json(
            {"design": design.name, "anatomy": anatomy.name, **eq.to_dict(), "three_d": three}
        )
    else:
        d = eq.to_dict()
        print(
            f"{design.name} in {anatomy.name}: free length {eq.free_length:.4g} mm at "
            f"{pressure / BAR:g} bar: {len(eq.contacts)} contact(s), total "
            f"{eq.normal_force:.4g} N ({d['normal_force_at_1to1_mN']:.4g} mN at 1:1), largest "
            f"{eq.max_force:.4g} N; insertion force (friction {eq.friction:g}) "
            f"{eq.insertion_force:.4g} N; penetration left {eq.max_penetration:.2g} mm"
        )
        for c in eq.contacts:
            print(
                f"  s = {c.s:8.3f} mm ({c.side:<5}) on the {c.wall:<5} wall at "
                f"({c.point[0]:.3f}, {c.point[1]:.3f}) mm: {c.force:.4g} N"
            )
        if check is not None:
            from fluidrod.apps.cli.insert import print_3d

            print_3d(check)
        if not eq.converged:
            print(
                f"  not converged after {eq.iterations} iterations: the contact point cycles "
                f"between neighbouring outline points; the total force is known to "
                f"{100 * eq.force_spread:.2g} %"
            )
    return 0
