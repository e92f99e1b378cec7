"""Every output records what made it: fluidrod's version, the command, the inputs'
SHA-256 and the dependencies' versions (JSON on stdout, the JSON files, design files)."""

import hashlib
import json
import sys
from importlib import metadata

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.io.outputs import command_line_inputs, provenance, recorded_command

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_json_output_records_command_and_input_hashes(capsys, tmp_path):
    design = tmp_path / "carrier.toml"
    fr.save_design(fr.load_design("paper-curved"), design)
    argv = ["show", str(design), "--json"]
    assert main(argv) == 0
    record = json.loads(capsys.readouterr().out)["provenance"]
    assert record["command"] == ["fluidrod", *argv]
    assert record["inputs_sha256"] == {str(design): _sha256(design)}
    assert record["fluidrod"] == fr.__version__
    assert record["dependencies"]["numpy"] == metadata.version("numpy")


def test_design_folder_records_provenance_in_every_file(capsys, tmp_path):
    out = tmp_path / "patient"
    argv = ["design", "paper-basal-turn", "--kind", "curved", "--out", str(out), "--json"]
    assert main(argv) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["provenance"]["command"] == ["fluidrod", *argv]
    text = (out / "design.toml").read_text()
    record = tomllib.loads(text)["provenance"]
    assert record["command"] == ["fluidrod", *argv]
    assert record["fluidrod"] == fr.__version__
    assert "numpy" in record["dependencies"]
    plan = json.loads((out / "plan.json").read_text())
    assert plan["provenance"]["command"] == ["fluidrod", *argv]
    # the record is not read back: the design file loads, and rewriting it without its
    # record gives the same text as the design it came from
    again = fr.load_design(out / "design.toml")
    assert (
        fr.design_to_toml(again, out, record=False) == text[: text.index("\n\n[provenance]")] + "\n"
    )


def test_rewritten_design_file_equal_but_for_its_record(tmp_path):
    design = fr.load_design("synth-straight")
    path = fr.save_design(design, tmp_path / "d.toml")
    again = fr.load_design(path)
    assert fr.design_to_toml(again, record=False) == fr.design_to_toml(design, record=False)
    assert "[provenance]" not in fr.design_to_toml(design, record=False)


def test_command_line_inputs_are_existing_files_not_outputs(tmp_path):
    inner = tmp_path / "inner.csv"
    inner.write_text("x,y\n0,0\n")
    old_out = tmp_path / "old.toml"
    old_out.write_text("")
    table = tmp_path / "table.csv"
    table.write_text("")
    argv = [
        "cochlea", "fit", str(inner), "--out", str(old_out), f"--modulus={table}",
        f"--plot={old_out}", str(tmp_path / "missing.csv"), "--json",
    ]  # fmt: skip
    assert command_line_inputs(argv) == [str(inner), str(table)]
    with recorded_command(["fluidrod", *argv]):
        made = provenance()
    assert made["command"] == ["fluidrod", *argv]
    assert made["inputs_sha256"] == {str(inner): _sha256(inner), str(table): _sha256(table)}
    # outside the command line: the record names the running program
    assert provenance()["command"] != ["fluidrod", *argv]


def test_written_json_files_carry_provenance(tmp_path):
    from fluidrod.io.tables import write_json

    path = write_json(tmp_path / "r.json", {"value": 0.1 + 0.2}, inputs=[])
    data = json.loads(path.read_text())
    assert data["value"] == 0.3 and data["provenance"]["inputs_sha256"] == {}
    # a list is written as it is (no key to add)
    assert json.loads(write_json(tmp_path / "l.json", [1, 2]).read_text()) == [1, 2]
