"""Writing figures: the file's ending chooses the format."""

from __future__ import annotations

import base64
import html
import io
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from matplotlib.figure import Figure

FORMATS = (".png", ".svg", ".html")


def figure_svg(figure: Figure) -> str:
    buffer = io.StringIO()
    figure.savefig(buffer, format="svg", bbox_inches="tight")
    return buffer.getvalue()


def figure_png_base64(figure: Figure, dpi: int = 110, *, tight: bool = True) -> str:
    """The figure as PNG, in base64; ``tight`` trims its margins (at the cost of drawing it
    twice: a figure whose margins are fixed does without)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight" if tight else None)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def figure_html(figure: Figure, title: str) -> str:
    """A self-contained page that shows the figure as inline SVG."""
    svg = figure_svg(figure)
    svg = svg[svg.index("<svg") :]
    return (
        "<!doctype html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title>"
        "<style>body{font-family:sans-serif;margin:2em} svg{max-width:100%;height:auto}</style>"
        f"</head><body><h1>{html.escape(title)}</h1>\n{svg}\n</body></html>\n"
    )


def save(figure: Figure, path: Path, title: str = "CoKitting") -> Path:
    """Write ``figure`` to ``path`` as PNG, SVG or HTML, by the file's ending."""
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(
            f"{path}: unknown figure format {suffix!r}; use one of {', '.join(FORMATS)}"
        )
    path.parent.mkdir(parents=True, exist_ok=True)
    if suffix == ".html":
        path.write_text(figure_html(figure, title), encoding="utf-8")
    else:
        figure.savefig(path, format=suffix[1:], dpi=130, bbox_inches="tight")
    return path
