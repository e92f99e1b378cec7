"""The inner loops of fluidrod.numerics.kernels against independent references: brute
force over all vertices, scipy's grid interpolation, closed forms."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidrod.numerics import kernels
from fluidrod.numerics.curves import PlanarCurve, WallDistance, _Grid, point_to_polyline_distance


def _spiral(turn: float, n: int) -> PlanarCurve:
    s = np.linspace(0.0, 30.0, n)
    return PlanarCurve.from_angle(s, turn * s / 30.0, np.full(n, turn / 30.0))


@settings(max_examples=40, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.0, 12.0),
    n=st.integers(1, 600),
    spread=st.floats(0.01, 100.0),
)
def test_nearest_vertex_is_the_brute_force_nearest(seed, turn, n, spread):
    """For points on, near and far from the polyline, the vertex found is as near as the
    nearest of all vertices."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    vertices = _spiral(turn, n).points + rng.normal(scale=0.05, size=(n, 2))
    points = np.concatenate(
        [
            vertices[rng.integers(0, n, 50)] + rng.normal(scale=spread, size=(50, 2)),
            vertices[rng.integers(0, n, 5)],  # on a vertex: distance 0
        ]
    )
    found = kernels.nearest_vertex(points, cKDTree(vertices))
    brute = np.sqrt(((points[:, None, :] - vertices[None]) ** 2).sum(axis=-1)).min(axis=1)
    np.testing.assert_allclose(np.hypot(*(points - vertices[found]).T), brute, atol=1e-12)


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.0, 6.0),
    n=st.integers(2, 300),
    spacing=st.floats(0.1, 2.0),
    reach=st.floats(0.5, 8.0),
)
def test_nearest_vertex_on_grid_is_the_brute_force_nearest_within_reach(
    seed, turn, n, spacing, reach
):
    rng = np.random.default_rng(seed)
    vertices = _spiral(turn, n).points + rng.normal(scale=0.05, size=(n, 2))
    origin = rng.uniform(-15.0, 0.0, 2)
    shape = (int(rng.integers(2, 60)), int(rng.integers(2, 60)))
    index = kernels.nearest_vertex_on_grid(vertices, origin, spacing, shape, reach)
    gx = origin[0] + spacing * np.arange(shape[0])
    gy = origin[1] + spacing * np.arange(shape[1])
    nodes = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)
    d = np.sqrt(((nodes[:, :, None, :] - vertices[None, None]) ** 2).sum(axis=-1)).min(axis=-1)
    clear = np.abs(d - reach) > 1e-9  # not at exactly the reach (round-off)
    np.testing.assert_array_equal((index >= 0)[clear], (d < reach)[clear])
    found = index >= 0
    got = np.hypot(*(nodes - vertices[np.maximum(index, 0)]).transpose(2, 0, 1))
    np.testing.assert_allclose(got[found], d[found], atol=1e-12)
    # only the wanted nodes
    wanted = rng.random(shape) < 0.5
    part = kernels.nearest_vertex_on_grid(vertices, origin, spacing, shape, reach, wanted)
    assert np.all(part[~wanted] == -1)
    np.testing.assert_array_equal(part[wanted & clear], index[wanted & clear])


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), spacing=st.floats(0.05, 3.0))
def test_bilinear_equals_scipys_grid_interpolation(seed, spacing):
    """Inside the grid: scipy's linear RegularGridInterpolator; outside: flagged, and the
    border cell's bilinear form extended."""
    from scipy.interpolate import RegularGridInterpolator

    rng = np.random.default_rng(seed)
    grid = _Grid(np.array([-3.0, 2.0]), np.array([7.0, 9.0]), spacing)
    grid.values = rng.normal(size=tuple(grid.shape))
    points = rng.uniform([-6.0, -1.0], [10.0, 12.0], (300, 2))
    values, inside = kernels.bilinear(grid.values, grid.origin, grid.spacing, points)
    gx = grid.origin[0] + spacing * np.arange(grid.shape[0])
    gy = grid.origin[1] + spacing * np.arange(grid.shape[1])
    interp = RegularGridInterpolator((gx, gy), grid.values, bounds_error=False, fill_value=None)
    within = (points >= [gx[0], gy[0]]).all(axis=1) & (points <= [gx[-2], gy[-2]]).all(axis=1)
    assert np.all(inside[within])
    np.testing.assert_allclose(values[within], interp(points[within]), atol=1e-9)
    outside = (points < [gx[0], gy[0]]).any(axis=1) | (points > [gx[-1], gy[-1]]).any(axis=1)
    assert not np.any(inside[outside]) and outside.any()


