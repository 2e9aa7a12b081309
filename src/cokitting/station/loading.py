"""Reading a station file: YAML in, a validated `Station` out, or errors naming the field.

Each problem names its field (and the object's id) the way the instance parser does, and
the line of the file it comes from.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources
from pathlib import Path
from typing import Any

import yaml
from pydantic import ValidationError

from cokitting.documents import DecodeError, read_text_file
from cokitting.model import located_problems
from cokitting.station.config import Station, StationError

#: The bundled station modelled on the thesis's set-up (section 5.1.2).
DEFAULT_STATION = "default.yaml"


#: libyaml's loader where PyYAML was built with it (a station is read by every command that
#: takes one; the pure-Python loader is several times slower), which also bounds nesting.
LOADER: type[yaml.SafeLoader] = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def _line_of(root: yaml.Node | None, loc: Sequence[int | str]) -> int | None:
    """The 1-based line of the YAML node at a pydantic location, as far as it goes; None for
    the whole file (a check across fields, whose message names them)."""
    if not loc:
        return None
    node, line = root, None
    for key in loc:
        if node is None:
            break
        line = node.start_mark.line + 1
        if isinstance(node, yaml.MappingNode):
            node = next((v for k, v in node.value if getattr(k, "value", None) == key), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(key, int) and key < len(node.value):
            node = node.value[key]
        else:
            node = None
    if node is not None:
        line = node.start_mark.line + 1
    return line


def parse_station(text: str, source: str | None = None) -> Station:
    """Validate YAML text into a `Station`, or raise `StationError`."""
    try:
        data: Any = yaml.load(text, Loader=LOADER)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark
        where = f"line {mark.line + 1}: " if mark is not None else ""
        raise StationError([f"{where}not valid YAML: {exc.problem}"], source) from None
    except yaml.YAMLError as exc:
        raise StationError([f"not valid YAML: {' '.join(str(exc).split())}"], source) from None
    except RecursionError:
        raise StationError(["not valid YAML: nested too deeply"], source) from None
    if not isinstance(data, dict):
        raise StationError(["a station file must be a mapping of fields"], source)
    try:
        station = Station.model_validate(data)
    except ValidationError as exc:
        problems = []
        root = yaml.compose(text, Loader=LOADER)  # the fields' lines, needed only here
        for loc, problem in located_problems(exc, data):
            line = _line_of(root, loc)
            problems.append(f"line {line}: {problem}" if line else problem)
        raise StationError(problems, source) from None
    try:
        station.strains()  # the ergonomic function answers for every object
    except StationError as exc:
        raise StationError(exc.problems, source) from None
    return station


def load_station(path: Path | str | None = None) -> Station:
    """Read a station file; without a path, the bundled default station."""
    if path is None:
        return default_station()
    path = Path(path)
    try:
        text = read_text_file(path)
    except DecodeError as exc:
        raise StationError([str(exc)], str(path)) from None
    return parse_station(text, str(path))


def station_text(station: Station, comment: str = "") -> str:
    """The station as a station file (YAML) the commands read back to the same station;
    ``comment`` heads it as YAML comments."""
    head = "".join(f"# {line}\n".replace("# \n", "#\n") for line in comment.splitlines())
    body = yaml.safe_dump(
        station.model_dump(mode="json"), sort_keys=False, allow_unicode=True, width=100
    )
    return head + body


def default_station_text() -> str:
    return (resources.files("cokitting") / "data" / "stations" / DEFAULT_STATION).read_text(
        encoding="utf-8"
    )


def default_station() -> Station:
    """The bundled station modelled on the thesis's gravity racks (values illustrative)."""
    return parse_station(default_station_text(), DEFAULT_STATION)
