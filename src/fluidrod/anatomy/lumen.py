r"""The scala tympani in 3D: a closed triangulated lumen, its frame, sections and signed distance.

A segmentation of the scala tympani (ST) is a closed surface wound about the **modiolar
axis**. This module holds it in the cochlear coordinate system (CCS, Verbist et al. 2010):
z along the modiolar axis towards the apex, x from the axis towards the round window (the
basal end of the lumen), the origin on the axis at the mean height of the basal turn's
centre line. The **angular depth** ``theta`` (rad) is the angle about z from the round
window, growing towards the apex whichever way the cochlea winds (``winding`` +1 when it
turns counter-clockwise seen from the apex, -1 clockwise).

What is computed (docs/model3d.md):

- the frame, found from the surface (:func:`find_frame`): the axis about which the
  centre line of the lumen winds as a smooth spiral: a first axis from the surface's
  principal directions, then the axis, its point and the spiral ``log r(theta)`` and
  ``z(theta)`` (cubic polynomials) fitted to the centre line by least squares, twice;
- **cross-sections** (:meth:`Lumen.section`): the half-plane through the axis at a
  depth ``theta`` cuts the surface in a closed polygon in (r, z); its centroid, area,
  height (z extent), width (r extent), the modiolar and lateral walls at any height and
  the floor and roof at any radius;
- the centre line (the sections' centroids), its rise ``z(theta)``, the duct length along
  the centre line and the lateral wall;
- the **signed distance** (:meth:`Lumen.signed_distance`, mm, positive inside): exact to
  the triangulation: the nearest of the triangles near a point (the triangles in patches
  of about a dozen, a k-d tree of the patches' centres, each patch and each triangle
  bounded by a flat cylinder so that only those that could be nearer are measured;
  widened until the answer is proven nearest), its sign from the angle-weighted
  pseudonormal of the nearest feature (face, edge or vertex; Bærentzen & Aanæs, IEEE TVCG
  11 (2005) 243-253).

Lengths in mm at 1:1, angles in rad. Nothing here opens a file (:mod:`fluidrod.io.lumen_file`).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.errors import AnatomyError

if TYPE_CHECKING:
    from scipy.sparse import csr_matrix
    from scipy.spatial import cKDTree

__all__ = [
    "CochlearFrame",
    "InsertionPlane",
    "Lumen",
    "PlanarPose",
    "Section",
    "TubeClearance",
    "check_surface",
    "find_frame",
    "lumen_from_surface",
]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.intp]

#: Most triangles a lumen may have (a fine 3D Slicer export has some 10^5-10^6).
MAX_TRIANGLES = 4_000_000
#: Sections per degree of the centre line.
_SECTIONS_PER_DEGREE = 1.0
#: Patches whose triangles give each point of a signed-distance query its first guess.
_NEAREST_PATCHES = 2
#: The bins of depth (rad) that index the faces for the sections' cuts: one degree.
_DEPTH_BIN = math.radians(1.0)


# --------------------------------------------------------------------------- checks
def check_surface(vertices: ArrayLike, faces: ArrayLike, what: str = "surface") -> None:
    """Check that a triangulation is one closed, consistently oriented tube with outward
    normals; raise :class:`AnatomyError` naming what is wrong."""
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or len(f) < 4:
        raise AnatomyError(
            f"{what}: expected a triangulated surface (vertices (N, 3), faces (M, 3))"
        )
    if len(f) > MAX_TRIANGLES:
        raise AnatomyError(f"{what}: {len(f)} triangles; at most {MAX_TRIANGLES}")
    if not np.all(np.isfinite(v)):
        raise AnatomyError(f"{what}: some vertex coordinates are not finite (NaN or inf)")
    if f.min() < 0 or f.max() >= len(v):
        raise AnatomyError(f"{what}: a face names a vertex that does not exist")
    area = _face_areas(v, f)
    scale = float(np.ptp(v, axis=0).max())
    if np.any(area <= 1e-14 * scale**2):
        raise AnatomyError(
            f"{what}: {int(np.sum(area <= 1e-14 * scale**2))} triangles have no area "
            "(repeated or collinear vertices); clean the mesh (e.g. 3D Slicer's Surface Toolbox)"
        )
    directed = _edges(f).astype(np.int64)
    undirected = np.sort(directed, axis=1)
    n = np.int64(len(v))
    _, counts = np.unique(undirected[:, 0] * n + undirected[:, 1], return_counts=True)
    if np.any(counts == 1):
        raise AnatomyError(
            f"{what}: not closed: {int(np.sum(counts == 1))} edges belong to one triangle only "
            "(a hole in the surface); close it before import"
        )
    if np.any(counts > 2):
        raise AnatomyError(
            f"{what}: not a manifold: {int(np.sum(counts > 2))} edges are shared by more than "
            "two triangles"
        )
    _, dcounts = np.unique(directed[:, 0] * n + directed[:, 1], return_counts=True)
    if np.any(dcounts > 1):
        raise AnatomyError(
            f"{what}: inconsistent orientation: {int(np.sum(dcounts > 1))} edges are run the "
            "same way by both their triangles (some faces are inverted)"
        )
    bodies = _component_count(len(v), f)
    if bodies != 1:
        raise AnatomyError(
            f"{what}: {bodies} separate bodies; expected one tube (the scala tympani alone)"
        )
    if _signed_volume(v, f) <= 0:
        raise AnatomyError(
            f"{what}: the faces point inwards (negative enclosed volume); flip the normals"
        )
    euler = len(v) - len(undirected) // 2 + len(f)
    if euler != 2:
        raise AnatomyError(
            f"{what}: not one tube: its genus is {(2 - euler) // 2} (a tube closed at both ends "
            "has none)"
        )


def _edges(faces: NDArray) -> NDArray[np.intp]:
    """Each triangle's three edges, run the way its vertices go: (3 M, 2), the edges
    from vertex 0 of every face first, then from vertex 1, then from vertex 2."""
    return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])


def _edge_graph(n: int, faces: NDArray, weights: FloatArray | None = None) -> csr_matrix:
    """The surface's edges as a sparse graph over its ``n`` vertices (CSR; weights 1 or
    the ones given per edge of :func:`_edges`)."""
    from scipy.sparse import coo_matrix

    e = _edges(faces)
    w = np.ones(len(e)) if weights is None else weights
    return coo_matrix((w, (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()


def _face_areas(v: FloatArray, f: NDArray) -> FloatArray:
    return 0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]]), axis=1)


def _signed_volume(v: FloatArray, f: NDArray) -> float:
    a, b, c = v[f[:, 0]], v[f[:, 1]], v[f[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def _component_count(n: int, f: NDArray) -> int:
    from scipy.sparse.csgraph import connected_components

    count, _ = connected_components(_edge_graph(n, f), directed=False)
    return int(count)


# --------------------------------------------------------------------------- frame
@dataclass(frozen=True)
class CochlearFrame:
    """The pose of the CCS in a source's frame: ``ccs = rotation @ (source * mm_per_unit - origin)``.

    Attributes
    ----------
    rotation : ndarray (3, 3)
        Rows: the CCS axes x, y, z in the source's axes.
    origin : ndarray (3,)
        The CCS origin in the source's frame (mm).
    mm_per_unit : float
        The source's length unit in mm (1 for mm, 1000 for m, 0.001 for um).
    """

    rotation: FloatArray
    origin: FloatArray
    mm_per_unit: float = 1.0

    def to_ccs(self, points: ArrayLike) -> FloatArray:
        """Source points (source units) in the CCS (mm)."""
        p = np.asarray(points, dtype=float) * self.mm_per_unit
        return (p - self.origin) @ self.rotation.T

    def from_ccs(self, points: ArrayLike) -> FloatArray:
        """CCS points (mm) in the source's frame (source units)."""
        p = np.asarray(points, dtype=float) @ self.rotation + self.origin
        return p / self.mm_per_unit

    @property
    def axis(self) -> FloatArray:
        """The modiolar axis (unit, towards the apex) in the source's axes."""
        return self.rotation[2]

    def to_dict(self) -> dict:
        return {
            "rotation": self.rotation.tolist(),
            "origin_mm": self.origin.tolist(),
            "mm_per_unit": self.mm_per_unit,
        }


