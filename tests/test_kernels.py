"""The wall-distance kernels: the numba and NumPy versions agree, and both are exact."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidrod.numerics import kernels
from fluidrod.numerics.curves import PlanarCurve, WallDistance, _Grid, point_to_polyline_distance
from fluidrod.planning.walls import WallTables

numba = pytest.importorskip("numba")  # part of the `fast` extra, which `dev` installs


def _spiral(turn: float, n: int) -> PlanarCurve:
    s = np.linspace(0.0, 30.0, n)
    return PlanarCurve.from_angle(s, turn * s / 30.0, np.full(n, turn / 30.0))


def _planned_walls(design, anatomy):
    """The wall distances a plan of ``design`` in ``anatomy`` tabulates (built by a
    short plan), its stylet tip (mm) and direction (rad)."""
    import fluidrod as fr

    tables = WallTables()
    plan = fr.plan_insertion(design, anatomy, steps=2, tables=tables)  # builds the tables
    (inner, outer), *_ = fr.planning.insertion.plan_walls(design, anatomy, plan, tables)
    a = design.target_offset
    x0, y0, t0 = anatomy.at_scale(design.scale).inner.at(0.0)
    return inner, outer, (float(x0 + a * np.sin(t0)), float(y0 - a * np.cos(t0))), float(t0)


@pytest.fixture(params=[True, False], ids=["numba", "numpy"])
def either_kernels(request):
    """Each kernel set in turn (the numba ones are restored afterwards)."""
    kernels.use_numba(request.param)
    yield request.param
    kernels.use_numba(True)


@pytest.fixture
def numpy_kernels():
    kernels.use_numba(False)
    yield
    kernels.use_numba(True)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.0, 6.0),
    n=st.integers(3, 400),
    free_side=st.sampled_from([1.0, -1.0]),
)
def test_projection_numba_equals_numpy(seed, turn, n, free_side):
    rng = np.random.default_rng(seed)
    wall = WallDistance(_spiral(turn, n), free_side)
    points = rng.uniform(-20.0, 40.0, (257, 2))
    _, vertex = wall._tree().query(points)
    args = (points, vertex, wall._pts, wall._seg, wall._seg_len2, wall._vertex_s, free_side)
    assert kernels.use_numba(True)
    d_nb, s_nb = kernels.project_on_segments(*args)
    d_np, s_np = kernels.project_on_segments_numpy(*args)
    np.testing.assert_allclose(d_nb, d_np, rtol=0, atol=1e-12)
    np.testing.assert_allclose(s_nb, s_np, rtol=0, atol=1e-12)


def test_the_numba_loops_read_the_wall_table_in_its_order():
    from fluidrod.numerics import _numba_loops

    positions = [getattr(_numba_loops, "_" + name.upper()) for name in kernels.WallTable._fields]
    assert positions == list(range(len(kernels.WallTable._fields)))
    assert _numba_loops._STACK == len(kernels.WallTable._fields)


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.0, 12.0),
    n=st.integers(1, 600),
    spread=st.floats(0.01, 100.0),
)
def test_nearest_vertex_numba_equals_the_tree(seed, turn, n, spread):
    """The box tree's search finds a vertex as near as the k-d tree's, for points on,
    near and far from the polyline, and for any number of vertices (leaves partly empty)."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    vertices = np.ascontiguousarray(_spiral(turn, n).points + rng.normal(scale=0.05, size=(n, 2)))
    points = np.concatenate(
        [
            vertices[rng.integers(0, n, 50)] + rng.normal(scale=spread, size=(50, 2)),
            vertices[rng.integers(0, n, 5)],  # on a vertex: distance 0
        ]
    )
    tree = cKDTree(vertices)
    assert kernels.use_numba(True)
    boxes = kernels.vertex_boxes(vertices)
    # the compiled tree is the NumPy one
    numpy_boxes = kernels.vertex_boxes_numpy(vertices, boxes.depth)
    assert np.array_equal(boxes.lower, numpy_boxes.lower)
    assert np.array_equal(boxes.upper, numpy_boxes.upper)
    found = kernels.nearest_vertex(points, vertices, lambda: boxes, lambda: tree)
    ref = kernels.nearest_vertex_numpy(points, tree)

    def distance(idx):
        return np.hypot(*(points - vertices[idx]).T)

    np.testing.assert_allclose(distance(found), distance(ref), rtol=0, atol=1e-12)
    # every box holds its vertices and its children's boxes
    first = 2**boxes.depth - 1
    for leaf in range(first, len(boxes.lower)):
        run = vertices[(leaf - first) * kernels.LEAF_SIZE :][: kernels.LEAF_SIZE]
        if len(run):
            assert np.all(run >= boxes.lower[leaf]) and np.all(run <= boxes.upper[leaf])
    for k in range(first):
        for child in (2 * k + 1, 2 * k + 2):
            assert np.all(boxes.lower[k] <= boxes.lower[child])
            assert np.all(boxes.upper[k] >= boxes.upper[child])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), spacing=st.floats(0.05, 3.0))
