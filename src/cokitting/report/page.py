"""Building self-contained HTML pages: inline style, figures as embedded PNG, no scripts."""

from __future__ import annotations

import html
from collections.abc import Iterable, Sequence

from matplotlib.figure import Figure

from cokitting.plots.figures import figure_png_base64

STYLE = """
body{font-family:system-ui,sans-serif;margin:2em auto;max-width:1150px;color:#222;padding:0 1em}
h1{font-size:1.5em} h2{font-size:1.2em;margin-top:2em;border-bottom:1px solid #ddd}
table{border-collapse:collapse;margin:.6em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#f3f3f3} td.text,th.text{text-align:left}
img{max-width:100%;height:auto;display:block;margin:.6em 0}
.ok{color:#1a7f37} .bad{color:#b42318} .note{color:#555;font-size:.9em}
details{margin:.6em 0} summary{cursor:pointer}
"""


def escape(text: object) -> str:
    return html.escape(str(text))


def number(value: float | None, digits: int = 4) -> str:
    if value is None:
        return "—"
    return f"{value:.{digits}f}"


def table(headers: Sequence[str], rows: Iterable[Sequence[object]], text_columns: int = 1) -> str:
    """A table; the first ``text_columns`` columns are left-aligned."""

    def cells(values: Sequence[object], tag: str) -> str:
        return "".join(
            f"<{tag}{' class=text' if k < text_columns else ''}>{escape(v)}</{tag}>"
            for k, v in enumerate(values)
        )

    body = "".join(f"<tr>{cells(row, 'td')}</tr>" for row in rows)
    return f"<table><thead><tr>{cells(headers, 'th')}</tr></thead><tbody>{body}</tbody></table>"


def figure(fig: Figure, alt: str, *, tight: bool = True) -> str:
    """The figure as an image in the page; ``tight``: trim its margins (see
    `figure_png_base64`)."""
    data = figure_png_base64(fig, tight=tight)
    return f"<img alt='{escape(alt)}' src='data:image/png;base64,{data}'>"


def details(summary: str, content: str) -> str:
    return f"<details><summary>{escape(summary)}</summary>{content}</details>"


def paragraph(text: str, css: str = "") -> str:
    attribute = f" class='{css}'" if css else ""
    return f"<p{attribute}>{escape(text)}</p>"


def page(title: str, sections: Iterable[str]) -> str:
    """A complete page that opens offline: everything it shows is inside it."""
    return (
        "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{escape(title)}</title><style>{STYLE}</style></head><body>"
        f"<h1>{escape(title)}</h1>\n" + "\n".join(sections) + "\n</body></html>\n"
    )


def section(title: str, *content: str) -> str:
    return f"<h2>{escape(title)}</h2>\n" + "\n".join(content)
