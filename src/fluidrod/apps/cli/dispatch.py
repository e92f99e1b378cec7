"""The ``fluidrod`` command line.

Exit codes: 0 success, 2 a user error (bad input, invalid design, unreachable target:
one line on stderr, no traceback), 1 an unexpected failure."""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
import threading
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from fluidrod._version import __version__
from fluidrod.apps.cli import (
    calibrate,
    cochlea,
    compare,
    contact,
    design,
    designs,
    export,
    insert,
    report,
    reproduce,
    scale,
    schedule,
    shape,
    show,
    synthesize,
    template,
    trial,
)
from fluidrod.apps.cli._common import check_outputs
from fluidrod.errors import FluidrodError, OutputError

__all__ = ["build_parser", "main"]

#: The sub-commands in the order of ``fluidrod --help``: each a module with
#: ``add_args(sub)`` and ``run(args)``.
COMMANDS = (
    designs,
    show,
    shape,
    scale,
    cochlea,
    design,
    synthesize,
    insert,
    schedule,
    report,
    contact,
    trial,
    reproduce,
    template,
    compare,
    export,
    calibrate,
)


# --------------------------------------------------------------------------- parser
class _Parser(argparse.ArgumentParser):
    """argparse without guessed options (no abbreviations: ``--out`` is never read as
    ``--outer``) and with usage errors on one line plus a hint to ``--help``. Subparsers
    are of the same class."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs["allow_abbrev"] = False
        super().__init__(*args, **kwargs)

    def error(self, message: str) -> NoReturn:
        text = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {text} (see '{self.prog} --help')\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="fluidrod",
        description="Fluid-mechanical compliant bending actuators: shape, synthesis, scaling "
        "and insertion planning of cochlear-implant electrode carriers "
        "(Zentner, Griebel, Hügl, Mech. Mach. Theory 142 (2019) 103590).",
        epilog="Quantities take units: '6bar', '0.826 MPa', '126 mm'. DESIGN is a built-in "
        "name (see 'fluidrod designs') or a TOML design file.",
    )
    parser.add_argument("--version", action="version", version=f"fluidrod {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log details to stderr")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True

    for command in COMMANDS:
        command.add_args(sub)
    _show_defaults(parser)
    return parser


def _show_defaults(parser: argparse.ArgumentParser) -> None:
    """Every option's default in its help (``(default: 10)``), where it has one that a
    user could type and the help does not already say it; sub-commands too."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for subparser in action.choices.values():
                _show_defaults(subparser)
            continue
        default = action.default
        if (
            not action.option_strings
            or default in (None, False, True, argparse.SUPPRESS)
            or isinstance(action, (argparse._HelpAction, argparse._VersionAction))
            or "default" in (action.help or "")
        ):
            continue
        text = f"(default: {default})".replace("%", "%%")
        action.help = f"{action.help} {text}" if action.help else text


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code.

    0 success; 2 a user error, a file that cannot be written or an argument argparse
    refuses (one line on stderr); 130 interrupted (Ctrl-C), 143 terminated (SIGTERM);
    1 an unexpected failure (with its traceback).
    """
    from fluidrod.io.outputs import clear_signal

    clear_signal()
    previous = _on_sigterm()
    hook, sys.unraisablehook = sys.unraisablehook, _unraisable
    try:
        return _run(argv)
    except KeyboardInterrupt:  # before the command started (building the parser, ...)
        _error("interrupted")
        return 130
    except _Terminated:
        _error("interrupted")
        return 143
    finally:
        sys.unraisablehook = hook
        _restore_sigterm(previous)
        clear_signal()  # (this run's signal is this run's: not the next call's in-process)


def _run(argv: Sequence[str] | None) -> int:
    """:func:`main` within its SIGTERM handling."""
    _plain_streams()
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse: 2 on usage errors, 0 on --help
        return int(exc.code or 0)
    logging.basicConfig(
        level=logging.INFO if args.verbose else logging.WARNING,
        format="%(levelname)s %(name)s: %(message)s",
    )
    backend = _check_backend()
    if backend is not None:
        _error(backend)
        return 2
    from fluidrod.io.outputs import recorded_command

    command = ["fluidrod", *(sys.argv[1:] if argv is None else argv)]
    try:
        with warnings.catch_warnings(), recorded_command(command):
            # numpy's RuntimeWarnings (overflow in a trial step, ...) are not for users
            warnings.simplefilter("ignore", RuntimeWarning)
            check_outputs(args)
            code = int(args.func(args) or 0)
            _flush_stdout()
            from fluidrod.io.outputs import pending_signal

            pending = pending_signal()  # a signal whose exception was swallowed
            if pending is not None:
                raise pending
            return code
    except BrokenPipeError:  # the reader of stdout went away (e.g. `| head`): not an error
        _silence_stdout()
        return 0
    except FluidrodError as exc:
        _error(str(exc))
        return 2
    except OSError as exc:  # reading an input: permissions, a folder for a file, ...
        where = exc.filename if exc.filename is not None else "stdout"
        _error(f"{where}: {exc.strerror or exc}")
        return 2
    except KeyboardInterrupt:
        _error(_interrupted(args))
        return 130
    except _Terminated:
        _error(_interrupted(args))
        return 143


def _check_backend() -> str | None:
    """A message if ``MPLBACKEND`` names no matplotlib backend (checked only when set)."""
    name = os.environ.get("MPLBACKEND")
    if not name:
        return None
    try:
        import matplotlib  # noqa: F401  (reads and checks MPLBACKEND)
    except ValueError:
        return (
            f"MPLBACKEND={name!r} is not a matplotlib backend; unset it or use e.g. MPLBACKEND=Agg"
        )
    return None


class _Terminated(BaseException):
    """Raised by the SIGTERM handler, so that a terminated run unwinds (and removes its
    temporary files) like an interrupted one."""


def _raise_terminated(signum: int, frame: object) -> None:
    from fluidrod.io.outputs import note_signal

    note_signal(_Terminated)
    raise _Terminated


def _raise_interrupted(signum: int, frame: object) -> None:
    """Ctrl-C: KeyboardInterrupt as Python's own handler raises it, recorded so that it
    is raised again should the interpreter swallow it (in a weakref callback, say)."""
    from fluidrod.io.outputs import note_signal

    note_signal(KeyboardInterrupt)
    raise KeyboardInterrupt


def _on_sigterm() -> object:
    """Install the SIGTERM and SIGINT handlers (main thread only); the previous ones."""
    if threading.current_thread() is not threading.main_thread():
        return None
    previous = signal.signal(signal.SIGTERM, _raise_terminated)
    interrupt = signal.getsignal(signal.SIGINT)
    if interrupt is signal.default_int_handler:
        signal.signal(signal.SIGINT, _raise_interrupted)
    return previous, interrupt


def _restore_sigterm(previous: object) -> None:
    if isinstance(previous, tuple):
        term, interrupt = previous
        signal.signal(signal.SIGTERM, term)
        signal.signal(signal.SIGINT, interrupt)


def _unraisable(unraisable: object) -> None:
    """The interpreter's report of an exception it could not raise (in a weakref
    callback, a finaliser): an interrupt there is not a failure to report (it is raised
    again before the next file is written), anything else is as usual."""
    if isinstance(getattr(unraisable, "exc_value", None), (KeyboardInterrupt, _Terminated)):
        return
    sys.__unraisablehook__(unraisable)  # type: ignore[arg-type]


def _interrupted(args: argparse.Namespace) -> str:
    for name in ("out", "csv", "plot", "animate"):
        target = getattr(args, name, None)
        if target:
            if Path(target).suffix:
                return f"interrupted; {target} was not written"
            return f"interrupted; {target} is incomplete"
    return "interrupted"


def _error(message: str) -> None:
    text = " ".join(message.split("\n")).strip()
    try:
        sys.stderr.write(f"fluidrod: error: {text}\n")
        sys.stderr.flush()
    except (OSError, ValueError, AttributeError):
        pass


def _flush_stdout() -> None:
    """Flush stdout now, so that a full or closed stdout is an error of this run."""
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        _silence_stdout()
        raise OutputError(f"stdout: cannot write ({exc.strerror or exc})") from None


def _silence_stdout() -> None:
    # what could not be written stays in the buffer; drop it, so that Python's own flush
    # at exit does not print a second error
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


class _ClosedStream:
    """Stands in for a stdout that was closed before fluidrod started."""

    encoding = "utf-8"

    def write(self, text: str) -> int:
        raise OutputError("stdout: cannot write (it is closed)")

    def flush(self) -> None:
        return None


_ASCII = {
    "—": "-",
    "–": "-",
    "−": "-",
    "°": " deg",
    "µ": "u",
    "≤": "<=",
    "≥": ">=",
    "×": "x",
    "±": "+/-",
    "²": "^2",
    "³": "^3",
    "⁴": "^4",
    "·": "*",
    "→": "->",
    "≈": "~",
    "√": "sqrt",
    "’": "'",
    "ü": "ue",
    "é": "e",
}


def _ascii_fallback(exc: UnicodeError) -> tuple[str, int]:
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    text = exc.object[exc.start : exc.end]
    return "".join(_ASCII.get(c, "?") for c in text), exc.end


def _plain_streams() -> None:
    """A terminal that cannot show a character gets a plain one ('-' for '—'), and a
    closed stdout an error when written to."""
    import codecs

    try:
        codecs.lookup_error("fluidrod-plain")
    except LookupError:
        codecs.register_error("fluidrod-plain", _ascii_fallback)
    if sys.stdout is None:
        sys.stdout = _ClosedStream()
    for stream in (sys.stdout, sys.stderr):
        reconfigure = getattr(stream, "reconfigure", None)
        if reconfigure is not None:
            try:
                reconfigure(errors="fluidrod-plain")
            except (ValueError, OSError):
                pass
