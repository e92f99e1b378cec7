r"""Virtual trials: many patients, each designed, planned and perturbed (docs/model.md, design for insertability; docs/trial.md).

For each patient: the anatomy (an Escudé cochlea from its A-value, or an anatomy file),
a carrier designed for insertability (:func:`fluidrod.design.designer.design_carrier`), its
plan at the centred pressures, and the plan's robustness under ``K`` perturbations
(:func:`fluidrod.planning.uncertainty.plan_robustness`). One row per patient.

Reproducible everywhere: each patient's random stream is derived from ``(seed, patient
number)`` (NumPy's SeedSequence), so the table is the same, bit for bit, whatever the
executor, the number of workers or the chunking.

Patients are handed out in chunks; each finished chunk is written at once, atomically,
as a Parquet file under ``DIR/chunks/`` (with the patients it holds in its metadata).
An interrupted trial leaves only complete chunks; the same command again skips them
(a chunk file cut short or of another trial is computed anew) and ends with the same
table as an uninterrupted run. The trial's inputs are in ``DIR/trial.json``: a folder
holding another trial's chunks is refused (or cleared with ``overwrite``: the chunk files
a trial writes, by name, and nothing else there; a ``chunks`` that is a symbolic link is
refused, never followed). The end:
``DIR/patients.parquet``, ``DIR/summary.json``, two figures and, last,
``DIR/manifest.json``.

Executors: local processes (``concurrent.futures``), or Dask (``dask.distributed``: a
LocalCluster, or any running scheduler given by its address) with the same chunks.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import re
import shutil
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fluidrod.anatomy.cochlea import ESCUDE_A_RANGE, escude_anatomy
from fluidrod.errors import InputError, OutputError
from fluidrod.io.outputs import atomic_write, ensure_folder, write_manifest
from fluidrod.io.tables import meaningful, with_provenance
from fluidrod.planning.uncertainty import DEFAULT_UNCERTAINTY, Uncertainty
from fluidrod.planning.walls import WallTables

__all__ = [
    "TrialSpec",
    "parse_distribution",
    "patient_row",
    "read_trial",
    "run_trial",
]


logger = logging.getLogger(__name__)

#: The table's columns (each row one patient) and their Arrow types.
COLUMN_TYPES = (
    ("patient", "string"),
    ("a_value_mm", "float64"),
    ("anatomy", "string"),
    ("kind", "string"),
    ("feasible", "bool_"),
    ("feasible_steps", "int64"),
    ("offset_mm", "float64"),
    ("min_margin_mm", "float64"),
    ("probability_clear", "float64"),
    ("margin_p05_mm", "float64"),
    ("margin_median_mm", "float64"),
    ("max_force_N", "float64"),
    ("nominal_offset_mm", "float64"),
    ("nominal_probability_clear", "float64"),
    ("error", "string"),
)
#: The table's columns.
COLUMNS = tuple(name for name, _ in COLUMN_TYPES)

MAX_PATIENTS = 10_000_000
MAX_PERTURBATIONS = 100_000


def _within_escude(text: str, *values: float) -> None:
    """Refuse A-values (a mean, a range's ends, a constant; mm) outside Escudé's range,
    to which the draws are clipped: 50 would silently be 10.8 mm."""
    low, high = ESCUDE_A_RANGE
    if any(not low <= v <= high for v in values):
        raise InputError(
            f"--a-value: {text!r}; Escudé's A-values (and the draws) lie in {low:g}-{high:g} mm"
        )


def parse_distribution(text: str) -> tuple[str, tuple[float, ...]]:
    """``normal(MEAN,SD)``, ``uniform(LOW,HIGH)`` or a constant, in mm, for A-values."""
    t = text.strip().replace(" ", "")
    m = re.fullmatch(r"(normal|uniform)\(([^,()]+),([^,()]+)\)", t)
    try:
        if m:
            a, b = float(m.group(2)), float(m.group(3))
            if not (math.isfinite(a) and math.isfinite(b)):
                raise ValueError
            if m.group(1) == "normal":
                if b < 0:
                    raise InputError(f"--a-value: {text!r}; a negative SD")
                _within_escude(text, a)
                return "normal", (a, b)
            if not a < b:
                raise InputError(f"--a-value: {text!r}; expected LOW < HIGH")
            _within_escude(text, a, b)
            return "uniform", (a, b)
        value = float(t)
        if not math.isfinite(value):
            raise ValueError
        _within_escude(text, value)
        return "constant", (value,)
    except InputError:
        raise
    except ValueError:
        raise InputError(
            f"--a-value: cannot read {text!r}; expected normal(9.23,0.53), uniform(7.9,10.8) "
            "or a number (mm)"
        ) from None


@dataclass(frozen=True)
class TrialSpec:
    """What a trial computes (every input the table depends on)."""

    patients: int = 0
    anatomies: tuple[str, ...] = ()
    a_value: str = "normal(9.23,0.53)"
    kind: str = "curved"
    perturbations: int = 100
    seed: int = 0
    scale: float = 9.5
    steps: int = 10
    turn_deg: float = 300.0
    uncertainty: Uncertainty = field(default_factory=lambda: DEFAULT_UNCERTAINTY)
    forces: int = 0
    #: each patient's carrier by the robust design (the largest P(clear)), not the nominal
    robust: bool = False

    def __post_init__(self) -> None:
        if self.kind not in ("curved", "straight"):
            raise InputError(f"--kind: {self.kind!r}; expected curved or straight")
        if not self.anatomies:
            if isinstance(self.patients, bool) or not 1 <= self.patients <= MAX_PATIENTS:
                raise InputError(f"--patients: {self.patients!r}; expected 1-{MAX_PATIENTS}")
        if not 0 <= self.perturbations <= MAX_PERTURBATIONS:
            raise InputError(
                f"--perturbations: {self.perturbations!r}; expected 0-{MAX_PERTURBATIONS}"
            )
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise InputError(f"--seed: {self.seed!r}; expected a whole number >= 0")
        parse_distribution(self.a_value)

    @property
    def count(self) -> int:
        return len(self.anatomies) if self.anatomies else self.patients

    def patient_id(self, index: int) -> str:
        if self.anatomies:
            return Path(self.anatomies[index]).stem
        return f"P{index + 1:07d}"

    def to_dict(self) -> dict:
        out = asdict(self)
        out["anatomies"] = list(self.anatomies)
        out["uncertainty"] = self.uncertainty.to_dict()
        if not self.robust:  # (the digest of a nominal trial as before the option)
            del out["robust"]
        return out

    def digest(self) -> str:
        """A hash of the inputs (the anatomies' files included)."""
        data = self.to_dict()
        data["anatomy_sha256"] = [
            hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in self.anatomies
        ]
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()


def patient_row(spec: TrialSpec, index: int) -> dict:
    """One patient's row (see COLUMNS); a patient whose design fails gets the error."""
    from fluidrod.design.designer import design_carrier
    from fluidrod.io.anatomy_file import get_anatomy
    from fluidrod.planning.uncertainty import plan_robustness

    rng = np.random.default_rng(np.random.SeedSequence([spec.seed, index]))
    row: dict = {name: None for name in COLUMNS}
    row.update(patient=spec.patient_id(index), kind=spec.kind, feasible=False, error="")
    try:
        if spec.anatomies:
            anatomy = get_anatomy(spec.anatomies[index])
            row["a_value_mm"] = float(anatomy.extra.get("a_value_mm", math.nan))
        else:
            law, params = parse_distribution(spec.a_value)
            if law == "normal":
                a = float(rng.normal(params[0], params[1]))
            elif law == "uniform":
                a = float(rng.uniform(params[0], params[1]))
            else:
                a = params[0]
            a = float(np.clip(a, *ESCUDE_A_RANGE))
            row["a_value_mm"] = a
            anatomy = escude_anatomy(a, turn=math.radians(spec.turn_deg))
        row["anatomy"] = anatomy.name
        length = min(126.0 * spec.scale / 9.5, 0.9 * anatomy.inner.length * spec.scale)
        tables = WallTables()  # the patient's walls, for the design and its perturbations
        inputs: dict = dict(kind=spec.kind, scale=spec.scale, length=length, steps=spec.steps)
        stream: np.random.Generator | int = rng
        if spec.robust and spec.perturbations >= 10:
            # one seed for the robust design's perturbations and the row's (the same draws)
            stream = seed = int(rng.integers(2**32))
            from fluidrod.design.robust import design_robust

            chosen = design_robust(
                anatomy,
                uncertainty=spec.uncertainty,
                count=spec.perturbations,
                seed=seed,
                tables=tables,
                **inputs,
            )
            result = chosen.result
            row.update(
                nominal_offset_mm=float(chosen.nominal.offset),
                nominal_probability_clear=float(chosen.nominal_robustness.probability_clear),
            )
        else:
            result = design_carrier(anatomy, tables=tables, **inputs)
        row.update(
            feasible=bool(result.feasible),
            feasible_steps=sum(s.pressure_exact is not None for s in result.plan.steps),
            offset_mm=float(result.offset),
            min_margin_mm=float(result.min_margin),
        )
        if spec.perturbations:
            robust = plan_robustness(
                result.design,
                anatomy,
                result.plan,
                uncertainty=spec.uncertainty,
                count=spec.perturbations,
                rng=stream,
                forces=spec.forces,
                tables=tables,
            )
            p = robust.margin_percentiles((5, 50))
            row.update(
                probability_clear=float(robust.probability_clear),
                margin_p05_mm=p[0],
                margin_median_mm=p[1],
                max_force_N=robust.max_force,
            )
    except (InputError, ValueError) as exc:  # a patient the model cannot design
        row["error"] = " ".join(str(exc).split())
    return row


# --------------------------------------------------------------------------- chunks
def _chunk_name(k: int) -> str:
    return f"chunk-{k:06d}.parquet"


_CHUNK_FILE = re.compile(r"chunk-\d{6}\.parquet")


def _own_chunks(chunks: Path) -> list[Path]:
    """The chunk files a trial writes in ``chunks`` (by their names; regular files, not
    links): what ``overwrite`` removes, and nothing else there."""
    if not chunks.is_dir():
        return []
    return [
        p
        for p in chunks.iterdir()
        if _CHUNK_FILE.fullmatch(p.name) and p.is_file() and not p.is_symlink()
    ]


def _clear_chunks(chunks: Path) -> None:
    for path in _own_chunks(chunks):
        path.unlink(missing_ok=True)


def _pyarrow():
    try:
        import pyarrow
        import pyarrow.parquet
    except ImportError:
        raise InputError("fluidrod trial needs pyarrow: pip install 'fluidrod[trial]'") from None
    return pyarrow, pyarrow.parquet


def _write_chunk(path: Path, rows: list[dict], digest: str, indices: list[int]) -> None:
    pa, pq = _pyarrow()

    table = pa.Table.from_pylist(rows, schema=_schema())
    table = table.replace_schema_metadata(
        {"fluidrod_trial": digest, "patients": json.dumps(indices)}
    )
    atomic_write(path, lambda tmp: pq.write_table(table, tmp))


def _schema():
    import pyarrow as pa

    return pa.schema([(name, getattr(pa, kind)()) for name, kind in COLUMN_TYPES])


def _chunk_is_done(path: Path, digest: str, indices: list[int]) -> bool:
    """Whether a chunk file is complete and of this trial (a file cut short, or of
    another trial, is not)."""
    import pyarrow.parquet as pq

    try:
        table = pq.read_table(path)
    except Exception:  # pyarrow's errors for a truncated or foreign file vary
        return False
    meta = table.schema.metadata or {}
    return (
        meta.get(b"fluidrod_trial") == digest.encode()
        and json.loads(meta.get(b"patients", b"[]")) == indices
        and table.num_rows == len(indices)
    )


def run_chunk(spec: TrialSpec, folder: str, k: int, indices: list[int], digest: str) -> dict:
    """Compute one chunk and write its file (in a worker); returns its timing."""
    start = time.perf_counter()
    rows = [patient_row(spec, i) for i in indices]
    _write_chunk(Path(folder) / "chunks" / _chunk_name(k), rows, digest, indices)
    return {"chunk": k, "patients": len(indices), "seconds": time.perf_counter() - start}


# --------------------------------------------------------------------------- the trial
def _progress_bar(total: int) -> Callable[[int], None] | None:
    stream = sys.stderr
    try:
        tty = stream.isatty()
    except (AttributeError, ValueError):
        tty = False
    if not tty:
        return None
    start = time.monotonic()

    def show(done: int) -> None:
        elapsed = time.monotonic() - start
        # no estimate before the first chunk is in
        eta = f"ETA {elapsed / done * (total - done):.0f} s" if done else "ETA -"
        width = 30
        filled = int(width * done / max(total, 1))
        stream.write(
            f"\r  [{'#' * filled}{'.' * (width - filled)}] {done}/{total} patients, "
            f"{elapsed:.0f} s, {eta} "
        )
        if done == total:
            stream.write("\n")
        stream.flush()

    return show


def run_trial(
    spec: TrialSpec,
    out: str | Path,
    *,
    executor: str = "processes",
    workers: int = 2,
    scheduler: str | None = None,
    chunk_size: int | None = None,
    overwrite: bool = False,
    progress: bool = True,
) -> dict:
    """Run (or finish) a trial into ``out``; returns the summary (also ``summary.json``).

    Parameters
    ----------
    spec
        The trial's inputs.
    out
        The folder.
    executor
        ``"processes"`` (default) or ``"dask"``.
    workers
        Processes (or Dask workers of a LocalCluster).
    scheduler
        With Dask: the address of a running scheduler (``tcp://host:8786``); default a
        LocalCluster.
    chunk_size
        Patients per chunk (default about 1/(8 workers) of them, 1-50).
    overwrite
        Clear a folder that holds another trial.
    progress
        A progress bar with an ETA on a terminal.
    """
    if executor not in ("processes", "dask"):
        raise InputError(f"--executor: {executor!r}; expected processes or dask")
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 1024:
        raise InputError(f"--workers: {workers!r}; expected 1-1024")
    _pyarrow()
    new_folder = not Path(out).exists()
    folder = ensure_folder(out)
    digest = spec.digest()
    marker = folder / "trial.json"
    chunks = folder / "chunks"
    if chunks.is_symlink():
        raise OutputError(
            f"{chunks}: a symbolic link; a trial writes its chunks in its own folder "
            "(remove the link)"
        )
    if marker.exists():
        try:
            previous = json.loads(marker.read_text(encoding="utf-8")).get("digest")
        except (json.JSONDecodeError, OSError):
            previous = None
        if previous != digest:
            if not overwrite:
                raise InputError(
                    f"{folder}: holds another trial (different inputs); use another folder "
                    "or --overwrite"
                )
            _clear_chunks(chunks)
            for name in ("patients.parquet", "summary.json", "manifest.json"):
                (folder / name).unlink(missing_ok=True)
    elif _own_chunks(chunks):
        if not overwrite:
            raise InputError(f"{folder}: holds chunks of an unknown trial; use --overwrite")
        _clear_chunks(chunks)
    # (the spec's numbers for people, without float noise; the digest is of the spec itself)
    record = meaningful({"digest": digest, "spec": spec.to_dict()})
    atomic_write(marker, json.dumps(record, indent=2))
    ensure_folder(chunks)
    (folder / "manifest.json").unlink(missing_ok=True)
    count = spec.count
    size = chunk_size or max(1, min(50, math.ceil(count / (8 * workers))))
    plan = [list(range(i, min(i + size, count))) for i in range(0, count, size)]
    todo = [
        (k, idx)
        for k, idx in enumerate(plan)
        if not _chunk_is_done(chunks / _chunk_name(k), digest, idx)
    ]
    done_patients = count - sum(len(idx) for _, idx in todo)
    show = _progress_bar(count) if progress else None
    if show:
        show(done_patients)
    timings: list[dict] = []
    start = time.perf_counter()
    if todo:
        if executor == "processes":
            timings = _run_processes(spec, folder, todo, digest, workers, show, done_patients)
        else:
            try:
                timings = _run_dask(
                    spec, folder, todo, digest, workers, scheduler, show, done_patients
                )
            except InputError:  # (refused before any chunk: a new folder goes again)
                if new_folder and not _own_chunks(chunks):
                    shutil.rmtree(folder, ignore_errors=True)
                raise
    wall = time.perf_counter() - start
    return _finish(spec, folder, plan, digest, timings, wall, executor, workers)


#: How often a pool that lost a worker is started again for the chunks left.
POOL_RESTARTS = 3


def _run_processes(spec, folder, todo, digest, workers, show, done):
    """The chunks on local processes. A worker that dies (killed, out of memory) breaks
    the pool: the chunks it had not finished are run again on a new pool (each chunk is
    written whole or not at all, so a chunk is never half counted), up to
    :data:`POOL_RESTARTS` times."""
    from concurrent.futures.process import BrokenProcessPool

    timings: list[dict] = []
    left = list(todo)
    attempt = 0
    while True:
        try:
            _pool_pass(spec, folder, left, digest, workers, show, done, timings, attempt > 0)
            return timings
        except BrokenProcessPool:
            finished = {t["chunk"] for t in timings}
            left = [(k, idx) for k, idx in left if k not in finished]
            if attempt == POOL_RESTARTS:
                raise InputError(
                    f"trial: the worker processes died {POOL_RESTARTS + 1} times ({len(left)} "
                    f"chunk(s) left; out of memory?); {folder} holds the finished chunks: the "
                    "same command resumes"
                ) from None
            logger.warning(
                "trial: a worker process died; %d chunk(s) left run on a new pool", len(left)
            )
            attempt += 1


def _pool_pass(spec, folder, todo, digest, workers, show, before, timings, retry=False):
    """Run ``todo`` on one process pool, appending each finished chunk's timing to
    ``timings`` (marked ``retried`` on a pool started again after a lost worker); the
    progress counts ``before`` (patients done before the trial's chunks) and every chunk in
    ``timings``, so that a pool started again goes on from where the lost one stopped."""
    import concurrent.futures as cf
    import multiprocessing as mp

    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    pool = cf.ProcessPoolExecutor(workers, mp_context=mp.get_context(method))
    try:
        futures = [pool.submit(run_chunk, spec, str(folder), k, idx, digest) for k, idx in todo]
        for future in cf.as_completed(futures):
            timings.append({**future.result(), "retried": retry})
            if show:
                show(before + sum(t["patients"] for t in timings))
    except BaseException:
        # an interrupt or a lost worker: stop the workers (a chunk half done is not
        # written: each chunk file is written whole, atomically, or not at all)
        processes = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for process in processes:
            process.terminate()
        raise
    pool.shutdown(wait=True)


def _run_dask(spec, folder, todo, digest, workers, scheduler, show, done):
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise InputError(
            "--executor dask needs dask.distributed: pip install 'fluidrod[dask]'"
        ) from None
    cluster = None
    # quiet (no progress: -q, or not a terminal): Dask's own logging too, errors only
    quiet = show is None
    logger = logging.getLogger("distributed")
    level = logger.level
    if quiet:
        logger.setLevel(logging.ERROR)
    try:
        if scheduler:
            try:
                client = Client(scheduler, timeout="10s")
            except (OSError, TimeoutError) as exc:
                raise InputError(f"--scheduler: cannot reach {scheduler} ({exc})") from None
        else:
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                # no dashboard, and the scheduler's HTTP routes (which it serves without
                # one, by default on 8787) on a free port: two trials at once, or any
                # other Dask cluster, would otherwise warn that the port is taken
                scheduler_kwargs={"dashboard_address": ":0"},
                silence_logs=logging.ERROR if quiet else logging.WARNING,
            )
            client = Client(cluster)
        timings = []
        try:
            futures = [
                client.submit(run_chunk, spec, str(folder), k, idx, digest, pure=False)
                for k, idx in todo
            ]
            for future in as_completed(futures):
                result = future.result()
                timings.append(result)
                done += result["patients"]
                if show:
                    show(done)
        finally:
            client.close()
        return timings
    finally:
        if cluster is not None:
            cluster.close()
        logger.setLevel(level)


def read_trial(folder: str | os.PathLike) -> Any:
    """The patients of a finished trial (its ``patients.parquet``, one row per patient,
    the columns of :data:`COLUMNS`) as a pandas DataFrame."""
    from fluidrod.display import data_frame

    path = Path(folder) / "patients.parquet"
    if not path.is_file():
        raise InputError(f"{folder}: no patients.parquet; is it a finished trial's folder?")
    table = _pyarrow()[1].read_table(path)
    return data_frame(table.column_names, columns=table.to_pydict())


def _finish(spec, folder: Path, plan, digest, timings, wall, executor, workers) -> dict:
    import pyarrow as pa
    import pyarrow.parquet as pq

    tables = []
    for k, idx in enumerate(plan):
        path = folder / "chunks" / _chunk_name(k)
        if not _chunk_is_done(path, digest, idx):
            raise OutputError(f"{path}: missing or incomplete; run the trial again")
        tables.append(pq.read_table(path).replace_schema_metadata(None))
    table = pa.concat_tables(tables) if tables else pa.Table.from_pylist([], schema=_schema())
    atomic_write(folder / "patients.parquet", lambda tmp: pq.write_table(table, tmp))
    rows = table.to_pylist()
    summary = _summary(spec, rows, timings, wall, executor, workers, digest)
    atomic_write(
        folder / "summary.json", json.dumps(meaningful(with_provenance(summary)), indent=2) + "\n"
    )
    _figures(rows, folder)
    write_manifest(
        folder,
        {
            "trial.json": "the trial's inputs and their hash",
            "patients.parquet": "one row per patient",
            "summary.json": "the trial's summary",
            "probability_vs_a_value.png": "probability clear against the A-value",
            "margin_histogram.png": "the smallest margins",
        },
        inputs=list(spec.anatomies),
        extra={"what": "fluidrod trial"},
    )
    return summary


def _summary(spec, rows, timings, wall, executor, workers, digest) -> dict:
    valid = [r for r in rows if not r["error"]]
    feasible = [r for r in valid if r["feasible"]]
    margins = [r["min_margin_mm"] for r in valid if r["min_margin_mm"] is not None]
    probabilities = [r["probability_clear"] for r in valid if r["probability_clear"] is not None]
    forces = [r["max_force_N"] for r in valid if r["max_force_N"] is not None]
    seconds = sum(t["seconds"] for t in timings)
    computed = sum(t["patients"] for t in timings)
    # (local processes: the chunks run again after a lost worker; Dask reruns them itself)
    retried = None if executor == "dask" else sum(bool(t.get("retried")) for t in timings)

    def pct(values, q):
        return None if not values else float(np.percentile(values, q))

    return {
        "patients": len(rows),
        "designed": len(valid),
        "errors": len(rows) - len(valid),
        "feasible_fraction": len(feasible) / len(rows) if rows else None,
        # (the margins are at the model's scale, spec.scale : 1)
        "scale": spec.scale,
        "min_margin_mm": {
            "p05": pct(margins, 5),
            "median": pct(margins, 50),
            "min": pct(margins, 0),
            "max": pct(margins, 100),
        },
        "probability_clear": {
            "mean": float(np.mean(probabilities)) if probabilities else None,
            "p05": pct(probabilities, 5),
            "median": pct(probabilities, 50),
        },
        "max_force_N": max(forces) if forces else None,
        "retried_chunks": retried,
        "spec": spec.to_dict(),
        "digest": digest,
        "executor": executor,
        "workers": workers,
        "computed_this_run": computed,
        "wall_seconds_this_run": wall,
        "patients_per_second_this_run": computed / wall if wall > 0 and computed else None,
        "mean_seconds_per_patient_this_run": seconds / computed if computed else None,
        "median_chunk_seconds": statistics.median([t["seconds"] for t in timings])
        if timings
        else None,
    }


def _figures(rows: Sequence[dict], folder: Path) -> None:
    from fluidrod.apps.plots import figure, save_figure

    valid = [r for r in rows if not r["error"]]
    fig = figure(6.5, 4.5)
    ax = fig.add_subplot()
    a = [r["a_value_mm"] for r in valid if r["probability_clear"] is not None]
    p = [r["probability_clear"] for r in valid if r["probability_clear"] is not None]
    if p:
        ax.plot(a, p, ".", ms=3)
        ax.set_ylabel("probability clear at every step")
    else:
        ax.plot([r["a_value_mm"] for r in valid], [r["min_margin_mm"] for r in valid], ".", ms=3)
        ax.set_ylabel("smallest margin (mm), no perturbations")
    ax.set_xlabel("A-value (mm)")
    ax.set_title(f"{len(valid)} patients", fontsize=9)
    save_figure(fig, folder / "probability_vs_a_value.png")
    fig = figure(6.5, 4.5)
    ax = fig.add_subplot()
    margins = [r["min_margin_mm"] for r in valid if r["min_margin_mm"] is not None]
    if margins:
        ax.hist(margins, bins=min(50, max(5, len(margins) // 10)))
    medians = [r["margin_median_mm"] for r in valid if r["margin_median_mm"] is not None]
    if medians:
        ax.hist(
            medians,
            bins=min(50, max(5, len(medians) // 10)),
            alpha=0.5,
            label="median under perturbations",
        )
        ax.legend(fontsize=8)
    ax.set_xlabel("smallest margin (mm)")
    ax.set_ylabel("patients")
    save_figure(fig, folder / "margin_histogram.png")
