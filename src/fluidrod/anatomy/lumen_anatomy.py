"""A planar anatomy from a 3D lumen: its walls at the centre line's height, projected.

The planar model (docs/model.md) needs an inner (modiolar) and an outer (lateral) wall in
one plane. From a 3D lumen (:class:`fluidrod.anatomy.lumen.Lumen`) they are the sections'
modiolar and lateral walls at the height of the centre line, one point per degree,
projected along the modiolar axis onto the CCS's x-y plane, and fitted as segmented walls
are (:func:`fluidrod.anatomy.wallfit.anatomy_from_points`). In projection the turns of a
real cochlea overlap (the apical turn lies above the basal one, its lateral wall inside
the basal turn's modiolar wall and, beyond about 1.3 turns, outside the modiolar wall
half a turn before): the planar walls stop 10° before the first place where they would
cross; the 3D checks (:mod:`fluidrod.planning.clearance3d`) use the whole lumen.
Lengths in mm at 1:1.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.anatomy.lumen import Lumen, PlanarPose
from fluidrod.anatomy.wallfit import anatomy_from_points
from fluidrod.errors import AnatomyError
from fluidrod.numerics.curves import crossings

__all__ = ["anatomy_from_lumen", "planar_wall_depth"]

#: The planar walls end this far (deg) before their projections would cross.
_CROSSING_MARGIN_DEG = 10.0


def planar_wall_depth(lumen: Lumen) -> float:
    """The depth (rad) up to which the projected modiolar and lateral walls neither cross
    each other nor themselves (less a margin of 10°); the lumen's whole depth if never."""
    theta = lumen.profile["theta_rad"]
    inner = lumen.wall_points("modiolar")[:, :2]
    outer = lumen.wall_points("lateral")[:, :2]
    last = len(theta) - 1
    for a, b in ((inner, inner), (outer, inner), (outer, outer)):
        i, j = crossings(a, b)
        if i.size:
            last = min(last, int(np.min(np.maximum(i, j))))
    margin = round(_CROSSING_MARGIN_DEG * (len(theta) - 1) / math.degrees(np.ptp(theta)))
    if last < len(theta) - 1:
        last = max(last - margin, 0)
    return float(theta[last])


def anatomy_from_lumen(
    lumen: Lumen,
    *,
    name: str = "segmented-3d",
    tolerance: float = 0.1,
    depth: float | None = None,
    max_degree: int = 8,
    sources: dict | None = None,
) -> Anatomy:
    """The planar anatomy of a lumen (module docstring), carrying the lumen for the 3D
    checks. ``depth`` (rad) limits the planar walls (default: as deep as they do not
    cross in projection); ``tolerance`` (mm) is the inner wall fit's."""
    theta = lumen.profile["theta_rad"]
    limit = planar_wall_depth(lumen)
    notes = []
    if depth is None:
        depth = limit
        if limit < theta[-1]:
            notes.append(
                f"planar walls to {math.degrees(limit):.0f}° of the lumen's "
                f"{math.degrees(theta[-1]):.0f}°: beyond, the turns overlap in projection "
                "(the 3D checks use the whole lumen)"
            )
    elif depth > limit + 1e-9:
        raise AnatomyError(
            f"depth: {math.degrees(depth):.4g}°; the projected walls cross beyond "
            f"{math.degrees(limit):.0f}° (turns overlap in projection)"
        )
    keep = theta <= depth
    inner = lumen.wall_points("modiolar")[keep, :2]
    outer = lumen.wall_points("lateral")[keep, :2]
    ok = np.all(np.isfinite(inner), axis=1) & np.all(np.isfinite(outer), axis=1)
    anat = anatomy_from_points(
        inner[ok],
        outer[ok],
        tolerance=tolerance,
        name=name,
        max_degree=max_degree,
        sources=sources,
    )
    fit = anat.extra["fit"]["pose"]
    pose = PlanarPose(
        float(fit["rotation_rad"]), tuple(fit["translation_mm"]), bool(fit["mirrored"])
    )
    extra = dict(anat.extra)
    extra["notes"] = [*extra.get("notes", []), *notes]
    extra["planar_walls"] = (
        "the lumen's modiolar and lateral walls at the centre line's height, one point per "
        f"degree, projected along the modiolar axis, to {math.degrees(depth):.0f}°"
    )
    return replace(
        anat,
        description=f"3D lumen ({len(lumen.faces)} triangles); planar walls: {anat.description}",
        source="3D lumen",
        extra=extra,
        lumen=lumen,
        lumen_pose=pose,
    )
