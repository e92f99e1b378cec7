"""The ``fluidrod`` command line.

Exit codes: 0 success, 2 a user error (bad input, invalid design, unreachable target:
one line on stderr, no traceback), 1 an unexpected failure.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from fluidrod._version import __version__
from fluidrod.errors import FluidrodError, InputError, OutputError
from fluidrod.schema import check_count
from fluidrod.units import BAR, parse_fraction_or_length, parse_pressure_list, parse_quantity

__all__ = ["main"]


def _print_json(data: object) -> None:
    """Print ``data`` as JSON; an object gets its ``provenance`` (the version, the
    command, the hashes of the files named on the command line, the dependencies)."""
    from fluidrod.io.tables import meaningful, with_provenance

    text = json.dumps(
        meaningful(with_provenance(data)), indent=2, allow_nan=False, default=_json_default
    )
    sys.stdout.write(text + "\n")


def _json_default(value: object) -> object:
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(type(value))


def _factor(text: str) -> float:
    try:
        if "/" in text:
            num, den = text.split("/", 1)
            value = float(num) / float(den)
        elif ":" in text:
            num, den = text.split(":", 1)
            value = float(num) / float(den)
        else:
            value = float(text)
    except (ValueError, ZeroDivisionError):
        raise InputError(
            f"--factor: {text!r}; expected a number like 9.5, 1/9.5 or 3:9.5"
        ) from None
    if not (value > 0 and math.isfinite(value)):
        raise InputError(f"--factor: {text!r}; expected a positive number")
    return value


def _progress(args: argparse.Namespace):
    """Progress on a terminal (none in a log or a pipe, none with -q)."""
    if getattr(args, "quiet", False) or not _is_terminal(sys.stderr):
        return None

    def report(done: int, total: int) -> None:
        sys.stderr.write(f"\r  step {done}/{total}")
        if done == total:
            sys.stderr.write("\n")
        sys.stderr.flush()

    return report


def _is_terminal(stream: object) -> bool:
    try:
        return bool(stream.isatty())  # type: ignore[attr-defined]
    except (AttributeError, ValueError, OSError):
        return False


#: the file outputs' suffixes, checked before any work
_FILE_OUTPUTS = {"plot": (".png", ".svg", ".pdf"), "csv": (), "animate": (".gif",)}


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before the work, output paths that cannot be written: a folder or a device
    for a file, a file for a folder, an unknown format."""
    from fluidrod.io.outputs import check_output

    for name, suffixes in _FILE_OUTPUTS.items():
        check_output(getattr(args, name, None), suffixes)
    out = getattr(args, "out", None)
    kind = getattr(args, "out_is", None)
    if not out or kind is None:
        return
    if kind == "folder":
        path = Path(out)
        if path.exists() and not path.is_dir():
            raise OutputError(f"{out}: exists and is not a folder")
    else:
        check_output(out, kind)


def _load_design(name: str):
    """A design by name or file, its validity warnings on stderr."""
    from fluidrod.io.designfile import load_design

    design = load_design(name)
    for warning in design.validity_warnings():
        print(f"warning: {warning}", file=sys.stderr)
    return design


# --------------------------------------------------------------------------- commands
def cmd_designs(args: argparse.Namespace) -> int:
    from fluidrod.io.designfile import builtin_designs

    designs = builtin_designs()
    if args.json:
        _print_json(designs)
    else:
        width = max(map(len, designs))
        for name, text in designs.items():
            print(f"{name:<{width}}  {text}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:

    design = _load_design(args.design)
    summary = design.summary()
    if args.json:
        _print_json(summary)
    else:
        for key, value in summary.items():
            print(f"{key}: {value}")
    return 0


def cmd_shape(args: argparse.Namespace) -> int:
    from fluidrod.io.tables import write_csv
    from fluidrod.model.rod import shape

    design = _load_design(args.design)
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
        _print_json(data)
    elif not args.csv:
        for i, p in enumerate(sh.pressures):
            tip = sh.tip[i]
            print(
                f"{design.name}: {p / BAR:g} bar, free length {sh.free_length:.4g} mm: tip at "
                f"({tip[0]:.4f}, {tip[1]:.4f}) mm, tip angle "
                f"{math.degrees(sh.tip_angle[i]):.3f} deg ({len(sh.s)} points)"
            )
    return 0


def cmd_scale(args: argparse.Namespace) -> int:
    from fluidrod.io.designfile import save_design

    design = _load_design(args.design)
    factor = _factor(args.factor)
    scaled = design.scaled(factor, name=args.name or f"{design.name}-x{factor:.6g}")
    save_design(scaled, args.out)
    print(
        f"wrote {args.out}: {scaled.name}, scale {scaled.scale:.6g}:1, length {scaled.length:.6g} mm",
        file=sys.stderr,
    )
    return 0


def cmd_cochlea_list(args: argparse.Namespace) -> int:
    from fluidrod.anatomy.cochlea import builtin_anatomies

    for name, text in builtin_anatomies().items():
        print(f"{name:<18} {text}")
    return 0


def cmd_cochlea_show(args: argparse.Namespace) -> int:
    from fluidrod.io.anatomy_file import get_anatomy

    anatomy = get_anatomy(args.anatomy)
    if args.scale is not None:
        anatomy = anatomy.at_scale(_factor(args.scale))
    offset = None if args.offset is None else parse_quantity(args.offset, "length", "--offset")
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
        _print_json(anatomy.to_dict() if args.points else info)
    else:
        for key, value in info.items():
            print(f"{key}: {value}")
    return 0


def cmd_cochlea_fit(args: argparse.Namespace) -> int:
    from fluidrod.anatomy.wallfit import anatomy_from_points
    from fluidrod.io.anatomy_file import file_sha256, read_wall_points, save_anatomy

    tol = parse_quantity(args.tolerance, "length", "--tolerance")
    if not tol > 0:
        raise InputError(f"--tolerance: {args.tolerance!r}; expected a positive length")
    scale = 1.0 if args.scale is None else _factor(args.scale)
    inner = read_wall_points(args.inner)
    sources = {"inner": {"file": Path(args.inner).name, "sha256": file_sha256(args.inner)}}
    outer = None
    if args.outer:
        outer = read_wall_points(args.outer)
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
    }
    if args.json:
        _print_json(result)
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


