"""Helpers the command modules share: JSON output, progress, output checks."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from fluidrod.errors import InputError, OutputError
from fluidrod.units import parse_quantity


def print_json(data: object) -> None:
    """Print ``data`` as JSON; an object gets its ``provenance`` (the version, the
    command, the hashes of the files named on the command line, the dependencies)."""
    from fluidrod.io.tables import meaningful, with_provenance

    text = json.dumps(
        meaningful(with_provenance(data)), indent=2, allow_nan=False, default=json_default
    )
    sys.stdout.write(text + "\n")


def json_default(value: object) -> object:
    import numpy as np

    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    raise TypeError(type(value))


def parse_factor(text: str) -> float:
    try:
        if "/" in text:
            num, den = text.split("/", 1)
            value = float(num) / float(den)
        elif ":" in text:
            num, den = text.split(":", 1)
            value = float(num) / float(den)
        else:
            value = float(text)
    except (ValueError, ZeroDivisionError):
        raise InputError(
            f"--factor: {text!r}; expected a number like 9.5, 1/9.5 or 3:9.5"
        ) from None
    if not (value > 0 and math.isfinite(value)):
        raise InputError(f"--factor: {text!r}; expected a positive number")
    return value


def is_terminal(stream: object) -> bool:
    try:
        return bool(stream.isatty())  # type: ignore[attr-defined]
    except (AttributeError, ValueError, OSError):
        return False


#: the file outputs' suffixes, checked before any work
FILE_OUTPUTS = {"plot": (".png", ".svg", ".pdf"), "csv": (), "animate": (".gif",)}


def check_outputs(args: argparse.Namespace) -> None:
    """Refuse, before the work, output paths that cannot be written: a folder or a device
    for a file, a file for a folder, an unknown format."""
    from fluidrod.io.outputs import check_output

    for name, suffixes in FILE_OUTPUTS.items():
        check_output(getattr(args, name, None), suffixes)
    out = getattr(args, "out", None)
    kind = getattr(args, "out_is", None)
    if not out or kind is None:
        return
    if kind == "folder":
        path = Path(out)
        if path.exists() and not path.is_dir():
            raise OutputError(f"{out}: exists and is not a folder")
    else:
        check_output(out, kind)


def load_design_argument(name: str):
    """A design by name or file, its validity warnings on stderr."""
    from fluidrod.io.designfile import load_design

    design = load_design(name)
    for warning in design.validity_warnings():
        print(f"warning: {warning}", file=sys.stderr)
    return design


def length_range(text: str | None, field: str) -> tuple[float, float] | None:
    """``MIN,MAX`` with units, MIN < MAX (mm)."""
    if not text:
        return None
    parts = text.split(",")
    if len(parts) != 2:
        raise InputError(f"{field}: {text!r}; expected MIN,MAX with units, e.g. '1mm,5mm'")
    low = parse_quantity(parts[0], "length", field)
    high = parse_quantity(parts[1], "length", field)
    if not 0 <= low < high:
        raise InputError(f"{field}: {text!r}; expected 0 <= MIN < MAX")
    return low, high


def count_in(low: int, high: int):
    """An argparse type: a whole number in ``[low, high]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a whole number ({low}-{high})"
            ) from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"{value}; expected {low}-{high}")
        return value

    return parse
