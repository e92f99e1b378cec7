"""Anatomy files (TOML): a patient's walls as a file the user owns, and every way to
name an anatomy (:func:`get_anatomy`).

``fluidrod cochlea fit INNER.csv --outer OUTER.csv --out patient.toml`` writes::

    # fluidrod anatomy file
    name = "patient-07"
    scale = 1.0                        # model scale of the numbers in this file
    description = "..."

    [inner]                            # the fitted inner wall, from the origin
    polynomial_per_mm = [0.116, 1.09e-2, 6.27e-4]   # kappa(s) = sum c_k s^k, s in mm
    length = "13.3 mm"
    entry_length = "1.5 mm"            # the straight entry before the origin (record)

    [inner.fit]                        # record of the fit (not read back)
    degree = 2
    ...
    [inner.source]                     # the points it came from (not read back)
    file = "inner.csv"
    sha256 = "..."

    [outer]                            # the outer wall in the same frame (mm)
    x_mm = [...]
    y_mm = [...]

Other forms of ``[inner]``: ``polynomial = [...]`` with ``length_unit = "um"`` (``s``
in that unit, ``c_k`` per unit^(k+1)); ``points = "inner.csv"`` with ``tolerance``
(fitted when read); ``x_mm``/``y_mm`` (a polyline). Of ``[outer]``: ``width = "1.8
mm"``, ``width_table = {arc_length_mm = [...], width_mm = [...]}``, ``points =
"outer.csv"`` (with inner points), ``x_mm``/``y_mm``; without ``[outer]``, the
scala-tympani width of :func:`fluidrod.anatomy.cochlea.scala_tympani_width`. A parametric
model instead: ``model = "escude"``, ``a_value = "9.1 mm"``, ``turn_deg = 360``.

Paths are relative to the file. Every table's keys are checked: an unknown key is an
error that names the file, the table and the nearest valid key.
"""

from __future__ import annotations

import hashlib
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

from fluidrod.anatomy.cochlea import (
    Anatomy,
    builtin_anatomies,
    builtin_anatomy,
    escude_anatomy,
    is_builtin_anatomy,
    polynomial_wall,
    scala_tympani_width,
)
from fluidrod.anatomy.wallfit import PlaneFit, anatomy_from_points
from fluidrod.errors import AnatomyError, FluidrodError, InputError
from fluidrod.io.fields import Field, read_fields, scale_number
from fluidrod.io.outputs import atomic_write, provenance
from fluidrod.io.tables import file_in_folder
from fluidrod.numerics.curves import PlanarCurve
from fluidrod.schema import check_keys, check_table
from fluidrod.units import parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "anatomy_to_toml",
    "file_sha256",
    "get_anatomy",
    "load_anatomy_file",
    "read_wall_points",
    "save_anatomy",
]


def read_wall_points(path: str | Path) -> np.ndarray:
    """Wall points ``(N, 2)`` in mm from a CSV with columns ``x, y`` (unit in the header),
    a 3D Slicer ``.fcsv`` or ``.mrk.json`` (:func:`fluidrod.io.point_lists.read_point_list`).
    Points whose z varies are refused: this reads walls in a plane, and dropping z
    silently would flatten a 3D segmentation (:func:`read_walls_in_plane` fits their
    plane; ``fluidrod cochlea fit`` does so)."""
    from fluidrod.io.point_lists import read_point_list

    points = read_point_list(path)
    spread = float(np.ptp(points[:, 2]))
    if spread > 1e-9:
        raise AnatomyError(
            f"{path}: the points' z varies by {spread:.3g} mm; walls are read in a plane: "
            "fit their plane (fluidrod cochlea fit, fr.read_walls_in_plane) or import the 3D "
            "surface (fluidrod cochlea import)"
        )
    return points[:, :2]


def read_walls_in_plane(
    inner_path: str | Path, outer_path: str | Path | None = None
) -> tuple[np.ndarray, np.ndarray | None, PlaneFit | None]:
    """The inner (and outer) wall's points ``(N, 2)`` mm from point files (CSV, ``.fcsv``,
    ``.mrk.json``): as they are where every z is the same, else projected onto the
    least-squares plane of all the points together (returned, with how far the points
    leave it; None for planar points)."""
    from fluidrod.anatomy.wallfit import plane_of_points
    from fluidrod.io.point_lists import read_point_list

    inner = read_point_list(inner_path)
    outer = None if outer_path is None else read_point_list(outer_path)
    both = inner if outer is None else np.vstack([inner, outer])
    if float(np.ptp(both[:, 2])) <= 1e-9:
        return inner[:, :2], None if outer is None else outer[:, :2], None
    plane = plane_of_points(both)
    return plane.project(inner), None if outer is None else plane.project(outer), plane


