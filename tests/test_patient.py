"""A patient from CT points to a carrier that inserts without contact (SPEC §9)."""

import json
import math

import numpy as np
import pytest
from ct_patient import log_spiral_walls, segmented_points, write_points

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.design.designer import design_carrier
from fluidrod.numerics.curves import WallDistance

ENTRY = 2.0


@pytest.fixture(scope="module")
def ct_walls():
    inner, outer = log_spiral_walls(entry=ENTRY)
    return (
        inner,
        outer,
        segmented_points(inner, 600, 0.02, seed=11),
        segmented_points(outer, 600, 0.02, seed=12),
    )


@pytest.fixture(scope="module")
def patient_files(ct_walls, tmp_path_factory):
    folder = tmp_path_factory.mktemp("patient")
    _, _, inner, outer = ct_walls
    write_points(folder / "inner.csv", inner)
    write_points(folder / "outer.csv", outer)
    return folder


def test_fit_finds_the_straight_entry_and_the_frame(ct_walls):
    inner_true, _, inner, _ = ct_walls
    fit = fr.fit_wall(inner, 0.1)
    assert fit.max_deviation <= 0.1 and not fit.reversed
    assert fit.entry_length > 0.5  # the hook region is found (true length 2 mm)
    kappa = np.polynomial.polynomial.polyval(
        np.linspace(0, fit.curve.length, 200), fit.coefficients
    )
    assert kappa.min() > 0  # no ringing below zero at the base
    # the fitted wall lies on the true one (in the fit's frame), well inside the tolerance
    true_in_frame = fit.to_canonical(
        segmented_points(inner_true, 400, 0.0, seed=0)
    )  # noise-free points, same pose
    wall = WallDistance(fit.curve.extended(fit.entry_length), free_side=1.0)
    assert np.abs(wall(true_in_frame)[0]).max() < 0.06


def test_apex_first_points_give_the_same_anatomy(ct_walls):
    _, _, inner, outer = ct_walls
    base_first = fr.anatomy_from_points(inner, outer)
    apex_first = fr.anatomy_from_points(inner[::-1], outer[::-1])
    notes = apex_first.extra["notes"]
    assert any("reordered base first" in n for n in notes) and len(notes) == 2
    assert base_first.extra["notes"] == []
    assert apex_first.inner_polynomial == pytest.approx(base_first.inner_polynomial, rel=1e-6)
    assert apex_first.entry_length == pytest.approx(base_first.entry_length, rel=1e-6)
    np.testing.assert_allclose(apex_first.outer.points, base_first.outer.points, atol=1e-5)


def test_fit_is_linear_in_the_points_and_fast():
    """A 100,000-point segmentation fits in seconds; memory stays far below all-pairs
    (which would need 10^10 distances)."""
    import resource
    import time

    inner, _ = log_spiral_walls(entry=ENTRY)
    points = segmented_points(inner, 100_000, 0.02, seed=3)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    fit = fr.fit_wall(points, 0.1)
    elapsed = time.perf_counter() - start
    grown_mb = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) / 1024
    assert fit.max_deviation <= 0.1 and fit.entry_length > 0.5
    assert grown_mb < 400 and elapsed < 30


def test_ct_points_to_anatomy_file_to_design_to_plan(patient_files, tmp_path, capsys):
    folder = patient_files
    anatomy_file = tmp_path / "patient.toml"
    code = main(
        [
            "cochlea",
            "fit",
            str(folder / "inner.csv"),
            "--outer",
            str(folder / "outer.csv"),
            "--out",
            str(anatomy_file),
            "--json",
        ]
    )
    assert code == 0
    fit = json.loads(capsys.readouterr().out)
    assert fit["entry_length_mm"] > 0.5 and fit["anatomy_file"] == str(anatomy_file)
    text = anatomy_file.read_text()
    assert "sha256" in text and "[outer]" in text and "entry_length" in text
    out = tmp_path / "design"
    code = main(["design", str(anatomy_file), "--kind", "curved", "--out", str(out), "--json"])
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["feasible"] is True
    assert summary["feasible_steps"] == summary["steps"] == 10
    assert summary["min_margin_mm"] > 0 and summary["binding_constraint"] is None
    for name in ("design.toml", "plan.json", "plan.csv", "insertion.png", "report.md"):
        assert (out / name).stat().st_size > 0
    manifest = json.loads((out / "manifest.json").read_text())
    assert set(manifest["files"]) >= {"design.toml", "plan.json"}
    assert str(anatomy_file) in manifest["provenance"]["inputs_sha256"]
    # the design file names its anatomy by a path relative to itself
    assert 'anatomy = "../patient.toml"' in (out / "design.toml").read_text()
    # ... and the plan from the written files is the designed one, at every step
    code = main(["insert", str(out / "design.toml"), "--rule", "centred", "--json", "-q"])
    plan = json.loads(capsys.readouterr().out)
    designed = json.loads((out / "plan.json").read_text())
    assert code == 0 and plan["feasible"]
    for a, b in zip(plan["steps"], designed["steps"], strict=True):
        assert a["pressure_exact_bar"] == pytest.approx(b["pressure_exact_bar"], abs=1e-9)
        assert a["margin_mm"] == pytest.approx(b["margin_mm"], abs=1e-9)


