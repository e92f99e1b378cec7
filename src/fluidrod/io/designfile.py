"""Design files (TOML) and the built-in reference designs.

A design file (all quantities with units; table keys carry their unit in the name)::

    name = "paper-curved"
    kind = "curved"                  # straight | curved
    length = "126 mm"
    cavity_radius = "0.95 mm"
    fibre_offset = "1.65 mm"
    scale = 9.5                      # model scale relative to the patient (a pure number)
    design_pressure = "6 bar"
    target_offset = "5.7 mm"         # a: fibre to inner wall at the stylet tip
    anatomy = "paper-basal-turn"

    [outer_radius]
    shape = "conical"                # or "table" with arc_length_mm = [...], radius_mm = [...]
    tip = "2.0 mm"
    base = "2.7 mm"

    [intrinsic_curvature]
    shape = "target"                 # zero | constant (value) | polynomial
                                     # (coefficients_per_mm) | table | target
    [material]
    modulus = "0.826 MPa"            # or [material.table] pressure_bar, modulus_MPa

    [[rigid_segments]]               # optional, electrode contacts
    start = "100 mm"
    end = "104 mm"

Arc lengths run from the carrier's base. ``target`` takes the fibre target of
``anatomy`` at ``target_offset``, brought to ``scale``.
"""

from __future__ import annotations

import json
import os
import sys
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from fluidrod.anatomy.cochlea import is_builtin_anatomy
from fluidrod.errors import DesignError, FluidrodError, InputError
from fluidrod.io.anatomy_file import get_anatomy
from fluidrod.io.fields import Field, choice, read_fields, scale_number, within_pressure_range
from fluidrod.io.outputs import provenance
from fluidrod.io.tables import atomic_write_text, file_in_folder, read_columns
from fluidrod.model.design import Design
from fluidrod.model.geometry import (
    CarrierGeometry,
    ConicalProfile,
    ConstantCurvature,
    CurvatureLaw,
    PolynomialCurvature,
    TabulatedCurvature,
    TabulatedProfile,
    ZeroCurvature,
)
from fluidrod.model.material import ConstantModulus, TabulatedModulus
from fluidrod.schema import check_keys, check_table
from fluidrod.units import BAR, parse_angle, parse_quantity

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "builtin_designs",
    "design_from_dict",
    "design_to_toml",
    "load_design",
    "save_design",
]

PAPER_MODULUS = 0.826  # MPa, Elastosil M4644 (paper, its ref. [43])
PAPER_PRESSURE = 6 * BAR
PAPER_SCALE = 9.5
PAPER_OFFSET = 5.7  # mm at 9.5:1
PAPER_LENGTH = 126.0
PAPER_RI = 0.95
PAPER_H = 1.65

_TOP_KEYS = {
    "name",
    "kind",
    "length",
    "cavity_radius",
    "fibre_offset",
    "min_wall_thickness",
    "scale",
    "design_pressure",
    "target_offset",
    "anatomy",
    "description",
    "outer_radius",
    "intrinsic_curvature",
    "material",
    "rigid_segments",
    "insertion_plane",
    "provenance",
}


#: keys of [outer_radius] and [intrinsic_curvature] by their shape
_PROFILE_KEYS = {
    "conical": {"shape", "tip", "base"},
    "table": {"shape", "arc_length_mm", "radius_mm"},
}
_CURVATURE_KEYS = {
    "zero": {"shape"},
    "constant": {"shape", "value"},
    "polynomial": {"shape", "coefficients_per_mm"},
    "table": {"shape", "arc_length_mm", "curvature_per_mm"},
    "target": {"shape"},
}


def _need(d: dict, key: str, where: str) -> Any:
    if key not in d:
        raise DesignError(f"{where}{key}: missing")
    return d[key]


def _number_list(value: Any, field: str) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise DesignError(f"{field}: expected a non-empty list of numbers")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise DesignError(f"{field}: expected a list of numbers, got {value!r}") from None
    if arr.ndim != 1 or not np.all(np.isfinite(arr)):
        raise DesignError(f"{field}: expected a flat list of finite numbers")
    return arr


def design_from_dict(data: dict, source: str = "design", base_dir: Path | None = None) -> Design:
    """Build a :class:`Design` from the parsed contents of a design file.

    Errors name the key, the value and what was expected.
    """
    where = f"{source}: "
    try:
        return _design_from_dict(data, where, base_dir or Path.cwd())
    except FluidrodError as exc:
        msg = str(exc)
        raise type(exc)(msg if msg.startswith(where) else where + msg) from None


