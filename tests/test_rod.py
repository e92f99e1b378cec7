import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

import fluidrod as fr
from fluidrod.model.geometry import pressure_curvature_coefficient
from fluidrod.model.rod import FreePart, ProfileFibre, pressure_angle


def uniform_rod(r=2.5, ri=0.95, h=1.65, length=126.0, kind="straight"):
    return fr.CarrierGeometry(length, ri, h, fr.ConicalProfile(r, r, length), kind=kind)


def test_uniform_rod_is_a_circular_arc():
    geo = uniform_rod()
    mat = fr.ConstantModulus(0.826)
    p = 0.3
    kappa = 4 * 1.65 * 0.95**2 * p / (0.826 * (2.5**4 - 0.95**4 + 4 * 1.65**2 * (2.5**2 - 0.95**2)))
    # the same curvature from M / (E I3) with the paper's Eq. 8 and Eq. 1
    m = fr.pressure_moment(p, 0.95, 1.65)
    assert kappa == pytest.approx(
        m / (0.826 * fr.second_moment_of_area(2.5, 0.95, 1.65)), rel=1e-14
    )
    sh = fr.shape(geo, mat, [p])
    length = geo.length
    expected = np.array([math.sin(kappa * length) / kappa, (1 - math.cos(kappa * length)) / kappa])
    assert np.allclose(sh.tip[0], expected, rtol=1e-9, atol=1e-9 * length)
    assert sh.tip_angle[0] == pytest.approx(kappa * length, rel=1e-12)
    assert np.allclose(sh.curvature, kappa, rtol=1e-12)


def test_curved_carrier_pressure_straightens():
    geo = uniform_rod(kind="curved")
    geo = fr.CarrierGeometry(
        geo.length, 0.95, 1.65, geo.outer_radius, fr.ConstantCurvature(0.01), kind="curved"
    )
    sh = fr.shape(geo, fr.ConstantModulus(0.826), [0.0, 0.1])
    assert sh.tip_angle[0] == pytest.approx(0.01 * geo.length)
    assert sh.tip_angle[1] < sh.tip_angle[0]


@given(
    r_tip=st.floats(1.8, 3.0),
    r_base=st.floats(1.8, 4.0),
    length=st.floats(10.0, 200.0),
    shifts=st.lists(st.floats(-0.1, 0.5), min_size=1, max_size=6),
    rigid=st.booleans(),
)
def test_shifted_cones_angles_in_one_pass_equal_each_cone(r_tip, r_base, length, shifts, rigid):
    """The robustness's moulded radius: G of the cones moved out by each shift, in one
    pass, equals G of each moved cone built on its own (with a rigid segment too)."""
    from fluidrod.model.rod import pressure_angle

    segments = ((0.2 * length, 0.3 * length),) if rigid else ()
    geo = fr.CarrierGeometry(
        length,
        0.95,
        1.65,
        fr.ConicalProfile(r_tip, r_base, length),
        fr.ZeroCurvature(),
        rigid_segments=segments,
    )
    s = np.linspace(0.0, length, 57)
    together = pressure_angle(geo, s, shift=np.array(shifts))
    for k, d in enumerate(shifts):
        alone = pressure_angle(geo, s, fr.ConicalProfile(r_tip + d, r_base + d, length))
        np.testing.assert_allclose(together[k], alone, rtol=1e-12, atol=1e-12)


@given(
    r_tip=st.floats(1.8, 3.0),
    r_base=st.floats(1.8, 4.0),
    ri=st.floats(0.3, 0.9),
    h_frac=st.floats(0.1, 0.9),
    length=st.floats(10.0, 200.0),
    s_frac=st.floats(0.05, 1.0),
)
def test_closed_form_angle_equals_quadrature(r_tip, r_base, ri, h_frac, length, s_frac):
    h = ri + h_frac * (min(r_tip, r_base) - ri) * 0.99
    profile = fr.ConicalProfile(r_tip, r_base, length)
    s = s_frac * length
    closed = fr.conical_pressure_angle(np.array([s]), profile, ri, h)[0]
    numeric, _ = quad(
        lambda u: pressure_curvature_coefficient(profile.radius(u), ri, h),
        0,
        s,
        epsabs=0,
        epsrel=1e-13,
        limit=200,
    )
    assert closed == pytest.approx(numeric, rel=1e-9)