def test_bilinear_numba_equals_numpy_inside_and_outside(seed, spacing):
    rng = np.random.default_rng(seed)
    grid = _Grid(np.array([-3.0, 2.0]), np.array([7.0, 9.0]), spacing)
    grid.values = rng.normal(size=tuple(grid.shape))
    # a third of the points outside the grid (extrapolated from the border cells)
    points = rng.uniform([-6.0, -1.0], [10.0, 12.0], (300, 2))
    v_nb, in_nb = kernels.bilinear(grid.values, grid.origin, grid.spacing, points)
    v_np, in_np = kernels.bilinear_numpy(grid.values, grid.origin, grid.spacing, points)
    np.testing.assert_array_equal(in_nb, in_np)
    np.testing.assert_allclose(v_nb, v_np, rtol=0, atol=1e-12)
    assert 0 < in_nb.sum() < len(points)


def test_bilinear_reproduces_a_linear_function_exactly():
    grid = _Grid(np.array([0.0, 0.0]), np.array([5.0, 4.0]), 0.5)
    nodes = grid.nodes()
    grid.values = 2.0 * nodes[..., 0] - 3.0 * nodes[..., 1] + 1.0
    points = np.random.default_rng(3).uniform(0.0, 4.0, (100, 2))
    values, inside = grid.lookup(points)
    assert inside.all()
    np.testing.assert_allclose(values, 2.0 * points[:, 0] - 3.0 * points[:, 1] + 1.0, atol=1e-12)


