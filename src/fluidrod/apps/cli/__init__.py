"""The command line: ``fluidrod COMMAND``, one module a command (``add_args(sub)`` to
declare its options, ``run(args)`` to run it) and :mod:`.main` to parse and dispatch."""

from fluidrod.apps.cli.dispatch import build_parser, main

__all__ = ["build_parser", "main"]
