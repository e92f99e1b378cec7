"""The cochlea in 3D: surfaces, the CCS, sections, the signed distance, 3D clearances."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.anatomy.cochlea import escude_anatomy
from fluidrod.anatomy.lumen import (
    CochlearFrame,
    InsertionPlane,
    Lumen,
    PlanarPose,
    _point_triangle,
    _runs,
    _within_disks,
    check_surface,
    find_frame,
    place_in_plane,
)
from fluidrod.anatomy.wallfit import anatomy_from_points
from fluidrod.apps.cli import main
from fluidrod.errors import AnatomyError
from fluidrod.io.anatomy_file import load_anatomy_file, save_anatomy
from fluidrod.io.export import export_plan_3d
from fluidrod.io.lumen_file import coordinate_space, import_cochlea, read_surface
from fluidrod.io.point_lists import read_point_list
from fluidrod.numerics.curves import crossings, first_crossing
from fluidrod.planning.clearance3d import plan_clearance_3d
from fluidrod.units import parse_angle

MEAN = (
    Path(__file__).resolve().parents[1]
    / "examples"
    / "scala-tympani-mean-model"
    / "ST_mean_model_2024_MHH_Froehlich.stl"
)


@pytest.fixture(scope="module")
def mean_surface():
    return read_surface(MEAN)


@pytest.fixture(scope="module")
def mean_lumen(mean_surface):
    v, f, _ = mean_surface
    frame = find_frame(v, f)
    return Lumen.in_ccs(frame.to_ccs(v), f, frame)


@pytest.fixture(scope="module")
def mean_anatomy():
    return import_cochlea(MEAN)


# --------------------------------------------------------------------------- distance
def _winding_number(p: np.ndarray, tri: np.ndarray) -> float:
    """The generalised winding number of a closed surface about ``p`` (1 inside, 0
    outside): the solid angles of its triangles (Van Oosterom & Strackee 1983) over 4 pi."""
    a, b, c = tri[:, 0] - p, tri[:, 1] - p, tri[:, 2] - p
    la, lb, lc = (np.linalg.norm(x, axis=1) for x in (a, b, c))
    num = np.einsum("ij,ij->i", a, np.cross(b, c))
    den = (
        la * lb * lc
        + np.einsum("ij,ij->i", a, b) * lc
        + np.einsum("ij,ij->i", b, c) * la
        + np.einsum("ij,ij->i", c, a) * lb
    )
    return float(2 * np.arctan2(num, den).sum() / (4 * math.pi))


def test_signed_distance_equals_brute_force_over_all_triangles(mean_lumen):
    """Exact to the triangulation: the distance to the nearest of all 153,728 triangles
    and the sign of the winding number, on random points near and away from the wall."""
    rng = np.random.default_rng(7)
    v, f = mean_lumen.vertices, mean_lumen.faces
    tri = v[f]
    # points about the surface: vertices pushed in or out, and points of the bounding box
    pick = rng.integers(0, len(v), 40)
    normals = mean_lumen._pseudonormals[2][pick]
    near = v[pick] + normals * rng.uniform(-0.4, 0.4, (40, 1))
    box = rng.uniform(v.min(axis=0), v.max(axis=0), (20, 3))
    points = np.vstack([near, box])
    d, q, _ = mean_lumen.signed_distance(points)
    for i, p in enumerate(points):
        dist, _, _ = _point_triangle(p[None, None, :], tri[None])
        inside = _winding_number(p, tri) > 0.5
        assert abs(d[i]) == pytest.approx(dist.min(), abs=1e-12)
        assert (d[i] > 0) == inside
        assert np.linalg.norm(q[i] - p) == pytest.approx(abs(d[i]), abs=1e-12)


_coordinate = st.floats(-1.0, 1.0, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(st.lists(_coordinate, min_size=12, max_size=12))
def test_a_triangles_disk_is_never_farther_than_the_triangle(xs):
    """The pruning bound of the exact distance: a point's distance to the disk about a
    triangle's centroid in its plane (radius: the farthest corner) is at most its
    distance to the triangle (a surface's triangles have an area: check_surface)."""
    tri = np.array(xs[:9]).reshape(1, 3, 3)
    assume(np.linalg.norm(np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])) > 1e-6)
    p = np.array(xs[9:]) * 3.0
    true, _, _ = _point_triangle(p[None, None, :], tri[None])
    centre = tri[0].mean(axis=0)
    normal = np.cross(tri[0, 1] - tri[0, 0], tri[0, 2] - tri[0, 0])
    normal /= np.linalg.norm(normal)
    reach = np.linalg.norm(tri[0] - centre, axis=1).max()
    assert _within_disks((p - centre)[None], normal[None], 0.0, np.array([reach]), true[0])[0]


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 50), st.integers(0, 5)), max_size=12))
def test_runs_are_the_concatenated_ranges(runs):
    start = np.array([a for a, _ in runs], dtype=np.intp)
    size = np.array([n for _, n in runs], dtype=np.intp)
    expected = [i for a, n in runs for i in range(a, a + n)]
    assert _runs(start, size).tolist() == expected


