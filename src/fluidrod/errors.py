"""Exceptions of fluidrod.

Every error a user can cause derives from :class:`FluidrodError`; the command line
turns those into a one-line message and exit code 2, never a traceback. Messages name
the field, the value and what was expected.
"""

from __future__ import annotations

__all__ = [
    "AnatomyError",
    "DesignError",
    "FluidrodError",
    "InputError",
    "OutputError",
    "UnreachableTargetError",
]


class FluidrodError(Exception):
    """Base class of all errors a user of fluidrod can cause."""


class InputError(FluidrodError, ValueError):
    """A value, unit, file or argument is malformed."""


class DesignError(FluidrodError, ValueError):
    """A carrier design is not physically valid (e.g. the fibre outside the wall)."""


class AnatomyError(FluidrodError, ValueError):
    """Wall points or an anatomy description cannot be used."""


class UnreachableTargetError(DesignError):
    """A synthesis target cannot be reached with the given cavity, fibre and pressure."""


class OutputError(FluidrodError, OSError):
    """An output file or folder cannot be written (the message names the path)."""
