"""fdtool: aircraft flight-test system identification.

From a flight log to stability and control derivatives with honest confidence
intervals: read, map, check data compatibility, find maneuvers, estimate, report.
"""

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
    ReaderError,
)
from .flight import Channel, FlightData, ProcessingStep
from .settings import Settings
from .version import __version__


def read(path, format=None, **options):  # noqa: A002 - 'format' is the public keyword
    """Read a flight log into a :class:`FlightData` (see :func:`fdtool.io.read`)."""
    from .io import read as _read

    return _read(path, format=format, **options)


__all__ = [
    "AircraftConfig", "Sensor", "load_aircraft", "CANONICAL", "ChannelMap", "ChannelSpec", "apply_mapping",
    "ConfigError", "ConvergenceWarning", "DataQualityWarning", "EstimationError", "FdtoolError", "FdtoolWarning",
    "IdentifiabilityWarning", "MappingError", "ReaderError", "Channel", "FlightData", "ProcessingStep",
    "Settings", "read", "__version__",
]