@given(
    factor=st.floats(0.05, 20.0),
    pressure=st.floats(0.0, 0.6),
    r_tip=st.floats(2.0, 3.0),
    r_base=st.floats(2.0, 4.0),
    kappa0=st.floats(-0.02, 0.02),
    lf=st.floats(0.2, 1.0),
)
def test_scaling_invariance(factor, pressure, r_tip, r_base, kappa0, lf):
    geo = fr.CarrierGeometry(
        126.0,
        0.95,
        1.65,
        fr.ConicalProfile(r_tip, r_base, 126.0),
        fr.PolynomialCurvature((kappa0, 1e-4)),
        kind="curved",
    )
    mat = fr.ConstantModulus(0.826)
    a = fr.shape(geo, mat, [pressure], lf * geo.length, tolerance=1e-9)
    b = fr.shape(geo.scaled(factor), mat, [pressure], lf * geo.length * factor, tolerance=1e-9)
    ref = fr.shape(geo, mat, [pressure], lf * geo.length, intervals=len(b.s) - 1)
    # equal in exact arithmetic; in floating point each interval's turn kappa ds is
    # rounded differently at the two scales (a few eps of it, not cancelling: the
    # difference grows like N eps times the total turn; 8 N eps in the worst case found)
    n = len(ref.s) - 1
    turn = float(np.sum(np.abs(ref.curvature[0, :-1]) * np.diff(ref.s)))
    rounding = 32 * n * np.finfo(float).eps * max(turn, 1.0)
    assert np.allclose(b.tip_angle, ref.tip_angle, rtol=0, atol=rounding)
    assert np.allclose(b.tip / factor, ref.tip, rtol=1e-9, atol=rounding * lf * geo.length)
    assert np.allclose(a.tip, ref.tip, atol=1e-6 * geo.length)


def test_vectorised_equals_loop():
    d = fr.load_design("paper-curved")
    p = np.linspace(0, 0.6, 7)
    many = fr.shape(d.geometry, d.material, p, 80.0, intervals=500)
    for i, pi in enumerate(p):
        one = fr.shape(d.geometry, d.material, [pi], 80.0, intervals=500)
        assert np.allclose(one.x[0], many.x[i]) and np.allclose(one.y[0], many.y[i])


def test_second_order_convergence_and_tolerance():
    geo = fr.CarrierGeometry(
        126.0,
        0.95,
        1.65,
        fr.ConicalProfile(2.0, 3.5, 126.0),
        fr.PolynomialCurvature((0.01, 2e-4)),
        kind="straight",
    )
    mat = fr.ConstantModulus(0.826)
    ref = fr.shape(geo, mat, [0.4], intervals=200_000).tip[0]
    counts = np.array([50, 100, 200, 400, 800])
    errors = [np.linalg.norm(fr.shape(geo, mat, [0.4], intervals=n).tip[0] - ref) for n in counts]
    slope = np.polyfit(np.log(counts), np.log(errors), 1)[0]
    assert slope == pytest.approx(-2.0, abs=0.15)
    for tol in (1e-4, 1e-6):
        auto = fr.shape(geo, mat, [0.4], tolerance=tol)
        assert np.linalg.norm(auto.tip[0] - ref) <= tol * geo.length


def test_free_length_maps_material_points():
    geo = fr.CarrierGeometry(
        100.0,
        0.5,
        1.0,
        fr.ConicalProfile(1.5, 3.0, 100.0),
        fr.PolynomialCurvature((0.0, 1e-4)),
        kind="curved",
    )
    sh = fr.shape(geo, fr.ConstantModulus(1.0), [0.0], free_length=40.0)
    assert sh.material_s[0] == pytest.approx(60.0)
    assert sh.radius[0] == pytest.approx(1.5 + 1.5 * 40 / 100)  # SPEC §7 r(s)
    assert sh.curvature[0, 0] == pytest.approx(1e-4 * 60.0)
    assert sh.tip_angle[0] == pytest.approx(0.5e-4 * (100**2 - 60**2))


def test_rigid_segments_do_not_bend():
    geo = fr.CarrierGeometry(
        100.0,
        0.5,
        1.0,
        fr.ConicalProfile(2.0, 2.0, 100.0),
        rigid_segments=((20.0, 30.0), (50.0, 55.0)),
    )
    sh = fr.shape(geo, fr.ConstantModulus(1.0), [0.2])
    inside = ((sh.material_s > 20) & (sh.material_s < 30)) | (
        (sh.material_s > 50) & (sh.material_s < 55)
    )
    assert np.all(sh.curvature[0, inside] == 0)
    kappa = sh.curvature[0, ~inside].max()
    assert sh.tip_angle[0] == pytest.approx(kappa * 85.0, rel=1e-12)


def test_rigid_motion_of_the_clamp():
    d = fr.load_design("synth-straight")
    a = fr.shape(d.geometry, d.material, [0.3], intervals=300)
    b = fr.shape(d.geometry, d.material, [0.3], intervals=300, origin=(5.0, -2.0), direction=0.7)
    c, s = math.cos(0.7), math.sin(0.7)
    rotated = np.column_stack([c * a.x[0] - s * a.y[0] + 5.0, s * a.x[0] + c * a.y[0] - 2.0])
    assert np.allclose(rotated, b.fibre(0), atol=1e-10)


def test_contour_sides_are_at_the_right_distance():
    geo = uniform_rod(r=2.5)
    sh = fr.shape(geo, fr.ConstantModulus(0.826), [0.0])
    left, right = sh.sides()
    assert np.allclose(left[0, :, 1], 2.5 - 1.65)  # straight carrier: axis below the fibre
    assert np.allclose(right[0, :, 1], -(2.5 + 1.65))


