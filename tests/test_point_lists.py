"""Wall points in 3D: CSV with z, 3D Slicer's .fcsv and .mrk.json, and their plane."""

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.io.point_lists import read_point_list


def _rotation(a: float, b: float, c: float) -> np.ndarray:
    """A rotation (3, 3) by the angles a, b, c (rad) about z, y and x."""
    ca, sa, cb, sb, cc, sc = (f(v) for v in (a, b, c) for f in (math.cos, math.sin))
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cc, -sc], [0, sc, cc]])
    return rz @ ry @ rx


def _walls_3d(rotation: np.ndarray, rise: float = 0.0, shift=(3.0, -2.0, 7.0)):
    """The Escudé A = 9.23 mm walls (a turn) as 3D points, rising by ``rise`` mm over the
    turn, rotated and moved."""
    anatomy = fr.escude_anatomy(9.23, math.radians(300.0))
    out = []
    for wall in (anatomy.inner, anatomy.outer):
        pts = wall.points[::10]
        z = rise * (wall.theta[::10] - wall.theta[0]) / (2 * math.pi)
        out.append(np.column_stack([pts, z]) @ rotation.T + np.asarray(shift))
    return anatomy, out


def _write_csv(path, points):
    lines = ["x_mm,y_mm,z_mm"] + [f"{x:.9f},{y:.9f},{z:.9f}" for x, y, z in points]
    path.write_text("\n".join(lines) + "\n")
    return path


_OWN: list = []


def _own_fit():
    """The walls fitted in their own plane (once)."""
    if not _OWN:
        anatomy = fr.escude_anatomy(9.23, math.radians(300.0))
        _OWN.append(fr.anatomy_from_points(anatomy.inner.points[::10], anatomy.outer.points[::10]))
    return _OWN[0]


@settings(max_examples=4)
@given(a=st.floats(-math.pi, math.pi), b=st.floats(-1.4, 1.4), c=st.floats(-math.pi, math.pi))
def test_a_wall_in_any_plane_fits_as_in_its_own(a, b, c):
    """Walls moved rigidly into 3D fit to the same walls, and the plane found is the one
    they were moved into (invariance under rigid motion)."""
    rotation = _rotation(a, b, c)
    _, (inner, outer) = _walls_3d(rotation)
    plane = fr.plane_of_points(np.vstack([inner, outer]))
    normal = rotation[:, 2]
    assert abs(abs(plane.normal @ normal) - 1.0) < 1e-9 and plane.largest < 1e-9
    flat = fr.anatomy_from_points(plane.project(inner), plane.project(outer))
    own = _own_fit()
    # the same walls, up to the side the plane is seen from (a mirror flips the winding,
    # which the fit undoes and records), to 5 um: the fit converges to about that from
    # points sampled in another frame (the tolerance is 0.1 mm)
    for wall in ("inner", "outer"):
        a, b = getattr(flat, wall), getattr(own, wall)
        s = np.linspace(0.0, min(a.length, b.length), 400)
        np.testing.assert_allclose(
            np.column_stack(a.at(s)[:2]), np.column_stack(b.at(s)[:2]), atol=5e-3
        )
    assert flat.outer.length == pytest.approx(own.outer.length, rel=1e-3)


def test_cli_fit_of_3d_points_says_how_far_they_leave_their_plane(tmp_path, capsys):
    rotation = _rotation(0.3, 0.5, -0.2)
    _, (inner, outer) = _walls_3d(rotation, rise=0.3)
    i, o = _write_csv(tmp_path / "inner.csv", inner), _write_csv(tmp_path / "outer.csv", outer)
    args = ["cochlea", "fit", str(i), "--outer", str(o), "--out", str(tmp_path / "a.toml")]
    assert main([*args, "--json"]) == 0
    printed = capsys.readouterr()
    result = json.loads(printed.out)
    plane = result["plane"]
    # a rise of 0.3 mm over the turn: the points leave their best plane by a fraction of it
    assert 0.01 < plane["max_out_of_plane_mm"] < 0.3
    assert "projected onto their least-squares plane" in printed.err
    anatomy = fr.load_anatomy_file(tmp_path / "a.toml")
    assert anatomy.extra["fit"]["rms_out_of_plane_mm"] == pytest.approx(
        plane["rms_out_of_plane_mm"]
    )
    # a rise beyond the tolerance is said to flatten the cochlea
    _, (inner, outer) = _walls_3d(rotation, rise=2.0)
    _write_csv(i, inner), _write_csv(o, outer)
    assert main(args) == 0
    assert "flatten the cochlea's rise" in capsys.readouterr().err


def _slicer_markup(points, kind="Curve", unit="mm"):
    return {
        "@schema": "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/Resources/Schema/markups-schema-v1.0.3.json#",
        "markups": [
            {
                "type": kind,
                "coordinateSystem": "LPS",
                "coordinateUnits": unit,
                "controlPoints": [
                    {"id": str(k + 1), "label": f"C-{k + 1}", "position": list(map(float, p))}
                    for k, p in enumerate(points)
                ],
            }
        ],
    }


def test_slicer_markups_and_fiducials_read_back(tmp_path):
    points = np.array([[1.5, -2.25, 3.0], [2.0, -1.0, 3.5], [2.5, 0.5, 4.25]])
    mrk = tmp_path / "inner.mrk.json"
    mrk.write_text(json.dumps(_slicer_markup(points)))
    np.testing.assert_array_equal(read_point_list(mrk), points)
    um = tmp_path / "um.mrk.json"
    um.write_text(json.dumps(_slicer_markup(points * 1000, unit="um")))
    np.testing.assert_allclose(read_point_list(um), points)
    fcsv = tmp_path / "inner.fcsv"
    fcsv.write_text(
        "# Markups fiducial file version = 4.11\n# CoordinateSystem = LPS\n"
        "# columns = id,x,y,z,ow,ox,oy,oz,vis,sel,lock,label,desc,associatedNodeID\n"
        + "".join(
            f"vtkMRMLMarkupsFiducialNode_{k},{x},{y},{z},0,0,0,1,1,1,0,F-{k + 1},,\n"
            for k, (x, y, z) in enumerate(points)
        )
    )
    np.testing.assert_array_equal(read_point_list(fcsv), points)


@pytest.mark.parametrize(
    ("content", "match"),
    [
        (_slicer_markup([[0, 0, 0], [1, 1, 1]], kind="Angle"), "type 'Angle'"),
        (_slicer_markup([[0, 0, 0], [1, 1, 1]], unit="inch"), "units 'inch'"),
        (_slicer_markup([[0, 0, 0]]), "at least 2"),
        ({"markups": []}, "no 'markups'"),
        ({"markups": [{"type": "Curve", "controlPoints": [{"position": [0, 1]}]}]}, "point 1"),
    ],
)
def test_bad_markups_are_refused_with_what_is_wrong(tmp_path, content, match):
    path = tmp_path / "bad.mrk.json"
    path.write_text(json.dumps(content))
    with pytest.raises(fr.InputError, match=match):
        read_point_list(path)
    assert main(["cochlea", "fit", str(path)]) == 2
