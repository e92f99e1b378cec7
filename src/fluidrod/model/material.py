"""Effective Young's modulus of the silicone: constant or pressure dependent (docs/model.md, rod model; docs/calibration.md).

Moduli and pressures in MPa.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fluidrod.errors import DesignError, InputError
from fluidrod.units import as_internal

__all__ = ["ConstantModulus", "Material", "TabulatedModulus"]


class Material(Protocol):
    """A material gives the effective modulus ``E(p)`` (MPa) at pressure ``p`` (MPa)."""

    @property
    def name(self) -> str: ...

    def modulus(self, pressure: ArrayLike) -> NDArray[np.float64]: ...

    def to_dict(self) -> dict: ...


@dataclass(frozen=True)
class ConstantModulus:
    """A constant effective Young's modulus ``E`` (MPa); the paper: 0.826 MPa."""

    youngs_modulus: float
    name: str = ""

    def __post_init__(self) -> None:
        value = as_internal(self.youngs_modulus, "modulus", "material.modulus")
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)):
            raise DesignError(f"material.modulus: {value!r}; expected a modulus in MPa")
        object.__setattr__(self, "youngs_modulus", float(value))
        if not (np.isfinite(self.youngs_modulus) and self.youngs_modulus > 0):
            raise DesignError(
                f"material.modulus: {self.youngs_modulus!r} MPa; expected a positive modulus"
            )

    def modulus(self, pressure: ArrayLike) -> NDArray[np.float64]:
        """``E`` (MPa), broadcast to the shape of ``pressure``."""
        return np.full(np.shape(pressure), self.youngs_modulus, dtype=float)

    def to_dict(self) -> dict:
        out = {"modulus": f"{self.youngs_modulus:.12g} MPa"}
        if self.name:
            out["name"] = self.name
        return out


@dataclass(frozen=True)
class TabulatedModulus:
    """``E(p)`` from a table (MPa over MPa), linearly interpolated.

    Asking for a pressure outside the table is an error (no extrapolation), except
    for ``p`` below the first entry when that entry is 0.
    """

    pressures: NDArray[np.float64]
    moduli: NDArray[np.float64]
    name: str = ""

    def __post_init__(self) -> None:
        p = np.asarray(self.pressures, dtype=float)
        e = np.asarray(self.moduli, dtype=float)
        object.__setattr__(self, "pressures", p)
        object.__setattr__(self, "moduli", e)
        if p.ndim != 1 or p.shape != e.shape or len(p) < 1:
            raise DesignError("material.table: pressures and moduli must be equal-length lists")
        if not (np.all(np.isfinite(p)) and np.all(np.isfinite(e))):
            raise DesignError("material.table: non-finite numbers")
        if np.any(np.diff(p) <= 0):
            raise DesignError("material.table: pressures must increase strictly")
        if np.any(e <= 0):
            raise DesignError("material.table: moduli must be positive")

    def modulus(self, pressure: ArrayLike) -> NDArray[np.float64]:
        """``E(p)`` (MPa) by linear interpolation; error outside the table."""
        p = np.asarray(pressure, dtype=float)
        lo, hi = self.pressures[0], self.pressures[-1]
        tol = 1e-9 * max(abs(hi), 1e-12)
        if (
            np.any(p > hi + tol)
            or np.any(p < min(lo, 0.0) - tol)
            or (lo > 0 and np.any(p < lo - tol))
        ):
            bad = p[(p > hi + tol) | (p < lo - tol)]
            raise InputError(
                f"material: pressure {float(bad.flat[0]) * 10:.4g} bar is outside the E(p) "
                f"table ({lo * 10:.4g} to {hi * 10:.4g} bar)"
            )
        if len(self.pressures) == 1:
            return np.full(p.shape, self.moduli[0])
        return np.interp(p, self.pressures, self.moduli)

    def to_dict(self) -> dict:
        out: dict = {
            "table": {
                "pressure_bar": [float(v) * 10 for v in self.pressures],
                "modulus_MPa": [float(v) for v in self.moduli],
            }
        }
        if self.name:
            out["name"] = self.name
        return out
