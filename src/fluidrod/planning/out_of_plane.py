r"""Out of the plane: the linear response of a free part to loads normal to its plane, and
the contact forces of the lumen's floor and roof (docs/model3d.md, out of plane).

About its planar equilibrium (axis :math:`x(s)`, curvature :math:`\kappa(s)`, clamped at
the stylet tip) a free part's small out-of-plane deflection :math:`w(s)` and twist
:math:`\varphi(s)` follow the linearised Kirchhoff rod

.. math:: U = \tfrac12 \int \big[ E I (w'' - \kappa\varphi)^2
          + G J (\varphi' + \kappa w')^2 \big] ds - \sum_j F_j w(s_j),

with :math:`G = E/3` (incompressible silicone), :math:`I = \pi (r^4 - r_i^4)/4` the ring's
second moment about its in-plane diameter (the fibre lies on that neutral axis and adds
nothing to first order) and :math:`J = 2I`. A cantilever under point loads is statically
determinate: the moment of the loads beyond ``s`` about the section,
:math:`m(s) = \sum_{s_j > s} (x_j - x(s)) \times F_j \hat e_z`, gives the bending and the
twist rate, :math:`E I (\psi' + \kappa\varphi) = m \cdot n`,
:math:`G J (\varphi' - \kappa\psi) = m \cdot t` with :math:`w' = -\psi`, integrated from the
clamp (:math:`w = \psi = \varphi = 0`) by the trapezoidal rule on a fine grid. Checks
(tests): a straight cantilever's :math:`F L^3 / 3EI`, a quarter circle's
:math:`F R^3 [\pi/(4EI) + (3\pi/4 - 2)/(GJ)]` (Roark).

Contact: the floor and the roof bound :math:`w` at every point between
:math:`w_{lo}(s)` and :math:`w_{hi}(s)` (where the tube of the carrier's radius touches
them along the plane's normal). The deflection with the least strain energy within the
bounds is a convex quadratic programme in the deflections at the nodes,
:math:`\min \tfrac12 w^T C^{-1} w`, :math:`w_{lo} \le w \le w_{hi}` (``C`` the nodes'
compliance matrix), solved on its forces by Lawson and Hanson's active set; its multipliers
:math:`f = C^{-1} w` are the contact forces (N at the model's scale; positive up, from
the floor). Valid while ``w`` stays small against the free length and the section's tilt
small. Lengths in mm, forces in N, moduli in MPa.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.anatomy.lumen import place_in_plane
from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.model.rod import shape
from fluidrod.planning.clearance3d import PlanClearance3D, lumen_of, stylet_placement
from fluidrod.planning.insertion import InsertionPlan

__all__ = [
    "OutOfPlaneContact",
    "OutOfPlaneResponse",
    "out_of_plane_contact",
    "out_of_plane_response",
    "path_response",
    "plan_out_of_plane_contact",
]

FloatArray = NDArray[np.float64]


@dataclass(frozen=True, repr=False)
class OutOfPlaneResponse:
    """``s_mm`` (n,) from the stylet tip, the deflection ``w_mm`` (n,) normal to the plane
    and the twist ``twist_rad`` (n,) about the axis."""

    s_mm: FloatArray
    w_mm: FloatArray
    twist_rad: FloatArray

    def __repr__(self) -> str:
        return (
            f"OutOfPlaneResponse({len(self.s_mm)} points, tip w = {self.w_mm[-1]:.4g} mm, "
            f"twist {math.degrees(self.twist_rad[-1]):.3g}°)"
        )

    def to_dict(self) -> dict:
        return {
            "s_mm": self.s_mm.tolist(),
            "w_mm": self.w_mm.tolist(),
            "twist_rad": self.twist_rad.tolist(),
        }


def path_response(
    s: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    bending_stiffness: ArrayLike,
    torsional_stiffness: ArrayLike,
    loads: Sequence[tuple[float, float]] | NDArray[np.float64],
) -> tuple[FloatArray, FloatArray]:
    """The out-of-plane deflection ``w`` (mm) and twist (rad) along a planar path clamped
    at its start (module docstring): the path ``s, x, y`` (mm) with tangent angle
    ``theta`` (rad), stiffnesses ``E I`` and ``G J`` (N mm²) at its points, ``loads`` a
    list of (s in mm, force in N normal to the plane). Also a matrix of loads: ``loads``
    (k, n) forces at every point, each row one load case, returns ``w`` and twist (k, n)."""
    s = np.asarray(s, dtype=float)
    x, y, th = (np.asarray(a, dtype=float) for a in (x, y, theta))
    ei = np.broadcast_to(np.asarray(bending_stiffness, dtype=float), s.shape)
    gj = np.broadcast_to(np.asarray(torsional_stiffness, dtype=float), s.shape)
    if isinstance(loads, np.ndarray) and loads.ndim == 2 and loads.shape[1] == len(s):
        nodal = loads
        single = False
    else:
        nodal = np.zeros((1, len(s)))
        for position, force in loads:
            if not (s[0] <= position <= s[-1]) or not math.isfinite(force):
                raise InputError(
                    f"loads: ({position!r} mm, {force!r} N); expected s within "
                    f"{s[0]:g}-{s[-1]:g} mm and a finite force"
                )
            # shared between the two nearest points, by the lever rule
            j = int(np.clip(np.searchsorted(s, position), 1, len(s) - 1))
            u = (position - s[j - 1]) / (s[j] - s[j - 1])
            nodal[0, j - 1] += (1 - u) * force
            nodal[0, j] += u * force
        single = True
    # moment at each section of the loads beyond it: m = sum F (y_j - y, -(x_j - x), 0)
    fx = np.cumsum((nodal * x)[:, ::-1], axis=1)[:, ::-1]
    fy = np.cumsum((nodal * y)[:, ::-1], axis=1)[:, ::-1]
    f = np.cumsum(nodal[:, ::-1], axis=1)[:, ::-1]
    # the load at a section itself has no lever there: beyond = from the next point on
    fx = np.concatenate([fx[:, 1:], np.zeros((len(nodal), 1))], axis=1)
    fy = np.concatenate([fy[:, 1:], np.zeros((len(nodal), 1))], axis=1)
    f = np.concatenate([f[:, 1:], np.zeros((len(nodal), 1))], axis=1)
    mx = fy - f * y
    my = -(fx - f * x)
    t = np.stack([np.cos(th), np.sin(th)])
    n = np.stack([-np.sin(th), np.cos(th)])
    bend = (mx * n[0] + my * n[1]) / ei
    twist_rate = (mx * t[0] + my * t[1]) / gj
    kappa = np.gradient(np.unwrap(th), s)
    # psi' = bend - kappa phi, phi' = twist_rate + kappa psi, w' = -psi (trapezoid, the
    # coupling taken implicitly per interval: a 2 x 2 solve)
    k = len(nodal)
    psi = np.zeros((k, len(s)))
    phi = np.zeros((k, len(s)))
    w = np.zeros((k, len(s)))
    for i in range(1, len(s)):
        h = s[i] - s[i - 1]
        km = 0.5 * h * kappa[i]
        kp = 0.5 * h * kappa[i - 1]
        rhs_psi = psi[:, i - 1] + 0.5 * h * (bend[:, i - 1] + bend[:, i]) - kp * phi[:, i - 1]
        rhs_phi = (
            phi[:, i - 1] + 0.5 * h * (twist_rate[:, i - 1] + twist_rate[:, i]) + kp * psi[:, i - 1]
        )
        det = 1.0 + km * km
        psi[:, i] = (rhs_psi - km * rhs_phi) / det
        phi[:, i] = (rhs_phi + km * rhs_psi) / det
        w[:, i] = w[:, i - 1] - 0.5 * h * (psi[:, i - 1] + psi[:, i])
    if single:
        return w[0], phi[0]
    return w, phi


def _free_part_path(
    design: Design, free_length: float, pressure: float, spacing: float | None = None
) -> tuple[FloatArray, ...]:
    """A free part's axis (s, x, y, theta) at ``pressure`` (MPa) clamped at the origin
    along +x, with E I and G J (N mm²) and the radius (mm) along it, resampled at most
    ``spacing`` apart (mm)."""
    g, material = design.geometry, design.material
    if not (0 < free_length <= g.length):
        raise InputError(f"free_length: {free_length!r} mm; expected 0 < Lf <= {g.length:g} mm")
    sh = shape(g, material, pressure, free_length, tolerance=1e-6)
    axis = sh.axis(0)
    n = max(math.ceil(free_length / (spacing or free_length / 400)), 50) + 1
    s = np.linspace(0.0, free_length, n)
    x, y = np.interp(s, sh.s, axis[:, 0]), np.interp(s, sh.s, axis[:, 1])
    theta = np.interp(s, sh.s, np.unwrap(sh.theta[0]))
    r = np.interp(s, sh.s, sh.radius)
    modulus = float(np.atleast_1d(material.modulus(pressure))[0])
    inertia = math.pi / 4.0 * (r**4 - g.cavity_radius**4)
    ei = modulus * inertia
    gj = modulus / 3.0 * 2.0 * inertia
    return s, x, y, theta, ei, gj, r


def out_of_plane_response(
    design: Design,
    free_length: float,
    pressure: float,
    loads: Sequence[tuple[float, float]],
) -> OutOfPlaneResponse:
    """The linear out-of-plane response of a free part of ``free_length`` (mm) at
    ``pressure`` (MPa) to point ``loads`` (a list of (s in mm from the stylet tip, force
    in N normal to the plane)), about its planar equilibrium (module docstring)."""
    s, x, y, theta, ei, gj, _ = _free_part_path(design, free_length, pressure)
    w, phi = path_response(s, x, y, theta, ei, gj, loads)
    return OutOfPlaneResponse(s, w, phi)


@dataclass(frozen=True, repr=False)
class OutOfPlaneContact:
    """The floor's and roof's contact forces on one free part (N at the model's scale):
    ``force`` (n,) at the points ``s_mm`` (positive up, from the floor), with the
    deflection ``w_mm`` they cause; ``feasible`` False where the bounds leave no room."""

    s_mm: FloatArray
    w_mm: FloatArray
    force: FloatArray = field(repr=False)
    feasible: bool = True
    #: +1 where the plane's normal (positive w) points to the roof (+z), else -1
    up: float = 1.0

    @property
    def total_force(self) -> float:
        """Sum of the magnitudes of the contact forces (N, model scale)."""
        return float(np.abs(self.force).sum())

    @property
    def max_force(self) -> float:
        return float(np.abs(self.force).max()) if self.force.size else 0.0

    def contacts(self, scale: float = 1.0) -> list[dict]:
        """The contacts: where, which surface, the force (N here, mN at 1:1)."""
        out = []
        for j in np.flatnonzero(np.abs(self.force) > 1e-12 * max(self.max_force, 1e-300)):
            f = float(self.force[j])
            out.append(
                {
                    "s_mm": float(self.s_mm[j]),
                    "surface": "floor" if f * self.up > 0 else "roof",
                    "force_N": abs(f),
                    "force_at_1to1_mN": 1e3 * abs(f) / scale**2,
                }
            )
        return out

    def __repr__(self) -> str:
        return (
            f"OutOfPlaneContact({len(self.contacts())} contacts, total {self.total_force:.4g} N, "
            f"largest w {np.abs(self.w_mm).max():.3g} mm)"
        )


def _bounded_contact(
    compliance: FloatArray, lo: FloatArray, hi: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Deflections ``w = C f`` (mm) and nodal forces ``f`` (N) of a linear structure with
    compliance ``C`` (symmetric positive definite, mm/N) held within ``lo <= w <= hi``
    (mm): the least strain energy there. A node held at its lower bound is pushed up
    (``f >= 0``), one at its upper bound down, a free node carries nothing.

    The problem's dual is a quadratic programme in the nonnegative floor and roof
    forces, solved by Lawson and Hanson's active set (*Solving Least Squares Problems*,
    1974, ch. 23, with the Hessian ``C``): from no contact, add the node that breaks its
    bound most, solve the contact nodes' system ``C_AA f_A = w_A`` (their bounds), and
    where a force comes out with the wrong sign, step back until it is zero and release
    it. It ends in finitely many steps, about one per contact: the single roof contact
    of a carrier pressed along half its length took 189 steps of the primal active set,
    from every node at its bound, 12 ms, and takes 2 here, 0.03 ms. The stiffness
    ``C^-1`` (condition ~1e13 at 0.1 mm spacing) is never formed."""
    n = len(compliance)
    finite = np.concatenate([lo[np.isfinite(lo)], hi[np.isfinite(hi)]])
    tol = 1e-10 * max(float(np.abs(finite).max(initial=0.0)), 1e-300)
    side = np.zeros(n, dtype=np.int8)  # -1 held at lo (f >= 0), +1 at hi (f <= 0), 0 free
    f = np.zeros(n)
    w = np.zeros(n)
    for _ in range(3 * n + 10):
        free = side == 0
        below = np.where(free, lo - w, -np.inf)
        above = np.where(free, w - hi, -np.inf)
        k_lo, k_hi = int(np.argmax(below)), int(np.argmax(above))
        if max(below[k_lo], above[k_hi]) <= tol:
            held = side != 0
            w[held] = np.where(side[held] == -1, lo[held], hi[held])
            return w, f
        if below[k_lo] >= above[k_hi]:
            side[k_lo] = -1
        else:
            side[k_hi] = 1
        while True:
            held = np.flatnonzero(side != 0)
            trial = np.zeros(n)
            target = np.where(side[held] == -1, lo[held], hi[held])
            trial[held] = np.linalg.solve(compliance[np.ix_(held, held)], target)
            sign = -side[held].astype(float)  # +1 where the force must be >= 0
            wrong = sign * trial[held] < 0.0
            if not wrong.any():
                f = trial
                break
            old, new = sign * f[held], sign * trial[held]
            with np.errstate(divide="ignore", invalid="ignore"):
                alpha = np.where(wrong, old / (old - new), np.inf)
            first = int(np.argmin(alpha))
            f = f + float(alpha[first]) * (trial - f)
            zero = sign * f[held] <= 1e-12 * max(float(np.abs(f).max()), 1e-300)
            zero[first] = True
            side[held[zero]] = 0
            f[held[zero]] = 0.0
        w = compliance @ f
    raise RuntimeError("out-of-plane contact: the active set did not converge")


def out_of_plane_contact(
    s: ArrayLike,
    x: ArrayLike,
    y: ArrayLike,
    theta: ArrayLike,
    bending_stiffness: ArrayLike,
    torsional_stiffness: ArrayLike,
    lower: ArrayLike,
    upper: ArrayLike,
) -> OutOfPlaneContact:
    """The floor's and roof's contact forces (module docstring) on a planar path clamped
    at its start, its deflection bounded by ``lower <= w <= upper`` (mm) at its points
    (the clamp's point excepted)."""
    s = np.asarray(s, dtype=float)
    lo = np.asarray(lower, dtype=float)[1:]
    hi = np.asarray(upper, dtype=float)[1:]
    n = len(s) - 1
    unit = np.zeros((n, len(s)))
    unit[np.arange(n), np.arange(1, len(s))] = 1.0
    w_unit, _ = path_response(s, x, y, theta, bending_stiffness, torsional_stiffness, unit)
    compliance = w_unit[:, 1:].T  # (n, n): w at node i of a unit load at node j
    compliance = 0.5 * (compliance + compliance.T)
    feasible = bool(np.all(lo <= hi))
    lo_c, hi_c = np.minimum(lo, hi), np.maximum(lo, hi)
    if np.all(lo_c <= 0.0) and np.all(hi_c >= 0.0):
        return OutOfPlaneContact(s, np.zeros(len(s)), np.zeros(len(s)), feasible)
    w, force = _bounded_contact(compliance, lo_c, hi_c)
    return OutOfPlaneContact(s, np.r_[0.0, w], np.r_[0.0, force], feasible)


#: Half the range (mm, 1:1) searched along the plane's normal for the floor and roof.
_REACH = 1.5


def _bounds(g: FloatArray, t: FloatArray) -> tuple[float, float, bool]:
    """The run of ``g >= 0`` over ``t`` that holds (or is nearest) t = 0, its ends
    interpolated: (lower, upper, whether there is one)."""
    ok = g >= 0
    zero = int(np.argmin(np.abs(t)))
    if not ok.any():
        k = int(np.argmax(g))
        return float(t[k]), float(t[k]), False
    if not ok[zero]:
        zero = int(np.flatnonzero(ok)[np.argmin(np.abs(t[ok]))])
    i = zero
    while i > 0 and ok[i - 1]:
        i -= 1
    j = zero
    while j < len(t) - 1 and ok[j + 1]:
        j += 1
    lo = t[i] if i == 0 else t[i] - g[i] * (t[i] - t[i - 1]) / (g[i] - g[i - 1])
    hi = t[j] if j == len(t) - 1 else t[j] + g[j] * (t[j + 1] - t[j]) / (g[j] - g[j + 1])
    return float(lo), float(hi), True


def plan_out_of_plane_contact(
    design: Design, anatomy: Anatomy, plan: InsertionPlan, check: PlanClearance3D
) -> list[OutOfPlaneContact | None]:
    """For each step of a plan whose 3D clearance (``check``,
    :func:`fluidrod.planning.clearance3d.plan_clearance_3d`) is negative, the floor's and
    roof's contact forces (module docstring) in its insertion plane; None for the other
    steps. The bounds are where the tube touches the lumen moving along the plane's
    normal (within 1.5 mm at 1:1); where it touches at every height (an in-plane wall)
    the step's contact is marked not ``feasible``."""
    lumen, pose = lumen_of(anatomy)
    tip, direction, scale = stylet_placement(design, anatomy, plan)
    tip_1to1 = (tip[0] / scale, tip[1] / scale)
    normal = check.plane_normal
    up = 1.0 if normal[2] >= 0 else -1.0
    c, sn = math.cos(direction), math.sin(direction)
    t = np.linspace(-_REACH, _REACH, 61)
    out: list[OutOfPlaneContact | None] = []
    for st, c3 in zip(plan.steps, check.steps, strict=True):
        if c3 is None or c3.clearance >= 0.0:
            out.append(None)
            continue
        s, x, y, theta, ei, gj, r = _free_part_path(
            design, st.free_length, c3.pressure, spacing=0.1 * scale
        )
        xy = np.column_stack([c * x - sn * y, sn * x + c * y]) / scale + tip_1to1
        centre = place_in_plane(xy, pose, tip_1to1, direction, check.plane)
        pts = centre[:, None, :] + t[None, :, None] * normal
        tube = lumen.smallest_clearance(
            pts.reshape(-1, 3), np.repeat(r / scale, len(t)), exact=False
        )
        g = tube.along.reshape(len(s), len(t))
        bounds = [_bounds(g[i], t) for i in range(len(s))]
        lower = np.array([b[0] for b in bounds]) * scale
        upper = np.array([b[1] for b in bounds]) * scale
        fits = all(b[2] for b in bounds[1:])
        contact = out_of_plane_contact(s, x, y, theta, ei, gj, lower, upper)
        out.append(
            OutOfPlaneContact(
                contact.s_mm, contact.w_mm, contact.force, contact.feasible and fits, up
            )
        )
    return out