def cmd_design(args: argparse.Namespace) -> int:
    from fluidrod.design.designer import PAPER_INPUTS, design_carrier
    from fluidrod.io.anatomy_file import get_anatomy
    from fluidrod.model.material import ConstantModulus

    anatomy = get_anatomy(args.anatomy)
    scale = _factor(args.scale)
    factor = scale / PAPER_INPUTS["scale"]
    length = None if args.length is None else parse_quantity(args.length, "length", "--length")
    reference = length if length is not None else PAPER_INPUTS["length"] * factor
    reference = min(reference, anatomy.at_scale(scale).inner.length)
    clearance = parse_fraction_or_length(args.clearance, "--clearance", reference)
    pressure = parse_quantity(args.pressure, "pressure", "--pressure")
    radius_range = _length_range(args.radius_range, "--radius-range")
    result = design_carrier(
        anatomy,
        kind=args.kind,
        scale=scale,
        length=length,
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
    )
    summary = result.to_dict()
    summary["design_file"] = None
    if args.out:
        from fluidrod.apps.report import write_design_folder

        files = write_design_folder(result, anatomy, args.anatomy, args.out)
        summary["design_file"] = str(Path(args.out) / "design.toml")
        summary["files"] = files
    if args.json:
        _print_json(summary)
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
            "  pressures (bar): "
            + ", ".join("-" if p is None else f"{p:.2f}" for p in summary["pressures_bar"])
        )
        if result.binding_constraint:
            print(f"  binding constraint: {result.binding_constraint}")
        if args.out:
            print(f"wrote {args.out}/ (design.toml, plan.json, plan.csv, report.md, insertion.png)")
    if args.strict and not result.feasible:
        return 3
    return 0


def _length_range(text: str | None, field: str) -> tuple[float, float] | None:
    """``MIN,MAX`` with units, MIN < MAX (mm)."""
    if not text:
        return None
    parts = text.split(",")
    if len(parts) != 2:
        raise InputError(f"{field}: {text!r}; expected MIN,MAX with units, e.g. '1mm,5mm'")
    low = parse_quantity(parts[0], "length", field)
    high = parse_quantity(parts[1], "length", field)
    if not 0 <= low < high:
        raise InputError(f"{field}: {text!r}; expected 0 <= MIN < MAX")
    return low, high