_TOP_KEYS = {
    "name",
    "scale",
    "description",
    "source",
    "inner",
    "outer",
    "model",
    "a_value",
    "turn_deg",
    "provenance",
    "notes",
    "lumen",
}
_LUMEN_KEYS = {
    "file",
    "sha256",
    "source",
    "planar_pose",
    "frame",
    "profile",
    "summary",
}
_INNER_KEYS = {
    "polynomial_per_mm",
    "polynomial",
    "length_unit",
    "length",
    "entry_length",
    "points",
    "tolerance",
    "max_degree",
    "x_mm",
    "y_mm",
    "fit",
    "source",
}
_OUTER_KEYS = {"width", "width_table", "points", "x_mm", "y_mm", "source"}


def file_sha256(path: str | Path) -> str:
    """SHA-256 of a file's bytes (hex)."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def get_anatomy(name_or_path: str | Path, base_dir: str | Path | None = None) -> Anatomy:
    """A built-in anatomy by name, or one read from a TOML anatomy file or a wall CSV
    (inner wall points, fitted within 0.1 mm). A relative path is taken from
    ``base_dir`` (default the working folder)."""
    text = str(name_or_path)
    if is_builtin_anatomy(text):
        return builtin_anatomy(text)
    path = Path(text)
    if base_dir is not None and not path.is_absolute():
        path = Path(base_dir) / path
    if path.suffix.lower() == ".toml" and path.is_file():
        return load_anatomy_file(path)
    if path.suffix.lower() == ".csv" and path.is_file():
        source = {"inner": {"file": str(path), "sha256": file_sha256(path)}}
        return anatomy_from_points(read_wall_points(path), name=path.stem, sources=source)
    raise InputError(
        f"anatomy: {text!r} is neither a built-in anatomy "
        f"({', '.join(builtin_anatomies())}) nor an existing .toml or .csv file"
        + (f" (looked for {path})" if base_dir is not None else "")
    )


def load_anatomy_file(path: str | Path) -> Anatomy:
    """Read an anatomy file; errors name the file and the key."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))  # (a BOM is no error)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a valid TOML file ({exc})") from None
    try:
        return _from_dict(data, path.parent, path.stem)
    except FluidrodError as exc:
        raise type(exc)(f"{path}: {exc}") from None


def _length(value: object, field: str) -> float:
    length = parse_quantity(value, "length", field)
    if not length > 0:
        raise AnatomyError(f"{field}: {value!r}; expected a positive length")
    return length


def _numbers(value: object, field: str) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise AnatomyError(f"{field}: expected a non-empty list of numbers")
    if any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise AnatomyError(f"{field}: expected a list of numbers")
    array = np.asarray(value, dtype=float)
    if not np.all(np.isfinite(array)):
        raise AnatomyError(f"{field}: expected finite numbers")
    return array


def _polyline(table: dict, where: str) -> PlanarCurve:
    x = _numbers(table.get("x_mm"), f"{where}.x_mm")
    y = _numbers(table.get("y_mm"), f"{where}.y_mm")
    if len(x) != len(y) or len(x) < 8:
        raise AnatomyError(f"{where}: x_mm and y_mm need the same length, at least 8 points")
    return PlanarCurve.from_points(x, y)


#: the top-level keys of an anatomy file that are single values
_TOP_FIELDS = (
    Field("name", "text"),
    Field("scale", default=1.0, check=scale_number()),
    Field("description", "text", default=""),
)
#: the top-level keys of an anatomy file that names a parametric model
_MODEL_KEYS = {
    "name",
    "scale",
    "description",
    "source",
    "model",
    "a_value",
    "turn_deg",
    "provenance",
    "notes",
}


