"""Hostile input: a clear one-line error and exit code 2, never a traceback, a silent
result or a file left behind (issue: bad input and faults).

Every case runs the command line in-process from an empty working folder; the inputs
lie elsewhere. After the run the working folder must still be empty: no output, no
temporary file.
"""

from __future__ import annotations

import json
import math
import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from child_process import sigint_default

import fluidrod as fr
from fluidrod.apps.cli import main

ROOT = Path(__file__).resolve().parents[1]

GOOD_DESIGN = """
name = "d"
kind = "straight"
length = "100 mm"
cavity_radius = "0.95 mm"
fibre_offset = "1.65 mm"
scale = 9.5
design_pressure = "6 bar"
target_offset = "6 mm"
anatomy = "paper-basal-turn"
[outer_radius]
shape = "conical"
tip = "2.5 mm"
base = "3.5 mm"
[intrinsic_curvature]
shape = "zero"
[material]
modulus = "0.826 MPa"
"""

GOOD_ANATOMY = """
name = "a"
[inner]
polynomial_per_mm = [0.116, 0.0109]
length = "12 mm"
[outer]
width = "1.8 mm"
"""


def _replace(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new)


#: design files: name -> contents
DESIGNS = {
    "top-key.toml": GOOD_DESIGN + 'colour = "red"\n',
    "shap.toml": _replace(GOOD_DESIGN, 'shape = "zero"', 'shap = "target"'),
    "tipp.toml": _replace(GOOD_DESIGN, 'tip = "2.5 mm"', 'tipp = "2.5 mm"'),
    "modulus-bare.toml": _replace(GOOD_DESIGN, 'modulus = "0.826 MPa"', "modulus = 0.826"),
    "modulus-neg.toml": _replace(GOOD_DESIGN, 'modulus = "0.826 MPa"', 'modulus = "-1 MPa"'),
    "modulus-two.toml": _replace(
        GOOD_DESIGN,
        'modulus = "0.826 MPa"',
        'modulus = "0.826 MPa"\ntable_file = "e.csv"',
    ),
    "kind.toml": _replace(GOOD_DESIGN, 'kind = "straight"', 'kind = "wavy"'),
    "length-text.toml": _replace(GOOD_DESIGN, 'length = "100 mm"', 'length = "abc"'),
    "length-bare.toml": _replace(GOOD_DESIGN, 'length = "100 mm"', 'length = "100"'),
    "length-bar.toml": _replace(GOOD_DESIGN, 'length = "100 mm"', 'length = "100 bar"'),
    "length-huge.toml": _replace(GOOD_DESIGN, 'length = "100 mm"', 'length = "1e9 mm"'),
    "cavity.toml": _replace(GOOD_DESIGN, 'cavity_radius = "0.95 mm"', 'cavity_radius = "2 mm"'),
    "fibre-out.toml": _replace(GOOD_DESIGN, 'tip = "2.5 mm"', 'tip = "1.5 mm"'),
    "not-toml.toml": "this is = = not toml\n",
    "table-len.toml": _replace(
        GOOD_DESIGN,
        'shape = "conical"\ntip = "2.5 mm"\nbase = "3.5 mm"',
        'shape = "table"\narc_length_mm = [0, 50, 100]\nradius_mm = [3, 2.5]',
    ),
    "table-order.toml": _replace(
        GOOD_DESIGN,
        'shape = "conical"\ntip = "2.5 mm"\nbase = "3.5 mm"',
        'shape = "table"\narc_length_mm = [0, 60, 50, 100]\nradius_mm = [3, 3, 2.5, 2.5]',
    ),
    "curvature-huge.toml": _replace(
        GOOD_DESIGN, 'shape = "zero"', 'shape = "constant"\nvalue = "1e6 1/mm"'
    ),
    "pressure-zero.toml": _replace(
        GOOD_DESIGN, 'design_pressure = "6 bar"', 'design_pressure = "0 bar"'
    ),
    "rigid-range.toml": GOOD_DESIGN + '[[rigid_segments]]\nstart = "90 mm"\nend = "120 mm"\n',
    "rigid-key.toml": GOOD_DESIGN + '[[rigid_segments]]\nstrat = "10 mm"\nend = "12 mm"\n',
    "scale-neg.toml": _replace(GOOD_DESIGN, "scale = 9.5", "scale = -1"),
    "scale-text.toml": _replace(GOOD_DESIGN, "scale = 9.5", 'scale = "9.5"'),
    "mat-table-key.toml": _replace(
        GOOD_DESIGN,
        'modulus = "0.826 MPa"',
        "[material.table]\npressure_bar = [0, 6]\nmodulus = [0.8, 0.8]",
    ),
    "mat-table-order.toml": _replace(
        GOOD_DESIGN,
        'modulus = "0.826 MPa"',
        "[material.table]\npressure_bar = [6, 0]\nmodulus_MPa = [0.8, 0.8]",
    ),
    "target-anatomy.toml": _replace(
        _replace(GOOD_DESIGN, 'shape = "zero"', 'shape = "target"'),
        'anatomy = "paper-basal-turn"',
        'anatomy = "nowhere.toml"',
    ),
    "target-offset.toml": _replace(
        _replace(GOOD_DESIGN, 'shape = "zero"', 'shape = "target"'), 'target_offset = "6 mm"\n', ""
    ),
    "anatomy-number.toml": _replace(GOOD_DESIGN, 'anatomy = "paper-basal-turn"', "anatomy = 5"),
    "offset-neg.toml": _replace(GOOD_DESIGN, 'target_offset = "6 mm"', 'target_offset = "-6 mm"'),
}

ANATOMIES = {
    "a-top.toml": GOOD_ANATOMY + 'colour = "red"\n',
    "a-lenght.toml": _replace(GOOD_ANATOMY, 'length = "12 mm"', 'lenght = "12 mm"'),
    "a-widht.toml": _replace(GOOD_ANATOMY, 'width = "1.8 mm"', 'widht = "1.8 mm"'),
    "a-nan.toml": _replace(GOOD_ANATOMY, "[0.116, 0.0109]", "[nan, 0.0109]"),
    "a-neg-length.toml": _replace(GOOD_ANATOMY, 'length = "12 mm"', 'length = "-12 mm"'),
    "a-no-inner.toml": 'name = "a"\n[outer]\nwidth = "1.8 mm"\n',
    "a-neg-width.toml": _replace(GOOD_ANATOMY, 'width = "1.8 mm"', 'width = "-1.8 mm"'),
    "a-model.toml": 'name = "a"\nmodel = "fibonacci"\n',
    "a-escude.toml": 'name = "a"\nmodel = "escude"\na_value = "15 mm"\n',
    "a-unit.toml": _replace(GOOD_ANATOMY, "polynomial_per_mm", "polynomial"),
    "a-two-outer.toml": GOOD_ANATOMY + "x_mm = [1, 2]\n",
    "a-xy.toml": 'name = "a"\n[inner]\nx_mm = [0, 1, 2, 3, 4, 5, 6, 7, 8]\ny_mm = [0, 1]\n',
    "a-scale.toml": "scale = 0\n" + GOOD_ANATOMY,
    "a-sign.toml": _replace(GOOD_ANATOMY, "[0.116, 0.0109]", "[0.1, -0.03]"),
}

POINTS = {
    "p-cols.csv": "a,b\n" + "".join(f"{i},{i}\n" for i in range(20)),
    "p-text.csv": "x,y\n" + "".join(f"{i},{i * i}\n" for i in range(19)) + "3,abc\n",
    "p-nan.csv": "x,y\n" + "".join(f"{i},{0.01 * i * i}\n" for i in range(19)) + "nan,1\n",
    "p-unit.csv": "x [furlong],y [furlong]\n" + "".join(f"{i},{i}\n" for i in range(20)),
    "p-few.csv": "x,y\n0,0\n1,0\n2,0.1\n",
    "p-back.csv": "x,y\n" + "".join(f"{i},0\n" for i in range(20)) + "10,0.1\n",
    "p-binary.csv": "\x00\xff\xfe",
    "p-empty.csv": "",
}

MEASUREMENTS = {
    "m-nan.csv": "demonstrator,model_pressure [bar],measured [bar]\n1,3,nan\n2,3,3.1\n",
    "m-negmodel.csv": "demonstrator,model_pressure [bar],measured [bar]\n1,-3,3\n2,-3,3.1\n",
    "m-unit.csv": "demonstrator,model_pressure,measured\n1,3,3\n2,3,3.1\n",
    "m-cols.csv": "who,what\n1,2\n",
    "m-text.csv": "demonstrator,model_pressure [bar],measured [bar]\n1,3,lots\n",
    "pts-nan.csv": "x,y\n0,0\n1,nan\n2,0\n",
    "ux-nan.csv": "stretch,stress [MPa]\n1,0\n1.1,nan\n1.2,0.2\n",
    "ux-unit.csv": "stretch,stress\n1,0\n1.1,0.1\n1.2,0.2\n",
    "ux-neg.csv": "stretch,stress [MPa]\n-1,0\n1.1,0.1\n1.2,0.2\n",
}


#: 3D point lists and surfaces: name -> contents (text, or bytes for a binary STL)
MARKUP = '{"markups": [{"type": "%s", "coordinateUnits": "%s", "controlPoints": %s}]}'
POINTS_3D = {
    "angle.mrk.json": MARKUP
    % ("Angle", "mm", '[{"position": [0, 0, 0]}, {"position": [1, 1, 1]}]'),
    "inch.mrk.json": MARKUP
    % ("Curve", "inch", '[{"position": [0, 0, 0]}, {"position": [1, 1, 1]}]'),
    "one.mrk.json": MARKUP % ("Curve", "mm", '[{"position": [0, 0, 0]}]'),
    "nopos.mrk.json": MARKUP % ("Curve", "mm", '[{"id": 1}, {"id": 2}]'),
    "nan.mrk.json": MARKUP
    % ("Curve", "mm", '[{"position": [0, 0, NaN]}, {"position": [1, 1, 1]}]'),
    "notjson.mrk.json": "markups: [",
    "nomarkups.mrk.json": '{"points": []}',
    "bad.fcsv": "# columns = id,x,y,z\nF-1,0,zero,0\nF-2,1,1,1\n",
    "nocols.fcsv": "# columns = id,a,b,c\nF-1,0,0,0\nF-2,1,1,1\n",
    "line3d.csv": "x,y,z\n0,0,0\n1,1,1\n2,2,2\n3,3,3\n4,4,4\n5,5,5\n6,6,6\n7,7,7\n8,8,8\n",
    "open.stl": "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 10 0 0\n"
    "vertex 0 10 0\nendloop\nendfacet\nendsolid s\n",
    "empty.stl": "",
    "garbage.step": "ISO-10303-21;\nthis is not a STEP file\n",
    "truncated.stl": b"binary stl header".ljust(80, b" ")
    + (1000).to_bytes(4, "little")
    + b"\x00" * 50,
}


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("inputs")
    for name, content in POINTS_3D.items():
        if isinstance(content, bytes):
            (folder / name).write_bytes(content)
        else:
            (folder / name).write_text(content)
    for name, content in EXTRA.items():
        if isinstance(content, bytes):
            (folder / name).write_bytes(content)
        else:
            (folder / name).write_text(content)
    for table in (DESIGNS, ANATOMIES, POINTS, MEASUREMENTS):
        for name, text in table.items():
            path = folder / name
            if name == "p-binary.csv":
                path.write_bytes(b"\x00\xff\xfe\x00")
            else:
                path.write_text(text)
    (folder / "good.toml").write_text(GOOD_DESIGN)
    (folder / "anatomy.toml").write_text(GOOD_ANATOMY)
    inner, outer = _walls()
    _points(folder / "inner.csv", inner)
    _points(folder / "outer.csv", outer)
    _points(folder / "crossing.csv", inner[::-1] * [1.0, 1.0] - [0.0, 3.0])
    (folder / "a-folder").mkdir()
    (folder / "meas.csv").write_text(
        "demonstrator,model_pressure [bar],measured [bar]\n1,3,3.1\n2,3,2.9\n"
    )
    return folder


