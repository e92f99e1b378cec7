"""Inner loops of the rod's quadrature and the wall distance, compiled by numba when it
is installed.

Six kernels, each in a NumPy version and, with the optional ``fast`` extra
(``pip install 'fluidrod[fast]'``), a numba version compiled on first use (and cached on
disk; numba is imported only then, not with fluidrod). Both give the same values (tested to round-off); the numba ones avoid NumPy's
per-call overhead, which dominates for the few points of one carrier outline
(benchmarks/results.md). ``FLUIDROD_NUMBA=0`` in the environment, or :func:`use_numba`,
selects the NumPy versions.

- :func:`project_on_segments`: signed distance (mm) from points to the two polyline
  segments at each point's nearest vertex, and the arc length (mm) of the foot point;
- :func:`bilinear`: bilinear interpolation (mm) on a regular grid, and whether each point
  lies inside it;
- :func:`nearest_vertex_on_grid`: the nearest polyline vertex to each node of a regular
  grid within a reach (a k-d tree query in NumPy; in numba each vertex marks the nodes
  near it);
- :func:`nearest_vertex`: the nearest polyline vertex to each of some points (a k-d tree
  query in NumPy; in numba a branch-and-bound search of a tree of bounding boxes over
  runs of consecutive vertices, :func:`vertex_boxes`, without the k-d tree's per-call
  overhead, which dominates for the few points of one outline);
- :func:`integrate_tangent_arcs`: a planar curve's coordinates (mm) from its tangent angle
  (rad), each interval integrated as a circular arc (paper Eqs. 9-10);
- :func:`rod_outline`: the closed outline (mm) of a rod from its fibre and radius.

and, in numba only (each returns ``None`` without it, and its caller takes the same
steps with the kernels above): :func:`fine_table`, the values of a wall distance's fine
table and their measured error; and for the insertion planner: :func:`outline_clearances`
(a rod's shape and outline at many loads and their clearances to one or two walls in one
pass, inferring the rows it need not compute), :func:`peak_clearances` (such a scan
computing only the rows where the smaller clearance can be near its largest, for the
centred rule and the design search) and :func:`outline_distances` (a step's exact
clearances from every outline point). The numba loops are in
:mod:`fluidrod.numerics._numba_loops`. The window edges are found by
:func:`scipy.optimize.brentq` on the exact clearance. Fused kernels that saved under 5 %
were retired (``smallest_clearance``; ``polyline_distance``, ``clearance_roots`` with its
compiled clone of Brent's method, and ``step_scan``: docs/kernels.md).
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
from collections.abc import Callable, Iterator, Sequence
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

FloatArray = NDArray[np.float64]


def project_on_segments_numpy(
    points: FloatArray,
    nearest_vertex: NDArray[np.intp],
    vertices: FloatArray,
    segments: FloatArray,
    segment_length2: FloatArray,
    vertex_s: FloatArray,
    free_side: float,
) -> tuple[FloatArray, FloatArray]:
    """Signed distance (mm) and foot arc length (mm) on the segments at each nearest vertex.

    ``points`` (N, 2) mm; ``nearest_vertex`` (N,) indices into ``vertices`` (M, 2) mm;
    ``segments`` (M − 1, 2) the segment vectors (mm), ``segment_length2`` their squared
    lengths (mm²), ``vertex_s`` the vertices' arc lengths (mm); ``free_side`` ±1 the side
    of positive distance (+1: left of the polyline's direction).
    """
    nseg = len(segments)
    best = np.full(len(points), np.inf)
    best_signed = np.zeros(len(points))
    best_s = np.zeros(len(points))
    for j in (nearest_vertex - 1, nearest_vertex):
        j = np.clip(j, 0, nseg - 1)
        d = segments[j]
        rel = points - vertices[j]
        t = np.clip(np.einsum("ij,ij->i", rel, d) / segment_length2[j], 0.0, 1.0)
        diff = rel - t[:, None] * d
        dist = np.hypot(diff[:, 0], diff[:, 1])
        cross = d[:, 0] * rel[:, 1] - d[:, 1] * rel[:, 0]
        side = np.where(cross >= 0.0, 1.0, -1.0)
        better = dist < best
        best = np.where(better, dist, best)
        best_signed = np.where(better, side * dist * free_side, best_signed)
        best_s = np.where(better, vertex_s[j] + t * np.sqrt(segment_length2[j]), best_s)
    return best_signed, best_s


def bilinear_numpy(
    values: FloatArray, origin: FloatArray, spacing: float, points: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Bilinear interpolation of grid ``values`` (nx, ny) at ``points`` (N, 2) mm.

    The grid's node (i, j) lies at ``origin + spacing · (i, j)`` (mm). Returns the values
    and whether each point lies inside the grid; points outside take the values of the
    nearest border cell's bilinear form (extrapolated).
    """
    fx = (points[:, 0] - origin[0]) / spacing
    fy = (points[:, 1] - origin[1]) / spacing
    i = fx.astype(np.intp)
    j = fy.astype(np.intp)
    nx, ny = values.shape[0] - 2, values.shape[1] - 2
    inside = (fx >= 0) & (fy >= 0) & (i <= nx) & (j <= ny)
    if not inside.all():
        np.clip(i, 0, nx, out=i)
        np.clip(j, 0, ny, out=j)
    ux = fx - i
    uy = fy - j
    f = values.ravel()  # C order: node (i, j) at i * stride + j
    stride = values.shape[1]
    k = i * stride + j
    f00, f01 = np.take(f, k), np.take(f, k + 1)
    f10, f11 = np.take(f, k + stride), np.take(f, k + stride + 1)
    bottom = f00 + (f10 - f00) * ux
    top = f01 + (f11 - f01) * ux
    return bottom + (top - bottom) * uy, inside


def nearest_vertex_on_grid_numpy(
    vertices: FloatArray,
    origin: FloatArray,
    spacing: float,
    shape: tuple[int, int],
    reach: float,
    wanted: NDArray[np.bool_] | None = None,
    tree: Callable[[], cKDTree] | None = None,
) -> NDArray[np.intp]:
    """Index of the nearest of ``vertices`` (M, 2) mm to each node of a regular grid.

    The grid has ``shape`` nodes, node (i, j) at ``origin + spacing · (i, j)`` (mm).
    Nodes with no vertex within ``reach`` (mm) get −1, and so do the nodes where
    ``wanted`` (a boolean grid of ``shape``, default all) is false. (A query of the
    wanted nodes in the k-d tree of the vertices that ``tree()`` returns, built here if
    not given.)
    """
    gx = origin[0] + spacing * np.arange(shape[0])
    gy = origin[1] + spacing * np.arange(shape[1])
    nodes = np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)
    mask = np.ones(shape, dtype=bool) if wanted is None else np.asarray(wanted, dtype=bool)
    index = np.full(shape, -1, dtype=np.intp)
    if tree is None:
        from scipy.spatial import cKDTree

        kd = cKDTree(vertices)
    else:
        kd = tree()
    distance, found = kd.query(nodes[mask], distance_upper_bound=reach)
    index[mask] = np.where(np.isfinite(distance), found, -1)
    return index


