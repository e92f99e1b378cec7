"""DXF drawings in millimetres (ezdxf, the ``cad`` extra), written atomically."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .errors import InputError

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
    """Save through a temporary file and a rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.stem}.tmp.dxf")
    doc.saveas(tmp)
    tmp.replace(path)
    return path
