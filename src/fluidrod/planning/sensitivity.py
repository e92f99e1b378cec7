"""Which tolerance makes a plan fail, and how tight each would have to be (docs/trial.md).

A plan's probability of staying clear (:func:`fluidrod.planning.uncertainty.plan_robustness`)
falls short of a target because of one or more of the five perturbations: the modulus,
the pump's pressure, the stylet's stop, the moulded radius and the segmented walls. This
module answers two questions with the **same** perturbations throughout (common random
numbers: each perturbation's standard-normal draws are drawn once and only rescaled, so
that two answers differ by the change asked about, not by sampling noise):

* **one at a time**: P(clear) with each perturbation alone (the others exact) and with
  each left out (the others at their SDs). The **limiting** perturbation is the one whose
  removal raises P(clear) the most. (One at a time, not a variance decomposition: the
  question a lab asks is "what if we made this one exact", and with five inputs it costs
  ten evaluations; interactions show as alone and left-out effects that do not add up.)
* **the tolerance that reaches the target**: for each perturbation, the largest SD, at
  most the present one, at which P(clear) with all five reaches the target, found by
  bisection on the SD's factor (P(clear) grows as one SD shrinks, up to sampling noise,
  which the common draws keep small); None where even that input exact leaves P(clear)
  below the target: that input alone cannot get there;
* **all together**: the largest common factor on all five SDs (at most 1) that reaches the
  target, by the same bisection (None where even the exact inputs do not: the nominal
  plan itself is not clear).

Lengths at 1:1 in mm, the pressure in bar, the modulus as a relative SD.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.errors import InputError
from fluidrod.model.design import Design
from fluidrod.planning.insertion import InsertionPlan
from fluidrod.planning.uncertainty import (
    DEFAULT_UNCERTAINTY,
    Perturbations,
    Uncertainty,
    plan_robustness,
)
from fluidrod.planning.walls import WallTables
from fluidrod.units import BAR

__all__ = ["PERTURBATIONS", "InputSensitivity", "ToleranceAdvice", "tolerance_advice"]

#: The perturbations, their words and the unit of their SDs.
PERTURBATIONS = {
    "modulus": ("the modulus", "%"),
    "pressure": ("the pump's pressure", "bar"),
    "stylet": ("the stylet's stop", "mm"),
    "radius": ("the moulded radius", "mm"),
    "walls": ("the segmented walls", "mm"),
}


def _shown(name: str, sd: float) -> float:
    """An SD in the unit of :data:`PERTURBATIONS` (the modulus in %, the pressure in bar)."""
    if name == "modulus":
        return 100.0 * sd
    if name == "pressure":
        return sd / BAR
    return sd


@dataclass(frozen=True)
class InputSensitivity:
    """One perturbation's effect (SDs in :data:`PERTURBATIONS`' units, lengths at 1:1).

    Attributes
    ----------
    name : str
        A key of :data:`PERTURBATIONS`.
    sd : float
        Its present SD.
    p_alone : float
        P(clear) with it alone perturbed.
    p_without : float
        P(clear) with all but it perturbed.
    sd_for_target : float or None
        The largest SD (at most ``sd``) at which P(clear) with all reaches the target;
        None where it cannot (``p_without`` is below the target).
    """

    name: str
    sd: float
    p_alone: float
    p_without: float
    sd_for_target: float | None

    @property
    def unit(self) -> str:
        return PERTURBATIONS[self.name][1]

    def advice(self, target: float, met: bool) -> str:
        """One sentence for the lab."""
        what, unit = PERTURBATIONS[self.name]
        if met:
            return f"{what}: {self.sd:.3g} {unit} SD is enough for {100 * target:.0f} %"
        if self.sd_for_target is None:
            return f"{what}: even exact, the others leave P(clear) at {100 * self.p_without:.1f} %"
        return (
            f"{what} within {self.sd_for_target:.2g} {unit} SD (now {self.sd:.3g} {unit}) "
            f"reaches {100 * target:.0f} %"
        )

    def to_dict(self) -> dict:
        return {
            "perturbation": self.name,
            "unit": self.unit,
            "sd": self.sd,
            "p_alone": self.p_alone,
            "p_without": self.p_without,
            "sd_for_target": self.sd_for_target,
        }


@dataclass(frozen=True)
class ToleranceAdvice:
    """The one-at-a-time sensitivity of a plan and the tolerances that reach ``target``.

    Attributes
    ----------
    target : float
        The P(clear) asked for.
    p_clear : float
        With every perturbation at its SD.
    count, seed : int
        The perturbations (common to every evaluation) and their seed.
    inputs : tuple of InputSensitivity
    common_factor : float or None
        The largest factor on every SD at once (at most 1) that reaches the target; None
        where none does.
    """

    target: float
    p_clear: float
    count: int
    seed: int
    inputs: tuple[InputSensitivity, ...]
    common_factor: float | None = None

    @property
    def met(self) -> bool:
        return self.p_clear >= self.target

    @property
    def limiting(self) -> str:
        """The perturbation whose removal raises P(clear) the most."""
        return max(self.inputs, key=lambda i: i.p_without).name

    def sentences(self) -> list[str]:
        out = [i.advice(self.target, self.met) for i in self.inputs]
        if not self.met:
            if self.common_factor is None:
                out.append(
                    "no tightening of the tolerances reaches it: the plan itself is not clear"
                )
            else:
                out.append(
                    f"all five together: every SD at {100 * self.common_factor:.0f} % of "
                    f"today's reaches {100 * self.target:.0f} %"
                )
        return out

    def to_frame(self) -> Any:
        """One row per perturbation (:meth:`InputSensitivity.to_dict`'s keys): a pandas
        DataFrame."""
        from fluidrod.display import data_frame

        rows = [i.to_dict() for i in self.inputs]
        return data_frame(list(rows[0]), [list(r.values()) for r in rows])

    def to_dict(self) -> dict:
        return {
            "target": self.target,
            "p_clear": self.p_clear,
            "perturbations": self.count,
            "seed": self.seed,
            "met": self.met,
            "limiting": self.limiting,
            "inputs": [i.to_dict() for i in self.inputs],
            "common_factor": self.common_factor,
            "advice": self.sentences(),
        }


def _scaled(base: Perturbations, factors: dict[str, float]) -> Perturbations:
    """``base`` with each named perturbation's draws times its factor."""
    return replace(base, **{name: getattr(base, name) * f for name, f in factors.items()})


def tolerance_advice(
    design: Design,
    anatomy: Anatomy,
    plan: InsertionPlan,
    *,
    target: float = 0.95,
    uncertainty: Uncertainty = DEFAULT_UNCERTAINTY,
    count: int = 1000,
    seed: int = 0,
    bisections: int = 6,
    tables: WallTables | None = None,
) -> ToleranceAdvice:
    """The sensitivity of ``plan`` and the tolerances that reach ``target`` (module
    docstring); ``bisections`` halvings of each SD's factor (6: to 1/64 of the SD)."""
    if not (isinstance(target, float | int) and 0.0 < float(target) < 1.0):
        raise InputError(f"target: {target!r}; expected a probability between 0 and 1")
    if count < 1:
        raise InputError(f"perturbations: {count}; tolerance advice needs at least 1")
    tables = WallTables() if tables is None else tables
    base = Perturbations.sample(uncertainty, count, np.random.default_rng(seed), plan.scale)
    names = [f.name for f in fields(Uncertainty)]

    def p_clear(factors: dict[str, float]) -> float:
        pert = _scaled(base, factors)
        return plan_robustness(
            design, anatomy, plan, perturbations=pert, tables=tables
        ).probability_clear

    def largest_factor(names_scaled: list[str]) -> float:
        """The largest factor in [0, 1] on ``names_scaled``' SDs that reaches the target
        (to 2^-bisections), given that 0 does and 1 does not."""
        lo, hi = 0.0, 1.0
        for _ in range(bisections):
            middle = 0.5 * (lo + hi)
            if p_clear(dict.fromkeys(names_scaled, middle)) >= target:
                lo = middle
            else:
                hi = middle
        return lo

    everything = p_clear({})
    common: float | None = 1.0
    if everything < target:
        exact = p_clear(dict.fromkeys(names, 0.0))
        common = largest_factor(names) if exact >= target else None
    rows = []
    for name in names:
        sd = float(getattr(uncertainty, name))
        alone = p_clear({other: 0.0 for other in names if other != name})
        without = p_clear({name: 0.0})
        needed: float | None
        if everything >= target:
            needed = sd
        elif without < target or sd == 0.0:
            needed = None
        else:  # P(clear) reaches the target between factor 0 (exact) and 1 (as now)
            needed = largest_factor([name]) * sd
        rows.append(
            InputSensitivity(
                name=name,
                sd=_shown(name, sd),
                p_alone=alone,
                p_without=without,
                sd_for_target=None if needed is None else _shown(name, needed),
            )
        )
    if not math.isfinite(everything):
        raise InputError("tolerance advice: no perturbation was evaluated")
    return ToleranceAdvice(
        target=float(target),
        p_clear=everything,
        count=count,
        seed=seed,
        inputs=tuple(rows),
        common_factor=common,
    )