#: consecutive vertices per leaf of :func:`vertex_boxes`
LEAF_SIZE = 8


class VertexBoxes(NamedTuple):
    """A complete binary tree of axis-aligned boxes (mm) over runs of a polyline's vertices.

    Node ``k`` has children ``2k + 1`` and ``2k + 2``; the ``2**depth`` leaves, from node
    ``2**depth - 1`` on, hold ``LEAF_SIZE`` consecutive vertices each (the last ones
    none: their boxes are empty, lower corner +inf).
    """

    lower: FloatArray
    upper: FloatArray
    depth: int


def vertex_boxes(vertices: FloatArray) -> VertexBoxes:
    """The box tree of :class:`VertexBoxes` over ``vertices`` (M, 2) mm, compiled when
    numba is installed."""
    v = np.ascontiguousarray(vertices, dtype=np.float64)
    leaves = max(math.ceil(len(v) / LEAF_SIZE), 1)
    depth = max(math.ceil(math.log2(leaves)), 0)
    compiled = _kernels()
    if compiled is not None:
        lower, upper = compiled.vertex_boxes(v, depth, LEAF_SIZE)
        return VertexBoxes(lower, upper, depth)
    return vertex_boxes_numpy(v, depth)


def vertex_boxes_numpy(v: FloatArray, depth: int) -> VertexBoxes:
    """The box tree of :class:`VertexBoxes` over ``v`` (M, 2) mm with ``2**depth`` leaves."""
    first = 2**depth - 1
    lower = np.full((2 * first + 1, 2), np.inf)
    upper = np.full((2 * first + 1, 2), -np.inf)
    starts = np.arange(0, len(v), LEAF_SIZE)
    lower[first : first + len(starts)] = np.minimum.reduceat(v, starts, axis=0)
    upper[first : first + len(starts)] = np.maximum.reduceat(v, starts, axis=0)
    for level in range(depth - 1, -1, -1):
        k = np.arange(2**level - 1, 2 ** (level + 1) - 1)
        lower[k] = np.minimum(lower[2 * k + 1], lower[2 * k + 2])
        upper[k] = np.maximum(upper[2 * k + 1], upper[2 * k + 2])
    return VertexBoxes(lower, upper, depth)


