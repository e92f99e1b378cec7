"""Measured test data of silicones: stretch and nominal stress from the files labs have.

Two formats, detected from the file:

* the **Soft Robotics Materials Database** (Marechal et al., Soft Robotics 8(3) 284-297,
  2021, doi:10.1089/soro.2019.0115; its data under ODbL 1.0 / DbCL 1.0): semicolon
  separated, a block of ``PARAMETER;INFO;URL`` rows, an empty row, then the columns
  ``Time (s);True Strain;True Stress (MPa);Engineering Strain;Engineering Stress (MPa)``
  to failure. The stretch is 1 + the engineering strain, the nominal stress the
  engineering stress;
* a plain CSV with a unit in the headers: ``stretch`` or ``strain`` (engineering strain:
  a fraction, or ``strain [%]``) and ``stress [MPa]`` (``kPa``, ``psi``, ...) as nominal
  stress, or ``true stress [unit]`` with ``true strain`` (converted: ``P = sigma /
  lambda`` for an incompressible uniaxial specimen, ``lambda = exp(true strain)``).

Units: stress MPa, stretch dimensionless.
"""

from __future__ import annotations

import csv
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from fluidrod.errors import InputError
from fluidrod.io.tables import read_text
from fluidrod.units import parse_quantity

__all__ = ["TestData", "read_test_data"]

FloatArray = NDArray[np.float64]
TESTS = ("uniaxial", "biaxial", "shear")


@dataclass(frozen=True)
class TestData:
    """A test's stretch and nominal stress, and what the file says about it."""

    __test__ = False  # not a pytest class

    test: str
    stretch: FloatArray = field(repr=False)
    stress: FloatArray = field(repr=False)
    source: str
    metadata: dict = field(default_factory=dict)

    def limited(self, max_stretch: float | None) -> TestData:
        """The points up to ``max_stretch`` (all if None)."""
        if max_stretch is None:
            return self
        keep = self.stretch <= max_stretch
        if keep.sum() < 3:
            raise InputError(
                f"{self.source}: fewer than 3 points up to a stretch of {max_stretch:g}"
            )
        return TestData(
            self.test,
            self.stretch[keep],
            self.stress[keep],
            self.source,
            {**self.metadata, "max_stretch": max_stretch},
        )


def _unit_of(header: str) -> str | None:
    m = re.search(r"[\[(]\s*([^\])]+?)\s*[\])]", header)
    if m:
        return m.group(1)
    if "_" in header:
        return header.rsplit("_", 1)[1]
    return None


def read_test_data(path: str | Path, test: str = "uniaxial") -> TestData:
    """Read a test file (see module docstring); errors name the file and the column."""
    if test not in TESTS:
        raise InputError(f"test: {test!r}; expected {', '.join(TESTS)}")
    p = Path(path)
    text = read_text(p, "CSV file", "a test file", encoding="utf-8-sig")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{p}: empty file")
    delimiter = ";" if lines[0].count(";") > lines[0].count(",") else ","
    rows = [[c.strip() for c in r] for r in csv.reader(lines, delimiter=delimiter)]
    # the header: the first row that names a stress column; rows before it are metadata
    start = next((i for i, r in enumerate(rows) if any("stress" in c.lower() for c in r)), None)
    if start is None:
        raise InputError(
            f"{p}: no stress column; expected e.g. 'stretch, stress [MPa]' or the Soft "
            "Robotics Materials Database's columns"
        )
    metadata = {r[0]: r[1] for r in rows[:start] if len(r) >= 2 and r[0] and r[0] != "PARAMETER"}
    header = rows[start]
    low = [h.lower() for h in header]
    data = rows[start + 1 :]
    if len(data) < 3:
        raise InputError(f"{p}: fewer than 3 rows of data")

    def column(i: int, what: str) -> FloatArray:
        try:
            values = np.array([float(r[i]) for r in data])
        except (ValueError, IndexError):
            raise InputError(f"{p}: column {header[i]!r}: a value that is not a number") from None
        if not np.all(np.isfinite(values)):
            raise InputError(f"{p}: column {header[i]!r}: values that are not finite (NaN or inf)")
        return values

    def find(*names: str) -> int | None:
        for name in names:
            for i, h in enumerate(low):
                if (
                    h == name
                    or h.startswith(name + " ")
                    or h.startswith(name + "[")
                    or (h.startswith(name + "_"))
                ):
                    return i
        return None

    i_eng_strain = find("engineering strain", "strain")
    i_eng_stress = find("engineering stress", "stress", "nominal stress")
    i_stretch = find("stretch")
    i_true_strain = find("true strain")
    i_true_stress = find("true stress")
    if i_eng_stress is not None and low[i_eng_stress].startswith("true"):
        i_eng_stress = None
    if i_eng_strain is not None and low[i_eng_strain].startswith("true"):
        i_eng_strain = None
    if i_stretch is not None:
        stretch = column(i_stretch, "stretch")
    elif i_eng_strain is not None:
        unit = _unit_of(header[i_eng_strain])
        strain = column(i_eng_strain, "strain")
        if unit and unit.strip() == "%":
            strain = strain / 100.0
        elif unit and unit.strip() not in ("-", "1", "mm/mm"):
            raise InputError(f"{p}: column {header[i_eng_strain]!r}: unknown strain unit {unit!r}")
        stretch = 1.0 + strain
    elif i_true_strain is not None:
        stretch = np.exp(column(i_true_strain, "true strain"))
    else:
        raise InputError(f"{p}: expected a stretch or strain column; found {', '.join(header)}")
    if i_eng_stress is not None:
        i_s, true = i_eng_stress, False
    elif i_true_stress is not None:
        i_s, true = i_true_stress, True
    else:
        raise InputError(f"{p}: expected a stress column; found {', '.join(header)}")
    unit = _unit_of(header[i_s])
    if not unit:
        raise InputError(f"{p}: column {header[i_s]!r} has no unit; e.g. 'stress [MPa]'")
    factor = parse_quantity(f"1 {unit}", "pressure", f"{p}: {header[i_s]}")
    stress = column(i_s, "stress") * factor
    if true:
        if test != "uniaxial":
            raise InputError(f"{p}: true stress is converted for uniaxial tests only")
        stress = stress / stretch  # incompressible uniaxial: P = sigma / lambda
    if np.any(stretch <= 0):
        raise InputError(f"{p}: a stretch must be positive")
    order = np.argsort(stretch, kind="stable")
    return TestData(test, stretch[order], stress[order], str(p), metadata)
