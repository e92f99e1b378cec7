"""Experiments (docs/patient.md): true-scale templates and measured-against-model comparison.

A **template** is the model's fibre lines at several pressures drawn at 1:1 on paper, so
a demonstrator clamped over it can be pressurised until it covers each line. It carries
the clamp position and direction, a 100 mm ruler and a 50 mm scale-check square, a label
per line and a title block; it is written as PDF or SVG (millimetre page units, 1:1) or
DXF (model coordinates in mm, for laser cutting), tiled over several pages with alignment
marks when it does not fit on one.

**Evenly spaced pressures**: the spacing of two lines is the *largest distance between
corresponding points* (same arc length) of the two fibres; the pressures are chosen so
that all neighbouring spacings are equal.

Lengths in mm, pressures in MPa (bar in labels and files).
"""

from __future__ import annotations

import datetime as _dt
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import brentq

from fluidrod.errors import InputError
from fluidrod.io.outputs import atomic_write, write_manifest
from fluidrod.io.tables import atomic_write_text, read_columns, read_text
from fluidrod.model.design import Design
from fluidrod.model.material import ConstantModulus
from fluidrod.model.rod import shape
from fluidrod.units import BAR, parse_quantity

__all__ = [
    "PAGE_SIZES",
    "Comparison",
    "Template",
    "compare_measurements",
    "evenly_spaced_pressures",
    "line_spacing",
    "make_template",
    "read_measurements",
    "shape_deviation",
]

FloatArray = NDArray[np.float64]

#: Page sizes (width, height) in mm, portrait.
PAGE_SIZES = {
    "a4": (210.0, 297.0),
    "a3": (297.0, 420.0),
    "a2": (420.0, 594.0),
    "letter": (215.9, 279.4),
}
MARGIN = 10.0
RULER = 100.0
CHECK_BOX = 50.0
FURNITURE_HEIGHT = 75.0
FURNITURE_WIDTH = 170.0
OVERLAP = 15.0


# --------------------------------------------------------------------------- spacing
def line_spacing(a: FloatArray, b: FloatArray) -> float:
    """Largest distance (mm) between corresponding points of two fibre lines ``(N, 2)``."""
    return float(np.max(np.hypot(*(np.asarray(a) - np.asarray(b)).T)))


def evenly_spaced_pressures(
    design: Design, count: int, low: float, high: float, free_length: float | None = None
) -> FloatArray:
    """``count`` pressures from ``low`` to ``high`` (MPa) whose fibre lines are evenly spaced.

    Spacing as in :func:`line_spacing`. The first and last pressures are the range ends;
    the spacing ``d`` is found by bisection such that stepping ``d`` from line to line
    (each step by Brent's method, the spacing growing monotonically with pressure) lands
    on ``high``.
    """
    if count < 2:
        raise InputError(f"count: {count}; expected at least 2")
    if not (0 <= low < high):
        raise InputError(f"range: {low / BAR:g}-{high / BAR:g} bar; expected 0 <= low < high")
    g, m = design.geometry, design.material

    def fibre(p: float) -> FloatArray:
        return shape(g, m, [p], free_length, intervals=400).fibre(0)

    def step_from(p: float, d: float) -> float | None:
        base = fibre(p)
        if line_spacing(base, fibre(high)) < d:
            return None
        return brentq(lambda q: line_spacing(base, fibre(q)) - d, p, high, xtol=1e-12)

    def end_after(d: float) -> float:
        p = low
        for _ in range(count - 2):
            nxt = step_from(p, d)
            if nxt is None:
                return -1.0  # ran out of range: d too large
            p = nxt
        return line_spacing(fibre(p), fibre(high)) - d

    total = line_spacing(fibre(low), fibre(high))
    lo_d, hi_d = total / (count - 1) * 0.2, total
    # end_after < 0 when d is too large, > 0 when too small
    for _ in range(200):
        mid = 0.5 * (lo_d + hi_d)
        if end_after(mid) > 0:
            lo_d = mid
        else:
            hi_d = mid
        if hi_d - lo_d < 1e-10 * total:
            break
    d = 0.5 * (lo_d + hi_d)
    out = [low]
    for _ in range(count - 2):
        nxt = step_from(out[-1], d)
        if nxt is None:
            raise InputError("could not space the lines evenly in this range")
        out.append(nxt)
    out.append(high)
    return np.array(out)


