"""Quantities with units at the edges of fluidrod.

Internally fluidrod works in one consistent system: **millimetres, newtons and
megapascals** (so moments are N·mm and curvatures 1/mm). Files and the command line
give quantities as strings with units (``"6 bar"``, ``"0.826 MPa"``, ``"126 mm"``);
:func:`parse_quantity` converts them with pint and refuses bare numbers where a unit is
needed.
"""

from __future__ import annotations

import math
import re
from functools import lru_cache
from typing import Any

from fluidrod.errors import InputError

__all__ = [
    "BAR",
    "MAX_PRESSURE",
    "MAX_PRESSURES",
    "as_internal",
    "as_length",
    "check_pressure_range",
    "format_pressure",
    "parse_angle",
    "parse_fraction_or_length",
    "parse_pressure_list",
    "parse_quantity",
]

#: One bar in the internal pressure unit (MPa).
BAR = 0.1

#: Most pressures a list or range on the command line may hold.
MAX_PRESSURES = 10_000

#: The largest pressure (MPa) fluidrod takes: 100 bar, far above what a silicone carrier
#: holds (the paper's pump gives 6 bar); larger values are typing errors (a unit, a
#: digit) and would only make the work grow.
MAX_PRESSURE = 10.0


def check_pressure_range(value: Any, field: str) -> None:
    """Refuse a pressure (MPa; a number or an array) above :data:`MAX_PRESSURE`."""
    import numpy as np

    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return  # not numbers: the caller's own checks say what is wrong
    if array.size and np.nanmax(np.abs(array)) > MAX_PRESSURE:
        largest = float(np.nanmax(np.abs(array)))
        raise InputError(
            f"{field}: {largest / BAR:.4g} bar; fluidrod takes pressures up to "
            f"{MAX_PRESSURE / BAR:g} bar (far above what a silicone carrier holds)"
        )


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


