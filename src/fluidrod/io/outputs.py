"""Output files written safely: one helper for every file fluidrod writes.

:func:`atomic_write` writes through a temporary file with a unique name in the target's
folder, flushed and fsynced, then renamed over the target, so that a crash, an
interrupt or a full disk never leaves half a file where a good one stood, and two runs
writing the same file never share a temporary one. The file's mode follows the umask.
A symbolic link is followed (its target is replaced); a device, a folder or any other
file that is not a regular file is never replaced. Every operating-system error becomes
an :class:`~fluidrod.errors.OutputError` that names the path.

Folders of several files (reports, exports, templates) end with a ``manifest.json``
written last (:func:`write_manifest`): a folder without one is visibly incomplete.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import sys
import tempfile
from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from pathlib import Path

from fluidrod.errors import OutputError

__all__ = [
    "atomic_write",
    "check_output",
    "command_line_inputs",
    "ensure_folder",
    "provenance",
    "recorded_command",
    "write_manifest",
]

Writer = Callable[[Path], None]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _describe(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def ensure_folder(folder: str | os.PathLike) -> Path:
    """Create ``folder`` (and its parents) if needed; an error names it."""
    path = Path(folder)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(f"{path}: exists and is not a folder") from None
    except OSError as exc:
        raise OutputError(f"{path}: cannot create the folder ({_describe(exc)})") from None
    if not path.is_dir():
        raise OutputError(f"{path}: exists and is not a folder")
    return path


def _target(path: str | os.PathLike) -> Path:
    """The file to replace: a symbolic link's target; refused if not a regular file."""
    given = Path(path)
    if str(given) in ("", ".") or given.name in ("", ".", ".."):
        raise OutputError(f"{given}: not a file name")
    target = Path(os.path.realpath(given)) if given.is_symlink() else given
    try:
        mode = os.stat(target).st_mode
    except FileNotFoundError:
        mode = None
    except OSError as exc:
        raise OutputError(f"{given}: cannot write ({_describe(exc)})") from None
    if mode is not None and not stat.S_ISREG(mode):
        what = "a folder" if stat.S_ISDIR(mode) else "not a regular file"
        raise OutputError(f"{given}: is {what}; fluidrod replaces regular files only")
    return target


def check_output(path: str | os.PathLike | None, suffixes: tuple[str, ...] = ()) -> None:
    """Check before the work that ``path`` can be an output file: not a folder or a
    device, with one of ``suffixes`` (lower case, e.g. ``(".png", ".svg")``) if given.
    ``None`` passes."""
    if path is None:
        return
    target = _target(path)
    if suffixes and target.suffix.lower() not in suffixes:
        raise OutputError(
            f"{path}: unknown format {target.suffix or '(none)'!r}; use " + ", ".join(suffixes)
        )


#: The exception of a signal that was received but may have been swallowed (Python
#: ignores an exception raised while it runs a weakref callback or a finaliser): raised
#: again before the next file is written, so that an interrupted run stops there.
_pending_signal: list[type[BaseException]] = []


def note_signal(exception: type[BaseException]) -> None:
    """Record that a signal arrived, its handler raising ``exception``."""
    _pending_signal[:] = [exception]


def pending_signal() -> type[BaseException] | None:
    """The exception of a signal received since :func:`clear_signal`, if any."""
    return _pending_signal[0] if _pending_signal else None


def clear_signal() -> None:
    _pending_signal.clear()


def atomic_write(
    path: str | os.PathLike, content: str | bytes | Writer, *, make_folder: bool = True
) -> Path:
    """Write ``content`` to ``path`` atomically and return the path written.

    Parameters
    ----------
    path
        The target file. Its folder is created if missing (``make_folder``; else it
        must exist).
    content
        Text (written as UTF-8), bytes, or a function that writes the file at the path
        it is given (a temporary path with the target's suffix, e.g. for a library that
        chooses the format by the file name).

    Raises
    ------
    OutputError
        The path cannot be written (missing permission, a non-regular file, a name too
        long, a full disk, ...): the message names it. Nothing is left behind.
    """
    pending = pending_signal()
    if pending is not None:  # an interrupt the interpreter swallowed: stop here
        raise pending
    target = _target(path)
    if make_folder:
        ensure_folder(target.parent)
    elif not target.parent.is_dir():
        what = "is not a folder" if target.parent.exists() else "does not exist"
        raise OutputError(f"{path}: cannot write, the folder {target.parent} {what}")
    try:
        fd, tmp_name = tempfile.mkstemp(
            prefix=f".{target.name[:100]}.", suffix=".tmp" + target.suffix, dir=target.parent
        )
    except OSError as exc:
        raise OutputError(f"{path}: cannot write ({_describe(exc)})") from None
    tmp = Path(tmp_name)
    try:
        if callable(content):
            os.close(fd)
            content(tmp)
            with open(tmp, "rb+") as handle:
                handle.flush()
                os.fsync(handle.fileno())
        else:
            data = content.encode("utf-8") if isinstance(content, str) else bytes(content)
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, target)
    except OSError as exc:
        _remove(tmp)
        raise OutputError(f"{path}: cannot write ({_describe(exc)})") from None
    except BaseException:
        _remove(tmp)
        raise
    return Path(path)


