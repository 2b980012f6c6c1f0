"""Graphviz export of a diagram: ``.dot`` always, ``.svg`` when graphviz's ``dot`` is installed."""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

from ..fileio import write_bytes_atomic, write_text_atomic

#: Drake's graphviz names systems by their process-wide ids (``s28``, ``_42``,
#: ``cluster42diagram``): they depend on what else the process built.
_SYSTEM_ID = re.compile(r"(?<![A-Za-z0-9])(clusters|cluster|s|_)(\d+)")


def stable_graphviz(text: str) -> str:
    """The same graph with system ids renumbered by first appearance and each run of edges sorted.

    Drake's ids count every system the process has made, and its edge order can
    differ between processes; neither carries meaning, and with both fixed a
    diagram exports to the same bytes in every run.
    """
    ids: dict[str, str] = {}

    def renumber(m: re.Match) -> str:
        return m.group(1) + ids.setdefault(m.group(2), str(len(ids) + 1))

    lines = [_SYSTEM_ID.sub(renumber, line) for line in text.splitlines()]
    out, edges = [], []
    for line in lines + [""]:
        if "->" in line:
            edges.append(line)
            continue
        out += sorted(edges)
        edges = []
        out.append(line)
    return "\n".join(out[:-1]) + ("\n" if text.endswith("\n") else "")


def export_graphviz(diagram, out_stem: str | Path, max_depth: int = 2) -> dict:
    """Write ``<stem>.dot`` and, when graphviz's ``dot`` is on the PATH, ``<stem>.svg``.

    Returns
    -------
    dict
        ``{"dot": path, "svg": path or None, "note": str}``.

    Examples
    --------
    >>> import arm_drake as ad
    >>> cd = ad.build_for(ad.default_scenario(), "sf", "linear", source="eq15")
    >>> info = ad.export_graphviz(cd.diagram, "out/state_feedback_linear")
    >>> info["dot"].name
    'state_feedback_linear.dot'
    """
    out_stem = Path(out_stem)
    text = stable_graphviz(diagram.GetGraphvizString(max_depth=max_depth))
    dot_path = write_text_atomic(out_stem.with_suffix(".dot"), text)
    exe = shutil.which("dot")
    if exe is None:
        return {"dot": dot_path, "svg": None, "note": "graphviz 'dot' not on PATH: wrote .dot only (apt-get install graphviz for .svg)"}
    r = subprocess.run([exe, "-Tsvg"], input=text.encode(), capture_output=True, timeout=60)
    if r.returncode != 0:
        return {"dot": dot_path, "svg": None, "note": f"dot failed: {r.stderr.decode(errors='replace').strip()}"}
    svg_path = write_bytes_atomic(out_stem.with_suffix(".svg"), r.stdout)
    return {"dot": dot_path, "svg": svg_path, "note": ""}