# --------------------------------------------------------------------------- templates
@dataclass(frozen=True)
class TemplateLine:
    label: str
    pressure: float | None
    points: FloatArray  # (N, 2) model coordinates, mm


@dataclass(frozen=True)
class Template:
    """A true-scale template (all coordinates in mm).

    Attributes
    ----------
    lines : tuple of TemplateLine
        The fibre lines in model coordinates (the clamp at the origin, along +x).
    page : tuple
        Page size (width, height) used.
    offset : ndarray
        Model-to-sheet translation (mm): sheet = model + offset.
    sheet : tuple
        Size of the whole drawing (mm) before tiling.
    tiles : tuple
        Lower-left corners (sheet coordinates, mm) of the pages.
    title : str
    """

    lines: tuple[TemplateLine, ...]
    page: tuple[float, float]
    offset: FloatArray
    sheet: tuple[float, float]
    tiles: tuple[tuple[float, float], ...]
    title: str
    ruler_origin: tuple[float, float]
    box_origin: tuple[float, float]
    clamp: FloatArray = field(repr=False)

    def write(self, path: str | Path) -> list[Path]:
        """Write PDF, SVG or DXF by the extension; returns the files written."""
        path = Path(path)
        ext = path.suffix.lower()
        if ext == ".pdf":
            return [_write_pdf(self, path)]
        if ext == ".svg":
            pages = _write_svg(self, path)
            if len(pages) == 1:
                return pages
            manifest = write_manifest(
                path.parent,
                {p.name: f"template page {k + 1} of {len(pages)}" for k, p in enumerate(pages)},
                extra={"title": self.title, "page_mm": list(self.page)},
                name=f"{path.stem}.manifest.json",
            )
            return [*pages, manifest]
        if ext == ".dxf":
            return [_write_dxf(self, path)]
        raise InputError(f"template: {path.name}: unknown format {ext!r}; use .pdf, .svg or .dxf")

    def to_dict(self) -> dict:
        return {
            "title": self.title,
            "page_mm": list(self.page),
            "pages": len(self.tiles),
            "offset_mm": self.offset.tolist(),
            "lines": [
                {
                    "label": ln.label,
                    "pressure_bar": None if ln.pressure is None else ln.pressure / BAR,
                    "x_mm": ln.points[:, 0].tolist(),
                    "y_mm": ln.points[:, 1].tolist(),
                }
                for ln in self.lines
            ],
        }


def parse_page(page: str) -> tuple[float, float]:
    """``a4``, ``a3``, ``a2``, ``letter`` or ``WxHmm`` (e.g. ``500x300mm``) to (w, h) mm."""
    key = page.strip().lower()
    if key in PAGE_SIZES:
        return PAGE_SIZES[key]
    if "x" in key:
        w, h = key.split("x", 1)
        unit = "".join(c for c in h if c.isalpha()) or "mm"
        try:
            wv = parse_quantity(
                f"{w.strip()} {unit}" if not any(c.isalpha() for c in w) else w, "length", "page"
            )
            hv = parse_quantity(h if any(c.isalpha() for c in h) else f"{h} mm", "length", "page")
        except InputError:
            raise InputError(f"page: {page!r}; expected a4, a3, a2, letter or WxHmm") from None
        if wv < 100 or hv < 100:
            raise InputError(f"page: {page!r} is smaller than 100 mm x 100 mm")
        return wv, hv
    raise InputError(f"page: {page!r}; expected a4, a3, a2, letter or WxHmm")


