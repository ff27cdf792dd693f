"""fdtool: aircraft flight-test system identification.

From a flight log to stability and control derivatives with honest confidence
intervals: read, map, check data compatibility, find maneuvers, estimate, report.
"""

from os import PathLike
from typing import TYPE_CHECKING, Any

from .aircraft import AircraftConfig, Sensor, load_aircraft
from .channels import CANONICAL, ChannelMap, ChannelSpec, apply_mapping
from .errors import (
    ConfigError,
    ConvergenceWarning,
    DataQualityWarning,
    EstimationError,
    FdtoolError,
    FdtoolWarning,
    IdentifiabilityWarning,
    MappingError,
    OutputExistsError,
    ReaderError,
)
from .flight import Channel, FlightData, ProcessingStep
from .settings import Settings
from .version import __version__

if TYPE_CHECKING:  # the pipeline imports every stage: only on demand
    from .pipeline import FlightOutcome


def read(path, format=None, **options):  # noqa: A002 - 'format' is the public keyword
    """Read a flight log into a :class:`FlightData` (see :func:`fdtool.io.read`)."""
    from .io import read as _read

    return _read(path, format=format, **options)


def identify(path: "str | PathLike[str]", aircraft: "AircraftConfig | str | PathLike[str]",
             settings: "Settings | str | PathLike[str] | None" = None,
             out_dir: "str | PathLike[str] | None" = None, **kw: Any) -> "FlightOutcome":
    """Identify one flight: the ``fdtool identify`` pipeline from Python (see :func:`fdtool.pipeline.identify`).

    Returns the :class:`~fdtool.pipeline.FlightOutcome` with the estimates (``results``),
    maneuvers (``segments``), data-compatibility result (``compat``) and the analysed flight.
    """
    from .pipeline import identify as _identify

    return _identify(path, aircraft, settings, out_dir, **kw)


def detect_maneuvers(flight: "FlightData", aircraft: "AircraftConfig | None" = None,
                     settings: "object | None" = None) -> "list":
    """Find and rate the maneuvers of a uniform canonical flight (see :func:`fdtool.maneuvers.detect_maneuvers`)."""
    from .maneuvers import detect_maneuvers as _detect

    return _detect(flight, aircraft, settings)


__all__ = [
    "AircraftConfig", "Sensor", "load_aircraft", "CANONICAL", "ChannelMap", "ChannelSpec", "apply_mapping",
    "ConfigError", "ConvergenceWarning", "DataQualityWarning", "EstimationError", "FdtoolError", "FdtoolWarning",
    "IdentifiabilityWarning", "MappingError", "OutputExistsError", "ReaderError", "Channel", "FlightData", "ProcessingStep",
    "Settings", "read", "identify", "detect_maneuvers", "__version__",
]
