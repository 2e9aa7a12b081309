"""The bounds of every number CoKitting reads, stated once (docs/scheduling.md, "Bounds").

Whatever comes from a file, an option or a payload is strict (a boolean is not a number, a
text is neither a number nor a boolean), finite, and within what is physical for a kitting
cell; anything else is refused by name, never clipped or converted. The types here carry
the bounds to every pydantic model that reads such a number.
"""

from __future__ import annotations

from typing import Annotated, Final

from pydantic import Field, Strict

#: A pick, a box change or the time left of a pick under way, seconds: an hour is no pick.
MAX_PICK_SECONDS: Final = 3600.0
#: A solver's time limit per solve, seconds.
MAX_TIME_LIMIT_SECONDS: Final = 3600.0
#: A pick's strain: a REBA score, 1 to 15 (0 for no strain at all).
MAX_STRAIN: Final = 15.0
#: A rack's length, metres.
MAX_RACK_METRES: Final = 100.0
#: A position along the rack's axis in a plan, metres: as far as the robot protocol's
#: positions go (three digits), for a flange reported beyond the rack.
MAX_POSITION_METRES: Final = 1000.0
#: A load in the hand or an object's weight, kg.
MAX_LOAD_KG: Final = 100.0
#: An object's height above the floor, cm.
MAX_HEIGHT_CM: Final = 300.0
#: The most objects one kit (one instance) may hold. Above it the exact backends do not
#: reach a plan better than the human alone within a 10 s limit (benchmarks/limits.py).
MAX_KIT_OBJECTS: Final = 500
#: The time a re-plan may expect a pick under way still to take (a pick far overdue may be
#: expected to take longer than any pick is planned to), seconds: about eleven days.
MAX_REMAINING_SECONDS: Final = 1e6
#: Any time of a plan, seconds from the moment of planning: every pick of the largest kit
#: one after the other, at the longest, after a box change and the longest remaining time.
MAX_PLAN_SECONDS: Final = (MAX_KIT_OBJECTS + 1) * MAX_PICK_SECONDS + MAX_REMAINING_SECONDS
#: Any time of a recording, seconds from its start: about eleven days.
MAX_RECORDING_SECONDS: Final = 1e6
#: The most objects a station's rack may hold, and the most kits a station may order.
MAX_RACK_OBJECTS: Final = 10_000
MAX_KITS: Final = 100_000
#: A joint's coordinate in a skeleton recording, metres from the sensor.
MAX_COORDINATE_METRES: Final = 1000.0
#: How many times faster than real time the simulated robot may pick (`--speed`).
MAX_SPEED_FACTOR: Final = 100.0
#: The live cell's guard after an instruction appears, in which a press is ignored, seconds.
MAX_PRESS_GUARD_SECONDS: Final = 60.0
#: A recording's smoothing window, seconds.
MAX_SMOOTHING_SECONDS: Final = 10.0
#: A synthetic recording's joint jitter, mm.
MAX_JITTER_MM: Final = 1000.0
#: A worker's stature, cm.
MIN_STATURE_CM: Final = 100.0
MAX_STATURE_CM: Final = 250.0

#: A finite number, never a boolean or a text; add bounds with ``Field(ge=..., le=...)``.
Number = Annotated[float, Strict(), Field(allow_inf_nan=False)]
#: A whole number, never a boolean, a float or a text.
Whole = Annotated[int, Strict()]
#: A boolean, never a number or a text ("yes", 1).
Flag = Annotated[bool, Strict()]

#: A pick's duration: more than 0, at most an hour.
PickSeconds = Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0, le=MAX_PICK_SECONDS)]
#: A box change: 0 to an hour.
WaitSeconds = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0, le=MAX_PICK_SECONDS)]
#: The time left of a pick under way, as a re-plan expects it: a pick far overdue may be
#: expected to take longer than any pick is planned to.
RemainingSeconds = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=0, le=MAX_REMAINING_SECONDS)
]
#: A time of a plan, seconds from the moment of planning.
PlanSeconds = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=-MAX_PLAN_SECONDS, le=MAX_PLAN_SECONDS)
]
#: A solver's time limit.
TimeLimit = Annotated[float, Strict(), Field(allow_inf_nan=False, gt=0, le=MAX_TIME_LIMIT_SECONDS)]
#: A pick's REBA strain.
Strain = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0, le=MAX_STRAIN)]
#: A position along the rack's axis, metres.
Position = Annotated[
    float, Strict(), Field(allow_inf_nan=False, ge=-MAX_POSITION_METRES, le=MAX_POSITION_METRES)
]
#: A share: alpha, a probability.
Fraction = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0, le=1)]
#: A load or a weight, kg.
Kilograms = Annotated[float, Strict(), Field(allow_inf_nan=False, ge=0, le=MAX_LOAD_KG)]
