"""Hypothesis strategies of hostile input, shared by the fuzz test of every parser.

A parser given any of these must either refuse it with its own error, naming what is wrong
on one line, or accept it and give a value that is valid; never raise anything else.
"""

from __future__ import annotations

import copy
import json
import math
import os
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hypothesis import strategies as st

#: Numbers and texts a careless parser turns into something else.
HOSTILE_SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([1e308, -1e308, 5e-324, math.nan, math.inf, -math.inf, 0, -0.0, 1e-9]),
    st.text(max_size=8),
    st.sampled_from(["0.15", "yes", "true", "1e308", "NaN", "inf", "", "\x00", "é"]),
)

#: Any JSON-like value, with the hostile scalars at its leaves.
json_values = st.recursive(
    HOSTILE_SCALARS,
    lambda inner: (
        st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=6), inner, max_size=4)
    ),
    max_leaves=12,
)

#: Texts and bytes that are no document: other encodings, binary, nesting beyond any stack.
hostile_texts = st.one_of(
    st.binary(max_size=64),
    st.text(max_size=40).map(lambda t: ("é" + t).encode("latin-1", errors="replace")),
    st.text(max_size=40).map(lambda t: t.encode("utf-16")),
    st.integers(min_value=1, max_value=3).map(
        lambda k: ("[" * 10**5, '{"a":' * 10**5, "- " * 10**4)[k - 1]
    ),
    st.text(max_size=40),
)


def _slots(node: Any) -> Iterator[tuple[Any, Any]]:
    """Every (container, key) of a JSON-like value, depth first."""
    if isinstance(node, dict):
        for key, value in node.items():
            yield node, key
            yield from _slots(value)
    elif isinstance(node, list):
        for index, value in enumerate(node):
            yield node, index
            yield from _slots(value)


@st.composite
def mutated(draw: st.DrawFn, document: Any) -> Any:
    """``document`` (a valid one) with one to three values made hostile, dropped or added."""
    result = copy.deepcopy(document)
    for _ in range(draw(st.integers(min_value=1, max_value=3))):
        slots = list(_slots(result))
        if not slots:
            break
        container, key = draw(st.sampled_from(slots))
        action = draw(st.sampled_from(["replace", "replace", "nest", "drop", "add"]))
        if action == "replace":
            container[key] = draw(json_values)
        elif action == "nest":
            container[key] = [container[key]]
        elif action == "drop":
            container.pop(key)
        elif isinstance(container, dict):
            container[draw(st.text(max_size=6))] = draw(json_values)
        else:
            container.append(draw(json_values))
    return result


def json_text(value: Any) -> str:
    """JSON as a careless writer gives it: NaN and Infinity written out."""
    return json.dumps(value, allow_nan=True)


def strict_json(text: str) -> Any:
    """Parse ``text`` as standard JSON, which has no NaN or Infinity."""

    def refuse(constant: str) -> Any:
        raise AssertionError(f"not standard JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def refused_or_accepted(parse: Callable[[], Any], error: type[Exception]) -> Any:
    """What ``parse`` gives, or None when it refuses with ``error`` on one non-empty line."""
    try:
        return parse()
    except error as exc:
        message = str(exc)
        assert message and "\n" not in message, message
        assert "Traceback" not in message
        return None


@contextmanager
def written(data: str | bytes, name: str) -> Iterator[Path]:
    """A file ``name`` of ``data`` (text as UTF-8, lone surrogates and all), for the block."""
    with tempfile.TemporaryDirectory() as directory:
        path = Path(directory) / name
        path.write_bytes(data if isinstance(data, bytes) else data.encode("utf-8", "surrogatepass"))
        yield path


def stopped_by(signum: int, command: list[str], *, after: str, timeout: float = 120) -> Stopped:
    """Run ``command`` in a process of its own and send it ``signum`` once a line of its
    standard error contains ``after``; how it ended."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    process = subprocess.Popen(
        command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env
    )
    assert process.stderr is not None
    seen: list[str] = []
    try:
        for line in process.stderr:
            seen.append(line)
            if after in line:
                process.send_signal(signum)
                break
        else:
            raise AssertionError(f"{after!r} never came: {''.join(seen)}")
        _, rest = process.communicate(timeout=timeout)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
    return Stopped(process.returncode, "".join(seen) + rest)


@dataclass(frozen=True)
class Stopped:
    """How a process stopped by a signal ended."""

    returncode: int
    stderr: str