def _remove(tmp: Path) -> None:
    try:
        tmp.unlink()
    except OSError:
        pass


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


#: the command being run (set by the command line, :func:`recorded_command`); None in
#: the Python API, where the record names ``sys.argv`` (the script or the kernel)
_COMMAND: list[str] | None = None


@contextmanager
def recorded_command(command: list[str]) -> Iterator[None]:
    """Within the block, outputs record ``command`` as what made them (the command line
    sets it to ``["fluidrod", *argv]``)."""
    global _COMMAND
    before, _COMMAND = _COMMAND, list(command)
    try:
        yield
    finally:
        _COMMAND = before


def _command() -> list[str]:
    if _COMMAND is not None:
        return list(_COMMAND)
    return [Path(sys.argv[0]).name, *sys.argv[1:]] if sys.argv else []


#: options whose value is a file fluidrod writes, not an input
OUTPUT_OPTIONS = ("--out", "--csv", "--plot", "--animate")


def command_line_inputs(argv: Iterable[str] | None = None) -> list[str]:
    """The input files named on the command line (``sys.argv[1:]`` by default): every
    argument, or the value of an ``--option=value`` argument, that names an existing
    regular file, except the values of the output options (:data:`OUTPUT_OPTIONS`)."""
    tokens = _command()[1:] if argv is None else list(argv)
    found: list[str] = []
    for i, token in enumerate(tokens):
        candidate = token
        if token.startswith("--") and "=" in token:
            option, candidate = token.split("=", 1)
            if option in OUTPUT_OPTIONS:
                continue
        if (i > 0 and tokens[i - 1] in OUTPUT_OPTIONS) or candidate.startswith("-"):
            continue
        try:
            if candidate and Path(candidate).is_file() and candidate not in found:
                found.append(candidate)
        except (OSError, ValueError):
            continue
    return found


def provenance(inputs: Iterable[str | os.PathLike] | None = None) -> dict:
    """What made an output: fluidrod's version, the command (the command line's, or
    ``sys.argv`` in the Python API), the inputs' SHA-256 (the given files; by default the files named on the command line,
    :func:`command_line_inputs`) and the key dependencies' versions (JSON-ready)."""
    from importlib import metadata

    from fluidrod._version import __version__

    versions = {}
    for name in ("numpy", "scipy", "matplotlib", "pint"):
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    hashes = {}
    for item in command_line_inputs() if inputs is None else inputs:
        p = Path(item)
        if p.is_file():
            hashes[str(item)] = _sha256(p)
    return {
        "fluidrod": __version__,
        "command": _command(),
        "python": sys.version.split()[0],
        "dependencies": versions,
        "inputs_sha256": hashes,
    }


def write_manifest(
    folder: str | os.PathLike,
    files: dict[str, str],
    *,
    inputs: Iterable[str | os.PathLike] | None = None,
    extra: dict | None = None,
    name: str = "manifest.json",
) -> Path:
    """Write ``folder/manifest.json`` (or ``name``) last: each file (relative name ->
    description) with its size and SHA-256, and the provenance (:func:`provenance`)."""
    root = Path(folder)
    listing = {}
    for file, description in files.items():
        path = root / file
        if not path.is_file():
            raise OutputError(f"{path}: missing from the output folder")
        listing[file] = {
            "description": description,
            "bytes": path.stat().st_size,
            "sha256": _sha256(path),
        }
    manifest = {**(extra or {}), "files": listing, "provenance": provenance(inputs)}
    # written last: a folder without it is incomplete
    return atomic_write(root / name, json.dumps(manifest, indent=2) + "\n")