def nearest_vertex_numpy(points: FloatArray, tree: cKDTree) -> NDArray[np.intp]:
    """Index of the nearest vertex of ``tree`` (a k-d tree of the vertices, mm) to each of
    ``points`` (N, 2) mm."""
    _, index = tree.query(points)
    return np.asarray(index, dtype=np.intp)


def integrate_tangent_arcs_numpy(
    s: FloatArray, theta: FloatArray, x0: float, y0: float
) -> tuple[FloatArray, FloatArray]:
    """Coordinates (mm), each ``(P, N)``, of curves with tangent angles ``theta`` (P, N)
    (rad) at arc lengths ``s`` (N,) (mm) from ``(x0, y0)`` (mm): on each interval the
    angle is taken as linear, i.e. the curve as a circular arc, which integrates exactly
    (``∫cos θ = Δs cos θ̄ sin(Δθ/2)/(Δθ/2)``)."""
    ds = np.diff(s)
    t0 = theta[:, :-1]
    t1 = theta[:, 1:]
    mean = 0.5 * (t0 + t1)
    factor = ds * np.sinc((t1 - t0) / (2.0 * np.pi))
    dx = np.cos(mean) * factor
    dy = np.sin(mean) * factor
    start = np.full((theta.shape[0], 1), 0.0)
    x = np.concatenate([start + x0, x0 + np.cumsum(dx, axis=-1)], axis=-1)
    y = np.concatenate([start + y0, y0 + np.cumsum(dy, axis=-1)], axis=-1)
    return x, y


def rod_outline_numpy(
    x: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    radius: FloatArray,
    fibre_offset: float,
    fibre_side: float,
    tip_points: int,
) -> FloatArray:
    """Closed outline ``(P, 2N + tip_points, 2)`` (mm) of rods whose fibre is at ``x, y``
    (P, N) mm with tangent angle ``theta`` (P, N) rad: the left side base→tip, the tip
    face, the right side back. The axis lies at ``fibre_offset`` (mm) from the fibre,
    away from its side ``fibre_side`` (±1), the surface at ``radius`` (N,) mm from the
    axis: left = fibre + (r − σh) n, right = fibre − (r + σh) n, n the left normal."""
    nx, ny = -np.sin(theta), np.cos(theta)
    dl = radius - fibre_side * fibre_offset
    dr = radius + fibre_side * fibre_offset
    left = np.stack([x + dl * nx, y + dl * ny], axis=-1)
    right = np.stack([x - dr * nx, y - dr * ny], axis=-1)
    u = np.linspace(0.0, 1.0, tip_points + 2)[1:-1]
    face = left[:, -1:, :] + u[None, :, None] * (right[:, -1:, :] - left[:, -1:, :])
    return np.concatenate([left, face, right[:, ::-1, :]], axis=1)


class _Compiled(NamedTuple):
    """The numba versions of the kernels."""

    project_on_segments: Callable[..., Any]
    bilinear: Callable[..., Any]
    nearest_vertex_on_grid: Callable[..., Any]
    nearest_vertex: Callable[..., Any]
    fine_table: Callable[..., Any]
    integrate_tangent_arcs: Callable[..., Any]
    rod_outline: Callable[..., Any]
    vertex_boxes: Callable[..., Any]
    outline_clearances: Callable[..., Any]
    outline_distances: Callable[..., Any]


