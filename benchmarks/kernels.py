"""What each numba-only fused kernel saves in the population benchmark.

Run:  python benchmarks/kernels.py --out benchmarks/kernels.md     (200 patients, 5 rounds)
      python benchmarks/kernels.py --quick                          (a smoke run)

The population benchmark's work (benchmarks/run.py, workload 5: Escudé patients, the
paper's synthesis at a = 5.7 mm, a 10-step plan each) on one process, in rounds; in each
round every configuration runs once, in turn, on the same patients: the numba kernels
with every fused kernel, with each fused kernel turned off alone
(:func:`fluidrod.kernels.fused_kernels_off`: its caller takes the same steps with the
twin kernels, to the same plan), with all of them off, and the NumPy kernels. Reported:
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
from fluidrod import kernels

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
    parser.add_argument("--rounds", type=int, default=None)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    count = args.patients or (3 if args.quick else 200)
    rounds = args.rounds or (1 if args.quick else 5)
    population_patient, a_value_of = _population_patient()
    a_values = [a_value_of(seed) for seed in range(count)]
    compiled = kernels.use_numba(True)
    configs: list[tuple[str, bool, tuple[str, ...]]] = [("all fused kernels", True, ())]
    if compiled:
        configs += [(f"without {name}", True, (name,)) for name in kernels.FUSED_KERNELS]
        configs += [("without any fused kernel", True, kernels.FUSED_KERNELS)]
    configs += [("NumPy kernels", False, ())]

    def run(numba: bool, off: tuple[str, ...]) -> tuple[float, list[tuple]]:
        kernels.use_numba(numba)
        with kernels.fused_kernels_off(*off):
            fr.insertion._FIELD_CACHE.clear()
            t0 = time.perf_counter()
            plans = []
            for a_value in a_values:
                anatomy, result = population_patient(a_value)
                plans.append(fr.plan_insertion(result.cone, anatomy, steps=10))
            wall = time.perf_counter() - t0
        kernels.use_numba(True)
        return wall, [_fingerprint(p) for p in plans]

    for _, numba, off in configs:  # compile and warm every path once
        run(numba, off)
    times: dict[str, list[float]] = {name: [] for name, _, _ in configs}
    reference = None
    same = True
    for _ in range(rounds):
        for name, numba, off in configs:
            wall, prints = run(numba, off)
            times[name].append(wall)
            reference = prints if reference is None else reference
            same &= prints == reference
    base = statistics.median(times[configs[0][0]])
    lines = [
        "# What the fused kernels save",
        "",
        f"`python benchmarks/kernels.py{' --quick' if args.quick else ''}` on "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}; {count} patients of the population benchmark (each a "
        f"synthesis and a 10-step plan, wall tables built afresh), one process, median of "
        f"{rounds} rounds.",
        "",
        "| configuration | population (s) | per patient (ms) | ratio | saving |",
        "|---|---|---|---|---|",
    ]
    for name, _, _ in configs:
        t = statistics.median(times[name])
        saving = "" if name == configs[0][0] else f"{100 * (t - base) / base:+.1f} %"
        lines.append(f"| {name} | {t:.2f} | {1e3 * t / count:.1f} | {t / base:.3f} | {saving} |")
    lines += [
        "",
        "saving: the time the kernel's absence adds, as a fraction of the population run "
        "with every kernel (what the kernel saves it). The same plans in every "
        "configuration: " + ("yes." if same else "NO."),
    ]
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
