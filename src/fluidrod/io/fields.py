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

from fluidrod.units import parse_quantity

__all__ = ["Field", "choice", "positive_number", "read_fields"]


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
            value = str(value)
        elif field.dimension is not None:
            value = parse_quantity(value, field.dimension, key)
        if field.check is not None:
            expected = field.check(value)
            if expected is not None:
                raise error(f"{key}: {value!r}; {expected}")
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
