"""Planar curves: integration of a tangent angle, offsets and signed distances.

This is the geometric bottom layer shared by the rod model and the anatomy. Lengths in
mm, angles in rad, curvature in 1/mm; curvature is positive when the curve turns to the
left (counter-clockwise) in the x-y plane.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:
    from scipy.spatial import cKDTree

from fluidrod.numerics.kernels import (
    bilinear,
    integrate_tangent_arcs,
    nearest_vertex,
    nearest_vertex_on_grid,
    project_on_segments,
)

__all__ = [
    "PlanarCurve",
    "WallDistance",
    "crossings",
    "first_crossing",
    "integrate_tangent",
    "point_to_polyline_distance",
]

FloatArray = NDArray[np.float64]


def integrate_tangent(
    s: ArrayLike, theta: ArrayLike, x0: float = 0.0, y0: float = 0.0
) -> tuple[FloatArray, FloatArray]:
    r"""Coordinates of a planar curve from its tangent angle (paper Eqs. 9-10).

    .. math:: x(s) = x_0 + \int_0^s \cos\theta\,ds,\quad y(s) = y_0 + \int_0^s \sin\theta\,ds

    On each interval the angle is taken as linear (the curve as a circular arc), which
    integrates exactly:
    :math:`\int \cos\theta = \Delta s\,\cos\bar\theta\,\mathrm{sinc}(\Delta\theta/2)`.
    The rule is exact for arcs and second order in the step otherwise.

    Parameters
    ----------
    s
        Arc length (mm), increasing, shape ``(N,)``.
    theta
        Tangent angle (rad), shape ``(..., N)``; leading axes are batch axes.
    x0, y0
        Start point (mm).

    Returns
    -------
    x, y
        Coordinates (mm), shape of ``theta``.
    """
    s = np.asarray(s, dtype=float)
    theta = np.asarray(theta, dtype=float)
    rows = theta.reshape(-1, theta.shape[-1])
    x, y = integrate_tangent_arcs(s, rows, x0, y0)
    return x.reshape(theta.shape), y.reshape(theta.shape)


@dataclass(frozen=True)
class PlanarCurve:
    """A planar curve sampled by arc length.

    Attributes
    ----------
    s : ndarray
        Arc length from the curve's start (mm).
    x, y : ndarray
        Coordinates (mm).
    theta : ndarray
        Tangent angle (rad), counter-clockwise from +x.
    curvature : ndarray
        Signed curvature (1/mm), positive turning left.
    """

    s: FloatArray
    x: FloatArray
    y: FloatArray
    theta: FloatArray
    curvature: FloatArray

    @classmethod
    def from_angle(
        cls,
        s: ArrayLike,
        theta: ArrayLike,
        curvature: ArrayLike,
        origin: tuple[float, float] = (0.0, 0.0),
    ) -> PlanarCurve:
        """Build a curve by integrating its tangent angle (rad) over arc length (mm)."""
        s = np.asarray(s, dtype=float)
        theta = np.asarray(theta, dtype=float)
        x, y = integrate_tangent(s, theta, *origin)
        return cls(s, x, y, theta, np.asarray(curvature, dtype=float))

    @classmethod
    def from_points(cls, x: ArrayLike, y: ArrayLike) -> PlanarCurve:
        """A curve through points (mm); angle and curvature by finite differences."""
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        seg = np.hypot(np.diff(x), np.diff(y))
        s = np.concatenate([[0.0], np.cumsum(seg)])
        theta = np.unwrap(np.arctan2(np.gradient(y, s), np.gradient(x, s)))
        curvature = np.gradient(theta, s)
        return cls(s, x, y, theta, curvature)

    @property
    def length(self) -> float:
        """Arc length of the curve (mm)."""
        return float(self.s[-1] - self.s[0])

    @property
    def points(self) -> FloatArray:
        """Coordinates as an ``(N, 2)`` array (mm)."""
        return np.column_stack([self.x, self.y])

    def normal(self) -> FloatArray:
        """Unit left normal ``(N, 2)`` (points to the centre of a left turn)."""
        return np.column_stack([-np.sin(self.theta), np.cos(self.theta)])

    def offset(self, distance: ArrayLike) -> PlanarCurve:
        r"""The parallel curve at signed distance ``distance`` (mm; > 0 to the left).

        The offset keeps the tangent angle; its arc length is
        :math:`ds' = (1 - d\,\kappa)\,ds` and its curvature
        :math:`\kappa' = \kappa / (1 - d\,\kappa)` (paper Eq. 4 with :math:`d = -a`).
        ``distance`` may vary along the curve (then the formula for the curvature is
        that of the constant-offset case, applied pointwise, and the points are exact).
        """
        d = np.broadcast_to(np.asarray(distance, dtype=float), self.s.shape)
        pts = self.points + d[:, None] * self.normal()
        if np.any(1.0 - d * self.curvature <= 0.0):
            from fluidrod.errors import AnatomyError

            raise AnatomyError(
                "offset: the offset distance exceeds the radius of curvature; "
                "the parallel curve has a cusp"
            )
        seg = np.hypot(np.diff(pts[:, 0]), np.diff(pts[:, 1]))
        s = np.concatenate([[0.0], np.cumsum(seg)])
        curvature = self.curvature / (1.0 - d * self.curvature)
        return PlanarCurve(s, pts[:, 0].copy(), pts[:, 1].copy(), self.theta.copy(), curvature)

    def transformed(self, rotation: float, translation: tuple[float, float]) -> PlanarCurve:
        """The curve rotated by ``rotation`` (rad) about the origin, then translated (mm)."""
        c, sn = np.cos(rotation), np.sin(rotation)
        x = c * self.x - sn * self.y + translation[0]
        y = sn * self.x + c * self.y + translation[1]
        return PlanarCurve(self.s, x, y, self.theta + rotation, self.curvature)

    def mirrored(self) -> PlanarCurve:
        """The mirror image about the x axis (turns change sign)."""
        return PlanarCurve(self.s, self.x, -self.y, -self.theta, -self.curvature)

    def scaled(self, factor: float) -> PlanarCurve:
        """All lengths times ``factor``; curvature divided by it (docs/model.md, scaling)."""
        return PlanarCurve(
            self.s * factor, self.x * factor, self.y * factor, self.theta, self.curvature / factor
        )

    def at(self, s: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Point (mm) and tangent angle (rad) at arc length ``s`` by interpolation."""
        s = np.asarray(s, dtype=float)
        return (
            np.interp(s, self.s, self.x),
            np.interp(s, self.s, self.y),
            np.interp(s, self.s, self.theta),
        )

    def extended(self, before: float, after: float = 0.0, step: float | None = None) -> PlanarCurve:
        """The curve with straight tangent extensions of ``before``/``after`` mm.

        Arc length keeps its origin, so the extension before the start has ``s < 0``.
        """
        step = step or max(self.length / max(len(self.s) - 1, 1), 1e-3)
        parts_s = [self.s]
        parts_x = [self.x]
        parts_y = [self.y]
        parts_t = [self.theta]
        parts_k = [self.curvature]
        if before > 0:
            n = max(int(np.ceil(before / step)), 1)
            u = np.linspace(-before, 0.0, n + 1)[:-1]
            t = self.theta[0]
            parts_s.insert(0, self.s[0] + u)
            parts_x.insert(0, self.x[0] + u * np.cos(t))
            parts_y.insert(0, self.y[0] + u * np.sin(t))
            parts_t.insert(0, np.full(n, t))
            parts_k.insert(0, np.zeros(n))
        if after > 0:
            n = max(int(np.ceil(after / step)), 1)
            u = np.linspace(0.0, after, n + 1)[1:]
            t = self.theta[-1]
            parts_s.append(self.s[-1] + u)
            parts_x.append(self.x[-1] + u * np.cos(t))
            parts_y.append(self.y[-1] + u * np.sin(t))
            parts_t.append(np.full(n, t))
            parts_k.append(np.zeros(n))
        return PlanarCurve(
            *(np.concatenate(p) for p in (parts_s, parts_x, parts_y, parts_t, parts_k))
        )


