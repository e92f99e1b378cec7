"""fluidrod's out-of-plane response against PyElastica's 3D Cosserat rod (validation extra).

Run:  python benchmarks/out_of_plane_check.py --out benchmarks/out_of_plane_check.md

paper-curved (pre-curved, conical, 9.5:1) at 0 bar, clamped at its base, a tip force of
1e-4 N normal to its plane (a tip deflection of about 2 % of L: the linear regime); PyElastica
at 10-80 elements (damped relaxation), its limit by Richardson extrapolation (first order),
against :func:`fluidrod.out_of_plane_response`. Also with the torsion made 1000 times
stiffer in both, to separate bending from torsion.

PyElastica's rod runs along the fibre (the line the in-plane cross-check takes as the
Cosserat centreline: it is inextensible), fluidrod's out-of-plane model along the axis (the
section's centre, about which a ring twists), ``h`` away: the lever arms differ by ``h
kappa``, some 3 %. So fluidrod is also evaluated on the fibre line (the same path response
on the fibre's points): the like-for-like comparison.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from pyelastica_model import _cosserat_carrier, _elastica, _relax

import fluidrod as fr
from fluidrod.model.rod import shape
from fluidrod.planning.out_of_plane import _free_part_path, path_response

FORCE = 1e-4


def elastica_tip(design: fr.Design, elements: int, torsion: float = 1.0) -> float:
    g = design.geometry

    class TipForce(_elastica().NoForces):  # type: ignore[name-defined]
        def __init__(self, force: float) -> None:
            super().__init__()
            self.force = np.array([0.0, 0.0, force])

        def apply_forces(self, system, time: float = 0.0) -> None:
            system.external_forces[:, -1] += self.force

    carrier = _cosserat_carrier(design, 0.0, elements, 100.0, ((TipForce, FORCE),))
    s_vor = np.linspace(0.0, g.length, elements + 1)[1:-1]
    e_mod = float(design.material.modulus(np.array([0.0]))[0])
    ring = np.pi / 4 * (g.radius(s_vor) ** 4 - g.cavity_radius**4)
    carrier.rod.bend_matrix[0, 0, :] = e_mod * ring  # type: ignore[attr-defined]
    carrier.rod.bend_matrix[2, 2, :] = torsion * e_mod / 3.0 * 2.0 * ring  # type: ignore[attr-defined]
    _relax(carrier, 1e-12, 50.0)
    return float(carrier.rod.position_collection[2, -1])  # type: ignore[attr-defined]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out")
    ap.add_argument("--elements", default="10,20,40,80")
    args = ap.parse_args(argv)
    design = fr.load_design("paper-curved")
    counts = [int(n) for n in args.elements.split(",")]
    s, x, y, th, ei, gj, _ = _free_part_path(design, design.length, 0.0)
    sh = shape(design.geometry, design.material, 0.0, design.length, tolerance=1e-6)
    fx, fy = np.interp(s, sh.s, sh.x[0]), np.interp(s, sh.s, sh.y[0])
    lines = [
        "# Out of the plane: fluidrod against PyElastica",
        "",
        f"`python benchmarks/out_of_plane_check.py`: paper-curved at 0 bar, tip force {FORCE:g} N "
        "normal to its plane; the tip's deflection (mm).",
        "",
        "| torsion | fluidrod | "
        + " | ".join(f"PyElastica {n}" for n in counts)
        + " | PyElastica limit | difference |",
        "|---|---|" + "---|" * len(counts) + "---|---|",
    ]
    for torsion in (1.0, 1000.0):
        w, _ = path_response(s, x, y, th, ei, gj * torsion, [(design.length, FORCE)])
        wf, _ = path_response(s, fx, fy, th, ei, gj * torsion, [(design.length, FORCE)])
        tips = [elastica_tip(design, n, torsion) for n in counts]
        limit = 2 * tips[-1] - tips[-2]  # first order: the error halves with each doubling
        lines.append(
            f"| x{torsion:g} | {w[-1]:.4f} | {wf[-1]:.4f} | "
            + " | ".join(f"{t:.4f}" for t in tips)
            + f" | {limit:.4f} | {100 * (w[-1] - limit) / limit:+.1f} % | "
            f"{100 * (wf[-1] - limit) / limit:+.2f} % |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
