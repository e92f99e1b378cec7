"""Out of the plane: the linearised Kirchhoff rod against closed forms, and the floor's
and roof's contact forces."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fluidrod as fr
from fluidrod.planning.out_of_plane import out_of_plane_contact, path_response

EI, GJ, F = 2.0, 1.5, 0.01


def test_straight_cantilever_tip_load():
    """F L^3 / (3 E I), no twist, to 0.5 % and better."""
    length = 10.0
    s = np.linspace(0.0, length, 201)
    w, twist = path_response(s, s, 0 * s, 0 * s, EI, GJ, [(length, F)])
    assert w[-1] == pytest.approx(F * length**3 / (3 * EI), rel=5e-3)
    assert np.allclose(twist, 0.0, atol=1e-15)
    # the deflection line: F s^2 (3L - s) / (6 E I)
    assert np.allclose(w, F * s**2 * (3 * length - s) / (6 * EI), rtol=1e-3, atol=1e-9)


@pytest.mark.parametrize("radius", [2.0, 5.0, 40.0])
def test_quarter_circle_tip_load_roark(radius):
    """delta = F R^3 [pi / (4 E I) + (3 pi / 4 - 2) / (G J)] (Roark), to 0.5 %, and the
    error falls as the square of the step."""
    exact = F * radius**3 * (math.pi / (4 * EI) + (3 * math.pi / 4 - 2) / GJ)
    errors = []
    for n in (51, 101, 201):
        s = np.linspace(0.0, radius * math.pi / 2, n)
        th = s / radius
        x, y = radius * np.sin(th), radius * (1 - np.cos(th))
        w, _ = path_response(s, x, y, th, EI, GJ, [(s[-1], F)])
        errors.append(abs(w[-1] / exact - 1))
    assert errors[-1] < 5e-3
    slope = math.log(errors[0] / errors[-1]) / math.log(4.0)
    assert slope == pytest.approx(2.0, abs=0.2)


def test_response_is_linear_and_invariant_to_a_rigid_motion():
    rng = np.random.default_rng(5)
    s = np.linspace(0.0, 8.0, 161)
    th = 0.3 * s - 0.02 * s**2
    x = np.concatenate([[0.0], np.cumsum(np.cos(0.5 * (th[1:] + th[:-1])) * np.diff(s))])
    y = np.concatenate([[0.0], np.cumsum(np.sin(0.5 * (th[1:] + th[:-1])) * np.diff(s))])
    loads = [
        (float(a), float(b))
        for a, b in zip(rng.uniform(1, 8, 3), rng.normal(0, 0.01, 3), strict=True)
    ]
    w, t = path_response(s, x, y, th, EI, GJ, loads)
    w2, t2 = path_response(s, x, y, th, EI, GJ, [(a, 2 * b) for a, b in loads])
    assert np.allclose(w2, 2 * w) and np.allclose(t2, 2 * t)
    c, sn = math.cos(1.1), math.sin(1.1)
    xr, yr = 3 + c * x - sn * y, -2 + sn * x + c * y
    w3, t3 = path_response(s, xr, yr, th + 1.1, EI, GJ, loads)
    assert np.allclose(w3, w, atol=1e-12) and np.allclose(t3, t, atol=1e-12)


def test_public_response_of_a_design():
    design = fr.load_design("synth-straight")
    r = fr.out_of_plane_response(design, 60.0, 0.0, [(60.0, 1e-3)])
    assert r.w_mm[0] == 0.0 and r.w_mm[-1] > 0.0
    double = fr.out_of_plane_response(design, 60.0, 0.0, [(60.0, 2e-3)])
    assert np.allclose(double.w_mm, 2 * r.w_mm)
    with pytest.raises(fr.InputError, match="loads"):
        fr.out_of_plane_response(design, 60.0, 0.0, [(61.0, 1e-3)])


def test_contact_with_a_low_roof_is_the_cantilever_force():
    """A roof 0.2 mm below the plane beyond s = 5 mm: one contact at its edge with the
    force that deflects the cantilever there by 0.2 mm, 3 E I delta / a^3."""
    length = 10.0
    s = np.linspace(0.0, length, 101)
    roof = np.where(s > 5.0, -0.2, 1.0)
    c = out_of_plane_contact(s, s, 0 * s, 0 * s, EI, GJ, np.full(101, -1.0), roof)
    contacts = c.contacts()
    assert len(contacts) == 1 and contacts[0]["surface"] == "roof"
    a = contacts[0]["s_mm"]
    assert a == pytest.approx(5.1)
    # to the quadrature of the compliance (second order in the step: 1e-4 here)
    assert contacts[0]["force_N"] == pytest.approx(3 * EI * 0.2 / a**3, rel=1e-3)
    assert np.all(c.w_mm <= roof + 1e-9)
    free = out_of_plane_contact(s, s, 0 * s, 0 * s, EI, GJ, np.full(101, -1.0), np.full(101, 1.0))
    assert free.total_force == 0.0


def test_bounded_contact_equals_bounded_least_squares():
    """The active set on the forces against scipy's BVLS of the same energy on random
    positive definite problems, and its forces keep the contact conditions."""
    from scipy.optimize import lsq_linear

    from fluidrod.planning.out_of_plane import _bounded_contact

    rng = np.random.default_rng(1)
    for _ in range(60):
        n = int(rng.integers(3, 60))
        a = rng.normal(size=(n, n))
        k = a @ a.T + 0.1 * np.eye(n)
        lo = rng.normal(size=n) - 0.5
        hi = lo + rng.uniform(0.0, 2.0, n)
        compliance = np.linalg.inv(k)
        w, f = _bounded_contact(0.5 * (compliance + compliance.T), lo, hi)
        ref = lsq_linear(
            np.linalg.cholesky(k).T, np.zeros(n), bounds=(lo, hi), method="bvls", tol=1e-14
        )
        assert np.allclose(w, ref.x, atol=1e-7)
        assert np.allclose(k @ w, f, atol=1e-6 * max(1.0, float(np.abs(f).max())))
        inside = (w > lo + 1e-9) & (w < hi - 1e-9)
        assert np.all(f[inside] == 0.0)
        assert np.all(f[w <= lo + 1e-9] >= -1e-12) and np.all(f[w >= hi - 1e-9] <= 1e-12)


def test_a_carrier_pressed_along_half_its_length_touches_at_the_roofs_start():
    """A roof 0.05 mm below a carrier's distal half (1:1): one contact, at the roof's
    start, pushing down; beyond it the carrier is free below the roof."""
    from fluidrod.planning.out_of_plane import _free_part_path

    design = fr.load_design("synth-curved")
    s, x, y, th, ei, gj, _ = _free_part_path(design, design.length, 0.3, 0.95)
    lo = np.full(len(s), -9.5)
    hi = np.where(s > 0.5 * s[-1], -0.475, 9.5)
    c = out_of_plane_contact(s, x, y, th, ei, gj, lo, hi)
    assert np.all(c.w_mm <= hi + 1e-9) and np.all(c.w_mm >= lo - 1e-9)
    touching = np.flatnonzero(c.force != 0.0)
    assert len(touching) == 1 and c.force[touching[0]] < 0.0
    assert s[touching[0]] == s[s > 0.5 * s[-1]][0]
    assert c.w_mm[touching[0]] == hi[touching[0]]


@pytest.mark.slow
def test_a_precurved_rod_out_of_plane_against_pyelastica():
    """PyElastica's 3D Cosserat rod (validation extra) of paper-curved under a tip load
    normal to its plane converges at first order to fluidrod's linear response on the same
    line (PyElastica's rod is the fibre line; benchmarks/out_of_plane_check.py)."""
    pytest.importorskip("elastica")
    from out_of_plane_check import FORCE, elastica_tip

    from fluidrod.model.rod import shape
    from fluidrod.planning.out_of_plane import _free_part_path

    design = fr.load_design("paper-curved")
    s, _, _, th, ei, gj, _ = _free_part_path(design, design.length, 0.0)
    sh = shape(design.geometry, design.material, 0.0, design.length, tolerance=1e-6)
    fx, fy = np.interp(s, sh.s, sh.x[0]), np.interp(s, sh.s, sh.y[0])
    w, _ = path_response(s, fx, fy, th, ei, gj, [(design.length, FORCE)])
    coarse, fine = (elastica_tip(design, n) for n in (20, 40))
    errors = [abs(coarse - w[-1]), abs(fine - w[-1])]
    assert errors[1] < 0.6 * errors[0]  # first order: the error halves
    assert 2 * fine - coarse == pytest.approx(w[-1], rel=5e-3)  # the extrapolated limit
