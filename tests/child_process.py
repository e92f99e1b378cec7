"""Helpers for the tests that run fluidrod in a child process."""

from __future__ import annotations

import signal


def sigint_default() -> None:
    """In the child (``preexec_fn``): SIGINT raises KeyboardInterrupt even where the
    test runs as a background job (a non-interactive shell starts those with SIGINT
    ignored, and Python then keeps it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def dying_chunk(spec, folder, k, indices, digest):
    """A trial chunk whose first run of chunk 1 kills its worker process without a word
    (as a killed or out-of-memory worker dies); the marker file (``FLUIDROD_TEST_DIE_ONCE``)
    says it happened."""
    import os
    from pathlib import Path

    from fluidrod.apps import trial

    marker = Path(os.environ["FLUIDROD_TEST_DIE_ONCE"])
    if k == 1 and not marker.exists():
        marker.write_text("x")
        os._exit(1)
    # (in a forked worker the patched module's saved original; in a spawned one, as a Dask
    # worker is, the module's own, unpatched)
    real = getattr(trial, "REAL_RUN_CHUNK", trial.run_chunk)
    return real(spec, folder, k, indices, digest)


def trial_with_a_dying_worker(out: str, executor: str) -> None:
    """Run a small trial into ``out`` on ``executor`` with :func:`dying_chunk` (in a fresh
    process: a test's own worker process is not forked or killed)."""
    import json

    from fluidrod.apps import trial

    trial.REAL_RUN_CHUNK = trial.run_chunk  # type: ignore[attr-defined]
    trial.run_chunk = dying_chunk
    spec = trial.TrialSpec(patients=6, perturbations=5, seed=4)
    summary = trial.run_trial(spec, out, executor=executor, workers=2, chunk_size=2, progress=False)
    print(json.dumps({"digest": summary["digest"], "retried": summary["retried_chunks"]}))
