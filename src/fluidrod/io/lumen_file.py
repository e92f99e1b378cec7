"""3D cochlea files: segmented surfaces in, the lumen's sidecar file out and in.

Surfaces (:func:`read_surface`): triangulated STL (binary or ASCII), PLY, OBJ and OFF,
read with ``trimesh`` (a core dependency, imported here only); vertices that coincide
are merged, nothing else is repaired (a surface that is not closed, not one tube or has
inverted faces is refused by :func:`fluidrod.anatomy.lumen.check_surface`, naming what is
wrong). The unit is stated (``mm``, ``m``, ``um``) or taken as mm; a surface whose size
is not that of a human scala tympani in the unit given (5-20 mm across) is refused with
the unit it looks like.

A mesh file's coordinate system, where its header or comments name it as 3D Slicer
writes it (``SPACE=LPS`` or ``SPACE=RAS``; Slicer assumes LPS where a mesh names none),
is recorded (:func:`coordinate_space`) so that what is written back in the source's
frame names the same one.

The lumen's sidecar (:func:`save_lumen`, :func:`load_lumen`): a NumPy ``.npz`` beside the
anatomy file with the surface in the CCS (``vertices_mm`` (N, 3), ``faces`` (M, 3)) and
the frame (``rotation`` (3, 3), ``origin_mm`` (3,), ``mm_per_unit``), so that results
can be written back in the source's frame. The anatomy file records its SHA-256 and a
readable summary (:mod:`fluidrod.io.anatomy_file`, table ``[lumen]``).
"""

from __future__ import annotations

import io
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np

from fluidrod.anatomy.cochlea import Anatomy
from fluidrod.anatomy.lumen import CochlearFrame, Lumen
from fluidrod.errors import AnatomyError, InputError
from fluidrod.io.outputs import atomic_write

__all__ = [
    "SURFACE_SUFFIXES",
    "UNITS_MM",
    "coordinate_space",
    "import_cochlea",
    "load_lumen",
    "read_surface",
    "save_lumen",
]

#: Surface files read by :func:`read_surface`.
SURFACE_SUFFIXES = (".stl", ".ply", ".obj", ".off")
#: CAD files read through gmsh (the ``step`` extra)
STEP_SUFFIXES = (".step", ".stp")
#: Length units of a surface file, in mm.
UNITS_MM = {"mm": 1.0, "m": 1000.0, "um": 1e-3, "µm": 1e-3}
#: The size (largest extent, mm) of a human scala tympani that a surface must have.
_SIZE_MM = (4.0, 25.0)


#: 3D Slicer's tag of a mesh file's coordinate system (in an STL's header or first line,
#: a PLY's or an OBJ's comments).
_SPACE_TAG = re.compile(rb"SPACE=(RAS|LPS)\b")


def coordinate_space(path: str | Path) -> str | None:
    """The coordinate system (``"LPS"`` or ``"RAS"``) that a mesh file's header names as
    3D Slicer writes it (``SPACE=LPS``), in its first 4 kB; None where it names none."""
    with open(path, "rb") as fh:
        head = fh.read(4096)
    match = _SPACE_TAG.search(head)
    return None if match is None else match.group(1).decode("ascii")


def read_surface(
    path: str | Path, units: str | None = None
) -> tuple[np.ndarray, np.ndarray, float]:
    """The vertices (N, 3, source units), faces (M, 3) and the unit in mm of a surface
    file (module docstring)."""
    p = Path(path)
    if p.suffix.lower() not in SURFACE_SUFFIXES + STEP_SUFFIXES:
        raise InputError(
            f"{p}: a {p.suffix or 'suffix-less'} file; expected a surface "
            f"({', '.join(SURFACE_SUFFIXES + STEP_SUFFIXES)})"
        )
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    if p.suffix.lower() in STEP_SUFFIXES:
        from fluidrod.io.step_file import read_step

        vertices, faces = read_step(p)
    else:
        import trimesh

        try:
            mesh = trimesh.load(p, force="mesh", process=False, validate=False)
        except Exception as exc:  # trimesh raises many types on a malformed file
            raise InputError(f"{p}: not a readable {p.suffix} surface ({exc})") from None
        raw = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
        if not np.all(np.isfinite(raw)):
            bad = int(np.sum(~np.isfinite(raw).all(axis=1)))
            raise AnatomyError(f"{p}: {bad} vertices are not finite (NaN or inf coordinates)")
        if hasattr(mesh, "merge_vertices"):
            mesh.merge_vertices()  # (an STL repeats each triangle's corners)
        vertices = np.asarray(getattr(mesh, "vertices", np.zeros((0, 3))), dtype=float)
        faces = np.asarray(getattr(mesh, "faces", np.zeros((0, 3))), dtype=np.intp)
    if len(faces) == 0:
        raise AnatomyError(f"{p}: holds no triangles")
    extent = float(np.ptp(vertices, axis=0).max())
    if units is None:
        mm = 1.0
        if not _SIZE_MM[0] <= extent <= _SIZE_MM[1]:
            guess = next(
                (u for u, f in UNITS_MM.items() if _SIZE_MM[0] <= extent * f <= _SIZE_MM[1]),
                None,
            )
            hint = f"; it looks like {guess}: give --units {guess}" if guess else ""
            raise AnatomyError(
                f"{p}: {extent:.4g} units across; a scala tympani is "
                f"{_SIZE_MM[0]:g}-{_SIZE_MM[1]:g} mm across{hint}"
            )
    else:
        if units not in UNITS_MM:
            raise InputError(f"--units: {units!r}; expected one of {', '.join(UNITS_MM)}")
        mm = UNITS_MM[units]
        if not _SIZE_MM[0] <= extent * mm <= _SIZE_MM[1]:
            raise AnatomyError(
                f"{p}: {extent * mm:.4g} mm across in {units}; a scala tympani is "
                f"{_SIZE_MM[0]:g}-{_SIZE_MM[1]:g} mm across (is the unit right?)"
            )
    return vertices, faces, mm


