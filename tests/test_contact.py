"""Contact mechanics (SPEC §10): the free part's equilibrium against rigid walls."""

from __future__ import annotations

import copy
import json
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.model.rod import FreePart
from fluidrod.numerics.curves import PlanarCurve, WallDistance
from fluidrod.planning.contact import (
    ContactWall,
    carrier_contact,
    contact_equilibrium,
    forces_at_scale,
)

E = 0.826
RI, H, R, L = 0.95, 1.65, 3.0, 100.0


def cylinder(kind: str = "straight", length: float = L, radius: float = R, scale: float = 1.0):
    return fr.CarrierGeometry(
        length=length * scale,
        cavity_radius=RI * scale,
        fibre_offset=H * scale,
        outer_radius=fr.ConicalProfile(radius * scale, radius * scale, length * scale),
        kind=kind,
    )


def bending_stiffness(scale: float = 1.0) -> float:
    ri, h, r = RI * scale, H * scale, R * scale
    return E * (math.pi / 4 * (r**4 - ri**4) + math.pi * (r**2 - ri**2) * h**2)


def flat_wall(height: float, scale: float = 1.0, lower: bool = False) -> ContactWall:
    """A wall along y = height, the lumen below it (above it if ``lower``)."""
    xs = np.linspace(-0.5 * L, 2.0 * L, 4001) * scale
    curve = PlanarCurve.from_points(xs, np.full_like(xs, height))
    return ContactWall("outer", WallDistance(curve, free_side=1.0 if lower else -1.0))


def free_tip_surface(part: FreePart, p: float) -> float:
    """Height (mm) of the contact-free tip's left surface point (the one that touches)."""
    sh = part(np.array([p]))
    return float(sh.outline(5)[0][len(sh.s) - 1, 1])


def test_tip_contact_against_the_small_deflection_formula():
    g = cylinder()
    part = FreePart(g, fr.ConstantModulus(E), L, 400)
    p = 0.002  # 0.02 bar: the free tip rises 0.56 % of L
    rise = free_tip_surface(part, p) - (R - H)
    gap = 0.5 * rise
    eq = contact_equilibrium(part, p, [flat_wall((R - H) + gap)])
    assert len(eq.contacts) == 1 and eq.contacts[0].s == pytest.approx(L)
    formula = 3 * bending_stiffness() * (rise - gap) / L**3
    assert eq.normal_force == pytest.approx(formula, rel=0.01)
    assert eq.max_penetration <= eq.penetration_tolerance


def shooting_tip_force(p: float, wall_height: float) -> float:
    """The elastica with a tip force: clamped, natural curvature kappa_nat, a vertical
    force -F at the tip's left surface point Q (frictionless flat wall), B (kappa -
    kappa_nat) = (Q - P(s)) x F; F by Brent's method so that Q lies on the wall, Q by
    fixed-point iteration inside."""
    b = bending_stiffness()
    kappa_nat = H * p * math.pi * RI**2 / b  # straight carrier: curls left
    offset = R - H  # the left surface from the fibre

    def tip_point(force: float) -> float:
        qx = L
        for _ in range(50):

            def rhs(s, y, qx=qx):
                return [kappa_nat - force * (qx - y[1]) / b, math.cos(y[0]), math.sin(y[0])]

            sol = solve_ivp(rhs, (0.0, L), [0.0, 0.0, 0.0], rtol=1e-12, atol=1e-12)
            theta, x, y = sol.y[:, -1]
            new_qx = x - offset * math.sin(theta)
            if abs(new_qx - qx) < 1e-12:
                break
            qx = new_qx
        return y + offset * math.cos(theta) - wall_height

    estimate = 3 * b * (tip_point(0.0)) / L**3
    return brentq(tip_point, 0.0, 3.0 * estimate, xtol=1e-14)


def test_tip_contact_against_a_shooting_solution_at_large_deflection():
    g = cylinder()
    p = 0.03  # 0.3 bar: the free tip rises 8 % of L and turns 9 degrees
    part = FreePart(g, fr.ConstantModulus(E), L, 800)
    rise = free_tip_surface(part, p) - (R - H)
    wall = (R - H) + 0.4 * rise
    eq = contact_equilibrium(part, p, [flat_wall(wall)])
    reference = shooting_tip_force(p, wall)
    assert eq.normal_force == pytest.approx(reference, rel=2e-3)
    # and it converges to it as the free part is refined (first order or better)
    coarse = contact_equilibrium(FreePart(g, fr.ConstantModulus(E), L, 200), p, [flat_wall(wall)])
    assert abs(eq.normal_force - reference) < abs(coarse.normal_force - reference)


