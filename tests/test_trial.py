"""Virtual trials (SPEC §11): robustness of one plan, and many patients on processes or
Dask, reproducible and resumable."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from child_process import sigint_default

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.apps.trial import TrialSpec, read_trial, run_trial
from fluidrod.numerics.curves import PlanarCurve
from fluidrod.planning.stylet import facing_walls
from fluidrod.planning.uncertainty import Perturbations, Uncertainty, plan_robustness


def _table(folder):
    import pyarrow.parquet as pq

    return pq.read_table(folder / "patients.parquet").to_pylist()


# --------------------------------------------------------------------------- one plan
def test_zero_uncertainty_gives_the_nominal_plan(paper_anatomy):
    d = fr.load_design("synth-curved")
    plan = fr.plan_insertion(d, paper_anatomy, rule="centred")
    r = plan_robustness(d, paper_anatomy, plan, uncertainty=Uncertainty(0, 0, 0, 0, 0), count=7)
    assert r.probability_clear == 1.0
    np.testing.assert_array_equal(r.smallest_margin, np.full(7, r.nominal_margin))
    # the nominal evaluation is the plan's, to the walls' table error where far from the
    # required clearance (exact near it)
    assert r.nominal_margin == pytest.approx(plan.min_margin, abs=0.05)
    paper = fr.plan_insertion(d, paper_anatomy)  # pressures on a window's edge: margin ~0
    r = plan_robustness(d, paper_anatomy, paper, uncertainty=Uncertainty(0, 0, 0, 0, 0), count=3)
    assert r.nominal_margin == pytest.approx(paper.min_margin, abs=1e-9)


def _wall_field(weights: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """The documented wall displacement (docs/trial.md): sum over k = 0..3 of the weights
    of cos(k phi) and sin(k phi) (``weights`` (8,), already scaled)."""
    k = np.arange(4)
    return np.cos(np.outer(angle, k)) @ weights[:4] + np.sin(np.outer(angle, k)) @ weights[4:]


@pytest.mark.parametrize(
    "design, anatomy, scale",
    [("synth-straight", "paper-basal-turn", None), (None, "escude-A9.23", 1.0)],
)
def test_robustness_against_a_plain_monte_carlo(design, anatomy, scale):
    """The vectorised evaluation against a plain Monte Carlo written here from the public
    shape function and the documented perturbations, with the walls themselves displaced
    along their own normals (no internals of the uncertainty module; the same
    perturbations): the same decision for every sample and step, margins within 0.01 mm
    at 1:1 (0.002 mm within 0.1 mm of the required clearance). (With the wall field taken
    at the outline point's direction instead of the wall point's, the differences were up
    to 0.59 mm.)"""
    anat0 = fr.get_anatomy(anatomy)
    d = (
        fr.load_design(design)
        if design is not None
        else fr.design_carrier(anat0, kind="curved", scale=scale).design
    )
    plan = fr.plan_insertion(d, anat0, rule="centred", steps=4)
    pert = Perturbations.sample(Uncertainty(), 16, np.random.default_rng(5), plan.scale)
    fast = plan_robustness(d, anat0, plan, perturbations=pert)
    anat = anat0.at_scale(plan.scale)
    centre = np.mean(anat.inner.points, axis=0)  # the cochlea's centre (docs/trial.md)
    # the walls the planner faces (up to a quarter turn past the carrier's reach)
    anat, _ = facing_walls(anat, d.target_offset, plan.stylet_position, d.length)
    extension = d.length
    inner = anat.inner.extended(extension)
    outer = anat.outer.extended(extension)
    a = d.target_offset
    g = d.geometry
    near = []
    for k in range(pert.count):
        walls = []
        for index, (curve, side) in enumerate(((inner, -1.0), (outer, 1.0))):
            # each wall point moved along its normal towards the lumen by the field there
            shift = _wall_field(pert.walls[k, index], np.arctan2(*(curve.points - centre).T[::-1]))
            moved = curve.points + (side * shift)[:, None] * curve.normal()
            walls.append(fr.WallDistance(PlanarCurve.from_points(*moved.T), side))
        # the stylet's tip moved along the inner wall (straight back before its start)
        x0, y0, t0 = inner.at(plan.stylet_position + pert.stylet[k])
        tip = (float(x0 + a * np.sin(t0)), float(y0 - a * np.cos(t0)))
        profile = fr.ConicalProfile(
            g.outer_radius.tip_radius + pert.radius[k],
            g.outer_radius.base_radius + pert.radius[k],
            g.length,
        )
        for i, step in enumerate(plan.steps):
            p = max(step.pressure_exact + pert.pressure[k], 0.0)
            e = float(d.material.modulus(np.array([p]))[0]) * (1 + pert.modulus[k])
            sh = fr.shape(
                replace(g, outer_radius=profile),
                fr.ConstantModulus(e),
                [p],
                step.free_length,
                origin=tip,
                direction=float(t0),
            )
            outline = sh.outline(5)[0]
            margin = min(float(w(outline)[0].min()) for w in walls) - plan.required_clearance
            fast_margin = fast.step_margins[k, i]
            assert (fast_margin >= 0) == (margin >= 0), (k, i, fast_margin, margin)
            near.append((abs(margin) / plan.scale, abs(fast_margin - margin) / plan.scale))
    # (|margin|, |difference|) at 1:1: within 0.01 mm everywhere, 0.002 mm near 0
    near = np.array(near)
    assert near[:, 1].max() < 0.01
    assert np.max(near[near[:, 0] < 0.1, 1], initial=0.0) < 0.002


def test_robustness_is_the_fraction_of_perturbed_insertions_that_stay_clear(paper_anatomy):
    """1,000 perturbations in one vectorised call: the probability is the fraction whose
    every step keeps the required clearance; an independent sample agrees within four
    binomial standard errors; the same generator state gives the same result."""
    d = fr.load_design("synth-curved")
    plan = fr.plan_insertion(d, paper_anatomy, rule="centred")
    r = plan_robustness(d, paper_anatomy, plan, count=1000, rng=3)
    assert r.count == 1000 and r.step_margins.shape == (1000, 10)
    assert r.probability_clear == np.mean(np.all(r.step_margins >= 0.0, axis=1))
    np.testing.assert_array_equal(r.smallest_margin, r.step_margins.min(axis=1))
    other = plan_robustness(d, paper_anatomy, plan, count=1000, rng=4)
    p = 0.5 * (r.probability_clear + other.probability_clear)
    assert 0.05 < p < 0.95  # neither always nor never clear: the estimate is informative
    assert abs(r.probability_clear - other.probability_clear) <= 4 * math.sqrt(
        2 * p * (1 - p) / 1000
    )
    again = plan_robustness(d, paper_anatomy, plan, count=1000, rng=3)
    np.testing.assert_array_equal(r.smallest_margin, again.smallest_margin)


def test_forces_where_perturbations_touch(paper_anatomy):
    """With ``forces``, the contact forces of the first perturbations that touch a wall
    (a margin below minus the required clearance): as many as asked for where that many
    touch, each pushing (a positive force)."""
    d = fr.load_design("synth-curved-a5.7")
    plan = fr.plan_insertion(d, paper_anatomy, rule="centred", steps=3)
    r = plan_robustness(d, paper_anatomy, plan, count=40, rng=2, forces=3)
    touching = np.flatnonzero((r.step_margins + plan.required_clearance < 0.0).any(axis=1))
    assert touching.size >= 1
    assert r.forces_evaluated == min(3, touching.size)
    assert r.max_force is not None and 0.0 < r.max_force < 1.0  # N at 9.5:1


# --------------------------------------------------------------------------- trials
SMALL = TrialSpec(patients=4, perturbations=20, seed=7)


def test_same_table_on_processes_dask_and_any_worker_count(tmp_path):
    one = run_trial(SMALL, tmp_path / "p1", workers=1, progress=False)
    two = run_trial(SMALL, tmp_path / "p2", workers=2, chunk_size=1, progress=False)
    dask = run_trial(
        SMALL, tmp_path / "d2", executor="dask", workers=2, chunk_size=3, progress=False
    )
    reference = _table(tmp_path / "p1")
    assert len(reference) == 4 and all(r["feasible"] for r in reference)
    assert _table(tmp_path / "p2") == reference
    assert _table(tmp_path / "d2") == reference
    assert one["digest"] == two["digest"] == dask["digest"]
    for name in ("summary.json", "manifest.json", "probability_vs_a_value.png"):
        assert (tmp_path / "d2" / name).is_file()
    frame = read_trial(tmp_path / "d2")  # the Parquet table as a DataFrame
    assert frame.to_dict("records") == reference


def test_resume_after_an_interrupt_and_a_truncated_chunk(tmp_path):
    args = ["trial", "--patients", "6", "--perturbations", "10", "--seed", "3"]
    args += ["--workers", "1", "--chunk-size", "1", "-q"]
    # the whole run from the same command line
    assert main([*args, "--out", str(tmp_path / "whole")]) == 0
    reference = _table(tmp_path / "whole")
    folder = tmp_path / "cut"
    args += ["--out", str(folder)]
    proc = subprocess.Popen(
        [sys.executable, "-m", "fluidrod", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, MPLBACKEND="Agg"),
        preexec_fn=sigint_default,
    )
    deadline = time.monotonic() + 120
    # (finished chunks only: a chunk being written is a hidden .chunk-...tmp.parquet)
    while (
        time.monotonic() < deadline and len(list((folder / "chunks").glob("chunk-*.parquet"))) < 2
    ):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert not (folder / "manifest.json").exists()
    done = sorted((folder / "chunks").glob("chunk-*.parquet"))
    assert 2 <= len(done) < 6
    assert not [p for p in (folder / "chunks").iterdir() if p.name.startswith(".")]
    # a chunk file cut short is recomputed
    data = done[0].read_bytes()
    done[0].write_bytes(data[: len(data) // 2])
    assert main(args) == 0
    assert _table(folder) == reference
    assert [r["patient"] for r in reference] == [f"P{i:07d}" for i in range(1, 7)]


def test_trial_cli_and_its_bad_input(tmp_path, capsys):
    out = tmp_path / "t"
    args = ["trial", "--patients", "2", "--perturbations", "5", "--seed", "1", "--out", str(out)]
    assert main([*args, "--json", "-q"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["patients"] == 2 and summary["feasible_fraction"] == 1.0
    assert summary["scale"] == 9.5  # the margins' scale
    # another trial into the same folder: refused, or replaced with --overwrite
    other = ["trial", "--patients", "3", "--perturbations", "5", "--seed", "1", "--out", str(out)]
    assert main([*other, "-q"]) == 2
    assert "another trial" in capsys.readouterr().err
    # --overwrite clears the trial's own chunk files only: a file of the user's stays
    mine = out / "chunks" / "notes.txt"
    mine.write_text("the lab's notes")
    assert main([*other, "--overwrite", "-q"]) == 0
    capsys.readouterr()
    assert mine.read_text() == "the lab's notes"
    # a chunks folder that is a link elsewhere is refused, not followed
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    linked = tmp_path / "linked"
    linked.mkdir()
    (linked / "chunks").symlink_to(elsewhere)
    assert main([*args[:-1], str(linked), "-q"]) == 2  # (args: the first trial's, its --out)
    assert "symbolic link" in capsys.readouterr().err
    assert not any(elsewhere.iterdir())
    bad = [
        (["--a-value", "gamma(1,2)"], "cannot read"),
        (["--a-value", "normal(9,-1)"], "negative SD"),
        (["--a-value", "uniform(10,8)"], "LOW < HIGH"),
        (["--pressure-sd=-1bar"], "SD >= 0"),
        (["--modulus-sd", "lots"], "percentage"),
        (["--executor", "dask", "--scheduler", "tcp://127.0.0.1:1"], "cannot reach"),
    ]
    for extra, message in bad:
        code = main(
            [
                "trial",
                "--patients",
                "2",
                "--perturbations",
                "5",
                "--seed",
                "1",
                "--out",
                str(tmp_path / "b"),
                "-q",
                *extra,
            ]
        )
        err = capsys.readouterr().err
        assert code == 2 and message in err and "Traceback" not in err, (extra, err)
    for extra in (["--patients", "0"], ["--patients", "100000000"]):
        assert (
            main(
                [
                    "trial",
                    *extra,
                    "--perturbations",
                    "5",
                    "--seed",
                    "1",
                    "--out",
                    str(tmp_path / "c"),
                ]
            )
            == 2
        )
    assert (
        main(
            [
                "trial",
                "--patients",
                "2",
                "--perturbations",
                "1000000",
                "--seed",
                "1",
                "--out",
                str(tmp_path / "c"),
            ]
        )
        == 2
    )
    capsys.readouterr()


def test_the_command_lines_default_trial_is_the_apis(tmp_path):
    """The same inputs give one digest from the command line and from the Python API
    (the pressure SD's default once differed in the last bit: 0.1 * BAR against the
    parsed "0.1bar"), so a trial begun from one can be finished from the other."""
    from fluidrod.apps.trial import TrialSpec

    out = tmp_path / "t"
    args = ["trial", "--patients", "2", "--perturbations", "2", "--seed", "0", "-q"]
    assert main([*args, "--out", str(out)]) == 0
    recorded = json.loads((out / "trial.json").read_text())["digest"]
    assert recorded == TrialSpec(patients=2, perturbations=2).digest()


@pytest.mark.parametrize(("k", "n"), [(0, 10), (3, 10), (376, 1000), (1000, 1000), (1, 7)])
def test_wilson_interval_is_scipys(k, n):
    from scipy.stats import binomtest

    from fluidrod.planning.uncertainty import wilson_interval

    expected = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
    lo, hi = wilson_interval(k / n, n)
    assert lo == pytest.approx(expected.low, abs=1e-12)
    assert hi == pytest.approx(expected.high, abs=1e-12)


def test_a_design_reports_how_likely_it_stays_clear(capsys):
    """``fluidrod design`` reports P(every step keeps the clearance) and P(no step touches
    a wall) with 95 % intervals from seeded perturbations: keeping the clearance implies
    touching nothing, each interval holds its estimate, the same seed the same numbers,
    and ``--perturbations 0`` none."""
    from fluidrod.apps.cli import main

    args = ["design", "escude-A9.23", "--steps", "4", "--perturbations", "300", "--json"]
    assert main(args) == 0
    first = json.loads(capsys.readouterr().out)
    assert first["perturbations"] == 300 and first["seed"] == 0
    assert 0.0 <= first["p_clear"] <= first["p_contact_free"] <= 1.0
    for key in ("p_clear", "p_contact_free"):
        lo, hi = first[f"{key}_ci"]
        assert lo <= first[key] <= hi and hi - lo < 0.12
    assert main(args) == 0
    assert json.loads(capsys.readouterr().out)["p_clear"] == first["p_clear"]
    assert main([*args[:-2], "0", "--json"]) == 0
    assert "p_clear" not in json.loads(capsys.readouterr().out)


def test_quiet_dask_trial_prints_nothing_but_its_result(tmp_path):
    """``-q`` silences Dask's logging too (a LocalCluster logs its start and stop), in a
    fresh process as a user runs it, also while another program holds Dask's default
    port 8787 (as another cluster or a parallel test does)."""
    import socket

    out = tmp_path / "q"
    holder = socket.socket()
    try:
        holder.bind(("", 8787))
        holder.listen()
    except OSError:  # (held already: the case itself)
        pass
    args = [
        sys.executable,
        "-m",
        "fluidrod",
        "trial",
        "--patients",
        "2",
        "--perturbations",
        "2",
        "--seed",
        "0",
        "--executor",
        "dask",
        "--workers",
        "1",
        "-q",
        "--out",
        str(out),
    ]
    try:
        done = subprocess.run(args, capture_output=True, text=True, timeout=300)
    finally:
        holder.close()
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip() == "", done.stderr
    assert (out / "patients.parquet").is_file()


def test_a_robust_trial_records_the_nominal_design_beside_it(tmp_path):
    spec = TrialSpec(patients=2, perturbations=40, seed=2, scale=1.0, robust=True)
    run_trial(spec, tmp_path / "r", workers=1, progress=False)
    rows = _table(tmp_path / "r")
    for row in rows:
        assert row["error"] == ""
        assert row["probability_clear"] >= row["nominal_probability_clear"]
        assert row["nominal_offset_mm"] > 0
    # a nominal trial leaves the columns empty, and its inputs' digest has no robust key
    nominal = TrialSpec(patients=2, perturbations=40, seed=2, scale=1.0)
    assert "robust" not in nominal.to_dict() and spec.digest() != nominal.digest()
    run_trial(nominal, tmp_path / "n", workers=1, progress=False)
    assert all(r["nominal_offset_mm"] is None for r in _table(tmp_path / "n"))


def _with_a_dying_worker(tmp_path: Path, executor: str) -> dict:
    """A trial run in a fresh process whose worker dies once mid-chunk (tests/child_process.py)."""
    tests = Path(__file__).resolve().parent
    marker = tmp_path / f"died-once-{executor}"
    env = dict(
        os.environ,
        FLUIDROD_TEST_DIE_ONCE=str(marker),
        PYTHONPATH=os.pathsep.join([str(tests), os.environ.get("PYTHONPATH", "")]),
    )
    code = (
        "import child_process; "
        f"child_process.trial_with_a_dying_worker({str(tmp_path / executor)!r}, {executor!r})"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600, env=env
    )
    assert done.returncode == 0, done.stderr[-2000:]
    assert marker.exists()  # a worker did die
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_trial_survives_a_lost_worker(tmp_path):
    """A worker process that dies (the first to start chunk 1 exits at once, as a killed or
    out-of-memory worker does) breaks the pool; the chunks left run on a new one and the
    table is the uninterrupted trial's, bit for bit."""
    spec = TrialSpec(patients=6, perturbations=5, seed=4)
    whole = run_trial(spec, tmp_path / "whole", workers=2, chunk_size=2, progress=False)
    lost = _with_a_dying_worker(tmp_path, "processes")
    assert lost["digest"] == whole["digest"]
    assert whole["retried_chunks"] == 0 and lost["retried"] >= 1
    assert _table(tmp_path / "processes") == _table(tmp_path / "whole")


def test_a_dask_trial_survives_a_killed_worker(tmp_path):
    """A Dask worker that dies mid-chunk (its process exits without a word) does not
    change the result: the scheduler runs its chunk again elsewhere (each chunk is
    written whole or not at all) and the table is the undisturbed one's, bit for bit."""
    pytest.importorskip("distributed")
    spec = TrialSpec(patients=6, perturbations=5, seed=4)
    whole = run_trial(spec, tmp_path / "whole", workers=2, chunk_size=2, progress=False)
    killed = _with_a_dying_worker(tmp_path, "dask")
    assert killed["digest"] == whole["digest"]
    assert _table(tmp_path / "dask") == _table(tmp_path / "whole")
