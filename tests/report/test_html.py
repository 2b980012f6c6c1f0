"""report.html: the report as one self-contained page, checked in headless Chromium (installed by .ci/run)."""

import base64
import re

import pytest

from arm_drake.errors import OutputError
from arm_drake.report.html import markdown_to_html

#: Appended to a copy of the page under test: each image's decoded width into the title, for --dump-dom.
PROBE = ("<script>document.title = JSON.stringify(Array.from(document.images, "
         "i => i.complete ? i.naturalWidth : -1));</script>")


def _image_widths(chromium, page, tmp_path):
    probe = tmp_path / f"probe_{page.stem}.html"
    probe.write_text(page.read_text(encoding="utf-8").replace("</body>", PROBE + "</body>"), encoding="utf-8")
    dom = chromium.run(tmp_path / f"{page.stem}.profile", "--dump-dom", f"file://{probe}").stdout
    title = re.search(r"<title>(.*?)</title>", dom, re.S)
    assert title, dom[:500]
    import json

    return json.loads(title.group(1))


def test_report_html_is_self_contained_with_every_figure_inline(reproduced):
    page = (reproduced / "report.html").read_text(encoding="utf-8")
    md = (reproduced / "report.md").read_text(encoding="utf-8")
    assert page.startswith("<!DOCTYPE html>") and '<meta name="generator" content="arm-drake">' in page
    # nothing from elsewhere: no script, no stylesheet link, every image a data: URI of a real PNG
    assert "<script" not in page and "<link" not in page and "@import" not in page
    sources = re.findall(r'<img\b[^>]*\bsrc="([^"]+)"', page)
    assert len(sources) == len(re.findall(r"!\[[^\]]*\]\([^)]+\.png\)", md)) >= 9
    for src in sources:
        assert src.startswith("data:image/png;base64,")
        assert base64.b64decode(src.split(",", 1)[1])[:8] == b"\x89PNG\r\n\x1a\n"
    assert "<h2>Bottom line: the report's design on a real arm</h2>" in page and "<table>" in page


def test_report_html_renders_in_chromium_with_its_figures_visible(reproduced, tmp_path, chromium):
    page = reproduced / "report.html"
    widths = _image_widths(chromium, page, tmp_path)
    assert len(widths) >= 9 and all(w > 100 for w in widths), widths  # each figure decoded, at its size
    console = chromium.render(page, tmp_path / "report.png", window="1200,9000")
    assert console == [] or not any("Error" in ln for ln in console), console
    import matplotlib.image

    img = matplotlib.image.imread(tmp_path / "report.png")[..., :3]
    # the figures' coloured lines and bands: text and tables are grey, the page white
    coloured = (img.max(axis=2) - img.min(axis=2)) > 0.3
    assert coloured.mean() > 0.003, coloured.mean()


def test_the_browser_check_would_see_a_broken_figure(tmp_path, chromium):
    # the same probe on a page whose image does not decode: it must report it, or the test above proves nothing
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><head><title>x</title></head><body>'
                    '<img src="data:image/png;base64,iVBORw0KGgoAAAAA"></body></html>', encoding="utf-8")
    assert _image_widths(chromium, page, tmp_path) == [0]


def test_a_missing_or_foreign_figure_is_refused(tmp_path):
    (tmp_path / "a.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    assert "data:image/png;base64," in markdown_to_html("![a](a.png)", tmp_path, "t")
    with pytest.raises(OutputError, match=r"the figure 'b.png' the report links is not a PNG file of"):
        markdown_to_html("![b](b.png)", tmp_path, "t")
    (tmp_path.parent / "outside.png").write_bytes(b"\x89PNG\r\n\x1a\n")
    with pytest.raises(OutputError, match=r"the figure '../outside.png' is outside the report's folder"):
        markdown_to_html("![o](../outside.png)", tmp_path, "t")


def test_raw_html_in_the_report_is_text_not_markup(tmp_path):
    # a scenario's name or a reason is the user's text: it must not become a script or a tag of the page
    page = markdown_to_html("# x <script>alert(1)</script>\n\nOvershoot <= 5 % and `a < b`\n\n<div>hi</div>",
                            tmp_path, "t")
    body = page.split("<body>", 1)[1]
    assert "<script" not in body and "<div" not in body
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in body and "&lt;div&gt;hi&lt;/div&gt;" in body
    assert "Overshoot &lt;= 5 %" in body and "<code>a &lt; b</code>" in body
