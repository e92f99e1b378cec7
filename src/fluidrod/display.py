"""Display helpers for notebooks: pandas frames and small HTML tables of results.

Beside the input contract at the ground of the package: the model's results show
themselves with these (``to_frame``, ``_repr_html_``) without reaching up for the file
layer. pandas is optional (``pip install 'fluidrod[frames]'``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

from fluidrod.errors import InputError

__all__ = ["data_frame", "html_table"]


def data_frame(
    header: Sequence[str],
    rows: Iterable[Sequence[object]] | None = None,
    columns: dict | None = None,
) -> Any:
    """A pandas DataFrame of ``rows`` under ``header``, or of the ``columns`` (name ->
    values); pandas is an optional dependency: ``pip install 'fluidrod[frames]'``."""
    try:
        import pandas
    except ImportError:
        raise InputError(
            "to_frame needs pandas, an optional dependency: pip install 'fluidrod[frames]'"
        ) from None
    if columns is not None:
        return pandas.DataFrame({name: columns[name] for name in header})
    return pandas.DataFrame(list(rows or []), columns=list(header))


def html_table(header: Sequence[str], rows: Iterable[Sequence[object]], caption: str = "") -> str:
    """A small HTML table (for notebooks' ``_repr_html_``); floats to 4 significant
    digits, None as an empty cell."""
    import html

    def cell(v: object) -> str:
        if v is None:
            return ""
        if isinstance(v, float):
            return f"{v:.4g}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in r) + "</tr>" for r in rows)
    title = f"<caption>{html.escape(caption)}</caption>" if caption else ""
    return f"<table>{title}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