def _from_dict(d: dict, base: Path, default_name: str) -> Anatomy:
    """An anatomy from a file's table (:func:`_planar_from_dict`), with its 3D lumen
    where the file has a ``[lumen]`` table."""
    anat = _planar_from_dict(d, base, default_name)
    check_walls(anat)
    if "lumen" not in d:
        return anat
    return _with_lumen(anat, check_table(d["lumen"], "[lumen]", AnatomyError), base)


def _with_lumen(anat: Anatomy, table: dict, base: Path) -> Anatomy:
    """The anatomy with the lumen of its sidecar (checked against its SHA-256) and the
    planar walls' pose in the lumen's CCS."""
    from fluidrod.anatomy.lumen import PlanarPose
    from fluidrod.io.lumen_file import load_lumen

    check_keys(table, _LUMEN_KEYS, "[lumen]", AnatomyError)
    for key in ("file", "sha256", "planar_pose"):
        if key not in table:
            raise AnatomyError(f"lumen.{key}: missing")
    path = file_in_folder(base, table["file"], "lumen.file")
    if not path.is_file():
        raise AnatomyError(f"lumen.file: {path} does not exist (the lumen's sidecar)")
    if file_sha256(path) != str(table["sha256"]):
        raise AnatomyError(
            f"lumen.file: {path} has changed since the anatomy was written (SHA-256 differs)"
        )
    pose_table = check_table(table["planar_pose"], "[lumen.planar_pose]", AnatomyError)
    check_keys(
        pose_table,
        {"rotation_rad", "translation_mm", "mirrored"},
        "[lumen.planar_pose]",
        AnatomyError,
    )
    try:
        rotation = float(pose_table["rotation_rad"])
        tx, ty = (float(v) for v in pose_table["translation_mm"])
        mirrored = pose_table["mirrored"]
    except (KeyError, TypeError, ValueError):
        raise AnatomyError(
            "[lumen.planar_pose]: expected rotation_rad, translation_mm = [x, y], mirrored"
        ) from None
    if not isinstance(mirrored, bool) or not all(map(math.isfinite, (rotation, tx, ty))):
        raise AnatomyError("[lumen.planar_pose]: expected finite numbers and mirrored = true/false")
    extra = dict(anat.extra)
    extra["lumen_source"] = {
        k: v
        for k, v in table.items()
        if k not in ("planar_pose", "profile", "summary", "file", "sha256")
    }
    summary = table.get("summary")
    if isinstance(summary, dict) and isinstance(summary.get("planar_walls"), str):
        extra["planar_walls"] = summary["planar_walls"]
    return replace(
        anat,
        lumen=load_lumen(path),
        lumen_pose=PlanarPose(rotation, (tx, ty), mirrored),
        extra=extra,
    )


#: the walls a human scala tympani can have, at 1:1 (mm): the inner wall's length, the
#: scala's width at the stylet tip, and the turns the inner wall may make
WALL_LENGTH_RANGE = (0.5, 100.0)
WIDTH_RANGE = (0.05, 10.0)
MAX_TURNS = 3.0


