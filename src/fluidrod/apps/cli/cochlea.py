"""``fluidrod cochlea``: anatomies: list, show, fit segmented walls."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from fluidrod.apps.cli._common import count_in, parse_factor, print_json
from fluidrod.errors import InputError
from fluidrod.units import parse_angle, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``cochlea`` and its options."""
    p = sub.add_parser("cochlea", help="anatomy: show built-ins, fit segmented walls")
    csub = p.add_subparsers(dest="cochlea_command", metavar="ACTION")
    csub.required = True
    q = csub.add_parser("list", help="list the built-in anatomies")
    q.set_defaults(func=run_list)
    q = csub.add_parser("show", help="describe and plot an anatomy")
    q.add_argument("anatomy", help="built-in name, .toml anatomy file or .csv wall points")
    q.add_argument("--scale", help="bring to this model scale, e.g. 9.5")
    q.add_argument("--offset", help="also draw the fibre target at this offset, e.g. '0.6mm'")
    q.add_argument("--plot", metavar="FILE")
    q.add_argument("--json", action="store_true")
    q.add_argument("--points", action="store_true", help="with --json: include wall points")
    q.set_defaults(func=run_show)
    q = csub.add_parser(
        "fit",
        help="fit segmented wall points (straight entry + curvature polynomial) and write "
        "an anatomy file",
    )
    q.add_argument(
        "inner",
        help="the inner wall's points: a CSV with columns x, y[, z] (mm, or the unit in the "
        "header) or a 3D Slicer markup (.mrk.json curve or points, .fcsv); 3D points are "
        "projected onto their least-squares plane (with the outer wall's), and how far "
        "they leave it is said",
    )
    q.add_argument("--outer", help="the outer wall's points (same formats, same frame)")
    q.add_argument("--tolerance", default="0.1mm", help="largest deviation of a point")
    q.add_argument("--max-degree", type=count_in(0, 12), default=8)
    q.add_argument("--name", help="name of the anatomy (default: the file's stem)")
    q.add_argument("--scale", help="model scale of the points (default 1, i.e. 1:1)")
    q.add_argument("--out", metavar="FILE.toml", help="write the anatomy file")
    q.add_argument("--json", action="store_true")
    q.add_argument("--plot", metavar="FILE")
    q.set_defaults(func=run_fit, out_is=(".toml",))
    q = csub.add_parser(
        "import",
        help="import a segmented 3D scala tympani (STL, PLY, OBJ, OFF): its frame, "
        "sections and planar walls, as an anatomy file with the lumen beside it",
    )
    q.add_argument("surface", help="closed triangulated surface of the scala tympani")
    q.add_argument(
        "--frame",
        choices=["found", "scanner", "ccs"],
        default="found",
        help="found (or scanner): the file is in the scanner's frame, find the modiolar "
        "axis (default); ccs: the file is in the cochlear coordinate system (z the "
        "modiolar axis through the origin)",
    )
    q.add_argument("--units", choices=["mm", "m", "um"], help="the file's length unit (default mm)")
    q.add_argument("--tolerance", default="0.1mm", help="the planar inner wall's fit tolerance")
    q.add_argument("--depth", help="planar walls to this angular depth, e.g. '450deg'")
    q.add_argument("--name", help="name of the anatomy (default: the file's stem)")
    q.add_argument("--out", metavar="FILE.toml", help="write the anatomy file (and FILE.lumen.npz)")
    q.add_argument("--csv", metavar="FILE", help="the lumen's profile per degree")
    q.add_argument("--plot", metavar="FILE", help="the lumen: plan view, rise, height and width")
    q.add_argument("--json", action="store_true")
    q.set_defaults(func=run_import, out_is=(".toml",))


def run_list(args: argparse.Namespace) -> int:
    from fluidrod.anatomy.cochlea import builtin_anatomies

    for name, text in builtin_anatomies().items():
        print(f"{name:<18} {text}")
    return 0


