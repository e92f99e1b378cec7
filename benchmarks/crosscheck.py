"""Cross-check of fluidrod's rod model against PyElastica, with its convergence in elements.

Run:  python benchmarks/crosscheck.py --out benchmarks/crosscheck.md   (needs pyelastica)

For paper-curved and for a straight conical rod (synth-straight), at 0 to 6 bar, the
largest distance between PyElastica's equilibrium centreline and fluidrod's fibre, as %
of L, at several element counts; and the observed order of convergence.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

import fluidrod as fr
from fluidrod.crosscheck import elastica_shape


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path)
    parser.add_argument("--elements", default="10,20,40")
    parser.add_argument("--pressures", default="0,2,4,6")
    parser.add_argument("--designs", default="paper-curved,synth-straight")
    args = parser.parse_args(argv)
    elements = [int(v) for v in args.elements.split(",")]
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
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