def test_written_anatomy_and_design_files_give_the_same_plan(ct_walls, tmp_path):
    _, _, inner, outer = ct_walls
    anatomy = fr.anatomy_from_points(inner, outer, name="p")
    path = fr.save_anatomy(anatomy, tmp_path / "p.toml")
    again = fr.load_anatomy_file(path)
    np.testing.assert_array_equal(again.inner.points, anatomy.inner.points)
    np.testing.assert_array_equal(again.outer.points, anatomy.outer.points)
    assert again.entry_length == anatomy.entry_length
    result = design_carrier(anatomy, kind="straight", steps=6)
    design_path = fr.save_design(
        __import__("dataclasses").replace(result.design, anatomy=str(path)), tmp_path / "d.toml"
    )
    design = fr.load_design(design_path)
    first = fr.plan_insertion(result.design, anatomy, steps=6, rule="centred")
    second = fr.plan_insertion(design, again, steps=6, rule="centred")
    for a, b in zip(first.steps, second.steps, strict=True):
        # (the design file keeps 12 digits of the radii: the same plan to 1e-8 bar)
        assert a.pressure_exact == pytest.approx(b.pressure_exact, abs=1e-9)
        assert a.margin == pytest.approx(b.margin, abs=1e-9)


@pytest.mark.parametrize("kind", ["curved", "straight"])
def test_designed_offset_is_the_smallest_margin_optimum(kind):
    """The chosen offset maximises the public objective: on a grid of a quarter of the
    offset tolerance over +-1.5 mm around it (at 9.5:1), no offset is better by more
    than the objective's ripple from the wall tables (0.02 mm); the grid brackets a real
    maximum; and the plan's exact best margin there is the objective within the
    tables' error."""
    anatomy = fr.get_anatomy("escude-A9.23")
    result = design_carrier(anatomy, kind=kind)
    assert result.feasible
    tolerance = 1e-3 * result.design.length  # the search's tolerance on a (mm)
    grid = result.offset + np.arange(-1.5, 1.5 + 1e-9, 0.25 * tolerance)
    values = np.array([result.best_margin_at(float(a)) for a in grid])
    at_best = result.best_margin_at(result.offset)
    assert at_best >= values.max() - 0.02, (grid[np.argmax(values)], values.max(), at_best)
    assert values[0] < at_best - 0.1 and values[-1] < at_best - 0.1
    assert abs(at_best - result.best_margin) <= 0.05


@pytest.mark.parametrize("value", [7.9, 8.5, 9.23, 10.0, 10.8])
@pytest.mark.parametrize("kind", ["curved", "straight"])
def test_escude_patients_get_insertable_carriers(value, kind):
    result = design_carrier(fr.get_anatomy(f"escude-A{value}"), kind=kind)
    assert result.feasible, result.binding_constraint
    assert all(s.pressure_exact is not None for s in result.plan.steps)
    assert result.min_margin > 0


def test_builtin_designed_carriers_are_insertable_and_a57_is_not(paper_anatomy):
    from fluidrod.io.designfile import DESIGNED_OFFSETS

    for name in ("synth-curved", "synth-straight"):
        plan = fr.plan_insertion(fr.load_design(name), paper_anatomy)
        assert plan.feasible, name
    plan = fr.plan_insertion(fr.load_design("synth-curved-a5.7"), paper_anatomy)
    assert not any(s.pressure_exact is not None for s in plan.steps)
    # for the stated reason: at the stylet tip the gap to the inner wall is a - h - r at
    # the carrier's point held there (s = L - Lf), whatever the pressure: 1.18 mm at the
    # first step down to a - h - r2 = 0.22 mm at full insertion, always below the 1.26 mm
    # required (the carrier's base points, the first and last of its outline, at 7
    # pressures up to the limit)
    from fluidrod.planning.insertion import plan_walls

    d = fr.load_design("synth-curved-a5.7")
    g = d.geometry
    assert 5.7 - 1.65 - float(g.radius(0.0)) == pytest.approx(0.22, abs=0.01)
    walls, parts, _, _ = plan_walls(d, paper_anatomy, plan)
    pressures = np.linspace(0.0, plan.max_pressure, 7)
    for step, part in zip(plan.steps, parts, strict=True):
        base = part(pressures).outline(5)[:, [0, -1]].reshape(-1, 2)
        at_tip = walls[0](base)[0].reshape(len(pressures), 2).min(axis=1)
        gap = 5.7 - 1.65 - float(g.radius(g.length - step.free_length))
        np.testing.assert_allclose(at_tip, gap, atol=1e-6)
        assert gap < plan.required_clearance
    # the stored offsets are what the design search finds (to its tolerance)
    for kind in ("curved", "straight"):
        found = design_carrier(paper_anatomy, kind=kind, profile="cone-least-squares")
        assert found.offset == pytest.approx(DESIGNED_OFFSETS[kind], abs=0.126)


