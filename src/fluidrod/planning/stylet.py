"""Where the stylet puts the carrier, and which walls it can face (docs/model.md, insertion).

The stylet holds the proximal part straight and stays put; the free part is clamped at
the stylet tip, which sits on the inner wall's normal at arc length ``position`` of the
inner wall, at the offset ``a`` lateral of it, tangent to the wall there. Used by the
insertion planner and by the contact model alike. Lengths in mm, angles in rad.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import InputError
from fluidrod.numerics.curves import PlanarCurve
from fluidrod.planning.walls import WallTables, walls_key

__all__ = ["FACING_MARGIN", "facing_walls", "stylet_tip"]


def stylet_tip(
    anatomy: Anatomy, offset: float, position: float
) -> tuple[tuple[float, float], float]:
    """The stylet tip (mm) and the clamp's tangent angle (rad): on the inner wall's normal
    at its arc length ``position`` (mm), ``offset`` (mm) lateral of it."""
    if not (anatomy.inner.s[0] <= position < anatomy.inner.s[-1]):
        raise InputError(f"stylet_position: {position:g} mm is outside the inner wall")
    x0, y0, t0 = anatomy.inner.at(position)
    origin = (float(x0 + offset * math.sin(t0)), float(y0 - offset * math.cos(t0)))
    return origin, float(t0)


#: How far (rad) the walls are followed beyond the turn a carrier reaches on its target.
FACING_MARGIN = math.pi / 2


def facing_walls(
    anat: Anatomy,
    offset: float,
    stylet_position: float,
    length: float,
    tables: WallTables | None = None,
) -> tuple[Anatomy, float]:
    """The walls up to ``FACING_MARGIN`` beyond the turn the carrier reaches on its target.

    On a wall drawn over (nearly) a full turn, the next turn passes close to the first
    one, and the nearest wall point to a carrier point could lie on it, on the wrong side
    of the lumen. The carrier can only face the part of each wall it reaches: following
    its target from the stylet tip over its length, it turns by at most ``θ_reach``, the
    turn of the inner wall over that length from the stylet's foot (a target lateral of
    the wall is longer per turn; so the walls are the same for every offset); the walls
    are used up to ``θ_reach + FACING_MARGIN`` of turn (rounded up to 10°), and never
    more than three quarters of a turn past the stylet. Returns the clipped anatomy and
    the length (mm) of the fibre target. ``tables`` keeps them for the next call with
    the same walls and inputs (:class:`fluidrod.planning.walls.WallTables`).
    """
    key = ("facing", walls_key(anat), offset, stylet_position, length)
    return (WallTables() if tables is None else tables).get(
        key, lambda: _facing_walls(anat, offset, stylet_position, length)
    )


def _facing_walls(
    anat: Anatomy, offset: float, stylet_position: float, length: float
) -> tuple[Anatomy, float]:
    target = anat.fibre_target(offset)
    # the turn reached along the inner wall itself: a fibre target lateral of it is
    # longer per turn, so this bounds every offset's reach, and the walls a design
    # search faces (and the tables built for them) are the same for all its offsets
    inner = anat.inner
    reach = float(np.interp(stylet_position + length, inner.s, inner.theta))
    # in the plane, a wall more than three quarters of a turn past the stylet comes back
    # over the region the carrier starts in (the turns of a real cochlea are stacked in
    # height, not in the plane), so it is never used beyond that
    theta0 = float(np.interp(stylet_position, anat.inner.s, anat.inner.theta))
    # (up to the next 10 degrees: nearby offsets of a design search face the same walls)
    step = math.pi / 18
    limit = min(math.ceil((reach + FACING_MARGIN) / step) * step, theta0 + 1.5 * math.pi)

    def clip(curve):
        if curve is None or curve.theta[-1] <= limit:
            return curve
        keep = curve.theta <= limit
        return PlanarCurve(
            *(getattr(curve, k)[keep] for k in ("s", "x", "y", "theta", "curvature"))
        )

    return replace(anat, inner=clip(anat.inner), outer=clip(anat.outer)), target.length
