"""Figures (matplotlib, headless): PNG, SVG or PDF by the file's extension.

Every function takes the result object(s) and a path and returns the path. Lengths are
drawn in mm, pressures in bar.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fluidrod.errors import InputError
from fluidrod.io.outputs import atomic_write

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from fluidrod.anatomy.cochlea import Anatomy
    from fluidrod.anatomy.wallfit import WallFit
    from fluidrod.design.synthesis import SynthesisResult
    from fluidrod.model.rod import Shape
    from fluidrod.planning.clearance3d import PlanClearance3D
    from fluidrod.planning.insertion import InsertionPlan
    from fluidrod.planning.schedule import Schedule
    from fluidrod.planning.sensitivity import ToleranceAdvice

__all__ = [
    "animate_insertion",
    "figure",
    "plot_carrier_in_lumen",
    "plot_clearance_3d",
    "plot_cochlea",
    "plot_fit",
    "plot_insertion",
    "plot_lumen",
    "plot_pressures",
    "plot_schedule",
    "plot_shape",
    "plot_synthesis_profile",
    "plot_synthesis_shapes",
    "plot_tolerances",
    "save_figure",
]

_FORMATS = {".png", ".svg", ".pdf"}


def figure(width: float = 7.0, height: float = 5.0) -> Figure:
    """A new matplotlib figure of ``width`` x ``height`` inches, constrained layout (not
    attached to pyplot: no display, safe in worker processes)."""
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def _axes(ax, width: float = 7.0, height: float = 5.0) -> tuple[Figure, Axes]:
    """The figure and axes to draw on: ``ax``'s, or a new figure of ``width`` x
    ``height`` inches."""
    if ax is not None:
        return ax.figure, ax
    fig = figure(width, height)
    return fig, fig.add_subplot()


def _panels(ax, count: int, width: float, height: float) -> tuple[Figure, Sequence[Axes]]:
    """``count`` axes side by side: the sequence ``ax`` given, or a new figure's."""
    if ax is not None:
        axes = list(ax) if isinstance(ax, (list, tuple)) else [ax]
        if len(axes) != count:
            raise InputError(f"ax: this figure has {count} panels; give {count} axes")
        return axes[0].figure, axes
    fig = figure(width, height)
    return fig, list(np.atleast_1d(fig.subplots(1, count)))


def _finish(fig: Figure, path: str | os.PathLike | None) -> Figure:
    """Save the figure if ``path`` is given (the format by its extension); return it."""
    if path is not None:
        save_figure(fig, path)
    return fig


def save_figure(fig: Figure, path: str | os.PathLike) -> Path:
    """Save ``fig`` atomically; the format follows the extension (.png, .svg, .pdf)."""
    path = Path(path)
    ext = path.suffix.lower()
    if ext not in _FORMATS:
        raise InputError(f"plot: {path.name}: unknown format {ext!r}; use .png, .svg or .pdf")
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=150, format=ext[1:]))


def _walls(ax: Axes, anatomy: Anatomy | None, label: bool = True) -> None:
    if anatomy is None:
        return
    ax.plot(
        anatomy.inner.x, anatomy.inner.y, color="0.2", lw=1.5, label="inner wall" if label else None
    )
    if anatomy.outer is not None:
        ax.plot(
            anatomy.outer.x,
            anatomy.outer.y,
            color="0.5",
            lw=1.5,
            label="outer wall" if label else None,
        )


def _outline(ax: Axes, outline: np.ndarray, color, alpha: float = 1.0, label=None) -> None:
    closed = np.vstack([outline, outline[:1]])
    ax.fill(closed[:, 0], closed[:, 1], color=color, alpha=0.15 * alpha, lw=0)
    ax.plot(closed[:, 0], closed[:, 1], color=color, lw=0.8, alpha=alpha, label=label)


def plot_shape(
    shape: Shape,
    path: str | os.PathLike | None = None,
    *,
    anatomy: Anatomy | None = None,
    title: str = "",
    ax: Axes | None = None,
) -> Figure:
    """Fibre and outline of a carrier at each pressure of ``shape`` (mm)."""
    import matplotlib as mpl

    fig, ax = _axes(ax)
    _walls(ax, anatomy)
    cmap = mpl.colormaps["viridis"]
    outline = shape.outline()
    count = len(shape.pressures)
    for i, p in enumerate(shape.pressures):
        color = cmap(i / max(count - 1, 1))
        _outline(ax, outline[i], color, alpha=0.7)
        ax.plot(shape.x[i], shape.y[i], color=color, lw=1.2, label=f"{p * 10:.3g} bar")
    ax.plot([0], [0], "k+", ms=10)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(title or f"free length {shape.free_length:.4g} mm")
    if count <= 12:
        ax.legend(fontsize=7, loc="best")
    return _finish(fig, path)


