"""The 3D lumen on the published human mean scala tympani: import, 3D clearance, contact.

Run:  python benchmarks/lumen3d.py --out benchmarks/lumen3d.md
      python benchmarks/lumen3d.py --json rows.json

What is timed (medians of ``--repeat`` runs; the lumen's k-d tree and normals are built
once, before the timed 3D checks, as a command builds them once):

- reading the 153,728-triangle STL, checking it, finding the CCS, the sections (the
  profile, one per degree) and the planar walls' fit (``import_cochlea``), and the parts;
- the exact 3D clearance of a 10-step plan (``plan_clearance_3d``) of the 1:1 curved and
  straight designs, after the lumen is built;
- one out-of-plane contact solve (the bounded QP of one free part, given its bounds) and
  the floor/roof contact of all ten steps with their bounds (``plan_out_of_plane_contact``,
  in a plane 0.25 mm above the default so that every step touches);
- a 3D design: the planar design plus the insertion plane's search (``design_carrier`` +
  ``best_insertion_plane``), and the offset and the plane chosen together for the
  largest smallest 3D margin (``design_in_lumen``, what ``fluidrod design`` runs for an
  anatomy with a lumen).

The results' numbers (3D clearances of the designs in the default and the chosen plane)
are printed with the times: they are the worked example of docs/model3d.md.
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import time
from functools import partial
from pathlib import Path

import numpy as np

import fluidrod as fr
from fluidrod.anatomy.lumen import InsertionPlane, Lumen, check_surface, find_frame
from fluidrod.io.lumen_file import read_surface
from fluidrod.planning.clearance3d import best_insertion_plane, plan_clearance_3d
from fluidrod.planning.out_of_plane import (
    _free_part_path,
    out_of_plane_contact,
    plan_out_of_plane_contact,
)

MEAN = (
    Path(__file__).resolve().parents[1]
    / "examples/scala-tympani-mean-model/ST_mean_model_2024_MHH_Froehlich.stl"
)


def timed(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def design_3d(anat: fr.Anatomy, kind: str) -> object:
    """A 3D design: the planar design, then its insertion plane."""
    res = fr.design_carrier(anat, kind=kind, scale=1.0)
    return best_insertion_plane(res.design, anat, res.plan)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--out", help="write the table (markdown)")
    ap.add_argument("--json", help="write the rows (JSON)")
    args = ap.parse_args(argv)
    rows: list[tuple[str, float, str]] = []

    t_read, (v, f, _) = timed(lambda: read_surface(MEAN), 3)
    t_check, _ = timed(lambda: check_surface(v, f), 3)
    t_frame, frame = timed(lambda: find_frame(v, f), 3)

    def sections():
        lumen = Lumen.in_ccs(frame.to_ccs(v), f, frame)
        return lumen, lumen.profile

    t_sections, _ = timed(sections, 3)
    t_import, anat = timed(lambda: fr.import_cochlea(MEAN), 3)
    rows += [
        ("read the STL (trimesh)", t_read, ""),
        ("check the surface", t_check, ""),
        ("find the CCS", t_frame, "3 rounds of sections and the spiral fit"),
        ("sections (one per degree) and the profile", t_sections, ""),
        (
            "import_cochlea, all of it",
            t_import,
            "with the planar walls' fit; target: import + sections under 3 s",
        ),
    ]
    anat.lumen._pseudonormals  # noqa: B018  (built once, as a command does)
    anat.lumen._patches  # noqa: B018
    results = {}
    for kind in ("curved", "straight"):
        res = fr.design_carrier(anat, kind=kind, scale=1.0)
        t_plan, check = timed(
            lambda res=res: plan_clearance_3d(res.design, anat, res.plan), args.repeat
        )
        t_best, best = timed(lambda res=res: best_insertion_plane(res.design, anat, res.plan), 3)
        t_design, _ = timed(partial(design_3d, anat, kind), 3)
        t_joint, joint = timed(partial(fr.design_in_lumen, anat, kind=kind, scale=1.0), 3)
        rows += [
            (f"3D clearance of the 10-step plan ({kind}, 1:1)", t_plan, "target 20 ms"),
            (f"insertion plane search ({kind})", t_best, ""),
            (f"3D design ({kind}): planar design + plane", t_design, "target 2 s"),
            (
                f"3D design ({kind}): offset and plane together (design_in_lumen)",
                t_joint,
                f"target 2 s; {len(joint.evaluations)} offsets",
            ),
        ]
        results[kind] = {
            "offset_mm": res.offset,
            "length_mm": res.design.length,
            "planar_margin_mm": res.min_margin,
            "required_mm": res.plan.required_clearance,
            "default_plane": check.plane.to_dict(),
            "clearance_3d_default_mm": check.clearance,
            "binding_default": None
            if check.binding is None
            else [
                check.binding.step,
                check.binding.binding,
                float(np.degrees(check.binding.depth)),
            ],
            "best_plane": best.plane.to_dict(),
            "clearance_3d_best_mm": best.clearance,
            "binding_best": None
            if best.binding is None
            else [best.binding.step, best.binding.binding, float(np.degrees(best.binding.depth))],
            "joint_design": joint.to_dict(),
            "tip_depth_at_full_insertion_deg": float(
                np.degrees(anat.lumen.point_depth(check.steps[-1].centreline_ccs[-1:])[0])
            ),
        }
        if kind == "curved":
            high = InsertionPlane(check.plane.height + 0.25, 0.0)
            touching = plan_clearance_3d(res.design, anat, res.plan, high)
            t_contact_all, contacts = timed(
                lambda res=res, touching=touching: plan_out_of_plane_contact(
                    res.design, anat, res.plan, touching
                ),
                3,
            )
            s, x, y, th, ei, gj, _ = _free_part_path(
                res.design, res.design.length, touching.steps[-1].pressure, 0.1
            )
            lo = np.full(len(s), -1.0)
            hi = np.where(s > 0.5 * s[-1], -0.05, 1.0)
            t_solve, _ = timed(
                partial(out_of_plane_contact, s, x, y, th, ei, gj, lo, hi), args.repeat
            )
            rows += [
                (
                    f"one out-of-plane contact solve ({len(s)} nodes, bounds given)",
                    t_solve,
                    "target 10 ms",
                ),
                ("floor/roof contact of 10 touching steps, with their bounds", t_contact_all, ""),
            ]
            results["contact_0.25mm_higher"] = {
                "clearance_3d_mm": touching.clearance,
                "max_force_at_1to1_mN": max(1e3 * c.max_force for c in contacts if c is not None),
                "total_force_N": [None if c is None else c.total_force for c in contacts],
            }
    paper = fr.load_design("paper-curved")
    plan = fr.plan_insertion(paper, anat)
    pc = best_insertion_plane(paper, anat, plan)
    results["paper-curved (9.5:1)"] = {
        "planar_feasible_steps": sum(s.pressure_exact is not None for s in plan.steps),
        "clearance_3d_best_mm": pc.clearance,
        "binding_best": None if pc.binding is None else [pc.binding.step, pc.binding.binding],
    }
    lines = [
        "# The 3D lumen: the published human mean scala tympani",
        "",
        f"`python benchmarks/lumen3d.py --out benchmarks/lumen3d.md` on {platform.processor() or platform.machine()}, "
        f"Python {sys.version.split()[0]}, NumPy {np.__version__}; medians.",
        "",
        "| what | time | note |",
        "|:--|--:|:--|",
    ]
    lines += [f"| {w} | {1e3 * t:.1f} ms | {n} |" for w, t, n in rows]
    lines += [
        "",
        "Results (mm at 1:1 unless stated):",
        "",
        "```json",
        json.dumps(results, indent=2),
        "```",
        "",
    ]
    text = "\n".join(lines)
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"rows": rows, "results": results}, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
