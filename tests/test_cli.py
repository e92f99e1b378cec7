import json

import pytest

from fluidrod.apps.cli import main


def run(capsys, *args):
    code = main(list(args))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_help_and_version(capsys):
    assert run(capsys, "--help")[0] == 0
    assert run(capsys, "--version")[0] == 0
    code, _, err = run(capsys, "frobnicate")
    assert code == 2 and "invalid choice" in err


def test_designs_lists_builtins(capsys):
    code, out, _ = run(capsys, "designs", "--json")
    assert code == 0
    assert {"paper-curved", "synth-curved", "synth-straight"} <= set(json.loads(out))


def test_shape_json(capsys):
    code, out, _ = run(
        capsys, "shape", "paper-curved", "--pressure", "6bar", "--free-length", "0.5", "--json"
    )
    assert code == 0
    data = json.loads(out)
    for key in ("s_mm", "x_mm", "y_mm", "theta_rad", "curvature_per_mm"):
        assert len(data[key]) == len(data["s_mm"]) > 10
    assert data["free_length_mm"] == pytest.approx(63.0)
    assert data["pressure_bar"] == pytest.approx(6.0)


def test_shape_csv_and_plot(capsys, tmp_path):
    csv = tmp_path / "s.csv"
    code, _, _ = run(capsys, "shape", "synth-straight", "--pressure", "0,3,6bar", "--csv", str(csv))
    assert code == 0 and csv.read_text().startswith("pressure_bar,s_mm")
    for ext in ("png", "svg", "pdf"):
        plot = tmp_path / f"s.{ext}"
        assert (
            run(capsys, "shape", "paper-curved", "--pressure", "0,6bar", "--plot", str(plot))[0]
            == 0
        )
        assert plot.stat().st_size > 1000


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("shape", "paper-curved", "--pressure", "6"), "no unit"),
        (("shape", "nonexistent", "--pressure", "6bar"), "neither a built-in"),
        (("shape", "paper-curved", "--pressure", "6bar", "--free-length", "2"), "--free-length"),
        (("shape", "paper-curved", "--pressure", "6bar", "--plot", "x.bmp"), "unknown format"),
        (("scale", "paper-curved", "--factor", "-1", "--out", "x.toml"), "factor"),
        (("insert", "paper-curved", "--clearance", "lots"), "clearance"),
    ],
)
def test_user_errors_exit_2_without_traceback(capsys, tmp_path, monkeypatch, args, message):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *args)
    assert code == 2
    assert message in err and "Traceback" not in err