def plot_cochlea(
    anatomy: Anatomy,
    path: str | os.PathLike | None = None,
    *,
    offset: float | None = None,
    ax: Sequence[Axes] | None = None,
) -> Figure:
    """The walls (and the fibre target at ``offset``, mm) and the inner wall's curvature
    (two panels; ``ax``: two axes)."""
    fig, (px, bx) = _panels(ax, 2, 10, 4.5)
    _walls(px, anatomy)
    if offset is not None:
        t = anatomy.fibre_target(offset)
        px.plot(t.x, t.y, "C1--", lw=1, label=f"fibre target (a = {offset:g} mm)")
    px.plot([0], [0], "k+", ms=10)
    px.set_aspect("equal")
    px.set_xlabel("x (mm)")
    px.set_ylabel("y (mm)")
    px.legend(fontsize=8)
    px.set_title(f"{anatomy.name} (scale {anatomy.scale:g}:1)")
    bx.plot(anatomy.inner.s, anatomy.inner.curvature, label="inner wall")
    if anatomy.outer is not None:
        bx.plot(anatomy.outer.s, anatomy.outer.curvature, label="outer wall")
    if np.isfinite(anatomy.valid_length):
        bx.axvline(anatomy.valid_length, color="0.6", ls=":", label="valid length")
    bx.set_xlabel("arc length s (mm)")
    bx.set_ylabel("curvature (1/mm)")
    bx.legend(fontsize=8)
    return _finish(fig, path)


def plot_fit(
    fit: WallFit, path: str | os.PathLike | None = None, *, ax: Sequence[Axes] | None = None
) -> Figure:
    """Fitted wall over the points, with the deviation and the curvature (three panels;
    ``ax``: three axes)."""
    from fluidrod.numerics.curves import WallDistance

    fig, (px, bx, cx) = _panels(ax, 3, 11, 4.2)
    wall = fit.curve.extended(fit.entry_length)
    px.plot(fit.points[:, 0], fit.points[:, 1], ".", ms=2, color="0.5", label="points")
    entry = f" after a {fit.entry_length:.3g} mm entry" if fit.entry_length else ""
    px.plot(wall.x, wall.y, "C0", lw=1.2, label=f"degree {fit.degree} fit{entry}")
    px.plot([0.0], [0.0], "k+", ms=8, label="origin (stylet tip)")
    px.set_aspect("equal")
    px.set_xlabel("x (mm)")
    px.set_ylabel("y (mm)")
    px.legend(fontsize=8)
    signed, s = WallDistance(wall, free_side=1.0)(fit.points)
    bx.plot(s, abs(signed), ".", ms=2)
    bx.axhline(fit.tolerance, color="C3", ls="--", label="tolerance")
    bx.set_xlabel("arc length (mm)")
    bx.set_ylabel("distance to fit (mm)")
    bx.legend(fontsize=8)
    # the points' curvature as the turn of the smoothed points over 30 stretches (the
    # pointwise curvature of noisy points is mostly noise)
    edges = np.linspace(fit.smoothed.s[0], fit.smoothed.s[-1], 31)
    turn = np.interp(edges, fit.smoothed.s, fit.smoothed.theta)
    mean = np.diff(turn) / np.diff(edges)
    if fit.mirrored:
        mean = -mean
    cx.step(edges[:-1] - fit.entry_length, mean, where="post", color="0.5", label="points (mean)")
    bx.set_title("deviation", fontsize=9)
    cx.plot(wall.s, wall.curvature, "C0", label="fitted wall model")
    cx.set_xlabel("arc length (mm)")
    cx.set_ylabel("curvature (1/mm)")
    cx.legend(fontsize=8)
    return _finish(fig, path)