def _is_quantity(value: object) -> bool:
    """A pint Quantity (of any registry)."""
    return hasattr(value, "to") and hasattr(value, "magnitude") and hasattr(value, "units")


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
        The magnitude in the internal unit; always finite.
    """
    unit, example = _KINDS[kind]
    if isinstance(value, bool) or isinstance(value, (int, float)):
        raise InputError(
            f"{field}: {value!r} has no unit; expected a {kind} with a unit, e.g. {example!r}"
        )
    if isinstance(value, str):
        text = value.strip()
        if not text:
            raise InputError(f"{field}: empty value; expected a {kind}, e.g. {example!r}")
        first = _NUMBER_FIRST.match(text)
        if not first:
            raise InputError(
                f"{field}: {value!r} has no number; expected a {kind} with a unit, e.g. {example!r}"
            )
        _check_one_number(text, first.end(), field, example)
        common = _common_quantity(text, kind)
        if common is not None:
            if not math.isfinite(common):
                raise InputError(f"{field}: {value!r} is not a finite number")
            return common
        try:
            quantity = _registry().Quantity(text)
        except Exception as exc:  # pint raises several unrelated types
            raise InputError(
                f"{field}: cannot read {value!r} as a {kind} ({exc}); e.g. {example!r}"
            ) from None
    elif _is_quantity(value):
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
    if not math.isfinite(magnitude):
        raise InputError(f"{field}: {value!r} is not a finite number")
    return magnitude


def _check_one_number(text: str, end: int, field: str, example: str) -> None:
    """Refuse a quantity's text that is not one number (in ``text[:end]``) and a unit: a
    decimal comma (``"2,5bar"`` would be read as 25 bar), a thousands separator
    (``"1,000 mm"``, ``"1 000 mm"``, ``"1'000 mm"``, ``"1_000 mm"``) or a list."""
    rest = text[end:].lstrip()
    grouped = rest[:1].isdigit() and not rest.startswith("1/")
    if "," in text or ";" in text or grouped or rest[:1] in ("_", "'", "\u2019", "."):
        raise InputError(
            f"{field}: {text!r} is not one number with a unit (read as {text[:end]!r} "
            f"followed by {rest!r}): write a decimal point and no thousands separator, "
            f"e.g. {example!r}"
        )


#: The units most inputs use, with pint's own conversion factors to the internal unit
#: (``pint.UnitRegistry().Quantity(1.0, unit).to(internal).magnitude``, digit for
#: digit): ``"6 bar"`` is read without building pint's registry (about 0.4 s), to the
#: same float as pint gives (tests/test_units.py checks both, factor and products).
COMMON_UNITS: dict[str, dict[str, float]] = {
    "length": {
        "mm": 1.0, "cm": 10.0, "m": 1000.0, "um": 0.001, "\u00b5m": 0.001,
        "nm": 1.0000000000000002e-06,
    },
    "pressure": {
        "MPa": 1.0, "kPa": 0.001, "Pa": 1e-06, "hPa": 9.999999999999999e-05,
        "bar": 0.09999999999999999, "mbar": 9.999999999999999e-05, "GPa": 1000.0,
        "psi": 0.0068947572931683625,
    },
    "curvature": {"1/mm": 1.0, "1/m": 0.001, "1/cm": 0.1},
    "force": {"N": 1.0, "mN": 0.001, "kN": 1000.0},
}  # fmt: skip
COMMON_UNITS["modulus"] = COMMON_UNITS["pressure"]

_COMMON_QUANTITY = re.compile(r"([+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)\s*(\S+)")


def _common_quantity(text: str, kind: str) -> float | None:
    """``text`` ("6 bar", "126mm") in the internal unit when its unit is one of
    :data:`COMMON_UNITS` for ``kind``; None otherwise (pint reads it)."""
    match = _COMMON_QUANTITY.fullmatch(text)
    if match is None:
        return None
    factor = COMMON_UNITS[kind].get(match.group(2))
    if factor is None:
        return None
    return float(match.group(1)) * factor


#: a quantity's text starts with a number (``"6 bar"``, ``"-1.5e-2 mm"``, ``".5mm"``)
_NUMBER_FIRST = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?(?![\d.])")


def as_internal(value: object, kind: str, field: str) -> Any:
    """A value of the Python API in fluidrod's internal unit (mm, MPa, 1/mm, N).

    Plain numbers and arrays are taken as already in the internal unit; a pint
    Quantity (scalar or array, of any registry) is converted, never stripped of its
    unit; a string is parsed as by :func:`parse_quantity`. Returns a float, or an
    ndarray for an array.
    """
    result = _as_internal(value, kind, field)
    if kind == "pressure":
        check_pressure_range(result, field)
    return result


def _as_internal(value: object, kind: str, field: str) -> Any:
    if _is_quantity(value):
        unit, example = _KINDS[kind]
        try:
            converted = value.to(unit)  # type: ignore[attr-defined]
        except Exception:
            raise InputError(
                f"{field}: {value!r} is not a {kind} (its unit is "
                f"{value.units}); expected e.g. {example!r}"  # type: ignore[attr-defined]
            ) from None
        magnitude = converted.magnitude
        if isinstance(magnitude, (int, float)):
            return float(magnitude)
        import numpy as np

        return np.asarray(magnitude, dtype=float)
    if isinstance(value, str):
        return parse_quantity(value, kind, field)
    return value


def as_length(value: object, field: str, reference_length: float) -> float:
    """A length of the Python API in mm: a number (mm), a pint Quantity, a string with a
    unit (``"1.26 mm"``) or a percentage of ``reference_length`` (mm; ``"1%"``), as the
    command line takes it (:func:`parse_fraction_or_length`)."""
    if isinstance(value, str):
        return parse_fraction_or_length(value, field, reference_length)
    return float(as_internal(value, "length", field))


def parse_fraction_or_length(
    value: object, field: str, reference_length: float, *, bare_fraction: bool = False
) -> float:
    """Read a length that may be given relative to a reference length (mm).

    ``"1%"`` is taken relative to ``reference_length``; ``"1.2 mm"`` is absolute. A
    bare number is refused (``"1"``: 1 % or 1 mm?), unless ``bare_fraction``: then it
    is a fraction of the reference in (0, 1] (``"0.5"`` is half of it). Returns mm.
    """
    if isinstance(value, bool):
        raise InputError(f"{field}: {value!r}; expected a percentage or a length")
    text: str
    if isinstance(value, (int, float)):
        text = repr(value)
    elif _is_quantity(value):
        return parse_quantity(value, "length", field)
    else:
        text = str(value).strip()
    if text.endswith("%"):
        try:
            percent = float(text[:-1])
        except ValueError:
            raise InputError(f"{field}: cannot read {value!r} as a percentage") from None
        if not math.isfinite(percent):
            raise InputError(f"{field}: {value!r} is not a finite percentage")
        return percent / 100.0 * reference_length
    try:
        bare = float(text)
    except ValueError:
        return parse_quantity(text, "length", field)
    if bare_fraction and math.isfinite(bare) and 0.0 < bare <= 1.0:
        return bare * reference_length
    as_percent = f"{bare:g} %"
    absolute = f"{bare * reference_length / 100.0:.4g} mm"
    hint = "a fraction of L in (0, 1], " if bare_fraction else ""
    raise InputError(
        f"{field}: {text!r} has no unit: {as_percent} of L ({absolute}) or {bare:g} mm? "
        f"Give {hint}'{bare:g}%' or '{bare:g} mm'"
    )


def parse_pressure_list(value: str, field: str) -> list[float]:
    """Read a list of pressures with one unit, e.g. ``"0,3,4.6,6bar"`` or ``"0:6:1bar"``.

    The unit may follow the last number only (it applies to all) or each number. A
    range ``start:stop:step`` includes ``stop`` and has at most
    :data:`MAX_PRESSURES` values. Returns MPa.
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
        if not all(math.isfinite(v) for v in (start, stop, step)):
            raise InputError(f"{field}: {value!r}; expected finite numbers")
        if not step > 0 or stop < start:
            raise InputError(f"{field}: {value!r} needs step > 0 and stop >= start")
        count = round((stop - start) / step) + 1
        if count > MAX_PRESSURES:
            raise InputError(f"{field}: {value!r} has {count} pressures; at most {MAX_PRESSURES}")
        factor = parse_quantity(f"1 {unit}", "pressure", field)
        # to 12 digits, so that 0:6:0.1bar gives 0.3 bar and not 0.30000000000000004
        values = [float(f"{(start + i * step) * factor:.12g}") for i in range(count)]
        check_pressure_range(values, field)
        return values
    items = [p.strip() for p in text.split(",")]
    if not text or any(not item for item in items):
        raise InputError(
            f"{field}: {value!r}; expected pressures separated by commas, e.g. '0,3,6bar'"
        )
    if len(items) > MAX_PRESSURES:
        raise InputError(f"{field}: {len(items)} pressures; at most {MAX_PRESSURES}")
    unit = _trailing_unit(items[-1], field, value)
    out = []
    for item in items:
        if not _NUMBER_FIRST.match(item):
            raise InputError(f"{field}: {item!r} in {value!r} is not a number with a unit")
        has_unit = any(c.isalpha() for c in item)
        out.append(parse_quantity(item if has_unit else f"{item} {unit}", "pressure", field))
    check_pressure_range(out, field)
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


