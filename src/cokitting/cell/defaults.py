"""The live cell's defaults that `cokit cell` offers as options: plain numbers, so that its
``--help`` shows them without importing the store, the web server and the executor."""

from __future__ import annotations

#: After an instruction appears, a press is taken for a bounce or a double press this long.
DEFAULT_PRESS_GUARD = 0.5
#: How long the robot may be out of reach before the kit is planned without it [s].
DEFAULT_ROBOT_TIMEOUT = 10.0
#: How long the store may refuse the run's writes before the run is failed [s].
DEFAULT_STORE_PATIENCE = 30.0
