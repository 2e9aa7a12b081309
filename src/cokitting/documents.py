"""Text and JSON at the edge: what every reader of a file does before it validates.

A file is UTF-8 text; a JSON document is one the standard library reads (nested too deeply,
it is refused, not a `RecursionError`). Anything else
raises `DecodeError` with one line saying what is wrong, which each reader turns into its
own error (an instance's, a station's, a recording's) naming the file.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any


class DecodeError(ValueError):
    """A file that is not text, or text that is not a document; the message says which."""


def read_text_file(path: Path | str) -> str:
    """The text of a UTF-8 file (a byte-order mark is dropped)."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise DecodeError(exc.strerror or str(exc)) from None
    return decode_text(data)


def decode_text(data: bytes) -> str:
    """UTF-8 bytes as text; other bytes (Latin-1, a binary file) are refused, with where."""
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise DecodeError(
            f"not UTF-8 text (byte {exc.start}: {data[exc.start : exc.start + 1]!r})"
        ) from None


def decode_json(text: str | bytes) -> Any:
    """One JSON document; NaN and Infinity come through as floats, for the model to refuse
    by name."""
    if isinstance(text, bytes):
        text = decode_text(text)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise DecodeError(f"not valid JSON: {exc}") from None
    except RecursionError:
        raise DecodeError("not valid JSON: nested too deeply") from None