@functools.cache
def _compiled() -> _Compiled | None:
    """The numba kernels (compiled on first call, cached on disk), or None without numba."""
    try:
        from fluidrod.numerics import _numba_loops as loops
    except ImportError:
        return None
    return _Compiled(
        project_on_segments=loops.project_on_segments,
        bilinear=loops.bilinear,
        nearest_vertex_on_grid=loops.nearest_vertex_on_grid,
        nearest_vertex=loops.nearest_vertex,
        fine_table=loops.fine_table,
        integrate_tangent_arcs=loops.integrate_tangent_arcs,
        rod_outline=loops.rod_outline,
        vertex_boxes=loops.vertex_boxes,
        outline_clearances=loops.outline_clearances,
        outline_distances=loops.outline_distances,
    )


#: whether to use the numba kernels when numba is installed
_USE_NUMBA = os.environ.get("FLUIDROD_NUMBA", "1") != "0"


def _kernels() -> _Compiled | None:
    return _compiled() if _USE_NUMBA else None


#: the numba-only kernels that fuse the steps of the twins above into one call
FUSED_KERNELS = (
    "fine_table",
    "outline_clearances",
    "peak_clearances",
    "outline_distances",
)
_FUSED_OFF: frozenset[str] = frozenset()


def _fused_kernel(name: str) -> _Compiled | None:
    """The numba kernels for the fused kernel ``name``; ``None`` without numba or while
    :func:`fused_kernels_off` turns it off (its caller then takes the twins' steps)."""
    return None if name in _FUSED_OFF else _kernels()


@contextlib.contextmanager
def fused_kernels_off(*names: str) -> Iterator[None]:
    """Within the block, the fused kernels ``names`` (of :data:`FUSED_KERNELS`) return
    ``None``, so that their callers take the same steps with the twin kernels; for
    measuring what each saves (benchmarks/kernels.py) and testing that both paths agree."""
    global _FUSED_OFF
    unknown = sorted(set(names) - set(FUSED_KERNELS))
    if unknown:
        raise ValueError(f"not fused kernels: {', '.join(unknown)}; expected {FUSED_KERNELS}")
    before, _FUSED_OFF = _FUSED_OFF, frozenset(names) | _FUSED_OFF
    try:
        yield
    finally:
        _FUSED_OFF = before


def use_numba(enabled: bool) -> bool:
    """Use the numba kernels (if numba is installed) or the NumPy ones; returns whether
    the numba kernels are in use now (``False`` without numba)."""
    global _USE_NUMBA
    _USE_NUMBA = bool(enabled)
    return _kernels() is not None


def fused_kernel_in_use(name: str) -> bool:
    """Whether the fused kernel ``name`` (of :data:`FUSED_KERNELS`) is in use: numba's
    kernels are, and :func:`fused_kernels_off` does not turn it off."""
    return _fused_kernel(name) is not None


def numba_in_use() -> bool:
    """Whether the numba kernels are in use."""
    return _kernels() is not None


@contextlib.contextmanager
def numba_kernels(enabled: bool) -> Iterator[None]:
    """Within the block, use the numba kernels (if installed) or the NumPy ones; the
    previous choice after it. Neither imports numba (its kernels load on first use)."""
    global _USE_NUMBA
    before = _USE_NUMBA
    _USE_NUMBA = bool(enabled)
    try:
        yield
    finally:
        _USE_NUMBA = before


def project_on_segments(
    points: FloatArray,
    nearest_vertex: NDArray[np.intp],
    vertices: FloatArray,
    segments: FloatArray,
    segment_length2: FloatArray,
    vertex_s: FloatArray,
    free_side: float,
) -> tuple[FloatArray, FloatArray]:
    """As :func:`project_on_segments_numpy` (units there), compiled when numba is installed."""
    compiled = _kernels()
    if compiled is None:
        return project_on_segments_numpy(
            points, nearest_vertex, vertices, segments, segment_length2, vertex_s, free_side
        )
    return compiled.project_on_segments(
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(nearest_vertex, dtype=np.intp),
        vertices,
        segments,
        segment_length2,
        vertex_s,
        float(free_side),
    )