def test_bilinear_reproduces_a_linear_function_exactly():
    grid = _Grid(np.array([0.0, 0.0]), np.array([5.0, 4.0]), 0.5)
    nodes = grid.nodes()
    grid.values = 2.0 * nodes[..., 0] - 3.0 * nodes[..., 1] + 1.0
    points = np.random.default_rng(3).uniform(0.0, 4.0, (100, 2))
    values, inside = grid.lookup(points)
    assert inside.all()
    np.testing.assert_allclose(values, 2.0 * points[:, 0] - 3.0 * points[:, 1] + 1.0, atol=1e-12)


def test_wall_distance_is_exact_to_the_polyline():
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
def test_smallest_clearance_is_the_exact_smallest_distance(seed, spread, rows):
    """The smallest clearance of outlines (table, candidates, exact distances) is the
    exact smallest distance to the polyline, for outlines within the fine table, the
    coarse one and beyond both."""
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
    smallest, k, _ = wall.smallest(points)
    dist, side, _ = point_to_polyline_distance(points.reshape(-1, 2), curve.points)
    exact = (-side * dist).reshape(rows, -1)
    near = np.abs(exact).min(axis=1) < 5.0  # the two segments at the nearest vertex hold it
    np.testing.assert_allclose(smallest[near], exact.min(axis=1)[near], atol=1e-12)
    np.testing.assert_allclose(smallest[near], exact[np.arange(rows), k][near], atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    turn=st.floats(0.5, 6.0),
    spacing=st.floats(0.2, 1.0),
    band=st.floats(0.5, 3.0),
)
def test_fine_table_is_within_its_error_bound_of_the_exact_distance(seed, turn, spacing, band):
    """Random points within the band, away from the wall's ends: the tabulated distance
    is within the measured table_error of the exact one (the bound is measured at the
    cells' centres, where bilinear interpolation of a smooth distance errs most)."""
    rng = np.random.default_rng(seed)
    curve = _spiral(turn, int(rng.integers(200, 1500)))
    wall = WallDistance(curve, -1.0)
    wall.build_field(np.array([-15.0, -10.0]), np.array([20.0, 25.0]), spacing, band)
    assert wall.table_error > 0
    foot = rng.uniform(curve.s[0] + 2.0, curve.s[-1] - 2.0, 400)
    x, y, t = curve.at(foot)
    d = rng.uniform(-0.9 * band, 0.9 * band, 400)
    points = np.column_stack([x - d * np.sin(t), y + d * np.cos(t)])
    lo, hi = np.array([-15.0, -10.0]), np.array([20.0, 25.0])
    inside = (points > lo).all(axis=1) & (points < hi).all(axis=1)
    exact = wall(points[inside])[0]
    keep = np.abs(exact) < band
    error = np.abs(wall.signed(points[inside]) - exact)[keep]
    assert error.max(initial=0.0) <= wall.table_error * 1.5 + 1e-12


