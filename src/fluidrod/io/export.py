"""Manufacturing geometry (docs/patient.md): carrier solid, two-part mould, core form, slot film.

The demonstrators of the paper were injection-moulded in 3D-printed mould halves around
a shape-memory-alloy wire core (annealed in a milled form to the cavity's curve), with a
polyimide film placing the slot for the fibre bundle at ``h`` from the axis. From a
design, fluidrod writes

* the carrier as a watertight triangle mesh (STL, PLY or OBJ by extension): the outer
  surface swept along the unpressurised axis with ``r(s)``, the cavity (open at the base,
  closed ``tip_wall`` before the tip) and the fibre slot, a thin channel in the plane of
  the curve from the fibre out to the surface, as wide as the film is thick;
* two mould halves split on the plane of the curve, with the carrier's outer shape (grown
  by a shrinkage allowance), core prints for the wire core at both ends, a sprue at the
  base, vents at the tip and dowel-pin holes (with a fit clearance);
* the core form: the cavity axis as a 1:1 drawing with the wire diameter as groove
  width (DXF, SVG), and the core's length;
* the slot film: its outline in the plane of the curve (DXF, SVG), thickness noted.

The plane of the curve is z = 0. Meshes use trimesh (booleans by manifold3d), drawings
ezdxf; both are the ``cad`` extra. Lengths in mm.

Everything that has a size is sized by the carrier unless it is given, so that a design
exports alike at every scale (a 1:1 carrier is not an octagon and is not fed through a
sprue four times its diameter):

* the chordal tolerance of the meshes is :data:`CHORDAL_FRACTION` (1 %) of the carrier's
  smallest radius (the cavity's or the outer tip's): every circle gets the same number of
  sides at every scale, and the carrier's volume is within 0.3 % of Pappus's integral;
* the slot film is :data:`FILM_FRACTION` of the fibre offset h thick (the paper's
  0.125 mm film at h = 1.65 mm);
* the sprue's radius is :data:`SPRUE_FRACTION` of the carrier's base radius, the vent's
  :data:`VENT_FRACTION` of its tip radius (1.5 mm and 0.4 mm for a 9.5:1 carrier with
  r = 2.7 mm and 2.0 mm), the dowels' a quarter of the mould wall.

A size that is given and cannot fit (a sprue wider than the carrier's base, a vent wider
than its tip, a film as thick as h, a dowel hole that breaks through the mould wall) is
refused with the limit.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from fluidrod.errors import InputError
from fluidrod.io.outputs import atomic_write, ensure_folder, write_manifest
from fluidrod.io.tables import atomic_write_text
from fluidrod.model.design import Design
from fluidrod.model.rod import shape

if TYPE_CHECKING:
    from fluidrod.anatomy.cochlea import Anatomy
    from fluidrod.planning.clearance3d import PlanClearance3D

__all__ = [
    "CHORDAL_FRACTION",
    "FILM_FRACTION",
    "SPRUE_FRACTION",
    "VENT_FRACTION",
    "MouldOptions",
    "carrier_mesh",
    "chordal_tolerance",
    "core_form",
    "expected_volume",
    "export",
    "film_outline",
    "film_thickness",
    "mould_halves",
    "smallest_radius",
]

FloatArray = NDArray[np.float64]

#: default chordal tolerance of the meshes, as a fraction of the carrier's smallest radius
CHORDAL_FRACTION = 0.01
#: default slot film thickness as a fraction of the fibre offset h (0.125 mm at 1.65 mm)
FILM_FRACTION = 0.125 / 1.65
#: default sprue radius as a fraction of the carrier's base radius (1.5 mm at 2.7 mm)
SPRUE_FRACTION = 1.5 / 2.7
#: default vent radius as a fraction of the carrier's tip radius (0.4 mm at 2.0 mm)
VENT_FRACTION = 0.4 / 2.0


def smallest_radius(design: Design) -> float:
    """The carrier's smallest radius (mm): the cavity's or the outer surface's least."""
    g = design.geometry
    s = np.linspace(0.0, g.length, 401)
    return float(min(g.cavity_radius, float(np.min(g.radius(s)))))


