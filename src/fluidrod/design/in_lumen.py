"""Design in 3D: the offset and the insertion plane together, for the largest smallest 3D margin.

For an anatomy with a 3D lumen the planar design (:func:`fluidrod.design_carrier`)
maximises the margin to the planar walls, and its plane is then chosen for the largest
3D clearance (:func:`fluidrod.best_insertion_plane`). But the 3D clearance (to the floor
and the roof, the basilar membrane's side) usually binds first, and it depends on the
offset too: a carrier further from the modiolus sits where the scala is lower. Here the
offset is chosen for the largest

.. math:: J(a) = \\min\\big(m_{planar}(a),\\ c_{3D}(a) - c\\big),

the smaller of the planar design's smallest margin and the 3D clearance less the required
one, each offset's plane chosen for its largest 3D clearance; by the same bounded search
as the planar design's (:func:`fluidrod.design.designer.bounded_maximum`), the planar
design's offset a candidate too (so the result is never worse by ``J``). Each offset
costs a synthesis, a plan and a plane search started from the planar design's best plane
on every eighth axis point (the chosen offset's plane is then searched afresh, from the
grid on every other point, and the better kept; its 3D clearance is exact).
Lengths in mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.design.designer import (
    DesignResult,
    bounded_maximum,
    design_carrier,
    offsets_around,
)
from fluidrod.errors import InputError, UnreachableTargetError
from fluidrod.planning.clearance3d import PlanClearance3D, best_insertion_plane
from fluidrod.planning.walls import WallTables

__all__ = ["LumenDesign", "design_in_lumen"]


@dataclass(frozen=True, repr=False)
class LumenDesign:
    """A design chosen with its insertion plane for the largest smallest 3D margin.

    Attributes
    ----------
    result : DesignResult
        The chosen carrier and its plan.
    three_d : PlanClearance3D
        Its 3D clearance in its plane.
    planar : DesignResult
        The planar design (the largest planar margin).
    planar_three_d : PlanClearance3D
        The planar design's 3D clearance in its own best plane.
    evaluations : tuple of (float, float)
        Every offset tried (mm) with its ``J`` (mm).
    """

    result: DesignResult
    three_d: PlanClearance3D
    planar: DesignResult
    planar_three_d: PlanClearance3D
    evaluations: tuple[tuple[float, float], ...]

    @property
    def margin(self) -> float:
        """``J`` at the chosen offset (mm): the smaller of the planar and the 3D margin."""
        return _objective(self.result, self.three_d)

    def __repr__(self) -> str:
        return (
            f"LumenDesign(a = {self.result.offset:.4g} mm, smallest 3D clearance "
            f"{self.three_d.clearance:.3g} mm; planar design a = {self.planar.offset:.4g} mm: "
            f"{self.planar_three_d.clearance:.3g} mm)"
        )

    def to_dict(self) -> dict:
        return {
            "offset_mm": self.result.offset,
            "margin_mm": self.margin,
            "clearance_3d_mm": self.three_d.clearance,
            "planar_offset_mm": self.planar.offset,
            "planar_clearance_3d_mm": self.planar_three_d.clearance,
            "planar_margin_mm": self.planar.min_margin,
            "evaluations": [{"offset_mm": a, "margin_mm": j} for a, j in self.evaluations],
        }


def _objective(result: DesignResult, check: PlanClearance3D) -> float:
    c3 = check.clearance
    if c3 is None:
        return -math.inf
    return min(result.min_margin, c3 - check.required_clearance)


def design_in_lumen(
    anatomy: Anatomy, *, tables: WallTables | None = None, **design_inputs: object
) -> LumenDesign:
    """The offset and plane of a carrier for ``anatomy`` (which must have a lumen) with
    the largest smallest 3D margin (module docstring); ``design_inputs`` as
    :func:`fluidrod.design_carrier` takes them."""
    if anatomy.lumen is None:
        raise InputError(f"anatomy {anatomy.name!r} has no 3D lumen (fluidrod cochlea import)")
    if "offset" in design_inputs:
        raise InputError("design_in_lumen chooses the offset; do not give one")
    tables = WallTables() if tables is None else tables
    planar = design_carrier(anatomy, tables=tables, **design_inputs)  # type: ignore[arg-type]
    planar_check = best_insertion_plane(planar.design, anatomy, planar.plan)
    found: dict[float, tuple[DesignResult, PlanClearance3D]] = {
        planar.offset: (planar, planar_check)
    }

    def margin(a: float) -> float:
        if a not in found:
            try:
                result = design_carrier(
                    anatomy,
                    tables=tables,
                    offset=a,
                    **design_inputs,  # type: ignore[arg-type]
                )
            except (InputError, UnreachableTargetError):
                return -math.inf
            # (the plane searched from the planar design's, a nearby carrier's best one, on
            # every eighth axis point, 0.8 mm apart at 1:1: the mean model's designs come
            # out within 0.0002 mm of J searched on every other one, in 60 % of the time)
            check = best_insertion_plane(
                result.design, anatomy, result.plan, start=planar_check.plane, stride=8
            )
            found[a] = (result, check)
        return _objective(*found[a])

    lo, hi = offsets_around(planar)
    _, values = bounded_maximum(margin, lo, hi, 1e-3 * planar.design.length)
    values[planar.offset] = _objective(planar, planar_check)
    best = max((a for a in values if a in found), key=lambda a: values[a])
    result, check = found[best]
    if best != planar.offset:  # the chosen offset's plane searched afresh, the better kept
        full = best_insertion_plane(result.design, anatomy, result.plan)
        if _objective(result, full) > _objective(result, check):
            check = full
            values[best] = _objective(result, check)
    return LumenDesign(
        result=result,
        three_d=check,
        planar=planar,
        planar_three_d=planar_check,
        evaluations=tuple(sorted(values.items())),
    )
