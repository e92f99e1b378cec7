"""Reading and writing tabular files (CSV) with units in the header, atomically.

A column header is a name with an optional unit: ``x``, ``x_mm``, ``x [mm]``,
``x (um)``. A column without a unit takes the default unit the caller gives.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
from collections.abc import Iterable, Sequence
from pathlib import Path

import numpy as np

from fluidrod.errors import InputError
from fluidrod.io.outputs import atomic_write, provenance

__all__ = [
    "atomic_write_text",
    "file_in_folder",
    "meaningful",
    "read_columns",
    "with_provenance",
    "write_csv",
    "write_json",
]

_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_ ]*?)\s*(?:[\[(]\s*([^\])]+?)\s*[\])])?\s*$")
#: Largest table fluidrod reads (characters; a CT segmentation of 10^6 points is ~30 MB).
MAX_BYTES = 200_000_000
_LENGTH_UNITS = {"mm": 1.0, "um": 1e-3, "µm": 1e-3, "micron": 1e-3, "cm": 10.0, "m": 1000.0}


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (:func:`fluidrod.io.outputs.atomic_write`)."""
    return atomic_write(path, text)


def meaningful(data: object, digits: int = 12) -> object:
    """``data`` with every float rounded to ``digits`` significant digits (no float noise
    such as 6.000000000000001 bar in the files fluidrod writes); nan and inf stay."""
    if isinstance(data, float):
        return float(f"{data:.{digits}g}") if np.isfinite(data) else data
    if isinstance(data, dict):
        return {k: meaningful(v, digits) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [meaningful(v, digits) for v in data]
    if isinstance(data, np.floating):
        return meaningful(float(data), digits)
    if isinstance(data, np.integer):
        return int(data)
    if isinstance(data, np.ndarray):
        return meaningful(data.tolist(), digits)
    return data


def with_provenance(data: object, inputs: Iterable[str | os.PathLike] | None = None) -> object:
    """``data`` with a ``provenance`` key (:func:`fluidrod.io.outputs.provenance`: fluidrod's
    version, the command, the inputs' SHA-256, the dependencies' versions) if it is a
    dict without one; anything else unchanged."""
    if isinstance(data, dict) and "provenance" not in data:
        return {**data, "provenance": provenance(inputs)}
    return data


def write_json(
    path: str | os.PathLike,
    data: object,
    digits: int = 12,
    *,
    inputs: Iterable[str | os.PathLike] | None = None,
) -> Path:
    """Write JSON atomically (indent 2, floats to ``digits`` significant digits; 17
    reads back bit for bit, for caches). A dict gets its ``provenance``
    (:func:`with_provenance`; ``inputs`` default to the files named on the command
    line)."""
    text = json.dumps(meaningful(with_provenance(data, inputs), digits), indent=2)
    return atomic_write_text(path, text + "\n")


def write_csv(
    path: str | os.PathLike, header: Sequence[str], rows: Iterable[Sequence[object]]
) -> Path:
    """Write a CSV atomically."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    for row in rows:
        writer.writerow(
            ["" if v is None else (f"{v:.10g}" if isinstance(v, float) else v) for v in row]
        )
    return atomic_write_text(path, buffer.getvalue())


def _split_header(name: str) -> tuple[str, str | None]:
    text = name.strip().lstrip("\ufeff")
    m = _HEADER.match(text)
    if not m:
        return text.lower(), None
    base, unit = m.group(1).strip().lower(), m.group(2)
    if unit is None:
        for suffix in sorted(_LENGTH_UNITS, key=len, reverse=True):
            if base.endswith("_" + suffix):
                return base[: -len(suffix) - 1], suffix
    return base, unit.strip() if unit else None


def read_text(
    path: str | os.PathLike, kind: str = "file", what: str = "a file", encoding: str = "utf-8"
) -> str:
    """A text file's contents, refused with one line where it is missing, not UTF-8 (``a
    text (UTF-8) <kind>``) or longer than :data:`MAX_BYTES` characters (``in <what>``);
    ``encoding`` ``"utf-8-sig"`` drops a byte-order mark."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: no such file")
    try:
        text = path.read_text(encoding=encoding)
    except UnicodeDecodeError:
        raise InputError(f"{path}: not a text (UTF-8) {kind}") from None
    if len(text) > MAX_BYTES:
        raise InputError(f"{path}: {len(text)} characters; at most {MAX_BYTES} in {what}")
    return text


def read_columns(
    path: str | os.PathLike, wanted: Sequence[str], length_columns: Sequence[str] = ()
) -> dict[str, np.ndarray]:
    """Read numeric columns by name from a CSV.

    Length columns are converted to mm from the header's unit (default mm).
    Errors name the file, the column or the line.
    """
    path = Path(path)
    text = read_text(path, "CSV file", "a table")
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if not lines:
        raise InputError(f"{path}: empty file")
    reader = list(csv.reader(lines))
    header = [_split_header(h) for h in reader[0]]
    names = [h[0] for h in header]
    missing = [w for w in wanted if w not in names]
    if missing:
        found = ", ".join(names) or "none"
        if len(found) > 80:  # (a file that is no table: say so, do not echo it)
            found = found[:77] + "..."
        raise InputError(
            f"{path}: missing column(s) {', '.join(missing)}; found {found}; "
            f"expected a header with {', '.join(wanted)}"
        )
    out: dict[str, np.ndarray] = {}
    for w in wanted:
        j = names.index(w)
        unit = header[j][1]
        values = []
        for i, row in enumerate(reader[1:], start=2):
            if j >= len(row):
                raise InputError(f"{path}: line {i} has too few columns")
            cell = row[j].strip()
            try:
                value = float(cell)
            except ValueError:
                raise InputError(
                    f"{path}: line {i}, column {w}: {cell!r} is not a number"
                ) from None
            if not np.isfinite(value):
                raise InputError(f"{path}: line {i}, column {w}: {cell!r} is not finite")
            values.append(value)
        array = np.asarray(values, dtype=float)
        if w in length_columns:
            factor = _LENGTH_UNITS.get((unit or "mm").lower())
            if factor is None:
                raise InputError(f"{path}: column {w}: unknown length unit {unit!r}")
            array = array * factor
        out[w] = array
    return out


def file_in_folder(folder: Path, name: object, field: str) -> Path:
    """The file ``name`` (a path in a design or anatomy file) resolved in ``folder`` (the
    file's own); refused where it leaves that folder (an absolute path, ``..``): files
    travel between labs, and a path in one must not reach elsewhere on the machine."""
    text = str(name)
    path = (folder / text).resolve()
    try:
        path.relative_to(folder.resolve())
    except ValueError:
        raise InputError(
            f"{field}: {text!r} leaves the folder of the file that names it; put the file "
            "next to it (or in a folder below) and name it relative to it"
        ) from None
    return path