def check_walls(anat: Anatomy) -> None:
    """Refuse walls no human scala tympani has (AnatomyError, with the numbers): an inner
    wall shorter or longer than :data:`WALL_LENGTH_RANGE` at 1:1, with repeated points,
    wound clockwise, turning more than :data:`MAX_TURNS`, or (a curvature polynomial)
    whose curvature changes sign; an outer wall on the modiolar side of the inner one or
    farther from it at the stylet tip than :data:`WIDTH_RANGE` allows."""
    scale = anat.scale
    inner = anat.inner
    if not (np.all(np.isfinite(inner.points)) and np.all(np.isfinite(inner.theta))):
        raise AnatomyError(
            "inner wall: its curve is not finite (a curvature polynomial that overflows "
            "over the length given?)"
        )
    length = inner.length / scale
    low, high = WALL_LENGTH_RANGE
    if not low <= length <= high:
        raise AnatomyError(
            f"inner wall: {length:.4g} mm long at 1:1; a scala tympani's inner wall is "
            f"{low:g}-{high:g} mm (is the file in another unit, or at another scale?)"
        )
    turn = float(inner.theta[-1] - inner.theta[0])
    if turn < 0.0:
        raise AnatomyError(
            f"inner wall: turns clockwise ({math.degrees(turn):.4g}°); the walls wind "
            "counter-clockwise seen from the base (mirror a right ear's walls)"
        )
    if turn > MAX_TURNS * 2.0 * math.pi:
        raise AnatomyError(
            f"inner wall: turns {math.degrees(turn):.4g}°; a cochlea makes at most "
            f"{MAX_TURNS:g} turns"
        )
    steps = np.hypot(np.diff(inner.x), np.diff(inner.y))
    if np.any(steps <= 0.0):
        k = int(np.argmin(steps))
        raise AnatomyError(f"inner wall: points {k} and {k + 1} coincide")
    if anat.inner_polynomial is not None:
        bad = np.flatnonzero(inner.curvature <= 0.0)
        if bad.size:
            raise AnatomyError(
                f"inner wall: the curvature polynomial is {inner.curvature[bad[0]]:.3g} 1/mm "
                f"at s = {inner.s[bad[0]]:.4g} mm; expected positive along the wall (it "
                "winds one way)"
            )
    if anat.outer is None:
        return
    outer = anat.outer
    side = anat.inner_distance(0.0)(outer.points)[0]
    if not np.median(side) > 0.0:
        raise AnatomyError(
            "outer wall: lies on the modiolar side of the inner wall (or on it); expected "
            "it lateral, across the scala"
        )
    x0, y0, _ = inner.at(0.0)
    width = float(np.hypot(outer.x - x0, outer.y - y0).min()) / scale
    low, high = WIDTH_RANGE
    if not low <= width <= high:
        raise AnatomyError(
            f"outer wall: {width:.4g} mm from the inner wall at its start at 1:1; a scala "
            f"tympani is {low:g}-{high:g} mm wide"
        )


def _planar_from_dict(d: dict, base: Path, default_name: str) -> Anatomy:
    """An anatomy from a file's table: a parametric model, wall points to fit, or the
    inner wall's curve (a polynomial or a polyline) with an outer wall or width."""
    check_keys(d, _TOP_KEYS, "top level", AnatomyError)
    top = read_fields(d, _TOP_FIELDS, AnatomyError, defaults={"name": default_name})
    if "model" in d:
        return _from_model(d, top)
    if "inner" not in d:
        raise AnatomyError("inner: missing; expected an [inner] table")
    inner = check_table(d["inner"], "[inner]", AnatomyError)
    check_keys(inner, _INNER_KEYS, "[inner]", AnatomyError)
    outer = check_table(d.get("outer", {}), "[outer]", AnatomyError)
    check_keys(outer, _OUTER_KEYS, "[outer]", AnatomyError)
    if sum(k in outer for k in ("width", "width_table", "points", "x_mm")) > 1:
        raise AnatomyError("[outer]: give one of width, width_table, points and x_mm/y_mm")
    if "points" in inner:
        return _from_points(inner, outer, base, top)
    anat = _from_curve(d, inner, outer, top)
    # (no outer wall given, or an empty [outer]: the published width)
    return replace(anat, outer=_outer(anat, outer))


def _from_model(d: dict, top: dict) -> Anatomy:
    """Escudé's parametric cochlea (``model = "escude"``, ``a_value``, ``turn_deg``)."""
    check_keys(d, _MODEL_KEYS, "top level (model)", AnatomyError)
    if d["model"] != "escude":
        raise AnatomyError(f"model: {d['model']!r}; expected 'escude'")
    a_value = parse_quantity(d.get("a_value"), "length", "a_value")
    turn_deg = d.get("turn_deg", 360.0)
    if isinstance(turn_deg, bool) or not isinstance(turn_deg, (int, float)):
        raise AnatomyError(f"turn_deg: {turn_deg!r}; expected a number of degrees")
    anat = escude_anatomy(a_value, math.radians(float(turn_deg)))
    return Anatomy(
        name=top["name"],
        inner=anat.inner,
        outer=anat.outer,
        scale=1.0,
        valid_length=anat.valid_length,
        description=top["description"] or anat.description,
        source=anat.source,
        extra=anat.extra,
    ).at_scale(float(top["scale"]))