@settings(max_examples=30, deadline=None)
@given(
    seed=st.integers(0, 2**31 - 1),
    rows=st.integers(1, 7),
    n=st.integers(2, 300),
    x0=st.floats(-50.0, 50.0),
    y0=st.floats(-50.0, 50.0),
)
def test_arc_quadrature_converges_to_the_fine_trapezoid_rule(seed, rows, n, x0, y0):
    """Each interval as a circular arc: within second order of the curve that a very fine
    trapezoidal quadrature of cos θ, sin θ gives (θ linear on each interval)."""
    rng = np.random.default_rng(seed)
    s = np.cumsum(rng.uniform(0.01, 2.0, n)) - 0.01
    theta = np.cumsum(rng.normal(scale=0.2, size=(rows, n)), axis=1)
    theta[-1, n // 2 :] = theta[-1, n // 2]  # equal neighbours: the sinc's removable point
    x, y = kernels.integrate_tangent_arcs(s, theta, x0, y0)
    u = np.linspace(0.0, 1.0, 201)
    ds = np.diff(s)
    t_fine = theta[:, :-1, None] + (theta[:, 1:] - theta[:, :-1])[..., None] * u
    dx = np.trapezoid(np.cos(t_fine), u, axis=-1) * ds
    dy = np.trapezoid(np.sin(t_fine), u, axis=-1) * ds
    scale = 1e-4 * (1.0 + s[-1])
    np.testing.assert_allclose(x[:, 1:], x0 + np.cumsum(dx, axis=1), atol=scale)
    np.testing.assert_allclose(y[:, 1:], y0 + np.cumsum(dy, axis=1), atol=scale)
    assert np.all(x[:, 0] == x0) and np.all(y[:, 0] == y0)


def test_arc_quadrature_is_exact_for_a_circle():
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
def test_rod_outline_lies_at_the_radius_from_the_axis(seed, rows, n, tip_points, side):
    """Each side's point lies at the radius from the axis (the fibre moved by the fibre
    offset away from its side) along the normal; the tip face joins the last two."""
    rng = np.random.default_rng(seed)
    x, y, theta = (rng.normal(size=(rows, n)) for _ in range(3))
    radius = rng.uniform(0.5, 3.0, n)
    h = 0.4
    out = kernels.rod_outline(x, y, theta, radius, h, side, tip_points)
    assert out.shape == (rows, 2 * n + tip_points, 2)
    normal = np.stack([-np.sin(theta), np.cos(theta)], axis=-1)
    axis = np.stack([x, y], axis=-1) - side * h * normal
    left, right = out[:, :n], out[:, n + tip_points :][:, ::-1]
    np.testing.assert_allclose(np.linalg.norm(left - axis, axis=-1), radius + 0 * x, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(right - axis, axis=-1), radius + 0 * x, atol=1e-12)
    np.testing.assert_allclose(((left - axis) * normal).sum(-1), radius + 0 * x, atol=1e-12)
    face = out[:, n : n + tip_points]
    chord, rel = right[:, -1:] - left[:, -1:], face - left[:, -1:]
    cross = chord[..., 0] * rel[..., 1] - chord[..., 1] * rel[..., 0]
    np.testing.assert_allclose(cross, 0.0, atol=1e-9)


def test_tabulated_scan_follows_the_pressure(paper_anatomy_kernels):
    """The tables' smallest clearances of a whole scan, as the centred rule's peak search
    and a design search read them, change along the scan and are within the tables'
    error of the exact ones."""
    import fluidrod as fr

    design = fr.load_design("paper-curved")
    plan = fr.plan_insertion(design, paper_anatomy_kernels, steps=3)
    (inner, outer), parts, origin, direction = fr.planning.insertion.plan_walls(
        design, paper_anatomy_kernels, plan
    )
    pressures = np.linspace(0.0, 0.6, 50)
    lf = plan.steps[-1].free_length
    args = (design, lf, origin, direction, inner, outer, 3e-4, 0.6, 5, parts[-1])
    model = fr.planning.insertion._StepModel(*args)
    tabulated = model.tabulated(pressures)
    assert np.ptp(tabulated, axis=1).max() > 0.1 * design.length * 0.01
    exact = np.array([[model.clearance(p, wall) for p in pressures] for wall in (inner, outer)])
    error = np.array([[inner.table_error], [outer.table_error]])
    near = np.abs(exact) < 0.5 * min(inner.band, outer.band)
    bound = np.broadcast_to(error + 1e-12, exact.shape)
    assert near.sum() > 10
    assert np.all(np.abs(tabulated - exact)[near] <= bound[near])


@pytest.fixture(scope="module")
def paper_anatomy_kernels():
    import fluidrod as fr

    return fr.get_anatomy("paper-basal-turn")