def test_wall_distance_is_exact_to_the_polyline(either_kernels):
    curve = _spiral(4.0, 3001)
    wall = WallDistance(curve, +1.0)
    rng = np.random.default_rng(11)
    # points near the wall, where the two segments at the nearest vertex hold the
    # nearest point (the wall's radius of curvature, 7.5 mm, is far larger)
    # (off a point inside a segment: off a vertex, the two segments there tie)
    foot = rng.integers(5, 2995, 200)
    along = curve.points[foot + 1] - curve.points[foot]
    normal = np.column_stack([-along[:, 1], along[:, 0]]) / np.hypot(*along.T)[:, None]
    offset = rng.uniform(-2.0, 2.0, 200)
    points = curve.points[foot] + 0.37 * along + offset[:, None] * normal
    signed, s = wall(points)
    dist, side, s_ref = point_to_polyline_distance(points, curve.points)
    np.testing.assert_allclose(signed, side * dist, atol=1e-12)
    np.testing.assert_allclose(signed, offset, atol=1e-12)
    np.testing.assert_allclose(s, s_ref, atol=1e-9)


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), spread=st.floats(0.05, 30.0), rows=st.integers(1, 9))
def test_smallest_clearance_is_exact_with_either_kernels(seed, spread, rows):
    """The smallest clearance of outlines (table, candidates, exact distances) is the same
    with either kernel set and the exact smallest distance to the polyline, for outlines
    within the fine table, the coarse one and beyond both."""
    rng = np.random.default_rng(seed)
    curve = _spiral(4.0, 1501)
    wall = WallDistance(curve, -1.0)
    wall.build_field(np.array([-12.0, -4.0]), np.array([14.0, 22.0]), spacing=0.4, band=1.5)
    # rows off the wall's middle (beyond its ends the signed distance jumps)
    foot = rng.integers(300, 1200, rows)
    along = np.linspace(0.0, 3.0, 40)
    points = (
        curve.points[foot][:, None, :]
        + along[None, :, None] * np.array([0.6, 0.8])
        + rng.normal(scale=spread, size=(rows, 1, 2))
    )
    kernels.use_numba(True)
    compiled = wall.smallest(points)
    kernels.use_numba(False)
    steps = wall.smallest(points)
    kernels.use_numba(True)
    np.testing.assert_allclose(compiled[0], steps[0], rtol=0, atol=1e-12)
    np.testing.assert_array_equal(compiled[1], steps[1])
    np.testing.assert_allclose(compiled[2], steps[2], rtol=0, atol=1e-9)
    # and it is the exact smallest distance to the polyline
    dist, side, _ = point_to_polyline_distance(points.reshape(-1, 2), curve.points)
    exact = (-side * dist).reshape(rows, -1)
    near = np.abs(exact).min(axis=1) < 5.0  # the two segments at the nearest vertex hold it
    np.testing.assert_allclose(compiled[0][near], exact.min(axis=1)[near], atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.5, 6.0),
    spacing=st.floats(0.2, 1.0),
    band=st.floats(0.5, 3.0),
)
def test_fine_table_numba_equals_numpy(seed, turn, spacing, band):
    """The compiled table build (values, measured error) equals the NumPy steps."""
    rng = np.random.default_rng(seed)
    curve = _spiral(turn, int(rng.integers(200, 1500)))
    lower = np.array([-15.0, -10.0]) + rng.uniform(-2.0, 2.0, 2)
    upper = np.array([20.0, 25.0]) + rng.uniform(-2.0, 2.0, 2)
    tables = []
    for numba in (True, False):
        kernels.use_numba(numba)
        wall = WallDistance(curve, -1.0)
        wall.build_field(lower, upper, spacing=spacing, band=band)
        tables.append((wall._grids[0].values, wall.table_error))
    kernels.use_numba(True)
    (v_nb, e_nb), (v_np, e_np) = tables
    np.testing.assert_allclose(v_nb, v_np, rtol=0, atol=1e-12)
    assert e_nb == pytest.approx(e_np, rel=1e-9, abs=1e-15)
    assert e_nb > 0


@pytest.mark.parametrize("name", ["paper-curved", "synth-straight"])
def test_fused_step_clearances_equal_the_separate_kernels(name, paper_anatomy):
    """The planner's pressure scan by the fused kernels (outline and
    clearances of each load in one pass) give the values of the separate NumPy steps
    where they compute them, and the same side of the required clearance where they
    infer it from the outline's rate."""
    import fluidrod as fr
    from fluidrod.units import BAR

    design = fr.load_design(name)
    inner, outer, origin, t0 = _planned_walls(design, paper_anatomy)
    grid = np.arange(121) * 0.05 * BAR
    for lf in (0.3 * design.length, design.length):
        args = (design, lf, origin, t0, inner, outer, 3e-4, 6 * BAR)
        # a required clearance that some scanned values are within the table's error of
        kernels.use_numba(False)
        tabulated = fr.planning.insertion._StepModel(*args).clearances(grid, -1e9)[0]
        assert np.all(fr.planning.insertion._StepModel(*args).clearances(grid, -1e9)[2])
        req = float(tabulated[60])
        kernels.use_numba(True)
        fused = fr.planning.insertion._StepModel(*args)
        scan = fused.clearances(grid, req)
        single = [fused.clearance(p, w) for p in (0.0, 0.31, 0.6) for w in (inner, outer)]
        kernels.use_numba(False)
        steps = fr.planning.insertion._StepModel(*args)
        ref = steps.clearances(grid, req)
        ref_single = [steps.clearance(p, w) for p in (0.0, 0.31, 0.6) for w in (inner, outer)]
        kernels.use_numba(True)
        computed = scan[2]
        assert np.all(ref[2])  # the NumPy steps compute every pressure
        assert 0 < computed.sum() < len(grid) - 10  # the kernel infers many
        for c, r in zip(scan[:2], ref[:2], strict=True):
            np.testing.assert_allclose(c[computed], r[computed], rtol=0, atol=1e-9)
            np.testing.assert_array_equal(c >= req, r >= req)
        # computing every pressure gives the NumPy steps' values everywhere
        every = fr.planning.insertion._StepModel(*args).clearances(grid, req, infer=False)
        assert np.all(every[2])
        for c, r in zip(every[:2], ref[:2], strict=True):
            np.testing.assert_allclose(c, r, rtol=0, atol=1e-9)
        np.testing.assert_allclose(single, ref_single, rtol=0, atol=1e-9)
        # the rows next to a change of the joint side are computed (a plan reads them)
        joint = (scan[0] >= req) & (scan[1] >= req)
        change = np.nonzero(joint[1:] != joint[:-1])[0]
        assert np.all(computed[change]) and np.all(computed[change + 1])
        assert computed[0] and computed[-1]
        # the exact values kept for the root search: at pressures the NumPy steps keep
        # too (fewer where inferred), the same values
        assert len(steps._exact) > 6  # scanned values near the required clearance too
        assert fused._exact.keys() <= steps._exact.keys()
        for key, value in fused._exact.items():
            assert steps._exact[key] == pytest.approx(value, abs=1e-9)


