"""Benchmarks of the virtual trials (fluidrod.planning.uncertainty, fluidrod.apps.trial).

Run:  python benchmarks/trial.py --out benchmarks/trial.md      (200 patients x 100)
      python benchmarks/trial.py --quick                         (a smoke run)

1. The robustness of one 10-step plan under 1,000 perturbations (one core), against the
   evaluation of the nominal plan alone.
2. A trial (designed carriers, centred plans, K perturbations each) on 2 local processes
   and on a Dask LocalCluster of 2 workers, in the same run: the time, patients per
   second, Dask's overhead against local processes, and the projection to 10,000.
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import fluidrod as fr
from fluidrod.apps.trial import TrialSpec, run_trial
from fluidrod.planning.uncertainty import plan_robustness


def median_time(func, repeat: int) -> float:
    func()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--patients", type=int, default=None)
    parser.add_argument("--perturbations", type=int, default=100)
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    patients = args.patients or (4 if args.quick else 200)
    k = 10 if args.quick else args.perturbations
    anatomy = fr.get_anatomy("paper-basal-turn")
    design = fr.load_design("synth-curved")
    plan = fr.plan_insertion(design, anatomy, rule="centred")
    repeat = 2 if args.quick else 7
    t_robust = median_time(lambda: plan_robustness(design, anatomy, plan, count=1000), repeat)
    t_nominal = median_time(lambda: plan_robustness(design, anatomy, plan, count=1), repeat)
    robust = plan_robustness(design, anatomy, plan, count=1000)
    rows = []
    spec = TrialSpec(patients=patients, perturbations=k, seed=1)
    tables = {}
    for executor in ("processes", "dask"):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            summary = run_trial(spec, tmp, executor=executor, workers=2, progress=False)
            wall = time.perf_counter() - t0
            import pyarrow.parquet as pq

            tables[executor] = pq.read_table(f"{tmp}/patients.parquet").to_pylist()
        rows.append((executor, wall, summary))
    same = tables["processes"] == tables["dask"]
    by = {name: (wall, summary) for name, wall, summary in rows}
    lines = [
        "# fluidrod trial benchmarks",
        "",
        f"`python benchmarks/trial.py{' --quick' if args.quick else ''}` on "
        f"{platform.processor() or platform.machine()}, Python {platform.python_version()}, "
        f"numpy {np.__version__}.",
        "",
        f"1. Robustness of synth-curved's centred 10-step plan under 1,000 perturbations (one "
        f"core): {1e3 * t_robust:.0f} ms (median of {repeat}; target under 1 s); the nominal "
        f"plan alone {1e3 * t_nominal:.1f} ms. {100 * robust.probability_clear:.1f} % of the "
        f"perturbations keep every step clear; the smallest margin's median "
        f"{robust.margin_percentiles()[2]:.2f} mm (nominal {robust.nominal_margin:.2f} mm).",
        "",
        f"2. A trial of {patients} patients (Escudé A-values N(9.23, 0.53) mm, 300°, curved "
        f"carriers designed at 9.5:1, centred plans) x {k} perturbations, 2 workers:",
        "",
        "| executor | wall (s) | patients/s | projected 10,000 x "
        f"{k} (s) | mean probability clear |",
        "|---|---|---|---|---|",
    ]
    for name, wall, summary in rows:
        lines.append(
            f"| {name} | {wall:.1f} | {patients / wall:.2f} | {10_000 * wall / patients:.0f} | "
            f"{summary['probability_clear']['mean']:.3f} |"
        )
    overhead = by["dask"][0] / by["processes"][0]
    lines += [
        "",
        f"Dask (LocalCluster) against local processes: {overhead:.2f} times the time "
        f"(goal: within 1.15); the same table: {'yes' if same else 'NO'}. The wall times "
        "include starting the workers (and, for Dask, the cluster), which a 10,000-patient "
        "run amortises.",
    ]
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