def _basis(axis: FloatArray, x_hint: FloatArray) -> FloatArray:
    z = axis / np.linalg.norm(axis)
    x = x_hint - (x_hint @ z) * z
    x /= np.linalg.norm(x)
    return np.vstack([x, np.cross(z, x), z])


def _unwrapped_angles(points: FloatArray, faces: NDArray) -> FloatArray:
    """The angle (rad) of each vertex about the z axis, continuous over the surface
    (unwrapped along a spanning tree of its edges). Raises if the axis passes through the
    surface (then no continuous angle exists)."""
    from scipy.sparse.csgraph import breadth_first_order, dijkstra

    n = len(points)
    alpha = np.arctan2(points[:, 1], points[:, 0])
    graph = _edge_graph(n, faces)
    _, parent = breadth_first_order(graph, 0, directed=False, return_predecessors=True)
    phi = alpha.copy()
    # a vertex's angle is its BFS parent's plus the wrapped difference; the parent lies one
    # level (hop) nearer the root, so a pass over the levels suffices (vectorised by level)
    depth = dijkstra(graph, directed=False, indices=0, unweighted=True).astype(np.intp)
    for level in range(1, int(depth.max()) + 1):
        idx = np.flatnonzero(depth == level)
        p = parent[idx]
        phi[idx] = phi[p] + np.angle(np.exp(1j * (alpha[idx] - alpha[p])))
    e = _edges(faces)
    jump = np.abs(phi[e[:, 0]] - phi[e[:, 1]])
    if np.any(jump > math.pi / 2):
        raise AnatomyError(
            "surface: the modiolar axis passes through the lumen (no continuous angle about "
            "it); give the file in the CCS (--frame ccs) or check the segmentation"
        )
    return phi


def _polyfit_residual(t: FloatArray, y: FloatArray, degree: int = 3) -> FloatArray:
    t0 = (t - t.mean()) / max(np.ptp(t), 1e-9)
    V = np.vander(t0, degree + 1)
    coef, *_ = np.linalg.lstsq(V, y, rcond=None)
    return y - V @ coef


def _spiral_residual(params: FloatArray, points: FloatArray, base: FloatArray) -> FloatArray:
    """Residuals (mm) of the centre line from a smooth spiral about the candidate axis:
    ``params`` two small rotations of the axis (rad) and its point (mm) in ``base``'s x-y."""
    ax, ay, cx, cy = params
    tilt = _rotation_xy(ax, ay)
    frame = tilt @ base
    p = (points - cx * base[0] - cy * base[1]) @ frame.T
    alpha = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    r = np.hypot(p[:, 0], p[:, 1])
    return np.concatenate(
        [r * _polyfit_residual(alpha, np.log(r)), _polyfit_residual(alpha, p[:, 2])]
    )


def _rotation_xy(ax: float, ay: float) -> FloatArray:
    cx_, sx_ = math.cos(ax), math.sin(ax)
    cy_, sy_ = math.cos(ay), math.sin(ay)
    rx = np.array([[1, 0, 0], [0, cx_, -sx_], [0, sx_, cx_]])
    ry = np.array([[cy_, 0, sy_], [0, 1, 0], [-sy_, 0, cy_]])
    return ry @ rx


def _rough_centre_line(v: FloatArray, faces: NDArray, count: int = 200) -> FloatArray:
    """An ordered rough centre line of a tube (mm), found without an axis: the centroids
    of the vertices in bands of equal geodesic distance (along the edges) from one end
    of it (the vertex farthest from another, twice)."""
    from scipy.sparse.csgraph import dijkstra

    e = _edges(faces)
    graph = _edge_graph(len(v), faces, np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1))
    first = dijkstra(graph, directed=False, indices=0)
    end = int(np.argmax(first))
    along = dijkstra(graph, directed=False, indices=end)
    bands = np.minimum((along / along.max() * count).astype(np.intp), count - 1)
    weight = np.bincount(bands, minlength=count)
    line = np.column_stack([np.bincount(bands, v[:, k], minlength=count) for k in range(3)])
    keep = weight > 0
    return line[keep] / weight[keep, None]


def _surface_samples(v: FloatArray, faces: NDArray, spacing: float) -> FloatArray:
    """Points covering the surface at most about ``spacing`` (mm) apart: its vertices
    and, in every triangle with a longer edge, a barycentric grid."""
    tri = v[faces]
    longest = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)
    parts = [v]
    for n in np.unique(np.minimum(np.ceil(longest / spacing), 200).astype(int)):
        if n < 2:
            continue
        which = tri[np.minimum(np.ceil(longest / spacing), 200).astype(int) == n]
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1))
        keep = i + j <= n
        u, w = i[keep] / n, j[keep] / n
        pts = (
            (1 - u - w)[None, :, None] * which[:, None, 0]
            + u[None, :, None] * which[:, None, 1]
            + w[None, :, None] * which[:, None, 2]
        )
        parts.append(pts.reshape(-1, 3))
    return np.vstack(parts)


def _hole_centre(line: FloatArray, shadow: FloatArray, gap: float) -> FloatArray:
    """A first point of the modiolar axis in a plane: of a 81 x 81 grid over the rough
    centre line ``line`` (n, 2), the node about which the line winds farthest among
    those farther than ``gap`` (mm) from every vertex of the surface's ``shadow`` (m, 2),
    i.e. in the hole the surface winds about."""
    from scipy.spatial import cKDTree

    lo, hi = line.min(axis=0), line.max(axis=0)
    gx, gy = np.meshgrid(np.linspace(lo[0], hi[0], 81), np.linspace(lo[1], hi[1], 81))
    grid = np.column_stack([gx.ravel(), gy.ravel()])
    clear, _ = cKDTree(shadow).query(grid)
    grid = grid[clear > gap]
    if len(grid) == 0:
        raise AnatomyError(
            "surface: found no axis it winds about (its shadow along its least principal "
            "direction has no hole); give the file in the CCS (--frame ccs)"
        )
    d = line[None, :, :] - grid[:, None, :]
    turn = np.abs(np.unwrap(np.arctan2(d[..., 1], d[..., 0]), axis=1)[:, [0, -1]] @ [-1.0, 1.0])
    return grid[int(np.argmax(turn))]