def test_no_contact_gives_exactly_zero_and_the_free_shape():
    d = fr.load_design("paper-curved")
    an = fr.get_anatomy("paper-basal-turn")
    eq = carrier_contact(d, an, 63.0, 0.1)  # 1 bar: inside the window
    assert eq.normal_force == 0.0 and eq.contacts == () and eq.max_force == 0.0
    # the equilibrium's fibre is the contact-free model's
    model = _paper_part(d, an, 63.0)(np.array([0.1]))
    np.testing.assert_allclose(eq.x, model.x[0], atol=1e-12)
    np.testing.assert_allclose(eq.y, model.y[0], atol=1e-12)
    np.testing.assert_allclose(eq.theta, model.theta[0], atol=1e-12)


def _paper_part(design, anatomy, free_length):
    from fluidrod.model.rod import resolutions
    from fluidrod.planning.stylet import stylet_tip

    anat = anatomy.at_scale(design.scale)
    origin, direction = stylet_tip(anat, design.target_offset, 0.0)
    n = resolutions(design.geometry, design.material, [0.0, 0.6], [free_length], 3e-4)
    return FreePart.of_lengths(
        design.geometry, design.material, [free_length], n, origin, direction
    )[0]


def test_infeasible_clamp_is_refused():
    """A stylet tip inside a wall is an error, not a silent equilibrium."""
    part = FreePart(cylinder(), fr.ConstantModulus(E), L, 100)
    with pytest.raises(fr.InputError, match="inside the outer wall"):
        contact_equilibrium(part, 0.0, [flat_wall(0.0)])


def test_force_balance_by_the_envelope_theorem():
    """The stylet's reaction equals minus the sum of the contact forces; computed
    independently as the derivative of the minimum energy with respect to the clamp's
    position (the envelope theorem: dU*/dx0 = -sum(lambda n))."""
    g = cylinder()
    part = FreePart(g, fr.ConstantModulus(E), L, 300)
    p = 0.02
    rise = free_tip_surface(part, p) - (R - H)
    wall = [flat_wall((R - H) + 0.5 * rise)]
    eq = contact_equilibrium(part, p, wall)
    total = np.sum([np.array(c.direction) * c.force for c in eq.contacts], axis=0)
    np.testing.assert_allclose(eq.clamp_reaction, -total, rtol=1e-12, atol=1e-15)
    eps = 1e-4
    derivative = []
    for axis in (0, 1):
        values = []
        for sign in (1, -1):
            moved = copy.copy(part)
            shift = np.zeros(2)
            shift[axis] = sign * eps
            moved.origin = tuple(np.array(part.origin) + shift)
            moved.angle0 = part.angle0
            values.append(contact_equilibrium(moved, p, wall).energy)
        derivative.append((values[0] - values[1]) / (2 * eps))
    np.testing.assert_allclose(
        derivative, eq.clamp_reaction, rtol=1e-5, atol=1e-9 * eq.normal_force
    )


def test_clamp_moment_balances_the_contact_forces():
    """The elastic moment at the clamp equals the contact forces' moment about it (to
    the discretisation's accuracy, first order)."""
    g = cylinder()
    p = 0.02
    errors = []
    for n in (200, 400):
        part = FreePart(g, fr.ConstantModulus(E), L, n)
        rise = free_tip_surface(part, p) - (R - H)
        eq = contact_equilibrium(part, p, [flat_wall((R - H) + 0.5 * rise)])
        b = bending_stiffness()
        kappa_nat = H * p * math.pi * RI**2 / b
        m_clamp = b * ((eq.theta[1] - eq.theta[0]) / (eq.s[1] - eq.s[0]) - kappa_nat)
        arm = sum(
            (c.point[0] - part.origin[0]) * c.force * c.direction[1]
            - (c.point[1] - part.origin[1]) * c.force * c.direction[0]
            for c in eq.contacts
        )
        errors.append(abs(m_clamp - arm) / abs(arm))
    assert errors[1] < errors[0] and errors[1] < 5e-3


