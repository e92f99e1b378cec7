"""fluidrod benchmarks: medians of repeated runs, each against a peer measured in the same run.

Run:  python benchmarks/run.py --out benchmarks/results.md      (make bench)
      python benchmarks/run.py --quick                           (a smoke run, as the tests do)

Workloads
1. one static shape at one pressure: fluidrod's quadrature vs an adaptive ODE solve
   (scipy solve_ivp, RK45) of the same equations at the same accuracy;
2. a 10-step insertion plan (both procedures) for paper-curved: fluidrod vs a direct
   implementation (one pressure at a time, exact polyline distances);
3. a synthesis (exact profile + least-squares and shape-optimal cones): vs the exact
   profile alone;
4. a pressure sweep of 121 pressures x 10 free lengths: vectorised vs one call per pressure;
5. a population run: virtual patients from Escudé's A-value distribution, a synthesis and
   a 10-step plan each, on 2 processes (throughput, projection to 10,000, peak memory);
   5b. the same with each carrier designed for insertability (fluidrod design);
6. designing one patient's carrier (the offset search) against one synthesis and plan;
(the command line and the Python API run the same code: one path)
7. one contact equilibrium; 8. a 10-step least-force plan.
Plus the resolution study of the insertion planner (clearance error against tolerance)
and the study of its wall-distance table (error bound, cost, identical plans).
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import fluidrod as fr
from fluidrod.design.synthesis import exact_radius
from fluidrod.numerics.curves import WallDistance
from fluidrod.planning.walls import WallTables
from fluidrod.units import BAR


def median_time(func: Callable[[], object], repeat: int) -> float:
    func()  # warm up (caches, imports)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def ode_shape(design: fr.Design, pressure: float, rtol: float) -> np.ndarray:
    g = design.geometry
    e = float(design.material.modulus(np.array([pressure]))[0])

    def rhs(s, y):
        r = g.radius(s)
        k = g.intrinsic_curvature.curvature(s) + g.fibre_side * pressure / e * (
            4
            * g.fibre_offset
            * g.cavity_radius**2
            / (r**4 - g.cavity_radius**4 + 4 * g.fibre_offset**2 * (r**2 - g.cavity_radius**2))
        )
        return [k, np.cos(y[0]), np.sin(y[0])]

    sol = solve_ivp(rhs, (0.0, g.length), [0.0, 0.0, 0.0], rtol=rtol, atol=rtol * g.length)
    return sol.y[1:, -1]


def direct_plan(design: fr.Design, anatomy: fr.Anatomy) -> list[float | None]:
    """The insertion plan's paper procedure, written plainly: one pressure at a time."""
    anat = anatomy.at_scale(design.scale)
    a = design.target_offset
    inner = WallDistance(anat.inner.extended(design.length), -1.0)
    outer = WallDistance(anat.outer.extended(design.length), 1.0)
    req = 0.01 * design.length
    grid = np.arange(121) * 0.05 * BAR
    out: list[float | None] = []
    for i in range(10):
        lf = design.length * (i + 1) / 10
        chosen = None
        for p in grid:
            sh = fr.shape(
                design.geometry, design.material, [p], lf, tolerance=1e-4, origin=(0.0, -a)
            )
            outline = sh.outline()[0]
            ok = inner(outline)[0].min() >= req and outer(outline)[0].min() >= req
            if ok and design.kind == "curved":
                chosen = p
                break
            if ok:
                chosen = p
            elif chosen is not None:
                break
        out.append(chosen)
    return out


def population_patient(a_value: float) -> tuple[fr.Anatomy, fr.SynthesisResult]:
    """A virtual patient's anatomy (Escudé, A-value ``a_value`` mm, 300°) and the curved
    carrier synthesised for it at 9.5:1 with the paper's inputs."""
    anatomy, length = population_anatomy(a_value)
    scale = 9.5
    result = fr.synthesize(
        anatomy,
        kind="curved",
        pressure=6 * BAR,
        cavity_radius=0.95,
        fibre_offset=1.65,
        offset=5.7,
        material=fr.ConstantModulus(0.826),
        length=length,
        scale=scale,
    )
    return anatomy, result


