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
        "not positive",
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
    assert len(CASES) >= 100
    assert len({c.split()[0] for c, _ in CASES}) >= 11  # every command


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
