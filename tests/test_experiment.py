import itertools
import json
import xml.etree.ElementTree as ET

import ezdxf
import numpy as np
import pypdfium2 as pdfium
import pytest

import fluidrod as fr
from fluidrod.apps.cli import main
from fluidrod.apps.experiment import (
    compare_measurements,
    evenly_spaced_pressures,
    line_spacing,
    make_template,
    read_measurements,
    shape_deviation,
)

PAPER_LINES = [0.0, 0.3, 0.4, 0.46, 0.51, 0.56, 0.6]


@pytest.fixture(scope="module")
def design():
    return fr.load_design("paper-curved")


@pytest.fixture(scope="module")
def template(design):
    return make_template(design, PAPER_LINES, page="a4", date="2026-01-01")


def test_svg_is_true_scale(template, tmp_path):
    (path,) = template.write(tmp_path / "t.svg")
    root = ET.parse(path).getroot()
    assert root.get("width") == "210.000mm" and root.get("height") == "297.000mm"
    assert root.get("viewBox") == "0 0 210.000 297.000"  # one user unit = 1 mm
    ns = {"s": "http://www.w3.org/2000/svg"}
    ruler = root.find(".//s:polyline[@id='ruler']", ns)
    (x1, y1), (x2, y2) = (tuple(map(float, p.split(","))) for p in ruler.get("points").split())
    assert x2 - x1 == pytest.approx(100.0) and y1 == y2
    box = root.find(".//s:polyline[@id='checkbox']", ns)
    xs = [float(p.split(",")[0]) for p in box.get("points").split()]
    assert max(xs) - min(xs) == pytest.approx(50.0)
    # the fibre line of 0 bar is the model's fibre, translated
    line = root.find(".//s:polyline[@id='line1']", ns)
    pts = np.array([tuple(map(float, p.split(","))) for p in line.get("points").split()])
    model = template.lines[0].points
    assert np.allclose(np.diff(pts, axis=0), np.diff(model, axis=0) * [1, -1], atol=1e-3)


def test_pdf_is_true_scale_and_rendered_page_has_the_lines(template, tmp_path):
    (path,) = template.write(tmp_path / "t.pdf")
    pdf = pdfium.PdfDocument(str(path))
    assert len(pdf) == 1
    page = pdf[0]
    w, h = page.get_size()
    assert w == pytest.approx(210 / 25.4 * 72, abs=0.05) and h == pytest.approx(
        297 / 25.4 * 72, abs=0.05
    )
    dpmm = 20  # render at 20 pixels per mm
    image = np.asarray(page.render(scale=dpmm * 25.4 / 72).to_pil().convert("RGB")).astype(int)
    assert abs(image.shape[0] - 297 * dpmm) <= 1 and abs(image.shape[1] - 210 * dpmm) <= 1
    red = (image[..., 0] > 200) & (image[..., 1] < 80) & (image[..., 2] < 80)
    rows = np.nonzero(red.sum(axis=1) > 1000)[0]  # the ruler's long red line
    cols = np.nonzero(red[rows[-1]])[0]  # lower half of the line: below the ticks
    assert (cols.max() - cols.min() + 1) / dpmm == pytest.approx(100.0, abs=0.2)
    ink = image.sum(axis=-1) < 600
    assert ink.sum() > 10_000  # not empty
    margin = 5 * dpmm
    assert not ink[:margin].any() and not ink[-margin:].any()  # lines inside the page
    assert not ink[:, :margin].any() and not ink[:, -margin:].any()


def test_dxf_has_model_coordinates(template, tmp_path):
    (path,) = template.write(tmp_path / "t.dxf")
    doc = ezdxf.readfile(path)
    assert doc.units == ezdxf.units.MM
    msp = doc.modelspace()
    for i, line in enumerate(template.lines):
        (poly,) = msp.query(f'LWPOLYLINE[layer=="LINE_{i + 1}"]')
        pts = np.array([(p[0], p[1]) for p in poly.get_points()])
        assert np.allclose(pts, line.points, atol=1e-9)


def test_small_page_is_tiled_with_alignment_marks(design, tmp_path):
    t = make_template(design, [0.0, 0.6], page="150x150mm")
    assert len(t.tiles) > 1
    files = t.write(tmp_path / "tiles.svg")
    pages, manifest = files[:-1], files[-1]
    assert len(pages) == len(t.tiles)
    assert all('class="align"' in f.read_text() for f in pages)
    # the pages' manifest is written last and lists every page with its hash
    listed = json.loads(manifest.read_text())["files"]
    assert manifest.name == "tiles.manifest.json" and set(listed) == {p.name for p in pages}
    assert len(pdfium.PdfDocument(str(t.write(tmp_path / "tiles.pdf")[0]))) == len(t.tiles)


