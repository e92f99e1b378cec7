"""What each numba-only fused kernel saves in the population benchmark.

Run:  python benchmarks/kernels.py --out benchmarks/kernels.md     (200 patients, 5 rounds)
      python benchmarks/kernels.py --quick                          (a smoke run)

The population benchmark's work (benchmarks/run.py, workload 5: Escudé patients, the
paper's synthesis at a = 5.7 mm, a 10-step plan each) on one process, in rounds; in each
round every patient runs in every configuration in turn (so that the machine's drift
falls on all of them alike): the numba kernels
with every fused kernel, with each fused kernel turned off alone
(:func:`fluidrod.numerics.kernels.fused_kernels_off`: its caller takes the same steps with the
twin kernels, to the same plan), with those that save under 5 % alone turned off
together (:data:`UNDER_5_ALONE`), with all of them off, and the NumPy kernels. Reported:
each configuration's median over the rounds and its ratio to the full numba path
measured in the same rounds; a fused kernel's saving is the time its absence adds, as a
fraction of the population run with every kernel. The plans are checked to be the same in every
configuration.
"""

from __future__ import annotations

import argparse
import importlib.util
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import fluidrod as fr
from fluidrod.numerics import kernels

ROOT = Path(__file__).resolve().parent


def _population_patient():
    spec = importlib.util.spec_from_file_location("bench_run", ROOT / "run.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.population_patient, module.a_value_of


def _fingerprint(plan: fr.InsertionPlan) -> tuple:
    return tuple((s.window, s.windows, s.inner, s.outer) for s in plan.steps)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--patients", type=int, default=None)
    parser.add_argument("--designed", type=int, default=None)
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    count = args.patients or (3 if args.quick else 150)
    designed_count = args.designed or (2 if args.quick else 40)
    rounds = args.rounds or (1 if args.quick else 5)
    population_patient, a_value_of = _population_patient()
    a_values = [a_value_of(seed) for seed in range(count)]
    compiled = kernels.use_numba(True)
    configs: list[tuple[str, bool, tuple[str, ...]]] = [("all fused kernels", True, ())]
    if compiled:
        configs += [(f"without {name}", True, (name,)) for name in kernels.FUSED_KERNELS]
        configs += [("without any fused kernel", True, kernels.FUSED_KERNELS)]
    configs += [("NumPy kernels", False, ())]
    from fluidrod.apps.trial import TrialSpec, patient_row

    spec = TrialSpec(patients=designed_count, perturbations=0, seed=0)

    def population(i: int) -> tuple:
        anatomy, result = population_patient(a_values[i])
        return _fingerprint(fr.plan_insertion(result.cone, anatomy, steps=10))

    def designed(i: int) -> tuple:
        return tuple(sorted(patient_row(spec, i).items()))

    def agree(a: list[tuple], b: list[tuple]) -> bool:
        """The designed rows agree to the designer's tolerance (the offset to 1e-3 of the
        length, 0.126 mm at most; the margin to the wall tables' error, 0.05 mm): the
        centred rule reads tabulated clearances, whose round-off differs between twins."""
        for ra, rb in zip(a, b, strict=True):
            da, db = dict(ra), dict(rb)
            if (da["feasible"], da["feasible_steps"]) != (db["feasible"], db["feasible_steps"]):
                return False
            if abs(da["offset_mm"] - db["offset_mm"]) > 0.126:
                return False
            if abs(da["min_margin_mm"] - db["min_margin_mm"]) > 0.05:
                return False
        return True

    def run(work, i: int, numba: bool, off: tuple[str, ...]) -> tuple[float, tuple]:
        """One patient in one configuration: its time (s) and its results."""
        kernels.use_numba(numba)
        with kernels.fused_kernels_off(*off):
            t0 = time.perf_counter()
            prints = work(i)
            wall = time.perf_counter() - t0
        kernels.use_numba(True)
        return wall, prints

    lines = [
        "# What the fused kernels save",
        "",
        f"`python benchmarks/kernels.py{' --quick' if args.quick else ''}` on "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}; one process, median of {rounds} rounds, each patient in "
        "every configuration in turn. saving: the time "
        "a kernel's absence adds, as a fraction of the run with every kernel (what the "
        "kernel saves it).",
    ]
    workloads = (
        (
            f"{count} patients of the population benchmark (each a synthesis and a 10-step "
            "plan, wall tables built afresh)",
            population,
            count,
            None,
        ),
        (
            f"{designed_count} patients of the designed population (each carrier designed "
            "for insertability, centred plans)",
            designed,
            designed_count,
            agree,
        ),
    )
    all_same = True
    for title, work, n, close in workloads:
        for _, numba, off in configs:  # compile and warm every path once
            run(work, 0, numba, off)
        times: dict[str, list[float]] = {name: [] for name, _, _ in configs}
        same, similar = True, True
        for r in range(rounds):
            # patient by patient, every configuration in turn (the order rotated): the
            # machine's drift, up to tens of per cent within minutes, falls on all alike
            walls = {name: 0.0 for name, _, _ in configs}
            prints: dict[str, list[tuple]] = {name: [] for name, _, _ in configs}
            for i in range(n):
                shift = (i + r) % len(configs)
                for name, numba, off in configs[shift:] + configs[:shift]:
                    wall, result = run(work, i, numba, off)
                    walls[name] += wall
                    prints[name].append(result)
            reference = prints[configs[0][0]]
            for name, _, _ in configs:
                times[name].append(walls[name])
                same &= prints[name] == reference
                similar &= prints[name] == reference or (
                    close is not None and close(prints[name], reference)
                )
        all_same &= similar
        base = statistics.median(times[configs[0][0]])
        lines += [
            "",
            f"## {title[0].upper()}{title[1:]}",
            "",
            "| configuration | run (s) | per patient (ms) | ratio | saving |",
            "|---|---|---|---|---|",
        ]
        for name, _, _ in configs:
            t = statistics.median(times[name])
            saving = "" if name == configs[0][0] else f"{100 * (t - base) / base:+.1f} %"
            lines.append(f"| {name} | {t:.2f} | {1e3 * t / n:.1f} | {t / base:.3f} | {saving} |")
        verdict = "yes." if same else "no"
        if not same:
            verdict += "; the same to the designer's tolerance: " + (
                "yes (below)." if similar else "NO."
            )
        lines += ["", "The same results in every configuration, bit for bit: " + verdict]
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0 if all_same else 1


if __name__ == "__main__":
    sys.exit(main())