def find_frame(vertices: ArrayLike, faces: ArrayLike, mm_per_unit: float = 1.0) -> CochlearFrame:
    """The CCS of a lumen given in any frame (source units times ``mm_per_unit`` = mm).

    The axis about which the lumen's centre line winds as a smooth spiral: a first axis
    along the surface's least principal direction through the point a rough centre line
    (:func:`_rough_centre_line`) winds farthest about, then up to three times: the
    centre line from sections about the current axis, and the axis (two tilts) and its
    point fitted so that ``log r`` and ``z`` of the centre line are cubic polynomials of
    its angle (a tilted or shifted axis adds a once-per-turn wave that they cannot
    follow). z points to the apex (the end nearer the axis), x to the round window.
    """
    from scipy.optimize import least_squares

    v = np.asarray(vertices, dtype=float) * mm_per_unit
    f = np.asarray(faces, dtype=np.intp)
    centres = v[f].mean(axis=1)
    weights = _face_areas(v, f)
    mean = weights @ centres / weights.sum()
    d = centres - mean
    _, vecs = np.linalg.eigh((d * weights[:, None]).T @ d)
    base = _basis(vecs[:, 0], vecs[:, 2])
    line = _rough_centre_line(v, f)
    # the surface sampled about 5 10^4 times (or at its short edges, if finer)
    edge = float(np.quantile(np.linalg.norm(v[f[:, 0]] - v[f[:, 1]], axis=1), 0.1))
    spacing = max(edge, math.sqrt(float(weights.sum()) / 5e4))
    shadow = (_surface_samples(v, f, spacing) - mean) @ base[:2].T
    hole = _hole_centre((line - mean) @ base[:2].T, shadow, 3.0 * spacing)
    origin = mean + hole[0] * base[0] + hole[1] * base[1]
    for _ in range(3):
        lumen = Lumen._build(v, f, CochlearFrame(base, origin), orient=False)
        line = lumen.centre_line(lumen.theta_grid()) @ lumen.frame.rotation + lumen.frame.origin
        fit = least_squares(
            _spiral_residual,
            np.zeros(4),
            args=(line - origin, base),
            x_scale=np.array([0.05, 0.05, 0.5, 0.5]),
        )
        ax, ay, cx, cy = fit.x
        origin = origin + cx * base[0] + cy * base[1]
        base = _rotation_xy(ax, ay) @ base
        if max(abs(ax), abs(ay)) < 1e-6 and math.hypot(cx, cy) < 1e-5:
            break
    lumen = Lumen._build(v, f, CochlearFrame(base, origin), orient=True)
    return CochlearFrame(lumen.frame.rotation, lumen.frame.origin, mm_per_unit)


# --------------------------------------------------------------------------- sections
@dataclass(frozen=True)
class Section:
    """A cross-section of the lumen in the half-plane through the axis at depth ``theta``.

    ``segments`` (K, 2, 2): the cut's segments, each two points (r, z) in mm (r from the
    axis, z along it). Their union is one or more closed polygons.
    """

    theta: float
    segments: FloatArray

    @cached_property
    def _moments(self) -> tuple[float, float, float]:
        a, b = self.segments[:, 0], self.segments[:, 1]
        cross = a[:, 0] * b[:, 1] - b[:, 0] * a[:, 1]
        area = 0.5 * float(cross.sum())
        if area == 0.0:
            return 0.0, float(a[:, 0].mean()), float(a[:, 1].mean())
        cr = float(((a[:, 0] + b[:, 0]) * cross).sum() / (6 * area))
        cz = float(((a[:, 1] + b[:, 1]) * cross).sum() / (6 * area))
        return abs(area), cr, cz

    @property
    def area(self) -> float:
        """Area of the section (mm²)."""
        return self._moments[0]

    @property
    def centroid(self) -> tuple[float, float]:
        """(r, z) of the section's centroid (mm)."""
        return self._moments[1], self._moments[2]

    @property
    def height(self) -> float:
        """z extent (mm)."""
        return float(np.ptp(self.segments[:, :, 1]))

    @property
    def width(self) -> float:
        """r extent (mm)."""
        return float(np.ptp(self.segments[:, :, 0]))

    def _crossings(self, coordinate: int, value: float) -> FloatArray:
        a, b = self.segments[:, 0], self.segments[:, 1]
        u, w = a[:, coordinate], b[:, coordinate]
        hit = (u - value) * (w - value) <= 0
        hit &= u != w
        t = (value - u[hit]) / (w[hit] - u[hit])
        other = 1 - coordinate
        return a[hit, other] + t * (b[hit, other] - a[hit, other])

    def walls_at_height(self, z: float) -> tuple[float, float] | None:
        """The modiolar and lateral walls' r (mm) at height ``z`` (mm), or None if the
        section does not reach that height."""
        r = self._crossings(1, z)
        return None if r.size < 2 else (float(r.min()), float(r.max()))

    def floor_roof_at_radius(self, r: float) -> tuple[float, float] | None:
        """The floor's and the roof's z (mm) at radius ``r`` (mm), or None."""
        z = self._crossings(0, r)
        return None if z.size < 2 else (float(z.min()), float(z.max()))


# --------------------------------------------------------------------------- the lumen
class TubeClearance(NamedTuple):
    """:meth:`Lumen.smallest_clearance`: the point number ``point`` with the smallest
    ``clearance`` = d - r (mm); per point ``along`` (n,), d - r (mm): exact wherever the
    point could be the smallest, an upper bound elsewhere; ``nearest`` (n, 3) their
    nearest surface points (mm, CCS) and ``depth`` (n,) the angular depth (rad) there."""

    point: int | IntArray
    clearance: float | FloatArray
    along: FloatArray
    nearest: FloatArray
    depth: FloatArray