def test_tabulated_profile_matches_cone():
    cone = fr.ConicalProfile(2.0, 3.0, 126.0)
    s = np.linspace(0, 126, 3)
    table = fr.TabulatedProfile(s, cone.radius(s))
    mat = fr.ConstantModulus(0.826)
    a = fr.shape(fr.CarrierGeometry(126.0, 0.95, 1.65, cone), mat, [0.5])
    b = fr.shape(fr.CarrierGeometry(126.0, 0.95, 1.65, table), mat, [0.5])
    assert np.allclose(
        pressure_angle(b and fr.CarrierGeometry(126.0, 0.95, 1.65, table), a.s),
        fr.conical_pressure_angle(a.s, cone, 0.95, 1.65),
        rtol=1e-9,
    )
    assert np.allclose(a.tip, b.tip, atol=1e-6)


def test_pressure_dependent_modulus():
    geo = uniform_rod()
    table = fr.TabulatedModulus(np.array([0.0, 0.3, 0.6]), np.array([0.826, 0.826, 0.826]))
    a = fr.shape(geo, table, [0.0, 0.25, 0.6])
    b = fr.shape(geo, fr.ConstantModulus(0.826), [0.0, 0.25, 0.6])
    assert np.allclose(a.tip, b.tip)
    softer = fr.TabulatedModulus(np.array([0.0, 0.6]), np.array([0.826, 0.5]))
    c = fr.shape(geo, softer, [0.6])
    assert c.tip_angle[0] == pytest.approx(b.tip_angle[2] * 0.826 / 0.5)
    with pytest.raises(fr.InputError, match="outside the E"):
        fr.shape(geo, softer, [0.7])


def test_bad_shape_inputs():
    geo = uniform_rod()
    mat = fr.ConstantModulus(0.826)
    with pytest.raises(fr.InputError, match="free_length"):
        fr.shape(geo, mat, [0.1], free_length=200.0)
    with pytest.raises(fr.InputError, match="pressure"):
        fr.shape(geo, mat, [-0.1])


@pytest.mark.parametrize("profile_kind", ["cone", "table"])
def test_profile_fibre_equals_the_shape_of_the_carrier_with_that_profile(profile_kind):
    # the synthesis's shape fits evaluate profiles without building a geometry for each
    length = 126.0
    base = fr.CarrierGeometry(
        length,
        0.95,
        1.65,
        fr.ConicalProfile(2.0, 3.0, length),
        fr.ConstantCurvature(0.01),
        kind="curved",
        rigid_segments=((30.0, 35.0), (90.0, 96.0)),
    )
    if profile_kind == "cone":
        profile = fr.ConicalProfile(2.2, 3.4, length)
    else:
        profile = fr.TabulatedProfile(np.linspace(0, length, 5), [2.1, 2.6, 3.3, 2.9, 3.5])
    mat = fr.TabulatedModulus([0.0, 0.6], [0.9, 0.7])
    fibre_of = ProfileFibre(base, mat, 0.4, intervals=199)
    x, y = fibre_of(profile)
    geometry = fr.CarrierGeometry(
        length, 0.95, 1.65, profile, base.intrinsic_curvature, "curved", base.rigid_segments
    )
    sh = fr.shape(geometry, mat, [0.4], intervals=199)
    assert np.array_equal(x, sh.x[0]) and np.array_equal(y, sh.y[0])


@pytest.mark.parametrize("profile_kind", ["cone", "table"])
def test_free_parts_set_up_together_equal_those_set_up_alone(profile_kind):
    length = 126.0
    profile = (
        fr.ConicalProfile(2.2, 3.4, length)
        if profile_kind == "cone"
        else fr.TabulatedProfile(np.linspace(0, length, 5), [2.1, 2.6, 3.3, 2.9, 3.5])
    )
    geo = fr.CarrierGeometry(
        length,
        0.95,
        1.65,
        profile,
        fr.ConstantCurvature(0.01),
        kind="curved",
        rigid_segments=((30.0, 35.0), (90.0, 96.0)),
    )
    mat = fr.ConstantModulus(0.826)
    lengths = [12.6, 50.0, 93.0, 126.0]
    intervals = [17, 40, 71, 90]
    together = FreePart.of_lengths(geo, mat, lengths, intervals, (1.0, -2.0), 0.3)
    for lf, n, part in zip(lengths, intervals, together, strict=True):
        alone = FreePart(geo, mat, lf, n, (1.0, -2.0), 0.3)
        for name in ("s", "material_s", "angle0", "angle_per_load", "curvature0", "radius"):
            a, b = getattr(part, name), getattr(alone, name)
            if profile_kind == "cone":  # elementwise closed forms: the same bits
                assert np.array_equal(a, b), name
            else:  # the Simpson grid of the pressure angle holds every part's points
                np.testing.assert_allclose(a, b, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(part.curvature_per_load, alone.curvature_per_load)
        assert part.free_length == lf
