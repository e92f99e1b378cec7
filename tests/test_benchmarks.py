"""The benchmark script must not rot: its quick mode runs (nothing is asserted about time)."""

import importlib.util
import sys
from pathlib import Path

import pytest

from fluidrod.numerics import kernels

ROOT = Path(__file__).resolve().parents[1]


def _load(script: str, name: str):
    """A benchmark script (benchmarks/``script``) as the module ``name``."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / script)
    bench = importlib.util.module_from_spec(spec)
    sys.modules[name] = bench  # the population run's worker processes import it by name
    spec.loader.exec_module(bench)
    return bench


def _bench():
    return _load("run.py", "bench")


def test_benchmarks_quick(tmp_path):
    bench = _bench()
    out = tmp_path / "results.md"
    before = kernels.numba_in_use()
    assert bench.main(["--quick", "--out", str(out)]) == 0
    # the population run's NumPy baseline leaves the kernels as they were (the studies
    # after it are timed with them)
    assert kernels.numba_in_use() == before
    text = out.read_text()
    assert "10-step insertion plan" in text and "Resolution study" in text
    # the resolution study reports a clearance error that shrinks with the tolerance
    rows = [ln for ln in text.splitlines() if ln.startswith("| 0.00")]
    errors = [float(r.split("|")[3]) for r in rows]
    assert errors[-1] < errors[0]


@pytest.mark.slow
def test_calibration_benchmark_quick(tmp_path):
    bench = _load("calibration.py", "bench_calibration")
    out = tmp_path / "calibration.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    assert "symmetric solve" in text and "tiny" in text
    # the symmetric solve agrees with the general one
    row = next(ln for ln in text.splitlines() if ln.startswith("| fluidrod symmetric"))
    assert float(row.split("|")[4]) < 1e-6


@pytest.mark.parametrize("a_value", [7.9, 9.23, 10.8])
def test_population_plans_are_the_same_with_either_kernels(a_value, plans_with_either_kernels):
    """The population benchmark's patients (from the smallest to the largest A-value):
    the numba kernels' plan, with its pressure scan inferring most rows, is the NumPy
    kernels' full scan to the last bit."""
    anatomy, result = _bench().population_patient(a_value)
    plans = plans_with_either_kernels(result.cone, anatomy, steps=10)
    assert any(s.window is not None for s in plans[0].steps)
    for a, b in zip(plans[0].steps, plans[1].steps, strict=True):
        assert (a.pressure_grid, a.window, a.windows, a.window_reason) == (
            b.pressure_grid,
            b.window,
            b.windows,
            b.window_reason,
        )
        assert (a.inner, a.outer, a.inner_at_grid, a.outer_at_grid) == (
            b.inner,
            b.outer,
            b.inner_at_grid,
            b.outer_at_grid,
        )


def test_trial_benchmark_quick(tmp_path):
    bench = _load("trial.py", "bench_trial")
    out = tmp_path / "trial.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    assert "the same table: yes" in text and "1,000 perturbations" in text


def test_kernels_benchmark_quick(tmp_path):
    """The fused kernels' savings: every configuration runs and gives the same plans."""
    bench = _load("kernels.py", "bench_kernels")
    out = tmp_path / "kernels.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    # the population's plans bit for bit; the designed ones at least to the tolerance
    assert "The same results in every configuration, bit for bit: yes." in text
    assert "NO." not in text
    assert kernels.numba_in_use()  # restored
    for name in kernels.FUSED_KERNELS:
        assert f"| without {name} |" in text


def test_robust_design_benchmark_quick(tmp_path):
    bench = _load("robust_design.py", "bench_robust")
    out = tmp_path / "robust.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    rows = [ln for ln in text.splitlines() if ln.startswith("| escude-A9.23")]
    assert len(rows) == 2
    # the robust design's P(clear) is at least the nominal one's (same perturbations)
    for row in rows:
        cells = [c.strip() for c in row.split("|")]
        assert float(cells[6].split()[0]) >= float(cells[4])