def population_anatomy(a_value: float) -> tuple[fr.Anatomy, float]:
    """A virtual patient's anatomy (Escudé, 300°) and the carrier length at 9.5:1 (mm)."""
    anatomy = fr.escude_anatomy(a_value, turn=np.radians(300.0))
    return anatomy, min(126.0, 0.9 * anatomy.inner.length * 9.5)


def a_value_of(seed: int) -> float:
    """A patient's A-value (mm): Escudé's N(9.23, 0.53) truncated to 7.9-10.8 mm."""
    from fluidrod.anatomy.cochlea import ESCUDE_A_MEAN_SD, ESCUDE_A_RANGE

    rng = np.random.default_rng(seed)
    mean, sd = ESCUDE_A_MEAN_SD
    return float(np.clip(rng.normal(mean, sd), *ESCUDE_A_RANGE))


def one_patient(seed: int) -> tuple[float, int]:
    """Synthesis and insertion plan for one virtual patient; returns (seconds, feasible steps)."""
    t0 = time.perf_counter()
    anatomy, result = population_patient(a_value_of(seed))
    plan = fr.plan_insertion(result.cone, anatomy, steps=10)
    feasible = sum(s.window is not None for s in plan.steps)
    return time.perf_counter() - t0, feasible


def designed_population(count: int, workers: int) -> dict:
    """The population with each carrier designed for insertability: a trial without
    perturbations (fluidrod.apps.trial, the same code path as ``fluidrod trial``)."""
    import tempfile

    import pyarrow.parquet as pq

    from fluidrod.apps.trial import TrialSpec, run_trial

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = run_trial(
            TrialSpec(patients=count, perturbations=0, seed=0),
            tmp,
            workers=workers,
            progress=False,
        )
        wall = time.perf_counter() - t0
        rows = pq.read_table(f"{tmp}/patients.parquet").to_pylist()
    margins = np.array([r["min_margin_mm"] for r in rows])
    return {
        "designed": True,
        "count": count,
        "workers": workers,
        "wall": wall,
        "median_patient": summary["mean_seconds_per_patient_this_run"],
        "projected_10000": 10_000 * wall / count,
        "feasible_steps_mean": float(np.mean([r["feasible_steps"] for r in rows])),
        "all_steps_fraction": float(np.mean([r["feasible_steps"] == 10 for r in rows])),
        "margin_percentiles_mm": [float(v) for v in np.percentile(margins, [0, 5, 50, 95, 100])],
        "offset_range_mm": [min(r["offset_mm"] for r in rows), max(r["offset_mm"] for r in rows)],
        "a_value_range_mm": [
            min(r["a_value_mm"] for r in rows),
            max(r["a_value_mm"] for r in rows),
        ],
    }