def make_template(
    design: Design,
    pressures: Sequence[float] | None = None,
    *,
    free_length: float | None = None,
    lines: Sequence[tuple[str, float | None, FloatArray]] | None = None,
    page: str = "a4",
    title: str | None = None,
    date: str | None = None,
) -> Template:
    """Lay out a true-scale template of a design's fibre lines.

    Parameters
    ----------
    design
        The carrier (its lengths are drawn as they are: a 9.5:1 design draws at 9.5:1).
    pressures
        Pressures (MPa) of the lines; or give ``lines`` directly as
        ``(label, pressure or None, points (N, 2) mm)``, e.g. an insertion sequence.
    free_length
        Free length (mm) of the lines (default the whole carrier).
    page
        ``a4``, ``a3``, ``a2``, ``letter`` or ``WxHmm``; landscape is used when it needs
        fewer pages.
    """
    if lines is None:
        if pressures is None or len(pressures) == 0:
            raise InputError("template: give pressures or lines")
        sh = shape(
            design.geometry,
            design.material,
            np.asarray(pressures, dtype=float),
            free_length,
            tolerance=1e-6,
        )
        built = tuple(
            TemplateLine(f"{p / BAR:.3g} bar", float(p), sh.fibre(i))
            for i, p in enumerate(sh.pressures)
        )
    else:
        built = tuple(TemplateLine(lbl, p, np.asarray(pts, dtype=float)) for lbl, p, pts in lines)
    pts = np.vstack([ln.points for ln in built])
    reach = float(np.max(design.geometry.radius([0.0, design.length]))) + 5.0
    clamp = np.array([[-30.0, -reach], [0.0, -reach], [0.0, reach], [-30.0, reach]])
    lo = np.minimum(pts.min(axis=0), clamp.min(axis=0)) - 12.0
    hi = np.maximum(pts.max(axis=0), clamp.max(axis=0)) + 12.0
    size = hi - lo
    sheet_w = max(size[0], FURNITURE_WIDTH)
    sheet_h = size[1] + FURNITURE_HEIGHT
    offset = np.array([0.0, FURNITURE_HEIGHT]) - lo
    best = None
    for w, h in (parse_page(page), parse_page(page)[::-1]):
        tiles = _tiles(sheet_w, sheet_h, w, h)
        if best is None or len(tiles) < len(best[1]):
            best = ((w, h), tiles)
    if best is None:  # pragma: no cover - the loop always runs twice
        raise RuntimeError("no page orientation")
    (pw, ph), tiles = best
    if len(tiles) == 1:  # centre on the single page
        tiles = [(-(pw - sheet_w) / 2, -(ph - sheet_h) / 2)]
    material = design.material
    mat = (
        f"E = {material.youngs_modulus:g} MPa"
        if isinstance(material, ConstantModulus)
        else "E(p) table"
    )
    day = date or _dt.date.today().isoformat()
    text = title or (f"{design.name} ({design.kind}), scale {design.scale:g}:1, {mat}, {day}")
    return Template(
        lines=built,
        page=(pw, ph),
        offset=offset,
        sheet=(sheet_w, sheet_h),
        tiles=tuple(tiles),
        title=text,
        ruler_origin=(10.0, 35.0),
        box_origin=(120.0, 22.0),
        clamp=clamp,
    )


def _tiles(sheet_w: float, sheet_h: float, page_w: float, page_h: float):
    usable_w, usable_h = page_w - 2 * MARGIN, page_h - 2 * MARGIN
    if sheet_w <= usable_w and sheet_h <= usable_h:
        return [(0.0, 0.0)]
    step_w, step_h = usable_w - OVERLAP, usable_h - OVERLAP
    nx = max(1, math.ceil((sheet_w - OVERLAP) / step_w))
    ny = max(1, math.ceil((sheet_h - OVERLAP) / step_h))
    return [(-MARGIN + i * step_w, -MARGIN + j * step_h) for j in range(ny) for i in range(nx)]