def save_lumen(lumen: Lumen, path: str | Path) -> Path:
    """Write the lumen's sidecar ``.npz`` atomically (module docstring)."""
    buffer = io.BytesIO()
    np.savez_compressed(
        buffer,
        vertices_mm=lumen.vertices,
        faces=lumen.faces.astype(np.int64),
        rotation=lumen.frame.rotation,
        origin_mm=lumen.frame.origin,
        mm_per_unit=np.array(lumen.frame.mm_per_unit),
    )
    return atomic_write(path, buffer.getvalue())


def load_lumen(path: str | Path) -> Lumen:
    """Read a lumen's sidecar ``.npz``; errors name the file and what is missing."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file (the lumen's sidecar of the anatomy file)")
    try:
        with np.load(p, allow_pickle=False) as data:
            arrays = {k: np.asarray(data[k]) for k in data.files}
    except (OSError, ValueError) as exc:
        raise InputError(f"{p}: not a lumen file ({exc})") from None
    missing = {"vertices_mm", "faces", "rotation", "origin_mm", "mm_per_unit"} - set(arrays)
    if missing:
        raise InputError(f"{p}: not a lumen file (missing {', '.join(sorted(missing))})")
    frame = CochlearFrame(
        arrays["rotation"].astype(float),
        arrays["origin_mm"].astype(float),
        float(arrays["mm_per_unit"]),
    )
    return Lumen.in_ccs(arrays["vertices_mm"].astype(float), arrays["faces"].astype(np.intp), frame)


def import_cochlea(
    path: str | Path,
    *,
    units: str | None = None,
    frame: str = "found",
    name: str | None = None,
    tolerance: float = 0.1,
    depth: float | None = None,
) -> Anatomy:
    """A 3D anatomy from a segmented surface file: read (:func:`read_surface`), checked,
    placed in the CCS (found: ``frame="found"`` or ``"scanner"``, the file in the
    scanner's frame; or ``frame="ccs"``: the file's own axes, its z the modiolar axis
    through its origin), and its planar walls taken from the lumen
    (:func:`fluidrod.anatomy.lumen_anatomy.anatomy_from_lumen`; ``tolerance`` mm,
    ``depth`` rad). The source's name, SHA-256, unit, coordinate system (where its header
    names one: :func:`coordinate_space`) and frame are recorded."""
    from fluidrod.anatomy.lumen import lumen_from_surface
    from fluidrod.anatomy.lumen_anatomy import anatomy_from_lumen
    from fluidrod.io.anatomy_file import file_sha256

    p = Path(path)
    vertices, faces, mm = read_surface(p, units)
    what = p.name
    if frame not in ("found", "scanner", "ccs"):
        raise InputError(f"--frame: {frame!r}; expected 'found' (or 'scanner') or 'ccs'")
    frame = "found" if frame == "scanner" else frame
    given = CochlearFrame(np.eye(3), np.zeros(3), mm) if frame == "ccs" else None
    try:
        lumen = lumen_from_surface(vertices, faces, mm_per_unit=mm, frame=given, what=what)
    except AnatomyError as exc:
        if given is not None and "modiolar axis passes" in str(exc):
            raise AnatomyError(
                f"{what}: its z axis through its origin is not the modiolar axis ({exc}); "
                "import without --frame ccs to find the axis"
            ) from None
        raise
    ccs = lumen.frame
    source = {
        "file": p.name,
        "sha256": file_sha256(p),
        "units": next((u for u, f in UNITS_MM.items() if f == mm), f"{mm:g} mm"),
    }
    space = None if p.suffix.lower() in STEP_SUFFIXES else coordinate_space(p)
    if space is not None:
        source["coordinate_space"] = space
    anat = anatomy_from_lumen(
        lumen,
        name=name or p.stem,
        tolerance=tolerance,
        depth=depth,
        sources={"lumen": source},
    )
    tilt = math.degrees(math.acos(min(1.0, abs(float(ccs.rotation[2, 2])))))
    extra = dict(anat.extra)
    extra["lumen_source"] = {
        "source": source,
        "frame": {
            "mode": frame,
            "axis_tilt_from_source_z_deg": tilt,
            "axis_in_source": ccs.rotation[2].tolist(),
            "origin_in_source_mm": ccs.origin.tolist(),
        },
    }
    return replace(anat, extra=extra)
