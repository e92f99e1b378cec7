r"""Angular insertion depth: how far round the cochlea a point lies, in degrees from the round window.

The surgeon's measure of how deep a carrier is inserted is its tip's **angular depth**:
the angle about the modiolar axis from the round window (0° at the round window, 360°
after one turn). It is defined here in one of two ways, by what the anatomy knows:

* **with a 3D lumen** (an anatomy imported from a segmentation): the polar angle about
  the modiolar axis in the cochlear coordinate system (the lumen's frame), from the
  round window's direction, unwrapped along the path from its base to its tip (so a
  point past one turn reads more than 360°);
* **planar walls only**: a planar anatomy has no modiolar axis. The depth is the turning
  of the inner (modiolar) wall's tangent from its start to the wall point nearest the
  point, :math:`\theta(s) - \theta(0)`. For a logarithmic spiral this is exactly the
  polar angle about its pole (the angle between a log spiral's radius and its tangent is
  constant); for the Escudé model it is the model's own angle by construction (the
  lateral wall is written as a function of its tangent's turning); for other spirals it
  differs from a polar angle about a chosen centre by how far the spiral's pitch angle
  changes between the round window and the point (a few degrees in the basal turn).

Lengths in mm (at the anatomy's scale), angles in rad.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import InputError

__all__ = ["angular_depth", "duct_length", "inner_length_at_depth"]

FloatArray = NDArray[np.float64]


def angular_depth(anatomy: Anatomy, path: ArrayLike) -> FloatArray:
    """Angular depth (rad) of each point of ``path`` ((N, 2) mm in the anatomy frame at
    the anatomy's scale), a polyline that runs from the base towards the apex (a carrier's
    axis or fibre, say); see the module docstring for the two definitions."""
    p = np.asarray(path, dtype=float)
    if p.ndim != 2 or p.shape[1] != 2 or not len(p):
        raise InputError(f"path: shape {p.shape}; expected (N, 2) points in mm")
    if not np.all(np.isfinite(p)):
        raise InputError("path: not every point is finite")
    if anatomy.lumen is not None and anatomy.lumen_pose is not None:
        return anatomy.lumen.path_depth(anatomy.lumen_pose.to_ccs_xy(p / anatomy.scale))
    inner = anatomy.inner
    turning = np.abs(inner.theta - inner.theta[0])
    return _followed_turning(p, inner.points, turning)


#: How far (rad) the nearest wall point may move between two points of a path.
_FOLLOW = math.pi / 2


def _followed_turning(path: FloatArray, wall: FloatArray, turning: FloatArray) -> FloatArray:
    """The wall's ``turning`` (rad, per vertex) at the wall vertex nearest each point of
    ``path`` (mm), followed along the path: the first point's within a quarter turn of
    the wall's start, each next one's within a quarter turn of the previous (past one
    turn the apical part of a wall lies inside the basal part, and the nearest point
    alone would jump back a turn)."""
    out = np.empty(len(path))
    previous = 0.0
    for i, point in enumerate(path):
        d2 = np.sum((wall - point) ** 2, axis=1)
        d2[np.abs(turning - previous) > _FOLLOW] = np.inf
        previous = out[i] = turning[int(np.argmin(d2))]
    return out


def inner_length_at_depth(anatomy: Anatomy, depth: float) -> float:
    """The inner wall's arc length (mm, at the anatomy's scale) from its start to the
    angular depth ``depth`` (rad) (the first length a carrier along that wall needs to
    reach it); an error where the wall does not reach so deep."""
    inner = anatomy.inner
    reach = angular_depth(anatomy, inner.points)
    if not (math.isfinite(depth) and depth > 0):
        raise InputError(f"depth: {math.degrees(depth):g}°; expected a positive angle")
    deepest = float(np.max(reach))
    if depth > deepest:
        raise InputError(
            f"depth: {math.degrees(depth):.0f}°; the inner wall of {anatomy.name} reaches "
            f"{math.degrees(deepest):.0f}° only"
        )
    # the first wall point at that depth (the depth along the wall need not be monotone
    # where the projected walls of a 3D lumen wobble)
    k = int(np.argmax(reach >= depth))
    if k == 0:
        return float(inner.s[0])
    d0, d1 = reach[k - 1], reach[k]
    t = 0.0 if d1 == d0 else (depth - d0) / (d1 - d0)
    return float(inner.s[k - 1] + t * (inner.s[k] - inner.s[k - 1]) - inner.s[0])


def duct_length(anatomy: Anatomy) -> tuple[float | None, str]:
    """The cochlear duct length (mm at 1:1) and what it was measured on: the 3D lumen's
    lateral wall where there is a lumen, else the planar outer (lateral) wall as drawn
    (None where there is none)."""
    if anatomy.lumen is not None:
        return anatomy.lumen.duct_length("lateral"), "lateral wall of the 3D lumen"
    if anatomy.outer is None:
        return None, "no lateral wall"
    depth = math.degrees(float(np.max(angular_depth(anatomy, anatomy.outer.points))))
    return (
        anatomy.outer.length / anatomy.scale,
        f"the planar lateral wall as drawn, to {depth:.0f}°",
    )