@dataclass(frozen=True, repr=False)
class Lumen:
    """A closed triangulated ST in the CCS (mm, 1:1); see the module docstring.

    Attributes
    ----------
    vertices : ndarray (N, 3)
        In the CCS (mm).
    faces : ndarray (M, 3)
        Vertex indices, counter-clockwise seen from outside.
    frame : CochlearFrame
        The CCS in the source file's frame (to write results back there).
    winding : int
        +1 when the lumen turns counter-clockwise seen from the apex (+z), else -1.
    depth : ndarray (N,)
        Each vertex's angular depth (rad) from the round window (the basal end).
    """

    vertices: FloatArray
    faces: IntArray
    frame: CochlearFrame
    winding: int
    depth: FloatArray = field(repr=False)

    def __repr__(self) -> str:
        return (
            f"Lumen({len(self.faces)} triangles, {math.degrees(self.depth_range[1]):.0f}° deep, "
            f"volume {self.volume:.4g} mm³)"
        )

    @classmethod
    def _build(
        cls, source_mm: FloatArray, faces: NDArray, frame: CochlearFrame, orient: bool
    ) -> Lumen:
        """The lumen of source points (mm) in ``frame`` (its mm_per_unit ignored here);
        with ``orient``, the frame is completed: z to the apex, x to the round window,
        the origin at the basal turn's mean height."""
        f = np.asarray(faces, dtype=np.intp)
        rotation, origin = frame.rotation.copy(), frame.origin.copy()
        lumen = cls._from_ccs((source_mm - origin) @ rotation.T, f, CochlearFrame(rotation, origin))
        if not orient:
            return lumen
        theta = lumen.theta_grid()
        line = lumen.centre_line(theta)
        if line[-1, 2] < line[0, 2]:  # z to the apex: turn the frame over about its x axis
            rotation = np.diag([1.0, -1.0, -1.0]) @ rotation
            line = line * np.array([1.0, -1.0, -1.0])
        alpha = math.atan2(line[0, 1], line[0, 0])  # x towards the round window
        c, s = math.cos(alpha), math.sin(alpha)
        rotation = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]]) @ rotation
        z_mean = float(line[theta <= theta[0] + 2 * math.pi, 2].mean())
        origin = origin + z_mean * rotation[2]
        return cls._from_ccs((source_mm - origin) @ rotation.T, f, CochlearFrame(rotation, origin))

    @classmethod
    def _from_ccs(cls, p: FloatArray, f: IntArray, frame: CochlearFrame) -> Lumen:
        phi = _unwrapped_angles(p, f)
        r = np.hypot(p[:, 0], p[:, 1])
        low = phi <= phi.min() + 0.15
        high = phi >= phi.max() - 0.15
        winding = 1
        if r[low].mean() < r[high].mean():
            phi, winding = -phi, -1
        return cls(p, f, frame, winding, phi - phi.min())

    @classmethod
    def in_ccs(cls, vertices: ArrayLike, faces: ArrayLike, frame: CochlearFrame) -> Lumen:
        """A lumen whose vertices are already in the CCS (mm); ``frame`` records the source."""
        p = np.asarray(vertices, dtype=float)
        return cls._from_ccs(p, np.asarray(faces, dtype=np.intp), frame)

    # ---------------------------------------------------------------- geometry
    @cached_property
    def volume(self) -> float:
        """Enclosed volume (mm³)."""
        return _signed_volume(self.vertices, self.faces)

    @property
    def depth_range(self) -> tuple[float, float]:
        """Angular depths (rad) of the basal and the apical end (0 and the deepest)."""
        return 0.0, float(self.depth.max())

    def theta_grid(self, per_degree: float = _SECTIONS_PER_DEGREE) -> FloatArray:
        """Depths (rad) of the sections that describe the lumen: inside its ends by 2°."""
        lo, hi = 0.0 + math.radians(2.0), self.depth_range[1] - math.radians(2.0)
        n = max(int(math.degrees(hi - lo) * per_degree), 8) + 1
        return np.linspace(lo, hi, n)

    def alpha(self, theta: ArrayLike) -> FloatArray:
        """The CCS polar angle (rad) of depth ``theta`` (rad)."""
        return self.winding * np.asarray(theta, dtype=float) + self._alpha0

    @cached_property
    def _alpha0(self) -> float:
        low = self.depth <= 1e-9
        p = self.vertices[low]
        return float(np.arctan2(p[:, 1], p[:, 0]).mean())

    @cached_property
    def _faces_by_depth(self) -> tuple[FloatArray, FloatArray, IntArray, IntArray, IntArray]:
        """The faces' depth intervals (rad), their ranks by the intervals' lower ends and,
        per bin of :data:`_DEPTH_BIN` of depth, the faces whose intervals reach into it
        (CSR: each bin's first entry, the entries' faces). A face near the modiolar axis
        spans tens of degrees; the bins keep a cut's candidates to its neighbourhood."""
        d = self.depth[self.faces]
        lo, hi = d.min(axis=1), d.max(axis=1)
        first = np.floor(lo / _DEPTH_BIN).astype(np.intp)
        count = np.floor(hi / _DEPTH_BIN).astype(np.intp) - first + 1
        bins = _runs(first, count)
        face = np.repeat(np.arange(len(lo)), count)
        order = np.argsort(bins, kind="stable")
        starts = np.searchsorted(bins[order], np.arange(int(bins.max()) + 2))
        rank = np.empty(len(lo), dtype=np.intp)
        rank[np.argsort(lo, kind="stable")] = np.arange(len(lo))
        return lo, hi, rank, starts, face[order]

    def _cuts(self, theta: FloatArray) -> tuple[FloatArray, IntArray]:
        """The segments (K, 2, 3) where the half-planes at depths ``theta`` (n,) (rad) cut
        the surface, oriented by the faces' normals (mm, CCS), and each segment's half-plane
        (K,): all at once, in the order of ``theta`` and within each in that of the faces'
        lower depths."""
        lo, hi, rank, starts, entries = self._faces_by_depth
        t = np.asarray(theta, dtype=float)
        b = np.clip((t // _DEPTH_BIN).astype(np.intp), 0, len(starts) - 2)
        size = starts[b + 1] - starts[b]
        which = np.repeat(np.arange(len(t)), size)
        cand = entries[_runs(starts[b], size)]
        keep = (lo[cand] <= t[which]) & (hi[cand] >= t[which])
        which, cand = which[keep], cand[keep]
        order = np.lexsort((rank[cand], which))
        which, cand = which[order], cand[order]
        tri = self.vertices[self.faces[cand]]  # (K, 3, 3)
        a = self.alpha(t)[which]
        normal = np.column_stack([-np.sin(a), np.cos(a), np.zeros_like(a)])
        dist = np.einsum("kij,kj->ki", tri, normal)  # (K, 3)
        above = dist > 0
        # the two edges whose ends lie on opposite sides
        pts = np.zeros((len(cand), 2, 3))
        count = np.zeros(len(cand), dtype=np.intp)
        for i, j in ((0, 1), (1, 2), (2, 0)):
            cross = above[:, i] != above[:, j]
            t_edge = dist[cross, i] / (dist[cross, i] - dist[cross, j])
            pt = tri[cross, i] + t_edge[:, None] * (tri[cross, j] - tri[cross, i])
            rows = np.flatnonzero(cross)
            pts[rows, count[rows]] = pt
            count[rows] += 1
        ok = count == 2
        pts, tri, normal, which = pts[ok], tri[ok], normal[ok], which[ok]
        # orient each segment along the face normal x plane normal
        n_face = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        direction = np.cross(n_face, normal)
        flip = np.einsum("ij,ij->i", pts[:, 1] - pts[:, 0], direction) < 0
        pts[flip] = pts[flip, ::-1]
        return pts, which

    def section_ring(self, theta: float) -> FloatArray:
        """The section at depth ``theta`` (rad) as points (n, 3) mm in the CCS, in order
        round its middle (for drawing)."""
        p = self._cuts(np.array([float(theta)]))[0][:, 0, :]
        a = float(self.alpha(theta))
        r = p[:, 0] * math.cos(a) + p[:, 1] * math.sin(a)
        order = np.argsort(np.arctan2(p[:, 2] - p[:, 2].mean(), r - r.mean()))
        return p[order]

    def guide_lines(self) -> dict[str, FloatArray]:
        """The lumen drawn as four lines (n, 3) mm in the CCS, one point per degree: the
        ``modiolar wall`` and the ``lateral wall`` at the centre line's height, and the
        ``floor`` and the ``roof`` below and above the centre line."""
        prof = self.profile
        alpha = self.alpha(prof["theta_rad"])
        r = prof["r_mm"]
        lines = {
            "modiolar wall": self.wall_points("modiolar"),
            "lateral wall": self.wall_points("lateral"),
        }
        for name, key in (("floor", "floor_z_mm"), ("roof", "roof_z_mm")):
            lines[name] = np.column_stack([r * np.cos(alpha), r * np.sin(alpha), prof[key]])
        return lines

    def section(self, theta: float) -> Section:
        """The cross-section at depth ``theta`` (rad): segments in (r, z), mm."""
        return self.sections([theta])[0]

    def sections(self, theta: ArrayLike) -> list[Section]:
        """The cross-sections at depths ``theta`` (rad), cut all at once (:meth:`section`)."""
        t = np.atleast_1d(np.asarray(theta, dtype=float))
        lo, hi = self.depth_range
        outside = np.flatnonzero(~((t >= lo) & (t <= hi)))
        if outside.size:
            raise AnatomyError(
                f"theta: {math.degrees(t[outside[0]]):.4g}°; the lumen reaches "
                f"{math.degrees(hi):.4g}°"
            )
        seg, which = self._cuts(t)
        a = self.alpha(t)[which]
        r = seg[..., 0] * np.cos(a)[:, None] + seg[..., 1] * np.sin(a)[:, None]
        rz = np.stack([r, seg[..., 2]], axis=-1)
        if self.winding < 0:  # keep the (r, z) polygons counter-clockwise
            rz = rz[:, ::-1]
        bounds = np.searchsorted(which, np.arange(len(t) + 1))
        return [Section(float(th), rz[bounds[k] : bounds[k + 1]]) for k, th in enumerate(t)]

    def centre_line(self, theta: ArrayLike) -> FloatArray:
        """The centroids of the sections at depths ``theta`` (rad), (n, 3) mm in the CCS."""
        t = np.atleast_1d(np.asarray(theta, dtype=float))
        centroid = np.array([sec.centroid for sec in self.sections(t)]).reshape(-1, 2)
        a = self.alpha(t)
        r = centroid[:, 0]
        return np.column_stack([r * np.cos(a), r * np.sin(a), centroid[:, 1]])

    @cached_property
    def profile(self) -> dict[str, FloatArray]:
        """The lumen along its depth (one row per degree): ``theta_rad``, the centre
        line's ``r_mm`` and ``z_mm`` (its rise), ``height_mm``, ``width_mm``,
        ``area_mm2``, the lateral and modiolar walls' r at the centre line's height
        (``lateral_r_mm``, ``modiolar_r_mm``) and the section's lowest and highest z
        (``floor_z_mm``, ``roof_z_mm``)."""
        theta = self.theta_grid()
        rows = np.empty((len(theta), 9))
        for k, sec in enumerate(self.sections(theta)):
            rc, zc = sec.centroid
            walls = sec.walls_at_height(zc)
            mod, lat = walls if walls is not None else (np.nan, np.nan)
            z = sec.segments[:, :, 1]
            rows[k] = (rc, zc, sec.height, sec.width, sec.area, lat, mod, z.min(), z.max())
        keys = (
            "r_mm",
            "z_mm",
            "height_mm",
            "width_mm",
            "area_mm2",
            "lateral_r_mm",
            "modiolar_r_mm",
            "floor_z_mm",
            "roof_z_mm",
        )
        out = {"theta_rad": theta}
        out.update({k: rows[:, i] for i, k in enumerate(keys)})
        return out

    def wall_points(self, which: str) -> FloatArray:
        """The ``"modiolar"``, ``"lateral"`` wall or the ``"centre"`` line at the centre
        line's height, (n, 3) mm in the CCS, one point per degree."""
        prof = self.profile
        key = {"modiolar": "modiolar_r_mm", "lateral": "lateral_r_mm", "centre": "r_mm"}[which]
        a = self.alpha(prof["theta_rad"])
        r = prof[key]
        return np.column_stack([r * np.cos(a), r * np.sin(a), prof["z_mm"]])

    def _arc_length(self, which: str) -> FloatArray:
        """Length (mm) along a wall or the centre line at each row of the profile."""
        p = self.wall_points(which)
        return np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])

    def duct_length(self, which: str = "lateral") -> float:
        """Length (mm) of the lateral wall (``"lateral"``) or the centre line (``"centre"``)
        from the round window to the deepest section."""
        return float(self._arc_length(which)[-1])

    def depth_at_length(self, length: ArrayLike, which: str = "lateral") -> FloatArray:
        """Angular depth (rad) reached at a length (mm) along a wall or the centre line."""
        s = self._arc_length(which)
        return np.interp(np.asarray(length, dtype=float), s, self.profile["theta_rad"])

    def length_at_depth(self, theta: ArrayLike, which: str = "lateral") -> FloatArray:
        """Length (mm) along a wall or the centre line to an angular depth (rad)."""
        s = self._arc_length(which)
        return np.interp(np.asarray(theta, dtype=float), self.profile["theta_rad"], s)

    def path_depth(self, points: ArrayLike) -> FloatArray:
        """Angular depth (rad) of each point of a path (n, 2 or 3) mm in the CCS that runs
        from the base towards the apex: the polar angle about the axis from the round
        window, unwrapped along the path, its first point within half a turn of 0."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        angle = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
        depth = self.winding * (angle - self.alpha(0.0))
        first = (depth[0] + math.pi) % (2 * math.pi) - math.pi
        return np.asarray(depth - depth[0] + first, dtype=float)

    def floor_roof_along(self, points: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Along a path (n, 3) mm in the CCS from the base: each point's angular depth
        (rad, :meth:`path_depth`) and the lumen's floor and roof z (mm) at its radius in
        the section there (nan where the section does not reach that radius)."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        depth = self.path_depth(p)
        r = np.hypot(p[:, 0], p[:, 1])
        floor = np.full(len(p), np.nan)
        roof = np.full(len(p), np.nan)
        lo, hi = self.depth_range
        inside = np.flatnonzero((depth > lo) & (depth < hi))
        for k, sec in zip(inside, self.sections(depth[inside]), strict=True):
            bounds = sec.floor_roof_at_radius(float(r[k]))
            if bounds is not None:
                floor[k], roof[k] = bounds
        return depth, floor, roof

    def point_depth(self, points: ArrayLike) -> FloatArray:
        """Angular depth (rad) of points (mm, CCS) inside or near the lumen: that of the
        nearest surface point, from its triangle's vertices."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        _, _, face, bary = self._nearest(p)
        return np.einsum("ij,ij->i", self.depth[self.faces[face]], bary)

    # ---------------------------------------------------------------- distance
    @cached_property
    def _face_frames(self) -> FloatArray:
        """Each face's first corner, its two edges from it and their products (M, 12)
        (mm, mm²): what a point-triangle distance reads (:func:`_point_face`), in one
        row, so that the candidates are gathered at once."""
        return np.ascontiguousarray(np.hstack(_frames(self.vertices[self.faces])))

    @cached_property
    def _patches(self) -> _Patches:
        """The ordinary triangles gathered into patches, those whose centroids share a
        cube twice their median reach on a side (about 12 triangles a patch on the mean
        model), each patch bounded by a sphere and by a flat cylinder about its plane
        (:class:`_Patches`). :meth:`_refine` finds the patches within reach of a point,
        not the triangles (a tenth of the tree's hits), and keeps those whose cylinders
        come near enough (one in six); :meth:`_first_guess` reads the two nearest
        patches."""
        from scipy.spatial import cKDTree

        reach = self._face_disks[:, 6]
        # the few large triangles (e.g. an end cap's fan) apart: every query checks those
        # whose spheres come near enough
        limit = max(4.0 * float(np.median(reach)), float(np.quantile(reach, 0.999)))
        small = np.flatnonzero(reach <= limit)
        large = np.flatnonzero(reach > limit)
        centroid, reach = self._face_disks[small, 0:3], reach[small]
        cube = np.floor((centroid - centroid.min(axis=0)) / (2.0 * float(np.median(reach)))).astype(
            np.int64
        )
        _, patch = np.unique(cube, axis=0, return_inverse=True)
        order = np.argsort(patch.ravel(), kind="stable")
        starts = np.flatnonzero(np.r_[True, np.diff(patch.ravel()[order]) != 0])
        size = np.diff(np.r_[starts, len(order)])
        centre = np.add.reduceat(centroid[order], starts) / size[:, None]
        member = np.repeat(np.arange(len(starts)), size)
        # each patch's corners from its centre; its plane: their principal axes' least
        corner = self.vertices[self.faces[small[order]]] - centre[member][:, None, :]
        spread = np.zeros((len(starts), 3, 3))
        np.add.at(spread, member, np.einsum("fki,fkj->fij", corner, corner))
        normal = np.linalg.eigh(spread)[1][:, :, 0]
        height = np.einsum("fki,fi->fk", corner, normal[member])
        square = np.einsum("fki,fki->fk", corner, corner)
        in_plane = np.sqrt(np.maximum(square - height**2, 0.0))
        return _Patches(
            cKDTree(centre, leafsize=16),
            small[order],
            np.r_[starts, len(order)],
            centre,
            np.maximum.reduceat(np.sqrt(square).max(axis=1), starts),
            normal,
            np.maximum.reduceat(np.abs(height).max(axis=1), starts),
            np.maximum.reduceat(in_plane.max(axis=1), starts),
            large,
        )

    @cached_property
    def _face_disks(self) -> FloatArray:
        """Each face's centroid, unit normal (zero for a degenerate face) and reach, the
        largest distance of its corners from the centroid (M, 7) (mm): the disk in the
        face's plane that holds it, whose distance bounds the face's from below."""
        tri = self.vertices[self.faces]
        centre = tri.mean(axis=1)
        reach = np.linalg.norm(tri - centre[:, None, :], axis=2).max(axis=1)
        normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            normal = np.where(length > 0.0, normal / length, 0.0)
        return np.ascontiguousarray(np.hstack([centre, normal, reach[:, None]]))

    def _faces_of(self, cand: IntArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
        """The frames of the faces ``cand`` (any shape): corner, edges, products."""
        rows = self._face_frames[cand]
        return rows[..., 0:3], rows[..., 3:6], rows[..., 6:9], rows[..., 9:12]

    @cached_property
    def _pseudonormals(self) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Unit face normals (M, 3); edge pseudonormals per face and local edge (M, 3, 3)
        (edge k from vertex k to k+1); angle-weighted vertex normals (N, 3)."""
        v, f = self.vertices, self.faces
        tri = v[f]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        vn = np.zeros_like(v)
        for k in range(3):
            e1 = tri[:, (k + 1) % 3] - tri[:, k]
            e2 = tri[:, (k + 2) % 3] - tri[:, k]
            cosang = np.einsum("ij,ij->i", e1, e2) / (
                np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)
            )
            ang = np.arccos(np.clip(cosang, -1.0, 1.0))
            np.add.at(vn, f[:, k], ang[:, None] * n)
        vn /= np.linalg.norm(vn, axis=1, keepdims=True)
        m = len(f)
        key = np.sort(_edges(f), axis=1)
        _, inverse = np.unique(key, axis=0, return_inverse=True)
        inverse = inverse.ravel()
        owner = np.tile(np.arange(m), 3)
        order = np.argsort(inverse, kind="stable")
        pair = owner[order].reshape(-1, 2)  # each edge's two faces
        flat = np.empty(3 * m, dtype=np.intp)
        slot = order.reshape(-1, 2)
        flat[slot[:, 0]] = pair[:, 1]
        flat[slot[:, 1]] = pair[:, 0]
        other = flat.reshape(3, m).T  # (M, 3): neighbour across local edge k
        en = n[:, None, :] + n[other]
        en /= np.linalg.norm(en, axis=2, keepdims=True)
        return n, en, vn

    def _first_guess(
        self, p: FloatArray
    ) -> tuple[FloatArray, FloatArray, IntArray, FloatArray, FloatArray]:
        """The nearest point of each point among the triangles of its two nearest patches
        (:attr:`_patches`) and every large triangle near enough: distance (mm), point,
        face, barycentric coordinates, and a lower bound (mm) of the distance to every
        triangle not examined."""
        pt = self._patches
        k = min(_NEAREST_PATCHES, len(pt.centre))
        dc, idx = pt.tree.query(p, k=k)
        dc = np.asarray(dc).reshape(len(p), k)
        owner, cand = pt.triangles(np.repeat(np.arange(len(p)), k), np.ravel(idx))
        dist, foot, bary = _point_face(p[owner], *self._faces_of(cand))
        _, first = _first_nearest(owner, dist)
        d, q, face, b = dist[first], foot[first], cand[first], bary[first]
        if pt.large.size:
            from scipy.spatial.distance import cdist

            # the large triangles whose spheres reach within d of a point
            disk = self._face_disks[pt.large]
            gap = cdist(p, disk[:, 0:3]) - disk[:, 6]
            who, which = np.nonzero(gap < d[:, None])
            if who.size:
                dl, fl, bl = _point_face(p[who], *self._faces_of(pt.large[which]))
                for j in np.argsort(-dl):  # nearest last, so it wins
                    i = who[j]
                    if dl[j] < d[i]:
                        d[i], q[i], face[i], b[i] = dl[j], fl[j], pt.large[which[j]], bl[j]
        return d, q, face, b, dc[:, -1] - pt.largest_reach

    def _refine(
        self,
        p: FloatArray,
        d: FloatArray,
        q: FloatArray,
        face: IntArray,
        b: FloatArray,
        within: FloatArray | None = None,
    ) -> None:
        """Make the first guesses ``d, q, face, b`` of points ``p`` exact in place: every
        ordinary triangle that could be nearer than ``d`` (one vectorised pass): those of
        the patches (:attr:`_patches`) whose spheres and cylinders come within ``d``, and
        of those the ones whose disks (:attr:`_face_disks`) do. With ``within`` (mm, per point, at
        most ``d``): only the triangles that could be nearer than it; a point with none
        keeps its guess (then its distance is at least ``within``)."""
        pt = self._patches
        radius = d if within is None else np.minimum(d, within)
        lists = pt.tree.query_ball_point(p, radius + pt.largest_reach, return_sorted=False)
        counts = np.fromiter(map(len, lists), dtype=np.intp, count=len(lists))
        if not counts.any():
            return
        owner = np.repeat(np.arange(len(p)), counts)
        patch = np.fromiter(itertools.chain.from_iterable(lists), dtype=np.intp, count=owner.size)
        close = _within_disks(
            p[owner] - pt.centre[patch],
            pt.normal[patch],
            pt.half_height[patch],
            pt.radius[patch],
            radius[owner],
        )
        owner, cand = pt.triangles(owner[close], patch[close])
        # of their triangles, only those whose disks come near enough (about one in six;
        # the distance to a disk costs a tenth of the distance to a triangle)
        disk = self._face_disks[cand]
        near = _within_disks(p[owner] - disk[:, 0:3], disk[:, 3:6], 0.0, disk[:, 6], radius[owner])
        if not near.any():
            return
        owner, cand = owner[near], cand[near]
        dist, foot, bary = _point_face(p[owner], *self._faces_of(cand))
        who, first = _first_nearest(owner, dist)
        better = dist[first] < d[who]
        who, first = who[better], first[better]
        d[who], q[who], face[who], b[who] = dist[first], foot[first], cand[first], bary[first]

    def _nearest(self, p: FloatArray) -> tuple[FloatArray, FloatArray, IntArray, FloatArray]:
        """Nearest surface point of each point (exact): distance (mm, unsigned), the
        point, its face and its barycentric coordinates there."""
        d, q, face, b, bound = self._first_guess(p)
        unsure = np.flatnonzero(bound < d)
        if unsure.size:
            du, qu, fu, bu = d[unsure], q[unsure], face[unsure], b[unsure]
            self._refine(p[unsure], du, qu, fu, bu)
            d[unsure], q[unsure], face[unsure], b[unsure] = du, qu, fu, bu
        return d, q, face, b

    def signed_distance(self, points: ArrayLike) -> tuple[FloatArray, FloatArray, IntArray]:
        """Signed distance (mm, positive inside the lumen) of points (…, 3) in the CCS
        (mm), the nearest surface points (…, 3) and their faces: exact to the
        triangulation (module docstring)."""
        p = np.asarray(points, dtype=float)
        shape = p.shape[:-1]
        p = p.reshape(-1, 3)
        d, q, face, b = self._nearest(p)
        sign = self._sign(p, q, face, b)
        return (sign * d).reshape(shape), q.reshape((*shape, 3)), face.reshape(shape)

    def smallest_clearance(
        self,
        points: ArrayLike,
        radius: ArrayLike,
        groups: ArrayLike | None = None,
        exact: bool = True,
    ) -> TubeClearance:
        """The smallest ``d(x) - r`` (mm) over points ``x`` (n, 3, CCS, mm) of a tube of
        radius ``r`` (n,) (mm), exact to the triangulation (:class:`TubeClearance`);
        with ``groups`` (n,) (sorted group numbers 0, 1, ..., e.g. the steps of a plan),
        the smallest of each group (``point`` and ``clearance`` then per group).

        Each point's distance to the nearest triangle of its two nearest patches is an
        upper bound of its distance, the second patch's distance less the patches' reach
        a lower one; only the points whose lower bound could beat their group's smallest upper
        bound are made exact (``exact=False``: none, the upper bounds are returned, for
        a search that ranks many placements and checks its choice exactly). The sign is
        the nearest feature's pseudonormal.
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        r = np.asarray(radius, dtype=float)
        g = np.zeros(len(p), dtype=np.intp) if groups is None else np.asarray(groups, dtype=np.intp)
        starts = np.flatnonzero(np.r_[True, g[1:] != g[:-1]])
        d, q, face, b, bound = self._first_guess(p)
        sign = self._sign(p, q, face, b)
        upper = sign * d - r
        proven = bound >= d
        lower = np.where(proven | (sign < 0), upper, np.minimum(d, bound) - r)
        best = np.minimum.reduceat(upper, starts)
        group_of = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(p)]))
        open_ = np.flatnonzero(~proven & (lower <= best[group_of]))
        if open_.size and exact:
            # first each group's point of the smallest upper bound: exact, it bounds the
            # group's smallest clearance from above; then the others only where they
            # could beat that, searched within the distance that could
            leads = open_[upper[open_] == best[group_of[open_]]]
            self._make_exact(p, r, d, q, face, b, upper, leads)
            best = np.minimum.reduceat(upper, starts)
            rest = np.setdiff1d(open_, leads)
            rest = rest[lower[rest] <= best[group_of[rest]]]
            inside = sign[rest] > 0  # (outside: the way out is searched in full)
            within = np.where(inside, best[group_of[rest]] + r[rest], d[rest])
            self._make_exact(p, r, d, q, face, b, upper, rest, within)
        depth = np.einsum("ij,ij->i", self.depth[self.faces[face]], b)
        best = np.minimum.reduceat(upper, starts)
        # each group's first point that reaches its minimum
        at = np.flatnonzero(upper == best[group_of])
        first = np.full(len(starts), -1)
        first[group_of[at[::-1]]] = at[::-1]
        if groups is None:
            return TubeClearance(int(first[0]), float(best[0]), upper, q, depth)
        return TubeClearance(first, best, upper, q, depth)

    def _make_exact(
        self,
        p: FloatArray,
        r: FloatArray,
        d: FloatArray,
        q: FloatArray,
        face: IntArray,
        b: FloatArray,
        upper: FloatArray,
        which: IntArray,
        within: FloatArray | None = None,
    ) -> None:
        """:meth:`_refine` of the points ``which`` (``within`` as there), their nearest
        points and clearances ``upper`` (mm, less the radii ``r``) updated in place."""
        if not which.size:
            return
        du, qu, fu, bu = d[which], q[which], face[which], b[which]
        self._refine(p[which], du, qu, fu, bu, within)
        d[which], q[which], face[which], b[which] = du, qu, fu, bu
        upper[which] = self._sign(p[which], qu, fu, bu) * du - r[which]

    def _sign(self, p: FloatArray, q: FloatArray, face: IntArray, b: FloatArray) -> FloatArray:
        """+1 inside, -1 outside: the pseudonormal of the feature (face, edge, vertex) of
        ``face`` that holds the nearest point ``q`` (barycentric ``b``)."""
        n_face, n_edge, n_vertex = self._pseudonormals
        zero = b <= 1e-12
        nz = zero.sum(axis=1)
        normal = n_face[face].copy()
        on_edge = np.flatnonzero(nz == 1)
        # zero coordinate k: the edge (k+1, k+2), local edge k+1
        k = np.argmax(zero[on_edge], axis=1)
        normal[on_edge] = n_edge[face[on_edge], (k + 1) % 3]
        on_vertex = np.flatnonzero(nz >= 2)
        kv = np.argmax(~zero[on_vertex], axis=1)
        normal[on_vertex] = n_vertex[self.faces[face[on_vertex], kv]]
        return np.where(np.einsum("ij,ij->i", q - p, normal) >= 0.0, 1.0, -1.0)

    def binding_part(self, points: ArrayLike, nearest: ArrayLike) -> NDArray[np.str_]:
        """Which part of the wall the nearest surface point of each point is on:
        ``"modiolar"``, ``"lateral"``, ``"floor"`` or ``"roof"`` (the basilar membrane's
        side, +z), by the larger of the radial and the axial component of the way to it."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        q = np.atleast_2d(np.asarray(nearest, dtype=float))
        dvec = q - p
        r = np.hypot(p[:, 0], p[:, 1])
        radial = (dvec[:, 0] * p[:, 0] + dvec[:, 1] * p[:, 1]) / np.maximum(r, 1e-12)
        axial = dvec[:, 2]
        return np.where(
            np.abs(axial) >= np.abs(radial),
            np.where(axial >= 0, "roof", "floor"),
            np.where(radial >= 0, "lateral", "modiolar"),
        )

    def to_dict(self) -> dict:
        """A JSON-ready summary: triangles, volume, depth, duct lengths, the frame."""
        prof = self.profile
        return {
            "triangles": len(self.faces),
            "volume_mm3": self.volume,
            "depth_deg": math.degrees(self.depth_range[1]),
            "winding": "counter-clockwise" if self.winding > 0 else "clockwise",
            "duct_length_lateral_mm": self.duct_length("lateral"),
            "duct_length_centre_mm": self.duct_length("centre"),
            "rise_mm": float(np.nanmax(prof["z_mm"]) - np.nanmin(prof["z_mm"])),
            "height_mm": [float(np.nanmin(prof["height_mm"])), float(np.nanmax(prof["height_mm"]))],
            "width_mm": [float(np.nanmin(prof["width_mm"])), float(np.nanmax(prof["width_mm"]))],
            "frame": self.frame.to_dict(),
        }


class _Patches(NamedTuple):
    """A lumen's ordinary triangles in patches (:attr:`Lumen._patches`; mm): a k-d tree
    of the patches' centres (P, 3), the triangles in patch order and each patch's first
    one (P + 1,), each patch's reach from its centre (the sphere that holds it), and the
    flat cylinder that holds it: the unit normal of its plane, its half height and its
    radius in the plane; and the large triangles, in no patch (each query checks them)."""

    tree: cKDTree
    faces: IntArray
    first: IntArray
    centre: FloatArray
    reach: FloatArray
    normal: FloatArray
    half_height: FloatArray
    radius: FloatArray
    large: IntArray

    @property
    def largest_reach(self) -> float:
        """The largest patch's reach (mm)."""
        return float(self.reach.max())

    def triangles(self, owner: IntArray, patch: IntArray) -> tuple[IntArray, IntArray]:
        """The triangles of patches ``patch`` (n,) each with its ``owner`` (n,), in the
        patches' order: (owners, triangles)."""
        size = self.first[patch + 1] - self.first[patch]
        return np.repeat(owner, size), self.faces[_runs(self.first[patch], size)]