def _from_points(inner: dict, outer: dict, base: Path, top: dict) -> Anatomy:
    """Walls fitted to the CSV points the file names (``inner.points``, ``outer.points``),
    each with its file's SHA-256 recorded."""
    tol = parse_quantity(inner.get("tolerance", "0.1 mm"), "length", "inner.tolerance")
    max_degree = inner.get("max_degree", 8)
    if isinstance(max_degree, bool) or not isinstance(max_degree, int):
        raise AnatomyError(f"inner.max_degree: {max_degree!r}; expected a whole number")
    inner_file = file_in_folder(base, inner["points"], "inner.points")
    sources = {"inner": {"file": str(inner["points"]), "sha256": file_sha256(inner_file)}}
    pts = read_wall_points(inner_file)
    opts = None
    if "points" in outer:
        outer_file = file_in_folder(base, outer["points"], "outer.points")
        opts = read_wall_points(outer_file)
        sources["outer"] = {"file": str(outer["points"]), "sha256": file_sha256(outer_file)}
    anat = anatomy_from_points(
        pts,
        opts,
        tolerance=tol,
        name=top["name"],
        scale=float(top["scale"]),
        max_degree=max_degree,
        sources=sources,
    )
    if top["description"]:
        anat = replace(anat, description=top["description"])
    if opts is None and outer:  # a width or a polyline (without: the published width)
        anat = replace(anat, outer=_outer(anat, outer))
    return anat


def _from_curve(d: dict, inner: dict, outer: dict, top: dict) -> Anatomy:
    """The inner wall as a curvature polynomial (with its length) or a polyline, without
    its outer wall yet."""
    coeffs: list[float] | None = None
    if "polynomial" in inner:
        if "polynomial_per_mm" in inner:
            raise AnatomyError("[inner]: give polynomial or polynomial_per_mm, not both")
        # coefficients in (length unit)^-(k+1) with s in that unit
        if "length_unit" not in inner:
            raise InputError(
                "inner.length_unit: missing; polynomial needs the unit of s, e.g. 'mm' or 'um'"
            )
        unit = parse_quantity(f"1 {inner['length_unit']}", "length", "inner.length_unit")
        raw = _numbers(inner["polynomial"], "inner.polynomial")
        coeffs = [float(c) / unit ** (k + 1) for k, c in enumerate(raw)]
    elif "polynomial_per_mm" in inner:
        coeffs = [float(c) for c in _numbers(inner["polynomial_per_mm"], "inner.polynomial_per_mm")]
    entry = (
        parse_quantity(inner["entry_length"], "length", "inner.entry_length")
        if "entry_length" in inner
        else 0.0
    )
    if not entry >= 0:
        raise AnatomyError(f"inner.entry_length: {entry:g} mm; expected >= 0")
    if coeffs is not None:
        length = _length(inner.get("length"), "inner.length")
        wall = polynomial_wall(coeffs, length)
        valid = length
    elif "x_mm" in inner:
        wall = _polyline(inner, "inner")
        valid = wall.length
    else:
        raise AnatomyError(
            "inner: expected polynomial_per_mm (with length), polynomial with length_unit, "
            "points, or x_mm and y_mm"
        )
    extra: dict = {}
    for key in ("fit", "source"):
        if key in inner:
            extra[key if key == "fit" else "sources"] = (
                inner[key] if key == "fit" else {"inner": inner[key]}
            )
    if "source" in outer:
        extra.setdefault("sources", {})["outer"] = outer["source"]
    if "notes" in d:
        extra["notes"] = [str(n) for n in d["notes"]] if isinstance(d["notes"], list) else []
    return Anatomy(
        name=top["name"],
        inner=wall,
        outer=None,
        scale=float(top["scale"]),
        valid_length=valid,
        description=top["description"],
        source=str(d.get("source", "anatomy file")),
        inner_polynomial=None if coeffs is None else tuple(coeffs),
        entry_length=entry,
        extra=extra,
    )


