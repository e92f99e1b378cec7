"""The walls a plan is computed against, built once and passed on explicitly.

A plan reads the distance to the walls from tables (a regular grid near each wall,
exact-noded, :meth:`fluidrod.numerics.curves.WallDistance.build_field`), and clips the
walls to the part the carrier can face (:func:`fluidrod.planning.stylet.facing_walls`).
Building them takes about as long as a 10-step plan that reads them. A
:class:`WallTables` keeps what was built, keyed by the walls' content (their points, the
scale, the carrier's length, the tables' box and spacing), never by object identity:
pass one to :func:`fluidrod.plan_insertion`, :func:`fluidrod.planning.insertion.best_margins`,
:func:`fluidrod.planning.insertion.plan_walls`,
:func:`fluidrod.planning.contact.carrier_contact` and
:func:`fluidrod.design.designer.design_carrier` to build them once for many plans of one
patient (a design search does, over its offsets; a trial, per patient). Without one,
each call builds its own.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any, TypeVar

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy

__all__ = ["WallTables", "walls_key"]

T = TypeVar("T")


def walls_key(anatomy: Anatomy) -> tuple:
    """What identifies an anatomy's walls (name, scale and a hash of their points)."""
    walls = [anatomy.inner] + ([anatomy.outer] if anatomy.outer is not None else [])
    return (
        anatomy.name,
        anatomy.scale,
        *(hash(np.ascontiguousarray(w.points).tobytes()) for w in walls),
    )


class WallTables:
    """What the plans of one patient share: tables and clipped walls by content key."""

    def __init__(self) -> None:
        self._built: dict[Hashable, Any] = {}

    def get(self, key: Hashable, build: Callable[[], T]) -> T:
        """The entry of ``key``, built by ``build()`` on first use."""
        if key not in self._built:
            self._built[key] = build()
        return self._built[key]

    def __repr__(self) -> str:
        return f"WallTables({len(self._built)} entries)"
