import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fluidrod as fr
from fluidrod.units import BAR


@pytest.fixture(scope="module")
def plans(paper_anatomy):
    return {
        n: fr.plan_insertion(fr.load_design(n), paper_anatomy)
        for n in ("paper-curved", "synth-straight")
    }


def test_procedures_agree_within_one_step(plans):
    for plan in plans.values():
        for s in plan.steps:
            assert (s.pressure_grid is None) == (s.pressure_exact is None)
            if s.pressure_exact is not None:
                assert abs(s.pressure_grid - s.pressure_exact) <= plan.pressure_step + 1e-12
                # the paper's grid value is admissible, so it lies in the exact window
                lo, hi = s.window
                assert lo - 1e-9 <= s.pressure_grid <= hi + 1e-9


def test_exact_pressure_sits_on_the_boundary(plans, paper_anatomy):
    for plan in plans.values():
        for s in plan.steps:
            p = s.pressure_exact
            if p is None or p in (0.0, plan.max_pressure):
                continue
            wall = min(s.inner.clearance, s.outer.clearance)
            assert wall == pytest.approx(plan.required_clearance, abs=1e-4 * plan.length)


def test_curved_carrier_fits_at_full_insertion_without_pressure(plans):
    last = plans["paper-curved"].steps[-1]
    assert last.pressure_exact == 0.0 and last.pressure_grid == 0.0
    # straight: pressure rises towards the end, to the limit
    assert plans["synth-straight"].steps[-1].pressure_exact == pytest.approx(0.6)


def test_reported_clearances_are_the_exact_distance_of_the_outline(paper_anatomy):
    """Every reported clearance is the smallest exact signed distance of the step's
    outline to the wall polyline (brute force), also when no pressure is admissible and
    the outline lies deep beyond a wall."""
    from fluidrod.numerics.curves import point_to_polyline_distance

    design = fr.load_design("synth-straight")
    plan = fr.plan_insertion(design, paper_anatomy, steps=10, max_pressure=0.1 * BAR)
    (inner, outer), *_ = fr.planning.insertion.plan_walls(design, paper_anatomy, plan)
    deep = 0
    for step in plan.steps:
        for reported, wall in ((step.inner, inner), (step.outer, outer)):
            dist, side, _ = point_to_polyline_distance(step.outline, wall.curve.points)
            assert reported.clearance == pytest.approx(
                (wall.free_side * side * dist).min(), abs=1e-9
            )
            deep += reported.clearance < -0.05 * design.length
    assert deep  # some outline lies deeper beyond a wall than the table's band


def test_clearance_is_signed(paper_anatomy):
    design = fr.load_design("paper-curved")
    plan = fr.plan_insertion(design, paper_anatomy, steps=1, offset=1.0)
    # the carrier body (h + r = 4.35 mm thick on the modiolar side) penetrates the inner wall
    assert plan.steps[0].inner.clearance == pytest.approx(1.0 - 1.65 - 2.7, abs=1e-6)
    assert plan.steps[0].window is None
    assert "inner wall admits no pressure" in plan.steps[0].window_reason


def test_wall_moved_into_the_path_empties_the_window(paper_anatomy):
    design = fr.load_design("paper-curved")
    narrow = dataclasses.replace(paper_anatomy, outer=paper_anatomy.inner.offset(-0.75))
    plan = fr.plan_insertion(design, narrow, steps=4)
    assert all(s.window is None for s in plan.steps)
    assert all("outer wall" in s.window_reason for s in plan.steps)


@settings(max_examples=4)
@given(factor=st.floats(0.1, 2.0))
def test_scaling_design_and_anatomy_leaves_pressures_unchanged(paper_anatomy, factor):
    design = fr.load_design("paper-curved")
    a = fr.plan_insertion(design, paper_anatomy, steps=3)
    b = fr.plan_insertion(design.scaled(factor), paper_anatomy.scaled(factor), steps=3)
    assert np.allclose(a.pressures_exact, b.pressures_exact, atol=1e-4 * BAR, equal_nan=True)
    assert np.allclose(a.pressures_grid, b.pressures_grid, atol=1e-12, equal_nan=True)


def test_plan_results_and_files(plans, tmp_path):
    plan = plans["paper-curved"]
    d = plan.to_dict(with_contour=True)
    keys = {
        "free_length_mm",
        "free_length_fraction",
        "pressure_bar",
        "pressure_exact_bar",
        "window_bar",
        "clearance_inner_mm",
        "clearance_outer_mm",
    }
    assert keys <= set(d["steps"][0])
    assert len(d["steps"][0]["outline_mm"]) > 10
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.steps[0].index = 5  # type: ignore[misc]


def test_continuous_sweep_and_bad_inputs(paper_anatomy):
    design = fr.load_design("paper-curved")
    plan = fr.plan_insertion(design, paper_anatomy, free_lengths=np.linspace(20, 126, 5))
    assert [s.free_length for s in plan.steps] == pytest.approx(np.linspace(20, 126, 5))
    with pytest.raises(fr.InputError, match="stylet"):
        fr.plan_insertion(design, paper_anatomy, stylet="sideways")
    with pytest.raises(fr.InputError, match="free_lengths"):
        fr.plan_insertion(design, paper_anatomy, free_lengths=[200.0])


