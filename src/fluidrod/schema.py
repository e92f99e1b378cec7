"""The input contract of fluidrod's files: every table checked against its keys.

An unknown key is never ignored (a misspelt ``shap = "target"`` would silently make a
carrier straight): it is refused with the table and the nearest valid key. Counts and
list sizes are bounded before anything is allocated.
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from typing import Any

from fluidrod.errors import InputError

__all__ = ["check_count", "check_keys", "check_table", "nearest"]


def nearest(key: str, valid: Iterable[str]) -> str | None:
    """The valid key closest to a misspelt one, or None if none is close."""
    found = difflib.get_close_matches(key, sorted(valid), n=1, cutoff=0.6)
    return found[0] if found else None


def check_keys(
    table: dict,
    allowed: Iterable[str],
    where: str,
    error: type[Exception] = InputError,
) -> None:
    """Refuse keys of ``table`` outside ``allowed``; ``where`` names the table
    (e.g. ``"[intrinsic_curvature]"``)."""
    valid = set(allowed)
    unknown = sorted(set(table) - valid)
    if not unknown:
        return
    parts = []
    for key in unknown:
        guess = nearest(key, valid)
        parts.append(f"{key!r}" + (f" (did you mean {guess!r}?)" if guess else ""))
    raise error(
        f"{where}: unknown key {', '.join(parts)}; expected some of {', '.join(sorted(valid))}"
    )


def check_table(value: Any, where: str, error: type[Exception] = InputError) -> dict:
    """``value`` as a table (a dict), else an error naming ``where``."""
    if not isinstance(value, dict):
        raise error(f"{where}: expected a table, got {type(value).__name__} {value!r}")
    return value


def check_count(value: Any, field: str, low: int = 1, high: int = 10_000) -> int:
    """An integer count in ``[low, high]``, else an error naming ``field``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f"{field}: {value!r}; expected a whole number {low}-{high}")
    if isinstance(value, float) and (not math.isfinite(value) or value != int(value)):
        raise InputError(f"{field}: {value!r}; expected a whole number {low}-{high}")
    count = int(value)
    if not low <= count <= high:
        raise InputError(f"{field}: {count}; expected {low}-{high}")
    return count