def _runs(start: IntArray, size: IntArray) -> IntArray:
    """The runs ``start[i], start[i] + 1, ..., start[i] + size[i] - 1`` one after another
    (an empty run where ``size[i]`` is 0): ones, with a jump at each run's head."""
    keep = size > 0
    start, size = start[keep], size[keep]
    total = int(size.sum())
    if total == 0:
        return np.empty(0, dtype=np.intp)
    step = np.ones(total, dtype=np.intp)
    step[np.cumsum(size) - size] = start - np.r_[0, start[:-1] + size[:-1] - 1]
    return np.cumsum(step)


def _first_nearest(owner: IntArray, dist: FloatArray) -> tuple[IntArray, IntArray]:
    """Per owner (``owner`` sorted, each owner's candidates together), the first of its
    nearest candidates: (owners, candidate indices)."""
    starts = np.flatnonzero(np.r_[True, owner[1:] != owner[:-1]])
    segment = np.repeat(np.arange(len(starts)), np.diff(np.r_[starts, len(owner)]))
    hit = np.flatnonzero(dist == np.minimum.reduceat(dist, starts)[segment])
    first = np.empty(len(starts), dtype=np.intp)
    first[segment[hit[::-1]]] = hit[::-1]
    return owner[starts], first


def _within_disks(
    v: FloatArray,
    normal: FloatArray,
    half_height: FloatArray | float,
    radius: FloatArray,
    limit: FloatArray,
) -> NDArray[np.bool_]:
    """Whether points at ``v`` (n, 3) from the centres of flat cylinders (unit normals
    ``normal`` (n, 3), half heights and radii (n,), mm) come within ``limit`` (n,) (mm)
    of them: the distance to the cylinder, a lower bound of the distance to anything it
    holds (a triangle in its disk, a patch of them), with a relative slack of 1e-9."""
    h = np.einsum("ij,ij->i", v, normal)
    rim = np.sqrt(np.maximum(np.einsum("ij,ij->i", v, v) - h * h, 0.0)) - radius
    gap = np.maximum(np.abs(h) - half_height, 0.0) ** 2 + np.maximum(rim, 0.0) ** 2
    return gap <= (limit * (1.0 + 1e-9)) ** 2 + 1e-18