def plot_synthesis_profile(
    result: SynthesisResult,
    path: str | os.PathLike | None = None,
    extra: Sequence[tuple[str, object]] = (),
    *,
    ax: Axes | None = None,
) -> Figure:
    """Outer radius along the carrier: exact and approximations (like the paper's Fig. 7).

    ``extra`` adds ``(label, design)`` pairs, e.g. the paper's stated cone.
    """
    fig, ax = _axes(ax)
    s = result.arc_length
    ax.plot(s, result.exact_radius, "k", lw=2, label="exact r(s) (Eq. 6)")
    for a in result.approximations[1:]:
        ax.plot(s, a.design.geometry.radius(s), lw=1.2, label=a.label)
    for label, design in extra:
        ax.plot(s, design.geometry.radius(s), "--", lw=1.2, label=label)  # type: ignore[attr-defined]
    ax.axhline(result.fibre_offset, color="0.6", ls=":", label="fibre offset h")
    ax.axhline(result.cavity_radius, color="0.8", ls=":", label="cavity radius ri")
    ax.set_xlabel("s from the base (mm)")
    ax.set_ylabel("outer radius (mm)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.set_title(
        f"{result.kind} carrier, design pressure {result.pressure * 10:g} bar "
        f"(model at {_synthesis_scale(result):g}:1)"
    )
    return _finish(fig, path)


def _synthesis_scale(result: SynthesisResult) -> float:
    """The model scale of a synthesis (that of its carriers)."""
    return float(result.approximations[0].design.scale) if result.approximations else 1.0


def plot_synthesis_shapes(
    result: SynthesisResult,
    path: str | os.PathLike | None = None,
    extra: Sequence[tuple[str, object]] = (),
    *,
    ax: Axes | None = None,
) -> Figure:
    """Fibre shapes over the target (like the paper's Fig. 8): the first carrier at 0, a
    third, two thirds of and the design pressure, the others at 0 and the design pressure;
    the 0 bar lines drawn over the target they start on (a curved carrier is moulded to
    it)."""
    import matplotlib as mpl

    from fluidrod.model.rod import shape

    fig, ax = _axes(ax)
    length = result.arc_length[-1]
    keep = result.target.s <= length
    ax.plot(
        result.target.x[keep],
        result.target.y[keep],
        "k",
        lw=4,
        alpha=0.25,
        label="target (over the carrier's length)",
        zorder=1,
    )
    designs = [(a.label, a.design) for a in result.approximations] + list(extra)
    p = result.pressure
    cmap = mpl.colormaps["viridis"]
    for i, (label, design) in enumerate(designs):
        pressures = [0.0, p / 3, 2 * p / 3, p] if i == 0 else [0.0, p]
        sh = shape(design.geometry, design.material, pressures)  # type: ignore[attr-defined]
        for k, q in enumerate(pressures):
            colour = cmap(k / (len(pressures) - 1)) if i == 0 else f"C{i}"
            ax.plot(
                sh.x[k],
                sh.y[k],
                color=colour,
                lw=1.4 if i == 0 else 1.0,
                ls="--" if q == 0.0 else "-",
                label=f"{label}: {q * 10:.3g} bar" if i == 0 or q else f"{label}: 0 bar (dashed)",
                zorder=3,
            )
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title(
        f"{result.kind} carrier: fibre shapes over the target (model at "
        f"{_synthesis_scale(result):g}:1)"
    )
    ax.legend(fontsize=6, loc="best")
    return _finish(fig, path)


def plot_insertion(
    plan: InsertionPlan,
    anatomy: Anatomy,
    path: str | os.PathLike | None = None,
    *,
    ax: Axes | None = None,
) -> Figure:
    """The carrier at every step inside the walls (like the paper's Figs. 10-11)."""
    import matplotlib as mpl

    fig, ax = _axes(ax, 7, 6)
    anat = anatomy.at_scale(plan.scale)
    _walls(ax, anat)
    cmap = mpl.colormaps["plasma"]
    n = len(plan.steps)
    largest = max((s.max_contact_force for s in plan.steps), default=0.0)
    arrow = 0.08 * plan.length
    for i, step in enumerate(plan.steps):
        color = cmap(i / max(n - 1, 1))
        p = step.pressure_exact
        label = f"{step.free_length_fraction:.0%}: " + ("—" if p is None else f"{p * 10:.2f} bar")
        if step.contact_checked and step.window is None and step.contact_pressure is not None:
            cp = step.contact_pressure
            label = (
                f"{step.free_length_fraction:.0%}: {cp * 10:.2f} bar, "
                f"{step.max_contact_force:.3g} N"
            )
        if step.contact is not None:
            _outline(ax, step.contact.outline, color, label=label)
            _contact_arrows(ax, step.contact, arrow / max(largest, 1e-300))
        else:
            _outline(ax, step.outline, color, label=label)
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    title = f"{plan.design}: insertion in {plan.anatomy} (model at {plan.scale:g}:1)"
    if largest > 0:
        title += f"\ncontact forces (arrows; largest {largest:.3g} N)"
    ax.set_title(title)
    ax.legend(fontsize=7, loc="best")
    return _finish(fig, path)