def test_walls_past_three_quarters_of_a_turn_are_not_faced():
    """On a one-turn planar spiral the wall's end comes back over the start; clearances
    near the stylet must be measured to the first turn, not to the returning wall."""
    design = fr.load_design("paper-curved")
    anatomy = fr.escude_anatomy(9.2)  # drawn over 360°
    plan = fr.plan_insertion(design, anatomy, steps=2)
    first = plan.steps[0]
    assert first.outer.clearance > 0
    outer = anatomy.at_scale(design.scale).outer
    theta_at = np.interp(first.outer.wall_s, outer.s, outer.theta)
    assert theta_at < 1.5 * np.pi
    # the walls are used to 270° (three quarters of a turn past the stylet), the carrier's
    # target reaches 214°: nothing beyond the walls used, so no warning about them
    assert not any("walls are used up to" in w for w in plan.warnings)


@pytest.mark.parametrize("design", ["paper-curved", "synth-straight"])
def test_plan_does_not_depend_on_the_distance_table(paper_anatomy, design):
    """The table only speeds the scan: every decision near the threshold is exact."""
    d = fr.load_design(design)
    coarse = fr.plan_insertion(d, paper_anatomy, field_spacing=1 / 40)
    fine = fr.plan_insertion(d, paper_anatomy, field_spacing=1 / 400)
    for a, b in zip(coarse.steps, fine.steps, strict=True):
        assert a.pressure_grid == b.pressure_grid
        assert (a.window is None) == (b.window is None)
        if a.window is not None:
            np.testing.assert_allclose(a.window, b.window, atol=1e-6 * BAR)
        assert a.inner.clearance == pytest.approx(b.inner.clearance, abs=1e-9)


def test_table_error_bounds_the_tabulated_distance(paper_anatomy):
    anat = paper_anatomy.at_scale(9.5)
    wall = anat.outer_distance(extension=126.0)
    exact = anat.outer_distance(extension=126.0)
    band = 0.03 * 126.0
    wall.build_field((-150.0, -150.0), (150.0, 150.0), spacing=126.0 / 100, band=band)
    assert 0 < wall.table_error < 0.01 * 126.0
    rng = np.random.default_rng(3)
    s = rng.uniform(anat.outer.s[0] + 2.0, anat.outer.s[-1] - 2.0, 4000)
    x, y, t = anat.outer.at(s)
    d = rng.uniform(-0.5 * band, 0.9 * band, s.size)
    # the lumen lies to the right of the outer wall's direction
    pts = np.stack([x + d * np.sin(t), y - d * np.cos(t)], axis=-1)
    err = np.abs(wall.signed(pts) - exact(pts)[0])
    assert err.max() <= wall.table_error


def test_an_anatomy_without_outer_wall_is_planned_against_the_inner_one(paper_anatomy):
    design = fr.load_design("paper-curved")
    inner_only = dataclasses.replace(paper_anatomy, outer=None)
    plan = fr.plan_insertion(design, inner_only, steps=4)
    full = fr.plan_insertion(design, paper_anatomy, steps=4)
    for a, c in zip(plan.steps, full.steps, strict=True):
        assert a.outer is None and a.outer_at_grid is None
        # one wall fewer to keep clear of: every pressure the full plan admits is admitted
        if c.window is not None:
            assert a.window is not None and a.window[0] <= c.window[0] + 1e-9
    assert any("no outer wall" in w for w in plan.warnings)


def test_best_margins_are_the_centred_plans_within_the_tables_error():
    """The design search's objective: each step's best margin from the wall tables. It is
    within the tables' error of the centred plan's exact best margin (and a micrometre:
    the plan's pressure grid is finer), at least the smaller tabulated clearance at the
    ends of the pressure range less the required clearance (the best is at least as good
    as an end), and each step's alone (the same whichever others are asked for)."""
    from fluidrod.planning.insertion import best_margins, plan_walls

    design = fr.load_design("synth-curved")
    anat = fr.get_anatomy("paper-basal-turn")
    lengths = [design.length * f for f in (0.3, 0.7, 1.0)]
    margins = best_margins(design, anat, free_lengths=lengths)
    assert margins[2] == best_margins(design, anat, free_lengths=lengths[2:])[0]
    plan = fr.plan_insertion(design, anat, free_lengths=lengths, rule="centred")
    walls, parts, _, _ = plan_walls(design, anat, plan)
    top = plan.max_pressure
    for i, part in enumerate(parts):
        outline = part(np.array([0.0, top])).outline(5)
        ends = np.array([wall.signed(outline).min(axis=1) for wall in walls if wall is not None])
        required = plan.required_clearance
        assert margins[i] >= ends.min(axis=0).max() - required - 1e-12
        error = max(wall.table_error for wall in walls if wall is not None)
        assert margins[i] == pytest.approx(plan.steps[i].best_margin, abs=error + 1e-3)
