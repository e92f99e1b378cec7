"""The keys of a file's table, declared once: name, unit, whether required, default, range.

The design and anatomy files are read against such tables (:func:`read_fields`), so that
every key is checked the same way and its error names the key, the value and what was
expected: ``length: missing``, ``kind: 'bent'; expected 'straight' or 'curved'``, or the
unit parser's message for a quantity (:func:`fluidrod.units.parse_quantity`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from fluidrod.units import BAR, MAX_PRESSURE, parse_quantity

__all__ = [
    "SCALE_RANGE",
    "Field",
    "choice",
    "positive_number",
    "read_fields",
    "scale_number",
    "within_pressure_range",
]

#: the scales (model : 1:1) fluidrod takes: 1:1 to demonstrators at 9.5:1 and well beyond
SCALE_RANGE = (0.1, 100.0)


@dataclass(frozen=True)
class Field:
    """One key of a table.

    ``dimension``: ``"length"``, ``"pressure"``, ... to parse the value as a quantity into
    fluidrod's units (mm, MPa), ``"text"`` for a string, None to take the value as given.
    ``default`` is used (and parsed) where the key is absent and not ``required``; None
    leaves it None. ``check(value)`` returns what was expected where the value is out of
    range (the error is then ``"<name>: <value>; <expected>"``), else None."""

    name: str
    dimension: str | None = None
    required: bool = False
    default: Any = None
    check: Callable[[Any], str | None] | None = None


def read_fields(
    table: dict,
    fields: Iterable[Field],
    error: type[Exception],
    prefix: str = "",
    defaults: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """The values of ``fields`` in ``table``, parsed and checked in their order; errors are
    ``error`` naming ``prefix + name``. ``defaults`` overrides the fields' defaults (a
    default known only at reading, e.g. a file's stem)."""
    out: dict[str, Any] = {}
    for field in fields:
        key = prefix + field.name
        if field.name in table:
            value = table[field.name]
        elif field.required:
            raise error(f"{key}: missing")
        else:
            value = (defaults or {}).get(field.name, field.default)
            if value is None:
                out[field.name] = None
                continue
        if field.dimension == "text":
            if not isinstance(value, str):
                raise error(f"{key}: {value!r}; expected text in quotes")
        elif field.dimension is not None:
            value = parse_quantity(value, field.dimension, key)
        if field.check is not None:
            expected = field.check(value)
            if expected is not None:  # (the value as written, not as parsed)
                raise error(f"{key}: {table.get(field.name, value)!r}; {expected}")
        out[field.name] = value
    return out


def choice(*options: str) -> Callable[[Any], str | None]:
    """A check that the value is one of ``options``."""
    names = [repr(o) for o in options]
    expected = "expected " + (
        " or ".join(names) if len(names) <= 2 else ", ".join(names[:-1]) + " or " + names[-1]
    )
    return lambda value: None if value in options else expected


def positive_number(hint: str = "") -> Callable[[Any], str | None]:
    """A check that the value is a positive finite number (not a bool)."""

    def check(value: Any) -> str | None:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            return f"expected a positive number{hint}"
        if not math.isfinite(value):
            return "expected a finite number"
        return None

    return check


def scale_number(hint: str = "") -> Callable[[Any], str | None]:
    """A check that the value is a scale within :data:`SCALE_RANGE`."""
    positive = positive_number(hint)

    def check(value: Any) -> str | None:
        expected = positive(value)
        if expected is not None:
            return expected
        low, high = SCALE_RANGE
        return None if low <= value <= high else f"expected a scale of {low:g}-{high:g}{hint}"

    return check


def within_pressure_range(value: Any) -> str | None:
    """A check that a pressure (MPa) is at most :data:`fluidrod.units.MAX_PRESSURE`."""
    if value > MAX_PRESSURE:
        return f"expected at most {MAX_PRESSURE / BAR:g} bar"
    return None