def _contact_arrows(ax: Axes, eq, per_newton: float) -> None:
    """The contact forces as arrows onto the carrier, length ``per_newton`` mm per N."""
    for c in eq.contacts:
        dx, dy = c.direction
        length = c.force * per_newton
        ax.annotate(
            "",
            xy=c.point,
            xytext=(c.point[0] - dx * length, c.point[1] - dy * length),
            arrowprops={"arrowstyle": "->", "color": "C3", "lw": 1.2},
        )
        ax.plot(*c.point, "o", color="C3", ms=3)


def plot_contact(
    eq,
    anatomy: Anatomy,
    path: str | os.PathLike | None = None,
    *,
    title: str = "",
    ax: Axes | None = None,
) -> Figure:
    """The free part in equilibrium against the walls, its contact forces as arrows."""
    fig, ax = _axes(ax, 7, 6)
    _walls(ax, anatomy)
    _outline(
        ax, eq.outline, "C0", label=f"{eq.pressure * 10:.3g} bar, Lf = {eq.free_length:.4g} mm"
    )
    ax.plot(eq.x, eq.y, color="C0", lw=0.6, ls="--", label="fibre")
    if eq.contacts:
        _contact_arrows(ax, eq, 0.15 * eq.free_length / max(eq.max_force, 1e-300))
        for c in eq.contacts:
            ax.annotate(
                f"{c.force:.3g} N",
                c.point,
                fontsize=7,
                xytext=(4, 4),
                textcoords="offset points",
                color="C3",
            )
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    d = eq.to_dict()
    ax.set_title(
        (f"{title}: " if title else "")
        + f"{len(eq.contacts)} contact(s), total {eq.normal_force:.3g} N "
        f"({d['normal_force_at_1to1_mN']:.3g} mN at 1:1)",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="best")
    return _finish(fig, path)


def plot_contact_forces(
    plans: Sequence[tuple[str, InsertionPlan]],
    path: str | os.PathLike | None = None,
    *,
    ax: Axes | None = None,
) -> Figure:
    """The largest contact force per step of least-force plans (N at the model's scale,
    mN at 1:1 on the right)."""
    fig, ax = _axes(ax, 7, 4.5)
    scale = plans[0][1].scale if plans else 1.0
    for label, plan in plans:
        lf = [s.free_length_fraction for s in plan.steps]
        ax.plot(lf, [s.max_contact_force for s in plan.steps], "o-", label=label)
    ax.set_xlabel("free length / L")
    ax.set_ylabel(f"largest contact force (N, {scale:g}:1)")
    factor = 1e3 / scale**2

    def to_mn(force):
        return np.asarray(force, dtype=float) * factor

    def to_n(millinewton):
        return np.asarray(millinewton, dtype=float) / factor

    right = ax.secondary_yaxis("right", functions=(to_mn, to_n))
    right.set_ylabel("at 1:1 (mN)")
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=8)
    ax.set_title(
        f"least-force insertion: the largest contact force per step (model at {scale:g}:1)",
        fontsize=9,
    )
    return _finish(fig, path)


