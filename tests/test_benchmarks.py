"""The benchmark script must not rot: its quick mode runs (nothing is asserted about time)."""

import importlib.util
import sys
from pathlib import Path

import pytest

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
    assert bench.main(["--quick", "--out", str(out)]) == 0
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


def test_trial_benchmark_quick(tmp_path):
    bench = _load("trial.py", "bench_trial")
    out = tmp_path / "trial.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    assert "the same table: yes" in text and "1,000 perturbations" in text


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
