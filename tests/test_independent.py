"""Tests that would catch a wrong model: the planner and the rod against code of their
own, written here from SPEC §2 and §7 without fluidrod's kernels, coefficients or
tables; and the documented headline numbers, pinned.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid
from scipy.spatial import cKDTree

import fluidrod as fr
from fluidrod.numerics.curves import PlanarCurve

STEP = 0.05 * fr.BAR


# --------------------------------------------------------------------------- own rod
def own_fibre(design: fr.Design, free_length: float, p: float, n: int = 600):
    """The free part's fibre by SPEC §2 directly: M = h p pi ri^2, I3 by Eq. 8,
    kappa = kappa0 + sigma M / (E I3); angle and coordinates by the trapezoidal rule on
    ``n`` points. Returns s, x, y, theta (mm, rad), clamped at the origin along +x."""
    g = design.geometry
    s = np.linspace(0.0, free_length, n)
    S = g.length - free_length + s
    r = g.outer_radius.radius(S)
    ri, h = g.cavity_radius, g.fibre_offset
    moment = h * p * math.pi * ri**2
    i3 = math.pi / 4 * (r**4 - ri**4) + math.pi * (r**2 - ri**2) * h**2
    e = float(design.material.modulus(np.array([p]))[0])
    sigma = 1.0 if design.kind == "straight" else -1.0
    kappa = g.intrinsic_curvature.curvature(S) + sigma * moment / (e * i3)
    theta = cumulative_trapezoid(kappa, s, initial=0.0)
    x = cumulative_trapezoid(np.cos(theta), s, initial=0.0)
    y = cumulative_trapezoid(np.sin(theta), s, initial=0.0)
    return s, x, y, theta, r, sigma


def own_outline(design, free_length, p, origin, direction, n=600):
    """Both sides and the tip face of the free part, placed at the stylet tip (mm)."""
    _, x, y, theta, r, sigma = own_fibre(design, free_length, p, n)
    h = design.geometry.fibre_offset
    nx, ny = -np.sin(theta), np.cos(theta)
    left = np.column_stack([x + (r - sigma * h) * nx, y + (r - sigma * h) * ny])
    right = np.column_stack([x - (r + sigma * h) * nx, y - (r + sigma * h) * ny])
    tip = np.linspace(left[-1], right[-1], 50)
    pts = np.vstack([left, tip, right])
    c, sn = math.cos(direction), math.sin(direction)
    return np.column_stack(
        [origin[0] + c * pts[:, 0] - sn * pts[:, 1], origin[1] + sn * pts[:, 0] + c * pts[:, 1]]
    )


class DenseWall:
    """A wall sampled every ``spacing`` mm (extended straight back by ``back`` mm): signed
    distance by the nearest sample (k-d tree) and the local tangent; positive on the
    lumen side (``side`` +1: left of the wall's direction)."""

    def __init__(self, curve: PlanarCurve, side: float, back: float, spacing: float):
        ext = curve.extended(back)
        u = np.arange(ext.s[0], ext.s[-1], spacing)
        self.points = np.column_stack([np.interp(u, ext.s, ext.x), np.interp(u, ext.s, ext.y)])
        d = np.gradient(self.points, axis=0)
        self.tangent = d / np.hypot(d[:, 0], d[:, 1])[:, None]
        self.tree = cKDTree(self.points)
        self.side = side

    def smallest(self, points: np.ndarray) -> float:
        dist, k = self.tree.query(points)
        rel = points - self.points[k]
        cross = self.tangent[k, 0] * rel[:, 1] - self.tangent[k, 1] * rel[:, 0]
        return float(np.min(np.where(cross * self.side >= 0, dist, -dist)))


def brute_force_plan(design, anatomy, steps=10):
    """The paper's procedure (SPEC §7), plainly: every 0.05 bar from 0 to the limit, the
    clearance to both walls of the own outline; curved: the first admissible pressure,
    straight: raise from the first admissible one until the next violates."""
    anat = anatomy.at_scale(design.scale)
    a = design.target_offset
    t0 = float(anat.inner.theta[0])
    origin = (float(anat.inner.x[0] + a * math.sin(t0)), float(anat.inner.y[0] - a * math.cos(t0)))
    req = 0.01 * design.length
    top = design.design_pressure
    spacing = design.length / 10000
    inner = DenseWall(anat.inner, -1.0, design.length, spacing)
    outer = DenseWall(anat.outer, 1.0, design.length, spacing)
    grid = np.arange(math.floor(top / STEP + 1e-9) + 1) * STEP
    chosen = []
    for i in range(steps):
        lf = design.length * (i + 1) / steps
        ok = []
        for p in grid:
            outline = own_outline(design, lf, p, origin, t0)
            ok.append(inner.smallest(outline) >= req and outer.smallest(outline) >= req)
        ok = np.array(ok)
        if not ok.any():
            chosen.append(None)
            continue
        k0 = int(np.argmax(ok))
        if design.kind == "curved":
            chosen.append(float(grid[k0]))
        else:
            bad = np.nonzero(~ok[k0:])[0]
            chosen.append(float(grid[k0 + bad[0] - 1] if bad.size else grid[-1]))
    return chosen


@pytest.mark.slow
@pytest.mark.parametrize(
    ("name", "steps"),
    [("paper-curved", 10), ("synth-straight-gap", 10), ("synth-curved", 5), ("synth-straight", 5)],
)
def test_planner_against_a_brute_force_planner(name, steps):
    design = fr.load_design(name)
    anat = fr.get_anatomy("paper-basal-turn")
    plan = fr.plan_insertion(design, anat, steps=steps)
    brute = brute_force_plan(design, anat, steps=steps)
    assert any(p is not None for p in brute)
    compared = disagreements = 0
    for step, p in zip(plan.steps, brute, strict=True):
        if p is None and step.pressure_grid is None:
            continue  # both: no admissible grid pressure
        if (p is None) != (step.pressure_grid is None):
            # one finds an admissible grid pressure, the other none: a window narrower
            # than a grid step, or an edge within the two wall models' difference of a
            # grid pressure. The pressure found lies within a grid step of the planner's
            # window edges
            found = p if p is not None else step.pressure_grid
            edges = [edge for window in step.windows for edge in window]
            assert edges, (step.index, found)
            assert min(abs(found - e) for e in edges) <= STEP + 1e-12, (step.index, found)
            disagreements += 1
            continue
        compared += 1
        assert abs(step.pressure_grid - p) <= STEP + 1e-12, (step.index, step.pressure_grid, p)
    assert compared >= 1 and disagreements <= 1, (compared, disagreements)


@pytest.mark.slow
def test_brute_force_planner_on_a_designed_patient():
    from fluidrod.design.designer import design_carrier

    anat = fr.escude_anatomy(9.0, turn=math.radians(300))
    length = min(126.0, 0.9 * anat.inner.length * 9.5)
    result = design_carrier(anat, kind="curved", length=length, steps=5)
    plan = fr.plan_insertion(result.design, anat, steps=5)
    brute = brute_force_plan(result.design, anat, steps=5)
    assert all(p is not None for p in brute)
    for step, p in zip(plan.steps, brute, strict=True):
        assert abs(step.pressure_grid - p) <= STEP + 1e-12


# --------------------------------------------------------------------------- own quadrature
@pytest.mark.parametrize("name", ["paper-curved", "synth-straight", "synth-curved-exact"])
@pytest.mark.parametrize("pressure_bar", [0.0, 2.5, 6.0])
def test_tapered_rod_under_load_against_an_ode_solve(name, pressure_bar):
    """Tip position and angle by an adaptive ODE solve (scipy's DOP853 at rtol 1e-10) of
    SPEC §2, M / (E I3) written here, against fr.shape at its default tolerance."""
    from scipy.integrate import solve_ivp

    design = fr.load_design(name)
    g = design.geometry
    p = pressure_bar * fr.BAR
    ri, h = g.cavity_radius, g.fibre_offset
    e = float(design.material.modulus(np.array([p]))[0])
    sigma = 1.0 if design.kind == "straight" else -1.0

    def rhs(S, y):
        r = float(g.outer_radius.radius(S))
        i3 = math.pi / 4 * (r**4 - ri**4) + math.pi * (r**2 - ri**2) * h**2
        kappa = float(g.intrinsic_curvature.curvature(S))
        kappa += sigma * h * p * math.pi * ri**2 / (e * i3)
        return [kappa, math.cos(y[0]), math.sin(y[0])]

    sol = solve_ivp(
        rhs,
        (0.0, g.length),
        [0.0, 0.0, 0.0],
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        max_step=g.length / 400,
    )
    theta, x, y = sol.y[:, -1]
    sh = fr.shape(g, design.material, [p])
    assert sh.tip[0] == pytest.approx([x, y], abs=1e-5 * g.length)
    assert sh.tip_angle[0] == pytest.approx(theta, abs=1e-6)


@pytest.mark.parametrize("kind", ["curved", "straight"])
def test_outline_is_at_the_surface_everywhere(kind):
    """Left and right side at r -/+ sigma h from the fibre along its normal, the axis at h
    from the fibre on the side away from it, at every point of the outline."""
    design = fr.load_design("synth-curved" if kind == "curved" else "synth-straight")
    sh = fr.shape(design.geometry, design.material, [0.0, 0.35], free_length=90.0)
    h = design.geometry.fibre_offset
    sigma = -1.0 if kind == "curved" else 1.0
    left, right = sh.sides()
    for i in range(2):
        fibre = sh.fibre(i)
        n = np.column_stack([-np.sin(sh.theta[i]), np.cos(sh.theta[i])])
        d_left = np.einsum("ij,ij->i", left[i] - fibre, n)
        d_right = np.einsum("ij,ij->i", right[i] - fibre, n)
        np.testing.assert_allclose(d_left, sh.radius - sigma * h, atol=1e-12)
        np.testing.assert_allclose(d_right, -(sh.radius + sigma * h), atol=1e-12)
        axis = 0.5 * (left[i] + right[i])
        np.testing.assert_allclose(np.einsum("ij,ij->i", axis - fibre, n), -sigma * h, atol=1e-12)
        # ... and nothing along the tangent
        t = np.column_stack([np.cos(sh.theta[i]), np.sin(sh.theta[i])])
        np.testing.assert_allclose(np.einsum("ij,ij->i", left[i] - fibre, t), 0.0, atol=1e-12)


def test_tabulated_modulus_from_a_design_file_is_used_above_zero(tmp_path):
    text = fr.design_to_toml(fr.load_design("synth-straight"))
    head, _, _ = text.partition("[material]")
    path = tmp_path / "e.toml"
    path.write_text(
        head + "[material]\n[material.table]\npressure_bar = [0, 3, 6]\n"
        "modulus_MPa = [0.826, 0.6, 0.4]\n"
    )
    design = fr.load_design(path)
    constant = fr.ConstantModulus(0.5)  # interp at 4.5 bar: 0.6 + (0.4 - 0.6) / 2
    for p_bar, e in ((4.5, 0.5), (1.5, 0.713), (6.0, 0.4)):
        a = fr.shape(design.geometry, design.material, [p_bar * fr.BAR])
        b = fr.shape(design.geometry, fr.ConstantModulus(e), [p_bar * fr.BAR])
        assert a.tip_angle[0] == pytest.approx(b.tip_angle[0], rel=1e-12)
    del constant
    # the plan with the table differs from the constant-E one where pressure is used
    anat = fr.get_anatomy("paper-basal-turn")
    tab = fr.plan_insertion(design, anat, steps=4)
    const = fr.plan_insertion(fr.load_design("synth-straight"), anat, steps=4)
    assert any(
        a.pressure_exact != b.pressure_exact for a, b in zip(tab.steps, const.steps, strict=True)
    )


# --------------------------------------------------------------------------- headline numbers
def test_headline_numbers_of_the_docs():
    """The numbers README and docs/model.md state, to the digits they give."""
    from fluidrod.io.designfile import builtin_synthesis

    syn = builtin_synthesis("curved", "paper")
    assert round(float(syn.exact_radius[0]), 2) == 3.88  # base radius of Eq. 6 at a = 5.7
    assert round(float(syn.exact_radius[-1]), 2) == 2.81  # tip
    paper = fr.load_design("paper-curved")
    sh = fr.shape(paper.geometry, paper.material, [6 * fr.BAR])
    assert round(100 * float(np.abs(sh.y[0]).max()) / paper.length, 1) == 48.7
    anat = fr.get_anatomy("paper-basal-turn")
    plan = fr.plan_insertion(paper, anat)
    assert round(float(np.nanmax(plan.pressures_exact)) / fr.BAR, 2) == 1.03
    assert plan.steps[-1].pressure_exact == 0.0  # none at full insertion
    gap = fr.plan_insertion(fr.load_design("synth-straight-gap"), anat)
    p = gap.pressures_exact / fr.BAR
    assert (round(float(np.nanmin(p)), 1), round(float(np.nanmax(p)), 1)) == (3.1, 6.0)
    a57 = fr.load_design("synth-curved-a5.7")
    assert round(5.7 - 1.65 - float(a57.geometry.radius(0.0)), 2) == 0.22
    designed = fr.load_design("synth-curved")
    plan = fr.plan_insertion(designed, anat)
    assert plan.feasible and round(float(np.nanmax(plan.pressures_exact)) / fr.BAR, 2) == 1.54
    centred = fr.plan_insertion(designed, anat, rule="centred")
    assert round(centred.min_margin, 2) == 3.08