def test_sections_cut_at_once_are_the_sections_one_by_one(mean_lumen):
    """The batched cut of many depths gives each depth's section as cut alone, and a
    depth outside the lumen is refused."""
    theta = np.linspace(0.1, mean_lumen.depth_range[1] - 0.1, 7)
    together = mean_lumen.sections(theta)
    for th, sec in zip(theta, together, strict=True):
        alone = mean_lumen.section(float(th))
        assert np.array_equal(alone.segments, sec.segments) and sec.theta == th
        assert sec.area > 0.1
    with pytest.raises(AnatomyError, match="the lumen reaches"):
        mean_lumen.sections([0.5, mean_lumen.depth_range[1] + 0.1])


def test_every_patch_lies_in_its_sphere_and_its_cylinder(mean_lumen):
    """The patches of the exact distance (the mean model's ordinary triangles in about
    13,000 patches): for points about the surface, each patch's sphere and flat cylinder
    are no farther than the nearest of its triangles, so that pruning by them never
    drops the nearest one."""
    rng = np.random.default_rng(11)
    pt = mean_lumen._patches
    assert 8 <= np.diff(pt.first).mean() <= 20
    v = mean_lumen.vertices
    pick = rng.integers(0, len(v), 4)
    points = v[pick] + mean_lumen._pseudonormals[2][pick] * rng.uniform(-0.5, 0.5, (4, 1))
    tri = v[mean_lumen.faces[pt.faces]]
    for p in points:
        dist, _, _ = _point_triangle(p[None, None, :], tri[None])
        nearest = np.minimum.reduceat(dist[0], pt.first[:-1])
        sphere = np.linalg.norm(p - pt.centre, axis=1) - pt.reach
        assert np.all(sphere <= nearest + 1e-12)
        assert _within_disks(p - pt.centre, pt.normal, pt.half_height, pt.radius, nearest).all()


def test_smallest_clearance_is_the_exact_minimum_per_group(mean_lumen):
    line = mean_lumen.wall_points("centre")[5:400:3]
    radius = np.full(len(line), 0.2)
    groups = np.repeat(np.arange(3), [40, 40, len(line) - 80])
    tube = mean_lumen.smallest_clearance(line, radius, groups)
    d, _, _ = mean_lumen.signed_distance(line)
    for g in range(3):
        exact = d[groups == g] - 0.2
        assert tube.clearance[g] == pytest.approx(exact.min(), abs=1e-12)
        assert tube.along[groups == g][tube.point[g] - np.flatnonzero(groups == g)[0]] == (
            pytest.approx(exact.min(), abs=1e-12)
        )
        # elsewhere an upper bound
        assert np.all(tube.along[groups == g] >= exact - 1e-12)
    # the search's upper bounds (the plane search ranks by them): at least the exact
    # values, equal to them on almost every point of the centre line
    rough = mean_lumen.smallest_clearance(line, radius, groups, exact=False).along
    assert np.all(rough >= d - 0.2 - 1e-12)
    assert np.mean(np.abs(rough - (d - 0.2)) < 1e-12) >= 0.95


# --------------------------------------------------------------------------- the frame
def test_mean_model_measures(mean_lumen):
    """The figures of the published model (its README, measured on the same STL)."""
    summary = mean_lumen.to_dict()
    assert summary["volume_mm3"] == pytest.approx(33.40, abs=0.01)
    assert summary["duct_length_centre_mm"] == pytest.approx(22.64, rel=0.01)
    assert 660 < summary["depth_deg"] < 675  # "about 671 degrees"
    assert summary["winding"] == "counter-clockwise"
    prof = mean_lumen.profile
    # the centre line dips about 0.3 mm in the first half turn, then rises about 2.4 mm
    z = prof["z_mm"]
    half = prof["theta_rad"] <= math.pi
    assert 0.15 < z[0] - z[half].min() < 0.45
    assert 1.8 < z[-1] - z[half].min() < 2.6
    assert 0.75 < np.nanmin(prof["height_mm"]) and np.nanmax(prof["height_mm"]) < 1.95


