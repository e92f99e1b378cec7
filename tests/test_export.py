import json

import ezdxf
import numpy as np
import pytest
import trimesh
from hypothesis import given, settings
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.errors import InputError
from fluidrod.io.export import (
    CHORDAL_FRACTION,
    FILM_FRACTION,
    SPRUE_FRACTION,
    VENT_FRACTION,
    MouldOptions,
    carrier_mesh,
    chordal_tolerance,
    core_form,
    expected_volume,
    export,
    film_outline,
    mould_halves,
    smallest_radius,
)


@pytest.fixture(scope="module", params=["paper-curved", "synth-straight"])
def design(request):
    return fr.load_design(request.param)


def check_solid(mesh):
    assert mesh.is_watertight and mesh.is_winding_consistent and mesh.is_volume
    assert mesh.volume > 0


def test_carrier_volume_matches_the_annulus_integral(design):
    tol = 0.02
    mesh = carrier_mesh(design, tolerance=tol, slot_width=0.0)
    check_solid(mesh)
    g = design.geometry
    exact = expected_volume(design)
    # inscribed polygons lose at most perimeter x sagitta of area along the axis
    bound = 2 * np.pi * (float(g.radius(0.0)) + g.cavity_radius) * tol * g.length * 1.1
    assert abs(mesh.volume - exact) <= bound
    assert mesh.volume < exact  # inscribed


def test_carrier_with_slot_is_watertight(design):
    mesh = carrier_mesh(design, tolerance=0.05, slot_width=0.125)
    check_solid(mesh)
    assert mesh.volume < carrier_mesh(design, tolerance=0.05, slot_width=0.0).volume


def test_mould_halves_reproduce_the_outer_surface(design):
    upper, lower, outer, box = mould_halves(design, MouldOptions(features=False), tolerance=0.05)
    for half in (upper, lower):
        check_solid(half)
    assert box.volume - upper.volume - lower.volume == pytest.approx(outer.volume, rel=1e-6)
    overlap = trimesh.boolean.intersection([upper, lower], engine="manifold")
    assert overlap.is_empty or abs(overlap.volume) < 1e-6 * outer.volume
    assert upper.bounds[0][2] >= -1e-9 and lower.bounds[1][2] <= 1e-9  # split on z = 0


def test_mould_with_features(design):
    upper, lower, outer, box = mould_halves(design, MouldOptions(shrinkage=0.01))
    for half in (upper, lower):
        check_solid(half)
    removed = box.volume - upper.volume - lower.volume
    assert removed > outer.volume  # sprue, vents, prints and dowel holes


def test_drawings_round_trip_through_ezdxf(tmp_path):
    design = fr.load_design("paper-curved")
    fr_manifest = __import__("fluidrod.io.export", fromlist=["export"]).export(
        design, "all", tmp_path
    )
    assert fr_manifest["core"]["wire_diameter_mm"] == pytest.approx(1.9)
    pts, length, _ = core_form(design)
    doc = ezdxf.readfile(tmp_path / "core-form.dxf")
    assert doc.units == ezdxf.units.MM
    (axis,) = doc.modelspace().query('LWPOLYLINE[layer=="AXIS"]')
    got = np.array([(p[0], p[1]) for p in axis.get_points()])
    assert np.allclose(got, pts, atol=1e-9)
    assert np.sum(np.hypot(*np.diff(got, axis=0).T)) == pytest.approx(length)
    (film,) = ezdxf.readfile(tmp_path / "slot-film.dxf").modelspace().query("LWPOLYLINE")
    outline = film_outline(design)
    assert np.allclose(np.array([(p[0], p[1]) for p in film.get_points()]), outline, atol=1e-9)
    # the film's inner edge is the fibre line: at h from the cavity axis
    d, _, _ = fr.numerics.curves.point_to_polyline_distance(outline[:50], pts)
    assert np.allclose(d[5:45], design.geometry.fibre_offset, atol=1e-3)
    for name in (
        "carrier.stl",
        "carrier.ply",
        "carrier.obj",
        "mould-upper.stl",
        "mould-lower.stl",
        "core-form.svg",
        "slot-film.svg",
        "manifest.json",
    ):
        assert (tmp_path / name).stat().st_size > 0
    check_solid(trimesh.load(tmp_path / "carrier.stl"))