def point_to_polyline_distance(
    points: ArrayLike, polyline: ArrayLike
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Exact distance from points to a polyline, brute force (for small inputs and tests).

    Returns the distance (mm), the signed side (+1 left of the polyline's direction,
    −1 right) and the arc length (mm) of the nearest point on the polyline.
    """
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    q = np.asarray(polyline, dtype=float)
    a = q[:-1]
    d = q[1:] - a
    seg_len = np.hypot(d[:, 0], d[:, 1])
    s0 = np.concatenate([[0.0], np.cumsum(seg_len)])[:-1]
    rel = p[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("psk,sk->ps", rel, d) / seg_len**2, 0.0, 1.0)
    foot = a[None] + t[..., None] * d[None]
    dist = np.hypot(*(p[:, None, :] - foot).transpose(2, 0, 1))
    k = np.argmin(dist, axis=1)
    idx = np.arange(len(p))
    cross = d[k, 0] * rel[idx, k, 1] - d[k, 1] * rel[idx, k, 0]
    return dist[idx, k], np.where(cross >= 0, 1.0, -1.0), s0[k] + t[idx, k] * seg_len[k]


class _Grid:
    """A regular grid of values (mm spacing) with bilinear interpolation."""

    def __init__(self, lower: FloatArray, upper: FloatArray, spacing: float) -> None:
        self.origin = np.asarray(lower, dtype=float)
        self.spacing = spacing
        self.shape = np.ceil((np.asarray(upper) - self.origin) / spacing).astype(int) + 1
        self.values: FloatArray = np.zeros(tuple(self.shape))

    def nodes(self) -> FloatArray:
        gx = self.origin[0] + self.spacing * np.arange(self.shape[0])
        gy = self.origin[1] + self.spacing * np.arange(self.shape[1])
        return np.stack(np.meshgrid(gx, gy, indexing="ij"), axis=-1)

    def interpolate(self, points: FloatArray) -> FloatArray:
        return self.lookup(points)[0]

    def lookup(self, points: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
        """Bilinear values at ``points`` (N, 2) and whether each lies inside the grid
        (values outside are those of the nearest border cell)."""
        return bilinear(self.values, self.origin, self.spacing, points)


class WallDistance:
    """Signed distance from points to a wall polyline, fast and exact to the polyline.

    The nearest vertex is found by a k-d tree of the vertices; the two segments at it are
    then projected on exactly. For a smooth wall sampled finely enough (vertex spacing much smaller than
    the radius of curvature and the distances of interest) this is the exact distance
    to the polyline.

    Parameters
    ----------
    curve
        The wall (mm).
    free_side
        +1 if the free space (the lumen) is to the left of the wall's direction,
        −1 if to the right. Points on the free side have positive distance; points
        beyond the wall (penetration) have negative distance.
    """

    def __init__(self, curve: PlanarCurve, free_side: float) -> None:
        self.curve = curve
        self.free_side = float(free_side)
        self._pts = np.ascontiguousarray(curve.points, dtype=float)
        self._vertex_s = np.ascontiguousarray(curve.s, dtype=float)
        self._tree_built: cKDTree | None = None
        d = np.diff(self._pts, axis=0)
        self._seg = d
        self._seg_len2 = np.maximum(np.einsum("ij,ij->i", d, d), 1e-300)
        self._longest_segment = float(np.sqrt(self._seg_len2.max(initial=0.0)))
        #: error bound (mm) of :meth:`signed` near the wall (0: exact, no table built)
        self.table_error = 0.0
        self._band = math.inf

    def _tree(self) -> cKDTree:
        """k-d tree of the vertices (built on first use)."""
        if self._tree_built is None:
            from scipy.spatial import cKDTree

            self._tree_built = cKDTree(self._pts, leafsize=64)
        return self._tree_built

    def build_field(self, lower: ArrayLike, upper: ArrayLike, spacing: float, band: float) -> None:
        """Tabulate the signed distance for :meth:`signed` (all lengths in mm).

        Two grids: a coarse one (10 × ``spacing``) of exact distances over ``[lower,
        upper]``, and a fine one (``spacing``) over the wall's bounding box
        grown by ``band`` and a coarse step, within ``[lower, upper]`` (the region the
        points looked up lie in). A fine node is computed exactly wherever a
        wall vertex lies within ``band + √2 spacing`` plus a segment's length of it, so
        every fine cell within ``band`` of the wall has exact corners and its bilinear
        values are within √2 ``spacing`` of the exact distance (which is 1-Lipschitz);
        for a smooth wall the error is about ``spacing² / (8 R)``, with ``R`` the
        distance to the wall's centre of curvature. Elsewhere the fine values are
        interpolated from the coarse grid; outside ``[lower, upper]`` :meth:`signed`
        computes exact distances.

        Sets ``table_error`` (mm): twice the largest error at the centres of the cells
        within ``band`` whose nearest wall point is not an end of the wall (a measured
        bound, not a proof: for a smooth wall the error peaks near a cell's centre;
        beyond the wall's ends the signed distance jumps).
        """
        coarse_step = 10.0 * spacing
        wall_lo = self._pts.min(axis=0) - band - coarse_step
        wall_hi = self._pts.max(axis=0) + band + coarse_step
        lo = np.asarray(lower, dtype=float)
        hi = np.maximum(np.asarray(upper, dtype=float), lo + coarse_step)
        coarse = _Grid(lo, hi, coarse_step)
        coarse.values = self(coarse.nodes())[0]
        # the fine grid only where points are looked up: [lower, upper]
        wall_lo = np.maximum(wall_lo, np.asarray(lower, dtype=float))
        wall_hi = np.minimum(wall_hi, np.asarray(upper, dtype=float))
        fine = _Grid(wall_lo, np.maximum(wall_hi, wall_lo + spacing), spacing)
        reach = band + math.sqrt(2.0) * spacing + self._longest_segment
        shape = (int(fine.shape[0]), int(fine.shape[1]))
        vertex = nearest_vertex_on_grid(
            self._pts, fine.origin, spacing, shape, reach, tree=self._tree
        )
        # beyond the wall's ends the side, and so the signed distance, jumps
        s_lo, s_hi = self.curve.s[0] + spacing, self.curve.s[-1] - spacing
        fine.values, largest = self._fine_values(fine, coarse, vertex, reach, band, s_lo, s_hi)
        self.table_error = 2.0 * largest + 1e-9 * spacing
        self._band = band
        self._grids = (fine, coarse)

    def _fine_values(
        self,
        fine: _Grid,
        coarse: _Grid,
        vertex: NDArray[np.intp],
        reach: float,
        band: float,
        s_lo: float,
        s_hi: float,
    ) -> tuple[FloatArray, float]:
        """The fine table's values (mm): exact at the nodes with a vertex (``vertex``)
        within ``reach`` (mm), else from the coarse table; and the largest error (mm) at
        the centres of its cells within ``band`` whose nearest wall point lies between
        ``s_lo`` and ``s_hi``."""
        spacing = fine.spacing
        nodes = fine.nodes()
        shape = vertex.shape
        near = vertex >= 0
        values = coarse.interpolate(nodes.reshape(-1, 2)).reshape(shape)
        values[near] = self._project(nodes[near], vertex[near])[0]
        # the table's error within the band, measured at the centres of its cells near
        # the wall (where bilinear interpolation of a smooth function errs most)
        v = np.abs(values)
        cells = near[:-1, :-1] & (np.minimum(v[:-1, :-1], v[1:, 1:]) < band)
        centres = (nodes[:-1, :-1] + 0.5 * spacing)[cells]
        # a centre whose corners are exact and within band of the wall has its nearest
        # vertex within reach; a corner tabulated from the coarse grid may not be exact
        centre_vertex = nearest_vertex_on_grid(
            self._pts,
            fine.origin + 0.5 * spacing,
            spacing,
            (shape[0] - 1, shape[1] - 1),
            reach,
            cells,
            self._tree,
        )[cells]
        exact_c, foot = self._project(centres, centre_vertex)
        far = centre_vertex < 0
        if np.any(far):  # pragma: no cover - such a centre is computed in full
            exact_c[far], foot[far] = self(centres[far])
        in_band = (np.abs(exact_c) < band) & (foot > s_lo) & (foot < s_hi)
        fine.values = values
        err = np.abs(fine.interpolate(centres[in_band]) - exact_c[in_band])
        return values, float(err.max(initial=0.0))

    def signed(self, points: ArrayLike) -> FloatArray:
        """Signed distance (mm): from the tabulated grids where built, else exact."""
        p = np.asarray(points, dtype=float)
        grids = getattr(self, "_grids", None)
        if grids is None:
            return self(p)[0]
        shape = p.shape[:-1]
        flat = p.reshape(-1, 2)
        out = np.empty(len(flat))
        fine, coarse = grids
        values, in_fine = fine.lookup(flat)
        if in_fine.all():
            return values.reshape(shape)
        out[in_fine] = values[in_fine]
        todo = ~in_fine
        values, in_coarse = coarse.lookup(flat[todo])
        idx = np.nonzero(todo)[0]
        out[idx[in_coarse]] = values[in_coarse]
        todo[idx[in_coarse]] = False
        if np.any(todo):
            out[todo] = self(flat[todo])[0]
        return out.reshape(shape)

    def nearest_points(self, points: ArrayLike, signed: ArrayLike | None = None) -> FloatArray:
        """The wall points (…, 2) mm nearest to ``points`` (…, 2) mm: ``p - d ∇d`` from the
        tabulated distance's gradient (one-sided differences over half a fine cell) where
        a table is built, else the exact foot on the polyline. ``signed``: the points'
        :meth:`signed` distances, where already known."""
        p = np.asarray(points, dtype=float)
        grids = getattr(self, "_grids", None)
        if grids is None:
            _, foot_s = self(p)
            x, y, _ = self.curve.at(foot_s)
            return np.stack([x, y], axis=-1)
        d = self.signed(p) if signed is None else np.asarray(signed, dtype=float)
        h = 0.5 * grids[0].spacing
        gx = (self.signed(p + np.array([h, 0.0])) - d) / h
        gy = (self.signed(p + np.array([0.0, h])) - d) / h
        norm = np.maximum(np.hypot(gx, gy), 1e-12)
        return p - (d / norm)[..., None] * np.stack([gx, gy], axis=-1)

    @property
    def band(self) -> float:
        """Distance (mm) from the wall within which the table is accurate to
        :attr:`table_error` (infinite without a table: everything is exact)."""
        return self._band

    def smallest(self, points: ArrayLike) -> tuple[FloatArray, NDArray[np.intp], FloatArray]:
        """Exact smallest signed distance over each row of ``points`` (R, N, 2).

        The tabulated distances pick the candidates: only the points tabulated within
        twice :attr:`table_error` (mm) of their row's smallest value can be the nearest,
        and only they are computed exactly (all of them without a table, and all of a
        row whose smallest tabulated value is more than half the band from the wall,
        on either side). Returns per row the distance (mm), the index of the nearest
        point in the row and the arc length (mm) of its nearest wall point.

        When that is exact, for a row that is a path (an outline) away from the wall's
        ends: a point tabulated more than ``table_error`` off lies more than the band
        from the wall; were it nearer than the row's smallest tabulated value, which is
        within half the band, it would lie beyond the wall by more than the band, and on
        the path from it to that value's point the signed distance, which is continuous
        and changes by no more than the step between two points, would reach a sample
        within the band nearer still, if the steps are shorter than half the band less
        twice ``table_error``. With steps up to the band less twice ``table_error``, the
        point found may not be the deepest one beyond the wall, but the result is
        negative whenever the row lies more than twice ``table_error`` beyond it (a
        sample on the path crosses the band there): what the insertion planner decides
        on (its steps are below 0.45 of the band for the built-in carriers with the default
        table spacing); the
        clearances it reports are computed from all points exactly.
        """
        p = np.asarray(points, dtype=float)
        f = self.signed(p)
        low = f.min(axis=-1, keepdims=True)
        # beyond half the band the table's error is not bounded by table_error: all exact
        candidate = (f <= low + 2.0 * self.table_error) | (np.abs(low) > 0.5 * self._band)
        exact = np.full(f.shape, np.inf)
        foot = np.zeros(f.shape)
        exact[candidate], foot[candidate] = self(p[candidate])
        k = np.argmin(exact, axis=-1)
        rows = np.arange(len(k))
        return exact[rows, k], k, foot[rows, k]

    def __call__(self, points: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Signed distance (mm) and arc length (mm) of the nearest wall point.

        ``points`` has shape ``(..., 2)``; results have shape ``points.shape[:-1]``.
        """
        p = np.asarray(points, dtype=float)
        shape = p.shape[:-1]
        p = p.reshape(-1, 2)
        k = nearest_vertex(p, self._tree())
        signed, foot_s = self._project(p, k)
        return signed.reshape(shape), foot_s.reshape(shape)

    def _project(
        self, points: FloatArray, nearest_vertex: NDArray[np.intp]
    ) -> tuple[FloatArray, FloatArray]:
        """Signed distance (mm) and foot arc length (mm) of points (N, 2) mm on the two
        segments at their nearest wall vertex."""
        return project_on_segments(
            points,
            nearest_vertex,
            self._pts,
            self._seg,
            self._seg_len2,
            self._vertex_s,
            self.free_side,
        )


def first_crossing(p: ArrayLike, q: ArrayLike) -> tuple[int, int] | None:
    """The first segment of polyline ``p`` (N, 2) that crosses a segment of polyline
    ``q`` (M, 2), as the pair of segment indices ``(i, j)``, or None (see
    :func:`crossings`)."""
    i, j = crossings(p, q)
    if i.size == 0:
        return None
    k = int(np.argmin(i))
    return int(i[k]), int(j[k])


def crossings(p: ArrayLike, q: ArrayLike) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """Every pair of crossing segments ``(i, j)`` of polylines ``p`` (N, 2) and ``q``
    (M, 2) (mm): exact segment intersection, touching ends not counted; the candidate
    pairs are those whose midpoints are within half their lengths' sum (a k-d tree), so
    the work is near linear in the points. For one polyline against itself, pass it
    twice (neighbouring segments share an end and do not count)."""
    from scipy.spatial import cKDTree

    a = np.asarray(p, dtype=float)
    b = np.asarray(q, dtype=float)
    none = np.zeros(0, dtype=np.intp)
    if len(a) < 2 or len(b) < 2:
        return none, none
    da, db = np.diff(a, axis=0), np.diff(b, axis=0)
    la, lb = np.hypot(*da.T), np.hypot(*db.T)
    ma, mb = a[:-1] + 0.5 * da, b[:-1] + 0.5 * db
    reach = 0.5 * (float(la.max()) + float(lb.max()))
    pairs = cKDTree(ma).query_ball_tree(cKDTree(mb), reach)
    i = np.repeat(np.arange(len(ma)), [len(x) for x in pairs])
    if i.size == 0:
        return none, none
    j = np.concatenate([np.asarray(x, dtype=np.intp) for x in pairs])

    def cross(u: FloatArray, v: FloatArray) -> FloatArray:
        return u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]

    r = b[j] - a[i]
    denom = cross(da[i], db[j])
    with np.errstate(divide="ignore", invalid="ignore"):
        t = cross(r, db[j]) / denom
        u = cross(r, da[i]) / denom
    hit = (denom != 0) & (t > 0) & (t < 1) & (u > 0) & (u < 1)
    return i[hit], j[hit]
