"""CAD surfaces (STEP) as triangulated surfaces, through gmsh (the ``step`` extra).

A STEP file holds the lumen as trimmed spline faces. gmsh's OpenCASCADE kernel reads them
and its mesher triangulates each face; the exported mean scala tympani (and lofted CAD
surfaces like it) has one face it cannot mesh ("Impossible to mesh periodic surface"): a
periodic sliver, zero-width to within a micrometre, left between two faces of the loft
where its seam closes. Such a face is left out of the mesh and its two boundary curves,
which then lie on each other, are joined node for node (a seam), which closes the
surface; a face that cannot be meshed and is not such a sliver is refused with what it
is. The mesh's size is 1 % of the model's extent (0.1 mm on a 10 mm scala tympani), the
unit that of the file (mm for STEP, unless the file says otherwise: gmsh converts).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fluidrod.errors import AnatomyError, InputError

__all__ = ["read_step"]

#: Largest distance (in the file's unit, relative to the model's extent) at which the two
#: sides of a sliver face count as one seam.
SEAM_TOLERANCE = 1e-3


def _gmsh():
    try:
        import gmsh
    except ImportError:
        raise InputError(
            "reading a STEP file needs gmsh: pip install 'fluidrod[step]' (or export an STL "
            "from the CAD tool)"
        ) from None
    return gmsh


def read_step(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """The vertices (N, 3, the file's unit) and faces (M, 3) of a STEP file's surface
    (module docstring)."""
    p = Path(path)
    if not p.is_file():
        raise InputError(f"{p}: no such file")
    gmsh = _gmsh()
    gmsh.initialize(readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        try:
            gmsh.model.occ.importShapes(str(p))
            gmsh.model.occ.synchronize()
        except Exception as exc:  # gmsh raises a bare Exception with OCC's message
            raise InputError(f"{p}: not a readable STEP file ({exc})") from None
        surfaces = [tag for _, tag in gmsh.model.getEntities(2)]
        if not surfaces:
            raise AnatomyError(f"{p}: holds no surface")
        lo, hi = gmsh.model.getBoundingBox(-1, -1)[:3], gmsh.model.getBoundingBox(-1, -1)[3:]
        extent = float(np.max(np.subtract(hi, lo)))
        gmsh.option.setNumber("Mesh.MeshSizeMax", 0.01 * extent)
        gmsh.option.setNumber("Mesh.MeshOnlyVisible", 1)
        # the slivers left out before meshing (gmsh takes long to fail on them)
        hidden = [tag for tag in surfaces if _is_sliver(gmsh, tag, SEAM_TOLERANCE * extent)]
        if hidden:
            gmsh.model.setVisibility([(2, tag) for tag in hidden], 0)
        while True:
            try:
                gmsh.model.mesh.generate(2)
                break
            except Exception as exc:
                bad = _failed_surface(str(exc), surfaces, hidden)
                if bad is None:
                    raise AnatomyError(f"{p}: gmsh cannot mesh it ({exc})") from None
                hidden.append(bad)
                gmsh.model.mesh.clear()
                gmsh.model.setVisibility([(2, bad)], 0)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        vertices = np.asarray(coords, dtype=float).reshape(-1, 3)
        index = {int(t): i for i, t in enumerate(tags)}
        faces = []
        for tag in surfaces:
            if tag in hidden:
                continue
            _, _, nodes = gmsh.model.mesh.getElements(2, tag)
            if len(nodes):
                faces.append(
                    np.array([index[int(n)] for n in np.concatenate(nodes)]).reshape(-1, 3)
                )
        triangles = np.vstack(faces) if faces else np.zeros((0, 3), dtype=np.intp)
        for tag in hidden:  # each a sliver: its two sides joined into a seam
            triangles = _seam(gmsh, p, tag, vertices, index, triangles, SEAM_TOLERANCE * extent)
    finally:
        gmsh.finalize()
    used = np.unique(triangles)
    remap = np.full(len(vertices), -1)
    remap[used] = np.arange(len(used))
    return vertices[used], remap[triangles]


def _is_sliver(gmsh, tag: int, tolerance: float) -> bool:
    """Whether face ``tag`` is bounded by two curves that lie on each other within
    ``tolerance`` (sampled along each)."""
    from scipy.spatial import cKDTree

    _, curves = gmsh.model.getAdjacencies(2, tag)
    if len(curves) != 2:
        return False
    samples = []
    for curve in curves:
        lo, hi = gmsh.model.getParametrizationBounds(1, int(curve))
        params = np.linspace(float(lo[0]), float(hi[0]), 200)
        samples.append(np.asarray(gmsh.model.getValue(1, int(curve), params)).reshape(-1, 3))
    gap = max(cKDTree(samples[1 - k]).query(samples[k])[0].max() for k in (0, 1))
    spacing = max(float(np.linalg.norm(np.diff(s, axis=0), axis=1).max()) for s in samples)
    return bool(gap <= tolerance + spacing)


def _failed_surface(message: str, surfaces: list[int], hidden: list[int]) -> int | None:
    """The surface a gmsh error names ("... surface 2"), if it is one not yet hidden."""
    words = message.replace(",", " ").split()
    for k, word in enumerate(words[:-1]):
        if word.lower() == "surface" and words[k + 1].isdigit():
            tag = int(words[k + 1])
            if tag in surfaces and tag not in hidden:
                return tag
    return None


def _seam(gmsh, path: Path, tag: int, vertices, index, triangles, tolerance: float):
    """``triangles`` with the nodes of the second boundary curve of the unmeshable face
    ``tag`` replaced by the first's (an error unless it is a sliver: two curves whose
    nodes lie on each other within ``tolerance``)."""
    _, curves = gmsh.model.getAdjacencies(2, tag)
    if len(curves) != 2:
        raise AnatomyError(
            f"{path}: gmsh cannot mesh surface {tag} ({len(curves)} boundary curves; not a "
            "sliver between two): export an STL from the CAD tool"
        )
    sides = []
    for curve in curves:
        nodes, _, params = gmsh.model.mesh.getNodes(1, int(curve), includeBoundary=True)
        ids = np.array([index[int(n)] for n in nodes])
        if len(params) >= len(ids):  # along the curve (its end nodes come last otherwise)
            ids = ids[np.argsort(np.asarray(params)[: len(ids)], kind="stable")]
        sides.append(ids)
    a, b = sides
    if len(a) != len(b):
        raise AnatomyError(f"{path}: surface {tag}'s two sides have different meshes")
    pa, pb = vertices[a], vertices[b]
    if np.linalg.norm(pa[0] - pb[0]) > np.linalg.norm(pa[0] - pb[-1]):
        b = b[::-1]
        pb = pb[::-1]
    gap = float(np.max(np.linalg.norm(pa - pb, axis=1)))
    if gap > tolerance:
        raise AnatomyError(
            f"{path}: gmsh cannot mesh surface {tag}, and it is no sliver: its two sides are "
            f"up to {gap:.3g} apart; export an STL from the CAD tool"
        )
    remap = np.arange(len(vertices))
    remap[b] = a
    merged = remap[triangles]
    keep = (
        (merged[:, 0] != merged[:, 1])
        & (merged[:, 1] != merged[:, 2])
        & (merged[:, 0] != merged[:, 2])
    )
    return merged[keep]
