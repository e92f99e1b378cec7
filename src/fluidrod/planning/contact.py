r"""Contact of the carrier's free part with the walls: the forces when contact cannot be
avoided (docs/model.md, contact).

The free part is the rod of the model (docs/model.md, rod model): clamped at the stylet tip, its
pressure a constant bending moment about the fibre, i.e. a change of its natural
curvature. Without friction its equilibrium against rigid walls is the minimum of the
bending energy over the shapes whose outline stays inside the lumen,

.. math:: U = \tfrac12 \int_0^{L_f} E I_3 (\kappa - \kappa_{nat})^2\,ds, \qquad
          \kappa_{nat} = \kappa_0 + \sigma\,\frac{h\,p\,\pi r_i^2}{E I_3},
          \qquad d_w(Q_j) \ge 0,

and the contact forces are the Lagrange multipliers of the non-penetration constraints
``d_w(Q_j) >= 0`` (the signed distance of each outline point ``Q_j`` to each wall ``w``):
normal to the wall, ``>= 0``, zero where there is a gap.

Discretisation: the tangent angles at the free part's nodes (those of
:class:`fluidrod.model.rod.FreePart`, at the planner's resolution) are the unknowns, the clamp
angle fixed; each interval is a circular arc (the rod model's own rule, so that without
contact the shape is the contact-free model's to round-off) with bending stiffness
``E I3`` at its middle; the energy of an interval is ``B (Δθ - Δθ_nat)^2 / (2 Δs)``.
The constrained minimum is found by sequential quadratic programming with the energy's
exact Hessian (constant and tridiagonal, factorised once) and analytic gradients of
every constraint, each quadratic programme as Lawson and Hanson's least-distance
programme by scipy's NNLS (a primal active set where its linearised constraints cannot
all hold; three such rounds in a row: the walls leave the carrier no room); its
multipliers are the forces. Only outline points near a wall are constraints; after each step every
point is checked and any that comes near a wall joins them.

Limits (also in docs/model.md): planar, quasi-static, rigid walls, the carrier's section
rigid (the outline is the undeformed section's), frictionless equilibrium with the
friction of advancing the carrier bounded by Coulomb's law, ``mu * sum(N)`` (the capstan
effect of a carrier wrapped round the modiolus is larger).

Units: mm, N, MPa; forces in N at the model's scale. Geometrically similar carriers of
the same material at the same pressure have the same strains, so forces scale with the
square of the scale: at 1:1 a 9.5:1 model's forces are divided by 90.25.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.model.geometry import second_moment_of_area
from fluidrod.model.rod import FreePart
from fluidrod.numerics.curves import WallDistance
from fluidrod.planning.walls import WallTables, walls_key
from fluidrod.units import BAR, as_internal

__all__ = [
    "DEFAULT_FRICTION",
    "ContactEquilibrium",
    "ContactForce",
    "ContactWall",
    "anatomy_walls",
    "carrier_contact",
    "contact_equilibrium",
    "forces_at_scale",
]

FloatArray = NDArray[np.float64]

#: The largest turn (rad) of any angle in one step of the exact solve.
TRUST_ANGLE = 0.2

#: Friction coefficient of an electrode carrier on the cochlea's lining: Dohr et al.,
#: Appl. Sci. 11 (2021) 5162, measured mu = 0.24-0.59 on tissue-mimicking lining
#: depending on the speed; 0.3 within that range, towards slow insertion.
DEFAULT_FRICTION = 0.3
#: the largest Coulomb coefficient taken (rubber on rough steel stays below 2)
MAX_FRICTION = 2.0


def check_friction(friction: float, field: str = "friction") -> None:
    """Refuse a Coulomb coefficient that is not finite, negative or above
    :data:`MAX_FRICTION`."""
    if not (math.isfinite(friction) and 0.0 <= friction <= MAX_FRICTION):
        raise InputError(f"{field}: {friction!r}; expected a coefficient of 0-{MAX_FRICTION:g}")


@dataclass(frozen=True)
class ContactWall:
    """A wall the free part can touch: its name (``"inner"``, ``"outer"``) and its
    signed distance (positive on the lumen side), mm."""

    name: str
    distance: WallDistance


@dataclass(frozen=True)
class ContactForce:
    """One contact: where on the carrier, where in the plane, which wall, how much.

    Attributes
    ----------
    s : float
        Free coordinate of the carrier point (mm from the stylet tip).
    side : str
        ``"left"``, ``"right"`` or ``"tip"`` of the outline.
    point : tuple
        The carrier's outline point (mm).
    wall : str
    force : float
        Normal force on the carrier (N, at the model's scale).
    direction : tuple
        Unit vector of that force (into the lumen, away from the wall).
    """

    s: float
    side: str
    point: tuple[float, float]
    wall: str
    force: float
    direction: tuple[float, float]

    def to_dict(self, scale: float = 1.0) -> dict:
        return {
            "s_mm": self.s,
            "side": self.side,
            "x_mm": self.point[0],
            "y_mm": self.point[1],
            "wall": self.wall,
            "force_N": self.force,
            "force_at_1to1_mN": 1e3 * forces_at_scale(self.force, scale),
            "direction": list(self.direction),
        }


@dataclass(frozen=True, repr=False)
class ContactEquilibrium:
    """The free part in equilibrium against the walls at one pressure.

    Attributes
    ----------
    pressure : float
        MPa.
    free_length : float
        mm.
    s, x, y, theta : ndarray
        The fibre (mm, rad) at the free part's nodes.
    outline : ndarray
        The closed outline (M, 2) mm.
    contacts : tuple of ContactForce
        Every contact with a force (empty without contact).
    normal_force : float
        Sum of the normal forces (N); exactly 0 without contact.
    max_force : float
        The largest one (N).
    friction : float
        Coulomb's coefficient used for ``insertion_force``.
    insertion_force : float
        ``friction * normal_force`` (N): the extra axial force to advance the carrier.
    max_penetration : float
        Deepest outline point beyond a wall (mm, >= 0).
    penetration_tolerance : float
        What the solve must meet (mm).
    clamp_reaction : tuple
        The force of the stylet on the free part (N): the multipliers of the clamp.
    energy : float
        Bending energy ``U`` relative to the natural shape (N mm).
    scale : float
        Model scale of the carrier (for the forces at 1:1).
    iterations : int
        Solver iterations: penalty steps and SQP rounds (0 without contact).
    converged : bool
        The last SQP step turned no angle by more than 1e-9 rad. False when the rounds
        ran out first (the active point cycling between neighbouring outline points,
        which a discrete outline allows): the shape then meets the penetration
        tolerance, but the forces are known to ``force_spread`` only.
    force_spread : float
        Without convergence, the spread (max - min) of the total normal force over the
        last six rounds, relative to its mean; 0 when converged.
    """

    pressure: float
    free_length: float
    s: FloatArray = field(repr=False)
    x: FloatArray = field(repr=False)
    y: FloatArray = field(repr=False)
    theta: FloatArray = field(repr=False)
    outline: FloatArray = field(repr=False)
    contacts: tuple[ContactForce, ...]
    normal_force: float
    max_force: float
    friction: float
    insertion_force: float
    max_penetration: float
    penetration_tolerance: float
    clamp_reaction: tuple[float, float]
    energy: float
    scale: float = 1.0
    iterations: int = 0
    #: the active constraints (wall index x outline points + point index), for a warm start
    active_keys: tuple[int, ...] = field(default=(), repr=False)
    converged: bool = True
    force_spread: float = 0.0

    def __repr__(self) -> str:
        return (
            f"ContactEquilibrium({self.pressure * 10:.3g} bar, Lf = {self.free_length:.4g} mm, "
            f"{len(self.contacts)} contacts, total {self.normal_force:.4g} N, largest "
            f"{self.max_force:.4g} N)"
        )

    @property
    def tip(self) -> tuple[float, float]:
        return float(self.x[-1]), float(self.y[-1])

    def to_dict(self) -> dict:
        """JSON-ready (the keys of ``fluidrod contact --json``)."""
        to_1to1 = 1e3 / self.scale**2
        return {
            "pressure_bar": self.pressure * 10.0,
            "free_length_mm": self.free_length,
            "scale": self.scale,
            "normal_force_N": self.normal_force,
            "max_force_N": self.max_force,
            "friction": self.friction,
            "insertion_force_N": self.insertion_force,
            "normal_force_at_1to1_mN": self.normal_force * to_1to1,
            "max_force_at_1to1_mN": self.max_force * to_1to1,
            "insertion_force_at_1to1_mN": self.insertion_force * to_1to1,
            "max_penetration_mm": self.max_penetration,
            "penetration_tolerance_mm": self.penetration_tolerance,
            "clamp_reaction_N": list(self.clamp_reaction),
            "energy_Nmm": self.energy,
            "iterations": self.iterations,
            "converged": self.converged,
            "force_spread": self.force_spread,
            "tip_mm": list(self.tip),
            "contacts": [c.to_dict(self.scale) for c in self.contacts],
        }


def forces_at_scale(force: float, scale: float) -> float:
    r"""A force (N) of a model at scale ``scale`` brought to 1:1 (N): similar carriers of
    the same material at the same pressure have the same strains and stresses, so a
    force, a stress times an area, scales with the square of the length:
    :math:`F_{1:1} = F / \lambda^2`."""
    return force / scale**2


def anatomy_walls(
    anatomy: Anatomy, length: float, tables: WallTables | None = None
) -> list[ContactWall]:
    """The anatomy's walls for contact, extended straight back by ``length`` mm (as the
    planner's); kept in ``tables`` for the next call with the same walls and length
    (:class:`fluidrod.planning.walls.WallTables`)."""

    def build() -> tuple[ContactWall, ...]:
        walls = [ContactWall("inner", anatomy.inner_distance(extension=length))]
        if anatomy.outer is not None:
            walls.append(ContactWall("outer", anatomy.outer_distance(extension=length)))
        return tuple(walls)

    key = ("contact", walls_key(anatomy), float(length))
    return list((WallTables() if tables is None else tables).get(key, build))


def carrier_contact(
    design: Design,
    anatomy: Anatomy,
    free_length: float,
    pressure: float,
    *,
    offset: float | None = None,
    stylet_position: float = 0.0,
    friction: float = DEFAULT_FRICTION,
    tolerance: float = 3e-4,
    penetration_tolerance: float | None = None,
    max_pressure: float | None = None,
    tables: WallTables | None = None,
) -> ContactEquilibrium:
    """A carrier's free part of ``free_length`` (mm) at ``pressure`` (MPa) in equilibrium
    against the walls of ``anatomy`` (brought to the design's scale), clamped at the
    stylet tip as in the insertion plan (docs/model.md, insertion; ``offset`` default the design's,
    ``stylet_position`` along the inner wall, mm). ``tolerance`` sets the free part's
    resolution as the planner's does for pressures up to ``max_pressure`` (MPa; default
    the design pressure): the same nodes as the plan's step. ``tables`` keeps the walls
    for the next call (:class:`fluidrod.planning.walls.WallTables`)."""
    from fluidrod.model.rod import resolutions
    from fluidrod.planning.stylet import facing_walls, stylet_tip

    pressure = float(as_internal(pressure, "pressure", "pressure"))
    free_length = float(as_internal(free_length, "length", "free_length"))
    length = design.length
    if not 0 < free_length <= length * (1 + 1e-12):
        raise InputError(
            f"free_length: {free_length:g} mm; expected 0 < free length <= {length:g} mm"
        )
    free_length = min(free_length, length)
    anat = anatomy.at_scale(design.scale)
    a = design.target_offset if offset is None else float(as_internal(offset, "length", "offset"))
    if a is None:
        raise InputError(f"design {design.name!r} has no target_offset; give the offset")
    anat.check_offset(a)
    origin, direction = stylet_tip(anat, a, stylet_position)
    tables = WallTables() if tables is None else tables
    facing, _ = facing_walls(anat, a, stylet_position, length, tables)
    top = max(pressure, (design.design_pressure or 0.0) if max_pressure is None else max_pressure)
    intervals = resolutions(design.geometry, design.material, [0.0, top], [free_length], tolerance)
    part = FreePart.of_lengths(
        design.geometry, design.material, [free_length], intervals, origin, direction
    )[0]
    return contact_equilibrium(
        part,
        pressure,
        anatomy_walls(facing, length, tables),
        friction=friction,
        penetration_tolerance=penetration_tolerance,
        scale=design.scale,
    )


# --------------------------------------------------------------------------- the discrete rod
class _Chain:
    """The free part as a chain of circular arcs: outline and its derivatives."""

    def __init__(self, part: FreePart, pressure: float, tip_points: int) -> None:
        g = part.geometry
        self.s = part.s
        self.ds = np.diff(part.s)
        ratio = float(part.load_ratio(np.array([pressure]))[0])
        #: natural tangent angles at the nodes (rad), the clamp's first
        self.theta_nat = part.angle0 + ratio * part.angle_per_load
        self.origin = np.array(part.origin, dtype=float)
        self.radius = part.radius
        self.h = float(g.fibre_offset)
        self.sigma = float(g.fibre_side)
        self.tip_points = tip_points
        # bending stiffness of each interval at its middle (N mm^2); rigid parts stiff
        middle = 0.5 * (part.material_s[1:] + part.material_s[:-1])
        modulus = float(part.material.modulus(np.array([pressure]))[0])
        i3 = second_moment_of_area(g.radius(middle), g.cavity_radius, g.fibre_offset)
        stiffness = modulus * np.asarray(i3, dtype=float)
        stiffness = np.where(g.rigid_mask(middle), 1e6 * stiffness.max(), stiffness)
        self.weight = stiffness / self.ds  # U = 1/2 sum weight (Δθ - Δθ_nat)^2
        n = len(self.s)
        # each outline point: its node and its distance from the fibre along the normal
        d_left = self.radius - self.sigma * self.h
        d_right = -(self.radius + self.sigma * self.h)
        u = np.linspace(0.0, 1.0, tip_points + 2)[1:-1]
        self.point_node = np.concatenate(
            [np.arange(n), np.full(tip_points, n - 1), np.arange(n)[::-1]]
        )
        self.point_offset = np.concatenate(
            [d_left, d_left[-1] + u * (d_right[-1] - d_left[-1]), d_right[::-1]]
        )
        self.point_side = np.array(["left"] * n + ["tip"] * tip_points + ["right"] * n)
        #: before[m, j]: node j lies before node m (j < m), whose position it moves
        self.before = np.tri(n, n, -1, dtype=bool)

    # the unknowns: deviations of the free angles (nodes 1..N) from the natural ones and
    # the clamp's position; the clamp angle is fixed
    def angles(self, u: FloatArray) -> FloatArray:
        theta = self.theta_nat.copy()
        theta[1:] += u
        return theta

    def energy(self, u: FloatArray) -> tuple[float, FloatArray]:
        """U (N mm) and its gradient with respect to u."""
        du = np.diff(np.concatenate([[0.0], u]))
        w = self.weight * du
        grad = w.copy()
        grad[:-1] -= w[1:]
        return 0.5 * float(np.dot(self.weight, du * du)), grad

    def fibre(self, theta: FloatArray, origin: FloatArray) -> FloatArray:
        """Node positions (N+1, 2) mm: each interval a circular arc (the rod's rule)."""
        t0, t1 = theta[:-1], theta[1:]
        mean = 0.5 * (t0 + t1)
        factor = self.ds * np.sinc((t1 - t0) / (2.0 * np.pi))
        steps = np.column_stack([np.cos(mean) * factor, np.sin(mean) * factor])
        return np.vstack([origin, origin + np.cumsum(steps, axis=0)])

    def points(
        self,
        theta: FloatArray,
        origin: FloatArray,
        which: NDArray[np.intp],
        nodes: FloatArray | None = None,
    ) -> FloatArray:
        """Outline points ``which`` (K, 2) mm (``nodes``: the fibre at ``theta``, if known)."""
        if nodes is None:
            nodes = self.fibre(theta, origin)
        k = self.point_node[which]
        t = theta[k]
        normal = np.column_stack([-np.sin(t), np.cos(t)])
        return nodes[k] + self.point_offset[which, None] * normal

    def gap_jacobian(
        self, theta: FloatArray, which: NDArray[np.intp], normal: FloatArray
    ) -> FloatArray:
        """d(gap)/d(free angles) (K, N) of the outline points ``which``, whose gaps
        change along the walls' normals ``normal`` (K, 2)."""
        t0, t1 = theta[:-1], theta[1:]
        half = 0.5 * (t1 - t0)
        mean = 0.5 * (t0 + t1)
        sinc = np.sinc(half / np.pi)
        # derivative of sin(x)/x, with its series near 0
        with np.errstate(invalid="ignore", divide="ignore"):
            dsinc = np.where(
                np.abs(half) > 1e-4,
                (half * np.cos(half) - np.sin(half)) / half**2,
                -half / 3.0 + half**3 / 30.0,
            )
        cos_m, sin_m = np.cos(mean), np.sin(mean)
        # interval i's step v_i = ds sinc(half) e(mean) depends on θ_i and θ_{i+1}:
        # dv_i/dθ_i = ds/2 (-dsinc e + sinc e_perp), dv_i/dθ_{i+1} = ds/2 (dsinc e + sinc
        # e_perp), e = (cos, sin), e_perp = (-sin, cos)
        a_e = 0.5 * self.ds * dsinc
        a_p = 0.5 * self.ds * sinc
        start = np.column_stack([-a_e * cos_m - a_p * sin_m, -a_e * sin_m + a_p * cos_m])
        end = np.column_stack([a_e * cos_m - a_p * sin_m, a_e * sin_m + a_p * cos_m])
        nodes = len(self.s)
        # node m = origin + sum_{i<m} v_i: dP_m/dθ_j = start_j + end_{j-1} for j < m, and
        # end_{m-1} for j = m
        both = np.zeros((nodes, 2))
        both[:-1] += start
        both[1:] += end
        k = self.point_node[which]
        rows = normal @ both.T
        rows *= self.before[k]
        last = np.vstack([np.zeros((1, 2)), end])[k]  # end_{m-1} (0 at the clamp)
        t = theta[k]
        # ... and the offset along the normal turns with the node's angle: d(d n)/dθ = -d t
        turn = -self.point_offset[which] * (normal[:, 0] * np.cos(t) + normal[:, 1] * np.sin(t))
        rows[np.arange(len(which)), k] += np.einsum("kd,kd->k", normal, last) + turn
        return rows[:, 1:]  # the clamp angle is fixed


def _wall_normals(wall: WallDistance, foot: FloatArray) -> FloatArray:
    """Unit normals (K, 2) into the lumen of a wall polyline at foot arc lengths (mm)."""
    vertices = wall.curve.points
    s = wall.curve.s
    k = np.clip(np.searchsorted(s, foot, side="right") - 1, 0, len(s) - 2)
    d = vertices[k + 1] - vertices[k]
    d /= np.hypot(d[:, 0], d[:, 1])[:, None]
    return wall.free_side * np.column_stack([-d[:, 1], d[:, 0]])


def contact_equilibrium(
    part: FreePart,
    pressure: float,
    walls: Sequence[ContactWall],
    *,
    friction: float = DEFAULT_FRICTION,
    penetration_tolerance: float | None = None,
    scale: float = 1.0,
    tip_points: int = 5,
    start: ContactEquilibrium | None = None,
) -> ContactEquilibrium:
    """The free part's equilibrium against ``walls`` at ``pressure`` (see module docstring).

    Parameters
    ----------
    part
        The free part (its nodes, clamp and natural shape; :class:`fluidrod.model.rod.FreePart`).
    pressure
        MPa.
    walls
        The walls it can touch.
    friction
        Coulomb's coefficient for ``insertion_force`` (default 0.3, Dohr et al. 2021).
    penetration_tolerance
        Largest penetration left (mm); default 1e-6 of the free length.
    scale
        Model scale of the carrier (reported forces at 1:1 divide by its square).
    tip_points
        Points of the outline's tip face.
    start
        An equilibrium of the same free part (e.g. at a nearby pressure) to start from:
        its shape and its contacts (the solve is the same, it takes fewer iterations).

    Raises
    ------
    InputError
        Bad arguments, or the solver did not reach an equilibrium within the tolerance
        (the message says how far it got).
    """
    if not (math.isfinite(pressure) and pressure >= 0):
        raise InputError(f"pressure: {pressure / BAR:.4g} bar; expected >= 0")
    check_friction(friction)
    tol = 1e-6 * part.free_length if penetration_tolerance is None else penetration_tolerance
    if not (math.isfinite(tol) and tol > 0):
        raise InputError(f"penetration_tolerance: {tol!r} mm; expected > 0")
    chain = _Chain(part, pressure, tip_points)
    count = len(chain.point_node)
    everything = np.arange(count)
    natural = chain.points(chain.theta_nat, chain.origin, everything)
    gaps = [w.distance(natural)[0] for w in walls]
    # the points at the clamp cannot move: inside a wall there, nothing can be done
    at_clamp = chain.point_node == 0
    for wall, gap in zip(walls, gaps, strict=True):
        if float(gap[at_clamp].min()) < -tol:
            raise InputError(
                f"contact: the carrier at the stylet tip lies {-float(gap[at_clamp].min()):.3g} "
                f"mm inside the {wall.name} wall; no pressure or contact can change that"
            )
    if all(float(g.min()) >= 0.0 for g in gaps):
        return _result(
            chain,
            part,
            pressure,
            chain.theta_nat,
            chain.origin,
            [],
            walls,
            friction,
            tol,
            scale,
            0,
        )
    # the constraints: points within a band of a wall in the natural shape; more join if
    # they come near a wall during the solve
    depth = max(-float(g.min()) for g in gaps)
    band = 2.0 * depth + 0.02 * part.free_length
    candidates = [np.flatnonzero(g < band) for g in gaps]
    u0 = None
    keys0 = np.zeros(0, dtype=np.intp)
    if start is not None and len(start.theta) == len(chain.s):
        u0 = start.theta[1:] - chain.theta_nat[1:]
        keys0 = np.asarray(start.active_keys, dtype=np.intp)
        for key in keys0:
            i, k = divmod(int(key), count)
            if i < len(candidates):
                candidates[i] = np.union1d(candidates[i], [k])
    u, forces, iterations, penetration, keys, converged, spread, measured = _solve(
        chain, walls, candidates, band, tol, u0, keys0
    )
    theta = chain.angles(u)
    if penetration > tol:
        raise InputError(
            f"contact: no equilibrium within the tolerance after {iterations} iterations "
            f"(penetration {penetration:.3g} mm against {tol:.3g} mm)"
        )
    return _result(
        chain,
        part,
        pressure,
        theta,
        chain.origin,
        forces,
        walls,
        friction,
        tol,
        scale,
        iterations,
        tuple(int(k) for k in keys),
        converged,
        spread,
        measured,
    )


def _solve(
    chain: _Chain,
    walls: Sequence[ContactWall],
    candidates: list[NDArray[np.intp]],
    band: float,
    tol: float,
    u0: FloatArray | None = None,
    keys0: NDArray[np.intp] | None = None,
    rounds: int = 60,
) -> tuple[FloatArray, list, int, float, NDArray[np.intp], bool, float, list]:
    """Sequential quadratic programming with the energy's exact (constant, tridiagonal)
    Hessian and the constraints linearised; each quadratic programme as a least-distance
    programme (:func:`_qp_least_distance`), or by a primal active set (:func:`_qp`).
    Returns the angle deviations, the forces (wall, points, multipliers), the iterations,
    the penetration left (mm), the active keys, whether the steps converged and, if not,
    the relative spread of the total force over the last rounds, and every outline
    point's distance and foot (mm) to each wall in the final shape."""
    from scipy.linalg import cholesky_banded, solve_banded

    n = len(chain.s) - 1
    w = chain.weight
    # U = 1/2 sum_k w_k (u_{k+1} - u_k)^2 with u_0 = 0: H tridiagonal
    diag = w + np.append(w[1:], 0.0)
    upper = np.zeros((2, n))
    upper[0, 1:] = -w[1:]
    upper[1] = diag
    factor = cholesky_banded(upper)
    # H = U^T U with U upper bidiagonal; U^-1 once (dense: the chain has tens of nodes),
    # then every solve a product: U^-1 b, U^-T b and H^-1 b = U^-1 U^-T b
    u_inverse = solve_banded((0, 1), factor, np.eye(n))

    def u_solve(rhs: FloatArray) -> FloatArray:
        return u_inverse @ rhs

    def ut_solve(rhs: FloatArray) -> FloatArray:
        return u_inverse.T @ rhs

    def h_solve(rhs: FloatArray) -> FloatArray:
        return u_inverse @ (u_inverse.T @ rhs)

    u = np.zeros(n) if u0 is None else np.array(u0, dtype=float)
    everything = np.arange(len(chain.point_node))
    # 1. from a deep penetration, first near the constrained minimum by exterior penalties
    u, approach = _penalty_approach(chain, walls, u, diag, w, tol)
    # the active (wall, point) keys of the last round: wall * points + point
    working = np.zeros(0, dtype=np.intp) if keys0 is None else keys0
    last: tuple | None = None
    totals: list[float] = []
    converged = False
    penetration = math.inf
    # 2. sequential quadratic programming: the exact equilibrium and its multipliers
    count = len(everything)
    # the candidates of each wall as a mask over the outline's points
    masks = []
    for which in candidates:
        mask = np.zeros(count, dtype=bool)
        mask[which] = True
        masks.append(mask)
    # every outline point's distance to each wall (mm) and its foot (mm) at u: the
    # candidates' are read from it (each point's distance is its own)
    outline = chain.points(chain.angles(u), chain.origin, everything)
    measured = [wall.distance(outline) for wall in walls]
    iteration = 0
    infeasible = 0
    while iteration < rounds:
        iteration += 1
        theta = chain.angles(u)
        owner = np.concatenate([np.full(len(c), i) for i, c in enumerate(candidates)])
        rows = np.concatenate(candidates)
        gap_all = np.concatenate([measured[i][0][c] for i, c in enumerate(candidates)])
        gradient = _h_times(w, u)
        keys = owner * count + rows
        # the quadratic programme's constraints: the points near a wall, and the last
        # round's active ones (their gradients only)
        was_active = np.zeros(len(walls) * count, dtype=bool)
        was_active[working] = True
        close = max(0.01 * chain.s[-1], 4.0 * max(-float(gap_all.min()), 0.0))
        near = np.flatnonzero((gap_all < close) | was_active[keys])
        start = np.flatnonzero(was_active[keys[near]]).tolist()
        jac_near = np.empty((len(near), len(u)))
        for i, wall in enumerate(walls):
            mine = owner[near] == i
            if np.any(mine):
                which = rows[near[mine]]
                normal = _wall_normals(wall.distance, measured[i][1][which])
                jac_near[mine] = chain.gap_jacobian(theta, which, normal)
        solved = None
        if _QP == "least-distance":
            solved = _qp_least_distance(
                h_solve, u_solve, ut_solve, gradient, gap_all[near], jac_near
            )
            # linearised constraints that cannot all hold: a step from far away, or a
            # lumen narrower than the carrier; three rounds in a row are the latter
            infeasible = 0 if solved is not None else infeasible + 1
            if infeasible >= 3:
                raise InputError(
                    "contact: the walls leave the carrier no room: the linearised "
                    f"constraints of its outline cannot all hold ({infeasible} rounds in a "
                    f"row; penetration {max(-float(gap_all.min()), 0.0):.3g} mm); is the "
                    "lumen narrower than the carrier?"
                )
        if solved is None:  # the primal active set: a step in the least-squares sense
            solved = _qp(h_solve, gradient, gap_all[near], jac_near, start, tol)
        step, lam, chosen = solved
        active = [int(near[k]) for k in chosen]
        working = keys[np.array(active, dtype=np.intp)]
        # a trust region: no angle turns by more than 0.2 rad in one step (the
        # linearised constraints hold near the current shape only)
        largest = float(np.max(np.abs(step), initial=0.0))
        if largest > TRUST_ANGLE:
            step = step * (TRUST_ANGLE / largest)
        u = u + step
        # every outline point checked: those that come near a wall become candidates
        outline = chain.points(chain.angles(u), chain.origin, everything)
        measured = [wall.distance(outline) for wall in walls]
        penetration = 0.0
        grown = False
        for i in range(len(walls)):
            gap = measured[i][0]
            penetration = max(penetration, -float(gap.min()))
            new = (gap < 0.5 * band) & ~masks[i]
            if np.any(new):
                masks[i] |= new
                candidates[i] = np.flatnonzero(masks[i])
                grown = True
        last = (active, owner, rows, lam)
        totals.append(float(np.sum(lam)))
        # converged: the last step turned no angle by more than 1e-9 rad (the steps shrink
        # linearly: the forces are then accurate to about that, relatively)
        if not grown and float(np.max(np.abs(step), initial=0.0)) < 1e-9 and penetration <= tol:
            converged = True
            break
    # the forces of the last round: per wall, its active points and their multipliers
    forces: list = []
    if last is not None:
        active, owner, rows, lam = last
        chosen = np.array(active, dtype=np.intp)
        multipliers = np.asarray(lam, dtype=float)
        for i, wall in enumerate(walls):
            mine = owner[chosen] == i if chosen.size else np.zeros(0, dtype=bool)
            forces.append((wall, rows[chosen[mine]], multipliers[mine]))
    spread = 0.0
    if not converged and totals:
        recent = totals[-6:]
        mean = sum(recent) / len(recent)
        spread = (max(recent) - min(recent)) / mean if mean > 0 else 0.0
    return u, forces, approach + iteration, penetration, working, converged, spread, measured


def _penalty_approach(
    chain: _Chain,
    walls: Sequence[ContactWall],
    u: FloatArray,
    diag: FloatArray,
    w: FloatArray,
    tol: float,
) -> tuple[FloatArray, int]:
    """Minimise U + k/2 sum(min(0, gap)^2) over every outline point for growing penalty
    stiffnesses ``k`` (Gauss-Newton steps with a backtracking line search). A stiffness's
    minimum is sought until it converges or the deepest penetration is below 2 % of the
    free length (checked after every step); the stiffness grows tenfold while the
    penetration stays above 10 % (then the quadratic programmes of the exact solve are
    small and well linearised; handing over at 10 % without seeking the 2 % left the SQP
    at other equilibria in hard cases). Returns the angle deviations and the
    Gauss-Newton iterations. Starts only from a penetration deeper than 10 %."""
    everything = np.arange(len(chain.point_node))
    length = float(chain.s[-1])
    target = max(0.1 * length, tol)

    def violations(v: FloatArray):
        theta = chain.angles(v)
        pts = chain.points(theta, chain.origin, everything)
        out = []
        for wall in walls:
            gap, foot = wall.distance(pts)
            out.append((wall, gap, foot))
        return theta, pts, out

    def merit(v: FloatArray, k: float, found) -> float:
        """U + k/2 sum(min(0, gap)^2) at ``v`` with its ``violations`` ``found``."""
        du = np.diff(np.concatenate([[0.0], v]))
        value = 0.5 * float(np.dot(w, du * du))
        for _, gap, _ in found:
            value += 0.5 * k * float(np.sum(np.minimum(gap, 0.0) ** 2))
        return value

    _, _, found = violations(u)
    depth = max(-float(g.min()) for _, g, _ in found)
    if depth <= target:
        return u, 0
    # the tip stiffness of the free part as a cantilever: 3 B / L^3 (N/mm)
    k = 3.0 * float(np.max(w * chain.ds)) / length**3 * 10.0
    hessian = np.diag(diag) - np.diag(w[1:], 1) - np.diag(w[1:], -1)
    iterations = 0
    # the violations at u, kept from the line search's accepted point (each merit and
    # each Gauss-Newton system reads the outline's distances once)
    theta, _, found = violations(u)
    for _ in range(12):
        for _ in range(30):
            iterations += 1
            rows, gaps = [], []
            for wall, gap, foot in found:
                bad = np.flatnonzero(gap < 0.0)
                if bad.size:
                    normal = _wall_normals(wall.distance, foot[bad])
                    rows.append(chain.gap_jacobian(theta, bad, normal))
                    gaps.append(gap[bad])
            gradient = _h_times(w, u)
            system = hessian.copy()
            if rows:
                jac = np.vstack(rows)
                g = np.concatenate(gaps)
                system += k * jac.T @ jac
                gradient = gradient + k * jac.T @ g
            step = np.linalg.solve(system, -gradient)
            current = merit(u, k, found)
            alpha = 1.0
            while True:
                trial = violations(u + alpha * step)
                if alpha <= 1e-6 or merit(
                    u + alpha * step, k, trial[2]
                ) <= current + 1e-4 * alpha * float(gradient @ step):
                    break
                alpha *= 0.5
            u = u + alpha * step
            theta, _, found = trial
            # near enough for the exact solve (2 % of the free length): no need to
            # converge at this stiffness
            depth = max(-float(g.min()) for _, g, _ in found)
            if depth <= 0.2 * target or alpha * float(np.max(np.abs(step))) < 1e-10:
                break
        if depth <= target:
            break
        k *= 10.0
    return u, iterations


def _h_times(w: FloatArray, u: FloatArray) -> FloatArray:
    """H u for U = 1/2 sum_k w_k (u_{k+1} - u_k)^2, u_0 = 0: the energy's gradient."""
    du = np.diff(np.concatenate([[0.0], u]))
    t = w * du
    out = t.copy()
    out[:-1] -= t[1:]
    return out


#: the quadratic programmes' solver: "least-distance" (Lawson and Hanson's LDP by
#: scipy's NNLS, the default) or "active-set" (the primal-dual active set below)
_QP = "least-distance"


def _qp_least_distance(h_solve, u_solve, ut_solve, gradient, gap, jac):
    """min 1/2 d^T H d + gradient^T d subject to gap + jac d >= 0, as a least-distance
    programme (Lawson and Hanson, Solving Least Squares Problems, ch. 23): with H = U^T U
    and z = U (d - d0), d0 = -H^-1 gradient, it is min 1/2 |z|^2 subject to G z >= h,
    G = jac U^-1, h = -(gap + jac d0), whose solution is z = G^T l with the multipliers
    l = u / (1 - h^T u) of u = argmin |E u - f|, u >= 0, E = [G^T; h^T], f = (0, .., 1)
    (scipy.optimize.nnls, compiled; indifferent to nearly dependent constraints, the
    points of an outline lying along a wall). Returns the step, the positive multipliers
    (N) and their rows; None if the linearised constraints cannot all hold (then
    ``E u = f`` has a solution and ``1 - h^T u`` vanishes)."""
    from scipy.optimize import nnls

    base = h_solve(-gradient)  # the unconstrained step d0
    if not len(gap):
        return base, np.zeros(0), []
    q = gap + jac @ base
    if np.all(q >= 0.0):  # the unconstrained step keeps every gap
        return base, np.zeros(0), []
    g_t = ut_solve(jac.T)  # G^T = U^-T J^T, (n, m)
    e = np.vstack([g_t, -q[None, :]])
    f = np.zeros(len(e))
    f[-1] = 1.0
    u, _ = nnls(e, f, maxiter=20 * e.shape[1] + 100)
    r = e @ u - f
    denominator = -float(r[-1])  # 1 - h^T u: in (0, 1] where the programme is feasible
    if not denominator > 1e-9:
        return None
    lam = u / denominator
    z = g_t @ lam
    step = base + u_solve(z)
    active = [int(i) for i in np.flatnonzero(lam > 0)]
    return step, lam[active], active


def _qp(h_solve, gradient, gap, jac, start: list[int], tol: float):
    """min 1/2 d^T H d + gradient^T d subject to gap + jac d >= 0 through its dual,
    min 1/2 l^T S l + q^T l over l >= 0 with S = J H^-1 J^T and q = gap + J d0 (d0 the
    unconstrained step), by Lawson and Hanson's active set (finite, and indifferent to
    nearly dependent constraints: the points of an outline lying along a wall), started
    from the constraints ``start``. Returns the step ``d0 + H^-1 J^T l``, the positive
    multipliers (N) and their rows."""
    base = h_solve(-gradient)  # the unconstrained step
    if not len(gap):
        return base, np.zeros(0), []
    y = h_solve(jac.T)  # H^-1 J^T
    schur = jac @ y
    q = gap + jac @ base
    m = len(q)
    lam = np.zeros(m)
    free = np.zeros(m, dtype=bool)

    def solve_on(mask: NDArray[np.bool_]) -> FloatArray:
        z = np.zeros(m)
        rows = np.flatnonzero(mask)
        if rows.size:
            sub = schur[np.ix_(rows, rows)]
            z[rows] = np.linalg.lstsq(sub, -q[rows], rcond=1e-13)[0]
        return z

    if start:
        first = np.zeros(m, dtype=bool)
        first[np.asarray(start, dtype=np.intp)] = True
        lam = np.maximum(solve_on(first), 0.0)
        free = lam > 0
    small = 1e-3 * tol
    for _ in range(2 * m + 10):
        for _ in range(50):
            if not free.any():
                break
            z = solve_on(free)
            if np.all(z[free] > 0):
                lam = z
                break
            # back along the segment to the first multiplier that reaches 0
            negative = free & (z <= 0)
            ratio = np.where(
                lam[negative] > z[negative],
                lam[negative] / np.maximum(lam[negative] - z[negative], 1e-300),
                0.0,
            )
            alpha = float(ratio.min())
            lam = np.where(free, lam + alpha * (z - lam), 0.0)
            free = free & (lam > 0)
        slope = schur @ lam + q  # the dual's gradient: the linearised gaps after the step
        candidates = np.where(free, np.inf, slope)
        j = int(np.argmin(candidates))
        if not np.isfinite(candidates[j]) or candidates[j] >= -small:
            break
        free[j] = True
    lam = np.where(free, lam, 0.0)
    step = base + y @ lam
    active = [int(i) for i in np.flatnonzero(free & (lam > 0))]
    return step, lam[active], active


def _result(
    chain: _Chain,
    part: FreePart,
    pressure: float,
    theta: FloatArray,
    origin: FloatArray,
    forces: list,
    walls: Sequence[ContactWall],
    friction: float,
    tol: float,
    scale: float,
    iterations: int,
    active_keys: tuple[int, ...] = (),
    converged: bool = True,
    force_spread: float = 0.0,
    measured: list | None = None,
) -> ContactEquilibrium:
    """The equilibrium's record; ``measured``: the outline's distances and feet to each
    wall at ``theta`` (mm), if the solve has them (else computed here)."""
    count = len(chain.point_node)
    everything = np.arange(count)
    nodes = chain.fibre(theta, origin)
    outline = chain.points(theta, origin, everything, nodes)
    if measured is None:
        measured = [w.distance(outline) for w in walls]
    contacts: list[ContactForce] = []
    total = 0.0
    # (the forces are the walls', in the walls' order)
    for (wall, which, lam), (_, foot_all) in zip(forces, measured, strict=False):
        pts = outline[which]
        normal = _wall_normals(wall.distance, foot_all[which])
        floor = 1e-9 * max(float(np.max(lam, initial=0.0)), 1e-300)
        for k, force, q, nvec in zip(which, lam, pts, normal, strict=True):
            if force > floor and force > 0.0:
                node = int(chain.point_node[k])
                contacts.append(
                    ContactForce(
                        s=float(chain.s[node]),
                        side=str(chain.point_side[k]),
                        point=(float(q[0]), float(q[1])),
                        wall=wall.name,
                        force=float(force),
                        direction=(float(nvec[0]), float(nvec[1])),
                    )
                )
                total += float(force)
    contacts.sort(key=lambda c: (c.s, c.wall))
    # the stylet holds the free part against the walls' push: its reaction balances them
    reaction = (
        -sum(c.force * c.direction[0] for c in contacts),
        -sum(c.force * c.direction[1] for c in contacts),
    )
    gaps = [m[0] for m in measured] if walls else [np.zeros(1)]
    penetration = max(0.0, -min(float(g.min()) for g in gaps))
    energy = chain.energy(theta[1:] - chain.theta_nat[1:])[0]
    return ContactEquilibrium(
        pressure=pressure,
        free_length=part.free_length,
        s=chain.s,
        x=nodes[:, 0],
        y=nodes[:, 1],
        theta=theta,
        outline=outline,
        contacts=tuple(contacts),
        normal_force=total,
        max_force=max((c.force for c in contacts), default=0.0),
        friction=friction,
        insertion_force=friction * total,
        max_penetration=penetration,
        penetration_tolerance=tol,
        clamp_reaction=(float(reaction[0]), float(reaction[1])),
        energy=energy,
        scale=scale,
        iterations=iterations,
        active_keys=active_keys,
        converged=converged,
        force_spread=force_spread,
    )
