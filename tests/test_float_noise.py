"""Numbers written for people carry no float noise (6.000000000000001, 0.09999999999999999):
the output and the files of the commands, scanned for runs of zeros or nines."""

import re
from pathlib import Path

import pytest

from fluidrod.apps.cli import main

ROOT = Path(__file__).resolve().parents[1]
PATIENT = ROOT / "examples" / "patient-ct"
#: seven or more zeros before a last nonzero digit, or seven nines: float noise
NOISE = re.compile(r"\d\.\d*(0{7,}[1-9]|9{7,})")
#: the files people read (meshes keep their fixed decimals)
TEXT = {".json", ".csv", ".toml", ".md", ".txt", ".svg", ".html"}


def _commands(out: Path) -> list[list[str]]:
    return [
        ["designs", "--json"],
        ["show", "paper-curved"],
        ["show", "synth-straight", "--json"],
        ["shape", "paper-curved", "--pressure", "0:6:0.5bar", "--json"],
        ["shape", "synth-curved", "--pressure", "0,3,6bar", "--csv", str(out / "shape.csv")],
        ["scale", "paper-curved", "--factor", "1/9.5", "--out", str(out / "scaled.toml")],
        ["cochlea", "show", "escude-A9.23", "--json"],
        [
            "cochlea",
            "fit",
            str(PATIENT / "inner.csv"),
            "--outer",
            str(PATIENT / "outer.csv"),
            "--out",
            str(out / "patient.toml"),
            "--json",
        ],
        ["design", "escude-A9.23", "--out", str(out / "design"), "--json"],
        ["insert", "synth-curved", "--rule", "centred", "--json"],
        ["insert", "synth-straight"],
        ["contact", "synth-curved-a5.7", "--free-length", "0.5", "--pressure", "0bar", "--json"],
        ["template", "synth-curved", "--count", "7", "--out", str(out / "template.svg")],
        [
            "schedule",
            "synth-curved",
            "--perturbations",
            "50",
            "--out",
            str(out / "s.csv"),
            "--out",
            str(out / "s.json"),
            "--json",
        ],
        ["report", "synth-curved", "--perturbations", "50", "--out", str(out / "report")],
        ["template", "synth-curved", "--insertion", "--out", str(out / "ins.svg"), "--json"],
        [
            "design",
            "escude-A9.23",
            "--scale",
            "1",
            "--advice",
            "--perturbations",
            "50",
            "--out",
            str(out / "advice"),
            "--json",
        ],
        [
            "trial",
            "--patients",
            "2",
            "--perturbations",
            "5",
            "--seed",
            "1",
            "-q",
            "--out",
            str(out / "trial"),
        ],
    ]


@pytest.mark.parametrize("index", range(18))
def test_no_float_noise_in_what_the_commands_print_and_write(index, tmp_path, capsys):
    command = _commands(tmp_path)[index]
    assert main(command) == 0, command
    printed = capsys.readouterr()
    found = NOISE.findall(printed.out + printed.err)
    for path in tmp_path.rglob("*"):
        if path.suffix in TEXT and path.is_file():
            found += [f"{path.name}: {m}" for m in NOISE.findall(path.read_text(errors="replace"))]
    assert not found, (command, found[:5])


def test_no_float_noise_in_the_help(capsys):
    commands = [[], ["designs"], ["show"], ["shape"], ["scale"], ["cochlea"], ["design"]]
    commands += [["synthesize"], ["insert"], ["contact"], ["trial"], ["reproduce"]]
    commands += [["template"], ["compare"], ["export"], ["calibrate"], ["schedule"], ["report"]]
    for command in commands:
        assert main([*command, "--help"]) == 0
    text = capsys.readouterr().out
    assert not NOISE.findall(text)


def test_the_scan_finds_noise():
    assert NOISE.search("pressure 6.000000000000001 bar")
    assert NOISE.search("0.09999999999999999")
    assert not NOISE.search("0.00000000 1.25000000")  # a mesh's fixed decimals
