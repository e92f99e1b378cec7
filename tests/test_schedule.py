"""Angular depth, the operating room's schedule, the template's rule, --depth."""

import csv
import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.anatomy.cochlea import Anatomy, escude_anatomy
from fluidrod.anatomy.depth import angular_depth, duct_length, inner_length_at_depth
from fluidrod.apps.cli import main
from fluidrod.design.to_depth import DEPTH_TOLERANCE, design_to_depth
from fluidrod.numerics.curves import PlanarCurve
from fluidrod.planning.schedule import SCHEDULE_COLUMNS, operating_schedule


def _log_spiral(turns: float = 1.5, pitch: float = 0.15) -> tuple[Anatomy, np.ndarray]:
    """A logarithmic spiral r = 5 exp(-pitch phi) about the origin as an inner wall, and
    the polar angle phi of each of its points."""
    phi = np.linspace(0.0, 2 * math.pi * turns, 4000)
    r = 5.0 * np.exp(-pitch * phi)
    wall = PlanarCurve.from_points(r * np.cos(phi), r * np.sin(phi))
    return Anatomy("log-spiral", wall, None), phi


def test_planar_depth_is_the_polar_angle_about_a_log_spirals_pole():
    anatomy, phi = _log_spiral()
    # a path 0.3 mm inside the wall (towards the lumen) from the start to the end
    path = anatomy.inner.offset(-0.3).points
    depth = angular_depth(anatomy, path)
    # exact up to the wall's sampling (the followed nearest vertex)
    assert np.max(np.abs(depth - phi)) < math.radians(0.2)
    # past one turn the depth keeps growing: the nearest point is followed, not jumped
    assert math.degrees(depth[-1]) == pytest.approx(540.0, abs=0.2)


def test_escude_depth_is_the_models_own_angle_and_its_duct_length():
    anatomy = escude_anatomy(9.23)
    assert math.degrees(angular_depth(anatomy, anatomy.outer.points)[-1]) == pytest.approx(
        360.0, abs=0.3
    )
    # the lateral wall's length is Escudé's 2.62 A ln(1 + theta / 235°) at 360°
    expected = 2.62 * 9.23 * math.log1p(360.0 / 235.0)
    length, source = duct_length(anatomy)
    assert length == pytest.approx(expected, rel=1e-3)
    assert "planar lateral wall" in source
    # the inner wall's length to a depth inverts its depth
    s = inner_length_at_depth(anatomy, math.radians(200.0))
    x, y, _ = anatomy.inner.at(np.linspace(0.0, s, 200))
    path = np.column_stack([x, y])  # a path from the base: the depth is followed along it
    assert math.degrees(angular_depth(anatomy, path)[-1]) == pytest.approx(200.0, abs=0.3)
    with pytest.raises(fr.InputError, match="reaches 360°"):
        inner_length_at_depth(anatomy, math.radians(400.0))


@given(
    rotation=st.floats(-math.pi, math.pi),
    dx=st.floats(-20, 20),
    dy=st.floats(-20, 20),
    factor=st.floats(0.2, 10.0),
)
def test_depth_is_invariant_to_rigid_motion_and_scale(rotation, dx, dy, factor):
    anatomy = escude_anatomy(8.5, math.radians(300.0))
    path = anatomy.inner.offset(-0.5).points[::20]
    before = angular_depth(anatomy, path)
    moved = Anatomy(
        "moved",
        anatomy.inner.transformed(rotation, (dx, dy)).scaled(factor),
        None,
        scale=factor,
    )
    c, s = math.cos(rotation), math.sin(rotation)
    p = (path @ np.array([[c, s], [-s, c]]) + [dx, dy]) * factor
    np.testing.assert_allclose(angular_depth(moved, p), before, atol=math.radians(0.3))


def test_depth_refuses_bad_paths():
    anatomy = escude_anatomy(9.23)
    for bad in ([1.0, 2.0], [[np.nan, 0.0]], np.zeros((0, 2))):
        with pytest.raises(fr.InputError, match="path"):
            angular_depth(anatomy, bad)


@pytest.fixture(scope="module")
def escude_carrier():
    return fr.design_carrier(escude_anatomy(9.23), kind="curved", scale=1.0)