#: the top-level keys of a design file that are single values, in the order they are read
_DESIGN_FIELDS = (
    Field("name", "text", default="design"),
    Field("kind", default="straight", check=choice("straight", "curved")),
    Field("length", "length", required=True),
    Field("cavity_radius", "length", required=True),
    Field("fibre_offset", "length", required=True),
    Field("min_wall_thickness", "length", default="0 mm"),
    Field("scale", default=1.0, check=scale_number(" (e.g. 9.5 for 9.5:1)")),
    Field("design_pressure", "pressure", check=within_pressure_range),
    Field("target_offset", "length"),
    Field("description", "text", default=""),
)


def _design_from_dict(d: dict, where: str, base_dir: Path) -> Design:
    check_keys(d, _TOP_KEYS, "top level", DesignError)
    v = read_fields(d, _DESIGN_FIELDS, DesignError)
    anatomy = d.get("anatomy")
    if anatomy is not None:
        if not isinstance(anatomy, str) or not anatomy.strip():
            raise DesignError(f"anatomy: {anatomy!r}; expected a built-in name or a file path")
        if not is_builtin_anatomy(anatomy):
            # a path is relative to the design file
            anatomy = str((base_dir / anatomy).resolve())
    geometry = CarrierGeometry(
        length=v["length"],
        cavity_radius=v["cavity_radius"],
        fibre_offset=v["fibre_offset"],
        outer_radius=_outer_radius(_need(d, "outer_radius", ""), v["length"]),
        intrinsic_curvature=_intrinsic_curvature(
            d.get("intrinsic_curvature", {"shape": "zero"}),
            anatomy,
            v["target_offset"],
            float(v["scale"]),
        ),
        kind=v["kind"],
        rigid_segments=_rigid_segments(d.get("rigid_segments", [])),
        min_wall_thickness=v["min_wall_thickness"],
    )
    return Design(
        name=v["name"],
        geometry=geometry,
        material=_material(_need(d, "material", ""), base_dir),
        scale=float(v["scale"]),
        design_pressure=v["design_pressure"],
        target_offset=v["target_offset"],
        anatomy=None if anatomy is None else str(anatomy),
        description=v["description"],
        insertion_plane=_insertion_plane(d.get("insertion_plane")),
    )


def _insertion_plane(value: Any) -> tuple[float, float] | None:
    """The ``[insertion_plane]`` table (``height``, a length at 1:1; ``roll``, an angle):
    the bending plane the design's 3D search chose, or None."""
    if value is None:
        return None
    plane = check_table(value, "[insertion_plane]", DesignError)
    check_keys(plane, {"height", "roll"}, "[insertion_plane]", DesignError)
    height = parse_quantity(
        _need(plane, "height", "insertion_plane."), "length", "insertion_plane.height"
    )
    roll = parse_angle(_need(plane, "roll", "insertion_plane."), "insertion_plane.roll")
    return float(height), float(roll)


def _outer_radius(value: Any, length: float) -> ConicalProfile | TabulatedProfile:
    """The ``[outer_radius]`` table: a cone (tip and base radius) or a table of r(s)."""
    outer = check_table(value, "[outer_radius]", DesignError)
    shape = outer.get("shape", "conical")
    if shape in _PROFILE_KEYS:
        check_keys(outer, _PROFILE_KEYS[shape], f"[outer_radius] (shape {shape!r})", DesignError)
    if shape == "conical":
        return ConicalProfile(
            parse_quantity(_need(outer, "tip", "outer_radius."), "length", "outer_radius.tip"),
            parse_quantity(_need(outer, "base", "outer_radius."), "length", "outer_radius.base"),
            length,
        )
    if shape == "table":
        s = _number_list(
            _need(outer, "arc_length_mm", "outer_radius."), "outer_radius.arc_length_mm"
        )
        r = _number_list(_need(outer, "radius_mm", "outer_radius."), "outer_radius.radius_mm")
        return TabulatedProfile(s, r)
    raise DesignError(f"outer_radius.shape: {shape!r}; expected 'conical' or 'table'")