def chordal_tolerance(design: Design, tolerance: float | None = None) -> float:
    """The meshes' chordal tolerance (mm): ``tolerance`` checked, or by default
    :data:`CHORDAL_FRACTION` of the carrier's smallest radius."""
    if tolerance is None:
        return CHORDAL_FRACTION * smallest_radius(design)
    if not (math.isfinite(tolerance) and tolerance > 0):
        raise InputError(f"tolerance: {tolerance!r} mm; expected a positive chordal tolerance")
    limit = smallest_radius(design)
    if tolerance >= limit:
        raise InputError(
            f"tolerance: {tolerance:g} mm; expected less than the carrier's smallest radius "
            f"({limit:.4g} mm; the default is {100 * CHORDAL_FRACTION:g} % of it, "
            f"{CHORDAL_FRACTION * limit:.3g} mm)"
        )
    return float(tolerance)


def film_thickness(design: Design, thickness: float | None = None) -> float:
    """The slot film's thickness (mm): ``thickness`` checked (0 < t < h), or by default
    :data:`FILM_FRACTION` of the fibre offset h."""
    h = design.geometry.fibre_offset
    if thickness is None:
        return FILM_FRACTION * h
    if not (math.isfinite(thickness) and 0 < thickness < h):
        raise InputError(
            f"film thickness: {thickness!r} mm; expected more than 0 and less than the fibre "
            f"offset ({h:g} mm; the default is {FILM_FRACTION * h:.3g} mm)"
        )
    return float(thickness)


def _trimesh():
    try:
        import trimesh
    except ImportError:
        raise InputError(
            "mesh export needs trimesh and manifold3d: pip install 'fluidrod[cad]'"
        ) from None
    return trimesh


@dataclass(frozen=True)
class Axis:
    """The unpressurised rod axis sampled for sweeping (mm)."""

    s: FloatArray  # fibre arc length from the base
    centre: FloatArray  # (N, 2) axis points
    normal: FloatArray  # (N, 2) in-plane left normal
    radius: FloatArray  # (N,) outer radius
    fibre: FloatArray  # (N, 2) fibre points


def _axis(design: Design, tolerance: float) -> Axis:
    g = design.geometry
    probe = shape(g, design.material, [0.0], tolerance=1e-6)
    kappa = np.max(np.abs(probe.curvature[0])) + 1e-12
    r_max = float(np.max(probe.radius))
    step = min(
        math.sqrt(8 * tolerance / kappa) if kappa > 1e-9 else g.length,
        max(g.length / 2000, 4 * math.sqrt(tolerance * r_max)),
    )
    n = max(math.ceil(g.length / step), 8)
    sh = shape(g, design.material, [0.0], intervals=n)
    theta = sh.theta[0]
    normal = np.column_stack([-np.sin(theta), np.cos(theta)])
    return Axis(sh.s, sh.axis(0), normal, sh.radius, sh.fibre(0))


def _around(radius: float, tolerance: float) -> int:
    """Segments around a circle for a chordal error below ``tolerance`` (mm)."""
    if tolerance >= radius:
        return 8
    return max(8, math.ceil(math.pi / math.acos(1 - tolerance / radius)))


def _loft(rings: FloatArray):
    """A closed mesh through rings of points ``(M, K, 3)`` with fan caps at both ends."""
    trimesh = _trimesh()
    m, k, _ = rings.shape
    pts = rings.reshape(-1, 3)
    i = np.arange(m - 1)[:, None]
    j = np.arange(k)[None, :]
    a = i * k + j
    b = i * k + (j + 1) % k
    faces = [
        np.stack([a, b, b + k], -1).reshape(-1, 3),
        np.stack([a, b + k, a + k], -1).reshape(-1, 3),
    ]
    centres = np.stack([rings[0].mean(axis=0), rings[-1].mean(axis=0)])
    n0, n1 = len(pts), len(pts) + 1
    ring0 = np.arange(k)
    ring1 = (m - 1) * k + np.arange(k)
    faces.append(np.column_stack([np.full(k, n0), np.roll(ring0, -1), ring0]))
    faces.append(np.column_stack([np.full(k, n1), ring1, np.roll(ring1, -1)]))
    mesh = trimesh.Trimesh(np.vstack([pts, centres]), np.vstack(faces), process=True)
    if mesh.volume < 0:  # outward normals
        mesh.invert()
    return mesh


