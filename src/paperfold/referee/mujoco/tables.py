"""Writing the 3D referee's tables: a markdown table and its csv, each atomically, with their provenance."""

from __future__ import annotations

__all__ = ["write_md_csv"]


def write_md_csv(df, md_path, csv_path, text: str, provenance: dict | None = None) -> None:
    """``df`` as ``csv_path`` and ``text`` as ``md_path``, each written atomically; ``provenance``'s code version
    and config digest go into the markdown's closing line, the whole of it into the csv's sidecar
    (:func:`paperfold.provenance.write_sidecar`)."""
    from paperfold.provenance import atomic_path, atomic_write_text, dumps, write_sidecar

    with atomic_path(csv_path) as tmp:
        df.to_csv(tmp, index=False)
    if provenance:
        keep = {k: provenance[k] for k in ("code_version", "config_digest") if k in provenance}
        text += f"\n<!-- provenance: {dumps(keep)} -->\n"
    atomic_write_text(md_path, text)
    if provenance:
        write_sidecar(csv_path, provenance)
