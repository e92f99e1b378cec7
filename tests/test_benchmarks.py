"""The benchmark script must not rot: its quick mode runs (nothing is asserted about time)."""

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_benchmarks_quick(tmp_path):
    spec = importlib.util.spec_from_file_location("bench", ROOT / "benchmarks" / "run.py")
    bench = importlib.util.module_from_spec(spec)
    sys.modules["bench"] = bench  # the population run's worker processes import it by name
    spec.loader.exec_module(bench)
    out = tmp_path / "results.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    assert "10-step insertion plan" in text and "Resolution study" in text
    # the resolution study reports a clearance error that shrinks with the tolerance
    rows = [ln for ln in text.splitlines() if ln.startswith("| 0.00")]
    errors = [float(r.split("|")[3]) for r in rows]
    assert errors[-1] < errors[0]


def test_calibration_benchmark_quick(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "bench_calibration", ROOT / "benchmarks" / "calibration.py"
    )
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    out = tmp_path / "calibration.md"
    assert bench.main(["--quick", "--out", str(out)]) == 0
    text = out.read_text()
    assert "symmetric solve" in text and "tiny" in text
    # the symmetric solve agrees with the general one
    row = next(ln for ln in text.splitlines() if ln.startswith("| fluidrod symmetric"))
    assert float(row.split("|")[4]) < 1e-6
