"""Wall points from a segmentation: CSV (``x, y[, z]`` with the unit in the header) and
3D Slicer's markups (a curve or fiducials as ``.mrk.json``, fiducials as ``.fcsv``).

Each reader returns the points ``(N, 3)`` in mm (``z = 0`` where a CSV has no z column)
in the file's own frame: a 3D Slicer file's coordinate system (RAS or LPS, the two differ
by a half turn about the scanner's axis, a rotation, not a mirror) is kept as it is,
since a wall is only ever used up to a rigid motion. A file with another unit than mm,
a markup of another type than points or a curve, or points that are not finite is
refused with what is wrong.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

from fluidrod.errors import InputError
from fluidrod.io.tables import read_columns, read_text

__all__ = ["POINT_FORMATS", "read_point_list"]

#: The point-list formats by suffix.
POINT_FORMATS = (".csv", ".fcsv", ".mrk.json", ".json")

#: 3D Slicer's length units and their size in mm.
_UNITS = {"mm": 1.0, "um": 1e-3, "µm": 1e-3, "m": 1e3, "cm": 10.0}


def _text(path: Path) -> str:
    return read_text(path, "file", "a point list")


def _checked(path: Path, points: np.ndarray) -> np.ndarray:
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
        raise InputError(f"{path}: {len(points)} point(s); a wall needs at least 2")
    if not np.all(np.isfinite(points)):
        raise InputError(f"{path}: not every coordinate is a finite number")
    return points


def _read_csv(path: Path) -> np.ndarray:
    cols = read_columns(path, ["x", "y"], length_columns=["x", "y"])
    try:
        z = read_columns(path, ["z"], length_columns=["z"])["z"]
    except InputError:
        z = np.zeros_like(cols["x"])
    return np.column_stack([cols["x"], cols["y"], z])


def _read_fcsv(path: Path) -> np.ndarray:
    """3D Slicer's fiducial CSV: ``#`` header lines (``# columns = id,x,y,z,...``), then one
    row a point; units mm (Slicer's)."""
    lines = _text(path).splitlines()
    columns = ["id", "x", "y", "z"]
    for line in lines:
        if line.startswith("# columns"):
            columns = [c.strip() for c in line.split("=", 1)[1].split(",")]
    try:
        ix, iy, iz = (columns.index(c) for c in ("x", "y", "z"))
    except ValueError:
        raise InputError(f"{path}: the columns {columns} have no x, y and z") from None
    rows = list(csv.reader(ln for ln in lines if ln.strip() and not ln.startswith("#")))
    out = []
    for n, row in enumerate(rows, 1):
        try:
            out.append([float(row[ix]), float(row[iy]), float(row[iz])])
        except (ValueError, IndexError):
            raise InputError(f"{path}: point {n}: cannot read x, y, z from {row!r}") from None
    return np.array(out, dtype=float).reshape(-1, 3)


def _read_markups(path: Path) -> np.ndarray:
    """3D Slicer's markups JSON: the first markup's control points (a curve, an open or
    closed one, or fiducials), in its ``coordinateUnits`` (mm by default)."""
    try:
        data = json.loads(_text(path))
    except json.JSONDecodeError as exc:
        raise InputError(f"{path}: not JSON ({exc})") from None
    markups = data.get("markups") if isinstance(data, dict) else None
    if not isinstance(markups, list) or not markups:
        raise InputError(f"{path}: no 'markups' list (a 3D Slicer .mrk.json)")
    markup = markups[0]
    kind = str(markup.get("type", ""))
    if kind not in ("Curve", "ClosedCurve", "Fiducial", "PointList"):
        raise InputError(
            f"{path}: a markup of type {kind!r}; expected a curve or points (Curve, "
            "ClosedCurve, Fiducial or PointList)"
        )
    unit = str(markup.get("coordinateUnits", "mm"))
    if unit not in _UNITS:
        raise InputError(f"{path}: coordinate units {unit!r}; expected one of {', '.join(_UNITS)}")
    points = []
    for n, point in enumerate(markup.get("controlPoints", []), 1):
        position = point.get("position") if isinstance(point, dict) else None
        if not (isinstance(position, list) and len(position) == 3):
            raise InputError(f"{path}: control point {n} has no position [x, y, z]")
        try:
            points.append([float(v) for v in position])
        except (TypeError, ValueError):
            raise InputError(f"{path}: control point {n}: position {position!r}") from None
    return _UNITS[unit] * np.array(points, dtype=float).reshape(-1, 3)


#: the suffixes of the surfaces ``fluidrod cochlea import`` reads
_SURFACES = {".stl", ".ply", ".obj", ".off", ".step", ".stp"}


def read_point_list(path: str | Path) -> np.ndarray:
    """The points ``(N, 3)`` (mm) of a CSV, ``.fcsv`` or ``.mrk.json`` file (module
    docstring)."""
    p = Path(path)
    name = p.name.lower()
    if p.suffix.lower() in _SURFACES:
        raise InputError(
            f"{p}: a surface ({p.suffix}), not a list of wall points; import it with "
            "`fluidrod cochlea import` (fr.import_cochlea)"
        )
    if name.endswith(".fcsv"):
        points = _read_fcsv(p)
    elif name.endswith(".json"):
        points = _read_markups(p)
    else:
        points = _read_csv(p)
    return _checked(p, points)