def _intrinsic_curvature(
    value: Any, anatomy: str | None, offset: float | None, scale: float
) -> CurvatureLaw:
    """The ``[intrinsic_curvature]`` table: zero, constant, polynomial, a table, or the
    target's curvature at ``offset`` (mm) in ``anatomy`` at ``scale``."""
    ic = check_table(value, "[intrinsic_curvature]", DesignError)
    if "shape" not in ic and ic:
        check_keys(ic, {"shape"}, "[intrinsic_curvature]", DesignError)
    shape = ic.get("shape", "zero")
    if shape in _CURVATURE_KEYS:
        check_keys(
            ic, _CURVATURE_KEYS[shape], f"[intrinsic_curvature] (shape {shape!r})", DesignError
        )
    where = "intrinsic_curvature."
    if shape == "zero":
        return ZeroCurvature()
    if shape == "constant":
        return ConstantCurvature(
            parse_quantity(_need(ic, "value", where), "curvature", where + "value")
        )
    if shape == "polynomial":
        field = "coefficients_per_mm"
        return PolynomialCurvature(tuple(_number_list(_need(ic, field, where), where + field)))
    if shape == "table":
        return TabulatedCurvature(
            _number_list(_need(ic, "arc_length_mm", where), where + "arc_length_mm"),
            _number_list(_need(ic, "curvature_per_mm", where), where + "curvature_per_mm"),
        )
    if shape == "target":
        if anatomy is None or offset is None:
            raise DesignError(
                "intrinsic_curvature.shape: 'target' needs the keys anatomy and target_offset"
            )
        return get_anatomy(anatomy).at_scale(scale).target_curvature(offset)
    raise DesignError(
        f"intrinsic_curvature.shape: {shape!r}; expected zero, constant, polynomial, "
        "table or target"
    )


def _material(value: Any, base_dir: Path) -> ConstantModulus | TabulatedModulus:
    """The ``[material]`` table: a modulus, a table of E(p) or a CSV file of it."""
    mat = check_table(value, "[material]", DesignError)
    check_keys(mat, {"name", "modulus", "table", "table_file"}, "[material]", DesignError)
    if sum(k in mat for k in ("modulus", "table", "table_file")) > 1:
        raise DesignError("[material]: give one of modulus, table and table_file")
    name = str(mat.get("name", ""))
    if "modulus" in mat:
        return ConstantModulus(parse_quantity(mat["modulus"], "modulus", "material.modulus"), name)
    if "table" in mat:
        t = check_table(mat["table"], "[material.table]", DesignError)
        check_keys(t, {"pressure_bar", "modulus_MPa"}, "[material.table]", DesignError)
        where = "material.table."
        return TabulatedModulus(
            _number_list(_need(t, "pressure_bar", where), where + "pressure_bar") * BAR,
            _number_list(_need(t, "modulus_MPa", where), where + "modulus_MPa"),
            name,
        )
    if "table_file" in mat:
        path = file_in_folder(base_dir, mat["table_file"], "material.table_file")
        cols = read_columns(path, ["pressure", "modulus"])
        return TabulatedModulus(cols["pressure"] * BAR, cols["modulus"], name or path.stem)
    raise DesignError("material: expected modulus = '0.826 MPa', a [material.table] or table_file")


def _rigid_segments(segments: Any) -> tuple[tuple[float, float], ...]:
    """The ``[[rigid_segments]]`` tables: start and end (mm) of each."""
    if not isinstance(segments, list):
        raise DesignError("rigid_segments: expected [[rigid_segments]] tables")
    rigid = []
    for i, seg in enumerate(segments):
        seg = check_table(seg, f"[[rigid_segments]] {i + 1}", DesignError)
        check_keys(seg, {"start", "end"}, f"[[rigid_segments]] {i + 1}", DesignError)
        where = f"rigid_segments[{i}]."
        rigid.append(
            (
                parse_quantity(_need(seg, "start", where), "length", where + "start"),
                parse_quantity(_need(seg, "end", where), "length", where + "end"),
            )
        )
    return tuple(rigid)


#: numbers per line of a table written to a design file, and their significant digits
TABLE_LINE = 6
TABLE_DIGITS = 12


