"""``report.html`` beside ``report.md``: the same report as one self-contained page.

The Markdown goes through Python-Markdown (with its ``tables`` extension); each figure the report links
(``![name](file.png)``, a file of the report's folder) is inlined as a ``data:`` URI, so the page needs no
network and no other file: it can be mailed or attached as it is. No script runs in it.
"""

from __future__ import annotations

import base64
import html
import re
from pathlib import Path

from ..errors import OutputError

#: The page's look: readable tables and figures that fit the window, nothing fetched.
STYLE = """
body { font-family: system-ui, sans-serif; max-width: 72rem; margin: 2rem auto; padding: 0 1rem; line-height: 1.45;
       color: #1b1b1b; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.9rem; }
th, td { border: 1px solid #c8c8c8; padding: 0.25rem 0.5rem; text-align: left; vertical-align: top; }
th { background: #f0f0f0; }
img { max-width: 100%; height: auto; display: block; margin: 0.8rem 0; }
code { background: #f4f4f4; padding: 0 0.2rem; }
"""


def _inline_images(body: str, folder: Path) -> str:
    def inline(match):
        src = html.unescape(match.group(2))
        path = (folder / src).resolve()
        if not path.is_relative_to(folder.resolve()):
            raise OutputError(f"report.html: the figure {src!r} is outside the report's folder")
        if not path.is_file() or path.suffix.lower() != ".png":
            raise OutputError(f"report.html: the figure {src!r} the report links is not a PNG file of {folder}")
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f'{match.group(1)}"data:image/png;base64,{data}"'

    return re.sub(r'(<img\b[^>]*?\bsrc=)"([^"]+)"', inline, body)


def markdown_to_html(text: str, folder, title: str) -> str:
    """A self-contained HTML page of the Markdown ``text``, its PNG figures (relative to ``folder``) inline.

    Parameters
    ----------
    text : str
        The report's Markdown.
    folder : path-like
        Where the figures the Markdown links are.
    title : str
        The page's title.

    Raises
    ------
    OutputError
        When a linked figure is missing, not a PNG, or outside ``folder``.
    """
    import markdown

    md = markdown.Markdown(extensions=["tables"], output_format="html")
    # raw HTML in the text (a scenario's name, say) is shown as text, never passed through: the page stays
    # without a script whatever the configuration holds
    md.preprocessors.deregister("html_block")
    md.inlinePatterns.deregister("html")
    body = md.convert(text)
    body = _inline_images(body, Path(folder))
    return ("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
            "<meta name=\"generator\" content=\"arm-drake\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n{body}\n</body>\n</html>\n")


__all__ = ["markdown_to_html"]
