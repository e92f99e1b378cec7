r"""Calibration: FEM of a test cylinder and the effective modulus ``E(p)`` (docs/calibration.md).

A straight cylinder with a cylindrical cavity, closed at the distal end by a cap,
clamped at the proximal end, with the fibre embedded at ``h`` from the axis, under an
internal pressure that follows the deformed cavity walls and cap. The silicone is a
nearly incompressible Neo-Hooke solid (felupe ``NeoHooke`` with the mean-dilatation
``SolidBodyNearlyIncompressible``, hexahedra); the fibre is a line of stiff truss
elements (felupe ``TrussBody``) sharing the solid's nodes, so it is inextensible up to
its stiffness, which the result is shown not to depend on. The pressure is applied in
increments with Newton iterations (felupe ``Job``). From the deformed fibre the
curvature is fitted (a circle, away from the clamp and the cap, with its residual), and
the rod model is inverted for the effective modulus:

.. math:: E(p) = \frac{h\,p\,\pi r_i^2}{I_3\,\kappa(p)}

As ``p → 0``, ``E(p)`` must approach the small-strain Young's modulus ``3μ``.

felupe is an optional dependency (``pip install 'fluidrod[fem]'``), imported lazily.
Lengths in mm, pressures and moduli in MPa.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import time
from collections.abc import Callable, MutableMapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.errors import InputError
from fluidrod.model.geometry import pressure_moment, second_moment_of_area
from fluidrod.model.material import TabulatedModulus

__all__ = [
    "MESHES",
    "CalibrationResult",
    "TestCylinder",
    "calibrate",
    "cylinder_mesh",
    "effective_modulus",
    "fit_circle",
    "neo_hooke_tube_pressure",
]

log = logging.getLogger(__name__)
FloatArray = NDArray[np.float64]

#: Mesh densities: nodes around, element layers through the wall, along the axis.
MESHES = {
    "tiny": {"around": 16, "wall": 3, "axial": 16, "core": 2},
    "coarse": {"around": 24, "wall": 4, "axial": 32, "core": 2},
    "medium": {"around": 32, "wall": 6, "axial": 48, "core": 3},
    "fine": {"around": 48, "wall": 8, "axial": 72, "core": 4},
}


@dataclass(frozen=True)
class TestCylinder:
    """Geometry of the test cylinder (mm)."""

    length: float = 40.0
    outer_radius: float = 2.7
    cavity_radius: float = 0.95
    fibre_offset: float = 1.65
    cap_thickness: float = 2.0

    def __post_init__(self) -> None:
        if not (0 < self.cavity_radius < self.fibre_offset < self.outer_radius):
            raise InputError(
                "test cylinder: expected 0 < cavity_radius < fibre_offset < outer_radius"
            )
        if not (0 < self.cap_thickness < self.length / 2):
            raise InputError("test cylinder: expected 0 < cap_thickness < length/2")

    @property
    def second_moment(self) -> float:
        return float(
            second_moment_of_area(self.outer_radius, self.cavity_radius, self.fibre_offset)
        )


def fit_circle(points: ArrayLike) -> tuple[float, float]:
    """Curvature (1/mm) of the least-squares circle through planar points, and the RMS
    distance (mm) of the points from it.

    The circle is parametrised by its curvature ``k``, the tangent angle ``φ`` and the
    normal offset ``a`` of the point it passes nearest the points' centroid, with the
    signed distance of a point ``u`` (from that point; ``n`` the normal)
    ``d = (k|u|² − 2u·n) / (1 + √(1 − 2k u·n + k²|u|²))``, which stays well conditioned
    as ``k → 0`` (a centre-and-radius parametrisation does not: for the nearly straight
    fibre at low pressures its geometric fit stopped with the curvature off by 1e-5).
    Start: the chord's direction and the algebraic (Kåsa) curvature.
    """
    from scipy.optimize import least_squares

    p = np.asarray(points, dtype=float)
    centroid = p.mean(axis=0)
    q = p - centroid
    # the direction of the points' spread (their principal axis) and the Kåsa curvature
    _, _, vt = np.linalg.svd(q, full_matrices=False)
    phi0 = math.atan2(vt[0, 1], vt[0, 0])
    a = np.column_stack([2 * q[:, 0], 2 * q[:, 1], np.ones(len(q))])
    (cx, cy, c), *_ = np.linalg.lstsq(a, np.sum(q**2, axis=1), rcond=None)
    r0 = math.sqrt(max(c + cx**2 + cy**2, 1e-300))
    k0 = 1.0 / r0 if np.isfinite(r0) and r0 > 0 else 0.0
    # the sign: the centre lies on the left normal for k > 0
    if cx * -math.sin(phi0) + cy * math.cos(phi0) < 0:
        k0 = -k0

    def distance(x: FloatArray) -> FloatArray:
        offset, phi, k = x
        nx, ny = -math.sin(phi), math.cos(phi)
        ux = q[:, 0] - offset * nx
        uy = q[:, 1] - offset * ny
        un = ux * nx + uy * ny
        uu = ux * ux + uy * uy
        return (k * uu - 2.0 * un) / (
            1.0 + np.sqrt(np.maximum(1.0 - 2.0 * k * un + k * k * uu, 0.0))
        )

    sol = least_squares(distance, [0.0, phi0, k0], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    return abs(float(sol.x[2])), float(np.sqrt(np.mean(sol.fun**2)))


def _ogrid_section(cyl: TestCylinder, around: int, wall: int, core: int):
    """Quad mesh of the cross-section: annulus ri..ro (with a node ring at h) and the
    core disc of the cavity (an O-grid), as (points, annulus cells, core cells)."""
    if around % 8:
        raise InputError("mesh: nodes around must be a multiple of 8")
    ri, h, ro = cyl.cavity_radius, cyl.fibre_offset, cyl.outer_radius
    n_in = max(1, round(wall * (h - ri) / (ro - ri)))
    n_out = max(1, wall - n_in)
    radii = np.concatenate([np.linspace(ri, h, n_in + 1), np.linspace(h, ro, n_out + 1)[1:]])
    phi = 2 * np.pi * np.arange(around) / around
    points = [np.column_stack([r * np.cos(phi), r * np.sin(phi)]) for r in radii]
    # core: a square of half-width a with (q+1)^2 nodes whose perimeter nodes, walked
    # counter-clockwise from (a, 0), are ring 0 (as many as the rings have: 4q = around)
    q = around // 4
    a = 0.5 * ri / math.sqrt(2)
    step = 2 * a / q
    walk = [(a, 0.0)]
    for dx, dy, count in ((0, 1, q // 2), (-1, 0, q), (0, -1, q), (1, 0, q), (0, 1, q // 2 - 1)):
        for _ in range(count):
            x, y = walk[-1]
            walk.append((x + dx * step, y + dy * step))
    sq = np.array(walk)
    rings = [sq]
    for j in range(1, core):
        w = j / core
        rings.append((1 - w) * sq + w * points[0])
    ring_points = rings + points  # ring 0: square boundary ... last: outer surface
    all_pts = [np.vstack(ring_points)]
    nr = len(ring_points)

    def node(ring: int, i: int) -> int:
        return ring * around + (i % around)

    annulus: list[list[int]] = []
    transition: list[list[int]] = []
    for ring in range(nr - 1):
        for i in range(around):
            cell = [node(ring, i), node(ring + 1, i), node(ring + 1, i + 1), node(ring, i + 1)]
            (annulus if ring >= core else transition).append(cell)
    # square interior grid: nodes (q+1)^2, boundary ones mapped onto ring 0
    g = np.linspace(-a, a, q + 1)
    gx, gy = np.meshgrid(g, g, indexing="ij")
    offset = nr * around
    index = -np.ones((q + 1, q + 1), dtype=int)
    extra: list[tuple[float, float]] = []
    for ii in range(q + 1):
        for jj in range(q + 1):
            on_edge = ii in (0, q) or jj in (0, q)
            if on_edge:
                d = np.hypot(sq[:, 0] - gx[ii, jj], sq[:, 1] - gy[ii, jj])
                index[ii, jj] = int(np.argmin(d))
                if d.min() > 1e-9 * a:  # the perimeter walk must hit every edge node
                    raise RuntimeError("cylinder_mesh: core grid and ring 0 do not match")
            else:
                index[ii, jj] = offset + len(extra)
                extra.append((gx[ii, jj], gy[ii, jj]))
    if extra:
        all_pts.append(np.array(extra))
    square = []
    for ii in range(q):
        for jj in range(q):
            square.append(
                [index[ii, jj], index[ii + 1, jj], index[ii + 1, jj + 1], index[ii, jj + 1]]
            )
    pts2 = np.vstack(all_pts)
    return pts2, np.array(annulus), np.array(transition + square), radii


def cylinder_mesh(
    cyl: TestCylinder, density: str = "coarse", quadratic: bool = True, half: bool = False
):
    """Hexahedral mesh of the test cylinder (felupe ``Mesh``).

    With ``half``, only the half ``y >= 0`` on one side of the bending plane ``y = 0``
    (which holds the axis and the fibre): the same cells as the whole mesh there, none
    cut (the cross-section's nodes are symmetric about that plane and lie on it).

    Returns ``(mesh, fibre_nodes, cavity_mask)``: the fibre's node indices from base to
    tip along ``(h, 0, z)``, and a point mask of the cavity surface (walls and cap).
    """
    import felupe as fem

    if density not in MESHES:
        raise InputError(f"mesh: {density!r}; expected one of {', '.join(MESHES)}")
    m = MESHES[density]
    pts2, annulus, core, _ = _ogrid_section(cyl, m["around"], m["wall"], m["core"])
    hollow = cyl.length - cyl.cap_thickness
    n_hollow = m["axial"]
    n_cap = max(2, round(n_hollow * cyl.cap_thickness / hollow))
    ring = fem.Mesh(pts2, annulus, "quad")
    disc = fem.Mesh(pts2, np.vstack([annulus, core]), "quad")
    body = fem.mesh.expand(ring, n=n_hollow + 1, z=hollow)
    cap = fem.mesh.expand(disc, n=n_cap + 1, z=cyl.cap_thickness)
    cap = fem.mesh.translate(cap, move=hollow, axis=2)
    mesh = fem.mesh.concatenate([body, cap])
    mesh = fem.mesh.merge_duplicate_points(mesh, decimals=9)
    if half:
        y_centre = mesh.points[mesh.cells, 1].mean(axis=1)
        mesh = fem.Mesh(mesh.points, mesh.cells[y_centre > 0], "hexahedron")
    used = np.unique(mesh.cells)
    remap = -np.ones(len(mesh.points), dtype=int)
    remap[used] = np.arange(len(used))
    mesh = fem.Mesh(mesh.points[used], remap[mesh.cells], "hexahedron")
    if quadratic:
        # 20-node hexahedra: linear ones lock in bending at these aspect ratios
        mesh = fem.mesh.add_midpoints_edges(mesh)
    x, y, z = mesh.points.T
    r = np.hypot(x, y)
    tol = 1e-6 * cyl.outer_radius
    on_fibre = (np.abs(x - cyl.fibre_offset) < tol) & (np.abs(y) < tol)
    fibre = np.nonzero(on_fibre)[0]
    fibre = fibre[np.argsort(z[fibre])]
    # edge midpoints of the polygonal cavity lie on chords, inside ri by the sagitta
    chord = cyl.cavity_radius * math.cos(math.pi / m["around"]) - tol
    on_wall = (r >= chord) & (r <= cyl.cavity_radius + tol) & (z <= hollow + tol)
    cavity = on_wall | ((np.abs(z - hollow) < tol) & (r <= cyl.cavity_radius + tol))
    return mesh, fibre, cavity


@dataclass(frozen=True)
class CalibrationResult:
    """FEM curvature and effective modulus against pressure (MPa, 1/mm, mm)."""

    pressures: FloatArray
    curvature: FloatArray
    fit_residual: FloatArray
    effective_modulus: FloatArray
    analytical_curvature: FloatArray
    cavity_radius_change: FloatArray
    newton_iterations: tuple[int, ...]
    dofs: int
    wall_time: float
    mesh: str
    shear_modulus: float
    cylinder: TestCylinder
    fibre_stiffness: float
    #: deformed fibre (mm) per pressure, shape (pressures, nodes, 3), base to tip
    fibre: FloatArray = field(default_factory=lambda: np.zeros((0, 0, 3)))
    #: per pressure, the negative eigenvalues of the last Newton tangent (PARDISO's
    #: inertia; None where it is not known: without the ``fast`` extra or for an
    #: unsymmetric tangent). More than 0: the equilibrium found is unstable.
    negative_eigenvalues: tuple[int | None, ...] = ()
    #: whether the half model was solved (symmetry about the bending plane; ``dofs`` are
    #: then the half's, and the eigenvalues those of the symmetric modes)
    symmetry: bool = False

    @property
    def unstable_pressures(self) -> FloatArray:
        """Pressures (MPa) whose equilibrium has a tangent with negative eigenvalues."""
        n = [v or 0 for v in self.negative_eigenvalues]
        return self.pressures[: len(n)][np.array(n, dtype=int) > 0]

    @property
    def youngs_modulus(self) -> float:
        return 3.0 * self.shear_modulus

    def material(self) -> TabulatedModulus:
        """``E(p)`` as a material for the rod model; ``E(0)`` is the small-strain modulus."""
        p = np.concatenate([[0.0], self.pressures[self.pressures > 0]])
        e = np.concatenate([[self.youngs_modulus], self.effective_modulus[self.pressures > 0]])
        return TabulatedModulus(p, e, name=f"FEM E(p), {self.mesh} mesh")

    def to_dict(self) -> dict:
        return {
            "pressure_bar": (self.pressures * 10).tolist(),
            "curvature_per_mm": self.curvature.tolist(),
            "curvature_fit_rms_mm": self.fit_residual.tolist(),
            "effective_modulus_MPa": self.effective_modulus.tolist(),
            "analytical_curvature_per_mm": self.analytical_curvature.tolist(),
            "model_error_percent": (
                100 * (self.analytical_curvature / self.curvature - 1)
            ).tolist(),
            "cavity_radius_change_mm": self.cavity_radius_change.tolist(),
            "newton_iterations": list(self.newton_iterations),
            "negative_eigenvalues": list(self.negative_eigenvalues),
            "dofs": self.dofs,
            "model": "half (symmetric about the bending plane)" if self.symmetry else "whole",
            "wall_time_s": self.wall_time,
            "mesh": self.mesh,
            "shear_modulus_MPa": self.shear_modulus,
            "small_strain_youngs_modulus_MPa": self.youngs_modulus,
            "cylinder_mm": asdict(self.cylinder),
            "fibre_axial_stiffness_N": self.fibre_stiffness,
        }


def neo_hooke_tube_pressure(
    inner_stretch: ArrayLike, shear_modulus: float, cavity_radius: float, outer_radius: float
) -> FloatArray:
    r"""Pressure (MPa) that inflates a thick incompressible Neo-Hooke tube (plane strain) to
    the hoop stretch ``inner_stretch`` of its cavity.

    With :math:`r^2 - a^2 = R^2 - A^2` (incompressibility) and
    :math:`\sigma_\theta - \sigma_r = \mu(\lambda^2 - \lambda^{-2})`,
    :math:`p = \int_a^b (\sigma_\theta - \sigma_r)\,dr/r`. It rises monotonically to
    the limit :math:`\mu \ln(B/A)` as the stretch grows without bound: beyond it the
    tube balloons (2.88 bar for the paper's section with :math:`\mu = E/3`).
    """
    from scipy.integrate import quad

    lam = np.atleast_1d(np.asarray(inner_stretch, dtype=float))
    a0, b0, mu = cavity_radius, outer_radius, shear_modulus
    out = []
    for la in lam:
        a = la * a0
        b = math.sqrt(a * a - a0 * a0 + b0 * b0)

        def integrand(r: float, a: float = a) -> float:
            big = r * r - a * a + a0 * a0
            return mu * (r * r / big - big / (r * r)) / r

        out.append(quad(integrand, a, b, epsabs=0, epsrel=1e-12)[0])
    return np.array(out)


def effective_modulus(cyl: TestCylinder, pressures: ArrayLike, curvature: ArrayLike) -> FloatArray:
    """Invert the rod model for a straight test cylinder: ``E = h p π ri² / (I3 κ)`` (MPa)."""
    p = np.asarray(pressures, dtype=float)
    k = np.asarray(curvature, dtype=float)
    return pressure_moment(p, cyl.cavity_radius, cyl.fibre_offset) / (cyl.second_moment * k)


def _isochoric_yeoh(fem, c10: float, c20: float, c30: float):
    r"""felupe material: the isochoric Yeoh law in closed form.

    ``W = C10 (Ī1 − 3) + C20 (Ī1 − 3)² + C30 (Ī1 − 3)³`` with ``Ī1 = J^(-2/3) tr C``.
    Its stress is felupe's Neo-Hooke stress with ``μ = 2 ∂W/∂Ī1`` at each quadrature point,
    its tangent Neo-Hooke's with that ``μ`` plus ``∂²W/∂Ī1² (∂Ī1/∂F ⊗ ∂Ī1/∂F)``, where
    ``∂Ī1/∂F = 2 J^(-2/3) (F − tr C / 3 F^(-T))``. 1.6 times faster (stress and tangent at
    28,000 points) than the same law by automatic differentiation (felupe
    ``Hyperelastic``, tensortrax), which the tests compare it with.
    """
    from felupe.math import ddot, det, dya, inv, transpose

    def invariant(f):
        j = det(f)
        jm23 = j ** (-2.0 / 3.0)
        trc = ddot(f, f)
        d_i1 = 2.0 * jm23 * (f - trc / 3.0 * transpose(inv(f, j)))
        return jm23 * trc - 3.0, d_i1

    def neo_hooke(mu):
        # one call over all cells: its shear modulus differs from point to point
        material = fem.NeoHooke(mu=mu)
        material.chunksize = None
        return material

    def stress(x, **kwargs):
        f, statevars = x[0], x[-1]
        d, _ = invariant(f)
        w1 = c10 + 2.0 * c20 * d + 3.0 * c30 * d**2
        return [neo_hooke(2.0 * w1).gradient([f, statevars])[0], statevars]

    def elasticity(x, **kwargs):
        f, statevars = x[0], x[-1]
        d, d_i1 = invariant(f)
        w1 = c10 + 2.0 * c20 * d + 3.0 * c30 * d**2
        w11 = 2.0 * c20 + 6.0 * c30 * d
        tangent = neo_hooke(2.0 * w1).hessian([f, statevars])[0]
        return [tangent + w11 * dya(d_i1, d_i1)]

    return fem.Material(stress, elasticity)


def _umat(fem, law: tuple[str, dict[str, float]] | None, shear_modulus: float):
    """felupe's material for the silicone's isochoric part."""
    if law is None:
        return fem.NeoHooke(mu=shear_modulus)
    name, params = law
    try:
        if name == "mooney-rivlin":
            return fem.Hyperelastic(fem.mooney_rivlin, C10=params["C10"], C01=params["C01"])
        if name == "yeoh":
            return _isochoric_yeoh(fem, params["C10"], params["C20"], params["C30"])
        if name == "ogden":
            return fem.Hyperelastic(
                fem.ogden,
                mu=[params["mu1"], params["mu2"]],
                alpha=[params["alpha1"], params["alpha2"]],
            )
        if name == "neo-hooke":
            return fem.NeoHooke(mu=params["mu"])
    except KeyError as exc:
        raise InputError(f"law: {name} needs the parameter {exc.args[0]}") from None
    except ImportError:
        raise InputError(
            "this law needs felupe's tensortrax backend: pip install tensortrax"
        ) from None
    raise InputError(f"law: {name!r}; expected neo-hooke, mooney-rivlin, yeoh or ogden")


class _SymmetricPardiso:
    """Direct solves of the FEM's tangent with MKL PARDISO (optional ``pypardiso``).

    The tangent of the hyperelastic solid, the truss and the follower pressure on a
    cavity whose rim is clamped is symmetric (the pressure load is then conservative),
    so only its upper triangle is factorised (real symmetric indefinite). Every matrix is
    checked: a load that is conservative at one state need not be at the next (the
    cap-only pressure, whose edge is free, is symmetric at 0 bar only); an unsymmetric
    one goes to the general solver. The check compares ``xᵀAy`` with ``yᵀAx`` for two
    fixed pairs of random vectors (their difference is ``2 xᵀSy`` with ``S`` the
    skew part, of typical size ``‖S‖_F``; flagged above 1e-11 ``‖A‖_F``, where the
    round-off is about 1e-15 and the cap-only load's skew part 2.5e-8): two sparse
    products instead of forming ``A − Aᵀ``. A skew part that small matters: factorised
    by its upper triangle, the cap-only tangent lets Newton diverge.

    The fill-reducing ordering (0.65 s of a 1.7 s solve at 49,011 unknowns) is computed
    once per sparsity pattern. SciPy drops entries that sum to exactly zero, so the
    pattern of the assembled tangent changes from iteration to iteration; each matrix is
    therefore placed on a master pattern (the union of the patterns seen), which is
    re-ordered only when it grows (benchmarks/calibration.md).
    """

    def __init__(self, general: Callable) -> None:
        from pypardiso import PyPardisoSolver

        self._pardiso = PyPardisoSolver(mtype=-2)
        self._general = general
        self._probes: FloatArray = np.zeros((0, 0))
        self._master: Any = None  # the upper triangle's master pattern (CSR)
        self._master_keys: NDArray[np.int64] = np.zeros(0, dtype=np.int64)
        self._ordered = None  # the master pattern PARDISO's ordering belongs to
        #: symbolic factorisations (orderings) done
        self.orderings = 0
        #: negative eigenvalues of the last matrix (its inertia, from the symmetric
        #: indefinite factorisation); None after a general solve
        self.negative_eigenvalues: int | None = None

    def __call__(self, matrix, rhs):
        import scipy.sparse as sp

        a = sp.csr_matrix(matrix)
        if not (np.isfinite(a.data).all() and np.isfinite(rhs).all()):
            # PARDISO crashes on non-finite input; a failed Newton iteration is recoverable
            raise FloatingPointError("non-finite tangent or residual")
        if not self._is_symmetric(a):
            self.negative_eigenvalues = None
            return self._general(a, rhs)
        upper = self._on_master(sp.triu(a, format="csr"))
        b = np.asfortranarray(np.asarray(rhs, dtype=float).reshape(a.shape[0], -1))
        if self._ordered is not self._master:
            self._pardiso.set_phase(11)  # ordering and symbolic factorisation
            self._pardiso._call_pardiso(upper, b)
            self._ordered = self._master
            self.orderings += 1
        self._pardiso.set_phase(23)  # numerical factorisation and solve
        x = self._pardiso._call_pardiso(upper, b)
        self.negative_eigenvalues = int(self._pardiso.iparm[22])
        return x.reshape(np.shape(rhs))

    def _is_symmetric(self, a) -> bool:
        n = a.shape[0]
        if self._probes.shape != (4, n):
            self._probes = np.random.default_rng(20261213).standard_normal((4, n))
        scale = float(np.linalg.norm(a.data)) or 1.0
        for x, y in (self._probes[:2], self._probes[2:]):
            skew = float(x @ (a @ y) - y @ (a @ x))
            if abs(skew) > 1e-11 * scale:
                return False
        return True

    def _on_master(self, upper):
        """``upper`` with its values on the master pattern (grown if need be)."""
        import scipy.sparse as sp

        upper.sort_indices()
        keys = _pattern_keys(upper)
        pos = np.searchsorted(self._master_keys, keys)
        inside = pos < len(self._master_keys)
        if not (inside.all() and np.array_equal(self._master_keys[pos], keys)):
            ones = sp.csr_matrix((np.ones(upper.nnz), upper.indices, upper.indptr), upper.shape)
            # the union of both patterns (positive values: no entry sums to 0)
            grown = ones if self._master is None else abs(self._master) + ones
            grown.sort_indices()
            self._master = grown
            self._master_keys = _pattern_keys(grown)
            pos = np.searchsorted(self._master_keys, keys)
        data = np.zeros(len(self._master_keys))
        data[pos] = upper.data
        return sp.csr_matrix((data, self._master.indices, self._master.indptr), shape=upper.shape)

    def release(self) -> None:
        self._pardiso.free_memory(everything=True)


def _pattern_keys(matrix) -> NDArray[np.int64]:
    """``row · n + column`` of each stored entry of a CSR matrix with sorted indices
    (increasing)."""
    n = matrix.shape[0]
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(matrix.indptr))
    return rows * n + matrix.indices


def _predicted_pressure(fem, boundary_field, enabled: bool):
    """The follower pressure on the cavity, and a felupe plugin that makes the first
    Newton iteration of each increment an Euler predictor.

    felupe's first tangent of an increment pairs the solid's stiffness at the last
    converged state with the load stiffness of the *new* pressure. At a state whose wall
    stresses belong to the old pressure, that tangent is indefinite once the increment is
    large (the follower pressure's destabilising part is no longer balanced by the wall
    tension it causes: PARDISO counts 3 negative eigenvalues at 0 -> 0.5 bar on the tiny
    mesh), and the first update is far off. The plugin assembles that first tangent with
    the last converged pressure instead (the tangent of the equilibrium path), and every
    later one with the new pressure (Newton's tangent). It also counts every Newton
    iteration: those of failed attempts and of the increments felupe's cutback inserts
    included (felupe reports only the last increment's).
    """

    pressure_base: Any = fem.SolidBodyPressure
    plugin_base: Any = fem.Plugin

    class Pressure(pressure_base):
        matrix_pressure: float | None = None

        def _matrix(self, field=None, pressure=None, parallel=False, resize=None):
            if self.matrix_pressure is None:
                return super()._matrix(field, pressure, parallel, resize)
            current = self.results.pressure
            try:
                return super()._matrix(field, self.matrix_pressure, parallel, resize)
            finally:
                self.results.pressure = current

    class Predictor(plugin_base):
        def __init__(self, load: Pressure, enabled: bool) -> None:
            self.load = load
            self.enabled = enabled
            self.converged = 0.0
            #: Newton iterations since the last reset, failed attempts included
            self.iterations = 0

        def before_newton(self, context, state):
            if self.enabled:
                self.load.matrix_pressure = self.converged

        def before_linear_solve(self, context, state):
            # the first tangent is assembled: Newton's own from now on
            self.load.matrix_pressure = None

        def after_iteration(self, context, state):
            self.iterations += 1

        def after_newton(self, context, state):
            if state.success:
                self.converged = self.load.results.pressure

    load = Pressure(boundary_field)
    return load, Predictor(load, enabled)


def _cache_key(payload: dict) -> str:
    return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]


def calibrate(
    pressures: Sequence[float],
    *,
    shear_modulus: float = 0.826 / 3,
    bulk_ratio: float = 1000.0,
    cylinder: TestCylinder | None = None,
    mesh: str = "coarse",
    fibre_stiffness: float | None = None,
    cache: MutableMapping[str, dict] | None = None,
    progress: Callable[[str], None] | None = None,
    max_step: float = 0.05,
    verbose: int = 0,
    load: str = "walls-and-cap",
    law: tuple[str, dict[str, float]] | None = None,
    quadrature: str = "full",
    parallel: bool = False,
    fibre: str = "truss",
    strip_stiffness: float = 100.0,
    tolerance: float = 1e-6,
    path_predictor: bool = True,
    symmetry: bool = True,
) -> CalibrationResult:
    """Run the test-cylinder FEM at ``pressures`` (MPa) and derive ``E(p)``.

    Parameters
    ----------
    shear_modulus
        Neo-Hooke ``μ`` (MPa); default the paper's ``E = 0.826 MPa`` over 3.
    bulk_ratio
        Bulk over shear modulus (nearly incompressible: 1000 gives ν = 0.4995).
    fibre_stiffness
        Axial stiffness ``E_f A_f`` of the fibre (N); default 10³ times the silicone's
        ``3μ`` times the cross-section area (effectively inextensible).
    cache
        If given, results are looked up and stored there by a hash of all inputs (a
        dict, or a folder of JSON files: :class:`fluidrod.io.cache.JsonCache`).
    progress
        Called with a line per requested pressure.
    max_step
        Largest pressure increment (MPa); more increments are inserted as needed.
    load
        ``"walls-and-cap"`` (docs/calibration.md: the follower pressure on the whole cavity) or
        ``"cap"`` (only on the end cap: the load the rod model assumes).
    law
        A strain-stiffening law for the silicone as ``(model, parameters)`` with model
        ``"mooney-rivlin"`` (C10, C01), ``"yeoh"`` (C10, C20, C30) or ``"ogden"``
        (mu1, alpha1, mu2, alpha2), e.g. from :func:`fluidrod.calibration.hyperelastic.fit_material`;
        it replaces Neo-Hooke ``shear_modulus``, which is then the law's small-strain
        ``μ`` (isochoric; Yeoh in closed form, Mooney–Rivlin and Ogden by felupe
        ``Hyperelastic``, which needs the ``tensortrax`` package).
    quadrature
        ``"full"`` (3×3×3 Gauss points per 20-node hexahedron) or ``"reduced"``
        (2×2×2, as in the usual reduced-integration quadratic brick: 3.4 times fewer
        points; the difference it makes is in docs/calibration.md).
    parallel
        Assemble on all cores (felupe's threaded assembly).
    fibre
        ``"truss"`` (default: truss elements through the nodes at ``h``, inextensible
        without bending stiffness of their own, as the rod model assumes) or
        ``"strip"`` (the hexahedra that touch the fibre line made of a Neo-Hooke
        material ``strip_stiffness`` times stiffer than the silicone's small-strain
        modulus; its width is the mesh's: docs/calibration.md compares the two).
    tolerance
        Newton's convergence test: the out-of-balance forces relative to the reactions
        (felupe's test), or a displacement update below ``tolerance / 100`` of the
        cylinder's length (the stiff fibre puts a round-off floor under the forces).
    path_predictor
        Start each increment with the tangent of the equilibrium path (the load
        stiffness of the last converged pressure) rather than felupe's first tangent,
        which is indefinite for large increments: the same solution in fewer Newton
        iterations (docs/calibration.md).
    symmetry
        Solve the half ``y >= 0`` of the cylinder (the same cells as the whole mesh
        there), with the normal displacement held on the bending plane ``y = 0`` and half
        the fibre's stiffness (the fibre lies in that plane): geometry, clamp and load are
        symmetric about it, so the symmetric equilibrium is found with about half the
        unknowns. It is the whole model's solution (tested: the same curvature to
        Newton's tolerance) unless that bifurcates into an unsymmetric one; the
        negative eigenvalues reported are then those of the symmetric modes (the whole
        model's equilibria on the coarse mesh are stable at 0-6 bar:
        docs/calibration.md). ``False`` solves the whole cylinder.
    """
    cyl = cylinder or TestCylinder()
    p = np.asarray(pressures, dtype=float)
    if p.ndim != 1 or p.size == 0 or np.any(p <= 0) or np.any(np.diff(p) <= 0):
        raise InputError("pressures: expected increasing positive pressures")
    if law is not None:
        from fluidrod.calibration.hyperelastic import law_shear_modulus

        shear_modulus = law_shear_modulus(*law)
    if not shear_modulus > 0:
        raise InputError("shear_modulus: expected > 0")
    if fibre_stiffness is not None and not fibre_stiffness > 0:
        raise InputError(f"fibre_stiffness: {fibre_stiffness!r} N; expected > 0")
    if not tolerance > 0:
        raise InputError(f"tolerance: {tolerance!r}; expected > 0")
    area = math.pi * (cyl.outer_radius**2 - cyl.cavity_radius**2)
    ef_af = fibre_stiffness if fibre_stiffness is not None else 1e3 * 3 * shear_modulus * area
    key = _cache_key(
        {
            "p": p.tolist(),
            "mu": shear_modulus,
            "k": bulk_ratio,
            "cyl": asdict(cyl),
            "mesh": mesh,
            "fibre": ef_af,
            "load": load,
            "law": None if law is None else [law[0], dict(sorted(law[1].items()))],
            "max_step": max_step,
            "quadrature": quadrature,
            "tolerance": tolerance,
            "fibre_model": fibre if fibre == "truss" else [fibre, strip_stiffness],
            "path_predictor": path_predictor,
            "symmetry": symmetry,
            "v": 3,
        }
    )
    if cache is not None and key in cache:
        d = cache[key]
        return CalibrationResult(
            pressures=np.array(d["pressures"]),
            curvature=np.array(d["curvature"]),
            fit_residual=np.array(d["fit_residual"]),
            effective_modulus=np.array(d["effective_modulus"]),
            analytical_curvature=np.array(d["analytical_curvature"]),
            cavity_radius_change=np.array(d["cavity_radius_change"]),
            newton_iterations=tuple(d["newton_iterations"]),
            negative_eigenvalues=tuple(d.get("negative_eigenvalues", ())),
            dofs=d["dofs"],
            wall_time=d["wall_time"],
            mesh=mesh,
            shear_modulus=shear_modulus,
            cylinder=cyl,
            fibre_stiffness=ef_af,
            fibre=np.array(d.get("fibre", np.zeros((0, 0, 3)))),
            symmetry=symmetry,
        )
    try:
        import felupe as fem
    except ImportError:
        raise InputError("calibration needs felupe: pip install 'fluidrod[fem]'") from None
    t0 = time.perf_counter()
    if fibre not in ("truss", "strip"):
        raise InputError(f"fibre: {fibre!r}; expected 'truss' or 'strip'")
    if not strip_stiffness > 1:
        raise InputError("strip_stiffness: expected > 1 (times the silicone's modulus)")
    mesh_, fibre_nodes, cavity = cylinder_mesh(cyl, mesh, half=symmetry)
    # the half model's fibre is half of the whole one's (it lies in the plane of symmetry)
    fibre_share = 0.5 if symmetry else 1.0
    if quadrature not in ("full", "reduced"):
        raise InputError(f"quadrature: {quadrature!r}; expected 'full' or 'reduced'")
    order = 2 if quadrature == "full" else 1
    region = fem.RegionQuadraticHexahedron(mesh_, quadrature=fem.GaussLegendre(order, 3))
    field = fem.FieldContainer([fem.Field(region, dim=3)])
    umat = _umat(fem, law, shear_modulus)
    solid = fem.SolidBodyNearlyIncompressible(umat, field, bulk=bulk_ratio * shear_modulus)
    if fibre == "truss":
        line = fem.Mesh(mesh_.points, np.column_stack([fibre_nodes[:-1], fibre_nodes[1:]]), "line")
        truss_region = fem.RegionTruss(line)
        truss_field = fem.FieldContainer([fem.Field(truss_region, dim=3)])
        truss = fem.TrussBody(fem.LinearElastic1D(E=fibre_share * ef_af), truss_field, area=1.0)
        bodies = [solid, truss]
    else:
        # the silicone everywhere, and on the hexahedra that touch the fibre line an
        # extra isochoric Neo-Hooke part that makes them strip_stiffness times as stiff
        # (the first body spans every node, so that all of them are unknowns)
        strip = np.isin(mesh_.cells, fibre_nodes).any(axis=1)
        part = fem.Mesh(mesh_.points, mesh_.cells[strip], mesh_.cell_type)
        part_region = fem.RegionQuadraticHexahedron(part, quadrature=fem.GaussLegendre(order, 3))
        part_field = fem.FieldContainer([fem.Field(part_region, dim=3)])
        extra = fem.NeoHooke(mu=(strip_stiffness - 1.0) * shear_modulus)
        bodies = [solid, fem.SolidBody(extra, part_field)]
    if load not in ("walls-and-cap", "cap"):
        raise InputError(f"load: {load!r}; expected 'walls-and-cap' or 'cap'")
    loaded = cavity
    if load == "cap":
        loaded = cavity & np.isclose(mesh_.points[:, 2], cyl.length - cyl.cap_thickness)
    boundary_region = fem.RegionQuadraticHexahedronBoundary(mesh_, mask=loaded)
    boundary_field = fem.FieldContainer([fem.Field(boundary_region, dim=3)])
    pressure_load, predictor = _predicted_pressure(fem, boundary_field, path_predictor)
    z = mesh_.points[:, 2]
    boundaries = {"clamp": fem.Boundary(field[0], mask=np.isclose(z, 0.0))}
    if symmetry:  # no displacement normal to the plane of symmetry (y = 0)
        plane = np.isclose(mesh_.points[:, 1], 0.0)
        boundaries["symmetry"] = fem.Boundary(field[0], mask=plane, skip=(1, 0, 1))
    iterations: list[int] = []
    negative: list[int | None] = []
    curv, resid, dr = [], [], []
    shapes: list[FloatArray] = []
    hollow = cyl.length - cyl.cap_thickness
    x0 = mesh_.points
    inner_ring = np.nonzero(
        cavity
        & (z > 0.4 * hollow)
        & (z < 0.6 * hollow)
        & (np.abs(np.hypot(x0[:, 0], x0[:, 1]) - cyl.cavity_radius) < 1e-9)
    )[0]

    # increments: the requested pressures, with extra ones so no increment exceeds max_step
    ramp = [0.0]
    for target in p:
        n = max(1, math.ceil((target - ramp[-1]) / max_step))
        ramp += list(np.linspace(ramp[-1], target, n + 1)[1:])
    # the ramp starts with the unloaded state, so that felupe's cutback knows where the
    # first increment starts and can subdivide it too
    ramp_arr = np.array(ramp)
    wanted = {int(np.argmin(np.abs(ramp_arr - target))) for target in p}

    def record(stepnumber: int, substepnumber: int, substep: object) -> None:
        if substepnumber not in wanted:
            return
        iterations.append(predictor.iterations)
        predictor.iterations = 0
        negative.append(getattr(solver, "negative_eigenvalues", None))
        u = field[0].values
        deformed = x0 + u
        f = deformed[fibre_nodes]
        zf = x0[fibre_nodes, 2]
        keep = (zf > 0.2 * hollow) & (zf < 0.8 * hollow)
        k, r = fit_circle(f[keep][:, [2, 0]])
        curv.append(k)
        resid.append(r)
        shapes.append(f.copy())
        ring = deformed[inner_ring]
        if symmetry:  # the ring's other half: the mirror images of the points off the plane
            off = ring[np.abs(x0[inner_ring, 1]) > 1e-9]
            ring = np.vstack([ring, off * np.array([1.0, -1.0, 1.0])])
        centre = ring.mean(axis=0)
        dr.append(float(np.mean(np.hypot(*(ring[:, :2] - centre[:2]).T)) - cyl.cavity_radius))
        if progress is not None:
            unstable = f", UNSTABLE ({negative[-1]} negative eigenvalues)" if negative[-1] else ""
            progress(
                f"  p = {p[len(curv) - 1] * 10:.3g} bar: {iterations[-1]} Newton iterations, "
                f"curvature {k:.5g} 1/mm{unstable}"
            )

    step = fem.Step(
        items=[*bodies, pressure_load], ramp={pressure_load: ramp_arr}, boundaries=boundaries
    )
    # a failed increment is retried in halves (felupe's cutback), up to 2^-8 of it, and the
    # increment doubles again after each converged one
    job = fem.Job(
        steps=[step],
        plugins=[
            fem.CutbackPlugin(factor=0.5, max_cutbacks=8, growth=2.0),
            predictor,
            lambda context, state: record(state.stepnumber, state.substepnumber, context.substep),
        ],
    )

    from felupe.tools._newton import check as felupe_check

    def converged(dx, x, f, xtol, ftol, *args, **kwargs):
        # felupe's test on the residual relative to the reactions; the stiff fibre puts a
        # round-off floor under the residual, so a small displacement update also counts
        # (the further arguments are passed on as felupe gives them: its signature grew
        # ``atol`` and ``reference`` in place of ``eps`` in felupe 12)
        xnorm, fnorm, ok = felupe_check(dx, x, f, xtol, ftol, *args, **kwargs)
        return xnorm, fnorm, ok or xnorm < 1e-2 * tolerance * cyl.length

    solver: Callable
    try:  # a faster sparse solver when the optional extra is installed
        from pypardiso import spsolve

        solver = _SymmetricPardiso(general=spsolve)
    except ImportError:
        from scipy.sparse.linalg import spsolve as scipy_spsolve

        solver = scipy_spsolve
    try:
        job.evaluate(
            tol=tolerance, parallel=parallel, check=converged, verbose=verbose, solver=solver
        )
    finally:
        if isinstance(solver, _SymmetricPardiso):
            solver.release()
    wall = time.perf_counter() - t0
    unstable = [f"{pi * 10:g}" for pi, n in zip(p, negative, strict=True) if n]
    if unstable:
        log.warning(
            "the equilibria at %s bar are unstable (negative eigenvalues of the tangent)%s",
            ", ".join(unstable),
            "; with reduced quadrature these are the 20-node brick's spurious (hourglass) "
            "modes under large stress: use quadrature='full'"
            if quadrature == "reduced"
            else "",
        )
    kappa = np.array(curv)
    e = effective_modulus(cyl, p, kappa)
    analytical = pressure_moment(p, cyl.cavity_radius, cyl.fibre_offset) / (
        3 * shear_modulus * cyl.second_moment
    )
    result = CalibrationResult(
        pressures=p,
        curvature=kappa,
        fit_residual=np.array(resid),
        effective_modulus=e,
        analytical_curvature=analytical,
        cavity_radius_change=np.array(dr),
        newton_iterations=tuple(iterations),
        negative_eigenvalues=tuple(negative),
        dofs=int(field[0].values.size),
        wall_time=wall,
        mesh=mesh,
        shear_modulus=shear_modulus,
        cylinder=cyl,
        fibre_stiffness=ef_af,
        fibre=np.array(shapes),
        symmetry=symmetry,
    )
    if cache is not None:
        cache[key] = {
            "pressures": p.tolist(),
            "curvature": kappa.tolist(),
            "fit_residual": resid,
            "effective_modulus": e.tolist(),
            "analytical_curvature": analytical.tolist(),
            "cavity_radius_change": dr,
            "newton_iterations": iterations,
            "negative_eigenvalues": negative,
            "dofs": result.dofs,
            "wall_time": wall,
            "fibre": result.fibre.tolist(),
        }
    return result
