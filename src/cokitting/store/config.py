"""What a stored run records of its set-up (the ``runs.config`` column), typed.

Written as JSON and read back through the same model, so a run's set-up is validated both
ways; a key this version does not know (written by a later one) is kept, not dropped. The
dicts that older versions wrote read back as they are: every field they had is here.
"""

from __future__ import annotations

from collections.abc import Sequence

from pydantic import BaseModel, ConfigDict, Field, JsonValue

from cokitting.execution import HumanRemaining, Mode, PlanDurations
from cokitting.station import Station


class ExperimentTag(BaseModel):
    """Where a run of the experiment study belongs."""

    model_config = ConfigDict(frozen=True, extra="allow")

    cycle: int
    variant: str
    seed: int  # the experiment's seed (the run's own seed is the cycle's)


class RunConfig(BaseModel):
    """Enough of a run's set-up to run it again: the kits, the station as it was, the seed.

    ``epoch`` is the wall-clock time (Unix seconds) a live run's clock counts from, so that
    a coordinator restarted mid-run goes on with the same clock. ``durations`` is what its
    plans assumed; learned durations start from the worker's picks recorded before the run,
    or from ``worker_model`` (an exported model's document) when the run started from one.
    """

    model_config = ConfigDict(frozen=True, extra="allow")

    mode: Mode | None = None
    seed: int | None = None
    human_remaining: HumanRemaining = HumanRemaining.ZERO
    orders: tuple[tuple[str, ...], ...] = ()
    strains: dict[str, float] = Field(default_factory=dict)
    station: dict[str, JsonValue] = Field(default_factory=dict)  # the station file, as JSON
    epoch: float | None = None
    experiment: ExperimentTag | None = None
    durations: PlanDurations = PlanDurations.NOMINAL
    worker_model: dict[str, JsonValue] | None = None

    @classmethod
    def of(
        cls,
        station: Station,
        mode: Mode,
        *,
        orders: Sequence[Sequence[str]],
        seed: int,
        human_remaining: HumanRemaining,
        strains: dict[str, float],
        durations: PlanDurations = PlanDurations.NOMINAL,
    ) -> RunConfig:
        return cls(
            mode=mode,
            seed=seed,
            human_remaining=human_remaining,
            orders=tuple(tuple(order) for order in orders),
            strains=strains,
            station=station.model_dump(mode="json"),
            durations=durations,
        )