def run_show(args: argparse.Namespace) -> int:
    from fluidrod.io.anatomy_file import get_anatomy

    anatomy = get_anatomy(args.anatomy)
    if args.scale is not None:
        anatomy = anatomy.at_scale(parse_factor(args.scale))
    offset = None if args.offset is None else parse_quantity(args.offset, "length", "--offset")
    if offset is not None:
        anatomy.check_offset(offset, "--offset")
    if args.plot:
        from fluidrod.apps.plots import plot_cochlea

        plot_cochlea(anatomy, args.plot, offset=offset)
    info = {
        "name": anatomy.name,
        "scale": anatomy.scale,
        "description": anatomy.description,
        "source": anatomy.source,
        "inner_length_mm": anatomy.inner.length,
        "inner_turn_deg": math.degrees(anatomy.inner.theta[-1] - anatomy.inner.theta[0]),
        "outer_length_mm": None if anatomy.outer is None else anatomy.outer.length,
        "valid_length_mm": None if math.isinf(anatomy.valid_length) else anatomy.valid_length,
        "inner_polynomial_per_mm": anatomy.inner_polynomial,
    }
    if args.json:
        print_json(anatomy.to_dict() if args.points else info)
    else:
        for key, value in info.items():
            print(f"{key}: {value}")
    return 0


def run_fit(args: argparse.Namespace) -> int:
    from fluidrod.anatomy.wallfit import anatomy_from_points
    from fluidrod.io.anatomy_file import file_sha256, read_walls_in_plane, save_anatomy

    tol = parse_quantity(args.tolerance, "length", "--tolerance")
    if not tol > 0:
        raise InputError(f"--tolerance: {args.tolerance!r}; expected a positive length")
    scale = 1.0 if args.scale is None else parse_factor(args.scale)
    inner, outer, plane = read_walls_in_plane(args.inner, args.outer)
    sources = {"inner": {"file": Path(args.inner).name, "sha256": file_sha256(args.inner)}}
    if args.outer:
        sources["outer"] = {"file": Path(args.outer).name, "sha256": file_sha256(args.outer)}
    anatomy = anatomy_from_points(
        inner,
        outer,
        tolerance=tol,
        max_degree=args.max_degree,
        name=args.name or Path(args.inner).stem,
        scale=scale,
        sources=sources,
    )
    fit = anatomy.extra["fit"]
    notes = anatomy.extra.get("notes", [])
    if plane is not None:  # (recorded with the fit: the points' plane and their distances)
        fit.update(
            plane_normal=plane.normal.tolist(),
            rms_out_of_plane_mm=plane.rms,
            max_out_of_plane_mm=plane.largest,
        )
        notes.insert(
            0,
            f"the points are in 3D: projected onto their least-squares plane (normal "
            f"{', '.join(f'{v:.3f}' for v in plane.normal)}), which they leave by "
            f"{plane.rms:.3g} mm rms and {plane.largest:.3g} mm at most"
            + (
                f", more than the tolerance {tol:g} mm: the planar walls flatten the "
                "cochlea's rise; for the 3D checks import its surface (fluidrod cochlea import)"
                if plane.largest > tol
                else ""
            ),
        )
    for note in notes:
        print(f"note: {note}", file=sys.stderr)
    if args.out:
        save_anatomy(anatomy, args.out)
    if args.plot:
        from fluidrod.anatomy.wallfit import fit_wall
        from fluidrod.apps.plots import plot_fit

        plot_fit(fit_wall(inner, tol, max_degree=args.max_degree), args.plot)
    result = {
        **fit,
        "name": anatomy.name,
        "scale": anatomy.scale,
        "outer_length_mm": None if anatomy.outer is None else anatomy.outer.length,
        "anatomy_file": args.out,
        "notes": notes,
        "plane": None if plane is None else plane.to_dict(),
    }
    if args.json:
        print_json(result)
    else:
        entry = (
            f" after a straight entry of {fit['entry_length_mm']:.4g} mm"
            if fit["entry_length_mm"]
            else ""
        )
        print(
            f"degree {fit['degree']}{entry}: max deviation {fit['max_deviation_mm']:.4g} mm "
            f"(tolerance {tol:g} mm), rms {fit['rms_deviation_mm']:.3g} mm, length "
            f"{fit['length_mm']:.4g} mm"
        )
        print(
            "coefficients (1/mm^(k+1)): "
            + ", ".join(f"{c:.6g}" for c in fit["coefficients_per_mm"])
        )
        if anatomy.outer is not None:
            print(f"outer wall: {anatomy.outer.length:.4g} mm")
        if args.out:
            print(f"wrote {args.out}")
    return 0


