"""Helpers the command modules share: JSON output, progress, output checks."""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from fluidrod.errors import InputError, OutputError
from fluidrod.units import parse_quantity

if TYPE_CHECKING:
    from fluidrod.model.design import Design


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


#: the scales and scale factors the command line takes
FACTOR_RANGE = (0.01, 100.0)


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
    low, high = FACTOR_RANGE
    if not low <= value <= high:
        raise InputError(f"--factor: {text!r}; expected a factor of {low:g}-{high:g}")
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


def load_anatomy_argument(name: str, quiet: bool = False):
    """An anatomy by name or file; where an outer wall stands in for one not given (a
    CSV of inner-wall points), said on stderr (unless ``quiet``)."""
    from fluidrod.anatomy.wallfit import OUTER_STAND_IN
    from fluidrod.io.anatomy_file import get_anatomy

    anatomy = get_anatomy(name)
    if not quiet and OUTER_STAND_IN in anatomy.extra.get("notes", []):
        print(f"warning: {anatomy.name}: {OUTER_STAND_IN}", file=sys.stderr)
    return anatomy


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


def add_tolerance_args(p: argparse.ArgumentParser) -> None:
    """The lab's tolerances, as the SDs of the perturbed insertions (docs/trial.md)."""
    p.add_argument("--modulus-sd", default="10%", help="relative SD of E (10%% or 0.1)")
    p.add_argument("--pressure-sd", default="0.1bar", help="SD of the applied pressure")
    p.add_argument("--stylet-sd", default="0.5mm", help="SD of the stylet's stop (at 1:1)")
    p.add_argument("--radius-sd", default="0.03mm", help="SD of the moulded radius (at 1:1)")
    p.add_argument("--wall-sd", default="0.1mm", help="SD of the walls' position (at 1:1)")


def _relative(text: str, field: str) -> float:
    """A relative SD: '10%' or a fraction '0.1' (said so in --help)."""
    t = str(text).strip()
    try:
        value = float(t[:-1]) / 100.0 if t.endswith("%") else float(t)
    except ValueError:
        raise InputError(f"{field}: {text!r}; expected a percentage (10%) or a fraction") from None
    if not (math.isfinite(value) and value >= 0):
        raise InputError(f"{field}: {text!r}; expected a relative SD >= 0")
    return value


def tolerances_from(args: argparse.Namespace):
    """The :class:`fluidrod.planning.uncertainty.Uncertainty` of :func:`add_tolerance_args`' options."""
    from fluidrod.planning.uncertainty import Uncertainty

    return Uncertainty(
        modulus=_relative(args.modulus_sd, "--modulus-sd"),
        pressure=parse_quantity(args.pressure_sd, "pressure", "--pressure-sd"),
        stylet=parse_quantity(args.stylet_sd, "length", "--stylet-sd"),
        radius=parse_quantity(args.radius_sd, "length", "--radius-sd"),
        walls=parse_quantity(args.wall_sd, "length", "--wall-sd"),
    )


def parse_probability(text: str, field: str) -> float:
    """A probability: '95%' or a fraction '0.95', strictly between 0 and 1."""
    value = _relative(text, field)
    if not 0.0 < value < 1.0:
        raise InputError(f"{field}: {text!r}; expected a probability between 0 and 100 %")
    return value


def in_its_own_anatomy(design: Design, anatomy: str | None) -> bool:
    """Whether the anatomy named on the command line (None: the design's) is the one
    the design was made for (the same name, or the same file)."""
    if anatomy is None or anatomy == design.anatomy:
        return True
    if design.anatomy is None:
        return False
    here, there = Path(anatomy), Path(design.anatomy)
    return here.is_file() and there.is_file() and here.resolve() == there.resolve()
