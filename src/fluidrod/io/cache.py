"""A folder of JSON files as a cache of results by key (the test-cylinder FEM's, say).

:func:`fluidrod.calibration.fem.calibrate` takes any mapping as its ``cache``; this one
keeps each entry as ``<prefix>-<key>.json`` in a folder, written atomically with every
float to 17 significant digits (read back bit for bit), so that a later run, or another
process, finds it.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterator, MutableMapping
from pathlib import Path

from fluidrod.errors import InputError, OutputError
from fluidrod.io.tables import write_json

__all__ = ["JsonCache"]


class JsonCache(MutableMapping[str, dict]):
    """Entries ``<prefix>-<key>.json`` in ``folder`` (made on the first write)."""

    def __init__(self, folder: str | os.PathLike, prefix: str = "calibration") -> None:
        self.folder = Path(folder)
        self.prefix = prefix
        if self.folder.exists() and not self.folder.is_dir():
            raise OutputError(f"cache {self.folder}: exists and is not a folder")

    def _path(self, key: str) -> Path:
        return self.folder / f"{self.prefix}-{key}.json"

    def __getitem__(self, key: str) -> dict:
        path = self._path(key)
        if not path.is_file():
            raise KeyError(key)
        try:
            return json.loads(path.read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            raise InputError(f"cache entry {path}: not readable JSON ({exc}); delete it") from exc

    def __contains__(self, key: object) -> bool:
        return isinstance(key, str) and self._path(key).is_file()

    def __setitem__(self, key: str, value: dict) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        write_json(self._path(key), value, digits=17)

    def __delitem__(self, key: str) -> None:
        try:
            self._path(key).unlink()
        except FileNotFoundError:
            raise KeyError(key) from None

    def __iter__(self) -> Iterator[str]:
        start = len(self.prefix) + 1
        return iter(sorted(p.stem[start:] for p in self.folder.glob(f"{self.prefix}-*.json")))

    def __len__(self) -> int:
        return sum(1 for _ in self)
