r"""Cross-check of the rod model against PyElastica (Cosserat rods), an independent solver.

The carrier is set up in PyElastica as a Cosserat rod whose centreline is the **fibre**:
the offset neutral axis is represented by giving the rod the bending stiffness about the
fibre, ``E I3(s)`` with the parallel-axis ``I3`` of docs/model.md, instead of the stiffness of
a solid rod about its own axis; the fibre's inextensibility by a stretching stiffness
``stiffening × E A``; and, to compare with the Euler–Bernoulli rod of the paper, the
shear stiffness is raised by the same factor. A curved carrier gets its pre-curve as rest
curvature. The base is clamped; the pressure acts as the equivalent end moment
``M = h p π ri²`` about the fibre at the tip. PyElastica has no static solver, so the
rod is released from its rest shape and brought to equilibrium by damped dynamics
(``AnalyticalLinearDamper``) until its kinetic energy falls below ``energy_tolerance``
times the work scale ``M``·rad. The remaining differences come from PyElastica's
discretisation (they shrink with the element count), and from the finite shear and
stretching stiffness of the Cosserat model.

Units: mm, N, MPa; mass in tonnes (so that N = t·mm/s²), time in s.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.model.rod import shape

__all__ = ["ElasticaContact", "ElasticaResult", "elastica_shape", "elastica_tip_contact"]

FloatArray = NDArray[np.float64]
SILICONE_DENSITY = 1.1e-9  # t/mm³ (1.1 g/cm³)


@dataclass(frozen=True)
class ElasticaResult:
    """PyElastica's equilibrium centreline and its distance from fluidrod's (mm)."""

    pressure: float
    elements: int
    centreline: FloatArray  # (n+1, 2)
    max_distance: float
    max_distance_percent: float
    steps: int
    simulated_time: float
    wall_time: float
    kinetic_energy: float


def _elastica():
    try:
        import elastica
    except ImportError:
        raise InputError(
            "the cross-check needs PyElastica: pip install 'fluidrod[validation]'"
        ) from None
    return elastica


@dataclass
class _CosseratCarrier:
    """A carrier set up in PyElastica (module docstring): the simulator, the rod, the
    equivalent end moment (N mm), the time step (s), the first bending mode's angular
    frequency (rad/s), the work scale (N mm) and the rest shape's fibre."""

    ea: object
    sim: object
    rod: object
    moment: float
    dt: float
    omega: float
    work: float
    stepper: object


