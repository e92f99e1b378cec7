"""DXF drawings in millimetres (ezdxf, the ``cad`` extra), written atomically."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from fluidrod.errors import InputError
from fluidrod.io.outputs import atomic_write

__all__ = ["new_drawing", "save_drawing"]


def new_drawing() -> tuple[Any, Any]:
    """A new DXF document in mm and its model space."""
    try:
        import ezdxf
    except ImportError:
        raise InputError("DXF output needs ezdxf: pip install 'fluidrod[cad]'") from None
    doc = ezdxf.new("R2010")
    doc.units = ezdxf.units.MM
    return doc, doc.modelspace()


def save_drawing(doc: Any, path: Path) -> Path:
    """Save atomically (:func:`fluidrod.io.outputs.atomic_write`)."""
    return atomic_write(path, lambda tmp: doc.saveas(tmp))