def _tube(centre: FloatArray, normal: FloatArray, radius: FloatArray, segments: int):
    """A closed swept tube: circles of ``radius`` in the (normal, z) planes at ``centre``."""
    phi = 2 * np.pi * np.arange(segments) / segments
    c, s = np.cos(phi), np.sin(phi)
    xy = centre[:, None, :] + radius[:, None, None] * c[None, :, None] * normal[:, None, :]
    z = radius[:, None] * s[None, :]
    return _loft(np.concatenate([xy, z[..., None]], axis=-1))


def _extend(axis: Axis, before: float, after: float) -> tuple[FloatArray, FloatArray]:
    """Axis points and normals with straight extensions before the base / after the tip."""
    c, n = axis.centre, axis.normal
    t0 = np.array([n[0, 1], -n[0, 0]])
    t1 = np.array([n[-1, 1], -n[-1, 0]])
    pts, nor = [c], [n]
    if before > 0:
        pts.insert(0, (c[0] - before * t0)[None])
        nor.insert(0, n[:1])
    if after > 0:
        pts.append((c[-1] + after * t1)[None])
        nor.append(n[-1:])
    return np.vstack(pts), np.vstack(nor)


def _slot(axis: Axis, design: Design, width: float, stop: float):
    """A thin channel in the plane z = 0 from the fibre out through the outer surface."""
    g = design.geometry
    keep = axis.s <= stop
    inner = axis.fibre[keep]
    reach = (axis.radius[keep] * 1.5)[:, None] * axis.normal[keep]
    outer = axis.centre[keep] + g.fibre_side * reach
    hw = width / 2
    corners = [(inner, -hw), (outer, -hw), (outer, hw), (inner, hw)]
    rings = np.stack([np.column_stack([xy, np.full(len(xy), z)]) for xy, z in corners], axis=1)
    return _loft(rings)


def carrier_mesh(
    design: Design,
    *,
    tolerance: float | None = None,
    slot_width: float | None = None,
    tip_wall: float | None = None,
):
    """The carrier as a watertight mesh (trimesh), unpressurised, in mm.

    ``tolerance``: chordal tolerance (mm; default :func:`chordal_tolerance`).
    ``tip_wall``: thickness of the closed tip (default the cavity radius).
    ``slot_width``: the film's thickness (mm; 0 for no slot; default
    :func:`film_thickness`).
    """
    trimesh = _trimesh()
    g = design.geometry
    tolerance = chordal_tolerance(design, tolerance)
    if slot_width is None:
        slot_width = film_thickness(design)
    elif slot_width != 0:
        slot_width = film_thickness(design, slot_width)
    axis = _axis(design, tolerance)
    ri = g.cavity_radius
    wall = ri if tip_wall is None else tip_wall
    if not 0 < wall < g.length / 2:
        raise InputError(f"tip_wall: {wall!r} mm; expected between 0 and L/2")
    seg = _around(float(axis.radius.max()), tolerance)
    outer = _tube(axis.centre, axis.normal, axis.radius, seg)
    stop = g.length - wall
    keep = axis.s <= stop
    centre, normal = _extend(
        Axis(
            axis.s[keep], axis.centre[keep], axis.normal[keep], axis.radius[keep], axis.fibre[keep]
        ),
        before=ri,
        after=0.0,
    )
    cavity = _tube(centre, normal, np.full(len(centre), ri), _around(ri, tolerance))
    solid = trimesh.boolean.difference([outer, cavity], engine="manifold")
    if slot_width > 0:
        solid = trimesh.boolean.difference(
            [solid, _slot(axis, design, slot_width, g.length)], engine="manifold"
        )
    return solid


def expected_volume(design: Design, tip_wall: float | None = None) -> float:
    """Volume (mm³) of the carrier without slot by Pappus: ∫π r² ds − ∫π ri² ds along the axis."""
    g = design.geometry
    sh = shape(g, design.material, [0.0], tolerance=1e-8)
    # the axis is the fibre's parallel curve at h: ds_axis = (1 + sigma h kappa) ds
    stretch = 1 + g.fibre_side * g.fibre_offset * sh.curvature[0]
    stop = g.length - (g.cavity_radius if tip_wall is None else tip_wall)
    outer = np.trapezoid(np.pi * sh.radius**2 * stretch, sh.s)
    mask = sh.s <= stop
    inner = np.trapezoid(np.pi * g.cavity_radius**2 * stretch[mask], sh.s[mask])
    return float(outer - inner)


