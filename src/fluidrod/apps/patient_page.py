"""The patient page: one self-contained HTML file for the surgeon and the lab.

It holds the patient (the anatomy and its duct length), the carrier, the verdict and how
likely the plan stays clear under the lab's tolerances, the insertion schedule, the
tolerance advice where it was computed, and an interactive view: a slider over the steps
draws the carrier in the walls at that step (plan view, lengths at 1:1), and where the
anatomy has a 3D lumen, the carrier in the lumen in 3D (drag to turn it), with the step's
pressure, depth and clearance beside it. Everything is inlined (the data as JSON, the
drawing in a few lines of plain JavaScript): the page opens without a network, from a
USB stick, in any current browser.
"""

from __future__ import annotations

import html
import json
import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fluidrod._version import __version__
from fluidrod.io.tables import atomic_write_text, meaningful

if TYPE_CHECKING:
    from fluidrod.anatomy.cochlea import Anatomy
    from fluidrod.design.robust import RobustDesign
    from fluidrod.model.design import Design
    from fluidrod.planning.clearance3d import PlanClearance3D
    from fluidrod.planning.schedule import Schedule
    from fluidrod.planning.sensitivity import ToleranceAdvice

__all__ = ["patient_page", "write_patient_page"]

#: Most points of a wall or an outline on the page (more are thinned evenly).
MAX_POINTS = 400


def _thin(points: np.ndarray, limit: int = MAX_POINTS, digits: int = 4) -> list:
    """Points (N, k) thinned to at most ``limit`` (the ends kept), rounded for the page."""
    p = np.asarray(points, dtype=float)
    p = p[np.all(np.isfinite(p), axis=1)]
    if len(p) > limit:
        p = p[np.unique(np.linspace(0, len(p) - 1, limit).round().astype(int))]
    return np.round(p, digits).tolist()


def _lumen_data(anatomy: Anatomy, three_d: PlanClearance3D | None) -> dict | None:
    """The 3D view's data: the lumen's walls, floor and roof lines and section rings (CCS,
    mm at 1:1), and each step's carrier axis and radius (mm at 1:1)."""
    lumen = anatomy.lumen
    if lumen is None or three_d is None:
        return None
    lines = list(lumen.guide_lines().values())  # modiolar, lateral, floor, roof
    lo, hi = lumen.depth_range
    rings = [
        _thin(lumen.section_ring(float(theta)), 60, 3)
        for theta in np.arange(lo + math.radians(5.0), hi, math.radians(15.0))
    ]
    scale = three_d.scale
    carriers: list[dict | None] = []
    for st in three_d.steps:
        if st is None:
            carriers.append(None)
            continue
        carriers.append(
            {
                "axis": _thin(st.centreline_ccs / scale, 120, 4),
                "radius": float(np.median(st.radius) / scale),
                "clearance_3d_mm": st.clearance / scale,
                "binding": st.binding,
            }
        )
    return {
        "lines": [_thin(line, 300, 3) for line in lines],
        "rings": rings,
        "carriers": carriers,
        "verdict": three_d.verdict(),
    }


def _page_data(
    design: Design,
    anatomy: Anatomy,
    schedule: Schedule,
    advice: ToleranceAdvice | None,
    robust_design: RobustDesign | None,
    three_d: PlanClearance3D | None,
) -> dict:
    plan = schedule.plan
    scale = plan.scale
    anat = anatomy.at_scale(1.0)
    walls = {"inner": _thin(anat.inner.points)}
    if anat.outer is not None:
        walls["outer"] = _thin(anat.outer.points)
    steps = []
    for row, st in zip(schedule.steps, plan.steps, strict=True):
        outline = st.contact.outline if st.contact is not None else st.outline
        steps.append(
            {
                **dict(zip(schedule.header(), row.row(), strict=True)),
                "outline": _thin(np.asarray(outline) / scale, 300),
            }
        )
    summary = schedule.to_dict()
    summary.pop("steps")
    g = design.geometry
    r = g.radius([0.0, g.length])
    data = meaningful(
        {
            "version": __version__,
            "patient": {
                "anatomy": anatomy.name,
                "description": anatomy.description,
                "source": anatomy.source,
                "has_lumen": anatomy.lumen is not None,
            },
            "carrier": {
                "name": design.name,
                "kind": design.kind,
                "model_scale": scale,
                "length_mm_at_1to1": g.length / scale,
                "base_radius_mm_at_1to1": float(r[0]) / scale,
                "tip_radius_mm_at_1to1": float(r[1]) / scale,
                "offset_mm_at_1to1": None
                if design.target_offset is None
                else design.target_offset / scale,
            },
            "schedule": summary,
            "p_contact_free": None
            if schedule.robustness is None or not schedule.robustness.count
            else schedule.robustness.probability_contact_free,
            "robust": None if robust_design is None else robust_design.to_dict(),
            "advice": None if advice is None else advice.to_dict(),
            "walls": walls,
            "steps": steps,
            "lumen": _lumen_data(anatomy, three_d),
        }
    )
    assert isinstance(data, dict)
    return data


_STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:62em;color:#222}
h1{font-size:1.5em;margin-bottom:.2em} h2{font-size:1.15em;margin-top:1.4em}
table{border-collapse:collapse;font-size:.9em} td,th{border:1px solid #bbb;padding:.2em .5em;text-align:right}
th{background:#f0f0f0} tr.current td{background:#ffe9a8}
.verdict{padding:.5em .8em;border-left:4px solid #888;background:#f7f7f7}
.bad{border-left-color:#c33} .good{border-left-color:#3a3}
#views{display:flex;flex-wrap:wrap;gap:1em;align-items:flex-start}
svg,canvas{border:1px solid #ccc;background:#fff}
#readout{font-size:1.05em;margin:.5em 0;min-height:2.6em}
.small{font-size:.85em;color:#555}
"""

_SCRIPT = r"""
(function () {
  const data = JSON.parse(document.getElementById("fluidrod-data").textContent);
  const slider = document.getElementById("step");
  const readout = document.getElementById("readout");
  const svg = document.getElementById("plan-view");
  const NS = "http://www.w3.org/2000/svg";
  const fmt = (v, d) => (v === null || v === undefined) ? "-" : Number(v).toFixed(d);
  // the plan view: fit every wall and outline in the box, y up
  let pts = [];
  Object.values(data.walls).forEach(w => pts = pts.concat(w));
  data.steps.forEach(s => pts = pts.concat(s.outline));
  const xs = pts.map(p => p[0]), ys = pts.map(p => p[1]);
  const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
  const W = 460, H = 460, pad = 20;
  const k = Math.min((W - 2 * pad) / (x1 - x0 || 1), (H - 2 * pad) / (y1 - y0 || 1));
  const sx = x => pad + (x - x0) * k, sy = y => H - pad - (y - y0) * k;
  const path = (p, close) => p.map((q, i) => (i ? "L" : "M") + sx(q[0]).toFixed(1) + " " +
    sy(q[1]).toFixed(1)).join(" ") + (close ? " Z" : "");
  const add = (d, stroke, fill, width, id) => {
    const e = document.createElementNS(NS, "path");
    e.setAttribute("d", d); e.setAttribute("stroke", stroke); e.setAttribute("fill", fill);
    e.setAttribute("stroke-width", width); if (id) e.setAttribute("id", id);
    svg.appendChild(e); return e;
  };
  Object.entries(data.walls).forEach(([name, w]) =>
    add(path(w, false), name === "inner" ? "#222" : "#888", "none", 2));
  data.steps.forEach(s => add(path(s.outline, true), "#d9c9f0", "none", 1));
  const carrier = add("", "#7b2cbf", "rgba(123,44,191,0.35)", 1.5, "carrier");
  // the 3D view: the lumen's lines and rings and the carrier's axis, turned by dragging
  const canvas = document.getElementById("view3d");
  let yaw = -0.6, pitch = 0.9;
  function draw3d(i) {
    if (!canvas || !data.lumen) return;
    const ctx = canvas.getContext("2d");
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    const cy = Math.cos(yaw), syw = Math.sin(yaw), cp = Math.cos(pitch), sp = Math.sin(pitch);
    const proj = p => { const x = cy * p[0] - syw * p[1], y = syw * p[0] + cy * p[1];
      return [x, cp * p[2] - sp * y]; };
    let all = []; data.lumen.lines.forEach(l => all = all.concat(l.map(proj)));
    const u = all.map(p => p[0]), v = all.map(p => p[1]);
    const a0 = Math.min(...u), a1 = Math.max(...u), b0 = Math.min(...v), b1 = Math.max(...v);
    const s = 0.9 * Math.min(canvas.width / (a1 - a0), canvas.height / (b1 - b0));
    const X = p => canvas.width / 2 + (p[0] - (a0 + a1) / 2) * s;
    const Y = p => canvas.height / 2 - (p[1] - (b0 + b1) / 2) * s;
    const line = (l, colour, width) => { ctx.beginPath(); ctx.strokeStyle = colour;
      ctx.lineWidth = width; l.map(proj).forEach((q, j) => j ? ctx.lineTo(X(q), Y(q)) :
      ctx.moveTo(X(q), Y(q))); ctx.stroke(); };
    data.lumen.rings.forEach(r => line(r.concat([r[0]]), "#ccc", 1));
    const colours = ["#555", "#999", "#3a7", "#c55"];  // modiolar, lateral, floor, roof
    data.lumen.lines.forEach((l, j) => line(l, colours[j], 1.5));
    const c = data.lumen.carriers[i];
    if (c) line(c.axis, "rgba(123,44,191,0.8)", Math.max(2, 2 * c.radius * s));
  }
  if (canvas && data.lumen) {
    let drag = null;
    canvas.addEventListener("mousedown", e => drag = [e.clientX, e.clientY, yaw, pitch]);
    window.addEventListener("mouseup", () => drag = null);
    canvas.addEventListener("mousemove", e => { if (!drag) return;
      yaw = drag[2] + (e.clientX - drag[0]) / 150; pitch = drag[3] + (e.clientY - drag[1]) / 150;
      draw3d(Number(slider.value) - 1); });
  }
  function update() {
    const i = Number(slider.value) - 1, s = data.steps[i];
    carrier.setAttribute("d", path(s.outline, true));
    document.querySelectorAll("#schedule tbody tr").forEach((tr, j) =>
      tr.classList.toggle("current", j === i));
    let text = "Step " + s.step + " of " + data.steps.length + ": free length " +
      fmt(s.free_length_mm, 2) + " mm, tip at " + fmt(s.depth_deg, 0) + "\u00b0; set " +
      fmt(s.pressure_bar, 2) + " bar (window " + (s.window_min_bar === null ? "none" :
      fmt(s.window_min_bar, 2) + "-" + fmt(s.window_max_bar, 2) + " bar") + "); ";
    text += s.clearance_mm === null ? "touches: " + fmt(s.contact_force_mN, 2) + " mN" :
      "smallest clearance " + fmt(s.clearance_mm, 3) + " mm (" + s.nearest_wall + " wall)";
    if (s.p_clear !== null) text += "; P(clear) " + fmt(100 * s.p_clear, 1) + " %";
    if (data.lumen && data.lumen.carriers[i])
      text += "; in 3D " + fmt(data.lumen.carriers[i].clearance_3d_mm, 3) + " mm (" +
        data.lumen.carriers[i].binding + ")";
    readout.textContent = text;
    draw3d(i);
  }
  slider.addEventListener("input", update);
  update();
})();
"""


def _rows_html(schedule: Schedule) -> str:
    """The schedule's rows as HTML table rows (the steps' cells, escaped)."""
    return "\n".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in s.cells()) + "</tr>"
        for s in schedule.steps
    )


def patient_page(
    design: Design,
    anatomy: Anatomy,
    schedule: Schedule,
    *,
    advice: ToleranceAdvice | None = None,
    robust_design: RobustDesign | None = None,
    three_d: PlanClearance3D | None = None,
    title: str | None = None,
) -> str:
    """The patient page's HTML (module docstring)."""
    data = _page_data(design, anatomy, schedule, advice, robust_design, three_d)
    sched = data["schedule"]
    e = html.escape
    clear = sched["feasible"] and (sched["p_clear"] is None or sched["p_clear"] >= 0.95)
    verdict = (
        "Every step has an admissible pressure."
        if sched["feasible"]
        else "Not every step has an admissible pressure (window: none)."
    )
    if sched["p_clear"] is not None:
        lo, hi = sched["p_clear_ci"]
        verdict += (
            f" Under the lab's tolerances every step keeps the required clearance in "
            f"{100 * sched['p_clear']:.1f} % of {sched['perturbations']} perturbed insertions "
            f"(95 % interval {100 * lo:.1f}-{100 * hi:.1f} %)"
        )
        if data["p_contact_free"] is not None:
            verdict += f"; no step touches a wall in {100 * data['p_contact_free']:.1f} %"
        verdict += "."
    if data["lumen"] is not None:
        verdict += f" 3D lumen: {data['lumen']['verdict']}."
    robust = ""
    if data["robust"] is not None:
        r = data["robust"]
        robust = (
            f"<p>Robust design: offset {r['offset_mm']:.4g} mm (model scale), P(clear) "
            f"{100 * r['p_clear']:.1f} % against the target {100 * r['target']:.0f} % "
            f"({'reached' if r['feasible_robust'] else 'not reached'}); the nominal design: "
            f"{100 * r['nominal_p_clear']:.1f} %.</p>"
        )
    advice_html = ""
    if data["advice"] is not None:
        items = "".join(f"<li>{e(s)}</li>" for s in data["advice"]["advice"])
        advice_html = (
            f"<h2>Tolerances for {100 * data['advice']['target']:.0f} %</h2>"
            f"<p>Limiting: <b>{e(data['advice']['limiting'])}</b> (leaving it out raises "
            f"P(clear) the most).</p><ul>{items}</ul>"
        )
    c = data["carrier"]
    p = data["patient"]
    n = len(data["steps"])
    canvas = (
        '<canvas id="view3d" width="460" height="460" title="drag to turn"></canvas>'
        if data["lumen"] is not None
        else ""
    )
    duct = (
        ""
        if sched["duct_length_mm"] is None
        else f"; cochlear duct length {sched['duct_length_mm']:.1f} mm "
        f"({e(sched['duct_length_source'])})"
    )
    heading = title or f"{c['name']} for {p['anatomy']}"
    # (every "<" escaped in the inline JSON: text from files cannot close or open a tag)
    payload = json.dumps(data, allow_nan=False).replace("<", "\\u003c")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>{e(heading)}</title><style>{_STYLE}</style></head>
<body>
<h1>{e(heading)}</h1>
<p class="small">fluidrod {e(data["version"])}; lengths at 1:1 (the model is at
{c["model_scale"]:g}:1); pressures by the {e(sched["rule"])} rule ({e(sched["rule_means"])}).</p>
<h2>Patient</h2>
<p>{e(p["anatomy"])}: {e(p["description"])}{duct}.<br>
<span class="small">{e(p["source"])}</span></p>
<h2>Carrier</h2>
<p>{e(c["name"])} ({e(c["kind"])}): length {c["length_mm_at_1to1"]:.2f} mm, outer radius
{c["base_radius_mm_at_1to1"]:.3f} mm (base) to {c["tip_radius_mm_at_1to1"]:.3f} mm (tip);
full insertion reaches {sched["depth_deg"]:.0f}° from the round window.</p>
<div class="verdict {"good" if clear else "bad"}" id="verdict">{e(verdict)}</div>
{robust}
<h2>Insertion, step by step</h2>
<label for="step">Step</label>
<input type="range" id="step" min="1" max="{n}" value="{n}" step="1" style="width:24em">
<div id="readout" aria-live="polite"></div>
<div id="views"><svg id="plan-view" width="460" height="460" viewBox="0 0 460 460"
role="img" aria-label="the carrier in the walls, plan view"></svg>{canvas}</div>
<h2>Schedule</h2>
<table id="schedule"><thead><tr><th>step</th><th>free length (mm)</th><th>depth (°)</th>
<th>set (bar)</th><th>window (bar)</th><th>clearance (mm)</th><th>nearest wall</th>
<th>contact force (mN)</th><th>P(clear)</th></tr></thead>
<tbody>
{_rows_html(schedule)}
</tbody></table>
<p class="small">Required clearance {sched["required_clearance_mm"]:.3g} mm. P(clear): the
fraction of perturbed insertions (the modulus, the pump's pressure, the stylet's stop, the
moulded radius and the walls at random, the plan's pressures kept) in which the step keeps
the required clearance.</p>
{advice_html}
<script type="application/json" id="fluidrod-data">{payload}</script>
<script>{_SCRIPT}</script>
</body></html>
"""


def write_patient_page(path: str | os.PathLike, *args: object, **kwargs: object) -> Path:
    """Write :func:`patient_page` to ``path`` (atomically)."""
    return atomic_write_text(Path(path), patient_page(*args, **kwargs))  # type: ignore[arg-type]