def population(count: int, workers: int) -> dict:
    """A population run over ``workers`` processes (Escudé's A-value distribution); each
    patient's carrier synthesised with the paper's a = 5.7 mm."""
    import multiprocessing as mp
    import resource

    work = one_patient
    work(0)  # the imports and first-call set-up before the workers fork
    t0 = time.perf_counter()
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    with mp.get_context(method).Pool(workers) as pool:
        # chunks of at most 50 patients, so that neither process idles at the end
        # (with a quarter of a process's share per chunk, one idled for 2.7 s)
        chunk = max(1, min(50, count // (4 * workers)))
        out = pool.map(work, range(count), chunksize=chunk)
    wall = time.perf_counter() - t0
    per = [o[0] for o in out]
    peak_mb = (
        resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        + resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    ) / 1024
    return {
        "designed": False,
        "count": count,
        "workers": workers,
        "wall": wall,
        "median_patient": statistics.median(per),
        "throughput": count / wall,
        "projected_10000": 10_000 * wall / count,
        "peak_mb": peak_mb,
        "feasible_steps_mean": float(np.mean([o[1] for o in out])),
    }


def run(quick: bool, repeat: int) -> list[dict]:
    rows = []
    paper = fr.load_design("paper-curved")
    anatomy = fr.get_anatomy("paper-basal-turn")
    p6 = 6 * BAR
    ref_tip = fr.shape(paper.geometry, paper.material, [p6], tolerance=1e-10).tip[0]

    # 1. one static shape
    tip_fr = fr.shape(paper.geometry, paper.material, [p6], tolerance=1e-6).tip[0]
    err_fr = float(np.linalg.norm(tip_fr - ref_tip))
    rtol = 1e-6
    while True:
        tip_ode = ode_shape(paper, p6, rtol)
        if np.linalg.norm(tip_ode - ref_tip) <= err_fr or rtol < 1e-12:
            break
        rtol /= 10
    t_fr = median_time(
        lambda: fr.shape(paper.geometry, paper.material, [p6], tolerance=1e-6), repeat
    )
    t_ode = median_time(lambda: ode_shape(paper, p6, rtol), max(1, repeat // 4))
    rows.append(
        dict(
            workload="1. one shape at 6 bar (paper-curved)",
            fluidrod=t_fr,
            peer=t_ode,
            peer_name=f"solve_ivp RK45 rtol={rtol:g}",
            note=f"tip error {err_fr:.1e} mm vs {np.linalg.norm(tip_ode - ref_tip):.1e} mm",
        )
    )
    if not quick:
        try:
            from pyelastica_model import elastica_shape
        except ImportError:  # pragma: no cover
            elastica_shape = None
        if elastica_shape is not None:
            el = elastica_shape(paper, p6, elements=40)
            el = elastica_shape(paper, p6, elements=40)  # after PyElastica's compilation
            tol = 1e-2  # fluidrod's coarsest setting is still far more accurate
            t_fr2 = median_time(
                lambda: fr.shape(paper.geometry, paper.material, [p6], tolerance=tol), repeat
            )
            err2 = float(
                np.linalg.norm(
                    fr.shape(paper.geometry, paper.material, [p6], tolerance=tol).tip[0] - ref_tip
                )
            )
            rows.append(
                dict(
                    workload="1b. one shape at 6 bar vs PyElastica (40 elements)",
                    fluidrod=t_fr2,
                    peer=el.wall_time,
                    peer_name="PyElastica, damped to rest",
                    note=f"fluidrod tip error {err2:.1e} mm; PyElastica max distance "
                    f"{el.max_distance:.2f} mm ({el.max_distance_percent:.2f} % of L)",
                )
            )
    # 2. the insertion plan
    tables = WallTables()  # warm: the walls' tables built once, as for a patient's plans
    t_plan = median_time(lambda: fr.plan_insertion(paper, anatomy, tables=tables), repeat)
    t_direct = median_time(lambda: direct_plan(paper, anatomy), 1) if not quick else float("nan")
    rows.append(
        dict(
            workload="2. 10-step insertion plan, both procedures (paper-curved)",
            fluidrod=t_plan,
            peer=t_direct,
            peer_name="paper procedure only, one pressure at a time, exact distances",
            note="warm: the wall distance field is built once per anatomy and scale "
            f"(target: under 50 ms: {'met' if t_plan < 0.05 else 'NOT met'})",
        )
    )
    # 3. synthesis
    inputs = dict(
        kind="curved",
        pressure=p6,
        cavity_radius=0.95,
        fibre_offset=1.65,
        offset=5.7,
        material=fr.ConstantModulus(0.826),
        length=126.0,
        scale=9.5,
    )
    t_syn = median_time(lambda: fr.synthesize(anatomy, **inputs), max(1, repeat // 2))
    target = anatomy.at_scale(9.5).target_curvature(5.7)
    s = np.linspace(0, 126, 401)
    t_exact = median_time(lambda: exact_radius(target.curvature(s), 0.95, 1.65, p6, 0.826), repeat)
    rows.append(
        dict(
            workload="3. synthesis: exact profile + both cones",
            fluidrod=t_syn,
            peer=t_exact,
            peer_name="exact profile (Eq. 6) alone",
            note="",
        )
    )
    # 6. design one patient (fit excluded), against one synthesis and plan at a fixed a
    from fluidrod.design.designer import design_carrier

    patient, patient_length = population_anatomy(9.23)
    designed = design_carrier(patient, kind="curved", length=patient_length)

    def fixed_offset():
        result = fr.synthesize(patient, **{**inputs, "length": patient_length})
        return fr.plan_insertion(result.best_cone, patient, rule="centred")

    rows.append(
        dict(
            workload="6. design one patient: the offset for insertability (escude-A9.23, "
            "300°, curved)",
            fluidrod=median_time(
                lambda: design_carrier(patient, kind="curved", length=patient_length),
                max(1, repeat // 2),
            ),
            peer=median_time(fixed_offset, max(1, repeat // 2)),
            peer_name="one synthesis and centred plan at a fixed offset",
            note=f"{len(designed.evaluations)} offsets evaluated; a = {designed.offset:.3g} mm, "
            f"smallest margin {designed.min_margin:.3g} mm",
        )
    )
    rows[-1]["note"] += (
        f" (target: under 100 ms: {'met' if rows[-1]['fluidrod'] < 0.1 else 'NOT met'})"
    )
    # 7. contact: one equilibrium, and a 10-step least-force plan
    from fluidrod.planning.contact import carrier_contact

    a57 = fr.load_design("synth-curved-a5.7")
    one = carrier_contact(a57, anatomy, 63.0, 0.0)
    rows.append(
        dict(
            workload="7. one contact equilibrium (synth-curved-a5.7, Lf = 63 mm, 0 bar)",
            fluidrod=median_time(
                lambda: carrier_contact(a57, anatomy, 63.0, 0.0, tables=tables), repeat
            ),
            peer=median_time(lambda: fr.shape(a57.geometry, a57.material, [0.0], 63.0), repeat),
            peer_name="the contact-free shape (fr.shape)",
            note=f"{len(one.contacts)} contact, {one.normal_force:.3g} N, "
            f"{one.iterations} iterations (target: under 5 ms)",
        )
    )
    weak = fr.plan_insertion(a57, anatomy, contact=True, max_pressure=0.1)
    rows.append(
        dict(
            workload="8. 10-step least-force plan (synth-curved-a5.7, pump limit 1 bar)",
            fluidrod=median_time(
                lambda: fr.plan_insertion(
                    a57, anatomy, contact=True, max_pressure=0.1, tables=tables
                ),
                max(1, repeat // 4),
            ),
            peer=median_time(
                lambda: fr.plan_insertion(a57, anatomy, max_pressure=0.1, tables=tables), repeat
            ),
            peer_name="the same plan without contact",
            note=f"largest force {max(s.max_contact_force for s in weak.steps):.3g} N "
            "(target: under 200 ms)",
        )
    )
    # 4. sweep
    pressures = np.linspace(0, p6, 121)
    lfs = np.linspace(12.6, 126, 10)

    def sweep():
        return [
            fr.shape(paper.geometry, paper.material, pressures, lf, tolerance=1e-6) for lf in lfs
        ]

    def sweep_loop():
        return [
            fr.shape(paper.geometry, paper.material, [p], lf, tolerance=1e-6)
            for lf in lfs
            for p in pressures
        ]

    rows.append(
        dict(
            workload="4. sweep 121 pressures x 10 free lengths",
            fluidrod=median_time(sweep, max(1, repeat // 2)),
            peer=median_time(sweep_loop, 1),
            peer_name="one call per pressure",
            note="tolerance 1e-6 of Lf",
        )
    )
    return rows


def resolution_study(quick: bool) -> list[tuple[float, int, float]]:
    """Clearance error against the quadrature tolerance, at fixed pressures and free lengths.

    For each tolerance: the exact clearances (to the wall polylines) of paper-curved at
    0, 1, 3 and 6 bar and 10 free lengths, against tolerance 1e-9.
    """
    paper = fr.load_design("paper-curved")
    anat = fr.get_anatomy("paper-basal-turn").at_scale(paper.scale)
    origin = (0.0, -paper.target_offset)
    walls = [
        WallDistance(anat.inner.extended(paper.length), -1.0),
        WallDistance(anat.outer.extended(paper.length), 1.0),
    ]
    pressures = np.array([0.0, 1.0, 3.0, 6.0]) * BAR
    lfs = paper.length * np.arange(1, 11) / 10

    def clearances(tol: float) -> np.ndarray:
        values = []
        for lf in lfs:
            outline = fr.shape(
                paper.geometry, paper.material, pressures, lf, tolerance=tol, origin=origin
            ).outline()
            values += [exact(outline)[0].min(axis=1) for exact in walls]
        return np.array(values)

    ref = clearances(1e-9)
    out = []
    for tol in (1e-3, 1e-4) if quick else (1e-2, 3e-3, 1e-3, 3e-4, 1e-4, 1e-5):
        n = fr.model.rod.resolution(paper.geometry, paper.material, [0, 6 * BAR], paper.length, tol)
        err = 100 * float(np.max(np.abs(clearances(tol) - ref))) / paper.length
        out.append((tol, n, err))
    return out


def table_study(quick: bool) -> list[tuple[float, float, float, float, bool]]:
    """The wall-distance table's spacing: its measured error, the cost of a first plan
    (table built) and whether the plan is the one with the finest table."""
    from fluidrod.planning import insertion

    paper = fr.load_design("paper-curved")
    anatomy = fr.get_anatomy("paper-basal-turn")
    spacings = (1 / 400, 1 / 80) if quick else (1 / 400, 1 / 200, 1 / 100, 1 / 80, 1 / 50)
    out, reference = [], None
    for spacing in spacings:
        times = []
        for _ in range(1 if quick else 3):
            t0 = time.perf_counter()
            plan = fr.plan_insertion(paper, anatomy, field_spacing=spacing)  # its own tables
            times.append(time.perf_counter() - t0)
        (inner, outer), *_ = insertion.plan_walls(paper, anatomy, plan)
        key = [(s.pressure_grid, s.window) for s in plan.steps]
        reference = key if reference is None else reference
        out.append(
            (
                spacing,
                100 * inner.table_error / paper.length,
                100 * outer.table_error / paper.length,
                statistics.median(times),
                key == reference,
            )
        )
    return out


def markdown(rows: list[dict], study, tables, quick: bool, pop: list[dict] | None = None) -> str:
    lines = [
        "# fluidrod benchmarks",
        "",
        f"`python benchmarks/run.py{' --quick' if quick else ''}` on {platform.processor() or platform.machine()}, "
        f"Python {platform.python_version()}, numpy {np.__version__}; one core; medians.",
        "",
        "| workload | fluidrod (ms) | peer | peer (ms) | peer / fluidrod | note |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        ratio = r["peer"] / r["fluidrod"] if np.isfinite(r["peer"]) else float("nan")
        lines.append(
            f"| {r['workload']} | {1e3 * r['fluidrod']:.3g} | {r['peer_name']} | "
            f"{1e3 * r['peer']:.3g} | {ratio:.3g} | {r['note']} |"
        )
    if pop is not None:
        designed_runs = [r for r in pop if r.get("designed")]
        pop = [r for r in pop if not r.get("designed")]
        (main_run,) = pop
        lines += [
            "",
            f"5. Population run: {main_run['count']} virtual patients (Escudé A-value "
            "N(9.23, 0.53) mm truncated to 7.9-10.8 mm; a curved carrier synthesised at 9.5:1 "
            "with the paper's inputs and a 10-step insertion plan each) on "
            f"{main_run['workers']} processes: {main_run['wall']:.1f} s, "
            f"{main_run['throughput']:.2f} patients/s, median "
            f"{1e3 * main_run['median_patient']:.0f} ms per patient; projected for 10,000: "
            f"{main_run['projected_10000']:.0f} s (no single-machine target: a population of "
            "that size is a scale-out job, `fluidrod trial --executor dask`; the former 60 s "
            "target was met only with compiled kernels, docs/kernels.md); peak resident memory "
            f"{main_run['peak_mb']:.0f} MB (sum of the processes' maxima); mean feasible "
            f"steps {main_run['feasible_steps_mean']:.1f}/10.",
        ]
        for d in designed_runs:
            low, p5, med, p95, high = d["margin_percentiles_mm"]
            lines.append(
                f"\n5b. The same population with each carrier designed for insertability "
                f"(fluidrod design: the offset with the largest smallest margin; shape-optimal "
                f"cone; run as a trial without perturbations, fluidrod.apps.trial): {d['count']} patients (A = {d['a_value_range_mm'][0]:.2f}-"
                f"{d['a_value_range_mm'][1]:.2f} mm) on {d['workers']} processes: "
                f"{d['wall']:.1f} s, mean {1e3 * d['median_patient']:.0f} ms per patient, "
                f"projected for 10,000: {d['projected_10000']:.0f} s (no target: a "
                "population of that size is a scale-out job, `fluidrod trial --executor dask`); "
                f"{100 * d['all_steps_fraction']:.1f} % insertable at every step (mean "
                f"feasible steps {d['feasible_steps_mean']:.2f}/10); smallest margin (mm) "
                f"min {low:.2f}, 5 % {p5:.2f}, median {med:.2f}, 95 % {p95:.2f}, max "
                f"{high:.2f}; offsets {d['offset_range_mm'][0]:.2f}-"
                f"{d['offset_range_mm'][1]:.2f} mm."
            )
    lines += [
        "",
        "Resolution study of the insertion planner: exact clearances of paper-curved at "
        "0, 1, 3, 6 bar and 10 free lengths against tolerance 1e-9. "
        "The planner's default tolerance is 3e-4.",
        "",
        "| tolerance | intervals (full length) | max clearance error (% of L) |",
        "|---|---|---|",
    ]
    for tol, n, cerr in study:
        lines.append(f"| {tol:g} | {n} | {cerr:.2e} |")
    lines += [
        "",
        "The wall-distance table the pressure scan reads (paper-curved): its error bound "
        "(twice the largest error measured at cell centres within the band), the time of a "
        "first plan, which builds it, and whether the plan (grid "
        "pressures and windows) is "
        "identical to the one with the finest table. Values within the error bound of the "
        "required clearance, window edges and reported clearances are computed exactly, "
        "so the spacing changes the time, not the plan. The default is L/80.",
        "",
        "| spacing | inner wall error bound (% of L) | outer wall error bound (% of L) | "
        "first plan (ms) | same plan |",
        "|---|---|---|---|---|",
    ]
    for spacing, e_in, e_out, t_first, same in tables:
        lines.append(
            f"| L/{1 / spacing:.0f} | {e_in:.2e} | {e_out:.2e} | {1e3 * t_first:.0f} | "
            f"{'yes' if same else 'NO'} |"
        )
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="few repeats, no slow peers")
    parser.add_argument("--repeat", type=int, default=None)
    parser.add_argument("--out", type=Path, help="write the Markdown table here")
    parser.add_argument(
        "--population",
        type=int,
        default=None,
        help="virtual patients in the population run (default 200; quick 4)",
    )
    parser.add_argument(
        "--designed",
        type=int,
        default=None,
        help="virtual patients in the population run with designed carriers (default 200; quick 4)",
    )
    args = parser.parse_args(argv)
    repeat = args.repeat or (2 if args.quick else 21)
    rows = run(args.quick, repeat)
    count = args.population or (4 if args.quick else 200)
    pop = [population(count, workers=2)]
    designed_count = args.designed or (4 if args.quick else 200)
    pop.append(designed_population(designed_count, workers=2))
    text = markdown(rows, resolution_study(args.quick), table_study(args.quick), args.quick, pop)
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