def _primitives(t: Template):
    """Drawing primitives in sheet coordinates (mm, y up): (kind, data, style)."""
    prims: list[tuple[str, object, dict]] = []
    colors = [
        "#1f77b4",
        "#d62728",
        "#2ca02c",
        "#9467bd",
        "#ff7f0e",
        "#8c564b",
        "#e377c2",
        "#17becf",
        "#7f7f7f",
        "#bcbd22",
    ]
    for i, ln in enumerate(t.lines):
        pts = ln.points + t.offset
        prims.append(
            (
                "line",
                pts,
                {
                    "color": colors[i % len(colors)],
                    "width": 0.5,
                    "layer": f"LINE_{i + 1}",
                    "id": f"line{i + 1}",
                },
            )
        )
        prims.append(
            (
                "text",
                (pts[-1][0] + 2, pts[-1][1] + 1, ln.label),
                {"size": 3.5, "color": colors[i % len(colors)], "layer": f"LINE_{i + 1}"},
            )
        )
    clamp = t.clamp + t.offset
    prims.append(
        (
            "line",
            np.vstack([clamp, clamp[:1]]),
            {"color": "#000000", "width": 0.5, "layer": "CLAMP", "id": "clamp"},
        )
    )
    o = t.offset
    prims.append(
        (
            "line",
            np.array([o, o + [15.0, 0.0]]),
            {"color": "#000000", "width": 0.8, "layer": "CLAMP", "id": "direction"},
        )
    )
    prims.append(
        (
            "line",
            np.array([o + [11.0, 2.0], o + [15.0, 0.0], o + [11.0, -2.0]]),
            {"color": "#000000", "width": 0.8, "layer": "CLAMP"},
        )
    )
    prims.append(
        (
            "text",
            (clamp[0][0], clamp[2][1] + 2, "clamp (fibre at the cross, +x)"),
            {"size": 3.0, "color": "#000000", "layer": "CLAMP"},
        )
    )
    prims.append(
        (
            "line",
            np.array([o - [3, 0], o + [3, 0]]),
            {"color": "#000000", "width": 0.3, "layer": "CLAMP"},
        )
    )
    prims.append(
        (
            "line",
            np.array([o - [0, 3], o + [0, 3]]),
            {"color": "#000000", "width": 0.3, "layer": "CLAMP"},
        )
    )
    rx, ry = t.ruler_origin
    prims.append(
        (
            "line",
            np.array([[rx, ry], [rx + RULER, ry]]),
            {"color": "#ff0000", "width": 0.4, "layer": "RULER", "id": "ruler"},
        )
    )
    for k in range(11):
        tick = 4.0 if k % 5 == 0 else 2.0
        prims.append(
            (
                "line",
                np.array([[rx + 10 * k, ry], [rx + 10 * k, ry + tick]]),
                {"color": "#ff0000", "width": 0.3, "layer": "RULER"},
            )
        )
    prims.append(
        (
            "text",
            (rx, ry + 6, "100 mm: check the print scale"),
            {"size": 3.0, "color": "#000000", "layer": "RULER"},
        )
    )
    bx, by = t.box_origin
    box = np.array(
        [
            [bx, by],
            [bx + CHECK_BOX, by],
            [bx + CHECK_BOX, by + CHECK_BOX],
            [bx, by + CHECK_BOX],
            [bx, by],
        ]
    )
    prims.append(
        ("line", box, {"color": "#000000", "width": 0.3, "layer": "RULER", "id": "checkbox"})
    )
    prims.append(
        (
            "text",
            (bx + 3, by + CHECK_BOX / 2, "50 mm x 50 mm"),
            {"size": 3.0, "color": "#000000", "layer": "RULER"},
        )
    )
    prims.append(
        ("text", (10.0, 15.0, t.title), {"size": 3.5, "color": "#000000", "layer": "TITLE"})
    )
    prims.append(
        (
            "text",
            (10.0, 9.0, "fluidrod template, true scale 1:1; print at 100 %"),
            {"size": 2.8, "color": "#000000", "layer": "TITLE"},
        )
    )
    return prims


def _alignment_marks(t: Template, tile: tuple[float, float]):
    """Crosses at the corners of the overlap regions, shared by neighbouring pages."""
    if len(t.tiles) == 1:
        return []
    pw, ph = t.page
    marks = []
    xs = sorted({x for x, _ in t.tiles})
    ys = sorted({y for _, y in t.tiles})
    for x in xs[1:]:
        for y in ys + [ys[-1] + ph - 2 * MARGIN]:
            marks.append((x + MARGIN + OVERLAP / 2, y + MARGIN + OVERLAP / 2))
    for y in ys[1:]:
        for x in xs:
            marks.append((x + MARGIN + OVERLAP / 2, y + MARGIN + OVERLAP / 2))
    x0, y0 = tile
    return [(mx, my) for mx, my in marks if x0 <= mx <= x0 + pw and y0 <= my <= y0 + ph]