def _walls():
    from ct_patient import log_spiral_walls, segmented_points

    inner, outer = log_spiral_walls(entry=1.0)
    return segmented_points(inner, 200, 0.01, seed=1), segmented_points(outer, 200, 0.01, seed=2)


def _points(path: Path, points: np.ndarray) -> None:
    path.write_text("x,y\n" + "".join(f"{x},{y}\n" for x, y in points))


# --------------------------------------------------------------------------- round 4
def _stl_binary(triangles, count=None) -> bytes:
    """A binary STL of ``triangles`` (each three (x, y, z) corners, mm); ``count`` the
    header's triangle count if it should lie."""
    data = b"fluidrod test".ljust(80, b" ") + struct.pack(
        "<I", len(triangles) if count is None else count
    )
    for t in triangles:
        data += struct.pack("<12fH", 0, 0, 0, *np.asarray(t, dtype=float).ravel(), 0)
    return data


#: more inputs for the cases below: name -> contents (text, or bytes)
EXTRA: dict[str, str | bytes] = {}
EXTRA["bom.toml"] = "\ufeff" + GOOD_DESIGN.replace('name = "d"', 'name = "bom"')
EXTRA["a-wound.toml"] = (
    'name = "a"\n[inner]\npolynomial_per_mm = [-0.116, -0.0109]\nlength = "12 mm"\n[outer]\nwidth = "1.8 mm"\n'
)
EXTRA["a-len-tiny.toml"] = GOOD_ANATOMY.replace('length = "12 mm"', 'length = "1e-9 mm"')
EXTRA["a-len-huge.toml"] = GOOD_ANATOMY.replace('length = "12 mm"', 'length = "1e6 mm"')
EXTRA["a-width-huge.toml"] = GOOD_ANATOMY.replace('width = "1.8 mm"', 'width = "1 m"')
EXTRA["a-width-zero.toml"] = GOOD_ANATOMY.replace('width = "1.8 mm"', 'width = "0 mm"')
EXTRA["a-name-long.toml"] = GOOD_ANATOMY.replace('name = "a"', 'name = "' + "x" * 5000 + '"')
EXTRA["a-poly-long.toml"] = GOOD_ANATOMY.replace(
    "[0.116, 0.0109]", "[" + ", ".join(["0.1"] * 50) + "]"
)
EXTRA["a-poly-empty.toml"] = GOOD_ANATOMY.replace("[0.116, 0.0109]", "[]")
EXTRA["a-poly-text.toml"] = GOOD_ANATOMY.replace("[0.116, 0.0109]", '["a", "b"]')
EXTRA["a-xy-repeat.toml"] = (
    'name = "a"\n[inner]\nx_mm = [0, 0, 0, 0, 0, 0, 0, 0, 0]\ny_mm = [0, 0, 0, 0, 0, 0, 0, 0, 0]\n'
)
EXTRA["a-scale-text.toml"] = 'scale = "big"\n' + GOOD_ANATOMY
EXTRA["a-outer-both.toml"] = GOOD_ANATOMY.replace(
    'width = "1.8 mm"', 'width = "1.8 mm"\npolynomial_per_mm = [0.05]'
)
EXTRA["d-name-html.toml"] = GOOD_DESIGN.replace('name = "d"', 'name = "<b>x</b>"')
EXTRA["d-length-neg.toml"] = GOOD_DESIGN.replace('length = "100 mm"', 'length = "-100 mm"')
EXTRA["d-length-zero.toml"] = GOOD_DESIGN.replace('length = "100 mm"', 'length = "0 mm"')
EXTRA["d-length-comma.toml"] = GOOD_DESIGN.replace('length = "100 mm"', 'length = "100,5 mm"')
EXTRA["d-cavity-neg.toml"] = GOOD_DESIGN.replace(
    'cavity_radius = "0.95 mm"', 'cavity_radius = "-0.95 mm"'
)
EXTRA["d-cavity-bar.toml"] = GOOD_DESIGN.replace(
    'cavity_radius = "0.95 mm"', 'cavity_radius = "0.95 bar"'
)
EXTRA["d-fibre-zero.toml"] = GOOD_DESIGN.replace(
    'fibre_offset = "1.65 mm"', 'fibre_offset = "0 mm"'
)
EXTRA["d-scale-zero.toml"] = GOOD_DESIGN.replace("scale = 9.5", "scale = 0")
EXTRA["d-scale-huge.toml"] = GOOD_DESIGN.replace("scale = 9.5", "scale = 1e9")
EXTRA["d-pressure-mm.toml"] = GOOD_DESIGN.replace(
    'design_pressure = "6 bar"', 'design_pressure = "6 mm"'
)
EXTRA["d-pressure-huge.toml"] = GOOD_DESIGN.replace(
    'design_pressure = "6 bar"', 'design_pressure = "1e9 bar"'
)
EXTRA["d-tip-neg.toml"] = GOOD_DESIGN.replace('tip = "2.5 mm"', 'tip = "-2.5 mm"')
EXTRA["d-base-text.toml"] = GOOD_DESIGN.replace('base = "3.5 mm"', 'base = "thick"')
EXTRA["d-base-inf.toml"] = GOOD_DESIGN.replace('base = "3.5 mm"', 'base = "inf mm"')
EXTRA["d-shape-wrong.toml"] = GOOD_DESIGN.replace('shape = "conical"', 'shape = "spline"')
EXTRA["d-curv-shape.toml"] = GOOD_DESIGN.replace('shape = "zero"', 'shape = "helix"')
EXTRA["d-curv-noval.toml"] = GOOD_DESIGN.replace('shape = "zero"', 'shape = "constant"')
EXTRA["d-material-none.toml"] = GOOD_DESIGN.replace('[material]\nmodulus = "0.826 MPa"\n', "")
EXTRA["d-material-str.toml"] = GOOD_DESIGN.replace(
    '[material]\nmodulus = "0.826 MPa"\n', 'material = "silicone"\n'
)
EXTRA["d-table-file-up.toml"] = GOOD_DESIGN.replace(
    'modulus = "0.826 MPa"', 'table_file = "../../etc/passwd"'
)
EXTRA["d-table-file-abs.toml"] = GOOD_DESIGN.replace(
    'modulus = "0.826 MPa"', 'table_file = "/etc/passwd"'
)
EXTRA["d-table-file-missing.toml"] = GOOD_DESIGN.replace(
    'modulus = "0.826 MPa"', 'table_file = "e.csv"'
)
EXTRA["d-rigid-neg.toml"] = GOOD_DESIGN + '[[rigid_segments]]\nstart = "-5 mm"\nend = "10 mm"\n'
EXTRA["d-rigid-rev.toml"] = GOOD_DESIGN + '[[rigid_segments]]\nstart = "20 mm"\nend = "10 mm"\n'
EXTRA["d-kind-num.toml"] = GOOD_DESIGN.replace('kind = "straight"', "kind = 3")
EXTRA["d-name-num.toml"] = GOOD_DESIGN.replace('name = "d"', "name = 3")
EXTRA["d-dup-key.toml"] = GOOD_DESIGN + 'name = "again"\n'
EXTRA["d-empty.toml"] = ""
EXTRA["d-table-nan.toml"] = GOOD_DESIGN.replace(
    'shape = "conical"\ntip = "2.5 mm"\nbase = "3.5 mm"',
    'shape = "table"\narc_length_mm = [0, 50, 100]\nradius_mm = [3, nan, 2.5]',
)
EXTRA["d-table-one.toml"] = GOOD_DESIGN.replace(
    'shape = "conical"\ntip = "2.5 mm"\nbase = "3.5 mm"',
    'shape = "table"\narc_length_mm = [0]\nradius_mm = [3]',
)
EXTRA["d-table-short.toml"] = GOOD_DESIGN.replace(
    'shape = "conical"\ntip = "2.5 mm"\nbase = "3.5 mm"',
    'shape = "table"\narc_length_mm = [0, 50]\nradius_mm = [3, 2.5]',
)
EXTRA["d-mat-table-neg.toml"] = GOOD_DESIGN.replace(
    'modulus = "0.826 MPa"', "[material.table]\npressure_bar = [0, 6]\nmodulus_MPa = [0.8, -0.8]"
)
EXTRA["d-mat-table-len.toml"] = GOOD_DESIGN.replace(
    'modulus = "0.826 MPa"', "[material.table]\npressure_bar = [0, 6, 7]\nmodulus_MPa = [0.8, 0.8]"
)
# points
EXTRA["p-header.csv"] = "x,y\n"
EXTRA["p-semicolon.csv"] = "x;y\n" + "".join(f"{i};{0.01 * i * i}\n" for i in range(20))
EXTRA["p-comma-dec.csv"] = "x,y\n" + "".join(f'"{i},5","{i},1"\n' for i in range(20))
EXTRA["p-inf.csv"] = "x,y\n" + "".join(f"{i},{0.01 * i * i}\n" for i in range(19)) + "inf,1\n"
EXTRA["p-repeat.csv"] = "x,y\n" + "".join("1,1\n" for i in range(20))
EXTRA["p-3col.csv"] = "x,y,w\n" + "".join(f"{i},{0.01 * i * i},a\n" for i in range(20))
EXTRA["p-m.csv"] = "x [m],y [m]\n" + "".join(f"{i},{0.01 * i * i}\n" for i in range(20))
EXTRA["p-um.csv"] = "x [um],y [um]\n" + "".join(f"{i},{0.01 * i * i}\n" for i in range(20))
EXTRA["p-crlf.csv"] = "x,y\r\n" + "".join(f"{i},{0.01 * i * i}\r\n" for i in range(3))
EXTRA["p-latin1.csv"] = b"x,y\n0,0\n1,\xe9\n"
EXTRA["p-z.csv"] = "x,y,z\n" + "".join(f"{i},{0.01 * i * i},{0.5 * i}\n" for i in range(20))
# 3D
tet = [
    [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
    [(0, 0, 0), (0, 0, 1), (1, 0, 0)],
    [(0, 0, 0), (0, 1, 0), (0, 0, 1)],
    [(1, 0, 0), (0, 0, 1), (0, 1, 0)],
]
EXTRA["tet.stl"] = _stl_binary(tet)
EXTRA["tet-count.stl"] = _stl_binary(tet, count=7)
EXTRA["tet-nan.stl"] = _stl_binary(
    [
        [(0, 0, 0), (1, 0, 0), (0, 1, 0)],
        [(0, 0, 0), (0, 0, 1), (1, 0, 0)],
        [(0, 0, 0), (0, 1, 0), (0, 0, 1)],
        [(1, 0, 0), (0, 0, 1), (float("nan"), 1, 0)],
    ]
)
EXTRA["tet-inverted.stl"] = _stl_binary(
    [[t[0], t[2], t[1]] if i == 0 else t for i, t in enumerate(tet)]
)
EXTRA["two-tets.stl"] = _stl_binary(tet + [[tuple(np.add(v, 5)) for v in t] for t in tet])
EXTRA["tet-degenerate.stl"] = _stl_binary(tet + [[(0, 0, 0), (0, 0, 0), (0, 0, 0)]])
EXTRA["mesh.ply"] = (
    "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\nnot a number\n"
)
EXTRA["mesh.obj"] = "v 0 0 0\nv 1 0 0\nf 1 2 3\n"
EXTRA["mesh.xyz"] = "0 0 0\n"
EXTRA["walls2d-for-import.csv"] = "x,y\n0,0\n1,1\n2,2\n"
EXTRA["big.mrk.json"] = (
    '{"markups": [{"type": "Curve", "coordinateUnits": "mm", "controlPoints": '
    + "["
    + ",".join(f'{{"position": [{i}, 0, 0]}}' for i in range(3))
    + "]}]}"
)
EXTRA["str.mrk.json"] = (
    '{"markups": [{"type": "Curve", "coordinateUnits": "mm", "controlPoints": [{"position": ["a", 0, 0]}, {"position": [1, 1, 1]}]}]}'
)
EXTRA["list.mrk.json"] = "[1, 2, 3]"
EXTRA["fcsv-empty.fcsv"] = "# columns = id,x,y,z\n"
big = [[tuple(10.0 * np.asarray(v)) for v in t] for t in tet]
EXTRA["tet10.stl"] = _stl_binary(big)
nan_big = [list(t) for t in big]
nan_big[3] = [nan_big[3][0], nan_big[3][1], (float("nan"), 10.0, 0.0)]
EXTRA["tet10-nan.stl"] = _stl_binary(nan_big)
EXTRA["tet10-inverted.stl"] = _stl_binary(
    [[t[0], t[2], t[1]] if i == 0 else t for i, t in enumerate(big)]
)
EXTRA["tet10-degenerate.stl"] = _stl_binary(big + [[(0, 0, 0), (0, 0, 0), (0, 0, 0)]])
EXTRA["d-table-file-sub.toml"] = GOOD_DESIGN.replace(
    'modulus = "0.826 MPa"', 'table_file = "/etc/hostname"'
)
EXTRA["a-points-up.toml"] = 'name = "a"\n[inner]\npoints = "../../etc/passwd"\n'
EXTRA["a-lumen-up.toml"] = (
    GOOD_ANATOMY
    + '[lumen]\nfile = "/etc/passwd"\nsha256 = "0"\nplanar_pose = {rotation_rad = 0.0, translation_mm = [0.0, 0.0], mirrored = false}\n'
)
EXTRA["a-outer-modiolar.toml"] = (
    'name = "a"\n[inner]\npolynomial_per_mm = [0.116, 0.0109]\nlength = "12 mm"\n[outer]\nx_mm = ['
    + ", ".join(f"{-0.5 - 0.1 * i:.2f}" for i in range(10))
    + "]\ny_mm = ["
    + ", ".join(f"{0.3 * i:.2f}" for i in range(10))
    + "]\n"
)
EXTRA["a-outer-empty.toml"] = (
    'name = "a"\n[inner]\npolynomial_per_mm = [0.116, 0.0109]\nlength = "12 mm"\n[outer]\n'
)


IN = "{in}"  # the inputs' folder in the cases below

#: (command line, a fragment of the one-line message)
CASES = [
    # --- shape: pressures, free lengths, tolerance, outputs
    ("shape paper-curved --pressure 6", "no unit"),
    ("shape paper-curved --pressure bar", "is not a number with a unit"),
    ("shape paper-curved --pressure=-1bar", "expected >= 0"),
    ("shape paper-curved --pressure nanbar", "is not a number with a unit"),
    ("shape paper-curved --pressure 6mm", "is not a pressure"),
    ("shape paper-curved --pressure ,", "separated by commas"),
    ("shape paper-curved --pressure 0:6:0bar", "step > 0"),
    ("shape paper-curved --pressure 0:1e9:1bar", "at most"),
    ("shape paper-curved --pressure 6:0:1bar", "stop >= start"),
    ("shape paper-curved --pressure 1e400bar", "not a finite number"),
    ("shape paper-curved --pressure 6bar --free-length 2", "--free-length"),
    ("shape paper-curved --pressure 6bar --free-length 0", "--free-length"),
    ("shape paper-curved --pressure 6bar --free-length=-5mm", "free_length"),
    ("shape paper-curved --pressure 6bar --free-length 500mm", "free_length"),
    ("shape paper-curved --pressure 6bar --free-length 5s", "is not a length"),
    ("shape paper-curved --pressure 6bar --tolerance 0", "tolerance"),
    ("shape paper-curved --pressure 6bar --tolerance -1", "tolerance"),
    ("shape paper-curved --pressure 6bar --tolerance nan", "tolerance"),
    ("shape paper-curved --pressure 6bar --plot x.bmp", "unknown format"),
    ("shape nonexistent --pressure 6bar", "neither a built-in"),
    ("shape paper-curved --pressure 6bar --csv " + IN + "/a-folder", "is a folder"),
    ("shape paper-curved --pressure 6bar --csv /dev/null", "not a regular file"),
    ("shape paper-curved --pressure 6bar --json --csv x.csv", "not allowed with"),
    ("shape paper-curved --pressure 6bar --tol 1e-3", "unrecognized arguments: --tol"),
    ("shape paper-curved", "required"),
    ("shape", "required"),
    ("frobnicate", "invalid choice"),
    # --- design files
    *[
        (f"show {IN}/{name}", message)
        for name, message in [
            ("top-key.toml", "unknown key 'colour'"),
            ("shap.toml", "did you mean 'shape'"),
            ("tipp.toml", "did you mean 'tip'"),
            ("modulus-bare.toml", "no unit"),
            ("modulus-neg.toml", "positive modulus"),
            ("modulus-two.toml", "give one of"),
            ("kind.toml", "kind"),
            ("length-text.toml", "no number"),
            ("length-bare.toml", "no unit"),
            ("length-bar.toml", "not a length"),
            ("length-huge.toml", "at most 10000 mm"),
            ("cavity.toml", "fibre_offset"),
            ("fibre-out.toml", "fibre outside the wall"),
            ("not-toml.toml", "not a valid TOML"),
            ("table-len.toml", "equal length"),
            ("table-order.toml", "increase strictly"),
            ("curvature-huge.toml", "curvature x (r + h)"),
            ("pressure-zero.toml", "design_pressure"),
            ("rigid-range.toml", "rigid_segments"),
            ("rigid-key.toml", "did you mean 'start'"),
            ("scale-neg.toml", "scale"),
            ("scale-text.toml", "scale"),
            ("mat-table-key.toml", "did you mean 'modulus_MPa'"),
            ("mat-table-order.toml", "material"),
            ("target-anatomy.toml", "neither a built-in anatomy"),
            ("target-offset.toml", "target_offset"),
            ("anatomy-number.toml", "anatomy"),
            ("offset-neg.toml", "target_offset"),
            ("missing.toml", "neither a built-in design"),
        ]
    ],
    # --- anatomy files
    *[
        (f"cochlea show {IN}/{name}", message)
        for name, message in [
            ("a-top.toml", "unknown key 'colour'"),
            ("a-lenght.toml", "did you mean 'length'"),
            ("a-widht.toml", "did you mean 'width'"),
            ("a-nan.toml", "finite"),
            ("a-neg-length.toml", "positive length"),
            ("a-no-inner.toml", "inner: missing"),
            ("a-neg-width.toml", "positive length"),
            ("a-model.toml", "expected 'escude'"),
            ("a-escude.toml", "outside the range"),
            ("a-unit.toml", "length_unit"),
            ("a-two-outer.toml", "give one of"),
            ("a-xy.toml", "same length"),
            ("a-scale.toml", "scale"),
            ("nowhere.toml", "neither a built-in anatomy"),
            ("escude-A12", "neither a built-in anatomy"),
        ]
    ],
    ("cochlea show escude-A12", "outside the range"),
    ("cochlea show escude-Aten", "escude-A9.23"),
    ("cochlea show paper-basal-turn --scale -1", "--factor"),
    ("cochlea show paper-basal-turn --offset 1", "no unit"),
    # --- cochlea fit: points
    *[
        (f"cochlea fit {IN}/{name}", message)
        for name, message in [
            ("p-cols.csv", "missing column"),
            ("p-text.csv", "is not a number"),
            ("p-nan.csv", "is not finite"),
            ("p-unit.csv", "unknown length unit"),
            ("p-few.csv", "at least"),
            ("p-back.csv", "back-tracks"),
            ("p-binary.csv", "not a text (UTF-8)"),
            ("p-empty.csv", "empty file"),
            ("missing.csv", "no such file"),
        ]
    ],
    (f"cochlea fit {IN}/inner.csv --tolerance 0mm", "positive length"),
    (f"cochlea fit {IN}/inner.csv --tolerance 1", "no unit"),
    (f"cochlea fit {IN}/inner.csv --max-degree 20", "expected 0-12"),
    (f"cochlea fit {IN}/inner.csv --max-degree x", "not a whole number"),
    (f"cochlea fit {IN}/inner.csv --out {IN}/a-folder", "is a folder"),
    (f"cochlea fit {IN}/inner.csv --outer {IN}/crossing.csv", "outer wall"),
    (f"cochlea fit {IN}/inner.csv --ou x.toml", "unrecognized arguments"),
    (f"cochlea fit {IN}/inner.csv --scale 0", "--factor"),
    (f"cochlea fit {IN}/inner.csv --outer {IN}/p-nan.csv", "is not finite"),
    (f"cochlea fit {IN}/inner.csv --tolerance 1e-6mm", "no wall model"),
    # --- synthesize
    *[
        (
            "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm "
            "--fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 126mm "
            f"--scale 9.5 {extra}",
            message,
        )
        for extra, message in [
            ("--radius-range 3mm,1mm", "MIN < MAX"),
            ("--radius-range 3mm", "expected MIN,MAX"),
            ("--segments 1", "segments: 1"),
            ("--segments 500", "expected 0-200"),
            ("--segments 0.5", "not a whole number"),
            ("--approximation bogus", "--approximation"),
            ("--min-wall=-1mm", "min_wall_thickness"),
            ("--name x --out " + IN + "/a-folder", "is a folder"),
            ("--scale 0", "--factor"),
        ]
    ],
    (
        "synthesize paper-basal-turn --kind curved --pressure 0bar --cavity-radius 0.95mm "
        "--fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 126mm --scale 9.5",
        "pressure",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm "
        "--fibre-offset 0.5mm --offset 5.7mm --modulus 0.826MPa --length 126mm --scale 9.5",
        "must exceed cavity_radius",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm "
        "--fibre-offset 1.65mm --offset=-1mm --modulus 0.826MPa --length 126mm --scale 9.5",
        "offset",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm "
        "--fibre-offset 1.65mm --offset 5.7mm --modulus 0MPa --length 126mm --scale 9.5",
        "modulus",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm "
        "--fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 1e9mm --scale 9.5",
        "shorter than the carrier",
    ),
    (
        f"synthesize {IN}/a-sign.toml --kind curved --pressure 6bar --cavity-radius 0.95mm "
        "--fibre-offset 1.65mm --offset 5mm --modulus 0.826MPa --length 100mm --scale 9.5",
        "turns clockwise",
    ),
    ("synthesize paper-basal-turn --kind wavy", "invalid choice"),
    # --- insert
    ("insert paper-curved --clearance 1", "1 % of L"),
    ("insert paper-curved --clearance lots", "no number"),
    ("insert paper-curved --clearance=-1mm", "clearance"),
    ("insert paper-curved --clearance nan%", "not a finite percentage"),
    ("insert paper-curved --steps 0", "expected 1-1000"),
    ("insert paper-curved --steps 100000", "expected 1-1000"),
    ("insert paper-curved --pressure-step 0bar", "pressure_step"),
    ("insert paper-curved --pressure-step 1e-9bar", "at most"),
    ("insert paper-curved --max-pressure=-1bar", "max_pressure"),
    # a decimal comma or a thousands separator is never read as another number
    ("insert paper-curved --max-pressure 2,5bar", "not one number with a unit"),
    ("insert paper-curved --clearance 1,5mm", "not one number with a unit"),
    ("insert paper-curved --pressure-step 0,05bar", "not one number with a unit"),
    ("shape paper-curved --pressure 0;3;6bar", "not one number with a unit"),
    ("design escude-A9.23 --length 1,000mm", "not one number with a unit"),
    ("design escude-A9.23 --length 1_000mm", "not one number with a unit"),
    ("insert paper-curved --stylet-position 1e6mm", "outside the inner wall"),
    ("insert paper-curved --animate x.png", "unknown format"),
    ("insert paper-curved --anatomy nowhere", "neither a built-in anatomy"),
    ("insert paper-curved --offset nanmm", "no number"),
    ("insert paper-curved --rule wavy", "invalid choice"),
    ("insert paper-curved --csv /dev/null", "not a regular file"),
    (f"insert {IN}/good.toml --anatomy {IN}/a-lenght.toml", "did you mean 'length'"),
    # --- scale
    ("scale paper-curved --factor 0 --out x.toml", "--factor"),
    ("scale paper-curved --factor abc --out x.toml", "--factor"),
    ("scale paper-curved --factor 1/0 --out x.toml", "--factor"),
    ("scale paper-curved --factor inf --out x.toml", "--factor"),
    (f"scale paper-curved --factor 2 --out {IN}/a-folder", "is a folder"),
    # --- template
    ("template paper-curved --out t.pdf", "give either"),
    ("template paper-curved --count 1 --out t.pdf", "expected 2-100"),
    ("template paper-curved --count 1000 --out t.pdf", "expected 2-100"),
    ("template paper-curved --pressures 0,6bar --out t.png", "unknown format"),
    ("template paper-curved --pressures 0,6bar --page a9 --out t.pdf", "page"),
    ("template paper-curved --pressures 0,6bar --page 50x50mm --out t.pdf", "smaller than"),
    ("template paper-curved --pressures 0,3 --out t.pdf", "no unit"),
    ("template paper-curved --count 5 --range 6bar --out t.pdf", "LOW,HIGH"),
    # --- compare
    (f"compare paper-curved {IN}/m-nan.csv", "finite"),
    (f"compare paper-curved {IN}/m-negmodel.csv", "model pressures"),
    (f"compare paper-curved {IN}/m-unit.csv", "no pressure unit"),
    (f"compare paper-curved {IN}/m-cols.csv", "expected columns"),
    (f"compare paper-curved {IN}/m-text.csv", "expected numbers"),
    (f"compare paper-curved {IN}/missing.csv", "no such file"),
    (f"compare paper-curved {IN}/meas.csv --points 4.6bar", "PRESSURE=FILE"),
    (f"compare paper-curved {IN}/meas.csv --points 4.6bar={IN}/pts-nan.csv", "is not finite"),
    (f"compare paper-curved {IN}/meas.csv --points 4.6={IN}/pts-nan.csv", "no unit"),
    # --- export
    ("export paper-curved --out e --tolerance 0mm", "tolerance"),
    ("export paper-curved --out e --shrinkage=-0.5", "shrinkage"),
    ("export paper-curved --out e --mould-wall=-1mm", "wall"),
    ("export paper-curved --out e --film-thickness 0mm", "film"),
    (f"export paper-curved --out {IN}/good.toml", "not a folder"),
    ("export paper-curved --what everything --out e", "invalid choice"),
    # --- calibrate
    ("calibrate --fit ux.csv", "TEST=FILE"),
    ("calibrate --material bogus", "expected one of"),
    ("calibrate --pressures lots", "is not a number"),
    (f"calibrate --fit uniaxial={IN}/ux-nan.csv --model yeoh", "not finite"),
    (f"calibrate --fit uniaxial={IN}/ux-unit.csv --model yeoh", "no unit"),
    (f"calibrate --fit uniaxial={IN}/ux-neg.csv --model yeoh", "stretch must be positive"),
    (f"calibrate --fit uniaxial={IN}/missing.csv --model yeoh", "no such file"),
    # --- design
    ("design paper-basal-turn --length 500mm", "longer than the inner wall"),
    ("design paper-basal-turn --clearance 1", "1 % of L"),
    ("design paper-basal-turn --pressure bar", "no number"),
    ("design paper-basal-turn --scale 0", "--factor"),
    ("design paper-basal-turn --steps 0", "expected 1-1000"),
    ("design paper-basal-turn --profile round", "invalid choice"),
    ("design paper-basal-turn --radius-range 3mm,1mm", "MIN < MAX"),
    ("design paper-basal-turn --clearance 20mm", "not more than twice the clearance"),
    ("design paper-basal-turn --modulus 1", "no unit"),
    (f"design {IN}/a-lenght.toml", "did you mean 'length'"),
    (f"design paper-basal-turn --out {IN}/good.toml", "not a folder"),
    # --- design for the patient: robust, advice, depth, 3D options
    ("design escude-A9.23 --robust --target 120%", "between 0 and 100 %"),
    ("design escude-A9.23 --robust --target lots", "percentage"),
    ("design escude-A9.23 --robust --perturbations 5", "at least 10"),
    ("design escude-A9.23 --advice --stylet-sd=-1mm", "SD >= 0"),
    ("design escude-A9.23 --modulus-sd 80%", "negative moduli"),
    ("design escude-A9.23 --depth 360", "expected an angle"),
    ("design escude-A9.23 --depth 360deg --length 10mm", "not both"),
    ("design escude-A9.23 --depth=-10deg", "positive angle"),
    ("design escude-A9.23 --pressure-sd 0.1", "no unit"),
    # --- schedule and report
    ("schedule paper-curved --out plan.xlsx", ".csv, .json, .pdf"),
    ("schedule paper-curved --steps 0", "expected 1-1000"),
    ("schedule paper-curved --rule edge", "invalid choice"),
    ("schedule paper-curved --clearance 1", "1 % of L"),
    ("schedule paper-curved --perturbations=-1", "expected 0-100000"),
    (f"schedule {IN}/missing.toml", "neither a built-in design"),
    (f"schedule paper-curved --anatomy {IN}/missing.toml", "neither a built-in anatomy"),
    ("report paper-curved --target 0% --out r", "between 0 and 100 %"),
    (f"report paper-curved --out {IN}/good.toml", "not a folder"),
    ("report paper-curved --seed=-3 --out r", "expected 0-"),
    # --- contact and template in the patient's terms
    ("contact paper-curved --free-length 50% --pressure 1bar --best-plane", "no 3D lumen"),
    ("contact paper-curved --free-length 50% --pressure 1bar --plane-height 1mm", "no 3D lumen"),
    ("template paper-curved --insertion --rule edge --out t.pdf", "invalid choice"),
    ("template paper-curved --insertion --clearance 1 --out t.pdf", "1 % of L"),
    # --- export's moulding process
    ("export paper-curved --out e --process cast", "invalid choice"),
    ("export paper-curved --out e --smallest-feature 0mm", "expected > 0"),
    ("export paper-curved --out e --smallest-feature 5", "no unit"),
    # --- 3D point walls and surfaces
    (f"cochlea fit {IN}/angle.mrk.json", "type 'Angle'"),
    (f"cochlea fit {IN}/inch.mrk.json", "units 'inch'"),
    (f"cochlea fit {IN}/one.mrk.json", "at least 2"),
    (f"cochlea fit {IN}/nopos.mrk.json", "no position"),
    (f"cochlea fit {IN}/nan.mrk.json", "finite"),
    (f"cochlea fit {IN}/notjson.mrk.json", "not JSON"),
    (f"cochlea fit {IN}/nomarkups.mrk.json", "no 'markups'"),
    (f"cochlea fit {IN}/bad.fcsv", "cannot read x, y, z"),
    (f"cochlea fit {IN}/nocols.fcsv", "no x, y and z"),
    (f"cochlea fit {IN}/line3d.csv", "on a line"),
    (f"cochlea import {IN}/open.stl --out a.toml", "triangulated surface"),
    (f"cochlea import {IN}/empty.stl --out a.toml", "empty"),
    (f"cochlea import {IN}/truncated.stl --out a.toml", "stl"),
    (f"cochlea import {IN}/missing.stl --out a.toml", "no such file"),
    (f"cochlea import {IN}/garbage.step --out a.toml", "STEP"),
    # --- trial
    ("trial --patients 2 --perturbations 5 --seed 1 --robust --wall-sd=-1mm --out t", "SD >= 0"),
    # --- round 4: every command's quantities, files, bounds and 3D inputs
    ("trial --patients 2 --perturbations 5 --seed 1 --a-value 50 --out t", "lie in 7.9-10.8 mm"),
    (
        "trial --patients 2 --perturbations 5 --seed 1 --a-value uniform(5,12) --out t",
        "lie in 7.9-10.8 mm",
    ),
    # (a 3D point list given where planar walls are read, and a 2D one for a surface)
    ("design {in}/p-z.csv", "the points' z varies by"),
    ("insert paper-curved --anatomy {in}/p-z.csv", "walls are read in a plane"),
    ("cochlea import {in}/p-z.csv --out a.toml", "expected a surface"),
    ("shape paper-curved --pressure 6bar,", "--pressure: '6bar,'; expected pressures separated by"),
    ("shape paper-curved --pressure 1;2bar", "--pressure: '1;2bar' is not one number with a unit"),
    ("shape paper-curved --pressure 6kg", "--pressure: '6kg' is not a pressure (its unit is"),
    (
        "shape paper-curved --pressure 6bar --free-length 50,5mm",
        "--free-length: '50,5mm' is not one number with a unit",
    ),
    (
        "shape paper-curved --pressure 6bar --free-length 150%",
        "free_length: 189 mm; expected 0 < free length <=",
    ),
    (
        "shape paper-curved --pressure 6bar --free-length=-10%",
        "free_length: -12.6 mm; expected 0 < free length <=",
    ),
    (
        "shape paper-curved --pressure 6bar --tolerance 1%",
        "argument --tolerance: invalid float value: '1%' (see",
    ),
    (
        "shape paper-curved --pressure 6bar --tolerance 2",
        "tolerance: 2.0; expected > 0 and at most 0.1 (of the",
    ),
    (
        "shape paper-curved --pressure 6bar --plot {in}/a-folder",
        "is a folder; fluidrod replaces regular files only",
    ),
    (
        "shape paper-curved --pressure 0:6:1e-9bar",
        "--pressure: '0:6:1e-9bar' has 6000000001 pressures; at",
    ),
    (
        "shape paper-curved --pressure 6Pa,6psi,6torrr",
        "--pressure: cannot read '6torrr' as a pressure ('torrr'",
    ),
    ("shape paper-curved --pressure 0x10bar", "--pressure: cannot read '0x10bar' as a pressure"),
    (
        "shape paper-curved --pressure true",
        "--pressure: 'true' in 'true' is not a number with a unit",
    ),
    (
        'shape paper-curved --pressure ""',
        "--pressure: '\"\"' has no unit; expected pressures with a",
    ),
    ("show {in}/d-length-neg.toml", "length: -100 mm; expected a positive length"),
    ("show {in}/d-length-zero.toml", "length: 0 mm; expected a positive length"),
    ("show {in}/d-length-comma.toml", "length: '100,5 mm' is not one number with a unit (read"),
    ("show {in}/d-cavity-neg.toml", "cavity_radius: -0.95 mm; expected a positive length"),
    ("show {in}/d-cavity-bar.toml", "cavity_radius: '0.95 bar' is not a length (its unit is"),
    ("show {in}/d-fibre-zero.toml", "fibre_offset: 0 mm; expected a positive length"),
    ("show {in}/d-scale-zero.toml", "scale: 0; expected a positive number (e.g. 9.5 for"),
    ("show {in}/d-scale-huge.toml", "scale: 1000000000.0; expected a scale of 0.1-100 (e.g."),
    ("show {in}/d-pressure-mm.toml", "design_pressure: '6 mm' is not a pressure (its unit is"),
    ("show {in}/d-pressure-huge.toml", "design_pressure: '1e9 bar'; expected at most 100 bar"),
    ("show {in}/d-tip-neg.toml", "outer_radius: -0.003906 mm at s = 58.4 mm from the base"),
    ("show {in}/d-base-text.toml", "outer_radius.base: 'thick' has no number; expected a"),
    ("show {in}/d-base-inf.toml", "outer_radius.base: 'inf mm' has no number; expected a"),
    ("show {in}/d-shape-wrong.toml", "outer_radius.shape: 'spline'; expected 'conical' or"),
    ("show {in}/d-curv-shape.toml", "intrinsic_curvature.shape: 'helix'; expected zero"),
    ("show {in}/d-curv-noval.toml", "intrinsic_curvature.value: missing"),
    ("show {in}/d-material-none.toml", "material: missing"),
    ("show {in}/d-material-str.toml", "[intrinsic_curvature] (shape 'zero'): unknown key"),
    ("show {in}/d-table-file-up.toml", "material.table_file: '../../etc/passwd' leaves the"),
    ("show {in}/d-table-file-abs.toml", "material.table_file: '/etc/passwd' leaves the folder of"),
    ("show {in}/d-table-file-missing.toml", "no such file"),
    ("show {in}/d-rigid-neg.toml", "rigid_segments: (-5, 10) mm; expected 0 <= start < end"),
    ("show {in}/d-rigid-rev.toml", "rigid_segments: (20, 10) mm; expected 0 <= start < end"),
    ("show {in}/d-kind-num.toml", "kind: 3; expected 'straight' or 'curved'"),
    ("show {in}/d-name-num.toml", "name: 3; expected text in quotes"),
    ("show {in}/d-empty.toml", "length: missing"),
    ("show {in}/d-table-nan.toml", "outer_radius.radius_mm: expected a flat list of finite"),
    ("show {in}/d-table-one.toml", "outer_radius: a table needs arc_length_mm and radius_mm"),
    ("show {in}/d-mat-table-neg.toml", "material.table: moduli must be positive"),
    ("show {in}/d-mat-table-len.toml", "material.table: pressures and moduli must be"),
    ("show {in}/a-folder", "is neither a built-in design"),
    ("show {in}/p-binary.csv", "not a valid TOML file ('utf-8' codec can't decode byte"),
    ("cochlea show {in}/a-wound.toml", "inner wall: turns clockwise (-124.7°); the walls wind"),
    ("cochlea show {in}/a-len-tiny.toml", "inner wall: 1e-09 mm long at 1:1; a scala tympani's"),
    ("cochlea show {in}/a-len-huge.toml", "inner wall: 1e+06 mm long at 1:1; a scala tympani's"),
    (
        "cochlea show {in}/a-width-huge.toml",
        "outer wall: 1000 mm from the inner wall at its start at",
    ),
    ("cochlea show {in}/a-width-zero.toml", "outer.width: '0 mm'; expected a positive length"),
    (
        "cochlea show {in}/a-poly-long.toml",
        "inner wall: turns 1.14e+53°; a cochlea makes at most 3",
    ),
    (
        "cochlea show {in}/a-poly-empty.toml",
        "inner.polynomial_per_mm: expected a non-empty list of",
    ),
    ("cochlea show {in}/a-poly-text.toml", "inner.polynomial_per_mm: expected a list of numbers"),
    ("cochlea show {in}/a-xy-repeat.toml", "inner wall: its curve is not finite (a curvature"),
    ("cochlea show {in}/a-scale-text.toml", "scale: 'big'; expected a positive number"),
    (
        "cochlea show {in}/a-outer-both.toml",
        "[outer]: unknown key 'polynomial_per_mm'; expected some",
    ),
    ("cochlea show {in}/good.toml", "top level: unknown key 'anatomy', 'cavity_radius'"),
    ("cochlea show {in}/a-folder", "a-folder' is neither a built-in anatomy"),
    (
        "cochlea show paper-basal-turn --offset 1,5mm",
        "--offset: '1,5mm' is not one number with a unit (read",
    ),
    (
        "cochlea show paper-basal-turn --offset 1e9mm",
        "--offset: 1e+09 mm puts the fibre beyond the outer wall",
    ),
    ("cochlea show paper-basal-turn --scale 1e9", "--factor: '1e9'; expected a factor of 0.01-100"),
    (
        "cochlea show paper-basal-turn --scale abc",
        "--factor: 'abc'; expected a number like 9.5, 1/9.5 or",
    ),
    (
        "cochlea show paper-basal-turn --plot x.gif",
        "x.gif: unknown format '.gif'; use .png, .svg, .pdf",
    ),
    ("cochlea fit {in}/p-header.csv", "0 point(s); a wall needs at least 2"),
    ("cochlea fit {in}/p-semicolon.csv", "missing column(s) x, y; found x;y; expected a header"),
    ("cochlea fit {in}/p-comma-dec.csv", "line 2, column x: '0,5' is not a number"),
    ("cochlea fit {in}/p-inf.csv", "line 21, column x: 'inf' is not finite"),
    ("cochlea fit {in}/p-repeat.csv", "inner wall: 1 distinct points; at least 8 are needed"),
    ("cochlea fit {in}/p-latin1.csv", "not a text (UTF-8) CSV file"),
    ("cochlea fit {in}/a-folder", "no such file"),
    (
        "cochlea fit {in}/inner.csv --tolerance 1,5mm",
        "--tolerance: '1,5mm' is not one number with a unit",
    ),
    (
        "cochlea fit {in}/inner.csv --tolerance 10%",
        "--tolerance: '10%' has no unit; expected a length with",
    ),
    (
        "cochlea fit {in}/inner.csv --max-degree -1",
        "argument --max-degree: -1; expected 0-12 (see 'fluidrod",
    ),
    ("cochlea fit {in}/inner.csv --outer {in}/p-header.csv", "0 point(s); a wall needs at least 2"),
    ("cochlea fit {in}/inner.csv --outer {in}/inner.csv", "outer wall: crosses the inner wall"),
    ("cochlea fit {in}/inner.csv --outer {in}/a-folder", "no such file"),
    ("cochlea fit {in}/inner.csv --out x.csv", "unknown format '.csv'; use .toml"),
    (
        "cochlea fit {in}/inner.csv --plot x.tiff",
        "x.tiff: unknown format '.tiff'; use .png, .svg, .pdf",
    ),
    ("cochlea fit {in}/big.mrk.json", "inner wall: 3 distinct points; at least 8 are needed"),
    ("cochlea fit {in}/str.mrk.json", "control point 1: position ['a', 0, 0]"),
    ("cochlea fit {in}/list.mrk.json", "no 'markups' list (a 3D Slicer .mrk.json)"),
    ("cochlea fit {in}/fcsv-empty.fcsv", "0 point(s); a wall needs at least 2"),
    ("cochlea fit {in}/tet.stl", "a surface (.stl), not a list of wall points; import it"),
    ("cochlea import {in}/tet-count.stl --out a.toml", "holds no triangles"),
    ("cochlea import {in}/tet10-nan.stl --out a.toml", "vertices are not finite (NaN or inf"),
    (
        "cochlea import {in}/tet10-inverted.stl --out a.toml",
        "inconsistent orientation: 3 edges are run the same way",
    ),
    (
        "cochlea import {in}/tet10-degenerate.stl --out a.toml",
        "1 triangles have no area (repeated or collinear",
    ),
    (
        "cochlea import {in}/tet10.stl --out a.toml",
        "the faces point inwards (negative enclosed volume)",
    ),
    (
        "cochlea import {in}/two-tets.stl --out a.toml",
        "2 separate bodies; expected one tube (the scala tympani",
    ),
    (
        "cochlea import {in}/tet-degenerate.stl --out a.toml",
        "1 units across; a scala tympani is 4-25 mm across",
    ),
    (
        "cochlea import {in}/tet.stl --out a.toml",
        "1 units across; a scala tympani is 4-25 mm across",
    ),
    ("cochlea import {in}/mesh.ply --out a.toml", "not a readable .ply surface"),
    ("cochlea import {in}/mesh.obj --out a.toml", "not a readable .obj surface"),
    (
        "cochlea import {in}/mesh.xyz --out a.toml",
        "a .xyz file; expected a surface (.stl, .ply, .obj",
    ),
    (
        "cochlea import {in}/walls2d-for-import.csv --out a.toml",
        "a .csv file; expected a surface (.stl, .ply, .obj",
    ),
    (
        "cochlea import {in}/tet.stl --units furlong --out a.toml",
        "argument --units: invalid choice: 'furlong' (choose",
    ),
    (
        "cochlea import {in}/tet.stl --frame world --out a.toml",
        "argument --frame: invalid choice: 'world' (choose from",
    ),
    ("cochlea import {in}/tet.stl --out a.csv", "unknown format '.csv'; use .toml"),
    (
        "cochlea import {in}/tet.stl --out {in}/a-folder",
        "is a folder; fluidrod replaces regular files only",
    ),
    (
        "cochlea import {in}/tet.stl --depth 10 --out a.toml",
        "--depth: '10'; expected an angle in deg, rad or turns",
    ),
    (
        "cochlea import {in}/tet10.stl --tolerance=-1mm --out a.toml",
        "--tolerance: '-1mm'; expected a positive length",
    ),
    (
        "cochlea import {in}/inner.csv --out a.toml",
        "a .csv file; expected a surface (.stl, .ply, .obj",
    ),
    (
        "cochlea import {in}/a-folder --out a.toml",
        "a suffix-less file; expected a surface (.stl, .ply",
    ),
    ("insert paper-curved --steps 2.5", "argument --steps: '2.5' is not a whole number (1-1000)"),
    ("insert paper-curved --steps two", "argument --steps: 'two' is not a whole number (1-1000)"),
    (
        "insert paper-curved --clearance 200%",
        "anatomy paper-basal-turn: the scala is 17.54 mm wide at",
    ),
    (
        "insert paper-curved --clearance 1e9mm",
        "anatomy paper-basal-turn: the scala is 17.54 mm wide at",
    ),
    (
        "insert paper-curved --max-pressure 1e9bar",
        "max_pressure: 1e+09 bar; fluidrod takes pressures up to",
    ),
    (
        "insert paper-curved --max-pressure 6mm",
        "--max-pressure: '6mm' is not a pressure (its unit is",
    ),
    ("insert paper-curved --friction -1", "friction: -1.0; expected a coefficient of 0-2"),
    ("insert paper-curved --friction abc", "argument --friction: invalid float value: 'abc' (see"),
    (
        "insert paper-curved --friction 1e9 --contact",
        "friction: 1000000000.0; expected a coefficient of 0-2",
    ),
    (
        "insert paper-curved --stylet-position=-1e6mm",
        "stylet_position: -1e+06 mm is outside the inner wall",
    ),
    (
        "insert paper-curved --stylet-position 5",
        "--stylet-position: '5' has no unit; expected a length",
    ),
    ("insert paper-curved --offset 1e9mm", "offset: 1e+09 mm puts the fibre beyond the outer wall"),
    ("insert paper-curved --offset=-5mm", "offset: -5.0 mm; expected a positive offset"),
    (
        "insert paper-curved --plane-height 1mm",
        "--plane-height/--plane-roll/--best-plane/--export-3d",
    ),
    (
        "insert paper-curved --plane-roll 5deg",
        "--plane-height/--plane-roll/--best-plane/--export-3d",
    ),
    ("insert paper-curved --best-plane", "--plane-height/--plane-roll/--best-plane/--export-3d"),
    (
        "insert paper-curved --export-3d out3d",
        "--plane-height/--plane-roll/--best-plane/--export-3d",
    ),
    (
        "insert paper-curved --plot x.jpeg2",
        "x.jpeg2: unknown format '.jpeg2'; use .png, .svg, .pdf",
    ),
    (
        "insert paper-curved --anatomy {in}/a-wound.toml",
        "inner wall: turns clockwise (-124.7°); the walls wind",
    ),
    ("insert paper-curved --anatomy {in}/p-binary.csv", "not a text (UTF-8) CSV file"),
    ("insert {in}/d-table-file-up.toml", "material.table_file: '../../etc/passwd' leaves the"),
    (
        "design paper-basal-turn --kind wiggly",
        "argument --kind: invalid choice: 'wiggly' (choose from",
    ),
    ("design paper-basal-turn --length 0mm", "length: 0.0 mm; expected a positive length"),
    ("design paper-basal-turn --length=-10mm", "length: -10.0 mm; expected a positive length"),
    (
        "design paper-basal-turn --length 50%",
        "--length: '50%' has no unit; expected a length with a",
    ),
    ("design paper-basal-turn --pressure 0bar", "pressure: 0 bar; expected a positive pressure"),
    (
        "design paper-basal-turn --pressure 1e9bar",
        "pressure: 1e+09 bar; fluidrod takes pressures up to 100",
    ),
    (
        "design paper-basal-turn --cavity-radius 0mm",
        "cavity_radius: 0.0 mm; expected a positive length",
    ),
    (
        "design paper-basal-turn --cavity-radius 5mm",
        "fibre_offset: 1.65 mm must exceed cavity_radius 5 mm",
    ),
    (
        "design paper-basal-turn --fibre-offset=-1mm",
        "fibre_offset: -1 mm must exceed cavity_radius 0.95 mm",
    ),
    (
        "design paper-basal-turn --modulus=-1MPa",
        "material.modulus: -1.0 MPa; expected a positive modulus",
    ),
    ("design paper-basal-turn --modulus 1e9MPa", "design: no carrier can be synthesised for"),
    ("design paper-basal-turn --min-wall 1e9mm", "design: no carrier can be synthesised for"),
    (
        "design paper-basal-turn --radius-range 1mm,2mm,3mm",
        "--radius-range: '1mm,2mm,3mm'; expected MIN,MAX with",
    ),
    (
        "design paper-basal-turn --perturbations 1e9",
        "argument --perturbations: '1e9' is not a whole number",
    ),
    (
        "design paper-basal-turn --perturbations -5",
        "argument --perturbations: -5; expected 0-100000 (see",
    ),
    ("design paper-basal-turn --seed abc", "argument --seed: 'abc' is not a whole number"),
    (
        "design paper-basal-turn --target 95%",
        "--target: needs --robust or --advice (the P(clear) they",
    ),
    (
        "design paper-basal-turn --robust --target 0%",
        "--target: '0%'; expected a probability between 0 and",
    ),
    (
        "design paper-basal-turn --wall-sd 1e9mm",
        "uncertainty walls: SD 1e+09 mm; at most 0.5 mm (the",
    ),
    (
        "design paper-basal-turn --pressure-sd 1e9bar",
        "uncertainty pressure: SD 1e+09 bar; at most 10 bar (a",
    ),
    ("design paper-basal-turn --radius-sd 5mm", "uncertainty radius: SD 5 mm; at most 0.5 mm (the"),
    (
        "design paper-basal-turn --depth 1e9deg",
        "depth: 1000000000°; the inner wall of paper-basal-turn",
    ),
    ("design paper-basal-turn --depth 10mm", "--depth: '10mm'; expected an angle in deg, rad or"),
    (
        "design paper-basal-turn --planar-offset",
        "--planar-offset: anatomy paper-basal-turn has no 3D",
    ),
    ("design {in}/a-wound.toml", "inner wall: turns clockwise (-124.7°); the walls wind"),
    ("design {in}/tet.stl", "tet.stl' is neither a built-in anatomy"),
    ("schedule paper-curved --seed -1", "argument --seed: -1; expected 0-4294967295 (see"),
    (
        "schedule paper-curved --perturbations 1e9",
        "argument --perturbations: '1e9' is not a whole number",
    ),
    (
        "schedule paper-curved --out {in}/a-folder",
        "a-folder: expected a file ending in .csv, .json",
    ),
    (
        "schedule paper-curved --clearance 1,5mm",
        "--clearance: '1,5mm' is not one number with a unit",
    ),
    (
        "schedule paper-curved --anatomy {in}/a-wound.toml",
        "inner wall: turns clockwise (-124.7°); the walls wind",
    ),
    (
        "report paper-curved --steps 0 --out r",
        "argument --steps: 0; expected 1-1000 (see 'fluidrod",
    ),
    (
        "report paper-curved --perturbations abc --out r",
        "argument --perturbations: 'abc' is not a whole number",
    ),
    (
        "report paper-curved --modulus-sd 200% --out r",
        "uncertainty modulus: 2; a relative SD of 50 % or more",
    ),
    (
        "report paper-curved --anatomy nowhere --out r",
        "anatomy: 'nowhere' is neither a built-in anatomy",
    ),
    ("report nowhere --out r", "design: 'nowhere' is neither a built-in design"),
    ("report paper-curved", "the following arguments are required: --out (see"),
    (
        "contact paper-curved --free-length 50%",
        "the following arguments are required: --pressure (see",
    ),
    ("contact paper-curved --pressure 1bar", "the following arguments are required: --free-length"),
    (
        "contact paper-curved --free-length 150% --pressure 1bar",
        "free_length: 189 mm; expected 0 < free length <= 126 mm",
    ),
    (
        "contact paper-curved --free-length 0mm --pressure 1bar",
        "free_length: 0 mm; expected 0 < free length <= 126 mm",
    ),
    ("contact paper-curved --free-length 50% --pressure=-1bar", "pressure: -1 bar; expected >= 0"),
    (
        "contact paper-curved --free-length 50% --pressure 1e9bar",
        "pressure: 1e+09 bar; fluidrod takes pressures up to 100",
    ),
    (
        "contact paper-curved --free-length 50% --pressure 1bar --friction -1",
        "--friction: -1.0; expected a coefficient of 0-2",
    ),
    (
        "contact paper-curved --free-length 50% --pressure 1bar --offset 1e9mm",
        "offset: 1e+09 mm puts the fibre beyond the outer wall",
    ),
    (
        "contact paper-curved --free-length 50% --pressure 1bar --stylet-position 1e9mm",
        "stylet_position: 1e+09 mm is outside the inner wall",
    ),
    (
        "contact paper-curved --free-length 50% --pressure 1bar --plot x.doc",
        "x.doc: unknown format '.doc'; use .png, .svg, .pdf",
    ),
    (
        "contact paper-curved --free-length 50% --pressure 1bar --anatomy {in}/a-wound.toml",
        "inner wall: turns clockwise (-124.7°); the walls wind",
    ),
    (
        "template paper-curved --pressures 0,6bar --out t.svgz",
        "t.svgz: unknown format '.svgz'; use .pdf, .svg, .dxf",
    ),
    (
        "template paper-curved --pressures 0,1e9bar --out t.pdf",
        "--pressures: 1e+09 bar; fluidrod takes pressures up to",
    ),
    ("template paper-curved --pressures=-1,6bar --out t.pdf", "pressure: -1 bar; expected >= 0"),
    (
        "template paper-curved --pressures 0,6bar --free-length 0mm --out t.pdf",
        "free_length: 0 mm; expected 0 < free length <= carrier",
    ),
    (
        "template paper-curved --pressures 0,6bar --free-length 1e9mm --out t.pdf",
        "free_length: 1e+09 mm; expected 0 < free length <=",
    ),
    (
        "template paper-curved --count 5 --range 6bar,0bar --out t.pdf",
        "range: 6-0 bar; expected 0 <= low < high",
    ),
    (
        "template paper-curved --count 5 --range 0bar,1e9bar --out t.pdf",
        "--range: 1e+09 bar; fluidrod takes pressures up to 100",
    ),
    (
        "template paper-curved --pressures 0,6bar --page 0x0mm --out t.pdf",
        "page: '0x0mm' is smaller than 100 mm x 100 mm",
    ),
    (
        "template paper-curved --pressures 0,6bar --page 1e9x1e9mm --out t.pdf",
        "page: '1e9x1e9mm'; expected a4, a3, a2, letter or WxHmm",
    ),
    (
        "template paper-curved --pressures 0,6bar --out {in}/a-folder",
        "is a folder; fluidrod replaces regular files only",
    ),
    (
        "template paper-curved --insertion --steps 0 --out t.pdf",
        "argument --steps: 0; expected 1-1000 (see 'fluidrod",
    ),
    (
        "template paper-curved --pressures 0,6bar",
        "the following arguments are required: --out (see",
    ),
    (
        "export paper-curved --out e --shrinkage 200%",
        "argument --shrinkage: invalid float value: '200%' (see",
    ),
    (
        "export paper-curved --out e --shrinkage abc",
        "argument --shrinkage: invalid float value: 'abc' (see",
    ),
    (
        "export paper-curved --out e --tolerance 1e9mm",
        "tolerance: 1e+09 mm; expected less than the carrier's",
    ),
    (
        "export paper-curved --out e --film-thickness 1e9mm",
        "film thickness: 1000000000.0 mm; expected more than 0",
    ),
    (
        "export paper-curved --out e --sprue-diameter=-1mm",
        "mould sprue_radius: -0.5 mm; expected a positive length",
    ),
    (
        "export paper-curved --out e --vent-diameter 0mm",
        "mould vent_radius: 0.0 mm; expected a positive length",
    ),
    (
        "export paper-curved --out e --dowel-diameter 1e9mm",
        "dowel hole diameter 1e+09 mm (with the clearance): does",
    ),
    (
        "export paper-curved --out e --mould-wall 0mm",
        "mould wall: 0.0 mm; expected a positive length",
    ),
    (
        "export paper-curved --out e --smallest-feature 1e9mm",
        "--smallest-feature: '1e9mm'; expected > 0 and at most",
    ),
    ("export nowhere --out e", "design: 'nowhere' is neither a built-in design"),
    ("export paper-curved", "the following arguments are required: --out (see"),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm --fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 126mm --scale 9.5 --out x.csv",
        "unknown format '.csv'; use .toml",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm --fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 126mm --scale 9.5 --plot x.bmp",
        "x.bmp: unknown format '.bmp'; use .png, .svg, .pdf",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm --fibre-offset 1.65mm --offset 1e9mm --modulus 0.826MPa --length 126mm --scale 9.5",
        "offset: 1e+09 mm puts the fibre beyond the outer wall",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0mm --fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 126mm --scale 9.5",
        "cavity_radius: 0.0; expected a positive number",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar --cavity-radius 0.95mm --fibre-offset 1.65mm --offset 5.7mm --modulus 0.826MPa --length 0mm --scale 9.5",
        "length: 0.0; expected a positive number",
    ),
    (
        "synthesize paper-basal-turn --kind curved --pressure 6bar",
        "the following arguments are required: --cavity-radius",
    ),
    ("scale paper-curved --factor -2 --out x.toml", "--factor: '-2'; expected a positive number"),
    (
        "scale paper-curved --factor 1e9 --out x.toml",
        "--factor: '1e9'; expected a factor of 0.01-100",
    ),
    ("scale paper-curved --factor 2 --out x.csv", "unknown format '.csv'; use .toml"),
    ("scale paper-curved --factor 2", "the following arguments are required: --out (see"),
    ("scale nowhere --factor 2 --out x.toml", "design: 'nowhere' is neither a built-in design"),
    (
        "scale paper-curved --factor 2,5 --out x.toml",
        "--factor: '2,5'; expected a number like 9.5, 1/9.5 or",
    ),
    ("trial --patients 0 --out t", "argument --patients: 0; expected 1-10000000 (see"),
    ("trial --patients -5 --out t", "argument --patients: -5; expected 1-10000000 (see"),
    ("trial --patients 1e9 --out t", "argument --patients: '1e9' is not a whole number"),
    ("trial --patients abc --out t", "argument --patients: 'abc' is not a whole number"),
    (
        "trial --patients 2 --perturbations -1 --out t",
        "argument --perturbations: -1; expected 0-100000 (see",
    ),
    (
        "trial --patients 2 --workers 0 --out t",
        "argument --workers: 0; expected 1-1024 (see 'fluidrod",
    ),
    (
        "trial --patients 2 --workers -1 --out t",
        "argument --workers: -1; expected 1-1024 (see 'fluidrod",
    ),
    (
        "trial --patients 2 --chunk-size 0 --out t",
        "argument --chunk-size: 0; expected 1-10000 (see",
    ),
    (
        "trial --patients 2 --executor threads --out t",
        "argument --executor: invalid choice: 'threads' (choose",
    ),
    (
        "trial --patients 2 --perturbations 5 --seed 1 --executor dask --scheduler nowhere:1 --out t",
        "--scheduler: cannot reach nowhere:1",
    ),
    (
        "trial --patients 2 --perturbations 5 --seed 1 --a-value 50mm --out t",
        "--a-value: cannot read '50mm'; expected",
    ),
    (
        "trial --patients 2 --perturbations 5 --seed 1 --a-value abc --out t",
        "--a-value: cannot read 'abc'; expected",
    ),
    (
        "trial --patients 2 --kind wavy --out t",
        "argument --kind: invalid choice: 'wavy' (choose from",
    ),
    (
        "trial --patients 2 --perturbations 5 --seed 1 --scale 0 --out t",
        "--factor: '0'; expected a positive number",
    ),
    ("trial --patients 2 --seed -1 --out t", "argument --seed: -1; expected 0-9223372036854775807"),
    (
        "trial --patients 2 --forces -1 --out t",
        "argument --forces: -1; expected 0-100000 (see 'fluidrod",
    ),
    (
        "trial --patients 2 --anatomies {in}/missing --out t",
        "argument --anatomies: not allowed with argument",
    ),
    (
        "trial --patients 2 --anatomies {in}/good.toml --out t",
        "argument --anatomies: not allowed with argument",
    ),
    (
        "trial --patients 2 --perturbations 5 --seed 1 --out {in}/good.toml",
        "exists and is not a folder",
    ),
    ("trial --patients 2", "the following arguments are required: --perturbations"),
    ("calibrate --shear-modulus=-1MPa", "--shear-modulus: -1 MPa; expected > 0"),
    ("calibrate --max-stretch 0.5 --fit-only", "--fit-only: needs --fit TEST=FILE"),
    ("calibrate --pressures 0,1e9bar", "--pressures: 1e+09 bar; fluidrod takes pressures up to"),
    ("calibrate --mesh huge", "argument --mesh: invalid choice: 'huge' (choose from"),
    ("calibrate --length 0mm", "test cylinder: expected 0 < cap_thickness < length/2"),
    (
        "calibrate --outer-radius 1mm --cavity-radius 2mm",
        "test cylinder: expected 0 < cavity_radius <",
    ),
    ("calibrate --tolerance 0", "--tolerance: 0.0; expected > 0"),
    ("calibrate --max-step 0", "--max-step: '0' has no unit; expected a pressure with a"),
    ("calibrate --fibre-stiffness=-1N", "--fibre-stiffness: '-1N'; expected > 0"),
    ("calibrate --cache {in}/good.toml", "good.toml: exists and is not a folder"),
    ("calibrate --out {in}/good.toml", "exists and is not a folder"),
    (
        "compare paper-curved {in}/meas.csv --pressures abc",
        "--pressures: 'abc' in 'abc' is not a number with a unit",
    ),
    ("compare paper-curved {in}/meas.csv --out {in}/good.toml", "exists and is not a folder"),
    ("compare paper-curved {in}/a-folder", "no such file"),
    ("compare paper-curved {in}/p-binary.csv", "not a text (UTF-8) CSV file"),
    ("compare nowhere {in}/meas.csv", "design: 'nowhere' is neither a built-in design"),
    ("compare paper-curved {in}/meas.csv --points 4.6bar={in}/missing.csv", "no such file"),
    ("reproduce --steps 0", "argument --steps: 0; expected 1-1000 (see 'fluidrod"),
    ("reproduce --steps abc", "argument --steps: 'abc' is not a whole number (1-1000)"),
    ("reproduce --out {in}/good.toml", "exists and is not a folder"),
    ("show {in}/d-table-file-sub.toml", "material.table_file: '/etc/hostname' leaves the folder"),
    ("cochlea show {in}/a-points-up.toml", "inner.points: '../../etc/passwd' leaves the folder of"),
    (
        "cochlea show {in}/a-lumen-up.toml",
        "lumen.file: '/etc/passwd' leaves the folder of the file",
    ),
    (
        "cochlea show {in}/a-outer-modiolar.toml",
        "outer wall: lies on the modiolar side of the inner wall",
    ),
]