@settings(max_examples=3, deadline=None)
@given(
    seed=st.integers(0, 2**16),
    shift=st.tuples(*(st.floats(-50.0, 50.0),) * 3),
)
def test_frame_found_is_invariant_to_pose_and_unit(mean_surface, mean_lumen, seed, shift):
    """The CCS found from the model rotated, moved and given in metres is the one found
    from the file as published: axis within 0.5°, rise within 0.02 mm."""
    from scipy.spatial.transform import Rotation

    v, f, _ = mean_surface
    rot = Rotation.random(random_state=seed).as_matrix()
    moved = (v @ rot.T + np.asarray(shift)) / 1000.0  # in metres
    frame = find_frame(moved, f, mm_per_unit=1000.0)
    axis_expected = rot @ mean_lumen.frame.axis
    angle = math.degrees(math.acos(min(1.0, float(frame.axis @ axis_expected))))
    assert angle < 0.5
    lumen = Lumen.in_ccs(frame.to_ccs(moved), f, frame)
    a, b = mean_lumen.profile, lumen.profile
    n = min(len(a["z_mm"]), len(b["z_mm"]))
    assert np.nanmax(np.abs(a["z_mm"][:n] - b["z_mm"][:n])) < 0.02
    # the same points in the CCS either way
    assert np.allclose(frame.to_ccs(moved), mean_lumen.vertices, atol=0.05)


def test_frame_ccs_refuses_an_origin_off_the_axis():
    with pytest.raises(AnatomyError, match="not the modiolar axis"):
        import_cochlea(MEAN, frame="ccs")


# --------------------------------------------------------------------------- surfaces
def _write_stl(path: Path, vertices: np.ndarray, faces: np.ndarray) -> Path:
    """A binary STL, written with trimesh (as fluidrod's exports are)."""
    import trimesh

    trimesh.Trimesh(vertices, faces, process=False).export(path, file_type="stl")
    return path


def _box_tube():
    """A small closed tube (a box), outward faces."""
    import trimesh

    mesh = trimesh.creation.box(extents=(6.0, 2.0, 1.0))
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def test_surface_checks_name_what_is_wrong():
    v, f = _box_tube()
    check_surface(v, f)
    with pytest.raises(AnatomyError, match="not closed"):
        check_surface(v, f[1:])
    flipped = f.copy()
    flipped[0] = flipped[0, ::-1]
    with pytest.raises(AnatomyError, match="inconsistent orientation"):
        check_surface(v, flipped)
    with pytest.raises(AnatomyError, match="point inwards"):
        check_surface(v, f[:, ::-1])
    two = np.vstack([v, v + 10.0])
    with pytest.raises(AnatomyError, match="2 separate bodies"):
        check_surface(two, np.vstack([f, f + len(v)]))
    import trimesh

    torus = trimesh.creation.torus(major_radius=3.0, minor_radius=0.8)
    with pytest.raises(AnatomyError, match="genus is 1"):
        check_surface(torus.vertices, torus.faces)
    with pytest.raises(AnatomyError, match="not finite"):
        check_surface(np.where(v == v[0], np.nan, v), f)


def test_surface_units_are_checked(tmp_path, mean_surface):
    v, f, _ = mean_surface
    path = _write_stl(tmp_path / "metres.stl", v / 1000.0, f)
    with pytest.raises(AnatomyError, match="looks like m: give --units m"):
        read_surface(path)
    _, _, mm = read_surface(path, "m")
    assert mm == 1000.0
    with pytest.raises(AnatomyError, match="is the unit right"):
        read_surface(path, "um")
    with pytest.raises(fr.InputError, match="expected a surface"):
        read_surface(tmp_path / "x.igs")
    with pytest.raises(fr.InputError, match="no such file"):
        read_surface(tmp_path / "x.step")


def test_stl_round_trip(tmp_path, mean_surface):
    v, f, _ = mean_surface
    path = _write_stl(tmp_path / "copy.stl", v, f)
    v2, f2, _ = read_surface(path)
    assert len(f2) == len(f)
    assert np.allclose(np.sort(v2, axis=0), np.sort(v, axis=0), atol=1e-5)  # float32 in STL