def _point_triangle(p: FloatArray, tri: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Distance (mm), nearest point and its barycentric coordinates of points ``p``
    (N, 1, 3) to triangles ``tri`` (N, K, 3, 3) (:func:`_point_face`)."""
    return _point_face(p, *_frames(tri))


def _frames(tri: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Of triangles ``tri`` (..., 3, 3) (mm): the first corner, the edges ``ab``, ``ac``
    from it and their products ``(ab.ab, ab.ac, ac.ac)`` (mm²): what
    :func:`_point_face` reads."""
    a = tri[..., 0, :]
    ab, ac = tri[..., 1, :] - a, tri[..., 2, :] - a
    return a, ab, ac, _gram(ab, ac)


def _gram(ab: FloatArray, ac: FloatArray) -> FloatArray:
    """The edge vectors' products ``(ab.ab, ab.ac, ac.ac)`` (..., 3) (mm²)."""
    return np.stack(
        [
            np.einsum("...i,...i->...", ab, ab),
            np.einsum("...i,...i->...", ab, ac),
            np.einsum("...i,...i->...", ac, ac),
        ],
        axis=-1,
    )


def _point_face(
    p: FloatArray, a: FloatArray, ab: FloatArray, ac: FloatArray, gram: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Distance (mm), nearest point and its barycentric coordinates of points ``p`` to
    triangles given by a corner ``a``, the edges ``ab``, ``ac`` and their products
    ``gram`` (:func:`_gram`; all broadcast together, mm): Ericson, *Real-Time Collision
    Detection* (2005), 5.1.5, vectorised, its six dot products from two (``bp = ap - ab``,
    ``cp = ap - ac``)."""
    ap = p - a
    d1 = np.einsum("...i,...i->...", ab, ap)
    d2 = np.einsum("...i,...i->...", ac, ap)
    aa, bc, cc = gram[..., 0], gram[..., 1], gram[..., 2]
    d3, d4 = d1 - aa, d2 - bc
    d5, d6 = d1 - bc, d2 - cc
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = 1.0 / (va + vb + vc)
        v = vb * denom
        w = vc * denom
        u = 1.0 - v - w
        # regions, checked from the most specific (vertices) to the face
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    bary = np.stack([u, v, w], axis=-1)
    # each region's points overwritten, the most specific (vertices) last, so that it wins
    edge_bc = (va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0)
    bary[edge_bc] = _on_edge(t_bc[edge_bc], 1, 2)
    edge_ac = (vb <= 0) & (d2 >= 0) & (d6 <= 0)
    bary[edge_ac] = _on_edge(t_ac[edge_ac], 0, 2)
    edge_ab = (vc <= 0) & (d1 >= 0) & (d3 <= 0)
    bary[edge_ab] = _on_edge(t_ab[edge_ab], 0, 1)
    bary[(d6 >= 0) & (d5 <= d6)] = (0.0, 0.0, 1.0)
    bary[(d3 >= 0) & (d4 <= d3)] = (0.0, 1.0, 0.0)
    bary[(d1 <= 0) & (d2 <= 0)] = (1.0, 0.0, 0.0)
    foot = a + bary[..., 1:2] * ab + bary[..., 2:3] * ac
    dist = np.linalg.norm(p - foot, axis=-1)
    return dist, foot, bary


def _on_edge(t: FloatArray, start: int, end: int) -> FloatArray:
    """Barycentric coordinates (n, 3) of the points a fraction ``t`` (n,) along the edge
    from corner ``start`` to corner ``end``."""
    out = np.zeros((len(t), 3))
    out[:, start] = 1.0 - t
    out[:, end] = t
    return out


@dataclass(frozen=True)
class PlanarPose:
    """How the planar anatomy frame lies in the CCS's x-y plane (1:1):
    ``anatomy = mirror?(R(rotation) @ xy_ccs + translation)`` (mm, rad; the mirror
    flips y), as :class:`fluidrod.anatomy.wallfit.WallFit` records it."""

    rotation: float
    translation: tuple[float, float]
    mirrored: bool

    def to_ccs_xy(self, points: ArrayLike) -> FloatArray:
        """Anatomy-frame points (…, 2) at 1:1 (mm) in the CCS's x-y (mm)."""
        p = np.array(points, dtype=float)
        if self.mirrored:
            p[..., 1] = -p[..., 1]
        p = p - np.asarray(self.translation)
        c, s = math.cos(self.rotation), math.sin(self.rotation)
        return np.stack([c * p[..., 0] + s * p[..., 1], -s * p[..., 0] + c * p[..., 1]], axis=-1)

    def direction_to_ccs(self, vectors: ArrayLike) -> FloatArray:
        """Anatomy-frame directions (…, 2) in the CCS's x-y."""
        return self.to_ccs_xy(vectors) - self.to_ccs_xy(np.zeros(2))

    def to_dict(self) -> dict:
        return {
            "rotation_rad": self.rotation,
            "translation_mm": list(self.translation),
            "mirrored": self.mirrored,
        }


@dataclass(frozen=True)
class InsertionPlane:
    """The carrier's bending plane in the CCS: through the stylet tip at ``height`` (z,
    mm at 1:1) and tilted by ``roll`` (rad) about the insertion trajectory (the stylet's
    axis; positive lifts the modiolar side)."""

    height: float
    roll: float = 0.0

    def to_dict(self) -> dict:
        return {"height_mm": self.height, "roll_deg": math.degrees(self.roll)}


def place_in_plane(
    points: ArrayLike,
    pose: PlanarPose,
    tip: ArrayLike,
    direction: float,
    plane: InsertionPlane,
) -> FloatArray:
    """Planar anatomy-frame points (…, 2) at 1:1 (mm) placed in the CCS (…, 3) (mm):
    rigidly, in the plane through the stylet ``tip`` (anatomy frame, mm) and the
    trajectory of angle ``direction`` (rad) at ``plane.height``, rolled about it."""
    p = np.asarray(points, dtype=float)
    t = np.asarray(tip, dtype=float)
    u = np.array([math.cos(direction), math.sin(direction)])
    w = np.array([-u[1], u[0]])
    along = (p - t) @ u
    across = (p - t) @ w
    tip_ccs = pose.to_ccs_xy(t)
    u_ccs = pose.direction_to_ccs(u)
    w_ccs = pose.direction_to_ccs(w)
    c, s = math.cos(plane.roll), math.sin(plane.roll)
    xy = tip_ccs + along[..., None] * u_ccs + (c * across)[..., None] * w_ccs
    z = plane.height + s * across
    return np.concatenate([xy, z[..., None]], axis=-1)


def lumen_from_surface(
    vertices: ArrayLike,
    faces: ArrayLike,
    *,
    mm_per_unit: float = 1.0,
    frame: CochlearFrame | None = None,
    what: str = "surface",
) -> Lumen:
    """A :class:`Lumen` from a closed surface in source units, checked
    (:func:`check_surface`; errors name ``what``); its CCS found (:func:`find_frame`)
    unless ``frame`` gives it."""
    v = np.asarray(vertices, dtype=float)
    f = np.asarray(faces, dtype=np.intp)
    check_surface(v, f, what)
    if frame is None:
        frame = find_frame(v, f, mm_per_unit)
    return Lumen.in_ccs(frame.to_ccs(v), f, frame)