@settings(max_examples=8)
@given(scale=st.floats(0.1, 10.0))
def test_similar_carriers_have_similar_shapes_and_forces_by_the_square(scale):
    p = 0.02
    base = FreePart(cylinder(), fr.ConstantModulus(E), L, 200)
    rise = free_tip_surface(base, p) - (R - H)
    height = (R - H) + 0.5 * rise
    eq = contact_equilibrium(base, p, [flat_wall(height)])
    part = FreePart(cylinder(scale=scale), fr.ConstantModulus(E), L * scale, 200)
    eq_s = contact_equilibrium(part, p, [flat_wall(height * scale, scale)], scale=scale)
    np.testing.assert_allclose(eq_s.x, eq.x * scale, rtol=1e-6, atol=1e-9 * scale)
    np.testing.assert_allclose(eq_s.y, eq.y * scale, rtol=1e-6, atol=1e-9 * scale)
    assert eq_s.normal_force == pytest.approx(eq.normal_force * scale**2, rel=1e-6)
    assert forces_at_scale(eq_s.normal_force, scale) == pytest.approx(eq.normal_force, rel=1e-6)
    # the 1:1 force reported is the model's over the scale squared
    assert eq_s.to_dict()["normal_force_at_1to1_mN"] == pytest.approx(
        1e3 * eq_s.normal_force / scale**2
    )


def test_gap_jacobian_against_finite_differences():
    from fluidrod.planning.contact import _Chain, _wall_normals

    d = fr.load_design("synth-curved")
    part = _paper_part(d, fr.get_anatomy("paper-basal-turn"), 50.0)
    chain = _Chain(part, 0.2, 5)
    rng = np.random.default_rng(3)
    u = rng.normal(0, 0.02, len(chain.s) - 1)
    theta = chain.angles(u)
    which = np.arange(len(chain.point_node))
    wall = flat_wall(30.0).distance
    pts = chain.points(theta, chain.origin, which)
    normal = _wall_normals(wall, wall(pts)[1])
    jac = chain.gap_jacobian(theta, which, normal)
    numeric = np.zeros_like(jac)
    eps = 1e-7
    for j in range(len(u)):
        du = np.zeros_like(u)
        du[j] = eps
        plus = chain.points(chain.angles(u + du), chain.origin, which)
        minus = chain.points(chain.angles(u - du), chain.origin, which)
        numeric[:, j] = np.einsum("kd,kd->k", normal, plus - minus) / (2 * eps)
    np.testing.assert_allclose(jac, numeric, atol=1e-6)


def test_least_force_plan_of_the_a57_carrier_with_a_weak_pump(paper_anatomy):
    d = fr.load_design("synth-curved-a5.7")
    plan = fr.plan_insertion(d, paper_anatomy, contact=True, max_pressure=0.1)
    forces = [s.max_contact_force for s in plan.steps]
    assert all(s.contact_pressure is not None for s in plan.steps)
    assert max(forces) > 0 and all(f >= 0 for f in forces)
    grid = np.arange(0, 21) * 0.005
    for step in plan.steps:
        if step.contact is None:
            continue
        assert step.contact.max_penetration <= step.contact.penetration_tolerance
        # the least force: no grid pressure does better
        for p in grid[::4]:
            other = carrier_contact(d, paper_anatomy, step.free_length, float(p), max_pressure=0.1)
            assert other.max_force >= step.max_contact_force * (1 - 1e-6)
    # steps with a window have no force, exactly
    paper = fr.plan_insertion(fr.load_design("paper-curved"), paper_anatomy, contact=True)
    assert all(s.contact_force == 0.0 and s.contact is None for s in paper.steps)
    assert all(s.window is not None for s in paper.steps)


