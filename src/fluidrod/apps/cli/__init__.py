"""The command line: ``fluidrod COMMAND``, one module a command (``add_args(sub)`` to
declare its options, ``run(args)`` to run it) and :mod:`.dispatch` to parse and dispatch.

Importing the commands takes a while (NumPy, SciPy, the model); a Ctrl-C or SIGTERM
meanwhile ends the program with one line and exit code 130 or 143, as it does later
(:func:`fluidrod.apps.cli.dispatch.main`), not with a traceback: the handlers are
installed first and the previous ones restored once the commands are imported.
"""

import signal as _signal
import sys as _sys
import threading as _threading


def _interrupted_while_starting(signum: int, frame: object) -> None:
    _sys.stderr.write("fluidrod: error: interrupted\n")
    raise SystemExit(130 if signum == _signal.SIGINT else 143)


_previous = {}
if _threading.current_thread() is _threading.main_thread():
    for _signum in (_signal.SIGINT, _signal.SIGTERM):
        _previous[_signum] = _signal.signal(_signum, _interrupted_while_starting)
try:
    from fluidrod.apps.cli.dispatch import build_parser, main
finally:
    for _signum, _handler in _previous.items():
        _signal.signal(_signum, _handler)

__all__ = ["build_parser", "main"]
