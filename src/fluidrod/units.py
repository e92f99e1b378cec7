"""Quantities with units at the edges of fluidrod.

Internally fluidrod works in one consistent system: **millimetres, newtons and
megapascals** (so moments are N·mm and curvatures 1/mm). Files and the command line
give quantities as strings with units (``"6 bar"``, ``"0.826 MPa"``, ``"126 mm"``);
:func:`parse_quantity` converts them with pint and refuses bare numbers where a unit is
needed.
"""

from __future__ import annotations

from functools import lru_cache
from typing import Any

from .errors import InputError

__all__ = [
    "BAR",
    "format_pressure",
    "parse_fraction_or_length",
    "parse_pressure_list",
    "parse_quantity",
]

#: One bar in the internal pressure unit (MPa).
BAR = 0.1

#: Dimension name -> (internal unit, example for error messages)
_KINDS = {
    "length": ("mm", "126 mm"),
    "pressure": ("MPa", "6 bar"),
    "modulus": ("MPa", "0.826 MPa"),
    "curvature": ("1/mm", "0.116 1/mm"),
    "force": ("N", "16.6 kN"),
}


@lru_cache(maxsize=1)
def _registry() -> Any:
    import pint

    return pint.UnitRegistry()


def parse_quantity(value: object, kind: str, field: str) -> float:
    """Convert a quantity with a unit to fluidrod's internal unit.

    Parameters
    ----------
    value
        A string such as ``"6 bar"``/``"6bar"`` or a pint quantity. A bare number is
        rejected: the unit must be explicit.
    kind
        ``"length"`` (to mm), ``"pressure"`` or ``"modulus"`` (to MPa), ``"curvature"``
        (to 1/mm), ``"force"`` (to N; also an axial stiffness ``E A``).
    field
        Name of the field, used in error messages.

    Returns
    -------
    float
        The magnitude in the internal unit.
    """
    unit, example = _KINDS[kind]
    if isinstance(value, bool) or isinstance(value, (int, float)):
        raise InputError(
            f"{field}: {value!r} has no unit; expected a {kind} with a unit, e.g. {example!r}"
        )
    ureg = _registry()
    if isinstance(value, str):
        text = value.strip()
        if not text:
            raise InputError(f"{field}: empty value; expected a {kind}, e.g. {example!r}")
        try:
            quantity = ureg.Quantity(text)
        except Exception as exc:  # pint raises several unrelated types
            raise InputError(
                f"{field}: cannot read {value!r} as a {kind} ({exc}); e.g. {example!r}"
            ) from None
    elif hasattr(value, "to") and hasattr(value, "magnitude"):
        quantity = value
    else:
        raise InputError(f"{field}: {value!r} is not a {kind}; expected e.g. {example!r}")
    if isinstance(quantity, (int, float)) or quantity.dimensionless:
        raise InputError(
            f"{field}: {value!r} has no unit; expected a {kind} with a unit, e.g. {example!r}"
        )
    try:
        magnitude = float(quantity.to(unit).magnitude)
    except Exception:
        raise InputError(
            f"{field}: {value!r} is not a {kind} (its unit is {quantity.units}); "
            f"expected e.g. {example!r}"
        ) from None
    if magnitude != magnitude or magnitude in (float("inf"), float("-inf")):
        raise InputError(f"{field}: {value!r} is not a finite number")
    return magnitude


def parse_fraction_or_length(value: object, field: str, reference_length: float) -> float:
    """Read a length that may be given relative to a reference length.

    ``"1%"`` and ``"0.5"`` (a bare fraction) are taken relative to
    ``reference_length`` (mm); ``"1.2 mm"`` is absolute. Returns mm.
    """
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return float(value) * reference_length
    text = str(value).strip()
    if text.endswith("%"):
        try:
            return float(text[:-1]) / 100.0 * reference_length
        except ValueError:
            raise InputError(f"{field}: cannot read {value!r} as a percentage") from None
    try:
        return float(text) * reference_length
    except ValueError:
        pass
    return parse_quantity(text, "length", field)


def parse_pressure_list(value: str, field: str) -> list[float]:
    """Read a list of pressures with one unit, e.g. ``"0,3,4.6,6bar"`` or ``"0:6:1bar"``.

    The unit may follow the last number only (it applies to all) or each number. A
    range ``start:stop:step`` includes ``stop``. Returns MPa.
    """
    text = value.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise InputError(f"{field}: {value!r}; expected start:stop:step, e.g. '0:6:1bar'")
        unit = _trailing_unit(parts[2], field, value)
        try:
            start, stop, step = (float(p.replace(unit, "").strip() or "nan") for p in parts)
        except ValueError:
            raise InputError(f"{field}: cannot read {value!r} as start:stop:step") from None
        if not step > 0 or stop < start:
            raise InputError(f"{field}: {value!r} needs step > 0 and stop >= start")
        count = round((stop - start) / step) + 1
        factor = parse_quantity(f"1 {unit}", "pressure", field)
        return [(start + i * step) * factor for i in range(count)]
    items = [p.strip() for p in text.split(",") if p.strip()]
    if not items:
        raise InputError(f"{field}: no pressures in {value!r}")
    unit = _trailing_unit(items[-1], field, value)
    out = []
    for item in items:
        has_unit = any(c.isalpha() for c in item)
        out.append(parse_quantity(item if has_unit else f"{item} {unit}", "pressure", field))
    return out


def _trailing_unit(item: str, field: str, whole: str) -> str:
    i = len(item)
    while i > 0 and (item[i - 1].isalpha() or item[i - 1] in " /"):
        i -= 1
    unit = item[i:].strip()
    if not unit:
        raise InputError(
            f"{field}: {whole!r} has no unit; expected pressures with a unit, e.g. '0,3,6bar'"
        )
    return unit


def format_pressure(p_mpa: float) -> str:
    """Format a pressure (MPa) in bar for labels, e.g. ``"4.6 bar"``."""
    return f"{p_mpa / BAR:.3g} bar"
