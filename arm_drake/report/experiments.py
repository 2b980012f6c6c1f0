"""An experiment's outputs: its table, its figures, its terminal text and a folder written whole.

``arm-drake experiment NAME --out DIR`` writes ``DIR/NAME/``: ``results.json``
(the ``--json`` object), ``report.md`` and ``report.html`` (the settings, the
tables and the figures) and the figures, PNG and SVG each. What each part
adds (columns or tables of its own, figures, settings lines) is its view
(:mod:`arm_drake.report.parts`); this module only iterates the views of the
parts the payload names.
"""

from __future__ import annotations

from pathlib import Path

from ..config.schema import Scenario
from ..fileio import atomic_folder, write_text_atomic
from .html import markdown_to_html
from .parts import part_views
from .tables import format_table, merge_identical_rows, to_json


def experiment_table(payload: dict) -> tuple[list, list]:
    """(headers, rows): one row per design, the columns of the parts the experiment ran, or the first table of
    a part that has tables of its own (:attr:`~arm_drake.report.parts.PartView.tables`)."""
    views = part_views(payload)
    own = next((v for v in views if v.tables is not None), None)
    if own is not None:
        _, headers, rows = own.tables(payload)[0]
        return headers, rows
    designs = payload["designs"]
    headers, rows = ["design"], [[d["name"]] for d in designs]
    if any(d.get("status") == "failed" for d in designs):  # a design whose run failed: its result is the reason
        headers.append("status")
        for row, d in zip(rows, designs):
            row.append(f"failed: {d['reason']}" if d.get("status") == "failed" else "ok")
    for view in views:
        for header, value in (view.columns(payload) if view.columns is not None else ()):
            headers.append(header)
            for row, d in zip(rows, designs):
                row.append("-" if d.get("status") == "failed" else value(d))
    return headers, rows


def experiment_figures(result, scenario: Scenario, stem_prefix: Path, *, executor=None) -> list[Path]:
    """Write the experiment's figures as ``<stem_prefix>_<figure>.png/.svg``: each part's, in the parts'
    order; returns the paths.

    ``executor`` (a process pool) draws the figures side by side, each in a worker (they are independent);
    inline by default."""
    # lazy: matplotlib, only for figures
    from . import plotting

    jobs = []  # (plotting function, args, kwargs), drawn at the end

    def draw(fn, *args, **kwargs):
        jobs.append((fn, args, kwargs))

    for view in part_views(result.payload):
        if view.figures is not None:
            view.figures(result, scenario, stem_prefix, draw)
    return plotting.render(jobs, executor)


def settings_lines(payload: dict, *, markdown: bool = True) -> list[str]:
    """What an experiment ran with, from its own JSON: the spec, then each part's settings (the disturbance,
    the noise, the torque limits); a Markdown list ending in a blank line, or plain lines."""
    out = []
    spec = payload.get("spec")
    if spec:
        out.append(f"Spec: overshoot <= {spec['max_overshoot_pct']:g} %, 2 % settling time <= "
                   f"{spec['max_settling_time_s']:g} s, on each of the 9 input-output pairs.")
    for view in part_views(payload):
        out += view.settings(payload) if view.settings is not None else []
    if not markdown:
        return out
    return [f"* {line}" for line in out] + ([""] if out else [])


def findings_lines(payload: dict) -> list[str]:
    """What the run found, each part's sentences (:attr:`~arm_drake.report.parts.PartView.findings`)."""
    return [line for v in part_views(payload) if v.findings is not None for line in v.findings(payload)]


def experiment_heading(payload: dict) -> str:
    """What the experiment's table is of: the experiment and its plant, or, for the margins, the linear loop
    they are taken on."""
    name, plant = payload["experiment"], payload["plant"]
    if "margins" in set(payload["parts"]):
        point = "the gravity-compensated equilibrium" if plant == "nonlinear" else "the scenario's operating point"
        return f"{name}: each controller that runs, linearized with the linear model at {point} ({plant} plant)"
    model = payload.get("model", {})
    used = f", designed on the {model['source']} model at {model['at']}" if "source" in model else ""
    return f"{name}, {plant} plant{used}"


def experiment_sections(payload: dict) -> list[tuple[str, list, list]]:
    """The experiment's tables as ``(caption, headers, rows)``: the tables of a part that has its own (the
    first captioned with the experiment's heading), else the designs' table (designs equal as printed merged
    into one row, ``lqr = time_varying_lqr``, said in the caption)."""
    caption = experiment_heading(payload)
    own = next((v for v in part_views(payload) if v.tables is not None), None)
    if own is not None:
        (first, headers, rows), *rest = own.tables(payload)
        return [(caption + first, headers, rows), *rest]
    headers, rows, merged = merge_identical_rows(*experiment_table(payload))
    if merged:
        caption += (f"; {merged} design{'s' if merged > 1 else ''} equal as printed to another merged into its row "
                    "(a = b)")
    return [(caption, headers, rows)]


def experiment_notes(payload: dict) -> list[tuple[str, list, list]]:
    """The parts' further tables for the terminal (:attr:`~arm_drake.report.parts.PartView.notes`)."""
    return [t for v in part_views(payload) if v.notes is not None for t in v.notes(payload)]


def experiment_text(payload: dict, width: int) -> str:
    """What ``arm-drake experiment NAME`` prints: the settings, the tables and the parts' notes, wrapped to
    ``width``."""
    import textwrap

    def fill(text):
        return textwrap.fill(text, width, subsequent_indent="  ")

    lines = [fill(line) for line in settings_lines(payload, markdown=False)]
    found = findings_lines(payload)
    if found:
        lines += ["", "Found:", *(fill(f"- {line}") for line in found), ""]
    for k, (caption, headers, rows) in enumerate(experiment_sections(payload)):
        if k:
            lines.append("")
        lines += [fill(f"{caption}:"), format_table(headers, rows)]
    for caption, headers, rows in experiment_notes(payload):
        lines += ["", fill(f"{caption}:"), format_table(headers, rows)]
    return "\n".join(lines)


def experiment_markdown(payload: dict, figures: list[Path], header: str | None = None) -> str:
    """The settings, the tables and the figures (PNG) as Markdown."""

    lines = [header or f"# arm-drake experiment {payload['experiment']} ({payload['plant']} plant)", ""]
    lines += settings_lines(payload)
    found = findings_lines(payload)
    if found:
        lines += ["## Findings", "", *(f"* {line}" for line in found), ""]
    for caption, headers, rows in experiment_sections(payload):
        lines += [f"{caption}:", "", format_table(headers, rows, markdown=True), ""]
    for f in figures:
        if f.suffix == ".png":
            lines += [f"![{f.stem}]({f.name})", ""]
    return "\n".join(lines)


def write_experiment(result, scenario: Scenario, out: Path, *, executor=None) -> Path:
    """``out/<name>/``: results.json, report.md (and the same as a self-contained report.html) and the figures,
    swapped in whole."""

    name = result.payload["experiment"]
    target = Path(out) / name
    with atomic_folder(target) as work:
        write_text_atomic(work / "results.json", to_json(result.payload) + "\n")
        figures = experiment_figures(result, scenario, work / name, executor=executor)
        text = experiment_markdown(result.payload, figures)
        write_text_atomic(work / "report.md", text)
        write_text_atomic(work / "report.html", markdown_to_html(text, work, f"arm-drake experiment {name}"))
    return target


__all__ = ["experiment_figures", "experiment_heading", "findings_lines", "experiment_markdown", "experiment_notes",
           "experiment_sections", "experiment_table", "experiment_text", "settings_lines", "write_experiment"]
