import numpy as np
import pytest

import fluidrod as fr
from fluidrod.io.designfile import design_from_dict, load_design, save_design
from fluidrod.units import parse_fraction_or_length, parse_pressure_list, parse_quantity

BASE = {
    "name": "t",
    "kind": "straight",
    "length": "100 mm",
    "cavity_radius": "0.5 mm",
    "fibre_offset": "1 mm",
    "outer_radius": {"shape": "conical", "tip": "2 mm", "base": "3 mm"},
    "material": {"modulus": "0.826 MPa"},
}


def with_(path, value):
    d = {k: (dict(v) if isinstance(v, dict) else v) for k, v in BASE.items()}
    target = d
    keys = path.split(".")
    for k in keys[:-1]:
        target = target[k]
    if value is None:
        del target[keys[-1]]
    else:
        target[keys[-1]] = value
    return d


def test_units():
    assert parse_quantity("6 bar", "pressure", "p") == pytest.approx(0.6)
    assert parse_quantity("6bar", "pressure", "p") == pytest.approx(0.6)
    assert parse_quantity("0.826 MPa", "modulus", "E") == pytest.approx(0.826)
    assert parse_quantity("12.6 cm", "length", "L") == pytest.approx(126.0)
    assert parse_quantity("0.116 1/mm", "curvature", "k") == pytest.approx(0.116)
    assert parse_pressure_list("0,3,4.6,6bar", "p") == pytest.approx([0, 0.3, 0.46, 0.6])
    assert parse_pressure_list("0:6:1bar", "p") == pytest.approx([0.1 * i for i in range(7)])
    assert parse_fraction_or_length("1%", "c", 126.0) == pytest.approx(1.26)
    assert parse_fraction_or_length("0.5", "c", 126.0, bare_fraction=True) == pytest.approx(63.0)
    with pytest.raises(fr.InputError, match=r"1 % of L \(1.26 mm\) or 1 mm\?"):
        parse_fraction_or_length("1", "c", 126.0)
    assert parse_fraction_or_length("2 mm", "c", 126.0) == pytest.approx(2.0)
    for bad, kind in ((6, "pressure"), ("6", "pressure"), ("6 mm", "pressure"), ("abc", "length")):
        with pytest.raises(fr.InputError, match="x:"):
            parse_quantity(bad, kind, "x")
    with pytest.raises(fr.InputError, match="no unit"):
        parse_pressure_list("0,3,6", "p")


def test_section_properties():
    assert fr.second_moment_of_area(2.0, 1.0, 1.5) == pytest.approx(
        np.pi / 4 * 15 + np.pi * 3 * 2.25
    )
    assert fr.pressure_moment(0.6, 0.95, 1.65) == pytest.approx(1.65 * 0.6 * np.pi * 0.95**2)


@pytest.mark.parametrize(
    ("path", "value", "message"),
    [
        ("fibre_offset", "3 mm", "outer_radius.*fibre outside the wall"),
        ("fibre_offset", "0.4 mm", "fibre_offset.*cavity_radius"),
        ("outer_radius.tip", "-1 mm", "outer_radius"),
        ("outer_radius.tip", "2", "outer_radius.tip.*no unit"),
        ("length", "100", "length.*no unit"),
        ("length", "-5 mm", "length"),
        ("cavity_radius", None, "cavity_radius: missing"),
        ("kind", "wiggly", "kind"),
        ("material.modulus", "5 mm", "material.modulus"),
        ("bogus", 1, "unknown key"),
        ("insertion_plane", {"height": "0.1 mm"}, "insertion_plane.roll: missing"),
        ("insertion_plane", {"height": "0.1", "roll": "1 deg"}, "insertion_plane.height"),
        ("insertion_plane", {"height": "0.1 mm", "roll": "1"}, "insertion_plane.roll"),
        ("insertion_plane", {"height": "0.1 mm", "roll": "1 deg", "z": 1}, "unknown key"),
    ],
)
def test_invalid_designs_name_the_field(path, value, message):
    with pytest.raises(fr.FluidrodError, match=message):
        design_from_dict(with_(path, value), "test.toml")