def _write_svg(t: Template, path: Path) -> list[Path]:
    pw, ph = t.page
    written = []
    for k, (x0, y0) in enumerate(t.tiles):
        out = [
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{pw:.3f}mm" height="{ph:.3f}mm" '
            f'viewBox="0 0 {pw:.3f} {ph:.3f}">',
            f"<title>{_xml(t.title)}</title>",
        ]

        def tr(x: float, y: float, x0: float = x0, y0: float = y0) -> tuple[float, float]:
            return x - x0, ph - (y - y0)

        for kind, data, style in _primitives(t):
            if kind == "line":
                pts = " ".join(f"{a:.4f},{b:.4f}" for a, b in (tr(*p) for p in data))
                ident = f' id="{style["id"]}"' if "id" in style else ""
                out.append(
                    f'<polyline{ident} points="{pts}" fill="none" stroke="{style["color"]}" '
                    f'stroke-width="{style["width"]}"/>'
                )
            else:
                x, y, s = data
                a, b = tr(x, y)
                out.append(
                    f'<text x="{a:.3f}" y="{b:.3f}" font-size="{style["size"]}" '
                    f'font-family="sans-serif" fill="{style["color"]}">{_xml(s)}</text>'
                )
        for mx, my in _alignment_marks(t, (x0, y0)):
            a, b = tr(mx, my)
            out.append(
                f'<path class="align" d="M{a - 5:.3f},{b:.3f}H{a + 5:.3f}M{a:.3f},'
                f'{b - 5:.3f}V{b + 5:.3f}" stroke="#000" stroke-width="0.2"/>'
            )
        if len(t.tiles) > 1:
            out.append(
                f'<text x="{MARGIN}" y="{ph - 3:.3f}" font-size="3">page {k + 1} of '
                f"{len(t.tiles)}</text>"
            )
        out.append("</svg>")
        target = path if len(t.tiles) == 1 else path.with_name(f"{path.stem}-{k + 1}{path.suffix}")
        written.append(atomic_write_text(target, "\n".join(out) + "\n"))
    return written


def _xml(s: str) -> str:
    return s.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _write_pdf(t: Template, path: Path) -> Path:
    from matplotlib.backends.backend_pdf import PdfPages
    from matplotlib.figure import Figure

    pw, ph = t.page

    def write(tmp: Path) -> None:
        with PdfPages(tmp) as pdf:
            for k, (x0, y0) in enumerate(t.tiles):
                fig = Figure(figsize=(pw / 25.4, ph / 25.4))
                ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
                ax.set_xlim(x0, x0 + pw)
                ax.set_ylim(y0, y0 + ph)
                ax.set_axis_off()
                pt = 72.0 / 25.4  # points per mm
                for kind, data, style in _primitives(t):
                    if kind == "line":
                        arr = np.asarray(data)
                        ax.plot(
                            arr[:, 0],
                            arr[:, 1],
                            color=style["color"],
                            lw=style["width"] * pt,
                            solid_capstyle="butt",
                        )
                    else:
                        x, y, s = data
                        ax.text(x, y, s, fontsize=style["size"] * pt, color=style["color"])
                for mx, my in _alignment_marks(t, (x0, y0)):
                    ax.plot([mx - 5, mx + 5], [my, my], "k", lw=0.2 * pt)
                    ax.plot([mx, mx], [my - 5, my + 5], "k", lw=0.2 * pt)
                if len(t.tiles) > 1:
                    ax.text(x0 + MARGIN, y0 + 3, f"page {k + 1} of {len(t.tiles)}", fontsize=3 * pt)
                pdf.savefig(fig)

    return atomic_write(path, write)


