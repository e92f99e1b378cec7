r"""Robust design: the offset with the largest probability of staying clear despite the lab's tolerances.

The nominal design (:func:`fluidrod.design_carrier`) maximises the smallest margin of the
unperturbed plan. Under the tolerances of :class:`fluidrod.planning.uncertainty.Uncertainty`
that carrier may stay clear in far fewer insertions than its margin suggests: the margin
it maximises may sit at one wall while the perturbations push towards the other. Here the
offset ``a`` is chosen for the largest **probability that every step keeps the required
clearance** over ``count`` perturbed insertions of each candidate's own centred plan.

* **Common random numbers**: one set of perturbations (drawn once from ``seed``) serves
  every candidate offset, so the objective changes with the offset only, and the same
  seed gives the same design.
* **A smooth objective**: the fraction of clear insertions is a step function of ``a``
  (it changes by ``1/count`` at a time); the search maximises its smoothed version, the
  mean of :math:`\Phi(m_k / \tau)` over the perturbations' smallest margins :math:`m_k`
  with :math:`\tau` = 0.5 % of the required clearance (it tends to the fraction as
  :math:`\tau \to 0`), then reports the plain fraction.
* **The search**: the same bounded search as the nominal design's
  (:func:`fluidrod.design.designer.bounded_maximum`: a coarse bracket, then bounded
  Brent) over the offsets the base allows; the nominal offset is a candidate too, so the
  robust design's P(clear) is never below the nominal one's (on these perturbations).

Where some offsets tried reach the target (default 95 %), the one of them with the
largest nominal smallest margin is chosen; else the one with the largest P(clear), and
``feasible_robust`` is False. Lengths in mm, pressures MPa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.design.designer import (
    DesignResult,
    bounded_maximum,
    design_carrier,
    offsets_around,
)
from fluidrod.errors import InputError
from fluidrod.planning.uncertainty import (
    DEFAULT_UNCERTAINTY,
    Perturbations,
    Robustness,
    Uncertainty,
    plan_robustness,
)
from fluidrod.planning.walls import WallTables

__all__ = ["RobustDesign", "design_robust"]

#: The smoothing width of the objective, relative to the required clearance.
SMOOTHING = 0.005


@dataclass(frozen=True, repr=False)
class RobustDesign:
    """A robust design and the nominal one it was compared with.

    Attributes
    ----------
    result : DesignResult
        The chosen carrier and its (centred) plan.
    robustness : Robustness
        Its plan under the perturbations.
    nominal : DesignResult
        The nominal design (the largest smallest margin).
    nominal_robustness : Robustness
        The nominal plan under the same perturbations.
    target : float
        The P(clear) asked for.
    evaluations : tuple of (float, float)
        Every offset tried (mm) with its smoothed P(clear).
    """

    result: DesignResult
    robustness: Robustness
    nominal: DesignResult
    nominal_robustness: Robustness
    target: float
    evaluations: tuple[tuple[float, float], ...]

    @property
    def feasible_robust(self) -> bool:
        """The chosen design's P(clear) reaches the target."""
        return self.robustness.probability_clear >= self.target

    def __repr__(self) -> str:
        return (
            f"RobustDesign(a = {self.result.offset:.4g} mm, P(clear) "
            f"{self.robustness.probability_clear:.3f} (nominal a = {self.nominal.offset:.4g} mm: "
            f"{self.nominal_robustness.probability_clear:.3f}), target {self.target:.2f})"
        )

    def to_dict(self) -> dict:
        ci = self.robustness.intervals()
        return {
            "target": self.target,
            "feasible_robust": self.feasible_robust,
            "offset_mm": self.result.offset,
            "p_clear": self.robustness.probability_clear,
            "p_clear_ci": list(ci["clear"]),
            "p_contact_free": self.robustness.probability_contact_free,
            "p_contact_free_ci": list(ci["contact_free"]),
            "nominal_offset_mm": self.nominal.offset,
            "nominal_p_clear": self.nominal_robustness.probability_clear,
            "nominal_min_margin_mm": self.nominal.min_margin,
            "min_margin_mm": self.result.min_margin,
            "perturbations": self.robustness.count,
            "evaluations": [{"offset_mm": a, "p_clear_smoothed": p} for a, p in self.evaluations],
        }


def design_robust(
    anatomy: Anatomy,
    *,
    target: float = 0.95,
    uncertainty: Uncertainty = DEFAULT_UNCERTAINTY,
    count: int = 1000,
    seed: int = 0,
    tables: WallTables | None = None,
    **design_inputs: object,
) -> RobustDesign:
    """The robust design of a carrier for ``anatomy`` (module docstring); ``design_inputs``
    as :func:`fluidrod.design_carrier` takes them (kind, scale, length, clearance, ...)."""
    if not (isinstance(target, float | int) and 0.0 < float(target) < 1.0):
        raise InputError(f"target: {target!r}; expected a probability between 0 and 1")
    if isinstance(count, bool) or not isinstance(count, int) or count < 10:
        raise InputError(f"perturbations: {count!r}; a robust design needs at least 10")
    if "offset" in design_inputs:
        raise InputError("design_robust chooses the offset; do not give one")
    tables = WallTables() if tables is None else tables
    nominal = design_carrier(anatomy, tables=tables, **design_inputs)  # type: ignore[arg-type]
    scale = nominal.design.scale
    pert = Perturbations.sample(uncertainty, count, np.random.default_rng(seed), scale)
    tau = max(SMOOTHING * nominal.plan.required_clearance, 1e-6 * nominal.design.length)
    found: dict[float, tuple[DesignResult, Robustness]] = {}

    def robust_at(a: float) -> tuple[DesignResult, Robustness]:
        if a not in found:
            result = design_carrier(
                anatomy,
                tables=tables,
                offset=a,
                **design_inputs,  # type: ignore[arg-type]
            )
            found[a] = (
                result,
                plan_robustness(
                    result.design,
                    anatomy,
                    result.plan,
                    uncertainty=uncertainty,
                    perturbations=pert,
                    tables=tables,
                ),
            )
        return found[a]

    def smoothed(a: float) -> float:
        try:
            _, robust = robust_at(a)
        except InputError:
            return -math.inf
        return float(np.mean(ndtr(robust.smallest_margin / tau)))

    lo, hi = offsets_around(nominal)
    xatol = 1e-3 * nominal.design.length
    _, values = bounded_maximum(smoothed, lo, hi, xatol)
    values[nominal.offset] = smoothed(nominal.offset)
    tried = [a for a in values if a in found]
    reaching = [a for a in tried if found[a][1].probability_clear >= target]
    if reaching:  # the largest nominal margin among the offsets that reach the target
        best = max(reaching, key=lambda a: found[a][0].min_margin)
    else:  # the largest P(clear) (the smoothed value breaks its ties)
        best = max(tried, key=lambda a: (found[a][1].probability_clear, values[a]))
    result, robust = found[best]
    return RobustDesign(
        result=result,
        robustness=robust,
        nominal=nominal,
        nominal_robustness=found[nominal.offset][1],
        target=float(target),
        evaluations=tuple(sorted(values.items())),
    )