def plot_pressures(
    plans: InsertionPlan | Sequence[InsertionPlan],
    path: str | os.PathLike | None = None,
    *,
    ax: Axes | None = None,
) -> Figure:
    """Pressure against free length for one plan or several, windows shaded (Figs. 12-13
    style)."""
    from fluidrod.planning.insertion import InsertionPlan as _Plan

    if isinstance(plans, _Plan):
        plans = [plans]
    plans = list(plans)
    if not plans or not all(isinstance(p, _Plan) for p in plans):
        raise InputError("plot_pressures: give an InsertionPlan or a list of them")
    fig, ax = _axes(ax)
    scales = sorted({p.scale for p in plans})
    for i, plan in enumerate(plans):
        color = f"C{i}"
        frac = np.array([s.free_length_fraction for s in plan.steps])
        lo = np.array([np.nan if s.window is None else s.window[0] * 10 for s in plan.steps])
        hi = np.array([np.nan if s.window is None else s.window[1] * 10 for s in plan.steps])
        ax.fill_between(
            frac,
            lo,
            hi,
            color=color,
            alpha=0.15,
            step=None,
            label=f"{plan.design}: admissible window",
        )
        ax.plot(frac, plan.pressures_exact * 10, "-", color=color, label=f"{plan.design}: exact")
        ax.plot(
            frac,
            plan.pressures_grid * 10,
            "o",
            color=color,
            ms=4,
            label=f"{plan.design}: paper procedure",
        )
        empty = [s.free_length_fraction for s in plan.steps if s.window is None]
        if empty:
            ax.plot(
                empty,
                [0] * len(empty),
                "x",
                color=color,
                ms=8,
                label=f"{plan.design}: no admissible pressure",
            )
    ax.set_xlabel("free length Lf / L")
    ax.set_ylabel("pressure (bar)")
    ax.set_title(
        "pressure against free length (model at " + ", ".join(f"{s:g}:1" for s in scales) + ")"
    )
    ax.set_xlim(0, 1.02)
    ax.set_ylim(bottom=0)
    ax.legend(fontsize=7)
    return _finish(fig, path)


def animate_insertion(
    plan: InsertionPlan, anatomy: Anatomy, path: str | os.PathLike, fps: int = 3
) -> Path:
    """A GIF of the insertion, one frame per step."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise InputError(f"animate: {path.name}: expected a .gif file")
    fig = figure(6, 5)
    ax = fig.add_subplot()
    anatomy = anatomy.at_scale(plan.scale)

    def draw(k: int) -> None:
        ax.clear()
        _walls(ax, anatomy, label=False)
        step = plan.steps[k]
        _outline(ax, step.outline, "C3")
        p = step.pressure_exact
        ax.set_title(
            f"{plan.design}: Lf = {step.free_length:.3g} mm, "
            + ("no admissible pressure" if p is None else f"p = {p * 10:.2f} bar")
        )
        ax.set_aspect("equal")

    anim = FuncAnimation(fig, draw, frames=len(plan.steps))
    return atomic_write(path, lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps)))


def plot_lumen(
    anatomy: Anatomy, path: str | os.PathLike | None = None, *, ax: Sequence[Axes] | None = None
) -> Figure:
    """A 3D lumen (three panels; ``ax``: three axes): the plan view of its modiolar and
    lateral walls and centre line in the CCS (mm, 1:1); the centre line's rise z and the
    section's floor and roof against the angular depth; its height and width."""
    import math

    lumen = anatomy.lumen
    if lumen is None:
        raise InputError(f"anatomy {anatomy.name!r} has no 3D lumen")
    fig, (px, zx, hx) = _panels(ax, 3, 13, 4.2)
    for which, style in (("modiolar", "C0-"), ("lateral", "C3-"), ("centre", "k:")):
        p = lumen.wall_points(which)
        px.plot(
            p[:, 0],
            p[:, 1],
            style,
            lw=1,
            label=f"{which} wall" if which != "centre" else "centre line",
        )
    px.plot([0], [0], "k+", ms=10, label="modiolar axis")
    px.set_aspect("equal")
    px.set_xlabel("x (mm, CCS)")
    px.set_ylabel("y (mm, CCS)")
    px.legend(fontsize=7)
    px.set_title(f"{anatomy.name}: plan view (1:1)")
    prof = lumen.profile
    deg = np.degrees(prof["theta_rad"])
    z = prof["z_mm"]
    zx.fill_between(
        deg, prof["floor_z_mm"], prof["roof_z_mm"], color="C0", alpha=0.2, label="floor to roof"
    )
    zx.plot(deg, z, "k-", lw=1, label="centre line z(θ)")
    zx.set_xlabel("angular depth θ from the round window (°)")
    zx.set_ylabel("z along the modiolar axis (mm)")
    zx.legend(fontsize=7)
    zx.set_title("rise (1:1)")
    hx.plot(deg, prof["height_mm"], label="height")
    hx.plot(deg, prof["width_mm"], label="width")
    hx.set_xlabel("angular depth θ (°)")
    hx.set_ylabel("mm (1:1)")
    hx.legend(fontsize=7)
    hx.set_title(
        f"section; duct {lumen.duct_length('lateral'):.1f} mm lateral, {math.degrees(lumen.depth_range[1]):.0f}°"
    )
    return _finish(fig, path)


