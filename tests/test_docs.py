"""The documentation site builds with no warning, and its generated pages are complete."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_site_builds_strictly_with_every_command(tmp_path):
    site = tmp_path / "site"
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "MPLBACKEND": "Agg"}
    done = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet", "-d", str(site)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    from fluidrod.apps.cli import build_parser

    commands = next(a for a in build_parser()._actions if a.dest == "command").choices
    cli = (site / "cli" / "index.html").read_text(encoding="utf-8")
    for name in commands:
        assert f"fluidrod {name}</code>" in cli, name
    formats = (site / "formats" / "index.html").read_text(encoding="utf-8")
    for key in ("pressure_exact_bar", "min_margin_mm", "design_pressure", "arc_length_mm"):
        assert key in formats
    api = (site / "api" / "index.html").read_text(encoding="utf-8")
    assert "plan_insertion" in api and "design_carrier" in api
    assert (site / "benchmarks" / "results" / "index.html").is_file()


def test_the_tutorial_runs_as_the_docs_build_runs_it():
    """docs/tutorial.md's commands, run as the site's build runs them (in order, in a fresh
    folder): every one exits 0, and the page shows what they print."""
    import importlib.util

    pytest.importorskip("mkdocs")
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location(
        "fluidrod_docs", root / "docs/_hooks/fluidrod_docs.py"
    )
    hooks = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(hooks)
    page = (root / "docs" / "tutorial.md").read_text(encoding="utf-8")
    commands = hooks.RUN.findall(page)
    assert len(commands) >= 6
    built = hooks.run_commands(page)
    assert "<!-- run:" not in built and built.count("$ fluidrod ") == len(commands)
    assert "feasible, 10/10 steps" in built and "limiting:" in built
    assert "Traceback" not in built