def test_contact_cli(capsys, tmp_path):
    args = ["contact", "synth-curved-a5.7", "--free-length", "63mm", "--pressure", "0bar"]
    assert main([*args, "--json", "--plot", str(tmp_path / "c.png")]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in (
        "normal_force_N",
        "max_force_N",
        "insertion_force_N",
        "max_penetration_mm",
        "tip_mm",
        "contacts",
    ):
        assert key in data
    assert data["normal_force_N"] > 0 and len(data["contacts"]) >= 1
    assert set(data["contacts"][0]) >= {"s_mm", "x_mm", "y_mm", "force_N", "wall"}
    assert data["insertion_force_N"] == pytest.approx(0.3 * data["normal_force_N"])
    assert (tmp_path / "c.png").stat().st_size > 1000
    assert (
        main(["contact", "paper-curved", "--free-length", "63mm", "--pressure", "1bar", "--json"])
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["normal_force_N"] == 0 and data["contacts"] == []
    assert main([*args, "--friction", "0.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["friction"] == 0.5
    assert main([*args, "--friction=-1"]) == 2
    assert (
        main(["insert", "synth-curved-a5.7", "--contact", "--max-pressure", "1bar", "--json", "-q"])
        == 0
    )
    plan = json.loads(capsys.readouterr().out)
    for step in plan["steps"]:
        assert {"contact_force_N", "max_contact_force_N", "contact_force_at_1to1_mN"} <= set(step)
        assert step["contact_force_at_1to1_mN"] == pytest.approx(
            1e3 * step["contact_force_N"] / 9.5**2
        )


def drum_wall(centre_x: float, radius: float, bottom: float) -> ContactWall:
    """A circular wall above the carrier (the lumen outside it): centre (centre_x,
    bottom + radius), its lowest point at height ``bottom``."""
    t = np.linspace(-np.pi / 2 - 1.2, -np.pi / 2 + 1.2, 6001)
    centre_y = bottom + radius
    curve = PlanarCurve.from_points(centre_x + radius * np.cos(t), centre_y + radius * np.sin(t))
    return ContactWall("inner", WallDistance(curve, free_side=-1.0))


def test_contact_over_an_interval_of_a_circular_wall():
    """A carrier pressed along a circular wall: a straight cylinder, clamped along +x,
    whose path a wall of radius 300 mm crosses 3 mm deep, pushed against it by a flat
    wall below that its free part meets further on. Where it lies on the circular wall
    (the classical elastica on a circular support): its curvature is the wall's, the
    moment there is constant, and the line load inside the interval vanishes, the forces
    sitting at its ends. (Exactly, a frictionless support carries the line load N kappa
    of the rod's axial force N; here N is the flat wall's force along the rod, and
    N kappa over the interval is below 1e-3 of the end forces.)"""
    g = cylinder()
    p = 0.01  # 0.1 bar: a natural curvature of 4.3e-4 1/mm, towards the circular wall
    part = FreePart(g, fr.ConstantModulus(E), L, 400)
    left = R - H  # the left surface from the fibre
    radius, centre_x = 300.0, 50.0
    drum = drum_wall(centre_x, radius, left - 3.0)
    eq = contact_equilibrium(part, p, [drum, flat_wall(-(R + H) - 3.1, lower=True)])
    assert eq.max_penetration <= eq.penetration_tolerance
    on_drum = sorted(c.s for c in eq.contacts if c.wall == "inner")
    start, end = on_drum[0], on_drum[-1]
    assert end - start > 10.0  # an interval, not a point: 15.75 mm when written
    s = eq.s
    inside = (s > start + 0.5) & (s < end - 0.5)
    # in between, the left surface lies on the circular wall (to a few times the
    # penetration tolerance, 1e-4 mm: within 1.7e-4 mm when written)
    left_side = np.column_stack([eq.x - left * np.sin(eq.theta), eq.y + left * np.cos(eq.theta)])
    gap = drum.distance(left_side)[0]
    assert np.all(np.abs(gap[inside]) < 5 * eq.penetration_tolerance)
    # 1. the curvature of the fibre is that of the wall's parallel curve at `left`
    kappa = np.gradient(eq.theta, s)
    np.testing.assert_allclose(kappa[inside], 1.0 / (radius + left), rtol=2e-3)
    # 2. the moment B (kappa - kappa_nat) is constant there, and it is the moment of the
    #    forces beyond each point (statics, independently of the constitutive law)
    b = bending_stiffness()
    kappa_nat = H * p * math.pi * RI**2 / b
    moment = b * (kappa[inside] - kappa_nat)
    # (constant to 0.23 % when written: the rod lifts off the wall by up to 1.7e-4 mm
    # between its ends, what the penetration tolerance allows)
    assert np.ptp(moment) < 5e-3 * abs(moment.mean())
    forces = [(np.array(c.point), c.force * np.array(c.direction), c.s) for c in eq.contacts]
    for k in np.flatnonzero(inside)[::20]:
        fibre = np.array([eq.x[k], eq.y[k]])
        statics = sum(
            (q - fibre)[0] * f[1] - (q - fibre)[1] * f[0] for q, f, sj in forces if sj > s[k]
        )
        assert b * (kappa[k] - kappa_nat) == pytest.approx(statics, rel=5e-3)
    # 3. no force inside the interval: they sit at its ends (within a node of each) ...
    assert all(x <= start + 0.5 or x >= end - 0.5 for x in on_drum)
    # ... where the exact line load, N kappa, is negligible: N the forces beyond along
    # the rod, and the flat wall's force well beyond the interval
    assert any(c.wall == "outer" and c.s > end + 10.0 for c in eq.contacts)
    beyond = sum(f for q, f, sj in forces if sj > end - 0.5)
    k_end = int(np.flatnonzero(inside)[-1])
    tangent = np.array([math.cos(eq.theta[k_end]), math.sin(eq.theta[k_end])])
    axial = abs(float(beyond @ tangent))
    assert axial * kappa[k_end] * (end - start) < 1e-3 * eq.max_force


@pytest.mark.parametrize("case", ["tip", "interval"])
def test_both_quadratic_programme_solvers_give_the_same_equilibrium(case, monkeypatch):
    """Lawson and Hanson's least-distance programme (the default) and the primal active
    set (the fallback where the linearised constraints cannot all hold) solve the same
    programmes: the same equilibrium."""
    import fluidrod.planning.contact as contact

    g = cylinder()
    part = FreePart(g, fr.ConstantModulus(E), L, 400)
    if case == "tip":
        p = 0.002
        walls = [flat_wall((R - H) + 0.5 * (free_tip_surface(part, p) - (R - H)))]
    else:
        p = 0.01
        walls = [drum_wall(50.0, 300.0, (R - H) - 3.0), flat_wall(-(R + H) - 3.1, lower=True)]
    results = []
    for solver in ("least-distance", "active-set"):
        monkeypatch.setattr(contact, "_QP", solver)
        results.append(contact_equilibrium(part, p, walls))
    a, b = results
    np.testing.assert_allclose(a.theta, b.theta, atol=1e-9)
    assert a.normal_force == pytest.approx(b.normal_force, rel=1e-6)
    assert [(c.s, c.wall) for c in a.contacts] == [(c.s, c.wall) for c in b.contacts]


def test_a_lumen_narrower_than_the_carrier_is_refused_quickly():
    """A circular wall 3 mm into the carrier's path and a flat wall 2 mm below it leave
    the 6 mm carrier 5 mm: no equilibrium exists. Refused at once with a clear message
    (the active set alone spent minutes on it)."""
    g = cylinder()
    part = FreePart(g, fr.ConstantModulus(E), L, 400)
    walls = [drum_wall(40.0, 150.0, (R - H) - 3.0), flat_wall(-(R + H) - 2.0, lower=True)]
    start = time.perf_counter()
    with pytest.raises(fr.FluidrodError, match="no room"):
        contact_equilibrium(part, 0.0, walls)
    # 2-15 s on 2 busy cores with the compiled kernels; minutes before the check
    assert time.perf_counter() - start < 60.0


def test_a_solve_that_runs_out_of_rounds_says_so(capsys):
    """A straight carrier at full free length against the outer wall: the active point
    cycles between neighbouring outline points (three rounds a period), so the SQP's
    steps never fall below 1e-9 rad; the result says it has not converged and how far
    the total force moves over the last rounds, and the command line prints it. The
    benchmark's tip contact converges."""
    import fluidrod as fr
    from fluidrod.apps.cli import main
    from fluidrod.planning.contact import carrier_contact

    anatomy = fr.get_anatomy("paper-basal-turn")
    straight = fr.load_design("synth-straight")
    cycling = carrier_contact(straight, anatomy, straight.length, 0.01)
    assert not cycling.converged
    assert 0.0 < cycling.force_spread < 0.01
    assert cycling.max_penetration <= cycling.penetration_tolerance
    assert cycling.to_dict()["converged"] is False
    tip = carrier_contact(fr.load_design("synth-curved-a5.7"), anatomy, 63.0, 0.0)
    assert tip.converged and tip.force_spread == 0.0
    assert main(["contact", "synth-straight", "--free-length", "1", "--pressure", "0.1bar"]) == 0
    assert "not converged after" in capsys.readouterr().out
