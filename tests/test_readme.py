"""The README's code runs, and its quick start does what it says."""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from fluidrod.apps.cli import main
from fluidrod.apps.report import REPORT_FILES

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_readme_python_blocks_run(tmp_path, monkeypatch):
    """One after the other in one namespace, as a reader runs them (files in tmp)."""
    monkeypatch.chdir(tmp_path)
    blocks = re.findall(r"```python\n(.*?)```", README, flags=re.S)
    assert len(blocks) >= 2
    namespace: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), namespace)
    assert (tmp_path / "paper-curved.svg").read_bytes().startswith(b"<?xml")


def test_quick_start_is_two_make_commands():
    block = re.search(r"## Quick start.*?```sh\n(.*?)```", README, flags=re.S).group(1)
    commands = [ln.split("#")[0].strip() for ln in block.splitlines() if ln.strip()]
    assert commands == ["make demo", "make test"]
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in ci


@pytest.mark.slow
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


def test_readme_patient_workflow_runs(tmp_path, monkeypatch):
    """The README's patient workflow (CT points to moulds), command by command."""
    import shlex

    block = re.search(r"A patient, from CT points to moulds.*?```sh\n(.*?)```", README, flags=re.S)
    commands = [ln.strip() for ln in block.group(1).splitlines() if ln.strip()]
    assert [c.split()[:2] for c in commands] == [
        ["fluidrod", "cochlea"],
        ["fluidrod", "design"],
        ["fluidrod", "insert"],
        ["fluidrod", "schedule"],
        ["fluidrod", "export"],
    ]
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    for command in commands:
        assert main(shlex.split(command)[1:]) == 0, command
    assert (tmp_path / "out" / "patient.toml").is_file()
    assert (tmp_path / "out" / "patient-carrier" / "manifest.json").is_file()
    assert (tmp_path / "out" / "patient-moulds" / "carrier.stl").stat().st_size > 1000
    assert (tmp_path / "out" / "patient-carrier" / "or-plan.pdf").read_bytes()[:4] == b"%PDF"
    assert (tmp_path / "out" / "patient-carrier" / "patient.html").is_file()


def test_readme_3d_workflow_runs(tmp_path, monkeypatch, capsys):
    """The README's 3D workflow (the mean scala tympani to a 3D-checked design)."""
    import json
    import shlex

    block = re.search(r"A real cochlea in 3D.*?```sh\n(.*?)```", README, flags=re.S)
    commands = [ln.strip() for ln in block.group(1).splitlines() if ln.strip()]
    assert [c.split()[:2] for c in commands] == [
        ["fluidrod", "cochlea"],
        ["fluidrod", "design"],
        ["fluidrod", "insert"],
    ]
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    monkeypatch.chdir(tmp_path)
    for command in commands:
        assert main(shlex.split(command)[1:]) == 0, command
    capsys.readouterr()
    assert (tmp_path / "out" / "mean.lumen.npz").is_file()
    assert (tmp_path / "out" / "mean-stl" / "step-10.stl").is_file()
    plan = json.loads((tmp_path / "out" / "mean-carrier" / "plan.json").read_text())
    # what the README says: clear in 3D, about 0.16 mm at 1:1, and the roof or floor binds
    assert plan["feasible_3d"] is True
    assert 0.12 < plan["clearance_3d_mm"] < 0.2
    assert plan["binding_3d"]["part"] in ("roof", "floor")