def test_numpy_kernels_give_the_same_plan(numpy_kernels, paper_anatomy):
    import fluidrod as fr

    design = fr.load_design("paper-curved")
    plain = fr.plan_insertion(design, paper_anatomy, steps=4)
    assert not kernels.numba_in_use()
    kernels.use_numba(True)
    compiled = fr.plan_insertion(design, paper_anatomy, steps=4)
    for a, b in zip(plain.steps, compiled.steps, strict=True):
        assert a.pressure_grid == b.pressure_grid
        assert (a.window is None) == (b.window is None)
        if a.window is not None:
            np.testing.assert_allclose(a.window, b.window, atol=1e-9)
        assert a.inner.clearance == pytest.approx(b.inner.clearance, abs=1e-12)


@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.0, 6.0),
    n=st.integers(2, 300),
    spacing=st.floats(0.1, 2.0),
    reach=st.floats(0.5, 8.0),
)
def test_nearest_vertex_on_grid_numba_equals_the_tree(seed, turn, n, spacing, reach):
    rng = np.random.default_rng(seed)
    vertices = _spiral(turn, n).points + rng.normal(scale=0.05, size=(n, 2))
    origin = rng.uniform(-15.0, 0.0, 2)
    shape = (int(rng.integers(2, 60)), int(rng.integers(2, 60)))
    index = kernels.nearest_vertex_on_grid(vertices, origin, spacing, shape, reach)
    tree = kernels.nearest_vertex_on_grid_numpy(vertices, origin, spacing, shape, reach)
    gx = origin[0] + spacing * np.arange(shape[0])
    gy = origin[1] + spacing * np.arange(shape[1])
    nodes = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)

    def distance(idx):
        return np.hypot(*(nodes - vertices[np.maximum(idx, 0)]).transpose(2, 0, 1))

    # the same nodes have a vertex within reach (up to round-off at exactly the reach)
    d_tree = np.where(tree >= 0, distance(tree), np.inf)
    clear = np.abs(d_tree - reach) > 1e-9
    np.testing.assert_array_equal((index >= 0)[clear], (tree >= 0)[clear])
    # and the vertex found is as near as the tree's (ties may pick another index)
    both = (index >= 0) & (tree >= 0)
    np.testing.assert_allclose(distance(index)[both], distance(tree)[both], rtol=0, atol=1e-12)
    assert np.all(distance(index)[index >= 0] < reach)
    # the compiled search (runs of vertices skipped by their boxes) finds the first of
    # the nearest vertices, as comparing every vertex in order does
    d2 = ((nodes[:, :, None, :] - vertices[None, None]) ** 2).sum(axis=-1)
    first = np.where(d2.min(axis=-1) < reach**2, d2.argmin(axis=-1), -1)
    np.testing.assert_array_equal(index[clear], first[clear])
    # only the wanted nodes
    wanted = rng.random(shape) < 0.5
    for impl in (kernels.nearest_vertex_on_grid, kernels.nearest_vertex_on_grid_numpy):
        part = impl(vertices, origin, spacing, shape, reach, wanted)
        assert np.all(part[~wanted] == -1)
        keep = wanted & clear
        np.testing.assert_array_equal((part >= 0)[keep], (tree >= 0)[keep])


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    rows=st.integers(1, 7),
    n=st.integers(2, 300),
    x0=st.floats(-50.0, 50.0),
    y0=st.floats(-50.0, 50.0),
)
def test_arc_quadrature_numba_equals_numpy(seed, rows, n, x0, y0):
    rng = np.random.default_rng(seed)
    s = np.cumsum(rng.uniform(0.01, 2.0, n)) - 0.01
    # smooth angles and, in the last row, equal neighbours (the sinc's removable point)
    theta = np.cumsum(rng.normal(scale=0.2, size=(rows, n)), axis=1)
    theta[-1, n // 2 :] = theta[-1, n // 2]
    x_nb, y_nb = kernels.integrate_tangent_arcs(s, theta, x0, y0)
    x_np, y_np = kernels.integrate_tangent_arcs_numpy(s, theta, x0, y0)
    scale = 1e-12 * (1.0 + abs(x0) + abs(y0) + s[-1])
    np.testing.assert_allclose(x_nb, x_np, rtol=0, atol=scale)
    np.testing.assert_allclose(y_nb, y_np, rtol=0, atol=scale)


def test_arc_quadrature_is_exact_for_a_circle(either_kernels):
    """Each interval integrated as an arc: points of a circle exactly, at any spacing."""
    radius = 7.0
    s = np.sort(np.random.default_rng(2).uniform(0.0, 40.0, 25))
    s[0] = 0.0
    theta = (s / radius)[None, :]
    x, y = kernels.integrate_tangent_arcs(s, theta, 0.0, 0.0)
    np.testing.assert_allclose(x[0], radius * np.sin(s / radius), atol=1e-12)
    np.testing.assert_allclose(y[0], radius * (1.0 - np.cos(s / radius)), atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    rows=st.integers(1, 5),
    n=st.integers(2, 200),
    tip_points=st.integers(0, 9),
    side=st.sampled_from([1.0, -1.0]),
)
def test_rod_outline_numba_equals_numpy(seed, rows, n, tip_points, side):
    rng = np.random.default_rng(seed)
    x, y, theta = (rng.normal(size=(rows, n)) for _ in range(3))
    radius = rng.uniform(0.5, 3.0, n)
    args = (x, y, theta, radius, 0.4, side, tip_points)
    out_nb = kernels.rod_outline(*args)
    out_np = kernels.rod_outline_numpy(*args)
    assert out_nb.shape == out_np.shape == (rows, 2 * n + tip_points, 2)
    np.testing.assert_allclose(out_nb, out_np, rtol=0, atol=1e-12)


def test_plan_with_a_tabulated_modulus_is_the_same_with_either_kernels(
    paper_anatomy, plans_with_either_kernels
):
    """The compiled scan interpolates E(p) as NumPy does: the same plan."""
    from dataclasses import replace

    import fluidrod as fr
    from fluidrod.units import BAR

    base = fr.load_design("paper-curved")
    table = fr.TabulatedModulus(np.array([0.0, 2.0, 6.0]) * BAR, np.array([0.9, 0.8, 0.7]))
    design = replace(base, material=table)
    plans = plans_with_either_kernels(design, paper_anatomy, steps=4)
    edges = 0
    for a, b in zip(plans[0].steps, plans[1].steps, strict=True):
        assert a.windows == b.windows
        assert a.pressure_grid == b.pressure_grid
        assert a.inner == b.inner and a.outer == b.outer
        edges += sum(0.0 < e < 6 * BAR for w in a.windows for e in w)
    assert edges > 0  # some window edges were searched


@settings(max_examples=25, deadline=None)
@given(
    r_tip=st.floats(1.7, 3.0),
    r_base=st.floats(1.7, 4.0),
    kappa0=st.floats(-0.03, 0.03),
    lf_frac=st.floats(0.05, 1.0),
    intervals=st.integers(2, 80),
    tip_points=st.integers(0, 7),
    curved=st.booleans(),
)
def test_outline_point_rates_numba_equal_the_free_parts(
    r_tip, r_base, kappa0, lf_frac, intervals, tip_points, curved
):
    """The scan kernel's outline point speeds are FreePart.outline_point_rates, bit for bit."""
    import fluidrod as fr
    from fluidrod.model.rod import FreePart
    from fluidrod.numerics import _numba_loops

    length = 126.0
    geo = fr.CarrierGeometry(
        length,
        0.95,
        1.65,
        fr.ConicalProfile(r_tip, r_base, length),
        fr.ConstantCurvature(kappa0),
        kind="curved" if curved else "straight",
    )
    part = FreePart(geo, fr.ConstantModulus(0.826), lf_frac * length, intervals)
    compiled = _numba_loops._outline_point_rates(
        part.s, part.angle_per_load, part.radius, geo.fibre_offset, geo.fibre_side, tip_points
    )
    np.testing.assert_array_equal(compiled, part.outline_point_rates(tip_points))


def test_outline_distances_equal_the_separate_kernels(paper_anatomy):
    """The exact step's fused kernel gives the fibre, outline and distances of the shape,
    outline and wall-distance kernels, bit for bit."""
    import fluidrod as fr

    design = fr.load_design("paper-curved")
    inner, outer, origin, t0 = _planned_walls(design, paper_anatomy)
    model = fr.planning.insertion._StepModel(
        design, 0.7 * design.length, origin, t0, inner, outer, 3e-4, 0.6
    )
    pressure = 0.37
    ratio = float(model.free_part.load_ratio(pressure)[0])
    x, y, outline, signed, foot = kernels.outline_distances(
        ratio, model._rod, [inner.kernel_table(), outer.kernel_table()]
    )
    sh = model.shape(np.array([pressure]))
    np.testing.assert_array_equal(x, sh.x[0])
    np.testing.assert_array_equal(y, sh.y[0])
    np.testing.assert_array_equal(outline, sh.outline(5)[0])
    for w, wall in enumerate((inner, outer)):
        d, s = wall(outline)
        np.testing.assert_array_equal(signed[w], d)
        np.testing.assert_array_equal(foot[w], s)


@pytest.mark.parametrize(
    "off", [(name,) for name in kernels.FUSED_KERNELS] + [kernels.FUSED_KERNELS]
)
def test_each_fused_kernel_off_gives_the_same_plan_bit_for_bit(off, paper_anatomy):
    """A fused kernel turned off: its caller takes the twins' steps, to the same plan (the
    measurement of what each saves, benchmarks/kernels.py, relies on it)."""
    import fluidrod as fr

    design = fr.load_design("synth-curved")

    def plan():
        steps = fr.plan_insertion(design, paper_anatomy, steps=6, rule="centred").steps
        return [
            (s.pressure_grid, s.pressure_exact, s.window, s.windows, s.window_reason)
            + (s.inner, s.outer, s.inner_at_grid, s.outer_at_grid, s.margin, s.margin_pressure)
            + (s.best_margin, s.outline.tobytes(), s.fibre.tobytes())
            for s in steps
        ]

    full = plan()
    with kernels.fused_kernels_off(*off):
        assert plan() == full
    assert kernels._FUSED_OFF == frozenset()


def test_fused_kernels_off_refuses_unknown_names():
    with pytest.raises(ValueError, match="not fused kernels: bilinear"):
        with kernels.fused_kernels_off("bilinear"):
            pass


def test_tabulated_scan_computes_every_row_with_either_kernels(paper_anatomy):
    """The tables' smallest clearances of a whole scan (no required clearance, no rows
    inferred), as the centred rule's peak search and a design search read them: the
    fused kernel computes every row (it once held the first row's value over the whole
    scan: a reach of inf / inf is nan), the same as the NumPy twin's."""
    import fluidrod as fr

    design = fr.load_design("paper-curved")
    plan = fr.plan_insertion(design, paper_anatomy, steps=3)
    (inner, outer), parts, origin, direction = fr.planning.insertion.plan_walls(
        design, paper_anatomy, plan
    )
    pressures = np.linspace(0.0, 0.6, 50)
    lf = plan.steps[-1].free_length
    args = (design, lf, origin, direction, inner, outer, 3e-4, 0.6, 5, parts[-1])
    compiled = fr.planning.insertion._StepModel(*args).tabulated(pressures)
    with kernels.fused_kernels_off("outline_clearances"):
        twin = fr.planning.insertion._StepModel(*args).tabulated(pressures)
    np.testing.assert_allclose(compiled, twin, rtol=0, atol=1e-12)
    # the clearance changes along the scan (it is not one row held)
    assert np.ptp(compiled, axis=1).max() > 0.1 * design.length * 0.01


def test_design_search_finds_the_same_offset_with_either_kernels():
    """The designed offset and margins do not depend on the kernel set: the search reads
    the largest tabulated margins, not the exact one where round-off puts the peak
    (they once differed by 0.04 mm of offset)."""
    import fluidrod as fr
    from fluidrod.design.designer import design_carrier

    anatomy = fr.escude_anatomy(9.23, turn=np.radians(300.0))
    length = min(126.0, 0.9 * anatomy.inner.length * 9.5)
    results = []
    for numba in (True, False):
        kernels.use_numba(numba)
        try:
            r = design_carrier(anatomy, kind="curved", length=length)
        finally:
            kernels.use_numba(True)
        results.append((r.offset, r.min_margin, r.best_margin, r.evaluations))
    (a1, m1, b1, e1), (a2, m2, b2, e2) = results
    assert [x for x, _ in e1] == pytest.approx([x for x, _ in e2], rel=0, abs=1e-9)
    assert a1 == pytest.approx(a2, abs=1e-9)
    assert m1 == pytest.approx(m2, abs=1e-9) and b1 == pytest.approx(b2, abs=1e-9)


@pytest.mark.parametrize("design_name", ["synth-curved", "synth-straight", "paper-curved"])
def test_peak_scan_computes_every_row_near_the_largest_clearance(design_name, paper_anatomy):
    """The centred rule's scan (kernels.peak_clearances) computes, bit for bit as the
    full scan, every row where the smaller clearance is at or above the threshold less
    the tables' error, and the rows next to those; the rows it does not compute hold
    values below the threshold, as the true ones are; and it does skip rows."""
    import fluidrod as fr

    design = fr.load_design(design_name)
    plan = fr.plan_insertion(design, paper_anatomy, steps=4)
    (inner, outer), parts, origin, direction = fr.planning.insertion.plan_walls(
        design, paper_anatomy, plan
    )
    pressures = np.linspace(0.0, 0.6, 121)
    req = plan.required_clearance
    error = max(inner.table_error, outer.table_error)
    skipped = 0
    for lf, part in zip([s.free_length for s in plan.steps], parts, strict=True):
        args = (design, lf, origin, direction, inner, outer, 3e-4, 0.6, 5, part)
        model = fr.planning.insertion._StepModel(*args)
        ratio = part.load_ratio(pressures)
        full = kernels.outline_clearances(
            ratio, model._rod, req, False, model._tables([inner, outer])
        )
        m_full = full[0].min(axis=0)
        for side in (np.percentile(m_full, 60), np.percentile(m_full, 90), m_full.max()):
            peak, _, computed = kernels.peak_clearances(
                ratio, model._rod, req, side - error, model._tables([inner, outer])
            )
            m_peak = peak.min(axis=0)
            done = computed.all(axis=0)
            np.testing.assert_array_equal(peak[:, done], full[0][:, done])
            near = m_full >= side
            near = near | np.roll(near, 1) | np.roll(near, -1)
            assert np.all(done[near])
            assert np.all(m_peak[~done] < side - error) and np.all(m_full[~done] < side)
            skipped += int((~done).sum())
    assert skipped > 0, skipped
    # the centred rule's reading (_StepModel.peak_rows): the same largest as all rows
    m = model.peak_rows(pressures, req)
    assert m.max() == m_full.max() and np.argmax(m) == np.argmax(m_full)
