"""CoKitting: human-robot collaborative kitting.

The scheduling API in four names: build an `Instance`, `solve` it into a `Schedule`,
`check` the schedule, draw it with `cokitting.plots.gantt`.

The names are those the stub (``__init__.pyi``) imports, each imported when first used, so
that importing one part of the package (the `cokit` command, say) does not import the
solvers.
"""

from typing import Any

import lazy_loader

_names, __dir__, __all__ = lazy_loader.attach_stub(__name__, __file__)


def __getattr__(name: str) -> Any:
    if name == "__version__":
        from importlib.metadata import version

        return version("cokitting")
    return _names(name)
