"""Calibration benchmark: the test-cylinder FEM over 0-6 bar, and its linear solver.

Run:  python benchmarks/calibration.py --out benchmarks/calibration.md
      python benchmarks/calibration.py --quick           (a smoke run, as the tests do)

1. The calibration of docs/calibration.md: 7 pressures (0, 1, ..., 6 bar; 0 is
   the reference state) on the ``coarse`` mesh, walls-and-cap follower pressure, the
   built-in silicone ``shore-a40-m4644-like``; wall time, degrees of freedom, Newton
   iterations and the stability of each equilibrium (negative eigenvalues of the
   tangent), with full (3x3x3) Gauss quadrature: the half model (symmetric about the
   bending plane, the default) and, as the baseline in the same run, the whole cylinder
   (skipped with ``--half-only``); and reduced quadrature (2x2x2, half model) with
   ``--reduced-quadrature``.
2. One Newton system of that FEM solved three ways in the same run: pypardiso's general
   (unsymmetric) solve with its ordering redone every time, which is what a plain
   ``spsolve`` replacement does; fluidrod's symmetric solve with the ordering reused; and
   (on the tiny mesh of ``--quick`` only: on the coarse one it takes minutes and over
   4 GB) SciPy's SuperLU, the baseline without the optional extra.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

from fluidrod.apps.calibration_files import write_calibration
from fluidrod.calibration import fem as calibration
from fluidrod.calibration.hyperelastic import SILICONES
from fluidrod.units import BAR

MATERIAL = "shore-a40-m4644-like"


def one_system(mesh: str) -> tuple[object, np.ndarray]:
    """The tangent and residual of the first Newton iteration at 0.1 bar."""
    captured: list = []

    def capture(matrix, rhs):
        if not np.any(rhs):  # the unloaded first state of the ramp
            return np.zeros_like(rhs)
        captured.append((matrix.copy(), np.array(rhs)))
        raise _Captured

    class _Captured(Exception):
        pass

    model, params, _ = SILICONES[MATERIAL]
    original = calibration._SymmetricPardiso.__call__
    calibration._SymmetricPardiso.__call__ = lambda self, a, b: capture(a, b)  # type: ignore[method-assign]
    try:
        calibration.calibrate([0.1 * BAR], mesh=mesh, law=(model, params))
    except _Captured:
        pass
    finally:
        calibration._SymmetricPardiso.__call__ = original  # type: ignore[method-assign]
    return captured[0]


def solver_rows(mesh: str, repeat: int) -> tuple[list[tuple[str, float, float]], int]:
    """The solvers' times on one Newton system, and its number of unknowns."""
    import scipy.sparse.linalg as sla
    from pypardiso import PyPardisoSolver

    matrix, rhs = one_system(mesh)

    def general():
        solver = PyPardisoSolver()
        return solver.solve(matrix.tocsr(), rhs)  # ordering, factorisation and solve

    symmetric = calibration._SymmetricPardiso(general=sla.spsolve)
    symmetric(matrix, rhs)  # the ordering, once per pattern

    def median(func, n):
        times = []
        for _ in range(n):
            t0 = time.perf_counter()
            x = func()
            times.append(time.perf_counter() - t0)
        return statistics.median(times), x

    t_gen, x_ref = median(general, repeat)
    t_sym, x_sym = median(lambda: symmetric(matrix, rhs), repeat)
    symmetric.release()

    def err(x):
        return float(np.abs(np.ravel(x) - np.ravel(x_ref)).max() / np.abs(x_ref).max())

    rows = [
        ("pypardiso, general, ordering every solve", t_gen, 0.0),
        ("fluidrod symmetric solve, ordering reused", t_sym, err(x_sym)),
    ]
    if mesh == "tiny":  # SuperLU's fill-in makes it minutes and gigabytes on larger meshes
        t_lu, x_lu = median(lambda: sla.spsolve(matrix.tocsc(), rhs), 1)
        rows.append(("SciPy SuperLU (no optional extra)", t_lu, err(x_lu)))
    return rows, len(rhs)


#: the calibrations run: (quadrature, half model)
Variant = tuple[str, bool]