def bilinear(
    values: FloatArray, origin: FloatArray, spacing: float, points: FloatArray
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """As :func:`bilinear_numpy` (units there), compiled when numba is installed."""
    compiled = _kernels()
    if compiled is None:
        return bilinear_numpy(values, origin, spacing, points)
    return compiled.bilinear(
        np.ascontiguousarray(values, dtype=np.float64),
        np.asarray(origin, dtype=np.float64),
        float(spacing),
        np.ascontiguousarray(points, dtype=np.float64),
    )


def nearest_vertex_on_grid(
    vertices: FloatArray,
    origin: FloatArray,
    spacing: float,
    shape: tuple[int, int],
    reach: float,
    wanted: NDArray[np.bool_] | None = None,
    tree: Callable[[], cKDTree] | None = None,
) -> NDArray[np.intp]:
    """As :func:`nearest_vertex_on_grid_numpy` (units there), compiled when numba is
    installed (then each vertex marks the nodes within ``reach`` of it: no tree)."""
    compiled = _kernels()
    if compiled is None:
        return nearest_vertex_on_grid_numpy(vertices, origin, spacing, shape, reach, wanted, tree)
    index: NDArray[np.intp] = compiled.nearest_vertex_on_grid(
        np.ascontiguousarray(vertices, dtype=np.float64),
        np.asarray(origin, dtype=np.float64),
        float(spacing),
        int(shape[0]),
        int(shape[1]),
        float(reach),
    )
    if wanted is not None:
        index[~np.asarray(wanted, dtype=bool)] = -1
    return index


def nearest_vertex(
    points: FloatArray,
    vertices: FloatArray,
    boxes: Callable[[], VertexBoxes],
    tree: Callable[[], cKDTree],
) -> NDArray[np.intp]:
    """As :func:`nearest_vertex_numpy` (units there), compiled when numba is installed
    (then a search of the box tree ``boxes()`` of the ``vertices``; else a query of the
    k-d tree ``tree()``: each is built only if its kernel is used)."""
    compiled = _kernels()
    if compiled is None:
        return nearest_vertex_numpy(points, tree())
    b = boxes()
    index: NDArray[np.intp] = compiled.nearest_vertex(
        np.ascontiguousarray(points, dtype=np.float64),
        vertices,
        b.lower,
        b.upper,
        int(b.depth),
        LEAF_SIZE,
    )
    return index


def integrate_tangent_arcs(
    s: FloatArray, theta: FloatArray, x0: float, y0: float
) -> tuple[FloatArray, FloatArray]:
    """As :func:`integrate_tangent_arcs_numpy` (units there), compiled when numba is
    installed."""
    compiled = _kernels()
    if compiled is None:
        return integrate_tangent_arcs_numpy(s, theta, x0, y0)
    x, y = compiled.integrate_tangent_arcs(
        np.ascontiguousarray(s, dtype=np.float64),
        np.ascontiguousarray(theta, dtype=np.float64),
        float(x0),
        float(y0),
    )
    return x, y


def rod_outline(
    x: FloatArray,
    y: FloatArray,
    theta: FloatArray,
    radius: FloatArray,
    fibre_offset: float,
    fibre_side: float,
    tip_points: int,
) -> FloatArray:
    """As :func:`rod_outline_numpy` (units there), compiled when numba is installed."""
    compiled = _kernels()
    if compiled is None:
        return rod_outline_numpy(x, y, theta, radius, fibre_offset, fibre_side, tip_points)
    out: FloatArray = compiled.rod_outline(
        np.ascontiguousarray(x, dtype=np.float64),
        np.ascontiguousarray(y, dtype=np.float64),
        np.ascontiguousarray(theta, dtype=np.float64),
        np.ascontiguousarray(np.broadcast_to(radius, x.shape[-1:]), dtype=np.float64),
        float(fibre_offset),
        float(fibre_side),
        int(tip_points),
    )
    return out


class WallTable(NamedTuple):
    """A wall distance as the fused numba kernels take it: the fine and the coarse table
    of signed distances (values in mm at ``origin + spacing · (i, j)``), the fine table's
    error bound and band (mm), the polyline (see :func:`project_on_segments_numpy`), its
    box tree (:class:`VertexBoxes`) and its longest segment (mm). The numba loops read
    its fields by position (constants in :mod:`fluidrod.numerics._numba_loops`, tested to agree)."""

    fine_values: FloatArray
    fine_origin: FloatArray
    fine_spacing: float
    coarse_values: FloatArray
    coarse_origin: FloatArray
    coarse_spacing: float
    table_error: float
    band: float
    vertices: FloatArray
    lower: FloatArray
    upper: FloatArray
    depth: int
    leaf_size: int
    segments: FloatArray
    segment_length2: FloatArray
    vertex_s: FloatArray
    free_side: float
    longest_segment: float


class OutlineArrays(NamedTuple):
    """A free part's rod as the fused numba kernels take it: nodes' arc length ``s``
    (mm), tangent angle ``angle0 + ratio · angle_per_load`` (rad) at a load ratio ±p/E,
    clamp point ``x0, y0`` (mm), outer radius at the nodes (mm), fibre offset (mm), fibre
    side (±1) and points across the tip face (see :func:`rod_outline_numpy`)."""

    s: FloatArray
    angle0: FloatArray
    angle_per_load: FloatArray
    x0: float
    y0: float
    radius: FloatArray
    fibre_offset: float
    fibre_side: float
    tip_points: int


def _wall_fields(tables: Sequence[WallTable]) -> tuple:
    """The fields of one or two walls' tables, one after the other, as the fused kernels
    take them (numba types a flat argument list, not a tuple of tuples, in Python)."""
    if len(tables) not in (1, 2):
        raise ValueError(f"tables: {len(tables)} walls; expected 1 or 2")
    return tuple(field for table in tables for field in table)


def outline_clearances(
    load_ratio: FloatArray,
    rod: OutlineArrays,
    required: float,
    exact_all: bool,
    tables: Sequence[WallTable],
    infer: bool = False,
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]] | None:
    """Smallest signed clearance (mm) of ``rod``'s outline at each of the load ratios
    ``load_ratio`` (P,) to each of one or two walls ``tables``, ``(W, P)``, with flags
    saying which are exact and which are computed.

    A computed value is tabulated, or exact (as
    :meth:`fluidrod.numerics.curves.WallDistance.smallest`) where
    ``exact_all`` or where the tabulated value is within the table's error of
    ``required`` (mm). With ``infer``, the bound of
    :meth:`fluidrod.model.rod.FreePart.outline_point_rates` (computed in the kernel) on how
    fast each outline point moves with the ratio is used: after a computed row, each
    point's exact distance is bounded: by its tabulated one and the table's error
    (within the band of the table, by the band beyond it), and from below by the row's
    value where exact. A wall's row is then not computed while the change of the ratio
    is too small for any point to bring the exact clearance to the other side of
    ``required`` (if the row is clear, for every point to stay clear; if not, for one
    point to stay within): it holds the last computed row's value, on the same side.
    The rows next to a change of the walls' joint side, and the first and last rows,
    are computed in the end. Without ``infer`` every row is computed. (The
    signed distance is continuous except beyond a wall's end, where its side jumps.)
    Each outline (the fibre's arcs integrated, as :func:`integrate_tangent_arcs`, and
    outlined, as :func:`rod_outline`) is taken to every wall in one compiled pass (the
    insertion planner's pressure scan and, for a single ratio, its exact clearance).

    ``None`` when the numba kernels are not in use (the caller then takes those steps
    with the kernels above).
    """
    return _compiled_scan("outline_clearances", load_ratio, rod, required, exact_all, infer, tables)