@dataclass(frozen=True)
class MouldOptions:
    """Mould parameters (mm; shrinkage as a fraction).

    ``sprue_radius``, ``vent_radius`` and ``dowel_radius`` of None are sized by the
    carrier and the wall (:meth:`for_design`: :data:`SPRUE_FRACTION` of the base radius,
    :data:`VENT_FRACTION` of the tip radius, a quarter of the wall).
    """

    wall: float = 8.0
    shrinkage: float = 0.0
    sprue_radius: float | None = None
    vent_radius: float | None = None
    dowel_radius: float | None = None
    dowel_clearance: float = 0.1
    core_print: float = 10.0
    features: bool = True

    def __post_init__(self) -> None:
        for name in ("wall", "sprue_radius", "vent_radius", "dowel_radius", "core_print"):
            value = getattr(self, name)
            if value is None and name in ("sprue_radius", "vent_radius", "dowel_radius"):
                continue
            if not (math.isfinite(value) and value > 0):
                raise InputError(f"mould {name}: {value!r} mm; expected a positive length")
        if not (math.isfinite(self.dowel_clearance) and self.dowel_clearance >= 0):
            raise InputError(f"mould dowel_clearance: {self.dowel_clearance!r} mm; expected >= 0")
        if not (math.isfinite(self.shrinkage) and 0 <= self.shrinkage < 0.2):
            raise InputError(
                f"shrinkage: {self.shrinkage!r}; expected a fraction 0 <= shrinkage < 0.2 "
                "(e.g. 0.01 for 1 %)"
            )

    def for_design(self, design: Design) -> MouldOptions:
        """These options with every size filled in for ``design`` and checked: a sprue no
        wider than the carrier's base, a vent no wider than its tip, dowel holes (with
        their clearance) inside half the wall. Refused with the limit otherwise."""
        g = design.geometry
        base, tip = float(g.radius(0.0)), float(g.radius(g.length))
        sprue = SPRUE_FRACTION * base if self.sprue_radius is None else self.sprue_radius
        vent = VENT_FRACTION * tip if self.vent_radius is None else self.vent_radius
        dowel = self.wall / 4 if self.dowel_radius is None else self.dowel_radius
        if sprue > base:
            raise InputError(
                f"sprue diameter {2 * sprue:g} mm: wider than the carrier's base "
                f"({2 * base:.4g} mm); the default is {2 * SPRUE_FRACTION * base:.3g} mm"
            )
        if vent > tip:
            raise InputError(
                f"vent diameter {2 * vent:g} mm: wider than the carrier's tip "
                f"({2 * tip:.4g} mm); the default is {2 * VENT_FRACTION * tip:.3g} mm"
            )
        if dowel + self.dowel_clearance >= self.wall / 2:
            raise InputError(
                f"dowel hole diameter {2 * (dowel + self.dowel_clearance):g} mm (with the "
                f"clearance): does not fit in the {self.wall:g} mm mould wall; expected a "
                f"hole radius below half the wall ({self.wall / 2:g} mm)"
            )
        return replace(self, sprue_radius=sprue, vent_radius=vent, dowel_radius=dowel)


