"""A user's part and an experiment made of it, from a --plugin module outside the package: its JSON, its
table's columns, its settings line and its figure reach ``--json``, ``report.md`` and ``report.html``, and the
terminal text, with no edit to the package."""

import json
import os
import subprocess
import sys
import textwrap

PLUGIN = textwrap.dedent('''
    """A part of the user's: the size of each design's gain, and an experiment made of it."""
    import numpy as np

    import arm_drake as ad


    def _columns(payload):
        return [("largest |K| entry", lambda d: d["gain_size"]["max_abs_K"]),
                ("largest |G| entry", lambda d: d["gain_size"]["max_abs_G"])]


    def _settings(payload):
        return [f"Gain size: the largest entries of K and G, over {len(payload['designs'])} designs."]


    def _bars(sizes, stem, title):
        # the plugin's own figure, PNG and SVG as the package's are
        from matplotlib.figure import Figure

        fig = Figure(figsize=(4, 3))
        ax = fig.add_subplot()
        ax.bar(list(sizes), list(sizes.values()))
        ax.set_title(title)
        paths = []
        for ext in ("png", "svg"):
            fig.savefig(f"{stem}.{ext}")
            paths.append(ad_path(f"{stem}.{ext}"))
        return paths


    def ad_path(p):
        from pathlib import Path
        return Path(p)


    def _figures(result, scenario, stem, draw):
        sizes = {d["name"]: d["gain_size"]["max_abs_K"] for d in result.payload["designs"]}
        draw(_bars, sizes, f"{stem}_gain_size", "largest |K| entry per design")


    ad.register_part(ad.PartView(name="gain_size", columns=_columns, settings=_settings, figures=_figures),
                     summary="the largest entries of each design's K and G")


    def run(ctx):
        cases = [ctx.sf("pole_placement"), ctx.sf("lqr")]
        designs = [{**ad.design_entry(c, ctx.model),
                    "gain_size": {"max_abs_K": float(np.abs(c.sf.K).max()), "max_abs_G": float(np.abs(c.sf.G).max())}}
                   for c in cases]
        return ad.ExperimentResult({**ad.payload_head(ctx.name, ctx.plant_kind, ctx.model), "designs": designs}, {})


    ad.register_experiment(ad.Experiment(name="gain-size", run=run, parts=("gain_size",),
                                         summary="the size of each design's gains"))
''')


def _run(args, folder):
    env = {**os.environ, "PYTHONPATH": str(folder), "MPLBACKEND": "Agg"}
    return subprocess.run([sys.executable, "-m", "arm_drake.cli", "--plugin", "gain_size_part", *args],
                          capture_output=True, text=True, env=env, cwd=folder, timeout=300)


def test_a_plugin_part_reaches_the_json_the_report_and_the_terminal(tmp_path):
    import numpy as np

    import arm_drake as ad

    (tmp_path / "gain_size_part.py").write_text(PLUGIN)
    r = _run(["experiment", "gain-size", "--json"], tmp_path)
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert out["parts"] == ["gain_size"] and [d["name"] for d in out["designs"]] == ["pole_placement", "lqr"]
    # the values are the designs' own gains, computed here independently of the plugin's run
    s = ad.default_scenario()
    model = ad.linear_model(s, "drake", "equilibrium")
    K = ad.design_controller(model, s.design).sf.K
    assert out["designs"][0]["gain_size"]["max_abs_K"] == float(np.abs(K).max())

    r = _run(["experiment", "gain-size", "--out", str(tmp_path / "out")], tmp_path)
    assert r.returncode == 0, r.stderr
    assert "largest |K| entry" in r.stdout and "Gain size: the largest entries of K and G, over 2 designs." in r.stdout
    folder = tmp_path / "out" / "gain-size"
    assert json.loads((folder / "results.json").read_text()) == out
    md = (folder / "report.md").read_text()
    assert "* Gain size: the largest entries of K and G, over 2 designs." in md
    assert "largest" in md and "![gain-size_gain_size](gain-size_gain_size.png)" in md
    assert (folder / "gain-size_gain_size.png").stat().st_size > 0 and (folder / "gain-size_gain_size.svg").exists()
    html = (folder / "report.html").read_text()
    header = html[html.index("<table>"):html.index("</thead>")]
    assert "largest" in header and header.count("<th>") == 3  # design and the part's two columns
    assert "data:image/png;base64," in html


def test_a_part_of_a_taken_name_is_refused_in_one_line():
    import pytest

    import arm_drake as ad

    with pytest.raises(ad.ConfigError, match=r"^part\.name: 'steps' is registered already; expected a new name"):
        ad.register_part(ad.PartView(name="steps"))
    with pytest.raises(ad.ConfigError, match=r"^part: expected a PartView, got str"):
        ad.register_part("steps")
    with pytest.raises(ad.ConfigError, match=r"^experiment\.parts: 'nope' is not a part; expected one of steps, "):
        ad.register_experiment(ad.Experiment(name="never", run=lambda ctx: None, parts=("nope",), summary=""))