def _cosserat_carrier(
    design: Design,
    pressure: float,
    elements: int,
    stiffening: float,
    forcing: tuple = (),
) -> _CosseratCarrier:
    """The carrier of ``design`` at ``pressure`` (MPa) as a damped PyElastica rod, with
    the extra forcings ``forcing`` (pairs of a ``NoForces`` subclass and its arguments)."""
    ea = _elastica()
    g = design.geometry
    length = g.length
    n = int(elements)
    if n < 4:
        raise InputError("elements: expected at least 4")
    e_mod = float(design.material.modulus(np.array([pressure]))[0])
    # element and Voronoi (interior node) material coordinates
    s_nodes = np.linspace(0.0, length, n + 1)
    s_elem = 0.5 * (s_nodes[1:] + s_nodes[:-1])
    s_vor = s_nodes[1:-1]
    r_elem = g.radius(s_elem)
    area = np.pi * (r_elem**2 - g.cavity_radius**2)
    rest = shape(g, design.material, [0.0], intervals=n)
    radius_equiv = np.sqrt(area / np.pi)

    class Sim(ea.BaseSystemCollection, ea.Constraints, ea.Forcing, ea.Damping):  # type: ignore[name-defined]
        pass

    sim = Sim()
    rod = ea.CosseratRod.straight_rod(
        n,
        np.zeros(3),
        np.array([1.0, 0.0, 0.0]),
        np.array([0.0, 1.0, 0.0]),
        length,
        radius_equiv,
        SILICONE_DENSITY,
        youngs_modulus=e_mod,
        shear_modulus=e_mod / 3.0,
    )
    # start from the unpressurised (rest) shape
    rod.position_collection[0] = rest.x[0]
    rod.position_collection[1] = rest.y[0]
    theta_e = 0.5 * (rest.theta[0][1:] + rest.theta[0][:-1])
    for k, t in enumerate(theta_e):
        tangent = np.array([math.cos(t), math.sin(t), 0.0])
        normal = np.array([-math.sin(t), math.cos(t), 0.0])
        rod.director_collection[:, :, k] = np.array([normal, np.cross(tangent, normal), tangent])
    i3 = (
        np.pi / 4 * (g.radius(s_vor) ** 4 - g.cavity_radius**4)
        + np.pi * (g.radius(s_vor) ** 2 - g.cavity_radius**2) * g.fibre_offset**2
    )
    rod.bend_matrix[0, 0, :] = e_mod * i3
    rod.bend_matrix[1, 1, :] = e_mod * i3
    rod.shear_matrix[0, 0, :] *= stiffening
    rod.shear_matrix[1, 1, :] *= stiffening
    rod.shear_matrix[2, 2, :] = stiffening * e_mod * area
    kappa0 = g.intrinsic_curvature.curvature(s_vor)
    rod.rest_kappa[1, :] = kappa0  # d2 = +z in the frame set above: a left turn is +kappa_2
    sim.append(rod)
    sim.constrain(rod).using(
        ea.OneEndFixedBC, constrained_position_idx=(0,), constrained_director_idx=(0,)
    )
    moment = g.fibre_side * g.fibre_offset * pressure * math.pi * g.cavity_radius**2

    class EndMoment(ea.NoForces):  # type: ignore[name-defined]
        def __init__(self, torque: float) -> None:
            super().__init__()
            self.torque = np.array([0.0, 0.0, torque])

        def apply_torques(self, system, time: float = 0.0) -> None:
            system.external_torques[:, -1] += system.director_collection[:, :, -1] @ self.torque

    sim.add_forcing_to(rod).using(EndMoment, moment)
    for kind, *arguments in forcing:
        sim.add_forcing_to(rod).using(kind, *arguments)
    # time step from the stiffest (axial) wave; damping near the first bending mode
    dx = length / n
    mass_per_length = SILICONE_DENSITY * float(area.min())
    c_axial = math.sqrt(stiffening * e_mod * float(area.max()) / mass_per_length)
    dt = 0.3 * dx / c_axial
    ei = e_mod * float(i3.min())
    omega = (1.875 / length) ** 2 * math.sqrt(ei / mass_per_length)
    sim.dampen(rod).using(ea.AnalyticalLinearDamper, damping_constant=2.0 * omega, time_step=dt)
    sim.finalize()
    # the instance method: PyElastica 1.0's deprecated do_step imports a module that
    # does not exist ('warning')
    work = max(abs(moment), e_mod * float(i3.max()) / length)
    return _CosseratCarrier(ea, sim, rod, moment, dt, omega, work, ea.PositionVerlet())


def _relax(
    carrier: _CosseratCarrier, energy_tolerance: float, max_time: float
) -> tuple[float, int, float]:
    """Damped dynamics until the kinetic energy is below ``energy_tolerance`` times the
    work scale (after one period of the first mode at least); returns the simulated time
    (s), the steps and the kinetic energy (N mm)."""
    rod, sim = carrier.rod, carrier.sim
    t, steps = 0.0, 0
    check_every = 200
    ke = math.inf
    while t < max_time:
        t = carrier.stepper.step(sim, t, carrier.dt)  # type: ignore[attr-defined]
        steps += 1
        if steps % check_every == 0:
            v = rod.velocity_collection  # type: ignore[attr-defined]
            m = rod.mass  # type: ignore[attr-defined]
            ke = 0.5 * float(np.sum(m * np.sum(v**2, axis=0)))
            if ke < energy_tolerance * carrier.work and t > 2 * math.pi / carrier.omega:
                break
    return t, steps, ke


def elastica_shape(
    design: Design,
    pressure: float,
    *,
    elements: int = 40,
    stiffening: float = 100.0,
    energy_tolerance: float = 1e-10,
    max_time: float = 50.0,
) -> ElasticaResult:
    """Static shape of ``design`` at ``pressure`` (MPa) computed with PyElastica."""
    g = design.geometry
    length = g.length
    carrier = _cosserat_carrier(design, pressure, elements, stiffening)
    rod = carrier.rod
    t0 = time.perf_counter()
    t, steps, ke = _relax(carrier, energy_tolerance, max_time)
    wall = time.perf_counter() - t0
    centre = rod.position_collection[:2].T.copy()  # type: ignore[attr-defined]
    ref = shape(g, design.material, [pressure], tolerance=1e-8)
    from fluidrod.numerics.curves import point_to_polyline_distance

    dist, _, _ = point_to_polyline_distance(centre, ref.fibre(0))
    return ElasticaResult(
        pressure=pressure,
        elements=int(elements),
        centreline=centre,
        max_distance=float(dist.max()),
        max_distance_percent=100 * float(dist.max()) / length,
        steps=steps,
        simulated_time=t,
        wall_time=wall,
        kinetic_energy=ke,
    )