def mould_halves(
    design: Design, options: MouldOptions | None = None, *, tolerance: float | None = None
):
    """Two mould halves (z >= 0 and z <= 0) as watertight meshes, and the moulded shape.

    ``tolerance``: chordal tolerance (mm; default :func:`chordal_tolerance`); the sizes
    the options leave open are the carrier's (:meth:`MouldOptions.for_design`).
    """
    trimesh = _trimesh()
    o = (options or MouldOptions()).for_design(design)
    assert o.sprue_radius is not None and o.vent_radius is not None
    assert o.dowel_radius is not None
    g = design.geometry
    tolerance = chordal_tolerance(design, tolerance)
    axis = _axis(design, tolerance)
    grow = 1.0 + o.shrinkage
    seg = _around(float(axis.radius.max()), tolerance)
    shape_outer = _tube(axis.centre * grow, axis.normal, axis.radius * grow, seg)
    parts = [shape_outer]
    lo = shape_outer.bounds[0][:2] - o.wall
    hi = shape_outer.bounds[1][:2] + o.wall
    if o.features:
        ri = g.cavity_radius * grow
        ext = o.core_print + o.wall
        c_base, n_base = _extend(axis, before=ext, after=0.0)
        parts.append(_tube(c_base[:2] * grow, n_base[:2], np.full(2, ri), _around(ri, tolerance)))
        c_tip, n_tip = _extend(axis, before=0.0, after=ext)
        parts.append(
            _tube(c_tip[-2:] * grow, n_tip[-2:], np.full(2, ri / 2), _around(ri, tolerance))
        )
        lo = np.minimum(lo, np.min(c_base[:1] * grow, axis=0) + o.wall * 0.5)
        hi = np.maximum(hi, np.max(c_tip[-1:] * grow, axis=0) - o.wall * 0.5)
    size = hi - lo
    height = float(axis.radius.max() * grow + o.wall)
    box = trimesh.creation.box(
        extents=[size[0], size[1], 2 * height],
        transform=trimesh.transformations.translation_matrix([*(lo + hi) / 2, 0.0]),
    )
    cutters = list(parts)
    if o.features:
        base = axis.centre[0] * grow
        sprue = trimesh.creation.cylinder(
            radius=o.sprue_radius,
            height=2 * height + 2,
            sections=_around(o.sprue_radius, tolerance),
        )
        sprue.apply_translation([*base, 0.0])
        vent = trimesh.creation.cylinder(
            radius=o.vent_radius, height=2 * height + 2, sections=_around(o.vent_radius, tolerance)
        )
        vent.apply_translation([*(axis.centre[-1] * grow), 0.0])
        cutters += [sprue, vent]
        hole = o.dowel_radius + o.dowel_clearance
        for cx in (lo[0] + o.wall / 2, hi[0] - o.wall / 2):
            for cy in (lo[1] + o.wall / 2, hi[1] - o.wall / 2):
                pin = trimesh.creation.cylinder(
                    radius=hole, height=2 * height - 2, sections=_around(hole, tolerance)
                )
                pin.apply_translation([cx, cy, 0.0])
                cutters.append(pin)
    block = trimesh.boolean.difference([box, *cutters], engine="manifold")
    upper_box = trimesh.creation.box(
        extents=[size[0] + 2, size[1] + 2, height + 1],
        transform=trimesh.transformations.translation_matrix([*(lo + hi) / 2, (height + 1) / 2]),
    )
    upper = trimesh.boolean.intersection([block, upper_box], engine="manifold")
    lower = trimesh.boolean.difference([block, upper_box], engine="manifold")
    return upper, lower, shape_outer, box


def core_form(design: Design) -> tuple[FloatArray, float, float]:
    """The cavity axis (N, 2) mm in the plane of the curve, its length and the groove width."""
    axis = _axis(design, 1e-4 * design.length)
    g = design.geometry
    keep = axis.s <= g.length - g.cavity_radius
    pts = axis.centre[keep]
    length = float(np.sum(np.hypot(*np.diff(pts, axis=0).T)))
    return pts, length, 2 * g.cavity_radius


def film_outline(design: Design, margin: float | None = None) -> FloatArray:
    """Closed outline (M, 2) mm of the slot film: from the fibre line out to ``margin``
    (default the base radius) beyond the outer surface, in the plane of the curve; the
    margin is clamped between the mould halves."""
    axis = _axis(design, 1e-4 * design.length)
    g = design.geometry
    margin = float(g.radius(0.0)) if margin is None else margin
    outer = axis.centre + g.fibre_side * (axis.radius + margin)[:, None] * axis.normal
    return np.vstack([axis.fibre, outer[::-1], axis.fibre[:1]])


