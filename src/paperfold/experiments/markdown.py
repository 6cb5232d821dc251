"""The reports' markdown tables and their files: :func:`table_lines` builds a table (its head, the separator, its
rows), :func:`write_md_csv` writes a table's markdown and its csv with one provenance convention.

Provenance: where a report has a record (code version, config, inputs), its markdown ends with
``<!-- provenance: {...} -->`` holding a few of its keys and the csv's sidecar (:func:`paperfold.provenance.
write_sidecar`) holds all of it; the markdown and the csv share a stem, so the csv's sidecar is the only one. A
report without a record writes the two files alone.

The module imports nothing of the package but :mod:`paperfold.provenance`, so a stage that writes a table adds
little to its code version.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import pandas as pd

from paperfold.provenance import atomic_path, atomic_write_text, dumps, write_sidecar

__all__ = ["PROVENANCE_INLINE", "cell", "table_lines", "write_md_csv"]

#: the keys of a report's provenance its markdown's closing line states
PROVENANCE_INLINE = ("code_version", "config_digest")


def cell(v, fmt: str = "{:.3g}") -> str:
    """A table cell: ``v`` formatted by ``fmt``, or ``N/A`` for a missing (``None``) or non-finite float value."""
    return "N/A" if v is None or (isinstance(v, float) and not math.isfinite(v)) else fmt.format(v)


def table_lines(head: str, rows: Iterable[str]) -> list[str]:
    """A markdown table's lines: ``head`` (``| a | b |``), the separator of as many columns, then ``rows``."""
    return [head, "|" + "---|" * (head.count("|") - 1), *rows]


def write_md_csv(df: pd.DataFrame, md_path, csv_path, text: str, provenance: dict | None = None,
                 inline: tuple[str, ...] = PROVENANCE_INLINE, float_format: str | None = None) -> None:
    """``df`` as ``csv_path`` (no index; ``float_format`` as pandas takes it) and ``text`` as ``md_path``, each
    written atomically; where there is a ``provenance``, its keys ``inline`` (those it has) go into the markdown's
    closing line and the whole of it into the csv's sidecar (module docstring)."""
    with atomic_path(csv_path) as tmp:
        df.to_csv(tmp, index=False, float_format=float_format)
    if provenance:
        keep = {k: provenance[k] for k in inline if k in provenance}
        text += f"\n<!-- provenance: {dumps(keep)} -->\n"
    atomic_write_text(md_path, text)
    if provenance:
        write_sidecar(csv_path, provenance)