def _compiled_scan(
    name: str,
    load_ratio: FloatArray,
    rod: OutlineArrays,
    required: float,
    exact_all: bool,
    infer: bool,
    tables: Sequence[WallTable],
    side: float | None = None,
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]] | None:
    """The compiled scan of :func:`outline_clearances` and :func:`peak_clearances` (the
    fused kernel ``name``, which may be turned off), inferring by ``side`` (``None``:
    ``required``; else only rows proved below it); ``None`` without it."""
    compiled = _fused_kernel(name)
    if compiled is None:
        return None
    result: tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]] = compiled.outline_clearances(
        np.ascontiguousarray(load_ratio, dtype=np.float64),
        *rod,
        float(required),
        bool(exact_all),
        bool(infer),
        float(required if side is None else side),
        side is not None,
        *_wall_fields(tables),
    )
    return result


def peak_clearances(
    load_ratio: FloatArray,
    rod: OutlineArrays,
    required: float,
    side: float,
    tables: Sequence[WallTable],
) -> tuple[FloatArray, NDArray[np.bool_], NDArray[np.bool_]] | None:
    """:func:`outline_clearances` of ``rod`` at the load ratios ``load_ratio`` (P,) to
    one or two walls ``tables`` (the same values, exact within the table's error of
    ``required``, mm) wherever the smaller could be ``side`` (mm) or more: a row is not
    computed where the bound of :func:`outline_clearances`' ``infer`` proves one wall's
    exact clearance below ``side`` (its values then are the last computed ones, below
    ``side``); every row where each wall is clear of ``side``, and every row next to one
    where a wall changes side, is computed. What the centred rule's scan needs: the
    smallest clearance wherever it is within reach of its largest. Returns the
    clearances (W, P), which are exact and which computed; ``None`` when the numba
    kernels are not in use (the caller then computes every row)."""
    return _compiled_scan("peak_clearances", load_ratio, rod, required, False, True, tables, side)