def run_import(args: argparse.Namespace) -> int:
    from fluidrod.io.anatomy_file import save_anatomy
    from fluidrod.io.lumen_file import import_cochlea
    from fluidrod.io.tables import write_csv

    tol = parse_quantity(args.tolerance, "length", "--tolerance")
    if not tol > 0:
        raise InputError(f"--tolerance: {args.tolerance!r}; expected a positive length")
    depth = None
    if args.depth is not None:
        depth = parse_angle(args.depth, "--depth")
        if not depth > 0:
            raise InputError(f"--depth: {args.depth!r}; expected a positive angle")
    anatomy = import_cochlea(
        args.surface,
        units=args.units,
        frame=args.frame,
        name=args.name,
        tolerance=tol,
        depth=depth,
    )
    lumen = anatomy.lumen
    assert lumen is not None
    if args.out:
        save_anatomy(anatomy, args.out)
    if args.csv:
        prof = lumen.profile
        keys = [k for k in prof if k != "theta_rad"]
        header = ["theta_deg", *keys]
        rows = [
            [round(math.degrees(t), 6), *(float(prof[k][i]) for k in keys)]
            for i, t in enumerate(prof["theta_rad"])
        ]
        write_csv(args.csv, header, rows)
    if args.plot:
        from fluidrod.apps.plots import plot_lumen

        plot_lumen(anatomy, args.plot)
    summary = lumen.to_dict()
    frame = anatomy.extra["lumen_source"]["frame"]
    result = {
        "name": anatomy.name,
        "source": anatomy.extra["lumen_source"]["source"],
        "frame": frame,
        **{k: v for k, v in summary.items() if k != "frame"},
        "ccs": summary["frame"],
        "planar_walls": anatomy.extra.get("planar_walls"),
        "planar_inner_length_mm": anatomy.inner.length,
        "planar_entry_length_mm": anatomy.entry_length,
        "planar_fit": anatomy.extra.get("fit"),
        "anatomy_file": args.out,
        "notes": anatomy.extra.get("notes", []),
    }
    for note in result["notes"]:
        print(f"note: {note}", file=sys.stderr)
    if args.json:
        print_json(result)
        return 0
    print(
        f"{anatomy.name}: {summary['triangles']} triangles, {summary['volume_mm3']:.4g} mm³, "
        f"{summary['depth_deg']:.0f}° deep ({summary['depth_deg'] / 360:.2f} turns, "
        f"{summary['winding']} seen from the apex)"
    )
    if args.frame != "ccs":
        print(
            f"modiolar axis found: {frame['axis_tilt_from_source_z_deg']:.2f}° from the file's z, "
            "through (" + ", ".join(f"{v:.3f}" for v in frame["origin_in_source_mm"]) + ") mm"
        )
    print(
        f"cochlear duct length: {summary['duct_length_lateral_mm']:.4g} mm (lateral wall), "
        f"{summary['duct_length_centre_mm']:.4g} mm (centre line)"
    )
    print(
        f"rise of the centre line {summary['rise_mm']:.3g} mm; height "
        f"{summary['height_mm'][0]:.3g}-{summary['height_mm'][1]:.3g} mm, width "
        f"{summary['width_mm'][0]:.3g}-{summary['width_mm'][1]:.3g} mm"
    )
    print(f"planar walls: {anatomy.extra.get('planar_walls')}")
    print(
        f"inner wall: {anatomy.description.split('planar walls: ')[-1]}, "
        f"{anatomy.inner.length:.4g} mm"
    )
    if args.out:
        print(f"wrote {args.out} and its lumen file")
    return 0