def cmd_synthesize(args: argparse.Namespace) -> int:
    from fluidrod.design.synthesis import synthesize
    from fluidrod.io.anatomy_file import get_anatomy
    from fluidrod.io.designfile import save_design
    from fluidrod.model.material import ConstantModulus

    anatomy = get_anatomy(args.anatomy)
    radius_range = _length_range(args.radius_range, "--radius-range")
    result = synthesize(
        anatomy,
        kind=args.kind,
        pressure=parse_quantity(args.pressure, "pressure", "--pressure"),
        cavity_radius=parse_quantity(args.cavity_radius, "length", "--cavity-radius"),
        fibre_offset=parse_quantity(args.fibre_offset, "length", "--fibre-offset"),
        offset=parse_quantity(args.offset, "length", "--offset"),
        material=ConstantModulus(parse_quantity(args.modulus, "modulus", "--modulus")),
        length=parse_quantity(args.length, "length", "--length"),
        scale=None if args.scale is None else _factor(args.scale),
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
        _print_json(result.to_dict())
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


def cmd_insert(args: argparse.Namespace) -> int:
    from fluidrod.io.anatomy_file import get_anatomy
    from fluidrod.io.tables import write_csv
    from fluidrod.planning.insertion import plan_insertion

    design = _load_design(args.design)
    anatomy_name = args.anatomy or design.anatomy or "paper-basal-turn"
    anatomy = get_anatomy(anatomy_name)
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
    if args.json:
        _print_json(plan.to_dict(with_contour=args.contours))
    else:
        print(
            f"{design.name} ({design.kind}) in {plan.anatomy}: clearance "
            f"{plan.required_clearance:.4g} mm, step {plan.pressure_step / BAR:g} bar, "
            f"limit {plan.max_pressure / BAR:g} bar"
        )
        print(
            " step  Lf (mm)  Lf/L   p paper  p exact  window (bar)      c_in (mm)  c_out (mm)"
            "  margin (mm)"
        )
        for s in plan.steps:
            d = s.to_dict()
            w = "—" if s.window is None else f"[{s.window[0] / BAR:.3f}, {s.window[1] / BAR:.3f}]"
            pg = "—" if d["pressure_bar"] is None else f"{d['pressure_bar']:.2f}"
            pe = "—" if d["pressure_exact_bar"] is None else f"{d['pressure_exact_bar']:.3f}"
            co = "—" if s.outer is None else f"{s.outer.clearance:.3f}"
            margin = "—" if s.margin is None else f"{s.margin:.3f}"
            print(
                f" {s.index:4d} {s.free_length:8.3f} {s.free_length_fraction:5.2f} {pg:>8} "
                f"{pe:>8}  {w:<17} {s.inner.clearance:9.3f} {co:>10} {margin:>12}"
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
    return 0


def cmd_contact(args: argparse.Namespace) -> int:
    from fluidrod.io.anatomy_file import get_anatomy
    from fluidrod.planning.contact import carrier_contact

    design = _load_design(args.design)
    anatomy = get_anatomy(args.anatomy or design.anatomy or "paper-basal-turn")
    free_length = parse_fraction_or_length(
        args.free_length, "--free-length", design.length, bare_fraction=True
    )
    pressure = parse_quantity(args.pressure, "pressure", "--pressure")
    if not args.friction >= 0 or not math.isfinite(args.friction):
        raise InputError(f"--friction: {args.friction!r}; expected a coefficient >= 0")
    eq = carrier_contact(
        design,
        anatomy,
        free_length,
        pressure,
        offset=None if args.offset is None else parse_quantity(args.offset, "length", "--offset"),
        stylet_position=parse_quantity(args.stylet_position, "length", "--stylet-position"),
        friction=args.friction,
    )
    if args.plot:
        from fluidrod.apps.plots import plot_contact

        plot_contact(eq, anatomy.at_scale(design.scale), args.plot, title=design.name)
    if args.json:
        _print_json({"design": design.name, "anatomy": anatomy.name, **eq.to_dict()})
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
        if not eq.converged:
            print(
                f"  not converged after {eq.iterations} iterations: the contact point cycles "
                f"between neighbouring outline points; the total force is known to "
                f"{100 * eq.force_spread:.2g} %"
            )
    return 0


def cmd_trial(args: argparse.Namespace) -> int:
    from fluidrod.apps.trial import TrialSpec, run_trial
    from fluidrod.planning.uncertainty import Uncertainty

    if (args.patients is None) == (args.anatomies is None):
        raise InputError("trial: give either --patients N or --anatomies DIR")
    anatomies: tuple[str, ...] = ()
    if args.anatomies is not None:
        folder = Path(args.anatomies)
        if not folder.is_dir():
            raise InputError(f"--anatomies: {folder} is not a folder")
        anatomies = tuple(str(p) for p in sorted(folder.glob("*.toml")))
        if not anatomies:
            raise InputError(f"--anatomies: {folder} holds no .toml anatomy files")
    modulus = _relative(args.modulus_sd, "--modulus-sd")
    uncertainty = Uncertainty(
        modulus=modulus,
        pressure=parse_quantity(args.pressure_sd, "pressure", "--pressure-sd"),
        stylet=parse_quantity(args.stylet_sd, "length", "--stylet-sd"),
        radius=parse_quantity(args.radius_sd, "length", "--radius-sd"),
        walls=parse_quantity(args.wall_sd, "length", "--wall-sd"),
    )
    spec = TrialSpec(
        patients=args.patients or 0,
        anatomies=anatomies,
        a_value=args.a_value,
        kind=args.kind,
        perturbations=args.perturbations,
        seed=args.seed,
        scale=_factor(args.scale),
        uncertainty=uncertainty,
        forces=args.forces,
    )
    summary = run_trial(
        spec,
        args.out,
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        chunk_size=args.chunk_size,
        overwrite=args.overwrite,
        progress=not args.quiet,
    )
    if args.json:
        _print_json(summary)
    else:
        fraction = summary["feasible_fraction"]
        prob = summary["probability_clear"]["mean"]
        print(
            f"{summary['patients']} patients: "
            f"{'-' if fraction is None else f'{100 * fraction:.1f} %'} insertable at every "
            f"step, smallest margin median {summary['min_margin_mm']['median']:.3g} mm"
            + ("" if prob is None else f", mean probability clear {100 * prob:.1f} %")
            + f"; {args.out}/patients.parquet"
        )
    return 0


def _relative(text: str, field: str) -> float:
    """A relative SD: '10%' or a fraction '0.1' (said so in --help)."""
    t = str(text).strip()
    try:
        value = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
    except ValueError:
        raise InputError(f"{field}: {text!r}; expected a percentage (10%) or a fraction") from None
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"{field}: {text!r}; expected a relative SD >= 0")
    return value


def cmd_reproduce(args: argparse.Namespace) -> int:
    from fluidrod.apps.report import reproduce

    out = Path(args.out)
    say = (lambda m: None) if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    summary = reproduce(out, steps=args.steps, progress=say)
    stats = summary["insertion_stats"]
    if args.json:
        _print_json(stats)
    else:
        print(f"report written to {out / 'report.md'}")
        for name, st in stats.items():
            top = "—" if st["max_pressure_bar"] is None else f"{st['max_pressure_bar']:.2f} bar"
            end = "—" if st["final_pressure_bar"] is None else f"{st['final_pressure_bar']:.2f} bar"
            print(
                f"  {name:<15} feasible steps {st['steps_with_admissible_pressure']}/"
                f"{st['steps']}, highest pressure {top}, at full insertion {end}"
            )
    return 0


def _template_insertion(args: argparse.Namespace, design) -> int:
    """A template of an insertion sequence: each step's fibre at its exact pressure, with
    the walls, in the stylet's frame (clamp at the origin along +x)."""
    from fluidrod.apps.experiment import make_template
    from fluidrod.io.anatomy_file import get_anatomy
    from fluidrod.planning.insertion import plan_insertion

    anatomy = get_anatomy(args.anatomy or design.anatomy or "paper-basal-turn")
    plan = plan_insertion(design, anatomy, steps=args.steps)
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
    template = make_template(design, lines=lines, page=args.page)
    files = template.write(args.out)
    info = {
        "files": [str(f) for f in files],
        "page_mm": list(template.page),
        "pages": len(template.tiles),
        "steps": len(plan.steps),
    }
    if args.json:
        _print_json(info)
    else:
        print(
            f"wrote {', '.join(str(f) for f in files)} ({len(template.tiles)} page(s)): "
            f"{len(plan.steps)} insertion steps and the walls"
        )
    return 0


def cmd_template(args: argparse.Namespace) -> int:
    from fluidrod.apps.experiment import evenly_spaced_pressures, make_template

    design = _load_design(args.design)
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
        _print_json(info)
    else:
        print(
            f"wrote {', '.join(str(f) for f in files)} ({len(template.tiles)} page(s) of "
            f"{template.page[0]:g} x {template.page[1]:g} mm); pressures "
            + ", ".join(f"{p / BAR:.3g}" for p in pressures)
            + " bar"
        )
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from fluidrod.apps.experiment import (
        compare_measurements,
        read_measurements,
        read_points,
        shape_deviation,
    )
    from fluidrod.io.tables import write_csv, write_json

    design = _load_design(args.design)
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
        _print_json(result.to_dict())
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


def cmd_export(args: argparse.Namespace) -> int:
    from fluidrod.io.export import MouldOptions, export, smallest_radius

    design = _load_design(args.design)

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
    manifest = export(
        design,
        args.what,
        args.out,
        tolerance=parse_fraction_or_length(args.tolerance, "--tolerance", smallest_radius(design)),
        slot_width=None if film is None else parse_quantity(film, "length", "--film-thickness"),
        options=options,
    )
    if args.json:
        _print_json(manifest)
    else:
        print(f"wrote {len(manifest['files'])} files and manifest.json to {args.out}")
        for name, what in manifest["files"].items():
            print(f"  {name:<18} {what}")
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    from fluidrod.apps.calibration_files import write_calibration
    from fluidrod.calibration.hyperelastic import SILICONES, fit_material, law_shear_modulus
    from fluidrod.io.cache import JsonCache
    from fluidrod.io.testdata import read_test_data

    out: dict = {}
    mu = parse_quantity(args.shear_modulus, "modulus", "--shear-modulus")
    law = None
    if args.material:
        if args.material not in SILICONES:
            raise InputError(
                f"--material: {args.material!r}; expected one of {', '.join(SILICONES)}"
            )
        model, params, source = SILICONES[args.material]
        out["material"] = {
            "name": args.material,
            "model": model,
            "parameters": params,
            "source": source,
        }
        if model == "neo-hooke":
            mu = params["mu"]
        else:
            law = (model, params)
            mu = law_shear_modulus(model, params)
    if args.fit:
        data: dict = {}
        for item in args.fit:
            if "=" not in item:
                raise InputError(f"--fit: {item!r}; expected TEST=FILE, e.g. uniaxial=ux.csv")
            test, file = item.split("=", 1)
            read = read_test_data(file, test).limited(args.max_stretch)
            data[test] = (read.stretch, read.stress)
            out.setdefault("data", {})[test] = {
                "file": file,
                "points": len(read.stretch),
                "stretch_range": [float(read.stretch.min()), float(read.stretch.max())],
                "metadata": read.metadata,
            }
        fit = fit_material(args.model, data)
        out["material_fit"] = fit.to_dict()
        out.update(
            model=fit.model,
            parameters_MPa=fit.parameters,
            standard_errors_MPa=fit.standard_errors,
            small_strain_E_MPa=fit.youngs_modulus,
            rms_MPa=fit.rms_residual,
        )
        for w in fit.warnings:
            print(f"warning: {w}", file=sys.stderr)
        mu = fit.shear_modulus
        if args.model != "neo-hooke":
            law = (args.model, fit.parameters)
        if args.fit_only:
            if args.json:
                _print_json(out)
            else:
                print(
                    f"{fit.model}: "
                    + ", ".join(
                        f"{k} = {v:.5g} ± {fit.standard_errors[k]:.2g}"
                        for k, v in fit.parameters.items()
                    )
                    + f" (MPa); small-strain E = {fit.youngs_modulus:.4g} MPa; rms "
                    f"{fit.rms_residual:.3g} MPa over stretches "
                    f"{fit.stretch_range[0]:.3g}-{fit.stretch_range[1]:.3g}"
                )
            return 0
    elif args.fit_only:
        raise InputError("--fit-only: needs --fit TEST=FILE")
    from fluidrod.calibration.fem import TestCylinder, calibrate

    cyl = TestCylinder(
        length=parse_quantity(args.length, "length", "--length"),
        outer_radius=parse_quantity(args.outer_radius, "length", "--outer-radius"),
        cavity_radius=parse_quantity(args.cavity_radius, "length", "--cavity-radius"),
        fibre_offset=parse_quantity(args.fibre_offset, "length", "--fibre-offset"),
    )
    pressures = [p for p in parse_pressure_list(args.pressures, "--pressures") if p > 0]
    say = None if args.quiet else (lambda m: print(m, file=sys.stderr, flush=True))
    if say:
        what = "Neo-Hooke" if law is None else law[0]
        say(f"FEM of the test cylinder ({args.mesh} mesh, {args.load}, {what}), mu = {mu:.4g} MPa")
    try:
        result = calibrate(
            pressures,
            shear_modulus=mu,
            cylinder=cyl,
            mesh=args.mesh,
            load=args.load,
            law=law,
            quadrature=args.quadrature,
            max_step=parse_quantity(args.max_step, "pressure", "--max-step"),
            cache=None if args.cache is None else JsonCache(args.cache),
            progress=say,
            fibre=args.fibre,
            fibre_stiffness=(
                None
                if args.fibre_stiffness is None
                else parse_quantity(args.fibre_stiffness, "force", "--fibre-stiffness")
            ),
            strip_stiffness=args.strip_stiffness,
            tolerance=args.tolerance,
            symmetry=not args.whole,
        )
    except FluidrodError:
        raise
    except Exception as exc:  # felupe's NewtonConvergenceError and solver failures
        limit = mu * math.log(cyl.outer_radius / cyl.cavity_radius)
        raise InputError(
            f"calibrate: the FEM did not converge ({type(exc).__name__}: {exc}). A Neo-Hooke "
            f"tube cannot hold more than about mu ln(ro/ri) = {limit * 10:.3g} bar (plane-"
            "strain inflation limit); try lower pressures or smaller increments"
        ) from None
    out["fem"] = result.to_dict()
    if args.out:
        files = write_calibration(result, args.out)
        out["files"] = [str(f) for f in files]
    if args.json:
        _print_json(out)
    else:
        model = "half model" if result.symmetry else "whole model"
        print(f"{result.dofs} degrees of freedom ({model}), {result.wall_time:.1f} s")
        print(" p (bar)  curvature (1/mm)  fit rms (mm)  E(p) (MPa)  model error  stable")
        negative = result.negative_eigenvalues or (None,) * len(result.pressures)
        for p, k, r, e, ka, n in zip(
            result.pressures,
            result.curvature,
            result.fit_residual,
            result.effective_modulus,
            result.analytical_curvature,
            negative,
            strict=True,
        ):
            stable = "?" if n is None else "yes" if n == 0 else f"NO ({n} negative eigenvalues)"
            print(
                f" {p * 10:7.3g} {k:17.5g} {r:13.2e} {e:11.4g}  {100 * (ka / k - 1):+10.1f} %"
                f"  {stable}"
            )
        print(f"small-strain Young's modulus 3 mu = {3 * mu:.4g} MPa")
    return 0


# --------------------------------------------------------------------------- parser
class _Parser(argparse.ArgumentParser):
    """argparse without guessed options (no abbreviations: ``--out`` is never read as
    ``--outer``) and with usage errors on one line plus a hint to ``--help``. Subparsers
    are of the same class."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text} (see '{self.prog} --help')\n")


def _count(low: int, high: int):
    """An argparse type: a whole number in ``[low, high]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a whole number ({low}-{high})"
            ) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value}; expected {low}-{high}")
        return value

    return parse


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="fluidrod",
        description="Fluid-mechanical compliant bending actuators: shape, synthesis, scaling "
        "and insertion planning of cochlear-implant electrode carriers "
        "(Zentner, Griebel, Hügl, Mech. Mach. Theory 142 (2019) 103590).",
        epilog="Quantities take units: '6bar', '0.826 MPa', '126 mm'. DESIGN is a built-in "
        "name (see 'fluidrod designs') or a TOML design file.",
    )
    parser.add_argument("--version", action="version", version=f"fluidrod {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log details to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    p = sub.add_parser("designs", help="list the built-in designs")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_designs)

    p = sub.add_parser("show", help="key numbers of a design")
    p.add_argument("design")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_show)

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
    p.set_defaults(func=cmd_shape)

    p = sub.add_parser("scale", help="scale a design by a factor")
    p.add_argument("design")
    p.add_argument("--factor", required=True, help="e.g. 1/9.5, 3/9.5 or 2")
    p.add_argument("--out", required=True, metavar="FILE", help="design file to write (.toml)")
    p.add_argument("--name", help="name of the scaled design")
    p.set_defaults(func=cmd_scale, out_is=(".toml",))

    p = sub.add_parser("cochlea", help="anatomy: show built-ins, fit segmented walls")
    csub = p.add_subparsers(dest="cochlea_command", metavar="ACTION")
    csub.required = True
    q = csub.add_parser("list", help="list the built-in anatomies")
    q.set_defaults(func=cmd_cochlea_list)
    q = csub.add_parser("show", help="describe and plot an anatomy")
    q.add_argument("anatomy", help="built-in name, .toml anatomy file or .csv wall points")
    q.add_argument("--scale", help="bring to this model scale, e.g. 9.5")
    q.add_argument("--offset", help="also draw the fibre target at this offset, e.g. '0.6mm'")
    q.add_argument("--plot", metavar="FILE")
    q.add_argument("--json", action="store_true")
    q.add_argument("--points", action="store_true", help="with --json: include wall points")
    q.set_defaults(func=cmd_cochlea_show)
    q = csub.add_parser(
        "fit",
        help="fit segmented wall points (straight entry + curvature polynomial) and write "
        "an anatomy file",
    )
    q.add_argument("inner", help="CSV of the inner wall: columns x, y (mm, or unit in the header)")
    q.add_argument("--outer", help="CSV of the outer wall (same frame)")
    q.add_argument("--tolerance", default="0.1mm", help="largest deviation of a point")
    q.add_argument("--max-degree", type=_count(0, 12), default=8)
    q.add_argument("--name", help="name of the anatomy (default: the file's stem)")
    q.add_argument("--scale", help="model scale of the points (default 1, i.e. 1:1)")
    q.add_argument("--out", metavar="FILE.toml", help="write the anatomy file")
    q.add_argument("--json", action="store_true")
    q.add_argument("--plot", metavar="FILE")
    q.set_defaults(func=cmd_cochlea_fit, out_is=(".toml",))

    p = sub.add_parser(
        "design",
        help="design a patient's carrier that inserts at every step (offset, profile)",
        description="Choose the offset a (and the mouldable profile) so that the insertion "
        "plan has an admissible pressure at every step with the largest smallest margin to "
        "both walls (SPEC §9). Defaults are the paper's, scaled with --scale. Exit code 0 "
        "also for an infeasible design (feasible: false and the binding constraint), 3 "
        "with --strict.",
    )
    p.add_argument("anatomy", help="anatomy file (.toml), wall CSV or built-in name")
    p.add_argument("--kind", choices=["curved", "straight"], default="curved")
    p.add_argument("--scale", default="9.5", help="model scale of the carrier")
    p.add_argument("--length", help="carrier length (default 126 mm at 9.5:1, or the wall's)")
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
    p.add_argument("--steps", type=_count(1, 1000), default=10)
    p.add_argument("--stylet", choices=["inner", "outer"], default="inner")
    p.add_argument("--min-wall", default="0mm", help="smallest wall thickness r - ri")
    p.add_argument("--radius-range", help="mouldable MIN,MAX outer radius, e.g. '1mm,5mm'")
    p.add_argument("--name", help="name of the design (default designed-KIND)")
    p.add_argument("--out", metavar="DIR", help="write design.toml, the plan, a report")
    p.add_argument("--json", action="store_true")
    p.add_argument("--strict", action="store_true", help="exit 3 if not feasible")
    p.set_defaults(func=cmd_design, out_is="folder")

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
        "--segments", type=_count(0, 200), default=0, help="also a piecewise cone (2-200)"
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
    p.set_defaults(func=cmd_synthesize, out_is=(".toml",))

    p = sub.add_parser("insert", help="plan a stylet-assisted insertion")
    p.add_argument("design")
    p.add_argument("--anatomy", help="default: the design's, else paper-basal-turn")
    p.add_argument("--steps", type=_count(1, 1000), default=10)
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
    p.add_argument("--json", action="store_true")
    p.add_argument("--contours", action="store_true", help="with --json: include outlines")
    p.add_argument("--csv", metavar="FILE")
    p.add_argument("--plot", metavar="FILE")
    p.add_argument("--animate", metavar="FILE.gif")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress on stderr")
    p.set_defaults(func=cmd_insert)

    p = sub.add_parser(
        "contact",
        help="the free part's equilibrium against the walls: contact points and forces",
        description="The carrier's free part, clamped at the stylet tip, in frictionless "
        "equilibrium against rigid walls at one pressure (SPEC §10): contact points, normal "
        "forces (N at the model's scale, mN at 1:1), their Coulomb bound on the insertion "
        "force. Planar, quasi-static, rigid walls.",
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
    p.add_argument("--json", action="store_true")
    p.add_argument("--plot", metavar="FILE")
    p.set_defaults(func=cmd_contact)

    p = sub.add_parser(
        "trial",
        help="a virtual trial: patients designed, planned and perturbed (Parquet table)",
        description="For each patient (Escudé cochleas from an A-value distribution, or the "
        "anatomy files of a folder): a carrier designed for insertability, its plan at the "
        "centred pressures, and the probability that every step stays clear of both walls "
        "under K random perturbations (SPEC §11). Chunks are written as they finish; the "
        "same command again finishes an interrupted trial. The same seed gives the same "
        "table with any executor, worker count or chunking.",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--patients", type=_count(1, 10_000_000), help="virtual patients")
    group.add_argument("--anatomies", metavar="DIR", help="a folder of anatomy files (.toml)")
    p.add_argument(
        "--a-value",
        default="normal(9.23,0.53)",
        help="A-value distribution (mm): normal(MEAN,SD), uniform(LOW,HIGH) or a number; "
        "clipped to Escudé's 7.9-10.8 mm",
    )
    p.add_argument("--kind", choices=["curved", "straight"], default="curved")
    p.add_argument("--scale", default="9.5", help="model scale of the carriers")
    p.add_argument("--perturbations", type=_count(0, 100_000), required=True)
    p.add_argument("--seed", type=_count(0, 2**63 - 1), required=True)
    p.add_argument("--modulus-sd", default="10%", help="relative SD of E (10%% or 0.1)")
    p.add_argument("--pressure-sd", default="0.1bar", help="SD of the applied pressure")
    p.add_argument("--stylet-sd", default="0.5mm", help="SD of the stylet's stop (at 1:1)")
    p.add_argument("--radius-sd", default="0.03mm", help="SD of the moulded radius (at 1:1)")
    p.add_argument("--wall-sd", default="0.1mm", help="SD of the walls' position (at 1:1)")
    p.add_argument(
        "--forces",
        type=_count(0, 100_000),
        default=0,
        help="contact forces for up to this many touching perturbations per patient",
    )
    p.add_argument("--executor", choices=["processes", "dask"], default="processes")
    p.add_argument("--workers", type=_count(1, 1024), default=2)
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    p.add_argument("--chunk-size", type=_count(1, 10_000), help="patients per chunk")
    p.add_argument("--overwrite", action="store_true", help="replace another trial's folder")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=cmd_trial, out_is="folder")

    p = sub.add_parser("reproduce", help="the paper's method end to end; writes a report")
    p.add_argument("--out", default="fluidrod-report", help="report folder")
    p.add_argument("--steps", type=_count(1, 1000), default=10)
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    p.set_defaults(func=cmd_reproduce, out_is="folder")

    p = sub.add_parser("template", help="true-scale template of the fibre lines (PDF/SVG/DXF)")
    p.add_argument("design")
    p.add_argument("--pressures", help="e.g. '0,3,4,4.6,5.1,5.6,6bar'")
    p.add_argument("--count", type=_count(2, 100), help="choose this many evenly spaced pressures")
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
    p.add_argument("--steps", type=_count(1, 1000), default=10, help="with --insertion")
    p.add_argument("--page", default="a4", help="a4, a3, a2, letter or WxHmm")
    p.add_argument("--out", required=True, metavar="FILE", help=".pdf, .svg or .dxf")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_template, out_is=(".pdf", ".svg", ".dxf"))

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
    p.set_defaults(func=cmd_compare, out_is="folder")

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
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_export, out_is="folder")

    p = sub.add_parser("calibrate", help="fit a hyperelastic law; FEM of the test cylinder; E(p)")
    p.add_argument(
        "--shear-modulus",
        default="0.27533MPa",
        help="Neo-Hooke mu (default E/3 with the paper's E = 0.826 MPa)",
    )
    p.add_argument("--material", help="a built-in silicone, e.g. elastosil-m4644-paper")
    p.add_argument(
        "--fit",
        action="append",
        metavar="TEST=FILE",
        help="test data (uniaxial, biaxial, shear): the Soft Robotics Materials Database's "
        "files as published, or a CSV of stretch (or strain) and stress [unit]",
    )
    p.add_argument(
        "--fit-only",
        action="store_true",
        help="fit the law to the data and stop (no FEM)",
    )
    p.add_argument(
        "--max-stretch",
        type=float,
        help="fit only the points up to this stretch (e.g. 2 for the carrier's range)",
    )
    p.add_argument(
        "--model", default="neo-hooke", choices=["neo-hooke", "mooney-rivlin", "yeoh", "ogden"]
    )
    p.add_argument("--pressures", default="0.1,0.5bar")
    p.add_argument("--mesh", default="tiny", choices=["tiny", "coarse", "medium", "fine"])
    p.add_argument("--load", default="walls-and-cap", choices=["walls-and-cap", "cap"])
    p.add_argument(
        "--quadrature",
        default="full",
        choices=["full", "reduced"],
        help="Gauss points per 20-node hexahedron: 3x3x3 (full) or 2x2x2 (reduced)",
    )
    p.add_argument("--max-step", default="0.5bar", help="largest pressure increment of the FEM")
    p.add_argument(
        "--fibre",
        default="truss",
        choices=["truss", "strip"],
        help="the fibre as truss elements through the nodes at h (default) or as a stiff "
        "strip of the hexahedra that touch it",
    )
    p.add_argument(
        "--fibre-stiffness",
        metavar="EA",
        help="axial stiffness E_f A_f of the truss fibre, e.g. 16.6kN (default 1000 times "
        "the silicone's 3 mu times the cross-section)",
    )
    p.add_argument(
        "--strip-stiffness",
        type=float,
        default=100.0,
        help="the strip's modulus over the silicone's (with --fibre strip)",
    )
    p.add_argument(
        "--tolerance",
        type=float,
        default=1e-6,
        help="Newton's test: out-of-balance forces relative to the reactions",
    )
    p.add_argument(
        "--whole",
        action="store_true",
        help="solve the whole cylinder (default: the half on one side of the bending "
        "plane, which gives the same symmetric solution with half the unknowns)",
    )
    p.add_argument("--length", default="40mm")
    p.add_argument("--outer-radius", default="2.7mm")
    p.add_argument("--cavity-radius", default="0.95mm")
    p.add_argument("--fibre-offset", default="1.65mm")
    p.add_argument("--cache", metavar="DIR", default=None, help="cache results by input hash")
    p.add_argument("--out", metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true")
    p.set_defaults(func=cmd_calibrate, out_is="folder")

    for extra in _EXTRA_COMMANDS:
        extra(sub)
    _show_defaults(parser)
    return parser


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Every option's default in its help (``(default: 10)``), where it has one that a
    user could type and the help does not already say it; sub-commands too."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for subparser in action.choices.values():
                _show_defaults(subparser)
            continue
        default = action.default
        if (
            not action.option_strings
            or default in (None, False, True, argparse.SUPPRESS)
            or isinstance(action, (argparse._HelpAction, argparse._VersionAction))
            or "default" in (action.help or "")
        ):
            continue
        text = f"(default: {default})".replace("%", "%%")
        action.help = f"{action.help} {text}" if action.help else text


_EXTRA_COMMANDS: list = []


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    0 success; 2 a user error, a file that cannot be written or an argument argparse
    refuses (one line on stderr); 130 interrupted (Ctrl-C), 143 terminated (SIGTERM);
    1 an unexpected failure (with its traceback).
    """
    _plain_streams()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: 2 on usage errors, 0 on --help
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    backend = _check_backend()
    if backend is not None:
        _error(backend)
        return 2
    # one command is one plan or a few: loading the compiled kernels (about half a
    # second) costs more than they save, so the command line uses the NumPy kernels
    # unless FLUIDROD_NUMBA=1 asks for them (the Python API uses them when installed)
    from fluidrod.io.outputs import recorded_command
    from fluidrod.numerics.kernels import numba_kernels

    previous = _on_sigterm()
    command = ["fluidrod", *(sys.argv[1:] if argv is None else argv)]
    try:
        with (
            warnings.catch_warnings(),
            recorded_command(command),
            numba_kernels(os.environ.get("FLUIDROD_NUMBA") == "1"),
        ):
            # numpy's RuntimeWarnings (overflow in a trial step, ...) are not for users
            warnings.simplefilter("ignore", RuntimeWarning)
            _check_outputs(args)
            code = int(args.func(args) or 0)
            _flush_stdout()
            return code
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error
        _silence_stdout()
        return 0
    except FluidrodError as exc:
        _error(str(exc))
        return 2
    except OSError as exc:  # reading an input: permissions, a folder for a file, ...
        where = exc.filename if exc.filename is not None else "stdout"
        _error(f"{where}: {exc.strerror or exc}")
        return 2
    except KeyboardInterrupt:
        _error(_interrupted(args))
        return 130
    except _Terminated:
        _error(_interrupted(args))
        return 143
    finally:
        _restore_sigterm(previous)


def _check_backend() -> str | None:
    """A message if ``MPLBACKEND`` names no matplotlib backend (checked only when set)."""
    name = os.environ.get("MPLBACKEND")
    if not name:
        return None
    try:
        import matplotlib  # noqa: F401  (reads and checks MPLBACKEND)
    except ValueError:
        return (
            f"MPLBACKEND={name!r} is not a matplotlib backend; unset it or use e.g. MPLBACKEND=Agg"
        )
    return None


class _Terminated(BaseException):
    """Raised by the SIGTERM handler, so that a terminated run unwinds (and removes its
    temporary files) like an interrupted one."""


def _raise_terminated(signum: int, frame: object) -> None:
    raise _Terminated


def _on_sigterm() -> object:
    if threading.current_thread() is not threading.main_thread():
        return None
    return signal.signal(signal.SIGTERM, _raise_terminated)


def _restore_sigterm(previous: object) -> None:
    if previous is not None:
        signal.signal(signal.SIGTERM, previous)  # type: ignore[arg-type]


def _interrupted(args: argparse.Namespace) -> str:
    for name in ("out", "csv", "plot", "animate"):
        target = getattr(args, name, None)
        if target:
            if Path(target).suffix:
                return f"interrupted; {target} was not written"
            return f"interrupted; {target} is incomplete"
    return "interrupted"


def _error(message: str) -> None:
    text = " ".join(message.split("\n")).strip()
    try:
        sys.stderr.write(f"fluidrod: error: {text}\n")
        sys.stderr.flush()
    except (OSError, ValueError, AttributeError):
        pass


def _flush_stdout() -> None:
    """Flush stdout now, so that a full or closed stdout is an error of this run."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        _silence_stdout()
        raise OutputError(f"stdout: cannot write ({exc.strerror or exc})") from None


def _silence_stdout() -> None:
    # what could not be written stays in the buffer; drop it, so that Python's own flush
    # at exit does not print a second error
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


class _ClosedStream:
    """Stands in for a stdout that was closed before fluidrod started."""

    encoding = "utf-8"

    def write(self, text: str) -> int:
        raise OutputError("stdout: cannot write (it is closed)")

    def flush(self) -> None:
        return None


_ASCII = {
    "—": "-",
    "–": "-",
    "−": "-",
    "°": " deg",
    "µ": "u",
    "≤": "<=",
    "≥": ">=",
    "×": "x",
    "±": "+/-",
    "²": "^2",
    "³": "^3",
    "⁴": "^4",
    "·": "*",
    "→": "->",
    "≈": "~",
    "√": "sqrt",
    "’": "'",
    "ü": "ue",
    "é": "e",
}


def _ascii_fallback(exc: UnicodeError) -> tuple[str, int]:
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    text = exc.object[exc.start : exc.end]
    return "".join(_ASCII.get(c, "?") for c in text), exc.end


def _plain_streams() -> None:
    """A terminal that cannot show a character gets a plain one ('-' for '—'), and a
    closed stdout an error when written to."""
    import codecs

    try:
        codecs.lookup_error("fluidrod-plain")
    except LookupError:
        codecs.register_error("fluidrod-plain", _ascii_fallback)
    if sys.stdout is None:
        sys.stdout = _ClosedStream()
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            try:
                reconfigure(errors="fluidrod-plain")
            except (ValueError, OSError):
                pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
