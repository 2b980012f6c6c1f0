"""Graphviz export of a diagram: ``.dot`` always, ``.svg`` when graphviz's ``dot`` is installed."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from ..fileio import write_bytes_atomic, write_text_atomic


def export_graphviz(diagram, out_stem: str | Path, max_depth: int = 2) -> dict:
    """Write ``<stem>.dot`` and, when graphviz's ``dot`` is on the PATH, ``<stem>.svg``.

    Returns
    -------
    dict
        ``{"dot": path, "svg": path or None, "note": str}``.
    """
    out_stem = Path(out_stem)
    text = diagram.GetGraphvizString(max_depth=max_depth)
    dot_path = write_text_atomic(out_stem.with_suffix(".dot"), text)
    exe = shutil.which("dot")
    if exe is None:
        return {"dot": dot_path, "svg": None, "note": "graphviz 'dot' not on PATH: wrote .dot only (apt-get install graphviz for .svg)"}
    r = subprocess.run([exe, "-Tsvg"], input=text.encode(), capture_output=True, timeout=60)
    if r.returncode != 0:
        return {"dot": dot_path, "svg": None, "note": f"dot failed: {r.stderr.decode(errors='replace').strip()}"}
    svg_path = write_bytes_atomic(out_stem.with_suffix(".svg"), r.stdout)
    return {"dot": dot_path, "svg": svg_path, "note": ""}
