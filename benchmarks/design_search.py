"""The design search on the reference cases: offset, smallest margin, offsets tried, time.

Run:  python benchmarks/design_search.py --out benchmarks/design_search.md
      python benchmarks/design_search.py --json cases.json     (the raw rows)
      python benchmarks/design_search.py --baseline old.json   (a column of another run)

Cases: Escudé A = 7.9, 9.23 and 10.8 mm (300 degrees, as the trials) and the paper's
basal turn, both kinds of carrier, at 9.5:1 and 1:1 (16 designs), each designed by
:func:`fluidrod.design.designer.design_carrier` with its defaults (1 % clearance, 6 bar). Times
are medians of ``--repeat`` runs after one warm-up (the wall tables are built then). A
``--baseline`` JSON written by this script from another version of fluidrod (say, the
previous commit in a worktree) adds its offsets and margins, and the ratio of the times
(which come from two runs: the machine's speed drifts, so treat a ratio under 1.3 as
noise).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import fluidrod as fr
from fluidrod.design.designer import design_carrier

ANATOMIES = ("escude-A7.9", "escude-A9.23", "escude-A10.8", "paper-basal-turn")


def anatomy_of(name: str) -> fr.Anatomy:
    if name.startswith("escude-A"):
        return fr.escude_anatomy(float(name.removeprefix("escude-A")), turn=np.radians(300.0))
    return fr.get_anatomy(name)


def run(repeat: int) -> list[dict]:
    rows = []
    for scale in (9.5, 1.0):
        for name in ANATOMIES:
            anatomy = anatomy_of(name)
            for kind in ("curved", "straight"):
                result = design_carrier(anatomy, kind=kind, scale=scale)  # warm-up
                times = []
                for _ in range(repeat):
                    t0 = time.perf_counter()
                    result = design_carrier(anatomy, kind=kind, scale=scale)
                    times.append(time.perf_counter() - t0)
                rows.append(
                    {
                        "anatomy": name,
                        "kind": kind,
                        "scale": scale,
                        "feasible": result.feasible,
                        "offset_mm": result.offset,
                        "min_margin_mm": result.min_margin,
                        "best_margin_mm": result.best_margin,
                        "offsets_tried": len(result.evaluations),
                        "time_ms": 1e3 * statistics.median(times),
                        "length_mm": result.design.length,
                    }
                )
                print(
                    f"{name} {kind} {scale:g}:1  a = {result.offset:.4f} mm  "
                    f"margin {result.min_margin:.4f} mm  {rows[-1]['time_ms']:.1f} ms",
                    file=sys.stderr,
                )
    return rows


def markdown(rows: list[dict], baseline: list[dict] | None) -> str:
    old = {(r["anatomy"], r["kind"], r["scale"]): r for r in baseline or []}
    lines = [
        "# The design search on the reference cases",
        "",
        f"`python benchmarks/design_search.py` on {platform.machine()}, Python "
        f"{platform.python_version()}, numpy {np.__version__}; "
        "one core; each time the "
        "median of repeated designs after a warm-up. Offsets tolerance 1e-3 L "
        "(0.126 mm at 9.5:1, 0.0133 mm at 1:1).",
        "",
    ]
    head = "| anatomy | kind | scale | feasible | a (mm) | smallest margin (mm) | offsets tried | time (ms) |"
    rule = "|---|---|---|---|---|---|---|---|"
    if baseline:
        head += (
            " previous a (mm) | previous margin (mm) | previous offsets | previous / now (time) |"
        )
        rule += "---|---|---|---|"
    lines += [head, rule]
    for r in rows:
        line = (
            f"| {r['anatomy']} | {r['kind']} | {r['scale']:g}:1 | {'yes' if r['feasible'] else 'no'} "
            f"| {r['offset_mm']:.4f} | {r['min_margin_mm']:.4f} | {r['offsets_tried']} "
            f"| {r['time_ms']:.1f} |"
        )
        if baseline:
            b = old.get((r["anatomy"], r["kind"], r["scale"]))
            if b is None:
                line += " - | - | - | - |"
            else:
                line += (
                    f" {b['offset_mm']:.4f} | {b['min_margin_mm']:.4f} | {b['offsets_tried']} "
                    f"| {b['time_ms'] / r['time_ms']:.2f} |"
                )
        lines.append(line)
    if baseline:
        pairs = [(r, old[k]) for r in rows if (k := (r["anatomy"], r["kind"], r["scale"])) in old]
        da = max(abs(r["offset_mm"] - b["offset_mm"]) for r, b in pairs)
        dm = max(b["min_margin_mm"] - r["min_margin_mm"] for r, b in pairs)
        same = all(r["feasible"] == b["feasible"] for r, b in pairs)
        ratio = statistics.median(b["time_ms"] / r["time_ms"] for r, b in pairs)
        lines += [
            "",
            f"Against the previous search: the same feasibility in every case: "
            f"{'yes' if same else 'NO'}; offsets within {da:.4f} mm; smallest margins at "
            f"most {max(dm, 0.0):.4f} mm lower; median time ratio (previous / now) "
            f"{ratio:.2f}.",
        ]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write the markdown table here")
    parser.add_argument("--json", type=Path, help="write the rows as JSON here")
    parser.add_argument("--baseline", type=Path, help="rows of another run (JSON) to compare")
    parser.add_argument("--repeat", type=int, default=3, help="designs timed per case")
    args = parser.parse_args(argv)
    rows = run(args.repeat)
    if args.json:
        args.json.write_text(json.dumps(rows, indent=1) + "\n")
    baseline = json.loads(args.baseline.read_text()) if args.baseline else None
    text = markdown(rows, baseline)
    if args.out:
        args.out.write_text(text)
    else:
        print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
