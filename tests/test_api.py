"""The public API: every name in __all__ imports, and the examples run."""

import importlib.util
from pathlib import Path

import fluidrod

ROOT = Path(__file__).resolve().parents[1]


def test_every_public_name_imports():
    for name in fluidrod.__all__:
        assert getattr(fluidrod, name) is not None, name


def test_docstring_example():
    import doctest

    assert doctest.testmod(fluidrod).failed == 0


def test_example_plan_patient(tmp_path):
    spec = importlib.util.spec_from_file_location(
        "plan_patient", ROOT / "examples" / "plan_patient.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    plan = module.main(9.0, str(tmp_path / "out"))
    assert len(plan.steps) == 10
    assert (tmp_path / "out" / "plan.png").stat().st_size > 1000
    again = fluidrod.load_design(tmp_path / "out" / "design.toml")
    assert again.kind == "curved"


def test_import_fluidrod_is_light_and_every_public_name_resolves():
    """``import fluidrod`` imports no NumPy (the names load on first use), and every name
    of ``__all__`` resolves, as do the subpackages as attributes."""
    import subprocess
    import sys

    child = (
        "import sys, fluidrod as fr; light = 'numpy' not in sys.modules; "
        "[getattr(fr, n) for n in fr.__all__]; fr.planning.insertion; print(light)"
    )
    done = subprocess.run(
        [sys.executable, "-c", child], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "True"