def test_min_wall_thickness_is_enforced():
    d = with_("min_wall_thickness", "1.8 mm")
    with pytest.raises(fr.DesignError, match="min_wall_thickness"):
        design_from_dict(d)


@pytest.mark.parametrize("name", ["paper-curved", "synth-straight", "synth-curved-exact"])
def test_design_file_round_trip(tmp_path, name):
    design = load_design(name)
    path = save_design(design, tmp_path / f"{name}.toml")
    again = load_design(path)
    assert again.name == design.name and again.kind == design.kind
    assert again.scale == design.scale and again.target_offset == pytest.approx(
        design.target_offset
    )
    a = fr.shape(design.geometry, design.material, [0.0, 0.45])
    b = fr.shape(again.geometry, again.material, [0.0, 0.45])
    assert np.allclose(a.tip, b.tip, atol=1e-9)


def test_the_insertion_plane_round_trips_through_the_design_file(tmp_path):
    """The bending plane a 3D design chose (height at 1:1, roll) is written and read
    back, and scaling the design keeps it (it is the anatomy's, at 1:1)."""
    from dataclasses import replace

    design = replace(load_design("synth-curved-exact"), insertion_plane=(-0.1989, 0.00845))
    again = load_design(save_design(design, tmp_path / "planed.toml"))
    assert again.insertion_plane == pytest.approx((-0.1989, 0.00845), abs=1e-12)
    assert design.scaled(3.0).insertion_plane == design.insertion_plane
    assert load_design("synth-curved-exact").insertion_plane is None


def test_a_designs_plane_is_used_only_in_its_own_anatomy(tmp_path, monkeypatch):
    from dataclasses import replace

    from fluidrod.apps.cli._common import in_its_own_anatomy

    (tmp_path / "mine.toml").write_text("x")
    (tmp_path / "other.toml").write_text("x")
    design = replace(load_design("synth-curved-exact"), anatomy=str(tmp_path / "mine.toml"))
    monkeypatch.chdir(tmp_path)
    assert in_its_own_anatomy(design, None)
    assert in_its_own_anatomy(design, "mine.toml")  # the same file by another path
    assert not in_its_own_anatomy(design, "other.toml")
    assert not in_its_own_anatomy(replace(design, anatomy=None), "mine.toml")


def test_design_file_with_target_and_table_modulus(tmp_path):
    text = """
name = "mine"
kind = "curved"
length = "126 mm"
cavity_radius = "0.95 mm"
fibre_offset = "1.65 mm"
scale = 9.5
design_pressure = "6 bar"
target_offset = "5.7 mm"
anatomy = "paper-basal-turn"
[outer_radius]
tip = "2.0 mm"
base = "2.7 mm"
[intrinsic_curvature]
shape = "target"
[material.table]
pressure_bar = [0, 6]
modulus_MPa = [0.826, 0.826]
[[rigid_segments]]
start = "100 mm"
end = "104 mm"
"""
    path = tmp_path / "mine.toml"
    path.write_text(text)
    mine = load_design(path)
    paper = load_design("paper-curved")
    a = fr.shape(mine.geometry, mine.material, [0.0])
    b = fr.shape(paper.geometry, paper.material, [0.0])
    assert np.allclose(a.tip, b.tip, atol=1e-9)  # rigid parts keep kappa0: same at 0 bar
    assert mine.geometry.rigid_segments == ((100.0, 104.0),)


def test_bad_toml_is_an_input_error(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("name = [unclosed")
    with pytest.raises(fr.InputError, match="not a valid TOML"):
        load_design(path)
    with pytest.raises(fr.InputError, match="neither a built-in"):
        load_design(tmp_path / "missing.toml")


def test_design_scaling():
    d = load_design("paper-curved")
    s = d.scaled(1 / 9.5)
    assert s.scale == pytest.approx(1.0)
    assert s.length == pytest.approx(126 / 9.5)
    assert s.target_offset == pytest.approx(0.6)
