"""The station: the YAML configuration of a kitting cell, and the bundled default station."""

from cokitting.station.config import (
    Duration,
    Kits,
    Rack,
    RackObject,
    RandomKits,
    SimulationConfig,
    Station,
    StationError,
    StrainFunction,
    Worker,
)
from cokitting.station.loading import (
    DEFAULT_STATION,
    default_station,
    default_station_text,
    load_station,
    parse_station,
    station_text,
)

__all__ = [
    "DEFAULT_STATION",
    "Duration",
    "Kits",
    "Rack",
    "RackObject",
    "RandomKits",
    "SimulationConfig",
    "Station",
    "StationError",
    "StrainFunction",
    "Worker",
    "default_station",
    "default_station_text",
    "load_station",
    "parse_station",
    "station_text",
]