def calibration_rows(
    mesh: str, pressures: list[float], variants: tuple[Variant, ...], results: Path | None
) -> list:
    model, params, _ = SILICONES[MATERIAL]
    rows = []
    for q, half in variants:
        reached: list[str] = []

        def progress(line: str, reached: list[str] = reached) -> None:
            reached.append(line.strip())
            print(line, file=sys.stderr, flush=True)

        t0 = time.perf_counter()
        try:
            r = calibration.calibrate(
                pressures,
                mesh=mesh,
                law=(model, params),
                quadrature=q,
                progress=progress,
                symmetry=half,
            )
        except Exception as exc:  # the FEM's Newton iterations failed: say where
            message = " ".join(str(exc).split())[:240]
            failed = f"{type(exc).__name__}: {message}"
            rows.append((q, half, time.perf_counter() - t0, failed, reached))
            continue
        if results is not None and (q, half) == variants[0]:
            write_calibration(r, results)
        rows.append((q, half, time.perf_counter() - t0, r, reached))
    return rows


def markdown(mesh, pressures, solver, solver_dofs, runs, quick: bool) -> str:
    lines = [
        "# Calibration benchmark",
        "",
        f"`python benchmarks/calibration.py{' --quick' if quick else ''}` on "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}; 2 cores; silicone `{MATERIAL}`, walls-and-cap pressure.",
        "",
        f"One Newton system of the `{mesh}` mesh's half model, {solver_dofs:,} unknowns (the "
        "degrees of freedom less those the clamp and the symmetry plane hold), median of "
        "repeated solves:",
        "",
        "| solver | time (s) | ratio to the general solve | max difference (relative) |",
        "|---|---|---|---|",
    ]
    base = solver[0][1]
    for name, t, e in solver:
        lines.append(f"| {name} | {t:.3g} | {t / base:.2f} | {e:.1e} |")
    lines += [
        "",
        f"The calibration on the `{mesh}` mesh, pressures "
        + ", ".join(f"{p / BAR:g}" for p in pressures)
        + " bar (and 0); Newton iterations per pressure, all of them (those of "
        "failed attempts, which felupe's cutback retries in halves, included):",
        "",
        "| model | quadrature | degrees of freedom | wall time (s) | ratio to the whole "
        "model | Newton iterations per pressure | E(p) (MPa) | negative eigenvalues of "
        "the tangent per pressure |",
        "|---|---|---|---|---|---|---|---|",
    ]
    whole = [w for q, half, w, r, _ in runs if q == "full" and not half and not isinstance(r, str)]
    for q, half, wall, r, reached in runs:
        name = "half (symmetry)" if half else "whole"
        if isinstance(r, str):
            last = reached[-1] if reached else "none"
            lines.append(
                f"| {name} | {q} | | {wall:.0f} | | failed ({r}); last pressure reached: "
                f"{last} | | |"
            )
            continue
        its = ", ".join(str(i) for i in r.newton_iterations)
        e = ", ".join(f"{v:.4g}" for v in r.effective_modulus)
        neg = ", ".join("?" if n is None else str(n) for n in r.negative_eigenvalues)
        ratio = f"{wall / whole[0]:.2f}" if whole else ""
        lines.append(
            f"| {name} | {q} | {r.dofs} | {wall:.0f} | {ratio} | {its} ({sum(r.newton_iterations)}) "
            f"| {e} | {neg} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="tiny mesh, one pressure")
    parser.add_argument("--out", type=Path, help="write the Markdown table here")
    parser.add_argument(
        "--reduced-quadrature",
        action="store_true",
        help="also run the calibration with 2x2x2 Gauss points (faster; spurious "
        "unstable modes above about 2 bar)",
    )
    parser.add_argument(
        "--half-only",
        action="store_true",
        help="skip the whole-cylinder baseline (the half model alone)",
    )
    parser.add_argument(
        "--results", type=Path, help="write the first run's E(p) table, JSON and plot here"
    )
    args = parser.parse_args(argv)
    variants: tuple[Variant, ...]
    if args.quick:
        mesh, pressures, repeat = "tiny", [0.1 * BAR], 1
        variants = (("reduced", True), ("reduced", False))
    else:
        variants = (("full", True),)
        if not args.half_only:
            variants += (("full", False),)
        if args.reduced_quadrature:
            variants += (("reduced", True),)
        mesh, pressures, repeat = "coarse", [p * BAR for p in range(1, 7)], 3
    solver, solver_dofs = solver_rows(mesh, repeat)
    runs = calibration_rows(mesh, pressures, variants, args.results)
    text = markdown(mesh, pressures, solver, solver_dofs, runs, args.quick)
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
