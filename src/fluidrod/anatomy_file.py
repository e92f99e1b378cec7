"""Anatomy files (TOML): walls from a curvature polynomial, from points, or from a model.

Example::

    name = "patient-07"
    scale = 1.0                       # model scale of the numbers in this file
    [inner]
    polynomial_per_mm = [0.116, 1.09e-2, 6.27e-4, 2.04e-5]   # kappa(s), s in mm
    # or: polynomial = [...] with length_unit = "um" (s in that unit, kappa per unit)
    length = "13.3 mm"
    # or: points = "inner.csv"  (x, y columns) with tolerance = "0.1 mm"
    [outer]
    width = "1.8 mm"                  # constant, or width_table = {arc_length_mm, width_mm}
    # or: points = "outer.csv"

or a parametric model::

    name = "from-ct"
    model = "escude"
    a_value = "9.1 mm"
    turn_deg = 360

Paths are relative to the file. Lengths in mm unless a unit is given.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from .cochlea import (
    Anatomy,
    anatomy_from_points,
    escude_anatomy,
    polynomial_wall,
    read_wall_points,
    scala_tympani_width,
)
from .errors import AnatomyError, FluidrodError, InputError
from .units import parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_anatomy_file"]

_KEYS = {"name", "scale", "description", "inner", "outer", "model", "a_value", "turn_deg"}


def load_anatomy_file(path: str | Path) -> Anatomy:
    """Read an anatomy file; errors name the file and the key."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a valid TOML file ({exc})") from None
    try:
        return _from_dict(data, path.parent, path.stem)
    except FluidrodError as exc:
        raise type(exc)(f"{path}: {exc}") from None


def _from_dict(d: dict, base: Path, default_name: str) -> Anatomy:
    unknown = sorted(set(d) - _KEYS)
    if unknown:
        raise AnatomyError(
            f"unknown key(s) {', '.join(unknown)}; expected {', '.join(sorted(_KEYS))}"
        )
    name = str(d.get("name", default_name))
    scale = d.get("scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not scale > 0:
        raise AnatomyError(f"scale: {scale!r}; expected a positive number")
    if "model" in d:
        if d["model"] != "escude":
            raise AnatomyError(f"model: {d['model']!r}; expected 'escude'")
        a_value = parse_quantity(d.get("a_value"), "length", "a_value")
        turn = math.radians(float(d.get("turn_deg", 360.0)))
        anat = escude_anatomy(a_value, turn)
        return Anatomy(
            name=name,
            inner=anat.inner,
            outer=anat.outer,
            scale=1.0,
            valid_length=anat.valid_length,
            description=anat.description,
            source=anat.source,
            extra=anat.extra,
        ).at_scale(float(scale))
    inner = d.get("inner")
    if not isinstance(inner, dict):
        raise AnatomyError("inner: missing; expected an [inner] table")
    outer = d.get("outer", {})
    if not isinstance(outer, dict):
        raise AnatomyError("outer: expected an [outer] table")
    if "points" in inner:
        tol = parse_quantity(inner.get("tolerance", "0.1 mm"), "length", "inner.tolerance")
        pts = read_wall_points(base / str(inner["points"]))
        opts = read_wall_points(base / str(outer["points"])) if "points" in outer else None
        anat = anatomy_from_points(pts, opts, tolerance=tol, name=name, scale=float(scale))
        if opts is None and ("width" in outer or "width_table" in outer):
            anat = Anatomy(**{**anat.__dict__, "outer": _outer(anat, outer)})
        return anat
    if "polynomial" in inner:
        # coefficients in (length unit)^-(k+1) with s in that unit
        unit = parse_quantity(
            f"1 {inner.get('length_unit', '')}".strip(), "length", "inner.length_unit"
        )
        raw = inner["polynomial"]
        if not isinstance(raw, list) or not raw:
            raise AnatomyError("inner.polynomial: expected a list of numbers")
        coeffs = [float(c) / unit ** (k + 1) for k, c in enumerate(raw)]
    elif "polynomial_per_mm" in inner:
        coeffs = inner["polynomial_per_mm"]
    else:
        raise AnatomyError(
            "inner: expected polynomial with length_unit, polynomial_per_mm, or points"
        )
    if not isinstance(coeffs, list) or not coeffs:
        raise AnatomyError("inner.polynomial_per_mm: expected a list of numbers")
    length = parse_quantity(inner.get("length"), "length", "inner.length")
    wall = polynomial_wall([float(c) for c in coeffs], length)
    anat = Anatomy(
        name=name,
        inner=wall,
        outer=None,
        scale=float(scale),
        valid_length=length,
        description=str(d.get("description", "")),
        source="anatomy file",
        inner_polynomial=tuple(float(c) for c in coeffs),
    )
    if outer:
        anat = Anatomy(**{**anat.__dict__, "outer": _outer(anat, outer)})
    return anat


def _outer(anat: Anatomy, outer: dict):
    inner = anat.inner
    if "width" in outer:
        width = np.full(inner.s.shape, parse_quantity(outer["width"], "length", "outer.width"))
    elif "width_table" in outer:
        t = outer["width_table"]
        try:
            s = np.asarray(t["arc_length_mm"], dtype=float)
            w = np.asarray(t["width_mm"], dtype=float)
        except (KeyError, TypeError, ValueError):
            raise AnatomyError(
                "outer.width_table: expected arc_length_mm and width_mm lists"
            ) from None
        width = np.interp(inner.s, s, w)
    elif "points" in outer:
        raise AnatomyError("outer.points: needs inner.points too (one frame)")
    else:
        width = scala_tympani_width(inner.theta) * anat.scale
    if np.any(width <= 0):
        raise AnatomyError("outer: the width must be positive")
    return inner.offset(-width)