def test_anatomy_file_round_trip_with_its_lumen(tmp_path, mean_anatomy):
    path = save_anatomy(mean_anatomy, tmp_path / "mean.toml")
    back = load_anatomy_file(path)
    assert back.lumen_pose == mean_anatomy.lumen_pose
    assert np.array_equal(back.lumen.vertices, mean_anatomy.lumen.vertices)
    assert np.array_equal(back.lumen.faces, mean_anatomy.lumen.faces)
    assert np.allclose(back.inner.points, mean_anatomy.inner.points)
    text = path.read_text()
    assert "[lumen.profile]" in text and "duct_length_lateral_mm" in text
    # written again, the file says the same
    again = save_anatomy(back, tmp_path / "again.toml").read_text()

    def strip(text: str) -> list[str]:
        skip = ("command", "file", "sha256")
        return [ln for ln in text.splitlines() if not ln.startswith(skip)]

    assert strip(again) == strip(text)
    sidecar = tmp_path / "mean.lumen.npz"
    data = bytearray(sidecar.read_bytes())
    data[len(data) // 2] ^= 0xFF
    sidecar.write_bytes(bytes(data))
    with pytest.raises(AnatomyError, match="SHA-256 differs"):
        load_anatomy_file(path)


# --------------------------------------------------------------------------- 2D walls
def test_crossings_are_exact_segment_intersections():
    a = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    b = np.array([[1.5, -1.0], [1.5, 1.0]])
    assert first_crossing(a, b) == (1, 0)
    assert first_crossing(a, b + [5.0, 0.0]) is None
    i, _ = crossings(a, a)  # neighbours share an end: no crossing
    assert i.size == 0


def test_walls_of_more_than_two_turns_are_accepted():
    """A planar spiral of 2.5 turns is no crossing: the check is segment intersection,
    not the nearest inner-wall point (which, beyond about a turn, lies a turn back)."""
    theta = np.linspace(0.0, 5 * math.pi, 3000)
    lateral = 4.5 * np.exp(-0.09 * theta)
    modiolar = lateral - 0.9 * np.exp(-0.05 * theta)
    inner = np.column_stack([modiolar * np.cos(theta), modiolar * np.sin(theta)])
    outer = np.column_stack([lateral * np.cos(theta), lateral * np.sin(theta)])
    fitted = anatomy_from_points(inner, outer, tolerance=0.1)
    turn = math.degrees(fitted.inner.theta[-1] - fitted.inner.theta[0])
    assert turn > 800 and fitted.outer.length > 30.0
    crossed = outer.copy()
    crossed[1500:1560] = inner[1500:1560] * 0.9  # through the inner wall
    with pytest.raises(AnatomyError, match="crosses the inner wall"):
        anatomy_from_points(inner, crossed, tolerance=0.1)


# --------------------------------------------------------------------------- 3D clearance
def _extruded(anatomy, floor: float, roof: float, extension: float):
    """A lumen extruded from an anatomy's planar walls (extended straight back) between
    a flat floor and roof, in a CCS about the spiral's hole."""
    # the walls' points correspond by index (the inner wall is the outer's offset), each
    # extended straight back along the same tangent by the same steps
    u = np.linspace(-extension, 0.0, 41)[:-1]
    t0 = anatomy.inner.theta[0]
    back = u[:, None] * np.array([math.cos(t0), math.sin(t0)])
    a = np.vstack([anatomy.inner.points[0] + back, anatomy.inner.points])
    b = np.vstack([anatomy.outer.points[0] + back, anatomy.outer.points])
    n = len(a)
    ring = np.stack(
        [
            np.column_stack([a, np.full(n, floor)]),
            np.column_stack([b, np.full(n, floor)]),
            np.column_stack([b, np.full(n, roof)]),
            np.column_stack([a, np.full(n, roof)]),
        ],
        axis=1,
    )  # (n, 4, 3)
    from fluidrod.io.export import _loft

    mesh = _loft(ring)
    vertices = np.asarray(mesh.vertices)
    frame = find_frame(vertices, np.asarray(mesh.faces))
    centre = frame.origin * [1.0, 1.0, 0.0]
    frame = CochlearFrame(np.eye(3), centre)
    lumen = Lumen.in_ccs(np.asarray(mesh.vertices) - centre, np.asarray(mesh.faces), frame)
    pose = PlanarPose(0.0, (float(centre[0]), float(centre[1])), False)
    return lumen, pose


@pytest.fixture(scope="module")
def escude_extruded():
    anat = escude_anatomy(9.23, math.radians(540.0))
    lumen, pose = _extruded(anat, -3.0, 3.0, 4.0)
    from dataclasses import replace

    return replace(anat, lumen=lumen, lumen_pose=pose), pose


@pytest.fixture(scope="module")
def escude_design():
    return fr.design_carrier(escude_anatomy(9.23), kind="curved", scale=1.0)


def test_an_extruded_planar_lumen_gives_the_planar_clearances(escude_extruded, escude_design):
    """Floor and roof far away: the 3D clearance of every step is the planar distance of
    the same axis points to the walls less the radius, to the triangulation."""
    anat, pose = escude_extruded
    result = escude_design
    plan = fr.plan_insertion(result.design, anat, rule="centred")
    check = plan_clearance_3d(result.design, anat, plan, InsertionPlane(0.0, 0.0))
    inner = anat.inner_distance(4.0)
    outer = anat.outer_distance(4.0)
    for step in check.steps:
        xy = step.centreline_ccs[:, :2] + np.asarray(pose.translation)
        planar = np.minimum(inner(xy)[0], outer(xy)[0]) - step.radius
        assert step.clearance == pytest.approx(planar.min(), abs=2e-6)
        assert step.binding in ("modiolar", "lateral")
        assert np.all(np.abs(step.centreline_ccs[:, 2]) < 1e-12)


def test_a_low_roof_binds_and_the_plane_search_centres_the_carrier(escude_extruded, escude_design):
    anat0, _ = escude_extruded
    result = escude_design
    radius = float(np.max(result.design.geometry.radius(result.design.geometry.sample_points(65))))
    lumen, pose = _extruded(anat0, -radius - 0.1, radius + 0.05, 4.0)
    from dataclasses import replace

    anat = replace(anat0, lumen=lumen, lumen_pose=pose)
    plan = fr.plan_insertion(result.design, anat, rule="centred")
    check = plan_clearance_3d(result.design, anat, plan, InsertionPlane(0.0, 0.0))
    assert check.binding.binding == "roof"
    assert check.clearance == pytest.approx(0.05, abs=0.01)
    best = fr.best_insertion_plane(result.design, anat, plan)
    # the plane moves down towards the middle of floor and roof: 0.075 mm each side
    assert best.plane.height == pytest.approx(-0.025, abs=0.01)
    assert best.clearance == pytest.approx(0.075, abs=0.01)


def test_coordinate_space_is_read_from_a_mesh_files_header(tmp_path):
    """3D Slicer's SPACE= tag in a binary STL's header, an ASCII STL's first line and a
    PLY's comment; none where the file names none."""
    files = {
        "binary.stl": b"3D Slicer output. SPACE=RAS".ljust(80, b" ") + bytes(4),
        "ascii.stl": b"solid 3D Slicer output. SPACE=LPS\nendsolid\n",
        "mesh.ply": b"ply\nformat ascii 1.0\ncomment SPACE=RAS\nend_header\n",
        "plain.stl": bytes(84),
    }
    for name, data in files.items():
        (tmp_path / name).write_bytes(data)
    assert [coordinate_space(tmp_path / n) for n in files] == ["RAS", "LPS", "RAS", None]


def test_a_ras_segmentation_exports_ras_files(tmp_path, escude_extruded, escude_design):
    """A surface whose header says SPACE=RAS: the import records it, and the exported
    carrier and centre line name it, in the source's frame (the curve read back and
    taken to the CCS is the step's centre line)."""
    anat0, _ = escude_extruded
    lumen = anat0.lumen
    import trimesh

    mesh = trimesh.Trimesh(lumen.frame.from_ccs(lumen.vertices), lumen.faces, process=False)
    stl = bytes(mesh.export(file_type="stl"))
    source = tmp_path / "ras.stl"
    source.write_bytes(b"segmentation SPACE=RAS".ljust(80, b" ") + stl[80:])
    anat = import_cochlea(source)
    assert anat.extra["lumen_source"]["source"]["coordinate_space"] == "RAS"
    design = escude_design.design
    plan = fr.plan_insertion(design, anat, rule="centred")
    check = plan_clearance_3d(design, anat, plan)
    manifest = export_plan_3d(check, anat, tmp_path / "out")
    last = max(st.step for st in check.steps if st is not None)
    assert f"step-{last:02d}.mrk.json" in manifest["files"]
    assert b"SPACE=RAS" in (tmp_path / "out" / f"step-{last:02d}.stl").read_bytes()[:80]
    path = tmp_path / "out" / f"step-{last:02d}.mrk.json"
    assert json.loads(path.read_text())["markups"][0]["coordinateSystem"] == "RAS"
    step = check.steps[last - 1]
    back = anat.lumen.frame.to_ccs(read_point_list(path))
    assert np.allclose(back, step.centreline_ccs, atol=1e-9)


def test_place_in_plane_is_rigid():
    pose = PlanarPose(0.7, (1.0, -2.0), True)
    rng = np.random.default_rng(3)
    pts = rng.normal(size=(30, 2))
    placed = place_in_plane(pts, pose, (0.3, -0.1), 0.4, InsertionPlane(0.5, math.radians(17.0)))
    d2 = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    d3 = np.linalg.norm(placed[:, None] - placed[None], axis=2)
    assert np.allclose(d2, d3, atol=1e-12)


def test_parse_angle():
    assert parse_angle("360deg", "x") == pytest.approx(2 * math.pi)
    assert parse_angle("1.25 turns", "x") == pytest.approx(2.5 * math.pi)
    assert parse_angle("2 rad", "x") == 2.0
    for bad in ("360", "deg", "3,5deg", "1 parsec"):
        with pytest.raises(fr.InputError):
            parse_angle(bad, "--depth")


# --------------------------------------------------------------------------- the CLI
@pytest.fixture(scope="module")
def imported(tmp_path_factory):
    out = tmp_path_factory.mktemp("mean3d")
    # (--frame scanner: the file in the scanner's frame, the CCS found, as by default)
    args = ["cochlea", "import", str(MEAN), "--frame", "scanner", "--out", str(out / "mean.toml")]
    assert main([*args, "--json"]) == 0
    return out


def test_cli_import_and_3d_insert(imported, capsys):
    capsys.readouterr()
    folder = imported
    assert (
        main(["design", str(folder / "mean.toml"), "--scale", "1", "--out", str(folder / "d")]) == 0
    )
    capsys.readouterr()
    # the design file records the plane its 3D design chose; insert plans in it by default
    designed = fr.load_design(folder / "d" / "design.toml")
    planned = json.loads((folder / "d" / "plan.json").read_text())
    assert designed.insertion_plane is not None
    assert designed.insertion_plane[0] == pytest.approx(planned["plane"]["height_mm"], abs=1e-9)
    code = main(
        [
            "insert",
            str(folder / "d" / "design.toml"),
            "--anatomy",
            str(folder / "mean.toml"),
            "--rule",
            "centred",
            "--json",
            "--export-3d",
            str(folder / "stl"),
        ]
    )
    assert code == 0
    captured = capsys.readouterr()
    out = json.loads(captured.out)
    assert "the design's insertion plane" in captured.err
    assert "pressures follow" not in captured.err  # (centred, as the design's plan)
    assert out["plane"]["height_mm"] == pytest.approx(planned["plane"]["height_mm"], abs=1e-9)
    assert out["clearance_3d_mm"] == pytest.approx(planned["clearance_3d_mm"], abs=1e-9)
    assert out["clearance_3d_mm"] is not None and out["feasible_3d"] in (True, False)
    assert out["binding_3d"]["part"] in ("modiolar", "lateral", "floor", "roof")
    step = out["steps"][-1]
    assert len(step["centreline_ccs_mm"]) == len(step["radius_mm"]) > 10
    assert step["clearance_3d_mm"] >= out["clearance_3d_mm"]
    # the exported carrier lies in the lumen, in the source's frame: its surface's
    # smallest signed distance is the step's 3D clearance (to the mesh's chords)
    anatomy = load_anatomy_file(folder / "mean.toml")
    assert anatomy.extra["lumen_source"]["frame"]["mode"] == "found"
    lumen = anatomy.lumen
    v, _, _ = read_surface(folder / "stl" / "step-10.stl")
    d, _, _ = lumen.signed_distance(lumen.frame.to_ccs(v))
    assert d.min() == pytest.approx(step["clearance_3d_mm"], abs=0.01)
    manifest = json.loads((folder / "stl" / "manifest.json").read_text())
    assert "step-10.stl" in manifest["files"] and "step-10.mrk.json" in manifest["files"]
    # the paper's rule (the default) is not the design's: a note says so
    args = ["insert", str(folder / "d" / "design.toml"), "--anatomy", str(folder / "mean.toml")]
    assert main([*args, "--json"]) == 0
    assert "this plan's pressures follow --rule paper" in capsys.readouterr().err
    # the centre line as a 3D Slicer curve, in the source's frame: read back, it is the
    # step's centre line; the mean model's STL names no coordinate system, so the curve
    # says LPS (as 3D Slicer takes such a mesh) and the STL's header names none
    curve = json.loads((folder / "stl" / "step-10.mrk.json").read_text())["markups"][0]
    assert curve["type"] == "Curve" and curve["coordinateSystem"] == "LPS"
    points = lumen.frame.to_ccs(read_point_list(folder / "stl" / "step-10.mrk.json"))
    assert np.allclose(points, step["centreline_ccs_mm"], atol=1e-9)
    assert b"SPACE=" not in (folder / "stl" / "step-10.stl").read_bytes()[:80]


def test_cli_planar_insert_has_null_3d_keys(capsys):
    assert main(["insert", "paper-curved", "--json", "--steps", "3"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["clearance_3d_mm"] is None and out["feasible_3d"] is None
    assert all(
        s["clearance_3d_mm"] is None and s["centreline_ccs_mm"] is None for s in out["steps"]
    )
    assert main(["insert", "paper-curved", "--steps", "3", "--plane-height", "0.1mm"]) == 2
    assert "no 3D lumen" in capsys.readouterr().err


def test_wall_points_with_a_varying_z_are_refused(tmp_path):
    """An x, y, z CSV is not flattened silently."""
    from fluidrod.io.anatomy_file import read_wall_points

    path = tmp_path / "xyz.csv"
    path.write_text("x_mm,y_mm,z_mm\n0,0,0\n1,0,0.1\n2,0.1,0.3\n")
    with pytest.raises(AnatomyError, match=r"z varies by 0\.3 mm"):
        read_wall_points(path)
    flat = tmp_path / "flat.csv"
    flat.write_text("x_mm,y_mm,z_mm\n0,0,1\n1,0,1\n")
    assert read_wall_points(flat).shape == (2, 2)


def test_angular_depth_in_a_lumen_is_the_ccs_polar_angle(mean_anatomy):
    from fluidrod.anatomy.depth import angular_depth, duct_length

    lumen, pose = mean_anatomy.lumen, mean_anatomy.lumen_pose
    theta = np.linspace(0.05, lumen.depth_range[1] - 0.05, 400)
    xy = lumen.centre_line(theta)[:, :2]
    # the planar anatomy frame's points: the pose's inverse (rotate, translate, mirror)
    c, s = math.cos(pose.rotation), math.sin(pose.rotation)
    planar = np.column_stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]])
    planar = planar + np.asarray(pose.translation)
    if pose.mirrored:
        planar[:, 1] = -planar[:, 1]
    np.testing.assert_allclose(pose.to_ccs_xy(planar), xy, atol=1e-9)
    depth = angular_depth(mean_anatomy, planar)
    # the centre line's own depths, past one turn too, to its sections' placement
    assert np.max(np.abs(depth - theta)) < math.radians(0.5)
    # at 9.5:1 the same (lengths scaled, angles not)
    big = mean_anatomy.at_scale(9.5)
    np.testing.assert_allclose(angular_depth(big, 9.5 * planar), depth, atol=1e-9)
    length, source = duct_length(mean_anatomy)
    assert length == pytest.approx(lumen.duct_length("lateral")) and "3D lumen" in source


