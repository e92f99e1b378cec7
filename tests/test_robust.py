"""Robust design and the tolerance advice, against plain evaluations of the same perturbations."""

import json
import math

import pytest

import fluidrod as fr
from fluidrod.anatomy.cochlea import escude_anatomy
from fluidrod.apps.cli import main
from fluidrod.design.robust import design_robust
from fluidrod.planning.sensitivity import tolerance_advice
from fluidrod.planning.uncertainty import Uncertainty, plan_robustness
from fluidrod.planning.walls import WallTables

#: tolerances under which the stylet's stop limits the plan and alone can reach 95 %
STYLET_LIMITED = Uncertainty(modulus=0.01, pressure=0.001, stylet=0.5, radius=0.003, walls=0.01)


@pytest.fixture(scope="module")
def escude_plan():
    anatomy = escude_anatomy(9.23)
    tables = WallTables()
    result = fr.design_carrier(anatomy, kind="curved", scale=1.0, tables=tables)
    return anatomy, result, tables


@pytest.mark.parametrize("a_value", [7.9, 10.8])
def test_robust_design_is_at_least_the_nominal_and_repeatable(a_value):
    anatomy = escude_anatomy(a_value)
    first = design_robust(anatomy, kind="curved", scale=1.0, count=200, seed=3)
    assert first.robustness.probability_clear >= first.nominal_robustness.probability_clear
    # its P(clear) is the plan's under the same draws (a seed, not a shared object)
    again = plan_robustness(first.result.design, anatomy, first.result.plan, count=200, rng=3)
    assert again.probability_clear == first.robustness.probability_clear
    second = design_robust(anatomy, kind="curved", scale=1.0, count=200, seed=3)
    assert second.result.offset == first.result.offset
    lo, hi = first.nominal.offset_range
    assert lo <= first.result.offset <= hi
    assert not first.feasible_robust  # the lab's tolerances at 1:1: far below 95 %


def test_robust_design_reaches_a_target_and_takes_the_largest_margin_there():
    anatomy = escude_anatomy(9.23)
    tight = Uncertainty(modulus=0.02, pressure=0.002, stylet=0.1, radius=0.006, walls=0.02)
    rd = design_robust(anatomy, kind="curved", scale=1.0, count=200, uncertainty=tight, target=0.9)
    assert rd.feasible_robust and rd.robustness.probability_clear >= 0.9
    reaching = [
        a
        for a, _ in rd.evaluations
        if plan_robustness(
            fr.design_carrier(anatomy, kind="curved", scale=1.0, offset=a).design,
            anatomy,
            fr.design_carrier(anatomy, kind="curved", scale=1.0, offset=a).plan,
            uncertainty=tight,
            count=200,
        ).probability_clear
        >= 0.9
    ]
    margins = {
        a: fr.design_carrier(anatomy, kind="curved", scale=1.0, offset=a).min_margin
        for a in reaching
    }
    assert rd.result.min_margin == pytest.approx(max(margins.values()), abs=1e-9)


def test_advice_one_at_a_time_equals_plain_evaluations(escude_plan):
    anatomy, result, tables = escude_plan
    advice = tolerance_advice(
        result.design,
        anatomy,
        result.plan,
        uncertainty=STYLET_LIMITED,
        count=300,
        seed=5,
        tables=tables,
    )
    sds = {"modulus": 0.01, "pressure": 0.001, "stylet": 0.5, "radius": 0.003, "walls": 0.01}
    for row in advice.inputs:
        alone = Uncertainty(**{n: (v if n == row.name else 0.0) for n, v in sds.items()})
        without = Uncertainty(**{n: (0.0 if n == row.name else v) for n, v in sds.items()})
        assert (
            row.p_alone
            == plan_robustness(
                result.design,
                anatomy,
                result.plan,
                uncertainty=alone,
                count=300,
                rng=5,
                tables=tables,
            ).probability_clear
        )
        assert (
            row.p_without
            == plan_robustness(
                result.design,
                anatomy,
                result.plan,
                uncertainty=without,
                count=300,
                rng=5,
                tables=tables,
            ).probability_clear
        )
    assert advice.limiting == "stylet"
    stylet = next(i for i in advice.inputs if i.name == "stylet")
    assert stylet.sd_for_target is not None and 0 < stylet.sd_for_target < 0.5

    # the bisection's bracket: at the SD found the target is reached, 1/64 of today's
    # SD above it not
    def p_at(sd):
        u = Uncertainty(**{**sds, "stylet": sd})
        return plan_robustness(
            result.design, anatomy, result.plan, uncertainty=u, count=300, rng=5, tables=tables
        ).probability_clear

    assert p_at(stylet.sd_for_target) >= 0.95 > p_at(stylet.sd_for_target + 0.5 / 64)
    assert any("stylet's stop within" in s for s in advice.sentences())


def test_cli_design_robust(tmp_path, capsys):
    out = tmp_path / "d"
    code = main(
        [
            "design",
            "escude-A9.23",
            "--scale",
            "1",
            "--robust",
            "--perturbations",
            "100",
            "--out",
            str(out),
            "--json",
            "--stylet-sd",
            "0.3mm",
        ]
    )
    assert code == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["feasible_robust"] is False
    assert summary["robust_design"]["p_clear"] == summary["p_clear"]
    assert summary["limiting_perturbation"] in ("modulus", "pressure", "stylet", "radius", "walls")
    assert summary["uncertainty"]["stylet_sd_mm_at_1to1"] == pytest.approx(0.3)
    assert len(summary["tolerance_advice"]["inputs"]) == 5
    assert (out / "tolerances.png").is_file()
    report = (out / "report.md").read_text()
    assert "## Robust design" in report and "## Tolerances for 95 %" in report
    assert main(["design", "escude-A9.23", "--robust", "--target", "120%"]) == 2
    assert main(["design", "escude-A9.23", "--robust", "--perturbations", "5"]) == 2
    assert (
        main(
            [
                "design",
                "escude-A9.23",
                "--scale",
                "1",
                "--robust",
                "--perturbations",
                "20",
                "--strict",
            ]
        )
        == 3
    )
    assert math.isfinite(summary["p_clear_ci"][0])


def test_results_to_frame(escude_plan):
    pytest.importorskip("pandas")
    anatomy, result, tables = escude_plan
    frame = result.to_frame()
    assert len(frame) == 10 and set(frame["offset_mm"]) == {result.offset}
    schedule = fr.operating_schedule(result.design, anatomy, result.plan, perturbations=0)
    table = schedule.to_frame()
    assert list(table.columns)[:3] == ["step", "free_length_mm", "depth_deg"]
    assert table["pressure_bar"].tolist() == pytest.approx([s.pressure for s in schedule.steps])
    advice = tolerance_advice(result.design, anatomy, result.plan, count=50, tables=tables)
    assert advice.to_frame()["perturbation"].tolist() == [i.name for i in advice.inputs]
