"""``fluidrod calibrate``: material fit, test-cylinder FEM and E(p)."""

from __future__ import annotations

import argparse
import math
import sys

from fluidrod.apps.cli._common import print_json
from fluidrod.errors import FluidrodError, InputError
from fluidrod.units import parse_pressure_list, parse_quantity


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``calibrate`` and its options."""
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
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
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
                print_json(out)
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
    # (every option read before the first line of progress: a refusal is one line)
    max_step = parse_quantity(args.max_step, "pressure", "--max-step")
    fibre_stiffness = (
        None
        if args.fibre_stiffness is None
        else parse_quantity(args.fibre_stiffness, "force", "--fibre-stiffness")
    )
    if not (math.isfinite(args.tolerance) and args.tolerance > 0):
        raise InputError(f"--tolerance: {args.tolerance!r}; expected > 0")
    cache = None if args.cache is None else JsonCache(args.cache)
    if not (math.isfinite(mu) and mu > 0):
        raise InputError(f"--shear-modulus: {mu:.4g} MPa; expected > 0")
    if fibre_stiffness is not None and not fibre_stiffness > 0:
        raise InputError(f"--fibre-stiffness: {args.fibre_stiffness!r}; expected > 0")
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
            max_step=max_step,
            cache=cache,
            progress=say,
            fibre=args.fibre,
            fibre_stiffness=fibre_stiffness,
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
        print_json(out)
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