def _write_dxf(t: Template, path: Path) -> Path:
    from fluidrod.io.dxf import new_drawing, save_drawing

    doc, msp = new_drawing()
    for kind, data, style in _primitives(t):
        layer = style.get("layer", "0")
        if layer not in doc.layers:
            doc.layers.add(layer)
        if kind == "line":
            pts = [tuple(p - t.offset) for p in np.asarray(data)]
            msp.add_lwpolyline(pts, dxfattribs={"layer": layer})
        else:
            x, y, s = data
            msp.add_text(s, height=style["size"], dxfattribs={"layer": layer}).set_placement(
                (x - t.offset[0], y - t.offset[1])
            )
    return save_drawing(doc, path)


# --------------------------------------------------------------------------- comparison
@dataclass(frozen=True)
class LineStatistics:
    model_pressure: float
    mean: float
    std: float
    count: int
    difference: float
    relative_difference: float | None

    def to_dict(self) -> dict:
        return {
            "model_pressure_bar": self.model_pressure / BAR,
            "mean_measured_bar": self.mean / BAR,
            "std_bar": self.std / BAR,
            "demonstrators": self.count,
            "difference_bar": self.difference / BAR,
            "relative_difference": self.relative_difference,
        }


@dataclass(frozen=True)
class Comparison:
    """Measured against model pressures, per template line (pressures in MPa)."""

    design: str
    lines: tuple[LineStatistics, ...]
    largest_difference: float
    shape_deviations: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "design": self.design,
            "lines": [ln.to_dict() for ln in self.lines],
            "largest_difference_bar": self.largest_difference / BAR,
            "shape_deviation_percent_of_L": self.shape_deviations,
        }

    def csv_rows(self) -> tuple[list[str], list[list[object]]]:
        header = [
            "model_pressure_bar",
            "mean_measured_bar",
            "std_bar",
            "demonstrators",
            "difference_bar",
            "relative_difference",
        ]
        rows = [
            [
                ln.model_pressure / BAR,
                ln.mean / BAR,
                ln.std / BAR,
                ln.count,
                ln.difference / BAR,
                ln.relative_difference,
            ]
            for ln in self.lines
        ]
        return header, rows  # type: ignore[return-value]

    def plot(self, path: str | Path) -> Path:
        """Model against measured pressure per line (the paper's Fig. 16 style)."""
        from fluidrod.apps.plots import figure, save_figure

        fig = figure(6, 4.5)
        ax = fig.add_subplot()
        model = np.array([ln.model_pressure for ln in self.lines]) / BAR
        mean = np.array([ln.mean for ln in self.lines]) / BAR
        std = np.array([ln.std for ln in self.lines]) / BAR
        top = max(model.max(), (mean + std).max()) * 1.05
        ax.plot([0, top], [0, top], color="0.6", ls="--", label="model = measured")
        ax.errorbar(model, mean, yerr=std, fmt="o", capsize=3, label="mean ± SD")
        ax.set_xlabel("model pressure (bar)")
        ax.set_ylabel("measured pressure (bar)")
        ax.set_title(f"{self.design}: measured against model")
        ax.legend()
        return save_figure(fig, path)


