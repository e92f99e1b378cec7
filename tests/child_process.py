"""Helpers for the tests that run fluidrod in a child process."""

from __future__ import annotations

import signal


def sigint_default() -> None:
    """In the child (``preexec_fn``): SIGINT raises KeyboardInterrupt even where the
    test runs as a background job (a non-interactive shell starts those with SIGINT
    ignored, and Python then keeps it ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
