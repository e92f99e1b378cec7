"""The unit parser: the common units read without pint give pint's floats exactly."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fluidrod import units
from fluidrod.errors import InputError

INTERNAL = {"length": "mm", "pressure": "MPa", "modulus": "MPa", "curvature": "1/mm", "force": "N"}
CASES = [(kind, unit) for kind, table in units.COMMON_UNITS.items() for unit in table]


def _pint(text: str, kind: str) -> float:
    return float(units._registry().Quantity(text).to(INTERNAL[kind]).magnitude)


@pytest.mark.parametrize(("kind", "unit"), CASES)
def test_common_factors_are_pints(kind, unit):
    factor = units._registry().Quantity(1.0, unit).to(INTERNAL[kind]).magnitude
    assert units.COMMON_UNITS[kind][unit] == factor  # digit for digit


@settings(max_examples=300, deadline=None)
@given(
    case=st.sampled_from(CASES),
    magnitude=st.floats(min_value=-1e12, max_value=1e12, allow_nan=False),
    written=st.sampled_from(["repr", "int", "exp", "nospace"]),
)
def test_common_units_read_as_pint_reads_them(case, magnitude, written):
    kind, unit = case
    number = {
        "repr": repr(magnitude),
        "int": str(int(magnitude)),
        "exp": f"{magnitude:.6e}",
        "nospace": repr(magnitude),
    }[written]
    text = (
        f"{number}{unit}" if written == "nospace" and not unit[0].isdigit() else f"{number} {unit}"
    )
    fast = units.parse_quantity(text, kind, "x")
    assert fast == _pint(text, kind)
    assert math.copysign(1.0, fast) == math.copysign(1.0, _pint(text, kind))


@pytest.mark.parametrize(
    ("text", "kind", "expected"),
    [("6 bar", "pressure", 0.6), ("1 inch", "length", 25.4), ("3 N/m", "force", None)],
)
def test_other_units_still_go_through_pint(text, kind, expected):
    if expected is None:
        with pytest.raises(InputError, match="is not a force"):
            units.parse_quantity(text, kind, "x")
    else:
        assert units.parse_quantity(text, kind, "x") == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("6 mm", "is not a pressure"),  # a common unit of the wrong kind: pint's message
        ("1e999 bar", "not a finite number"),
        ("6 Bar", "cannot read"),  # case matters, as in pint
        ("6", "has no unit"),
    ],
)
def test_refusals_are_the_same_with_and_without_pint(text, message):
    with pytest.raises(InputError, match=message):
        units.parse_quantity(text, "pressure", "x")


@pytest.mark.parametrize(
    "text",
    [
        "2,5bar",
        "2,5 bar",
        "1,000 mm",
        "1 000 mm",
        "1'000 mm",
        "1_000 mm",
        "6 bar;7",
        "1\u2019000 mm",
    ],
)
def test_a_decimal_comma_or_a_thousands_separator_is_refused(text):
    """One quantity is one number and a unit: "2,5bar" is not read as 25 bar (pint drops
    the comma), nor "1 000 mm" as 0 mm; the message says what was read."""
    kind = "pressure" if "bar" in text else "length"
    with pytest.raises(InputError, match="not one number with a unit"):
        units.parse_quantity(text, kind, "x")


@pytest.mark.parametrize(
    ("text", "kind", "expected"),
    [("0.116 1/mm", "curvature", 0.116), ("3 N/mm**2", "pressure", 3.0), (".5mm", "length", 0.5)],
)
def test_a_unit_that_starts_with_a_digit_is_still_read(text, kind, expected):
    assert units.parse_quantity(text, kind, "x") == pytest.approx(expected)
