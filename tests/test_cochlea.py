import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.numerics.curves import point_to_polyline_distance


def sample(curve, count, noise, seed):
    rng = np.random.default_rng(seed)
    s = np.sort(rng.uniform(0, curve.length, count))
    s[0], s[-1] = 0.0, curve.length
    x, y, _ = curve.at(s)
    return np.column_stack([x, y]) + rng.normal(0, noise, (count, 2))


def test_polynomial_recovered_at_the_right_degree():
    true = fr.polynomial_wall((0.116, 0.0109, 6.27e-4), 13.0)
    pts = sample(true, 300, 0.01, seed=1)
    fit = fr.fit_wall(pts, 0.1)
    assert fit.degree <= 2
    assert fit.max_deviation <= 0.1
    dist, _, _ = point_to_polyline_distance(fit.curve.points[::10], fit.to_canonical(true.points))
    assert dist.max() < 0.03  # the fitted curve lies on the true one, well inside the noise


def test_degree_is_the_lowest_that_meets_the_tolerance():
    true = fr.polynomial_wall((0.05, 0.02, 0.002), 13.0)
    pts = sample(true, 400, 0.005, seed=2)
    fit = fr.fit_wall(pts, 0.03)
    assert fit.degree == 2
    assert all(fit.deviations_by_degree[k] > 0.03 for k in range(fit.degree))


def test_log_spiral_fitted_with_degree_reported_and_tight_tolerance_fails():
    b = 0.18
    phi = np.linspace(0, 1.5 * math.pi, 400)
    r = 5.0 * np.exp(-b * phi)
    pts = np.column_stack([r * np.cos(phi), r * np.sin(phi)])
    fit = fr.fit_wall(pts, 0.1)
    assert fit.max_deviation <= 0.1 and fit.degree >= 1
    with pytest.raises(fr.AnatomyError, match="no wall model"):
        fr.fit_wall(pts, 1e-5, max_degree=3)


def test_offset_curve_is_at_distance_a(paper_anatomy):
    target = paper_anatomy.fibre_target(0.6)
    dist, side, _ = point_to_polyline_distance(target.points, paper_anatomy.inner.points)
    assert np.allclose(dist, 0.6, atol=1e-6)
    assert np.all(side < 0)  # lateral: to the right of the inner wall
    # Eq. 4 as a function of the offset's own arc length
    k_inner = np.interp(0.0, paper_anatomy.inner.s, paper_anatomy.inner.curvature)
    assert target.curvature[0] == pytest.approx(k_inner / (1 + 0.6 * k_inner))


@pytest.mark.slow
@settings(max_examples=10)
@given(angle=st.floats(-math.pi, math.pi), dx=st.floats(-50, 50), dy=st.floats(-50, 50))
def test_rigid_motion_changes_only_the_pose(angle, dx, dy):
    true = fr.polynomial_wall((0.1, 0.012, 5e-4), 12.0)
    pts = sample(true, 200, 0.01, seed=3)
    base = fr.fit_wall(pts, 0.1)
    c, s = math.cos(angle), math.sin(angle)
    moved = np.column_stack(
        [c * pts[:, 0] - s * pts[:, 1] + dx, s * pts[:, 0] + c * pts[:, 1] + dy]
    )
    fit = fr.fit_wall(moved, 0.1)
    assert fit.degree == base.degree
    # the fit is iterative: invariance holds to the optimiser's convergence (~1e-5 relative)
    assert np.allclose(fit.coefficients, base.coefficients, rtol=1e-3, atol=1e-7)
    assert fit.max_deviation == pytest.approx(base.max_deviation, rel=1e-3)
    assert np.allclose(fit.to_canonical(moved), fit.points, atol=1e-6)


def test_mirrored_wall_is_brought_to_a_left_turn():
    true = fr.polynomial_wall((0.1, 0.01), 12.0)
    pts = sample(true, 200, 0.0, seed=4) * [1, -1]
    fit = fr.fit_wall(pts, 0.05)
    assert fit.mirrored and fit.coefficients[0] > 0


@pytest.mark.parametrize(
    ("points", "message"),
    [
        (np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]), "at least"),
        (np.array([[0, 0], [1, 0], [np.nan, 1]] + [[i, 1] for i in range(2, 12)]), "not finite"),
        (np.array([[i, 0.0] for i in range(10)] + [[5, 0.1]]), "back-tracks"),
    ],
)
def test_bad_points_are_rejected(points, message):
    with pytest.raises(fr.AnatomyError, match=message):
        fr.fit_wall(points)


def test_self_intersection_is_rejected():
    t = np.linspace(0, 3 * math.pi, 300)
    pts = np.column_stack([np.sin(t) * 5, np.sin(2 * t) * 3 + t * 0.1])
    with pytest.raises(fr.AnatomyError, match=r"crosses itself|back-tracks"):
        fr.fit_wall(pts)