def plot_clearance_3d(
    clearance: PlanClearance3D, path: str | os.PathLike | None = None, *, ax: Axes | None = None
) -> Figure:
    """Each step's 3D clearance d - r along its free part (mm, at the plan's scale) with
    the required clearance; the smallest of each step marked with its binding part."""
    fig, (cx,) = _panels(ax, 1, 8, 4.5)
    for st in clearance.steps:
        if st is None:
            continue
        (line,) = cx.plot(st.s, st.clearance_along, lw=1, label=f"step {st.step}")
        k = int(np.argmin(st.clearance_along))
        cx.plot(st.s[k], st.clearance_along[k], "o", ms=4, color=line.get_color())
        cx.annotate(
            st.binding,
            (st.s[k], st.clearance_along[k]),
            fontsize=6,
            xytext=(2, -8),
            textcoords="offset points",
        )
    cx.axhline(clearance.required_clearance, color="C3", ls="--", lw=1, label="required")
    cx.axhline(0.0, color="k", lw=0.8)
    cx.set_xlabel("s from the stylet tip (mm)")
    cx.set_ylabel("3D clearance d - r (mm)")
    p = clearance.plane
    cx.set_title(
        f"3D clearance at {clearance.scale:g}:1 (plane z = {p.height:.3g} mm, roll "
        f"{np.degrees(p.roll):.1f}°)"
    )
    cx.legend(fontsize=6, ncol=2)
    return _finish(fig, path)