def outline_distances(
    load_ratio: float, rod: OutlineArrays, tables: Sequence[WallTable]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray] | None:
    """At one load ratio, ``rod``'s fibre ``x, y`` (N,) mm and outline (M, 2) mm (as
    :func:`integrate_tangent_arcs` and :func:`rod_outline`), and each outline point's
    exact signed distance and foot arc length (mm) to each of one or two walls
    ``tables``, (W, M) (as :func:`nearest_vertex` and :func:`project_on_segments`), in
    one compiled pass; ``None`` when the numba kernels are not in use."""
    compiled = _fused_kernel("outline_distances")
    if compiled is None:
        return None
    result: tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray] = (
        compiled.outline_distances(float(load_ratio), *rod, *_wall_fields(tables))
    )
    return result


def fine_table(
    vertex: NDArray[np.intp],
    origin: FloatArray,
    spacing: float,
    coarse_values: FloatArray,
    coarse_origin: FloatArray,
    coarse_spacing: float,
    band: float,
    s_lo: float,
    s_hi: float,
    vertices: FloatArray,
    longest_segment: float,
    segments: FloatArray,
    segment_length2: FloatArray,
    vertex_s: FloatArray,
    free_side: float,
) -> tuple[FloatArray, float] | None:
    """A wall distance's fine table in one compiled pass: the values (mm) at its nodes
    ``origin + spacing · (i, j)``, exact (as :func:`project_on_segments_numpy`) where
    ``vertex`` (the nodes' nearest vertex in reach, see :func:`nearest_vertex_on_grid`)
    is set, else interpolated from the coarse table; and the largest error (mm) of its
    bilinear interpolation at the centres of the cells within ``band`` (mm) whose
    nearest wall point lies between arc lengths ``s_lo`` and ``s_hi`` (mm). The centres'
    nearest vertices come from :func:`nearest_vertex_on_grid` on the grid of centres,
    within ``band`` and a ``longest_segment`` (mm): a centre with none there lies
    farther than the band from the polyline.

    ``None`` when the numba kernels are not in use (the NumPy steps are
    :class:`fluidrod.numerics.curves.WallDistance`'s own).
    """
    compiled = _fused_kernel("fine_table")
    if compiled is None:
        return None
    nx, ny = vertex.shape
    origin = np.asarray(origin, dtype=np.float64)
    centre_vertex = compiled.nearest_vertex_on_grid(
        vertices, origin + 0.5 * spacing, float(spacing), nx - 1, ny - 1, band + longest_segment
    )
    values, largest = compiled.fine_table(
        np.ascontiguousarray(vertex, dtype=np.intp),
        centre_vertex,
        origin,
        float(spacing),
        np.ascontiguousarray(coarse_values, dtype=np.float64),
        np.asarray(coarse_origin, dtype=np.float64),
        float(coarse_spacing),
        float(band),
        float(s_lo),
        float(s_hi),
        vertices,
        segments,
        segment_length2,
        vertex_s,
        float(free_side),
    )
    return values, float(largest)
