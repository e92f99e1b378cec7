"""Cross-check of fluidrod's rod model against PyElastica, with its convergence in elements.

Run:  python benchmarks/crosscheck.py --out benchmarks/crosscheck.md   (needs pyelastica)

For paper-curved and for a straight conical rod (synth-straight), at 0 to 6 bar, the
largest distance between PyElastica's equilibrium centreline and fluidrod's fibre, as %
of L, at several element counts; and the observed order of convergence.

Contact (``--contact-only`` runs only this): a straight cylinder (L = 100 mm, r = 3 mm,
ri = 0.95 mm, h = 1.65 mm, E = 0.826 MPa) curled by pressure with its tip against a flat
wall at a fraction of its free rise, the case of tests/test_contact.py: the tip force of
fluidrod's contact equilibrium (the median time of one solve) against PyElastica's damped
relaxation with a penalty wall (its time), at several element counts, in the same run.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
from pyelastica_model import elastica_shape, elastica_tip_contact

import fluidrod as fr

#: the cylinder of the contact cases (mm, MPa)
E, RI, H, R, L = 0.826, 0.95, 1.65, 3.0, 100.0


def contact_lines(elements: list[int], repeat: int = 7) -> list[str]:
    """The contact section: fluidrod's tip force and time against PyElastica's."""
    import math
    import statistics
    import time

    from fluidrod.model.rod import FreePart
    from fluidrod.numerics.curves import PlanarCurve, WallDistance
    from fluidrod.planning.contact import ContactWall, contact_equilibrium

    g = fr.CarrierGeometry(
        length=L,
        cavity_radius=RI,
        fibre_offset=H,
        outer_radius=fr.ConicalProfile(R, R, L),
        kind="straight",
    )
    design = fr.Design("cylinder", g, fr.ConstantModulus(E))
    lines = [
        "",
        "## Contact: a tip against a flat wall",
        "",
        "A straight cylinder (L = 100 mm, r = 3 mm, ri = 0.95 mm, h = 1.65 mm, "
        "E = 0.826 MPa) clamped along +x, curled by the pressure, its tip's surface point "
        "against the flat wall y = w (w: the surface's height plus a fraction of its free "
        "rise). fluidrod: `contact_equilibrium` of the free part at 400 intervals (the "
        "median of 7 solves); PyElastica: damped relaxation with a penalty wall "
        "(`benchmarks/pyelastica_model.py`'s `elastica_tip_contact`, 1e4 times the tip stiffness).",
        "",
        "| pressure (bar) | wall at | fluidrod force (N) | fluidrod time (ms) | "
        "PyElastica elements | PyElastica force (N) | difference | PyElastica time (s) | "
        "time ratio |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for p, fraction in ((0.002, 0.5), (0.03, 0.4)):
        part = FreePart(g, fr.ConstantModulus(E), L, 400)
        free = part(np.array([p]))
        rise = float(free.outline(5)[0][len(free.s) - 1, 1]) - (R - H)
        wall = (R - H) + fraction * rise
        xs = np.linspace(-0.5 * L, 2.0 * L, 4001)
        flat = ContactWall(
            "outer",
            WallDistance(PlanarCurve.from_points(xs, np.full_like(xs, wall)), free_side=-1.0),
        )
        eq = contact_equilibrium(part, p, [flat])
        times = []
        for _ in range(repeat):
            t0 = time.perf_counter()
            contact_equilibrium(part, p, [flat])
            times.append(time.perf_counter() - t0)
        ours = statistics.median(times)
        for n in elements:
            peer = elastica_tip_contact(design, p, wall, elements=n)
            lines.append(
                f"| {10 * p:g} | {fraction:g} of the rise | {eq.normal_force:.5g} | "
                f"{1e3 * ours:.2f} | {n} | {peer.force:.5g} | "
                f"{100 * (peer.force / eq.normal_force - 1):+.2f} % | {peer.wall_time:.1f} | "
                f"{peer.wall_time / ours:.0f} |"
            )
            print(lines[-1], flush=True)
        assert math.isfinite(eq.normal_force)
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--elements", default="10,20,40")
    parser.add_argument("--pressures", default="0,2,4,6")
    parser.add_argument("--designs", default="paper-curved,synth-straight")
    parser.add_argument("--contact-elements", default="10,20,40")
    parser.add_argument("--contact-only", action="store_true")
    args = parser.parse_args(argv)
    elements = [int(v) for v in args.elements.split(",")]
    contact = contact_lines([int(v) for v in args.contact_elements.split(",")])
    lines = contact[1:] if args.contact_only else shape_lines(args, elements) + contact
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0


def shape_lines(args: argparse.Namespace, elements: list[int]) -> list[str]:
    """The shape section: PyElastica's centreline against fluidrod's fibre."""
    pressures = [float(v) * fr.BAR for v in args.pressures.split(",")]
    lines = [
        "# fluidrod against PyElastica",
        "",
        "Largest distance between PyElastica's equilibrium centreline and fluidrod's "
        "fibre, % of L (shear and stretch stiffness x100, damped to rest).",
        "",
        "| design | pressure (bar) | "
        + " | ".join(f"n = {n}" for n in elements)
        + " | observed order | PyElastica wall time at largest n (s) |",
        "|---" * (4 + len(elements)) + "|",
    ]
    for name in args.designs.split(","):
        design = fr.load_design(name)
        for p in pressures:
            results = [elastica_shape(design, p, elements=n) for n in elements]
            errs = np.array([r.max_distance_percent for r in results])
            order = (
                np.polyfit(np.log(elements), np.log(np.maximum(errs, 1e-12)), 1)[0]
                if np.all(errs > 1e-9)
                else float("nan")
            )
            lines.append(
                f"| {name} | {p / fr.BAR:g} | "
                + " | ".join(f"{e:.3g}" for e in errs)
                + f" | {-order:.2f} | {results[-1].wall_time:.1f} |"
            )
            print(lines[-1], flush=True)
    return lines


if __name__ == "__main__":
    sys.exit(main())