def test_offset_and_plane_chosen_together_beat_the_planar_offset(mean_anatomy):
    """The joint search's objective (the smaller of the planar and the 3D margin) at its
    offset is at least the planar design's, which it also tried; the plane is each
    offset's best, checked exactly."""
    from fluidrod.design.in_lumen import design_in_lumen

    d = design_in_lumen(mean_anatomy, kind="curved", scale=1.0)
    planar_j = min(
        d.planar.min_margin, d.planar_three_d.clearance - d.planar_three_d.required_clearance
    )
    assert d.margin >= planar_j - 1e-12
    assert d.three_d.clearance >= d.planar_three_d.clearance - 1e-3
    assert d.result.feasible and d.three_d.feasible
    lo, hi = d.planar.offset_range
    assert lo <= d.result.offset <= hi
    again = fr.plan_clearance_3d(d.result.design, mean_anatomy, d.result.plan, d.three_d.plane)
    assert again.clearance == pytest.approx(d.three_d.clearance, abs=1e-9)


def test_floor_and_roof_along_the_carrier_bound_its_3d_clearance(mean_anatomy, tmp_path):
    """Unrolled along the carrier of its binding step, the vertical gaps to the floor and
    the roof (in the sections) less the radius are at least the 3D clearance (a distance
    along z is at least the distance to the surface), and the figure draws them."""
    from matplotlib.figure import Figure

    from fluidrod.apps.plots import plot_carrier_in_lumen

    res = fr.design_carrier(mean_anatomy, kind="curved", scale=1.0)
    check = fr.best_insertion_plane(res.design, mean_anatomy, res.plan)
    worst = check.binding
    axis = worst.centreline_ccs / check.scale
    radius = worst.radius / check.scale
    depth, floor, roof = mean_anatomy.lumen.floor_roof_along(axis)
    assert np.all(np.diff(depth) > 0) and np.all(np.isfinite(floor) & np.isfinite(roof))
    gap = np.minimum(axis[:, 2] - floor, roof - axis[:, 2]) - radius
    assert gap.min() >= worst.clearance / check.scale - 2e-3
    fig = plot_carrier_in_lumen(check, mean_anatomy, tmp_path / "lumen3d.png")
    assert isinstance(fig, Figure) and len(fig.axes) == 2 and all(a.has_data() for a in fig.axes)


