"""The README's code runs, and its quick start does what it says."""

import os
import re
import subprocess
import sys
from pathlib import Path

from fluidrod.cli import main
from fluidrod.report import REPORT_FILES

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_readme_python_blocks_run():
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert blocks
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})


def test_quick_start_is_two_make_commands():
    block = re.search(r"## Quick start.*?```sh\n(.*?)```", README, flags=re.S).group(1)
    commands = [ln.split("#")[0].strip() for ln in block.splitlines() if ln.strip()]
    assert commands == ["make demo", "make test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci


def test_demo_runs_and_writes_every_file(tmp_path):
    """``make demo`` runs ``fluidrod reproduce``; run that command as the demo does."""
    makefile = (ROOT / "Makefile").read_text()
    assert "fluidrod reproduce --out out/report" in makefile
    venv = ROOT / ".venv"
    out = tmp_path / "report"
    if (venv / ".installed").exists() and Path(sys.prefix).resolve() == venv.resolve():
        # inside the project's own environment: run the real quick-start target
        env = dict(os.environ, MPLBACKEND="Agg")
        subprocess.run(["make", "-s", "demo"], cwd=ROOT, check=True, env=env, capture_output=True)
        out = ROOT / "out" / "report"
    else:
        assert main(["reproduce", "--out", str(out), "-q"]) == 0
    for name in REPORT_FILES:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
    report = (out / "report.md").read_text()
    for name in REPORT_FILES:
        if name.endswith(".png"):
            assert name in report or name.startswith("cochlea"), name
