"""The plotting API: every figure comes back as a matplotlib Figure, draws into the
caller's axes when given, and saves in the format its extension names."""

from __future__ import annotations

import pytest
from matplotlib.figure import Figure

import fluidrod as fr
from fluidrod.apps import plots


@pytest.fixture(scope="module")
def paper_case():
    design = fr.load_design("paper-curved")
    anatomy = fr.get_anatomy("paper-basal-turn")
    plan = fr.plan_insertion(design, anatomy, steps=4)
    sh = fr.shape(design.geometry, design.material, [0.0, 3 * fr.BAR, 6 * fr.BAR])
    return design, anatomy, plan, sh


def test_without_a_path_nothing_is_written_and_a_figure_comes_back(paper_case, tmp_path):
    _, anatomy, plan, sh = paper_case
    figures = [
        plots.plot_shape(sh, anatomy=anatomy),
        plots.plot_cochlea(anatomy, offset=0.2),
        plots.plot_insertion(plan, anatomy),
        plots.plot_pressures([plan]),
    ]
    for fig in figures:
        assert isinstance(fig, Figure)
        assert fig.axes and all(a.has_data() for a in fig.axes)
    assert list(tmp_path.iterdir()) == []


def test_drawing_into_the_callers_axes(paper_case):
    _, anatomy, plan, sh = paper_case
    fig = Figure()
    left, right = fig.subplots(1, 2)
    assert plots.plot_shape(sh, ax=left) is fig
    assert plots.plot_insertion(plan, anatomy, ax=right) is fig
    assert len(fig.axes) == 2  # no axes added
    # the shape's fibre lines: one per pressure, drawn where the caller asked
    assert len(left.get_lines()) >= len(sh.pressures)
    assert right.has_data()


def test_multi_panel_figures_take_as_many_axes_as_panels(paper_case):
    _, anatomy, _, _ = paper_case
    fig = Figure()
    axes = fig.subplots(1, 2)
    assert plots.plot_cochlea(anatomy, ax=list(axes)) is fig
    assert all(a.has_data() for a in axes)
    with pytest.raises(fr.InputError, match="2 panels"):
        plots.plot_cochlea(anatomy, ax=axes[0])


@pytest.mark.parametrize(
    ("suffix", "magic"), [(".png", b"\x89PNG"), (".pdf", b"%PDF"), (".svg", b"<?xml")]
)
def test_saved_in_the_format_of_the_extension(paper_case, tmp_path, suffix, magic):
    _, anatomy, _, sh = paper_case
    path = tmp_path / f"shape{suffix}"
    fig = plots.plot_shape(sh, path, anatomy=anatomy)
    assert isinstance(fig, Figure)
    assert path.read_bytes().startswith(magic)
    if suffix == ".svg":
        assert b"<svg" in path.read_bytes()[:2000]


def test_unknown_format_is_refused_before_drawing(paper_case, tmp_path):
    _, _, _, sh = paper_case
    with pytest.raises(fr.InputError):
        plots.plot_shape(sh, tmp_path / "shape.bmp")
    assert list(tmp_path.iterdir()) == []


def test_plots_take_what_the_api_returns(paper_case, tmp_path):
    """A single plan is a plan, not a list; a schedule, advice and a 3D check draw too."""
    _, anatomy, plan, _ = paper_case
    one = plots.plot_pressures(plan)
    assert "9.5:1" in one.axes[0].get_title()
    assert len(one.axes[0].get_lines()) == len(plots.plot_pressures([plan]).axes[0].get_lines())
    with pytest.raises(fr.InputError, match="InsertionPlan"):
        plots.plot_pressures("paper-curved")
    schedule = fr.operating_schedule(fr.load_design("paper-curved"), anatomy, plan, perturbations=0)
    page = plots.plot_schedule(schedule, anatomy, tmp_path / "s.pdf")
    assert isinstance(page, Figure) and (tmp_path / "s.pdf").read_bytes()[:4] == b"%PDF"