def test_cli_contact_in_3d_reports_the_floor_and_roof_forces(imported, capsys):
    """`fluidrod contact --anatomy 3D.toml`: beside the in-plane equilibrium, the free
    part's 3D clearance in its plane, and where a plane raised into the roof makes it
    touch, the roof's out-of-plane force; the plane options are refused for a planar
    anatomy."""
    folder = imported
    design = folder / "contact-design.toml"
    fr.save_design(
        fr.design_carrier(load_anatomy_file(folder / "mean.toml"), scale=1.0).design, design
    )
    args = ["contact", str(design), "--anatomy", str(folder / "mean.toml"), "--free-length", "60%"]
    capsys.readouterr()
    assert main([*args, "--pressure", "0.3bar", "--json"]) == 0
    clear = json.loads(capsys.readouterr().out)["three_d"]
    assert clear["clearance_3d_mm"] > 0 and clear["out_of_plane_contact"] is None
    assert main([*args, "--pressure", "0.3bar", "--plane-height", "0.1mm", "--json"]) == 0
    touching = json.loads(capsys.readouterr().out)["three_d"]
    assert touching["clearance_3d_mm"] < 0 and touching["binding_3d"]["part"] == "roof"
    assert touching["out_of_plane_contact"]["max_force_at_1to1_mN"] > 0
    assert (
        main(
            [
                "contact",
                "paper-curved",
                "--free-length",
                "50%",
                "--pressure",
                "1bar",
                "--best-plane",
            ]
        )
        == 2
    )


def test_the_step_file_imports_as_the_stl_does(mean_lumen):
    """The published STEP solid, read through gmsh (its unmeshable sliver face joined into
    a seam), is a closed surface whose frame, rise, volume and duct length are the STL's."""
    pytest.importorskip("gmsh")
    step = MEAN.with_suffix(".STEP")
    v, f, mm = read_surface(step)
    assert mm == 1.0
    check_surface(v, f)  # closed, manifold, outward, one body
    frame = find_frame(v, f)
    lumen = Lumen.in_ccs(frame.to_ccs(v), f, frame)
    angle = math.degrees(math.acos(min(1.0, abs(float(frame.axis @ mean_lumen.frame.axis)))))
    assert angle < 0.5
    assert lumen.volume == pytest.approx(mean_lumen.volume, rel=5e-3)
    rise = lambda lu: float(np.ptp(lu.profile["z_mm"]))  # noqa: E731
    assert rise(lumen) == pytest.approx(rise(mean_lumen), abs=0.02)
    assert lumen.duct_length("lateral") == pytest.approx(
        mean_lumen.duct_length("lateral"), rel=1e-2
    )