def test_under_a_radius_range_the_search_finds_the_constrained_optimum():
    """Where the mouldable radii bind, the objective's kink is not the pressure range's
    end balance of the binding step (there the margin falls off a cliff: the largest
    radius grows with the offset): the search does not read the balance there, and
    finds a feasible carrier within its offset tolerance of the best offset on a grid of
    the whole interval (read as a kink, the balance led it past the cliff to an
    infeasible one)."""
    anatomy = fr.get_anatomy("escude-A9.23")
    free = design_carrier(anatomy)
    g = free.design.geometry
    largest = float(g.radius(g.sample_points(257)).max())
    result = design_carrier(anatomy, radius_range=(1.0, largest - 0.05))
    lo, hi = result.offset_range
    step = 0.05
    grid = np.arange(lo, hi, step)
    values = [result.best_margin_at(float(a)) for a in grid]
    best = float(grid[int(np.argmax(values))])
    xatol = 1e-3 * result.inputs["length_mm"]
    assert result.feasible, result.binding_constraint
    assert abs(result.offset - best) <= 2 * xatol + step
    assert result.best_margin_at(result.offset) > 0.9 * max(values)


def test_infeasible_design_names_its_binding_constraint(capsys):
    # a clearance that the scala cannot give at the base: 40 % of its width each side
    code = main(["design", "escude-A9.23", "--clearance", "7mm", "--json"])
    summary = json.loads(capsys.readouterr().out)
    assert code == 0 and summary["feasible"] is False
    assert "narrower than the carrier" in summary["binding_constraint"]
    assert main(["design", "escude-A9.23", "--clearance", "7mm", "--strict", "--json"]) == 3


