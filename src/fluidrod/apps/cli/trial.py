"""``fluidrod trial``: virtual trials."""

from __future__ import annotations

import argparse
from pathlib import Path

from fluidrod.apps.cli._common import (
    add_tolerance_args,
    count_in,
    parse_factor,
    print_json,
    tolerances_from,
)
from fluidrod.errors import InputError


def add_args(sub: argparse._SubParsersAction) -> None:
    """The sub-command ``trial`` and its options."""
    p = sub.add_parser(
        "trial",
        help="a virtual trial: patients designed, planned and perturbed (Parquet table)",
        description="For each patient (Escudé cochleas from an A-value distribution, or the "
        "anatomy files of a folder): a carrier designed for insertability, its plan at the "
        "centred pressures, and the probability that every step stays clear of both walls "
        "under K random perturbations (docs/trial.md). Chunks are written as they finish; the "
        "same command again finishes an interrupted trial. The same seed gives the same "
        "table with any executor, worker count or chunking.",
    )
    group = p.add_mutually_exclusive_group()
    group.add_argument("--patients", type=count_in(1, 10_000_000), help="virtual patients")
    group.add_argument("--anatomies", metavar="DIR", help="a folder of anatomy files (.toml)")
    p.add_argument(
        "--a-value",
        default="normal(9.23,0.53)",
        help="A-value distribution (mm): normal(MEAN,SD), uniform(LOW,HIGH) or a number; "
        "clipped to Escudé's 7.9-10.8 mm",
    )
    p.add_argument("--kind", choices=["curved", "straight"], default="curved")
    p.add_argument("--scale", default="9.5", help="model scale of the carriers")
    p.add_argument("--perturbations", type=count_in(0, 100_000), required=True)
    p.add_argument("--seed", type=count_in(0, 2**63 - 1), required=True)
    add_tolerance_args(p)
    p.add_argument(
        "--robust",
        action="store_true",
        help="each patient's carrier by the robust design (the largest P(clear) on the "
        "patient's perturbations), with the nominal design's offset and P(clear) beside it",
    )
    p.add_argument(
        "--forces",
        type=count_in(0, 100_000),
        default=0,
        help="contact forces for up to this many touching perturbations per patient",
    )
    p.add_argument("--executor", choices=["processes", "dask"], default="processes")
    p.add_argument("--workers", type=count_in(1, 1024), default=2)
    p.add_argument("--scheduler", metavar="ADDRESS", help="a running Dask scheduler")
    p.add_argument("--chunk-size", type=count_in(1, 10_000), help="patients per chunk")
    p.add_argument("--overwrite", action="store_true", help="replace another trial's folder")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--json", action="store_true")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run, out_is="folder")


def run(args: argparse.Namespace) -> int:
    from fluidrod.apps.trial import TrialSpec, run_trial

    if (args.patients is None) == (args.anatomies is None):
        raise InputError("trial: give either --patients N or --anatomies DIR")
    anatomies: tuple[str, ...] = ()
    if args.anatomies is not None:
        folder = Path(args.anatomies)
        if not folder.is_dir():
            raise InputError(f"--anatomies: {folder} is not a folder")
        anatomies = tuple(str(p) for p in sorted(folder.glob("*.toml")))
        if not anatomies:
            raise InputError(f"--anatomies: {folder} holds no .toml anatomy files")
    uncertainty = tolerances_from(args)
    spec = TrialSpec(
        patients=args.patients or 0,
        anatomies=anatomies,
        a_value=args.a_value,
        kind=args.kind,
        perturbations=args.perturbations,
        seed=args.seed,
        scale=parse_factor(args.scale),
        uncertainty=uncertainty,
        forces=args.forces,
        robust=args.robust,
    )
    summary = run_trial(
        spec,
        args.out,
        executor=args.executor,
        workers=args.workers,
        scheduler=args.scheduler,
        chunk_size=args.chunk_size,
        overwrite=args.overwrite,
        progress=not args.quiet,
    )
    if args.json:
        print_json(summary)
    else:
        fraction = summary["feasible_fraction"]
        prob = summary["probability_clear"]["mean"]
        print(
            f"{summary['patients']} patients: "
            f"{'-' if fraction is None else f'{100 * fraction:.1f} %'} insertable at every "
            f"step, smallest margin median {summary['min_margin_mm']['median']:.3g} mm"
            + ("" if prob is None else f", mean probability clear {100 * prob:.1f} %")
            + f"; {args.out}/patients.parquet"
        )
    return 0