def _outer(anat: Anatomy, outer: dict) -> PlanarCurve:
    inner = anat.inner
    if "x_mm" in outer or "y_mm" in outer:
        return _polyline(outer, "outer")
    if "width" in outer:
        width = np.full(inner.s.shape, _length(outer["width"], "outer.width"))
    elif "width_table" in outer:
        t = check_table(outer["width_table"], "[outer.width_table]", AnatomyError)
        check_keys(t, {"arc_length_mm", "width_mm"}, "[outer.width_table]", AnatomyError)
        s = _numbers(t.get("arc_length_mm"), "outer.width_table.arc_length_mm")
        w = _numbers(t.get("width_mm"), "outer.width_table.width_mm")
        if len(s) != len(w) or np.any(np.diff(s) <= 0):
            raise AnatomyError(
                "outer.width_table: arc_length_mm (increasing) and width_mm of one length"
            )
        width = np.interp(inner.s, s, w)
    elif "points" in outer:
        raise AnatomyError("outer.points: needs inner.points too (one frame)")
    else:
        width = scala_tympani_width(inner.theta) * anat.scale
    if np.any(width <= 0):
        raise AnatomyError("outer: the width must be positive")
    return inner.offset(-width)


# --------------------------------------------------------------------------- writing
def _array(values, digits: str = "r", per_line: int = 6) -> str:
    """A TOML array of numbers, ``per_line`` a line (``digits``: 'r' for repr, else a
    format spec such as '.6f', used only if every value reads back the same)."""
    floats = [float(v) for v in values]
    if digits != "r" and any(float(format(v, digits)) != v for v in floats):
        digits = "r"
    text = [repr(v) if digits == "r" else format(v, digits) for v in floats]
    if len(text) <= per_line:
        return "[" + ", ".join(text) + "]"
    lines = [", ".join(text[i : i + per_line]) for i in range(0, len(text), per_line)]
    return "[\n    " + ",\n    ".join(lines) + ",\n]"


def _string(value: str) -> str:
    import json

    return json.dumps(value, ensure_ascii=False)


def _scalar(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, float)):
        return repr(value) if isinstance(value, float) else str(value)
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    return _string(str(value))


def _lumen_lines(anatomy: Anatomy, lumen_file: str, lumen_sha256: str) -> list[str]:
    lumen, pose = anatomy.lumen, anatomy.lumen_pose
    assert lumen is not None and pose is not None
    summary = lumen.to_dict()
    source = anatomy.extra.get("lumen_source", {})
    lines = [
        "",
        "[lumen]  # the 3D scala tympani; its surface (CCS, mm, 1:1) is in the sidecar file",
        f"file = {_string(lumen_file)}",
        f"sha256 = {_string(lumen_sha256)}",
    ]
    for key in ("source", "frame"):
        if key in source:
            value = source[key]
            if isinstance(value, dict):
                continue
            lines.append(f"{key} = {_scalar(value)}")
    lines += [
        "",
        "[lumen.planar_pose]  # planar frame = mirror?(R(rotation) (x, y)_CCS + translation)",
    ]
    lines += [f"{k} = {_scalar(v)}" for k, v in pose.to_dict().items()]
    lines += ["", "[lumen.summary]  # measured on the surface (a record, not read back)"]
    for key, value in summary.items():
        if key == "frame":
            continue
        lines.append(f"{key} = {_scalar(value)}")
    lines.append(f"ccs_rotation = {_scalar(lumen.frame.rotation.tolist())}")
    lines.append(f"ccs_origin_mm = {_scalar(lumen.frame.origin.tolist())}")
    lines.append(f"mm_per_unit = {_scalar(lumen.frame.mm_per_unit)}")
    if "planar_walls" in anatomy.extra:
        lines.append(f"planar_walls = {_string(anatomy.extra['planar_walls'])}")
    for key in ("source", "frame"):
        value = source.get(key)
        if isinstance(value, dict):
            lines += ["", f"[lumen.{key}]"]
            lines += [f"{k} = {_scalar(v)}" for k, v in value.items()]
    prof = lumen.profile
    every = max(
        1,
        round(
            10 * (len(prof["theta_rad"]) - 1) / max(math.degrees(np.ptp(prof["theta_rad"])), 1e-9)
        ),
    )
    rows = slice(None, None, every)
    lines += ["", "[lumen.profile]  # every 10°: depth from the round window, centre line, section"]
    lines.append(
        f"theta_deg = {_array(np.round(np.degrees(prof['theta_rad'][rows]), 3), per_line=10)}"
    )
    for key in ("r_mm", "z_mm", "height_mm", "width_mm", "area_mm2"):
        lines.append(f"{key} = {_array(np.round(prof[key][rows], 4), per_line=10)}")
    return lines