def _drawing(path: Path, polylines: dict[str, list[FloatArray]], note: str) -> Path:
    ext = path.suffix.lower()
    if ext == ".dxf":
        from fluidrod.io.dxf import new_drawing, save_drawing

        doc, msp = new_drawing()
        for layer, lines in polylines.items():
            doc.layers.add(layer)
            for pts in lines:
                msp.add_lwpolyline([tuple(p) for p in pts], dxfattribs={"layer": layer})
        doc.layers.add("NOTE")
        allpts = np.vstack([p for lines in polylines.values() for p in lines])
        msp.add_text(note, height=3.0, dxfattribs={"layer": "NOTE"}).set_placement(
            (float(allpts[:, 0].min()), float(allpts[:, 1].min()) - 8)
        )
        return save_drawing(doc, path)
    if ext == ".svg":
        allpts = np.vstack([p for lines in polylines.values() for p in lines])
        lo = allpts.min(axis=0) - 10
        hi = allpts.max(axis=0) + 10
        w, h = hi - lo
        out = [
            f'<svg xmlns="http://www.w3.org/2000/svg" width="{w:.3f}mm" height="{h + 10:.3f}mm" '
            f'viewBox="0 0 {w:.3f} {h + 10:.3f}">'
        ]
        for layer, lines in polylines.items():
            for pts in lines:
                s = " ".join(f"{x - lo[0]:.4f},{hi[1] - y:.4f}" for x, y in pts)
                out.append(
                    f'<polyline class="{layer}" points="{s}" fill="none" stroke="black" '
                    'stroke-width="0.1"/>'
                )
        out.append(f'<text x="2" y="{h + 7:.3f}" font-size="3">{note}</text></svg>')
        return atomic_write_text(path, "\n".join(out) + "\n")
    raise InputError(f"{path.name}: expected .dxf or .svg")


def _export_mesh(mesh, file_type: str, path: Path) -> None:
    mesh.export(path, file_type=file_type)


@dataclass(frozen=True)
class MouldingProcess:
    """What a moulding process can make: its smallest feature (mm) and what it is."""

    name: str
    smallest_feature: float
    description: str

    def to_dict(self) -> dict:
        return {
            "process": self.name,
            "smallest_feature_mm": self.smallest_feature,
            "description": self.description,
        }


#: The processes ``export`` knows, with typical smallest features (assumed, not a vendor's
#: specification: give ``smallest_feature`` for the shop's own).
PROCESSES = {
    "printed": MouldingProcess(
        "printed", 0.1, "3D-printed in resin (SLA/DLP), for the 9.5:1 and 3:1 demonstrators"
    ),
    "milled": MouldingProcess("milled", 0.2, "milled in metal (end mills from 0.2 mm)"),
    "micro": MouldingProcess(
        "micro", 0.01, "micro-moulded (micro-milled or lithographic moulds), for 1:1 carriers"
    ),
}


def default_process(design: Design) -> str:
    """``printed`` for a demonstrator (scale 2 or more), ``micro`` for an implant."""
    return "printed" if design.scale >= 2.0 else "micro"


def process_warnings(
    design: Design,
    process: MouldingProcess,
    slot_width: float,
    options: MouldOptions,
) -> list[str]:
    """The features of a carrier's moulding smaller than ``process`` can make (each a
    sentence with its size and the limit): the slot film, the vent, the sprue, the
    thinnest silicone wall between the cavity and the surface, the tip."""
    g = design.geometry
    s = g.sample_points(257)
    r = g.radius(s)
    features = [
        ("the slot film (= the slot's width)", slot_width),
        (
            "the thinnest silicone wall between the cavity and the surface",
            float(np.min(r)) - g.cavity_radius,
        ),
        ("the cavity (the core wire's) diameter", 2 * g.cavity_radius),
    ]
    if options.vent_radius is not None:
        features.append(("the vent's diameter", 2 * options.vent_radius))
    if options.sprue_radius is not None:
        features.append(("the sprue's diameter", 2 * options.sprue_radius))
    limit = process.smallest_feature
    return [
        f"{what} is {size * 1e3:.0f} um, below what {process.name} moulds can make "
        f"({limit * 1e3:.0f} um): give a larger one or another process"
        for what, size in features
        if size < limit
    ]