def _toml_value(v: Any) -> str:
    if (
        isinstance(v, (list, tuple))
        and len(v) > TABLE_LINE
        and all(isinstance(x, float) for x in v)
    ):
        # a table: a stated precision, several values a line (reviewable, diffable)
        numbers = [repr(float(f"{x:.{TABLE_DIGITS}g}")) for x in v]
        lines = [
            "    " + ", ".join(numbers[i : i + TABLE_LINE]) + ","
            for i in range(0, len(numbers), TABLE_LINE)
        ]
        return "[\n" + "\n".join(lines) + "\n]"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(float(v)) if isinstance(v, float) else str(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(type(v))


def design_to_toml(design: Design, folder: str | Path | None = None, *, record: bool = True) -> str:
    """The design as a self-contained TOML design file (:meth:`Design.to_dict`, tables
    written out). An anatomy given by path is written relative to ``folder`` (the file's
    folder) if given. With ``record`` a ``[provenance]`` table ends the file (fluidrod's
    version, the command, the dependencies' versions and the SHA-256 of the files named
    on the command line, :func:`fluidrod.io.outputs.provenance`); reading ignores it."""
    data = design.to_dict()
    anatomy = data.get("anatomy")
    if folder is not None and anatomy is not None:
        if not is_builtin_anatomy(anatomy) and os.path.isabs(anatomy):
            data["anatomy"] = os.path.relpath(anatomy, Path(folder).resolve())
    lines = ["# fluidrod design file"]
    tables = {k: v for k, v in data.items() if isinstance(v, dict)}
    for k, v in data.items():
        if k not in tables and k != "rigid_segments":
            lines.append(f"{k} = {_toml_value(v)}")

    def table(name: str, content: dict) -> None:
        lines.append("")
        lines.append(f"[{name}]")
        for k, v in content.items():
            if isinstance(v, dict):
                continue
            lines.append(f"{k} = {_toml_value(v)}")
        for k, v in content.items():
            if isinstance(v, dict):
                lines.append("")
                lines.append(f"[{name}.{k}]")
                for k2, v2 in v.items():
                    lines.append(f"{k2} = {_toml_value(v2)}")

    for name, content in tables.items():
        table(name, content)
    for segment in data.get("rigid_segments", []):
        lines += ["", "[[rigid_segments]]"]
        lines += [f"{k} = {_toml_value(v)}" for k, v in segment.items()]
    if record:
        lines += ["", "[provenance]  # what wrote this file (a record, not read back)"]
        made = provenance()
        for k in ("fluidrod", "command", "python"):
            lines.append(f"{k} = {_toml_value(made[k])}")
        for name in ("dependencies", "inputs_sha256"):
            if made[name]:
                lines += ["", f"[provenance.{name}]"]
                lines += [f"{json.dumps(k)} = {_toml_value(v)}" for k, v in made[name].items()]
    return "\n".join(lines) + "\n"


def save_design(design: Design, path: str | Path) -> Path:
    """Write a design file atomically (an anatomy path relative to its folder)."""
    return atomic_write_text(path, design_to_toml(design, Path(path).parent))


# --------------------------------------------------------------------------- built-ins
def _paper_curved() -> Design:
    anatomy = get_anatomy("paper-basal-turn").at_scale(PAPER_SCALE)
    geometry = CarrierGeometry(
        length=PAPER_LENGTH,
        cavity_radius=PAPER_RI,
        fibre_offset=PAPER_H,
        outer_radius=ConicalProfile(2.0, 2.7, PAPER_LENGTH),
        intrinsic_curvature=anatomy.target_curvature(PAPER_OFFSET),
        kind="curved",
    )
    return Design(
        name="paper-curved",
        geometry=geometry,
        material=ConstantModulus(PAPER_MODULUS, "Elastosil M4644 (paper)"),
        scale=PAPER_SCALE,
        design_pressure=PAPER_PRESSURE,
        target_offset=PAPER_OFFSET,
        anatomy="paper-basal-turn",
        description="The paper's 9.5:1 curved carrier as stated (cone r1 = 2.0 mm, r2 = 2.7 mm), "
        "pre-curved to the fibre target of paper-basal-turn at a = 5.7 mm",
    )


#: The offsets a (mm, 9.5:1) that ``fluidrod design paper-basal-turn --profile
#: cone-least-squares`` chooses for the paper's inputs (the largest smallest margin over
#: the 10 steps; designer.design_carrier, to its tolerance of 0.126 mm): the built-in
#: ``synth-curved`` and ``synth-straight``. Stored so that loading them costs one
#: synthesis, not a design search; tests/test_patient.py runs the search and checks it
#: gives these offsets.
DESIGNED_OFFSETS = {"curved": 10.041054921258842, "straight": 6.43802809029432}


def _synth(kind: str, offset_rule: str):
    """The synthesis of a built-in carrier: ``offset_rule`` "designed" (the offset for
    insertability), "paper" (curved: the paper's a = 5.7 mm) or "gap" (straight: the
    straight stand-in, the base gap of the paper's stated curved carrier)."""
    from fluidrod.design.synthesis import straight_offset_for_gap, synthesize

    anatomy = get_anatomy("paper-basal-turn")
    material = ConstantModulus(PAPER_MODULUS, "Elastosil M4644 (paper)")
    if offset_rule == "designed":
        offset = DESIGNED_OFFSETS[kind]
    elif offset_rule == "paper":
        offset = PAPER_OFFSET
    else:
        # the straight stand-in: the gap at the base equals the curved design's a - h - r2; we take the
        # paper's stated curved carrier (r2 = 2.7 mm): 1.35 mm = 1.07 % of L.
        gap = PAPER_OFFSET - PAPER_H - 2.7
        offset = straight_offset_for_gap(
            anatomy,
            gap,
            pressure=PAPER_PRESSURE,
            cavity_radius=PAPER_RI,
            fibre_offset=PAPER_H,
            material=material,
            length=PAPER_LENGTH,
            scale=PAPER_SCALE,
            points=1601,
        )
    return synthesize(
        anatomy,
        kind=kind,
        pressure=PAPER_PRESSURE,
        cavity_radius=PAPER_RI,
        fibre_offset=PAPER_H,
        offset=offset,
        material=material,
        length=PAPER_LENGTH,
        scale=PAPER_SCALE,
        name=_BASE_NAMES[(kind, offset_rule)],
        points=1601,
    )


#: the built-in synthesised carriers: (kind, offset rule) -> name
_BASE_NAMES = {
    ("curved", "designed"): "synth-curved",
    ("straight", "designed"): "synth-straight",
    ("curved", "paper"): "synth-curved-a5.7",
    ("straight", "gap"): "synth-straight-gap",
}


@cache
def builtin_synthesis(kind: str, offset_rule: str = "designed"):
    """The synthesis behind a built-in synthesised carrier (cached): ``kind`` curved or
    straight, ``offset_rule`` "designed" (``synth-curved``, ``synth-straight``), "paper"
    (``synth-curved-a5.7``) or "gap" (``synth-straight-gap``)."""
    return _synth(kind, offset_rule)


_VARIANTS = {"": "cone-least-squares", "-exact": "exact", "-optimal": "cone-shape-optimal"}

_BUILTIN_HELP = {
    "paper-curved": "the paper's 9.5:1 curved carrier as stated (cone 2.0/2.7 mm), E = 0.826 MPa",
    "synth-curved": "our synthesis (paper Eq. 6) for the paper's curved inputs, the offset "
    "a = 10.04 mm chosen for insertability (fluidrod design); least-squares cone",
    "synth-curved-exact": "synth-curved with the exact, non-conical profile r(s)",
    "synth-curved-optimal": "synth-curved with the shape-optimal cone",
    "synth-straight": "stand-in for the paper's straight carrier (docs/model.md, synthesis), the offset "
    "a = 6.44 mm chosen for insertability; least-squares cone",
    "synth-straight-exact": "synth-straight with the exact profile r(s)",
    "synth-straight-optimal": "synth-straight with the shape-optimal cone",
    "synth-curved-a5.7": "our synthesis with the paper's a = 5.7 mm: 1.18 mm (first step) "
    "to 0.22 mm (full insertion) from the inner wall at the stylet tip, below the 1.26 mm "
    "clearance: no admissible pressure at any step",
    "synth-curved-a5.7-exact": "synth-curved-a5.7 with the exact profile r(s)",
    "synth-curved-a5.7-optimal": "synth-curved-a5.7 with the shape-optimal cone",
    "synth-straight-gap": "the straight stand-in with the offset that gives the base gap (that of "
    "the paper's stated curved carrier, 1.35 mm)",
    "synth-straight-gap-exact": "synth-straight-gap with the exact profile r(s)",
    "synth-straight-gap-optimal": "synth-straight-gap with the shape-optimal cone",
}


def builtin_designs() -> dict[str, str]:
    """Names of the built-in designs with a one-line description."""
    return dict(_BUILTIN_HELP)


@cache
def _builtin(name: str) -> Design:
    from dataclasses import replace

    if name == "paper-curved":
        return _paper_curved()
    for (kind, rule), base in sorted(_BASE_NAMES.items(), key=lambda kv: -len(kv[1])):
        if name.startswith(base) and name[len(base) :] in _VARIANTS:
            result = builtin_synthesis(kind, rule)
            return replace(result.get(_VARIANTS[name[len(base) :]]).design, name=name)
    raise InputError(f"design: {name!r} is not a built-in design")  # pragma: no cover


def load_design(name_or_path: str | Path) -> Design:
    """A built-in design by name, or a design read from a TOML file."""
    text = str(name_or_path)
    if text in _BUILTIN_HELP:
        return _builtin(text)
    path = Path(text)
    if not path.is_file():
        raise InputError(
            f"design: {text!r} is neither a built-in design ({', '.join(_BUILTIN_HELP)}) "
            "nor an existing file"
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8-sig"))  # (a BOM is no error)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: not a valid TOML file ({exc})") from None
    return design_from_dict(data, str(path), path.parent)