@settings(max_examples=3)
@given(factor=st.floats(0.1, 1.0))
def test_scaling_scales_every_geometry(factor):
    design = fr.load_design("paper-curved")
    small = design.scaled(factor)
    a = carrier_mesh(design, tolerance=0.05, slot_width=0.125)
    b = carrier_mesh(small, tolerance=0.05 * factor, slot_width=0.125 * factor)
    assert b.volume == pytest.approx(a.volume * factor**3, rel=1e-6)
    # the defaults (tolerance, film) are the carrier's: they scale with it
    # (the same sides around; a station along the axis may round the other way)
    a, b = carrier_mesh(design), carrier_mesh(small)
    assert abs(len(b.faces) - len(a.faces)) <= 0.01 * len(a.faces)
    assert b.volume == pytest.approx(a.volume * factor**3, rel=1e-5)
    assert np.allclose(b.bounds, a.bounds * factor, atol=1e-6)
    _, la, wa = core_form(design)
    _, lb, wb = core_form(small)
    assert lb == pytest.approx(la * factor, rel=1e-6) and wb == pytest.approx(wa * factor)
    assert np.allclose(film_outline(small), film_outline(design) * factor, atol=1e-6)


def test_cli_export(tmp_path, capsys):
    assert (
        main(["export", "paper-curved", "--what", "carrier", "--out", str(tmp_path), "--json"]) == 0
    )
    assert (tmp_path / "manifest.json").exists()
    assert main(["export", "paper-curved", "--what", "nozzle", "--out", str(tmp_path)]) == 2


@pytest.mark.parametrize("factor", [1.0, 1 / 9.5])
def test_default_tolerance_keeps_the_volume_at_every_scale(factor):
    design = fr.load_design("synth-curved").scaled(factor)
    tol = chordal_tolerance(design)
    assert tol == pytest.approx(CHORDAL_FRACTION * smallest_radius(design))
    exact = expected_volume(design)
    mesh = carrier_mesh(design, slot_width=0.0)
    check_solid(mesh)
    # inscribed polygons: each circle loses at most (4/3) x (tolerance / radius) of its area
    assert 0 < 1 - mesh.volume / exact < 4 / 3 * CHORDAL_FRACTION
    if factor < 1:  # the former absolute default (0.05 mm) made the 1:1 carrier an 8-gon
        coarse = carrier_mesh(design, tolerance=0.05, slot_width=0.0)
        assert 1 - coarse.volume / exact > 0.05


def test_mould_and_film_sizes_follow_the_carrier(tmp_path):
    design = fr.load_design("synth-curved").scaled(1 / 9.5)
    g = design.geometry
    manifest = export(design, "all", tmp_path)
    base, tip = 2 * float(g.radius(0.0)), 2 * float(g.radius(g.length))
    mould = manifest["mould"]
    assert mould["sprue_diameter_mm"] == pytest.approx(SPRUE_FRACTION * base)
    assert mould["vent_diameter_mm"] == pytest.approx(VENT_FRACTION * tip)
    assert mould["sprue_diameter_mm"] < base and mould["vent_diameter_mm"] < tip
    assert mould["dowel_hole_diameter_mm"] == pytest.approx(8.0 / 2 + 0.2)
    assert manifest["film"]["thickness_mm"] == pytest.approx(FILM_FRACTION * g.fibre_offset)
    assert manifest["tolerance_of_smallest_radius"] == pytest.approx(CHORDAL_FRACTION)
    for name in ("mould-upper.stl", "mould-lower.stl"):
        check_solid(trimesh.load(tmp_path / name))