def plot_schedule(
    schedule: Schedule, anatomy: Anatomy, path: str | os.PathLike | None = None
) -> Figure:
    """The insertion schedule on one A4 page: what is inserted where, the table of steps
    (free length and angular depth, the pressure to set and its window, the clearance to
    expect or the contact force, P(clear)) and the carrier at every step in the walls."""
    from matplotlib.figure import Figure as _Figure

    d = schedule.to_dict()
    fig = _Figure(figsize=(8.27, 11.69))  # A4 portrait, inches
    fig.text(
        0.06,
        0.965,
        f"Insertion schedule: {d['design']} in {d['anatomy']}",
        fontsize=14,
        weight="bold",
        va="top",
    )
    notes = [
        f"Lengths, clearances and forces at 1:1 (the model is at {d['model_scale']:g}:1). "
        f"Pressures: the {d['rule']} rule ({d['rule_means']}).",
        f"Required clearance {d['required_clearance_mm']:.3g} mm; full insertion reaches "
        f"{d['depth_deg']:.0f}° from the round window"
        + (
            ""
            if d["duct_length_mm"] is None
            else f"; cochlear duct length {d['duct_length_mm']:.1f} mm ({d['duct_length_source']})."
        ),
    ]
    if d["p_clear"] is not None:
        lo, hi = d["p_clear_ci"]
        notes.append(
            f"Every step keeps the required clearance in {100 * d['p_clear']:.1f} % of "
            f"{d['perturbations']} perturbed insertions (95 % interval {100 * lo:.1f}-"
            f"{100 * hi:.1f} %) under the lab's tolerances."
        )
    if not d["feasible"]:
        notes.append("Not every step has an admissible pressure (window: none).")
    fig.text(0.06, 0.935, "\n".join(notes), fontsize=8, va="top", wrap=True)
    columns = [
        "step",
        "free length\n(mm)",
        "depth\n(°)",
        "set\n(bar)",
        "window\n(bar)",
        "clearance\n(mm)",
        "nearest\nwall",
        "contact\nforce (mN)",
        "P(clear)",
    ]
    cells = [s.cells() for s in schedule.steps]
    rows = len(cells)
    height = min(0.45, 0.022 * (rows + 1.5))
    table_ax = fig.add_axes((0.06, 0.86 - height, 0.88, height))
    table_ax.axis("off")
    table = table_ax.table(cellText=cells, colLabels=columns, loc="upper center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8 if rows <= 20 else 6)
    table.scale(1.0, 1.5 if rows <= 20 else 1.0)
    plot_ax = fig.add_axes((0.1, 0.05, 0.8, 0.8 - height - 0.04))
    plot_insertion(schedule.plan, anatomy, ax=plot_ax)
    plot_ax.set_title(f"the carrier at every step (model at {d['model_scale']:g}:1, mm)")
    return _finish(fig, path)


def plot_tolerances(
    advice: ToleranceAdvice, path: str | os.PathLike | None = None, *, ax: Axes | None = None
) -> Figure:
    """P(clear) with each tolerance alone and with it left out (one at a time, the same
    perturbations), against P(clear) with all and the target."""
    from fluidrod.planning.sensitivity import PERTURBATIONS

    fig, ax = _axes(ax, 8.5, 3.8)
    names = [PERTURBATIONS[i.name][0] for i in advice.inputs]
    y = np.arange(len(names))
    ax.barh(y + 0.2, [100 * i.p_alone for i in advice.inputs], 0.4, label="alone", color="C0")
    ax.barh(y - 0.2, [100 * i.p_without for i in advice.inputs], 0.4, label="left out", color="C1")
    ax.axvline(100 * advice.p_clear, color="k", lw=1, label=f"all: {100 * advice.p_clear:.1f} %")
    ax.axvline(
        100 * advice.target, color="C3", ls="--", lw=1, label=f"target {100 * advice.target:.0f} %"
    )
    labels = []
    for name, i in zip(names, advice.inputs, strict=True):
        labels.append(f"{name}\n(SD {i.sd:.3g} {i.unit})")
    ax.set_yticks(y, labels, fontsize=8)
    ax.set_xlim(0, 100)
    ax.set_xlabel("P(every step keeps the required clearance) (%)")
    limiting = PERTURBATIONS[advice.limiting][0]
    ax.set_title(
        f"Which tolerance limits it ({advice.count} perturbed insertions): {limiting}",
        fontsize=10,
    )
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    return _finish(fig, path)


def plot_carrier_in_lumen(
    check: PlanClearance3D, anatomy: Anatomy, path: str | os.PathLike | None = None
) -> Figure:
    """The carrier in the 3D lumen (two panels, 1:1): the lumen's walls, floor, roof and
    sections with every step's carrier axis in 3D; and, unrolled along the carrier of the
    step where the 3D clearance is smallest, the carrier's height with its radius against
    the floor and the roof (the basilar membrane's side) in the section at each point."""
    import matplotlib as mpl

    lumen = anatomy.lumen
    if lumen is None:
        raise InputError(f"anatomy {anatomy.name!r} has no 3D lumen")
    fig = figure(11, 5)
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    lines = lumen.guide_lines()
    for (name, pts), colour in zip(lines.items(), ("0.35", "0.6", "C2", "C3"), strict=True):
        ax3.plot(*pts.T, color=colour, lw=1, label=name)
    lo, hi = lumen.depth_range
    for theta in np.arange(lo + np.radians(5), hi, np.radians(30)):
        ax3.plot(*lumen.section_ring(float(theta)).T, ".", ms=0.5, color="0.8")
    cmap = mpl.colormaps["plasma"]
    steps = [s for s in check.steps if s is not None]
    for k, st in enumerate(steps):
        axis = st.centreline_ccs / check.scale
        ax3.plot(*axis.T, color=cmap(k / max(len(steps) - 1, 1)), lw=2)
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.set_title(f"{anatomy.name}: the carrier at every step (1:1)", fontsize=9)
    ax3.legend(fontsize=6, loc="upper left")
    ux = fig.add_subplot(1, 2, 2)
    worst = check.binding
    if worst is not None:
        axis = worst.centreline_ccs / check.scale
        radius = worst.radius / check.scale
        s = worst.s / check.scale
        _, floor, roof = lumen.floor_roof_along(axis)
        ux.fill_between(
            s,
            axis[:, 2] - radius,
            axis[:, 2] + radius,
            color="C4",
            alpha=0.4,
            label="carrier (height ± radius)",
        )
        ux.plot(s, floor, "C2", label="floor")
        ux.plot(s, roof, "C3", label="roof (basilar membrane's side)")
        ux.set_xlabel("s from the stylet tip (mm, 1:1)")
        ux.set_ylabel("z along the modiolar axis (mm)")
        ux.set_title(
            f"step {worst.step}, unrolled: smallest 3D clearance {worst.clearance / check.scale:.3f} mm "
            f"({worst.binding})",
            fontsize=9,
        )
        ux.legend(fontsize=7)
    return _finish(fig, path)