@dataclass(frozen=True)
class ElasticaContact:
    """PyElastica's equilibrium of a carrier whose tip rests on a flat wall.

    Attributes
    ----------
    force : float
        The wall's normal force on the tip (N): the penalty's ``k * penetration``.
    penetration : float
        The tip's penetration into the wall left by the penalty (mm).
    tip : tuple
        The fibre's tip (mm).
    elements, steps, simulated_time, wall_time, kinetic_energy
        As :class:`ElasticaResult`.
    """

    force: float
    penetration: float
    tip: tuple[float, float]
    elements: int
    steps: int
    simulated_time: float
    wall_time: float
    kinetic_energy: float


def elastica_tip_contact(
    design: Design,
    pressure: float,
    wall_height: float,
    *,
    elements: int = 40,
    stiffening: float = 100.0,
    penalty: float = 1e4,
    energy_tolerance: float = 1e-12,
    max_time: float = 50.0,
) -> ElasticaContact:
    """The carrier of ``design`` (clamped at the origin along +x, as
    :func:`elastica_shape`) at ``pressure`` (MPa) with its tip's left surface point
    resting on the flat frictionless wall ``y = wall_height`` (mm; the lumen below),
    by PyElastica's damped relaxation: the peer of :func:`fluidrod.planning.contact.contact_equilibrium`.

    The wall is a penalty on the tip's left surface point ``Q = P + (r - σh) n`` (the
    outline point of the rod model): a force ``-k (Q_y - wall_height)`` along y where it
    penetrates, with its moment about the tip node, ``k = penalty * 3 E I3 / L^3`` (the
    cantilever's tip stiffness; the penetration left is ``1/penalty`` of the tip's
    deflection against the wall), and a damper at the critical rate of the tip's mass.
    """
    ea = _elastica()
    g = design.geometry
    length = g.length
    e_mod = float(design.material.modulus(np.array([pressure]))[0])
    r_tip = float(g.radius(length))
    i3_tip = (
        np.pi / 4 * (r_tip**4 - g.cavity_radius**4)
        + np.pi * (r_tip**2 - g.cavity_radius**2) * g.fibre_offset**2
    )
    stiffness = penalty * 3.0 * e_mod * i3_tip / length**3
    offset = r_tip - g.fibre_side * g.fibre_offset  # the left surface from the fibre
    state = {"force": 0.0, "penetration": 0.0}

    class FlatWall(ea.NoForces):  # type: ignore[name-defined]
        def __init__(self) -> None:
            super().__init__()

        def apply_forces(self, system, time: float = 0.0) -> None:
            normal = system.director_collection[0, :, -1]  # d1: the left normal
            q = system.position_collection[:, -1] + offset * normal
            depth = float(q[1] - wall_height)
            if depth <= 0.0:
                state["force"], state["penetration"] = 0.0, 0.0
                return
            tip_mass = float(system.mass[-1])
            damper = 2.0 * math.sqrt(stiffness * tip_mass)
            force = stiffness * depth + damper * float(system.velocity_collection[1, -1])
            push = np.array([0.0, -max(force, 0.0), 0.0])
            system.external_forces[:, -1] += push
            state["force"], state["penetration"] = stiffness * depth, depth
            # its moment about the tip node, in the last element's frame
            torque = np.cross(offset * normal, push)
            system.external_torques[:, -1] += system.director_collection[:, :, -1] @ torque

    carrier = _cosserat_carrier(design, pressure, elements, stiffening, ((FlatWall,),))
    # the penalty's own frequency must be resolved by the time step
    tip_mass = float(carrier.rod.mass[-1])  # type: ignore[attr-defined]
    if math.sqrt(stiffness / tip_mass) * carrier.dt > 0.1:
        raise InputError(
            f"penalty {penalty:g}: too stiff for the time step (raise the elements' count "
            "or lower the penalty)"
        )
    t0 = time.perf_counter()
    t, steps, ke = _relax(carrier, energy_tolerance, max_time)
    wall = time.perf_counter() - t0
    tip = carrier.rod.position_collection[:2, -1]  # type: ignore[attr-defined]
    return ElasticaContact(
        force=float(state["force"]),
        penetration=float(state["penetration"]),
        tip=(float(tip[0]), float(tip[1])),
        elements=int(elements),
        steps=steps,
        simulated_time=t,
        wall_time=wall,
        kinetic_energy=ke,
    )