@pytest.mark.parametrize(
    "options, kwargs, words",
    [
        (MouldOptions(sprue_radius=1.5), {}, "wider than the carrier's base"),
        (MouldOptions(vent_radius=0.4), {}, "wider than the carrier's tip"),
        (MouldOptions(wall=2.0, dowel_radius=1.0), {}, "does not fit in the 2 mm mould wall"),
        (None, {"tolerance": 0.5}, "smallest radius"),
        (None, {"slot_width": 0.2}, "less than the fibre offset"),
    ],
)
def test_sizes_that_cannot_fit_are_refused_with_the_limit(tmp_path, options, kwargs, words):
    design = fr.load_design("synth-curved").scaled(1 / 9.5)  # base 0.82 mm, tip 0.62 mm
    with pytest.raises(InputError, match=words):
        export(design, "all", tmp_path / "out", options=options, **kwargs)
    assert not (tmp_path / "out").exists()  # refused before any file is written


def test_cli_export_sizes(tmp_path, capsys):
    small = tmp_path / "small.toml"
    assert main(["scale", "synth-curved", "--factor", "1/9.5", "--out", str(small)]) == 0
    capsys.readouterr()
    out = tmp_path / "e"
    argv = ["export", str(small), "--what", "mould", "--out", str(out), "--json"]
    assert main([*argv, "--sprue-diameter", "3mm"]) == 2
    assert "wider than the carrier's base" in capsys.readouterr().err
    assert main([*argv, "--sprue-diameter", "0.5mm", "--tolerance", "2%"]) == 0
    manifest = __import__("json").loads(capsys.readouterr().out)
    assert manifest["mould"]["sprue_diameter_mm"] == pytest.approx(0.5)
    assert manifest["tolerance_of_smallest_radius"] == pytest.approx(0.02)


@pytest.mark.parametrize("name", ["paper-curved", "synth-curved", "synth-straight"])
def test_default_tolerance_keeps_the_volume_within_the_documented_fraction(name):
    """At the default chordal tolerance (1 % of the smallest radius) the carrier's mesh is
    within 0.7 % of the annulus integral, below it (inscribed), and the same fraction at
    1:1 and 9.5:1 (the tolerance scales with the carrier): docs/patient.md's figure."""
    design = fr.load_design(name)
    losses = []
    for factor in (1.0, 1 / 9.5):
        scaled = design if factor == 1.0 else design.scaled(factor)
        mesh = carrier_mesh(scaled, slot_width=0.0)
        exact = expected_volume(scaled)
        losses.append((exact - mesh.volume) / exact)
    assert 0.0 < losses[0] <= 0.007
    assert losses[1] == pytest.approx(losses[0], rel=1e-5)


def test_the_moulding_process_says_what_it_cannot_make(tmp_path, capsys):
    """A 1:1 carrier's 13 um slot film is below what printed moulds make (0.1 mm): said,
    with its size and the limit; micro-moulding (the 1:1 default) makes it; a shop's own
    limit is taken; a 9.5:1 carrier prints."""
    from fluidrod.apps.cli import main

    anatomy = fr.escude_anatomy(9.23)
    design = fr.design_carrier(anatomy, kind="curved", scale=1.0).design
    path = tmp_path / "d.toml"
    fr.save_design(design, path)
    assert (
        main(["export", str(path), "--what", "film", "--out", str(tmp_path / "a"), "--json"]) == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["process"]["process"] == "micro" and out["process"]["warnings"] == []
    args = ["export", str(path), "--what", "film", "--process", "printed", "--json"]
    assert main([*args, "--out", str(tmp_path / "b")]) == 0
    printed = capsys.readouterr()
    warnings = json.loads(printed.out)["process"]["warnings"]
    assert any("slot film" in w and "13 um" in w and "100 um" in w for w in warnings)
    assert "warning: the slot film" in printed.err
    assert main([*args, "--smallest-feature", "5um", "--out", str(tmp_path / "c")]) == 0
    assert json.loads(capsys.readouterr().out)["process"]["warnings"] == []
    assert (
        main(["export", "paper-curved", "--what", "film", "--out", str(tmp_path / "d"), "--json"])
        == 0
    )
    paper = json.loads(capsys.readouterr().out)["process"]
    assert paper["process"] == "printed" and paper["warnings"] == []
    with pytest.raises(fr.InputError, match="process"):
        from fluidrod.io.export import export

        export(design, "film", tmp_path / "e", process="cast")
