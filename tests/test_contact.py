"""Contact mechanics (SPEC §10): the free part's equilibrium against rigid walls."""

from __future__ import annotations

import copy
import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import fluidrod as fr
from fluidrod.cli import main
from fluidrod.contact import ContactWall, carrier_contact, contact_equilibrium, forces_at_scale
from fluidrod.curves import PlanarCurve, WallDistance
from fluidrod.rod import FreePart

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


def flat_wall(height: float, scale: float = 1.0) -> ContactWall:
    """A wall along y = height, the lumen below it."""
    xs = np.linspace(-0.5 * L, 2.0 * L, 4001) * scale
    curve = PlanarCurve.from_points(xs, np.full_like(xs, height))
    return ContactWall("outer", WallDistance(curve, free_side=-1.0))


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
    from fluidrod.rod import resolutions
    from fluidrod.stylet import stylet_tip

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
    from fluidrod.contact import _Chain, _wall_normals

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
