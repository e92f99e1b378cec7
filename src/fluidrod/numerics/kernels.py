"""The inner loops of the rod's quadrature and of the wall distance, in NumPy.

One implementation of each (docs/kernels.md says why there is no compiled twin):

- :func:`project_on_segments`: signed distance (mm) from points to the two polyline
  segments at each point's nearest vertex, and the arc length (mm) of the foot point;
- :func:`bilinear`: bilinear interpolation (mm) on a regular grid, and whether each point
  lies inside it;
- :func:`nearest_vertex_on_grid`: the nearest polyline vertex to each node of a regular
  grid within a reach (a k-d tree query);
- :func:`nearest_vertex`: the nearest polyline vertex to each of some points (a k-d tree
  query);
- :func:`integrate_tangent_arcs`: a planar curve's coordinates (mm) from its tangent angle
  (rad), each interval integrated as a circular arc (paper Eqs. 9-10);
- :func:`rod_outline`: the closed outline (mm) of a rod from its fibre and radius.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

FloatArray = NDArray[np.float64]


def project_on_segments(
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


def bilinear(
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


def nearest_vertex_on_grid(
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


def nearest_vertex(points: FloatArray, tree: cKDTree) -> NDArray[np.intp]:
    """Index of the nearest vertex of ``tree`` (a k-d tree of the vertices, mm) to each of
    ``points`` (N, 2) mm."""
    _, index = tree.query(points)
    return np.asarray(index, dtype=np.intp)


def integrate_tangent_arcs(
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


def rod_outline(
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