def test_bad_csv_files_give_exit_code_2(tmp_path, capsys):
    cases = {
        "nocols.csv": "a,b\n1,2\n",
        "text.csv": "x,y\n1,2\n3,abc\n",
        "unit.csv": "x [furlong],y [furlong]\n" + "".join(f"{i},{i}\n" for i in range(20)),
        "short.csv": "x,y\n1,2\n",
    }
    for name, text in cases.items():
        path = tmp_path / name
        path.write_text(text)
        assert main(["cochlea", "fit", str(path)]) == 2
        err = capsys.readouterr().err
        assert "error" in err and "Traceback" not in err
    assert main(["cochlea", "fit", str(tmp_path / "missing.csv")]) == 2


def test_csv_with_units_and_cli_fit(tmp_path, capsys):
    true = fr.polynomial_wall((0.116, 0.0109, 6.27e-4, 2.04e-5), 13.3)
    pts = sample(true, 250, 0.01, seed=5)
    path = tmp_path / "inner.csv"
    path.write_text("x [um],y [um]\n" + "".join(f"{x * 1000},{y * 1000}\n" for x, y in pts))
    assert fr.read_wall_points(path) == pytest.approx(pts)
    plot = tmp_path / "fit.png"
    assert main(["cochlea", "fit", str(path), "--json", "--plot", str(plot)]) == 0
    import json

    out = json.loads(capsys.readouterr().out)
    assert out["max_deviation_mm"] <= 0.1 and plot.stat().st_size > 1000


def test_paper_anatomy_and_scaling(paper_anatomy):
    a = paper_anatomy
    assert a.inner.curvature[0] == pytest.approx(0.116)
    assert 1 / a.inner.curvature[0] == pytest.approx(8.6, abs=0.05)
    s = a.scaled(9.5)
    assert s.inner.length == pytest.approx(a.inner.length * 9.5)
    assert s.inner_polynomial[1] == pytest.approx(0.0109 / 9.5**2)
    k = np.interp(9.5 * 5.0, s.inner.s, s.inner.curvature)
    assert k == pytest.approx(np.interp(5.0, a.inner.s, a.inner.curvature) / 9.5)
    assert a.outer is not None
    d, _, _ = point_to_polyline_distance(a.outer.points[:1], a.inner.points)
    assert d[0] == pytest.approx(2.29 / 1.24, rel=1e-6)


def test_escude_model_and_range():
    a = fr.escude_anatomy(9.23)
    # lateral wall length to 360 degrees: 2.62 A ln(1 + 360/235)
    assert a.outer.length == pytest.approx(2.62 * 9.23 * math.log(1 + 360 / 235), rel=1e-3)
    assert a.inner.x[0] == pytest.approx(0) and a.inner.theta[0] == pytest.approx(0)
    with pytest.raises(fr.AnatomyError, match="range"):
        fr.escude_anatomy(12.0)
    assert fr.get_anatomy("escude-A8.5").extra["a_value_mm"] == 8.5


def test_anatomy_file(tmp_path):
    path = tmp_path / "a.toml"
    path.write_text(
        'name = "p"\n[inner]\npolynomial_per_mm = [0.116, 0.0109]\nlength = "12 mm"\n'
        '[outer]\nwidth = "1.5 mm"\n'
    )
    a = fr.get_anatomy(str(path))
    d, _, _ = point_to_polyline_distance(a.outer.points[::50], a.inner.points)
    assert np.allclose(d, 1.5, atol=1e-3)
    path.write_text('name = "p"\n[inner]\nlength = "12 mm"\n')
    with pytest.raises(fr.AnatomyError, match="polynomial_per_mm"):
        fr.get_anatomy(str(path))


def test_anatomy_file_polynomial_with_length_unit(tmp_path):
    path = tmp_path / "um.toml"
    # Eq. 3 written with s in micrometres: c_k in um^-(k+1)
    coeffs = [c / 1000.0 ** (k + 1) for k, c in enumerate((0.116, 0.0109, 6.27e-4, 2.04e-5))]
    path.write_text(
        'name = "um"\n[inner]\npolynomial = ['
        + ", ".join(map(repr, coeffs))
        + ']\nlength_unit = "um"\nlength = "13 mm"\n'
    )
    a = fr.get_anatomy(str(path))
    assert a.inner_polynomial == pytest.approx((0.116, 0.0109, 6.27e-4, 2.04e-5), rel=1e-12)
    path.write_text('name = "x"\n[inner]\npolynomial = [0.1]\nlength = "13 mm"\n')
    with pytest.raises(fr.InputError, match="length_unit"):
        fr.get_anatomy(str(path))