def test_schedule_is_the_designs_plan_at_1to1(escude_carrier):
    result = escude_carrier
    anatomy = escude_anatomy(9.23)
    schedule = operating_schedule(result.design, anatomy, perturbations=200)
    plan = result.plan
    assert [s.pressure for s in schedule.steps] == pytest.approx(
        [s.pressure_exact * 10 for s in plan.steps], rel=1e-12
    )
    for row, st_ in zip(schedule.steps, plan.steps, strict=True):
        assert row.free_length == pytest.approx(st_.free_length / plan.scale)
        assert row.clearance == pytest.approx(
            min(st_.inner.clearance, st_.outer.clearance) / plan.scale
        )
    depths = [s.depth for s in schedule.steps]
    assert all(np.diff(depths) > 0) and 0 < depths[0] < depths[-1] < 360
    # P(clear) of every step at least that of all steps together
    assert all(s.p_clear >= schedule.p_clear for s in schedule.steps)
    # the same at 9.5:1: lengths at 1:1 do not depend on the model's scale
    big = fr.design_carrier(anatomy, kind="curved", scale=9.5)
    scaled = operating_schedule(big.design, anatomy, perturbations=0)
    assert [s.free_length for s in scaled.steps] == pytest.approx(
        [s.free_length for s in schedule.steps], rel=1e-9
    )
    assert [s.depth for s in scaled.steps] == pytest.approx(depths, abs=0.5)


def test_design_to_depth_reaches_it():
    anatomy = escude_anatomy(9.23)
    result, reached = design_to_depth(anatomy, math.radians(150.0), scale=1.0)
    assert abs(reached - math.radians(150.0)) <= DEPTH_TOLERANCE
    assert result.design.length < anatomy.inner.length
    # deeper than the walls allow: the deepest found, said
    _, deepest = design_to_depth(anatomy, math.radians(330.0), scale=1.0)
    assert deepest < math.radians(330.0) - DEPTH_TOLERANCE


def test_cli_schedule_files_and_template_agree(tmp_path, capsys):
    folder = tmp_path / "d"
    assert main(["design", "escude-A9.23", "--scale", "1", "--out", str(folder), "--json"]) == 0
    design_json = json.loads(capsys.readouterr().out)
    assert {"schedule.csv", "schedule.pdf"} <= set(design_json["files"])
    assert len(design_json["depths_deg"]) == 10 and design_json["duct_length_mm"] > 20
    out = [tmp_path / "plan.csv", tmp_path / "plan.json", tmp_path / "plan.pdf"]
    args = ["schedule", str(folder / "design.toml"), "--perturbations", "100"]
    for o in out:
        args += ["--out", str(o)]
    assert main(args + ["--json"]) == 0
    printed = json.loads(capsys.readouterr().out)
    pressures = [s["pressure_bar"] for s in printed["steps"]]
    assert pressures == pytest.approx(design_json["pressures_bar"], rel=1e-9)
    assert printed["rule"] == "centred" and printed["lengths_at"] == "1:1"
    # the CSV: every column with its unit, read back as written
    with open(out[0], newline="") as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0]) == SCHEDULE_COLUMNS
    assert [float(r["pressure_bar"]) for r in rows] == pytest.approx(pressures, rel=1e-9)
    assert json.loads(out[1].read_text())["steps"] == printed["steps"]
    assert out[2].read_bytes().startswith(b"%PDF")
    # the template draws the schedule's pressures, and says by which rule
    svg = tmp_path / "t.svg"
    assert (
        main(["template", str(folder / "design.toml"), "--insertion", "--out", str(svg), "--json"])
        == 0
    )
    template = json.loads(capsys.readouterr().out)
    assert template["pressures_bar"] == pytest.approx(pressures, rel=1e-9)
    assert "centred rule" in svg.read_text()
    # the plain text: one line a step
    assert main(["schedule", str(folder / "design.toml"), "--perturbations", "0"]) == 0
    text = capsys.readouterr().out
    assert "full insertion reaches" in text and len(text.strip().splitlines()) == 13


def test_cli_schedule_refuses_an_unknown_format(tmp_path, capsys):
    assert main(["schedule", "paper-curved", "--out", str(tmp_path / "plan.xlsx")]) == 2
    assert ".csv, .json, .pdf" in capsys.readouterr().err


def test_cli_design_depth(capsys):
    code = main(
        [
            "design",
            "escude-A9.23",
            "--scale",
            "1",
            "--depth",
            "150deg",
            "--json",
            "--perturbations",
            "0",
        ]
    )
    assert code == 0
    out = json.loads(capsys.readouterr().out)
    assert out["depth_deg"] == pytest.approx(150.0, abs=1.0) and out["depth_warning"] is None
    assert main(["design", "escude-A9.23", "--depth", "150", "--perturbations", "0"]) == 2
    assert main(["design", "escude-A9.23", "--depth", "150deg", "--length", "100mm"]) == 2