_ANGLE_UNITS = {
    "deg": math.pi / 180,
    "degree": math.pi / 180,
    "degrees": math.pi / 180,
    "°": math.pi / 180,
    "rad": 1.0,
    "radian": 1.0,
    "radians": 1.0,
    "turn": 2 * math.pi,
    "turns": 2 * math.pi,
}


def parse_angle(value: object, field: str) -> float:
    """An angle with its unit (``"360deg"``, ``"450 °"``, ``"1.25 turns"``, ``"2 rad"``)
    in rad. A bare number is rejected: the unit must be explicit."""
    if not isinstance(value, str):
        raise InputError(f"{field}: {value!r}; expected an angle with a unit, e.g. '360deg'")
    text = value.strip()
    first = _NUMBER_FIRST.match(text)
    if not first:
        raise InputError(f"{field}: {value!r} has no number; expected an angle, e.g. '360deg'")
    _check_one_number(text, first.end(), field, "360deg")
    unit = text[first.end() :].strip().lower()
    if unit not in _ANGLE_UNITS:
        raise InputError(
            f"{field}: {value!r}; expected an angle in deg, rad or turns, e.g. '360deg'"
        )
    angle = float(first.group(0)) * _ANGLE_UNITS[unit]
    if not math.isfinite(angle):
        raise InputError(f"{field}: {value!r} is not a finite number")
    return angle
