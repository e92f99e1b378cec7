"""A carrier designed to reach an angular insertion depth: its length chosen for it.

Surgeons ask for a depth (say 360°, one turn from the round window), not a length. The
fully inserted carrier's tip lies near its fibre target, the inner wall's parallel at the
offset ``a``, whose arc length exceeds the inner wall's by ``a`` times the wall's
turning. The length is found by a few secant steps on the achieved depth: the first
guess is the inner wall's length to that depth, each next one moves the length by the
missing depth times the wall's local ``ds/dtheta`` (its radius of curvature plus the
offset), the achieved depth being that of the designed carrier's tip in its own plan
(:func:`fluidrod.planning.schedule.schedule_depths`). Lengths in mm, angles in rad.
"""

from __future__ import annotations

import math

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.anatomy.depth import angular_depth, inner_length_at_depth
from fluidrod.design.designer import PAPER_INPUTS, DesignResult, design_carrier
from fluidrod.errors import InputError
from fluidrod.planning.schedule import schedule_depths

__all__ = ["DEPTH_TOLERANCE", "design_to_depth"]

#: How close (rad) the designed carrier's tip comes to the asked depth: 1°.
DEPTH_TOLERANCE = math.radians(1.0)


def design_to_depth(
    anatomy: Anatomy, depth: float, *, iterations: int = 4, **design_inputs: object
) -> tuple[DesignResult, float]:
    """The carrier (as :func:`fluidrod.design_carrier` with ``design_inputs``) whose tip
    reaches the angular depth ``depth`` (rad) at full insertion, and the depth it reaches
    (rad; within :data:`DEPTH_TOLERANCE` where the walls allow, else the nearest found in
    ``iterations`` designs)."""
    if "length" in design_inputs and design_inputs["length"] is not None:
        raise InputError("design: give a depth or a length, not both")
    design_inputs.pop("length", None)
    scale = float(design_inputs.get("scale", PAPER_INPUTS["scale"]))  # type: ignore[arg-type]
    anat = anatomy.at_scale(scale)
    inner = anat.inner
    length = inner_length_at_depth(anat, depth)
    longest = float(inner.s[-1] - inner.s[0])
    best: tuple[float, DesignResult, float] | None = None
    for _ in range(iterations):
        length = min(max(length, 1e-3 * longest), longest)
        result = design_carrier(anatomy, length=length, **design_inputs)  # type: ignore[arg-type]
        reached = math.radians(schedule_depths(anatomy, result.plan)[-1])
        miss = depth - reached
        if best is None or abs(miss) < abs(best[0]):
            best = (miss, result, reached)
        if abs(miss) <= DEPTH_TOLERANCE:
            break
        # the wall's ds/dtheta at the tip's depth, plus the offset
        along = angular_depth(anat, inner.points)
        k = int(np.clip(np.searchsorted(along, reached), 1, len(along) - 1))
        ds_dtheta = (inner.s[k] - inner.s[k - 1]) / max(along[k] - along[k - 1], 1e-9)
        step = miss * (ds_dtheta + result.offset)
        if length >= longest and step > 0:
            break  # the walls end before that depth
        length += step
    assert best is not None
    return best[1], best[2]