@pytest.mark.parametrize(("command", "message"), CASES, ids=[c for c, _ in CASES])
def test_hostile_input(command, message, inputs, tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    args = command.replace(IN, str(inputs)).split()
    code = main(args)
    out, err = capsys.readouterr()
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert code == 2, (command, out[-300:], err[-300:])
    assert "Traceback" not in err
    assert len(lines) == 1, err
    assert message in lines[0], lines[0]
    assert sorted(p.name for p in work.iterdir()) == []  # nothing written, nothing left


def test_the_table_is_large():
    assert len(CASES) >= 184 + 150  # the last round's table and this round's cases
    assert len({c.split()[0] for c, _ in CASES}) >= 17  # every command
    assert len({c for c, _ in CASES}) == len(CASES)  # no case twice


def test_every_anatomy_without_an_outer_wall_takes_the_published_width(inputs, capsys):
    """A CSV of inner-wall points (once designed a = 505.6 mm, "feasible"), an anatomy
    file without [outer] or with an empty one, and the API: the same stand-in outer wall,
    said on screen; the design stays inside the scala."""
    from fluidrod.anatomy.wallfit import OUTER_STAND_IN
    from fluidrod.io.anatomy_file import get_anatomy, read_wall_points

    csv = get_anatomy(inputs / "inner.csv")
    api = fr.anatomy_from_points(read_wall_points(inputs / "inner.csv"))
    assert OUTER_STAND_IN in csv.extra["notes"] and OUTER_STAND_IN in api.extra["notes"]
    for anat in (csv, api):
        width = anat.width_at_start()
        expected = float(fr.anatomy.cochlea.scala_tympani_width(anat.inner.theta[:1])[0])
        assert width == pytest.approx(expected, rel=1e-3)
    empty = get_anatomy(inputs / "a-outer-empty.toml")
    assert empty.width_at_start() == pytest.approx(
        float(fr.anatomy.cochlea.scala_tympani_width(empty.inner.theta[:1])[0]), rel=1e-3
    )
    assert main(["design", str(inputs / "inner.csv"), "--perturbations", "0", "--json"]) == 0
    out, err = capsys.readouterr()
    assert OUTER_STAND_IN in err
    design = json.loads(out)
    assert design["feasible"] and 0.5 < design["offset_mm"] / 9.5 < 1.6  # mm at 1:1
    import dataclasses

    with pytest.raises(fr.InputError, match="no outer wall, so nothing bounds the offset"):
        fr.design_carrier(dataclasses.replace(api, outer=None))


def test_a_byte_order_mark_is_no_error(inputs, capsys):
    assert main(["show", str(inputs / "bom.toml"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["name"] == "bom"


def test_a_thin_walled_carrier_under_the_radius_tolerance_gives_finite_margins():
    """paper-curved's wall over the fibre is 0.35 mm at its tip (9.5:1): a moulded radius
    1.2 SD thinner once put the surface inside the fibre, and `fluidrod schedule
    paper-curved` failed; the perturbation is truncated at nine tenths of that wall."""
    design = fr.load_design("paper-curved")
    anatomy = fr.get_anatomy("paper-basal-turn")
    plan = fr.plan_insertion(design, anatomy, rule="centred", steps=3)
    robust = fr.plan_robustness(design, anatomy, plan, count=300)
    assert np.all(np.isfinite(robust.step_margins))
    assert 0.0 <= robust.probability_clear <= 0.5  # (8.6 % at 10 steps and 1,000)


def test_pint_quantities_are_converted_or_refused():
    import pint

    ureg = pint.UnitRegistry()
    d = fr.load_design("paper-curved")
    bar = fr.shape(d.geometry, d.material, ureg.Quantity(6, "bar"))
    mpa = fr.shape(d.geometry, d.material, 0.6)
    assert math.degrees(bar.tip_angle[0]) == pytest.approx(math.degrees(mpa.tip_angle[0]))
    assert math.degrees(bar.tip_angle[0]) == pytest.approx(-263.03, abs=0.01)
    with pytest.raises(fr.InputError, match="is not a pressure"):
        fr.shape(d.geometry, d.material, ureg.Quantity(6, "mm"))
    assert fr.ConstantModulus(ureg.Quantity(826, "kPa")).youngs_modulus == pytest.approx(0.826)
    g = fr.ConicalProfile(ureg.Quantity(0.2, "cm"), ureg.Quantity(2.7, "mm"), 126.0)
    assert g.tip_radius == pytest.approx(2.0)
    plan = fr.plan_insertion(
        d, fr.get_anatomy("paper-basal-turn"), steps=2, clearance=ureg.Quantity(0.126, "cm")
    )
    assert plan.required_clearance == pytest.approx(1.26)


# --------------------------------------------------------------------------- faults
def _run(args, **kwargs):
    return subprocess.run(
        [sys.executable, "-m", "fluidrod", *args],
        capture_output=True,
        text=True,
        timeout=300,
        **kwargs,
    )


def test_ascii_terminal_gets_plain_tables(tmp_path):
    env = dict(os.environ, LC_ALL="C", PYTHONIOENCODING="ascii", MPLBACKEND="Agg")
    done = _run(["insert", "synth-curved-a5.7", "-q"], env=env, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Traceback" not in done.stderr and " - " in done.stdout


def test_bad_backend_is_named(tmp_path):
    env = dict(os.environ, MPLBACKEND="nosuchbackend")
    done = _run(
        ["shape", "paper-curved", "--pressure", "6bar", "--plot", "x.png"], env=env, cwd=tmp_path
    )
    assert done.returncode == 2 and "MPLBACKEND" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and not (tmp_path / "x.png").exists()


def test_full_and_closed_stdout_are_errors(tmp_path):
    with open("/dev/full", "w") as full:
        done = subprocess.run(
            [sys.executable, "-m", "fluidrod", "designs", "--json"],
            stdout=full,
            stderr=subprocess.PIPE,
            text=True,
            timeout=120,
        )
    assert done.returncode == 2 and "stdout" in done.stderr and "Traceback" not in done.stderr
    done = subprocess.run(
        [sys.executable, "-m", "fluidrod", "designs"],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        timeout=120,
        preexec_fn=lambda: os.close(1),
    )
    assert done.returncode == 2 and "stdout" in done.stderr and "Traceback" not in done.stderr


def test_output_keeps_the_umask_and_follows_symlinks(tmp_path):
    target = tmp_path / "real.csv"
    target.write_text("old\n")
    link = tmp_path / "link.csv"
    link.symlink_to(target)
    old = os.umask(0o022)
    try:
        assert main(["shape", "paper-curved", "--pressure", "6bar", "--csv", str(link)]) == 0
    finally:
        os.umask(old)
    assert link.is_symlink() and target.read_text().startswith("pressure_bar")
    assert (target.stat().st_mode & 0o777) == 0o644


@pytest.mark.parametrize(("sig", "code"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_interrupt_leaves_no_partial_file(sig, code, tmp_path):
    out = tmp_path / "report"
    proc = subprocess.Popen(
        [sys.executable, "-m", "fluidrod", "reproduce", "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=dict(os.environ, MPLBACKEND="Agg"),
        preexec_fn=sigint_default,
    )
    # wait until it has started writing, then interrupt it
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (out / "cochlea.png").exists():
        time.sleep(0.05)
    assert (out / "cochlea.png").exists()
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == code, err
    assert "Traceback" not in err and f"interrupted; {out} is incomplete" in err
    assert not (out / "manifest.json").exists()  # visibly incomplete
    leftovers = [p for p in out.rglob("*") if p.name.startswith(".")]
    assert leftovers == []
    for path in out.rglob("*"):
        if path.is_file():
            assert path.stat().st_size > 0, path


def test_two_runs_into_one_folder(tmp_path):
    out = tmp_path / "same"
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "fluidrod",
                "insert",
                "paper-curved",
                "-q",
                "--csv",
                str(out / "plan.csv"),
                "--animate",
                str(out / "steps.gif"),
            ],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=dict(os.environ, MPLBACKEND="Agg"),
        )
        for _ in range(2)
    ]
    for proc in procs:
        _, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, err
    assert sorted(p.name for p in out.iterdir()) == ["plan.csv", "steps.gif"]
    assert (out / "plan.csv").read_text().startswith("step,")


def test_module_entry_point():
    done = _run(["--version"])
    assert done.returncode == 0 and "fluidrod" in done.stdout
    done = _run(["designs", "--json"])
    assert "synth-curved" in json.loads(done.stdout)


def test_usage_error_is_one_line_with_a_hint(capsys):
    assert main(["insert"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--help" in err[0]


def test_no_abbreviations_anywhere():
    from fluidrod.apps.cli import build_parser

    parser = build_parser()
    seen = []

    def walk(p):
        seen.append(p)
        assert p.allow_abbrev is False, p.prog
        for action in p._actions:
            choices = getattr(action, "choices", None)
            if isinstance(choices, dict):
                for sub in choices.values():
                    walk(sub)

    walk(parser)
    assert len(seen) > 12


def test_an_interrupt_the_interpreter_swallowed_still_stops_the_run(tmp_path, monkeypatch, capsys):
    """Python ignores an exception raised while it runs a weakref callback; a Ctrl-C that
    lands there is recorded by the handler and raised again before the next file is
    written (seen once under load: ``reproduce`` ran on after the interrupt)."""
    import fluidrod.apps.cli.shape as shape_command
    from fluidrod.io.outputs import note_signal

    real = shape_command.run

    def swallowed(args):
        note_signal(KeyboardInterrupt)  # the handler ran; its exception was lost
        return real(args)

    out = tmp_path / "shape.csv"
    from fluidrod.apps.cli.dispatch import build_parser

    parser = build_parser()
    args = parser.parse_args(["shape", "paper-curved", "--pressure", "6bar", "--csv", str(out)])
    args.func = swallowed
    monkeypatch.setattr("fluidrod.apps.cli.dispatch.build_parser", lambda: _Fixed(parser, args))
    assert main(["shape", "paper-curved", "--pressure", "6bar", "--csv", str(out)]) == 130
    assert not out.exists()
    assert "interrupted" in capsys.readouterr().err


class _Fixed:
    """A parser that returns the given arguments (the command's function replaced)."""

    def __init__(self, parser, args):
        self.parser, self.args = parser, args

    def parse_args(self, argv):
        return self.args
