"""The public API: every name in __all__ imports, and the examples run."""

import importlib.util
from pathlib import Path

import pytest

import fluidrod
import fluidrod as fr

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
    assert len(plan.steps) == 10 and plan.feasible and plan.rule == "centred"
    assert (tmp_path / "out" / "plan.png").stat().st_size > 1000
    assert (tmp_path / "out" / "schedule.csv").read_text().startswith("step,free_length_mm")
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


def test_the_api_takes_a_clearance_as_the_command_line_does(paper_anatomy):
    """``clearance`` as a percentage of L, a string with a unit, a pint Quantity or mm:
    the same plan; a bare number in a string is refused as on the command line."""
    import pint

    design = fr.load_design("synth-curved")
    plans = [
        fr.plan_insertion(design, paper_anatomy, steps=2, clearance=c)
        for c in ("1%", "1.26 mm", 1.26, pint.UnitRegistry().Quantity(0.126, "cm"))
    ]
    assert {p.required_clearance for p in plans} == {1.26}
    with pytest.raises(fr.InputError, match="1 % of L"):
        fr.plan_insertion(design, paper_anatomy, steps=2, clearance="1")
    result = fr.design_carrier(fr.get_anatomy("escude-A9.23"), clearance="2%", steps=3)
    assert result.plan.required_clearance == pytest.approx(0.02 * result.design.length)