def anatomy_to_toml(
    anatomy: Anatomy, lumen_file: str | None = None, lumen_sha256: str | None = None
) -> str:
    """The anatomy as a self-contained anatomy file (reads back to the same walls); an
    anatomy with a lumen names its sidecar ``lumen_file`` with its SHA-256."""
    lines = [
        "# fluidrod anatomy file: the walls of a scala tympani in the anatomy frame",
        "# (origin at the end of the inner wall's straight entry, tangent +x, turning left)",
        f"name = {_string(anatomy.name)}",
        f"scale = {float(anatomy.scale)!r}",
    ]
    if anatomy.description:
        lines.append(f"description = {_string(anatomy.description)}")
    if anatomy.source:
        lines.append(f"source = {_string(anatomy.source)}")
    notes = anatomy.extra.get("notes") or []
    if notes:
        lines.append(f"notes = {_scalar(list(notes))}")
    lines += ["", "[inner]"]
    if anatomy.inner_polynomial is not None:
        length = anatomy.inner.length
        lines.append(f"polynomial_per_mm = {_array(anatomy.inner_polynomial)}")
        lines.append(f'length = "{length!r} mm"')
    else:
        lines.append(f"x_mm = {_array(anatomy.inner.x, '.6f')}")
        lines.append(f"y_mm = {_array(anatomy.inner.y, '.6f')}")
    if anatomy.entry_length:
        lines.append(f'entry_length = "{anatomy.entry_length!r} mm"')
    fit = anatomy.extra.get("fit")
    if fit:
        lines += ["", "[inner.fit]  # how the wall was fitted (a record, not read back)"]
        for key in (
            "degree",
            "entry_length_mm",
            "max_deviation_mm",
            "rms_deviation_mm",
            "tolerance_mm",
            "points",
            "reversed",
            "plane_normal",
            "rms_out_of_plane_mm",
            "max_out_of_plane_mm",
        ):
            if key in fit:
                lines.append(f"{key} = {_scalar(fit[key])}")
        # a fit's record read back from a file has its pose's keys at its own level
        pose = fit.get("pose") or {
            k: fit[k] for k in ("rotation_rad", "translation_mm", "mirrored") if k in fit
        }
        for key, value in pose.items():
            lines.append(f"{key} = {_scalar(value)}")
    sources = anatomy.extra.get("sources") or {}
    if "inner" in sources:
        lines += ["", "[inner.source]"]
        lines += [f"{k} = {_scalar(v)}" for k, v in sources["inner"].items()]
    if anatomy.outer is not None:
        lines += ["", "[outer]"]
        lines.append(f"x_mm = {_array(anatomy.outer.x, '.6f')}")
        lines.append(f"y_mm = {_array(anatomy.outer.y, '.6f')}")
        if "outer" in sources:
            lines += ["", "[outer.source]"]
            lines += [f"{k} = {_scalar(v)}" for k, v in sources["outer"].items()]
    if anatomy.lumen is not None:
        if lumen_file is None or lumen_sha256 is None:
            raise AnatomyError("an anatomy with a lumen needs its sidecar file (save_anatomy)")
        lines += _lumen_lines(anatomy, lumen_file, lumen_sha256)
    lines += ["", "[provenance]  # what wrote this file (a record, not read back)"]
    made = provenance()
    lines.append(f"fluidrod = {_string(made['fluidrod'])}")
    lines.append(f"command = {_scalar(made['command'])}")
    lines.append(f"python = {_string(made['python'])}")
    deps = ", ".join(f"{k} = {_string(v)}" for k, v in made["dependencies"].items())
    lines.append(f"dependencies = {{ {deps} }}")
    return "\n".join(lines) + "\n"


def save_anatomy(anatomy: Anatomy, path: str | Path) -> Path:
    """Write an anatomy file atomically; with a lumen, its sidecar ``<stem>.lumen.npz``
    beside it first."""
    path = Path(path)
    if anatomy.lumen is None:
        return atomic_write(path, anatomy_to_toml(anatomy))
    from fluidrod.io.lumen_file import save_lumen

    sidecar = path.with_name(path.stem + ".lumen.npz")
    save_lumen(anatomy.lumen, sidecar)
    return atomic_write(path, anatomy_to_toml(anatomy, sidecar.name, file_sha256(sidecar)))