def read_measurements(path: str | Path, model_pressures: Sequence[float] | None = None):
    """Read a measurement CSV: ``demonstrator``, ``line`` or ``model_pressure``, ``measured``.

    Pressure columns take their unit from the header (``measured [bar]``, ``measured_kPa``);
    a pressure column without a unit is an error. ``line`` (1-based) refers to
    ``model_pressures`` (MPa). Returns ``(demonstrator ids, model pressures, measured)`` (MPa).
    """
    import csv

    path = Path(path)
    text = read_text(path, "CSV file", "a measurement table")
    rows = [
        r
        for r in csv.reader(ln for ln in text.splitlines() if ln.strip() and not ln.startswith("#"))
    ]
    if len(rows) < 2:
        raise InputError(f"{path}: no measurements")
    header = [h.strip().lower() for h in rows[0]]

    def column(name: str) -> int | None:
        for i, h in enumerate(header):
            if (
                h == name
                or h.startswith(name + " ")
                or h.startswith(name + "[")
                or h.startswith(name + "_")
                or h.startswith(name + "(")
            ):
                return i
        return None

    def unit_of(i: int) -> str:
        h = rows[0][i].strip()
        for opener, closer in (("[", "]"), ("(", ")")):
            if opener in h and closer in h:
                return h[h.index(opener) + 1 : h.index(closer)].strip()
        if "_" in h:
            return h.rsplit("_", 1)[1]
        raise InputError(
            f"{path}: column {rows[0][i]!r} has no pressure unit; e.g. 'measured [bar]'"
        )

    i_demo = column("demonstrator")
    i_meas = column("measured")
    i_line = column("line")
    i_model = column("model_pressure")
    if i_meas is None or i_demo is None or (i_line is None and i_model is None):
        raise InputError(
            f"{path}: expected columns demonstrator, line or model_pressure, "
            f"measured [unit]; found {', '.join(rows[0])}"
        )
    meas_factor = parse_quantity(f"1 {unit_of(i_meas)}", "pressure", "measured")
    model_factor = (
        parse_quantity(f"1 {unit_of(i_model)}", "pressure", "model_pressure")
        if i_model is not None
        else None
    )
    ids, models, measured = [], [], []
    for n, row in enumerate(rows[1:], start=2):
        try:
            ids.append(row[i_demo].strip())
            measured.append(float(row[i_meas]) * meas_factor)
            if i_model is not None:
                models.append(float(row[i_model]) * model_factor)  # type: ignore[operator]
            else:
                k = int(row[i_line]) - 1  # type: ignore[index]
                if model_pressures is None or not (0 <= k < len(model_pressures)):
                    raise InputError(
                        f"{path}: line {n}: template line {k + 1} is not one of "
                        f"the {0 if model_pressures is None else len(model_pressures)}"
                        " model pressures"
                    )
                models.append(float(model_pressures[k]))
        except InputError:
            raise
        except (ValueError, IndexError):
            raise InputError(f"{path}: line {n}: expected numbers in every column") from None
    if any(m < 0 for m in measured) or any(not math.isfinite(m) for m in measured):
        raise InputError(f"{path}: measured pressures must be finite and >= 0")
    if any(m < 0 for m in models) or any(not math.isfinite(m) for m in models):
        raise InputError(f"{path}: model pressures must be finite and >= 0")
    return ids, np.array(models), np.array(measured)


def compare_measurements(
    design: Design, model_pressures: FloatArray, measured: FloatArray
) -> Comparison:
    """Per model pressure: mean, sample SD, count, difference and relative difference (MPa)."""
    model_pressures = np.asarray(model_pressures, dtype=float)
    measured = np.asarray(measured, dtype=float)
    stats = []
    for p in np.unique(model_pressures):
        values = measured[np.isclose(model_pressures, p, rtol=0, atol=1e-9)]
        mean = float(values.mean())
        std = float(values.std(ddof=1)) if len(values) > 1 else 0.0
        diff = mean - float(p)
        stats.append(
            LineStatistics(
                float(p), mean, std, len(values), diff, diff / float(p) if p > 0 else None
            )
        )
    largest = float(np.max(np.abs(measured - model_pressures)))
    return Comparison(design.name, tuple(stats), largest)


def shape_deviation(
    design: Design, pressure: float, points: FloatArray, free_length: float | None = None
) -> float:
    """Largest distance of digitised fibre points (template coordinates, mm) from the
    model's fibre at ``pressure`` (MPa), as % of the (free) length."""
    from fluidrod.numerics.curves import point_to_polyline_distance

    sh = shape(design.geometry, design.material, [pressure], free_length, tolerance=1e-6)
    dist, _, _ = point_to_polyline_distance(points, sh.fibre(0))
    return 100.0 * float(dist.max()) / sh.free_length


def read_points(path: str | Path) -> FloatArray:
    """Digitised points ``x, y`` (mm, unit in the header allowed)."""
    cols = read_columns(path, ["x", "y"], length_columns=["x", "y"])
    return np.column_stack([cols["x"], cols["y"]])