def test_evenly_spaced_pressures(design):
    p = evenly_spaced_pressures(design, 7, 0.0, 0.6)
    assert p[0] == 0.0 and p[-1] == 0.6 and np.all(np.diff(p) > 0)
    lines = [fr.shape(design.geometry, design.material, [q], intervals=400).fibre(0) for q in p]
    spacing = [line_spacing(a, b) for a, b in itertools.pairwise(lines)]
    assert np.ptp(spacing) <= 1e-6 * np.mean(spacing)


def test_comparison_statistics_by_hand(design, tmp_path):
    csv = tmp_path / "m.csv"
    csv.write_text(
        "demonstrator,model_pressure [bar],measured [bar]\n"
        "A,3,3.2\nB,3,3.4\nC,3,3.0\nA,6,5.5\nB,6,6.1\n"
    )
    _, model, measured = read_measurements(csv)
    result = compare_measurements(design, model, measured)
    first, second = result.lines
    assert first.model_pressure == pytest.approx(0.3) and first.count == 3
    assert first.mean == pytest.approx(0.32)
    assert first.std == pytest.approx(0.02)  # sample SD of 3.2, 3.4, 3.0 bar = 0.2 bar
    assert first.difference == pytest.approx(0.02)
    assert first.relative_difference == pytest.approx(0.02 / 0.3)
    assert second.mean == pytest.approx(0.58) and second.std == pytest.approx(
        np.std([0.55, 0.61], ddof=1)
    )
    assert result.largest_difference == pytest.approx(0.05)


def test_line_column_and_kpa(design, tmp_path):
    csv = tmp_path / "m.csv"
    csv.write_text("demonstrator,line,measured_kPa\n1,1,10\n2,2,320\n")
    _, model, measured = read_measurements(csv, [0.0, 0.3])
    assert model == pytest.approx([0.0, 0.3]) and measured == pytest.approx([0.01, 0.32])


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("demonstrator,model_pressure [bar],measured\n1,3,3\n", "no pressure unit"),
        ("demo,x,y\n1,2,3\n", "expected columns"),
        ("demonstrator,model_pressure [bar],measured [bar]\n1,3,abc\n", "line 2"),
        ("demonstrator,line,measured [bar]\n1,9,3\n", "template line 9"),
        ("demonstrator,model_pressure [bar],measured [bar]\n", "no measurements"),
    ],
)
def test_bad_measurement_csvs(design, tmp_path, capsys, text, message):
    csv = tmp_path / "bad.csv"
    csv.write_text(text)
    assert main(["compare", "paper-curved", str(csv), "--pressures", "0,3bar"]) == 2
    assert message in capsys.readouterr().err


def test_shape_deviation_of_digitised_points(design):
    sh = fr.shape(design.geometry, design.material, [0.3])
    pts = sh.fibre(0)[::50] + [0.0, 1.26]
    assert shape_deviation(design, 0.3, pts) == pytest.approx(1.0, abs=0.02)


def test_cli_template_and_compare(tmp_path, capsys):
    out = tmp_path / "t.pdf"
    assert main(["template", "paper-curved", "--count", "4", "--out", str(out), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert len(info["pressures_bar"]) == 4 and out.stat().st_size > 1000
    csv = tmp_path / "m.csv"
    csv.write_text("demonstrator,model_pressure [bar],measured [bar]\nA,3,3.2\nB,3,3.4\n")
    pts = tmp_path / "p.csv"
    d = fr.load_design("paper-curved")
    fib = fr.shape(d.geometry, d.material, [0.3]).fibre(0)[::40]
    pts.write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in fib))
    assert (
        main(
            [
                "compare",
                "paper-curved",
                str(csv),
                "--out",
                str(tmp_path / "cmp"),
                "--json",
                "--points",
                f"3bar={pts}",
            ]
        )
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["lines"][0]["demonstrators"] == 2
    assert data["shape_deviation_percent_of_L"]["3 bar"] < 0.01
    assert (tmp_path / "cmp" / "comparison.png").stat().st_size > 1000


def test_cli_template_of_an_insertion_sequence(tmp_path, capsys):
    out = tmp_path / "ins.dxf"
    assert (
        main(
            ["template", "paper-curved", "--insertion", "--steps", "3", "--out", str(out), "--json"]
        )
        == 0
    )
    assert json.loads(capsys.readouterr().out)["steps"] == 3
    layers = {e.dxf.layer for e in ezdxf.readfile(out).modelspace().query("LWPOLYLINE")}
    assert {"LINE_1", "LINE_2", "LINE_3", "LINE_4", "LINE_5"} <= layers  # 3 steps + 2 walls