def test_invalid_design_file_from_cli(capsys, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(
        'kind = "straight"\nlength = "100 mm"\ncavity_radius = "0.5 mm"\n'
        'fibre_offset = "3 mm"\n[outer_radius]\ntip = "2 mm"\nbase = "2 mm"\n'
        '[material]\nmodulus = "1 MPa"\n'
    )
    code, _, err = run(capsys, "shape", str(bad), "--pressure", "1bar")
    assert code == 2 and "outer_radius" in err and "fibre outside the wall" in err


def test_synthesize_then_use_the_file(capsys, tmp_path):
    out = tmp_path / "d.toml"
    code, text, _ = run(
        capsys,
        "synthesize",
        "paper-basal-turn",
        "--kind",
        "curved",
        "--pressure",
        "6bar",
        "--cavity-radius",
        "0.95mm",
        "--fibre-offset",
        "1.65mm",
        "--offset",
        "5.7mm",
        "--modulus",
        "0.826MPa",
        "--length",
        "126mm",
        "--scale",
        "9.5",
        "--out",
        str(out),
        "--json",
    )
    assert code == 0
    data = json.loads(text)
    assert [a["label"] for a in data["approximations"]][:3] == [
        "exact",
        "cone-least-squares",
        "cone-shape-optimal",
    ]
    code, text, _ = run(capsys, "shape", str(out), "--pressure", "6bar", "--json")
    assert code == 0 and abs(json.loads(text)["tip_angle_rad"]) < 0.05
    scaled = tmp_path / "s.toml"
    assert run(capsys, "scale", str(out), "--factor", "1/9.5", "--out", str(scaled))[0] == 0
    code, text, _ = run(capsys, "show", str(scaled), "--json")
    assert json.loads(text)["length_mm"] == pytest.approx(126 / 9.5)


def test_insert_json_csv_plot_animation(capsys, tmp_path):
    csv, png, gif = tmp_path / "p.csv", tmp_path / "p.png", tmp_path / "p.gif"
    code, text, _ = run(
        capsys,
        "insert",
        "paper-curved",
        "--steps",
        "4",
        "--json",
        "--csv",
        str(csv),
        "--plot",
        str(png),
        "--animate",
        str(gif),
        "-q",
    )
    assert code == 0
    steps = json.loads(text)["steps"]
    assert len(steps) == 4
    for key in (
        "free_length_mm",
        "free_length_fraction",
        "pressure_bar",
        "pressure_exact_bar",
        "window_bar",
        "clearance_inner_mm",
        "clearance_outer_mm",
    ):
        assert key in steps[0]
    assert csv.read_text().count("\n") == 5
    assert png.stat().st_size > 1000 and gif.read_bytes()[:3] == b"GIF"


def test_cochlea_show(capsys, tmp_path):
    plot = tmp_path / "c.png"
    code, text, _ = run(
        capsys,
        "cochlea",
        "show",
        "paper-basal-turn",
        "--offset",
        "0.6mm",
        "--plot",
        str(plot),
        "--json",
    )
    assert code == 0 and json.loads(text)["inner_polynomial_per_mm"][0] == pytest.approx(0.116)
    assert run(capsys, "cochlea", "show", "escude-A20")[0] == 2


def test_friction_defaults_are_the_contact_models():
    """The command line's --friction defaults (literals, so that the parser does not
    import the contact model) are the contact model's DEFAULT_FRICTION."""
    from fluidrod.apps.cli import build_parser
    from fluidrod.planning.contact import DEFAULT_FRICTION

    parser = build_parser()
    commands = next(a for a in parser._actions if isinstance(getattr(a, "choices", None), dict))
    for name in ("insert", "contact"):
        sub = commands.choices[name]
        friction = next(a for a in sub._actions if "--friction" in a.option_strings)
        assert friction.default == DEFAULT_FRICTION, name


@pytest.mark.parametrize(("signame", "code"), [("SIGINT", 130), ("SIGTERM", 143)])
def test_an_interrupt_while_the_commands_import_is_one_line(signame, code):
    """A Ctrl-C (or SIGTERM) in the first instants, while the command line imports its
    commands (NumPy, SciPy, the model): one line and the exit code, no traceback. The
    signal is sent by an import hook when the dispatcher's import starts."""
    import subprocess
    import sys

    child = f"""
import os, signal, sys
class Kick:
    def find_spec(self, name, path=None, target=None):
        if name == "fluidrod.apps.cli.dispatch":
            os.kill(os.getpid(), signal.{signame})
        return None
sys.meta_path.insert(0, Kick())
from fluidrod.apps.cli import main
print("imported")
"""
    done = subprocess.run(
        [sys.executable, "-c", child], capture_output=True, text=True, timeout=120
    )
    assert done.returncode == code, done.stderr
    assert done.stderr.strip() == "fluidrod: error: interrupted"
    assert "imported" not in done.stdout


def test_an_interrupt_before_the_command_starts_is_one_line(monkeypatch, capsys):
    """Ctrl-C while the parser is built: exit 130 and one line (it was a traceback)."""
    from fluidrod.apps.cli import dispatch

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(dispatch, "build_parser", interrupted)
    assert dispatch.main(["designs"]) == 130
    assert capsys.readouterr().err.strip() == "fluidrod: error: interrupted"


def test_words_that_do_not_mislead(tmp_path, capsys):
    """A mirrored (right-ear) wall is said on screen, not only recorded; a paper-rule
    step on its window's edge prints margin 0 (edge), not -0.000."""
    import csv
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "examples" / "patient-ct"
    paths = []
    for name in ("inner", "outer"):
        rows = list(csv.reader((root / f"{name}.csv").open()))
        path = tmp_path / f"{name}.csv"
        with path.open("w", newline="") as f:
            csv.writer(f).writerows([rows[0]] + [[r[0], str(-float(r[1]))] for r in rows[1:]])
        paths.append(path)
    assert main(["cochlea", "fit", str(paths[0]), "--outer", str(paths[1])]) == 0
    assert "turn clockwise" in capsys.readouterr().err
    assert main(["insert", "paper-curved", "--steps", "3"]) == 0
    text = capsys.readouterr().out
    assert "0 (edge)" in text and "-0.000" not in text
