import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.design.synthesis import exact_radius, max_reachable_curvature
from fluidrod.numerics.curves import WallDistance

INPUTS = dict(
    pressure=0.6,
    cavity_radius=0.95,
    fibre_offset=1.65,
    offset=5.7,
    material=fr.ConstantModulus(0.826),
    length=126.0,
    scale=9.5,
)


def test_eq6_inverts_the_curvature_equation():
    k = np.linspace(0.005, 0.05, 9)
    r = exact_radius(k, 0.95, 1.65, 0.6, 0.826)
    back = 4 * 1.65 * 0.95**2 * 0.6 / (0.826 * (r**4 - 0.95**4 + 4 * 1.65**2 * (r**2 - 0.95**2)))
    assert np.allclose(back, k, rtol=1e-12)


def test_curved_exact_profile_is_straight_at_design_pressure_and_on_target(paper_anatomy):
    res = fr.synthesize(paper_anatomy, kind="curved", points=4001, **INPUTS)
    d = res.exact
    sh = fr.shape(d.geometry, d.material, [0.0, 0.6], tolerance=1e-8)
    assert abs(sh.tip_angle[1]) < 1e-6
    dist = WallDistance(res.target, free_side=1.0)
    assert np.max(np.abs(dist(np.stack([sh.x[0], sh.y[0]], -1))[0])) < 1e-5 * d.length


def test_straight_exact_profile_reaches_target(paper_anatomy):
    res = fr.synthesize(paper_anatomy, kind="straight", points=4001, **INPUTS)
    d = res.exact
    sh = fr.shape(d.geometry, d.material, [0.0, 0.6], tolerance=1e-8)
    dist = WallDistance(res.target, free_side=1.0)
    assert np.max(np.abs(dist(np.stack([sh.x[1], sh.y[1]], -1))[0])) < 1e-4 * d.length
    assert np.max(np.abs(sh.y[0])) == 0.0


def test_approximations_ordered_by_what_they_minimise(paper_anatomy):
    res = fr.synthesize(paper_anatomy, kind="curved", segments=3, **INPUTS)
    lsq = res.get("cone-least-squares")
    best = res.get("cone-shape-optimal")
    piece = res.get("piecewise-3")
    assert best.deviation_design_mm < lsq.deviation_design_mm
    assert piece.deviation_design_mm < best.deviation_design_mm
    s = res.arc_length
    r_lsq = lsq.design.geometry.radius(s)
    r_best = best.design.geometry.radius(s)
    assert np.sum((r_lsq - res.exact_radius) ** 2) <= np.sum((r_best - res.exact_radius) ** 2)


@settings(max_examples=6)
@given(factor=st.floats(0.1, 3.0))
def test_synthesis_commutes_with_scaling(paper_anatomy, factor):
    a = fr.synthesize(paper_anatomy, kind="curved", **INPUTS)
    scaled_inputs = dict(
        INPUTS,
        offset=5.7 * factor,
        length=126.0 * factor,
        scale=9.5 * factor,
        cavity_radius=0.95 * factor,
        fibre_offset=1.65 * factor,
    )
    b = fr.synthesize(paper_anatomy, kind="curved", **scaled_inputs)
    assert np.allclose(b.exact_radius, a.exact_radius * factor, rtol=1e-9)
    for label in ("cone-least-squares", "cone-shape-optimal"):
        pa = a.get(label).design.geometry.radius([0.0, 126.0])
        pb = b.get(label).design.geometry.radius([0.0, 126.0 * factor])
        assert np.allclose(pb, pa * factor, rtol=1e-4)
        assert b.get(label).deviation_design_mm == pytest.approx(
            a.get(label).deviation_design_mm * factor, rel=1e-3, abs=1e-6 * factor
        )


def test_unreachable_target_says_where_and_why(paper_anatomy):
    with pytest.raises(fr.UnreachableTargetError, match=r"at s = .* mm from the base.*1/mm"):
        fr.synthesize(paper_anatomy, kind="straight", **dict(INPUTS, pressure=0.01))
    kmax = max_reachable_curvature(0.95, 1.65, 0.01, 0.826)
    assert (
        exact_radius(kmax * 0.999, 0.95, 1.65, 0.01, 0.826)
        > 1.65
        > exact_radius(kmax * 1.001, 0.95, 1.65, 0.01, 0.826)
    )
    with pytest.raises(fr.UnreachableTargetError, match="wall would be"):
        fr.synthesize(paper_anatomy, kind="curved", min_wall_thickness=2.5, **INPUTS)


def test_radius_range_is_flagged(paper_anatomy):
    res = fr.synthesize(paper_anatomy, kind="curved", radius_range=(2.0, 3.5), **INPUTS)
    assert any("above the manufacturable range" in w for w in res.warnings)


def test_builtin_synth_designs():
    curved = fr.load_design("synth-curved-a5.7")
    straight = fr.load_design("synth-straight-gap")
    assert curved.kind == "curved" and straight.kind == "straight"
    assert curved.target_offset == 5.7
    # SPEC §5: the straight stand-in's base gap equals the paper-curved one's (a - h - r2)
    gap_paper = 5.7 - 1.65 - 2.7
    gap = straight.target_offset - (straight.geometry.radius(0.0) - 1.65)
    assert gap == pytest.approx(gap_paper, abs=1e-8)


def test_radius_fit_is_the_bounded_optimum():
    from scipy.optimize import least_squares

    from fluidrod.design.synthesis import _fit_radii

    def residuals(target):
        # a smooth nonlinear fit with its optimum at ``target``
        return lambda q: np.concatenate([np.log(q) - np.log(target), 0.1 * (q - target) ** 2])

    # the optimum inside the bounds: Levenberg-Marquardt's, as the bounded method's
    inside = residuals(np.array([2.0, 3.0]))
    found = _fit_radii(inside, np.array([2.5, 2.5]), 1.0)
    ref = least_squares(inside, np.array([2.5, 2.5]), bounds=(1.0, np.inf)).x
    np.testing.assert_allclose(found, [2.0, 3.0], rtol=1e-7)
    np.testing.assert_allclose(found, ref, rtol=1e-7)
    # the unbounded optimum below the smallest radius: the bounded method's, on the bound
    below = residuals(np.array([0.5, 3.0]))
    found = _fit_radii(below, np.array([2.5, 2.5]), 1.0)
    assert found[0] >= 1.0
    np.testing.assert_allclose(found, [1.0, 3.0], rtol=1e-6)
