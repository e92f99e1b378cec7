"""Results as dictionaries and DataFrames: every pressure, every step, read back."""

from __future__ import annotations

import json

import numpy as np
import pytest

import fluidrod as fr
from fluidrod.io.designfile import design_from_dict


@pytest.fixture(scope="module")
def paper():
    design = fr.load_design("paper-curved")
    sh = fr.shape(design.geometry, design.material, [0.0, 3 * fr.BAR, 6 * fr.BAR])
    plan = fr.plan_insertion(design, fr.get_anatomy("paper-basal-turn"), steps=4)
    return design, sh, plan


def test_shape_to_dict_covers_every_pressure(paper):
    _, sh, _ = paper
    d = json.loads(json.dumps(sh.to_dict()))
    assert [s["pressure_bar"] for s in d["shapes"]] == pytest.approx([0.0, 3.0, 6.0])
    for i, one in enumerate(d["shapes"]):
        assert one == json.loads(json.dumps(sh.to_dict(i)))
        np.testing.assert_array_equal(one["x_mm"], sh.x[i])


def test_shape_frame_is_the_arrays_in_long_form(paper):
    _, sh, _ = paper
    frame = sh.to_frame()
    count, n = sh.x.shape
    assert len(frame) == count * n
    six = frame[np.isclose(frame.pressure_bar, 6.0)]
    np.testing.assert_array_equal(six.x_mm.to_numpy(), sh.x[2])
    np.testing.assert_array_equal(six.curvature_per_mm.to_numpy(), sh.curvature[2])
    np.testing.assert_array_equal(six.s_mm.to_numpy(), sh.s)


def test_plan_frame_is_the_plan_csv(paper, tmp_path):
    _, _, plan = paper
    frame = plan.to_frame()
    header, _ = plan.csv_rows()
    assert list(frame.columns) == header and len(frame) == len(plan.steps)
    np.testing.assert_allclose(frame.pressure_exact_bar, plan.pressures_exact / fr.BAR)
    np.testing.assert_array_equal(frame.step, [s.index for s in plan.steps])


def test_design_to_dict_reads_back_as_the_same_design():
    for name in ("paper-curved", "synth-curved", "synth-straight-gap"):
        design = fr.load_design(name)
        data = json.loads(json.dumps(design.to_dict()))  # JSON-ready
        again = design_from_dict(data)
        assert fr.design_to_toml(again) == fr.design_to_toml(design)
        s = np.linspace(0, design.length, 50)
        # lengths are written to 12 significant digits
        np.testing.assert_allclose(again.geometry.radius(s), design.geometry.radius(s), rtol=1e-11)
        again_twice = design_from_dict(json.loads(json.dumps(again.to_dict())))
        np.testing.assert_array_equal(again_twice.geometry.radius(s), again.geometry.radius(s))


def test_reprs_are_short_and_notebooks_get_tables(paper):
    design, sh, plan = paper
    exact = fr.load_design("synth-curved-exact")  # a tabulated profile of 2,500 points
    for thing in (design, exact, sh, plan, plan.steps[0], fr.get_anatomy("paper-basal-turn")):
        assert len(repr(thing)) < 300, repr(thing)
    assert "paper-curved" in repr(plan) and "4/4 steps" in repr(plan)
    html = plan._repr_html_()
    assert html.startswith("<table>") and html.count("<tr>") == 1 + len(plan.steps)
    assert "<td>paper-curved</td>" in design._repr_html_()
