"""``fluidrod design``: a patient's carrier designed for insertability."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from fluidrod.apps.cli._common import (
    add_tolerance_args,
    count_in,
    length_range,
    parse_factor,
    parse_probability,
    print_json,
    tolerances_from,
)
from fluidrod.errors import InputError
from fluidrod.schema import check_count
from fluidrod.units import parse_angle, parse_fraction_or_length, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``design`` and its options."""
    p = sub.add_parser(
        "design",
        help="design a patient's carrier that inserts at every step (offset, profile)",
        description="Choose the offset a (and the mouldable profile) so that the insertion "
        "plan has an admissible pressure at every step with the largest smallest margin to "
        "both walls (docs/model.md, design for insertability). Defaults are the paper's, scaled with --scale. Exit code 0 "
        "also for an infeasible design (feasible: false and the binding constraint), 3 "
        "with --strict.",
    )
    p.add_argument("anatomy", help="anatomy file (.toml), wall CSV or built-in name")
    p.add_argument("--kind", choices=["curved", "straight"], default="curved")
    p.add_argument("--scale", default="9.5", help="model scale of the carrier")
    p.add_argument("--length", help="carrier length (default 126 mm at 9.5:1, or the wall's)")
    p.add_argument(
        "--depth",
        help="instead of --length: the angular insertion depth to reach, e.g. '360deg' (the "
        "length is chosen for it)",
    )
    p.add_argument("--clearance", default="1%", help="'1%%' of L or a length ('1.2mm')")
    p.add_argument("--pressure", default="6bar", help="design pressure and pressure limit")
    p.add_argument("--cavity-radius", help="ri (default 0.95 mm at 9.5:1, scaled)")
    p.add_argument("--fibre-offset", help="h (default 1.65 mm at 9.5:1, scaled)")
    p.add_argument("--modulus", default="0.826MPa", help="effective Young's modulus E")
    p.add_argument(
        "--profile",
        default="cone-shape-optimal",
        choices=["cone-shape-optimal", "cone-least-squares", "exact"],
    )
    p.add_argument("--steps", type=count_in(1, 1000), default=10)
    p.add_argument("--stylet", choices=["inner", "outer"], default="inner")
    p.add_argument("--min-wall", default="0mm", help="smallest wall thickness r - ri")
    p.add_argument("--radius-range", help="mouldable MIN,MAX outer radius, e.g. '1mm,5mm'")
    p.add_argument("--name", help="name of the design (default designed-KIND)")
    p.add_argument(
        "--perturbations",
        type=count_in(0, 100_000),
        default=1000,
        help="perturbed insertions for the probability of staying clear (0: none; 1000 "
        "give a 95%% interval of at most +-3.1 percentage points)",
    )
    p.add_argument("--seed", type=count_in(0, 2**32 - 1), default=0, help="of the perturbations")
    p.add_argument(
        "--robust",
        action="store_true",
        help="choose the offset for the largest probability of staying clear under the "
        "tolerances (or, where some reach --target, the largest nominal margin among them), "
        "with the tolerance advice",
    )
    p.add_argument(
        "--target", help="with --robust or --advice: the P(clear) to reach (default 95%%)"
    )
    p.add_argument(
        "--advice",
        action="store_true",
        help="which tolerance limits P(clear) and how tight each must be for --target",
    )
    add_tolerance_args(p)
    p.add_argument(
        "--planar-offset",
        action="store_true",
        help="with a 3D anatomy: keep the planar design's offset and choose the insertion "
        "plane only (default: the offset and the plane together, for the largest smallest "
        "3D margin; some ten times slower)",
    )
    p.add_argument("--out", metavar="DIR", help="write design.toml, the plan, a report")
    p.add_argument("--json", action="store_true")
    p.add_argument(
        "--strict",
        action="store_true",
        help="exit 3 if not feasible (with --robust: or the target not reached)",
    )
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.cli._common import load_anatomy_argument
    from fluidrod.design.designer import design_carrier
    from fluidrod.model.material import ConstantModulus
    from fluidrod.planning.walls import WallTables

    anatomy = load_anatomy_argument(args.anatomy)
    scale = parse_factor(args.scale)
    if args.depth is not None and args.length is not None:
        raise InputError("design: give --depth or --length, not both")
    length = None if args.length is None else parse_quantity(args.length, "length", "--length")
    if args.clearance.strip().endswith("%"):
        clearance: float | str = args.clearance  # of the carrier's length, whatever it is
    else:
        clearance = parse_fraction_or_length(args.clearance, "--clearance", 1.0)
    pressure = parse_quantity(args.pressure, "pressure", "--pressure")
    radius_range = length_range(args.radius_range, "--radius-range")
    tables = WallTables()  # the patient's walls, for the design and its perturbations
    inputs = dict(
        kind=args.kind,
        scale=scale,
        clearance=clearance,
        pressure=pressure,
        cavity_radius=None
        if args.cavity_radius is None
        else parse_quantity(args.cavity_radius, "length", "--cavity-radius"),
        fibre_offset=None
        if args.fibre_offset is None
        else parse_quantity(args.fibre_offset, "length", "--fibre-offset"),
        material=ConstantModulus(parse_quantity(args.modulus, "modulus", "--modulus")),
        profile=args.profile,
        steps=check_count(args.steps, "--steps", 1, 1000),
        stylet=args.stylet,
        min_wall_thickness=parse_quantity(args.min_wall, "length", "--min-wall"),
        radius_range=radius_range,
        name=args.name,
        tables=tables,
    )
    uncertainty = tolerances_from(args)
    if args.target is not None and not (args.robust or args.advice):
        raise InputError("--target: needs --robust or --advice (the P(clear) they aim at)")
    if args.planar_offset and anatomy.lumen is None:
        raise InputError(
            f"--planar-offset: anatomy {anatomy.name} has no 3D lumen (its design is planar)"
        )
    target = parse_probability("95%" if args.target is None else args.target, "--target")
    if args.robust and args.perturbations < 10:
        raise InputError("--robust: needs --perturbations of at least 10")
    depth_note = None
    if args.depth is not None:
        import math

        from fluidrod.design.to_depth import DEPTH_TOLERANCE, design_to_depth

        asked = parse_angle(args.depth, "--depth")
        result, reached = design_to_depth(anatomy, asked, **inputs)
        if abs(reached - asked) > DEPTH_TOLERANCE:
            depth_note = (
                f"--depth {math.degrees(asked):.0f}°: the deepest carrier found reaches "
                f"{math.degrees(reached):.0f}° (length {result.design.length:.4g} mm; "
                "the walls end or the design cannot go deeper)"
            )
            print(f"warning: {depth_note}", file=sys.stderr)
    else:
        result = design_carrier(anatomy, length=length, **inputs)
    lumen_design = None
    if anatomy.lumen is not None and not args.robust and not args.planar_offset:
        from fluidrod.design.in_lumen import design_in_lumen

        lumen_design = design_in_lumen(anatomy, **{**inputs, "length": result.design.length})
        result = lumen_design.result
    robust_design = None
    if args.robust:
        from fluidrod.design.robust import design_robust

        robust_design = design_robust(
            anatomy,
            target=target,
            uncertainty=uncertainty,
            count=args.perturbations,
            seed=args.seed,
            **{**inputs, "length": result.design.length},
        )
        result = robust_design.result
    summary = result.to_dict()
    robust = None
    if robust_design is not None:
        robust = robust_design.robustness
    elif args.perturbations:
        from fluidrod.planning.uncertainty import plan_robustness

        robust = plan_robustness(
            result.design,
            anatomy,
            result.plan,
            uncertainty=uncertainty,
            count=args.perturbations,
            rng=args.seed,
            tables=tables,
        )
    if robust is not None:
        ci = robust.intervals()
        summary.update(
            perturbations=robust.count,
            seed=args.seed,
            p_clear=robust.probability_clear,
            p_clear_ci=list(ci["clear"]),
            p_contact_free=robust.probability_contact_free,
            p_contact_free_ci=list(ci["contact_free"]),
            uncertainty=robust.uncertainty.to_dict(),
        )
    summary["robust_design"] = None if robust_design is None else robust_design.to_dict()
    summary["feasible_robust"] = None if robust_design is None else robust_design.feasible_robust
    advice = None
    if (args.robust or args.advice) and args.perturbations:
        from fluidrod.planning.sensitivity import tolerance_advice

        advice = tolerance_advice(
            result.design,
            anatomy,
            result.plan,
            target=target,
            uncertainty=uncertainty,
            count=args.perturbations,
            seed=args.seed,
            tables=tables,
        )
    summary["tolerance_advice"] = None if advice is None else advice.to_dict()
    summary["limiting_perturbation"] = None if advice is None else advice.limiting
    from fluidrod.planning.schedule import operating_schedule

    schedule = operating_schedule(
        result.design, anatomy, result.plan, robustness=robust, perturbations=0, tables=tables
    )
    summary.update(
        depths_deg=[s.depth for s in schedule.steps],
        depth_deg=schedule.steps[-1].depth,
        duct_length_mm=schedule.duct_length,
        duct_length_source=schedule.duct_length_source,
        depth_warning=depth_note,
    )
    three_d = None if lumen_design is None else lumen_design.three_d
    summary["design_3d"] = None if lumen_design is None else lumen_design.to_dict()
    if anatomy.lumen is not None and three_d is None:
        from fluidrod.planning.clearance3d import best_insertion_plane

        three_d = best_insertion_plane(result.design, anatomy, result.plan)
    if three_d is not None:  # the design file records the plane its plan was checked in
        from dataclasses import replace

        plane = (three_d.plane.height, three_d.plane.roll)
        result = replace(result, design=replace(result.design, insertion_plane=plane))
    from fluidrod.planning.clearance3d import plan_3d_keys

    summary.update(plan_3d_keys(three_d))
    summary["design_file"] = None
    if args.out:
        from fluidrod.apps.report import write_design_folder

        files = write_design_folder(
            result,
            anatomy,
            args.anatomy,
            args.out,
            robust,
            three_d,
            schedule,
            advice,
            robust_design,
        )
        summary["design_file"] = str(Path(args.out) / "design.toml")
        summary["files"] = files
    if args.json:
        print_json(summary)
    else:
        state = "feasible" if result.feasible else "NOT feasible"
        print(
            f"{result.design.name} ({result.design.kind}) for {result.plan.anatomy}: {state}, "
            f"{summary['feasible_steps']}/{summary['steps']} steps, offset a = "
            f"{result.offset:.4g} mm, smallest margin {result.min_margin:.3g} mm "
            f"(required clearance {result.plan.required_clearance:.3g} mm)"
        )
        g = result.design.geometry
        print(
            f"  outer radius {float(g.radius(0.0)):.4g} mm (base) to "
            f"{float(g.radius(g.length)):.4g} mm (tip), {args.profile}; length {g.length:.4g} mm"
        )
        print(
            f"  full insertion reaches {summary['depth_deg']:.0f}° from the round window"
            + (
                ""
                if schedule.duct_length is None
                else f" (cochlear duct length {schedule.duct_length:.1f} mm)"
            )
        )
        print(
            "  pressures (bar): "
            + ", ".join("-" if p is None else f"{p:.2f}" for p in summary["pressures_bar"])
        )
        if result.binding_constraint:
            print(f"  binding constraint: {result.binding_constraint}")
        if robust is not None:
            from fluidrod.apps.report import robustness_sentence

            print("  " + robustness_sentence(robust, args.seed))
        if robust_design is not None:
            rd = robust_design
            state = "reaches" if rd.feasible_robust else "does NOT reach"
            print(
                f"  robust design: a = {rd.result.offset:.4g} mm {state} the target "
                f"{100 * rd.target:.0f} % (P(clear) {100 * rd.robustness.probability_clear:.1f} %; "
                f"the nominal a = {rd.nominal.offset:.4g} mm: "
                f"{100 * rd.nominal_robustness.probability_clear:.1f} %)"
            )
        if advice is not None:
            from fluidrod.planning.sensitivity import PERTURBATIONS

            print(
                f"  tolerances for {100 * advice.target:.0f} % (limiting: "
                f"{PERTURBATIONS[advice.limiting][0]}):"
            )
            for sentence in advice.sentences():
                print("    " + sentence)
        if three_d is not None:
            import math

            p = three_d.plane
            print(
                f"  3D lumen: {three_d.verdict()}; bending plane at z = {p.height:.3f} mm "
                f"(1:1), roll {math.degrees(p.roll):.1f}° (the largest smallest 3D clearance)"
            )
            if lumen_design is not None:
                ld = lumen_design
                print(
                    f"  offset and plane chosen together for the 3D margin: a = "
                    f"{ld.result.offset:.4g} mm (the planar design's a = {ld.planar.offset:.4g} mm "
                    f"had {ld.planar_three_d.clearance:.3g} mm of 3D clearance)"
                )
        if args.out:
            print(f"wrote {args.out}/ ({', '.join(summary['files'])})")
    if args.strict and not (result.feasible and summary["feasible_robust"] is not False):
        return 3
    return 0