def export(
    design: Design,
    what: str,
    out: str | Path,
    *,
    tolerance: float | None = None,
    slot_width: float | None = None,
    options: MouldOptions | None = None,
    process: str | MouldingProcess | None = None,
) -> dict:
    """Write the manufacturing files (``what``: carrier, mould, core, film or all) and a
    ``manifest.json``; returns the manifest.

    ``tolerance`` (chordal, mm), ``slot_width`` (the film's thickness, mm) and the mould's
    sizes default to the carrier's (:func:`chordal_tolerance`, :func:`film_thickness`,
    :meth:`MouldOptions.for_design`); given ones that cannot fit are refused. All are
    checked before any file is written. ``process`` (a key of :data:`PROCESSES` or a
    :class:`MouldingProcess`; default :func:`default_process`) names what the moulds are
    made by: the features smaller than it can make are listed in the manifest's
    ``process.warnings`` (each with its size and the limit).
    """
    if what not in ("carrier", "mould", "core", "film", "all"):
        raise InputError(f"what: {what!r}; expected carrier, mould, core, film or all")
    tolerance = chordal_tolerance(design, tolerance)
    slot_width = film_thickness(design, slot_width)
    o = (options or MouldOptions()).for_design(design)
    if process is None:
        process = default_process(design)
    if isinstance(process, str):
        if process not in PROCESSES:
            raise InputError(f"process: {process!r}; expected one of {', '.join(PROCESSES)}")
        process = PROCESSES[process]
    warnings = process_warnings(design, process, slot_width, o)
    out = ensure_folder(out)
    g = design.geometry
    manifest: dict = {
        "design": design.name,
        "scale": design.scale,
        "units": "mm",
        "tolerance_mm": tolerance,
        "tolerance_of_smallest_radius": tolerance / smallest_radius(design),
        "process": {**process.to_dict(), "shrinkage": o.shrinkage, "warnings": warnings},
        "files": {},
    }
    if what in ("carrier", "all"):
        mesh = carrier_mesh(design, tolerance=tolerance, slot_width=slot_width)
        for ext in ("stl", "ply", "obj"):
            atomic_write(out / f"carrier.{ext}", partial(_export_mesh, mesh, ext))
            manifest["files"][f"carrier.{ext}"] = "carrier solid (unpressurised)"
        manifest["carrier"] = {
            "volume_mm3": float(mesh.volume),
            "watertight": bool(mesh.is_watertight),
            "triangles": len(mesh.faces),
            "slot_width_mm": slot_width,
            "length_mm": g.length,
            "base_radius_mm": float(g.radius(0.0)),
            "tip_radius_mm": float(g.radius(g.length)),
        }
    if what in ("mould", "all"):
        upper, lower, _, _ = mould_halves(design, o, tolerance=tolerance)
        atomic_write(out / "mould-upper.stl", partial(_export_mesh, upper, "stl"))
        atomic_write(out / "mould-lower.stl", partial(_export_mesh, lower, "stl"))
        assert o.sprue_radius is not None and o.vent_radius is not None
        assert o.dowel_radius is not None
        manifest["files"]["mould-upper.stl"] = "mould half z >= 0"
        manifest["files"]["mould-lower.stl"] = "mould half z <= 0"
        manifest["mould"] = {
            "extents_mm": upper.extents.tolist(),
            "shrinkage": o.shrinkage,
            "wall_mm": o.wall,
            "dowel_hole_diameter_mm": 2 * (o.dowel_radius + o.dowel_clearance),
            "sprue_diameter_mm": 2 * o.sprue_radius,
            "vent_diameter_mm": 2 * o.vent_radius,
        }
    if what in ("core", "all"):
        pts, length, width = core_form(design)
        note = (
            f"core form: groove width {width:.3f} mm (wire diameter), core length {length:.2f} mm"
        )
        n = np.column_stack([-np.gradient(pts[:, 1]), np.gradient(pts[:, 0])])
        n /= np.hypot(n[:, 0], n[:, 1])[:, None]
        lines = {"AXIS": [pts], "GROOVE": [pts + width / 2 * n, pts - width / 2 * n]}
        for ext in ("dxf", "svg"):
            _drawing(out / f"core-form.{ext}", lines, note)
            manifest["files"][f"core-form.{ext}"] = "cavity axis and groove, 1:1"
        manifest["core"] = {"length_mm": length, "wire_diameter_mm": width}
    if what in ("film", "all"):
        outline = film_outline(design)
        note = f"slot film: thickness {slot_width:.3f} mm; inner edge = fibre line (h = {g.fibre_offset:g} mm)"
        for ext in ("dxf", "svg"):
            _drawing(out / f"slot-film.{ext}", {"FILM": [outline]}, note)
            manifest["files"][f"slot-film.{ext}"] = "slot film outline, 1:1"
        manifest["film"] = {"thickness_mm": slot_width}
    files = manifest.pop("files")
    written = json.loads(write_manifest(out, files, extra=manifest).read_text(encoding="utf-8"))
    return {**written, "files": files}