def test_curvature_sign_and_unreachable_target_are_refused(tmp_path, capsys):
    # a wall whose curvature changes sign: the fibre target turns the other way
    wall = tmp_path / "s.toml"
    wall.write_text(
        'name = "s-bend"\n[inner]\npolynomial_per_mm = [0.1, -0.03]\nlength = "12 mm"\n'
        '[outer]\nwidth = "1.8 mm"\n'
    )
    # (an anatomy file refuses such a wall when it is read; the API's anatomy is built here)
    with pytest.raises(fr.AnatomyError, match="turns clockwise"):
        fr.get_anatomy(str(wall))
    from fluidrod.anatomy.cochlea import polynomial_wall

    inner = polynomial_wall([0.1, -0.03], 12.0)
    anatomy = fr.Anatomy("s-bend", inner, inner.offset(-1.8), 1.0, valid_length=12.0)
    inputs = dict(
        pressure=0.6,
        cavity_radius=0.95,
        fibre_offset=1.65,
        offset=5.0,
        material=fr.ConstantModulus(0.826),
        length=100.0,
        scale=9.5,
    )
    with pytest.raises(fr.UnreachableTargetError, match=r"not positive from s = [\d.]+ to"):
        fr.synthesize(anatomy, kind="curved", **inputs)
    with pytest.raises(fr.UnreachableTargetError, match="not positive"):
        fr.exact_radius([0.1, -0.02], 0.95, 1.65, 0.6, 0.826)
    args = ["synthesize", str(wall), "--kind", "curved", "--pressure", "6bar"]
    args += ["--cavity-radius", "0.95mm", "--fibre-offset", "1.65mm", "--offset", "5mm"]
    args += ["--modulus", "0.826MPa", "--length", "100mm", "--scale", "9.5"]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert "turns clockwise" in err and "Traceback" not in err and len(err.splitlines()) == 1
    # a target Eq. 6 cannot reach: the fibre would lie outside the wall
    with pytest.raises(fr.UnreachableTargetError, match="largest reachable curvature"):
        fr.synthesize(
            fr.get_anatomy("paper-basal-turn"), kind="curved", **{**inputs, "pressure": 0.001}
        )
    args[1] = "paper-basal-turn"
    assert main([*args[:5], "0.01bar", *args[6:]]) == 2
    assert "largest reachable curvature" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["design", "paper-basal-turn", "--length", "500mm"], "longer than the inner wall"),
        (["design", "paper-basal-turn", "--clearance", "1"], "1 % of L"),
        (["design", "paper-basal-turn", "--pressure", "bar"], "no number"),
        (["design", "nowhere.toml"], "neither a built-in anatomy"),
        (["design", "paper-basal-turn", "--kind", "wavy"], "invalid choice"),
        (["design", "paper-basal-turn", "--radius-range", "3mm,1mm"], "MIN < MAX"),
    ],
)
def test_design_bad_input(args, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main([*args, "--out", "d"]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "d").exists()


def test_crossing_walls_are_refused(ct_walls):
    inner_true, _, inner, _ = ct_walls
    # an "outer" wall that starts lateral of the inner one and crosses it half-way
    width = np.linspace(1.8, -1.0, len(inner_true.s))
    crossing = segmented_points(inner_true.offset(-width), 600, 0.02, seed=13)
    with pytest.raises(fr.AnatomyError, match="crosses the inner wall"):
        fr.anatomy_from_points(inner, crossing)


def test_scala_too_narrow_for_the_clearance_is_refused():
    anatomy = fr.get_anatomy("paper-basal-turn")
    with pytest.raises(fr.InputError, match="not more than twice the clearance"):
        design_carrier(anatomy, clearance=10.0)
    assert math.isfinite(design_carrier(anatomy, steps=3).min_margin)


def test_the_search_finds_the_offsets_where_a_carrier_can_be_made():
    """At 1 bar a curved carrier for escude-A10.8 (250 degrees) can be made only at large
    offsets (smaller ones need a radius at or inside the fibre somewhere): the coarse
    bracket finds them and the carrier is feasible; at a fixed small offset the
    synthesis says the target is unreachable (not a bare DesignError)."""
    anatomy = fr.escude_anatomy(10.8, turn=math.radians(250.0))
    result = design_carrier(anatomy, kind="curved", pressure=1 * fr.BAR)
    assert result.feasible, result.binding_constraint
    lo, hi = result.offset_range
    assert result.offset > lo + 0.5 * (hi - lo)
    assert any(m == -math.inf for _, m in result.evaluations)
    with pytest.raises(fr.UnreachableTargetError):
        fr.synthesize(
            anatomy,
            kind="curved",
            pressure=1 * fr.BAR,
            cavity_radius=0.95,
            fibre_offset=1.65,
            offset=lo + 0.1 * (hi - lo),
            material=fr.ConstantModulus(0.826),
            length=126.0,
            scale=9.5,
        )


def test_where_an_earlier_step_binds_the_search_is_repeated_on_every_step(monkeypatch):
    """Where the chosen offset's plan shows an earlier step binding, the search is
    repeated on the public objective (every step's margin): the offset it then chooses
    is that objective's optimum on a grid, and the offsets tried are the repeat's."""
    import fluidrod.design.designer as designer

    anatomy = fr.get_anatomy("escude-A9.23")
    monkeypatch.setattr(designer, "_binds_before_the_last", lambda plan: True)
    result = design_carrier(anatomy, kind="curved", steps=4)
    tolerance = 1e-3 * result.design.length
    grid = result.offset + np.arange(-1.0, 1.0 + 1e-9, 0.5 * tolerance)
    values = [result.best_margin_at(float(a)) for a in grid]
    assert result.best_margin_at(result.offset) >= max(values) - 0.02
    for a, m in result.evaluations:
        if a != result.offset:
            assert m == pytest.approx(result.best_margin_at(a), abs=1e-12)


def test_a_tolerance_far_below_the_points_scatter_is_refused_quickly(ct_walls):
    """A tolerance 10^4 times below what any degree reaches: the fit stops where the
    deviation levels off (two degrees gaining under 10 % each) and says so, instead of
    trying every degree (18 s before on this machine)."""
    import time

    points = ct_walls[2]
    start = time.perf_counter()
    with pytest.raises(fr.AnatomyError, match="levels off"):
        fr.fit_wall(points, 1e-6, max_degree=8)
    assert time.perf_counter() - start < 30.0
    # a tolerance within reach is met as before
    fit = fr.fit_wall(points, 0.1, max_degree=8)
    assert fit.max_deviation <= 0.1