#: The schema 3D Slicer's markups files name.
_MARKUPS_SCHEMA = (
    "https://raw.githubusercontent.com/slicer/slicer/master/Modules/Loadable/Markups/"
    "Resources/Schema/markups-schema-v1.0.3.json#"
)


def export_plan_3d(check: PlanClearance3D, anatomy: Anatomy, out: str | Path) -> dict:
    """Each step's free part as a closed STL tube (``step-NN.stl``) and its centre line as
    a 3D Slicer markups curve (``step-NN.mrk.json``), at 1:1 in the frame and unit of the
    lumen's source file, so that they overlay the segmentation (e.g. in 3D Slicer), with
    a ``manifest.json``; returns the manifest. Both name the source's coordinate system
    (3D Slicer's ``SPACE=`` tag in the STL's header; the curve's ``coordinateSystem``)
    where it named one, else the STL names none and the curve says LPS, as Slicer then
    takes both."""
    lumen = anatomy.lumen
    if lumen is None:
        raise InputError(f"anatomy {anatomy.name!r} has no 3D lumen")
    folder = ensure_folder(out)
    normal = check.plane_normal
    source = anatomy.extra.get("lumen_source", {}).get("source") or {}
    space = source.get("coordinate_space")
    units = str(source.get("units", "mm"))
    files = {}
    for st in check.steps:
        if st is None:
            continue
        centre = st.centreline_ccs / check.scale
        radius = st.radius / check.scale
        tangent = np.gradient(centre, axis=0)
        tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
        lift = normal - (tangent @ normal)[:, None] * tangent
        lift /= np.linalg.norm(lift, axis=1, keepdims=True)
        side = np.cross(tangent, lift)
        k = _around(float(radius.min()), 0.005)
        phi = 2 * np.pi * np.arange(k) / k
        rings = centre[:, None, :] + radius[:, None, None] * (
            np.cos(phi)[None, :, None] * side[:, None, :]
            + np.sin(phi)[None, :, None] * lift[:, None, :]
        )
        mesh = _loft(rings)
        mesh.vertices = lumen.frame.from_ccs(np.asarray(mesh.vertices))
        what = f"step {st.step}: the free part at {10 * st.pressure:.3f} bar, 1:1"
        name = f"step-{st.step:02d}.stl"
        header = f"fluidrod {what}" + ("" if space is None else f" SPACE={space}")
        stl = bytes(mesh.export(file_type="stl"))
        atomic_write(folder / name, header.encode("ascii")[:80].ljust(80, b" ") + stl[80:])
        files[name] = f"{what}, in the source file's frame and unit"
        name = f"step-{st.step:02d}.mrk.json"
        points = lumen.frame.from_ccs(centre)
        s_mm = st.s / check.scale
        curve = {
            "@schema": _MARKUPS_SCHEMA,
            "markups": [
                {
                    "type": "Curve",
                    "name": f"fluidrod step {st.step}",
                    "coordinateSystem": space or "LPS",
                    "coordinateUnits": units,
                    "controlPoints": [
                        {
                            "id": str(i + 1),
                            "label": f"s = {s_mm[i]:.2f} mm",
                            "position": [float(v) for v in points[i]],
                        }
                        for i in range(len(points))
                    ],
                }
            ],
        }
        atomic_write_text(folder / name, json.dumps(curve, indent=1) + "\n")
        files[name] = f"{what}: its centre line (s from the stylet tip), a 3D Slicer curve"
    extra = {
        "plane": check.plane.to_dict(),
        "frame": lumen.frame.to_dict(),
        "source": source or None,
    }
    write_manifest(folder, files, extra=extra)
    return {"files": files, **extra}
