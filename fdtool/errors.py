"""Exceptions and warnings of fdtool.

Every error that reaches a user is an :class:`FdtoolError` whose message is one
line naming the file, channel or setting at fault; the CLI prints it without a
traceback and exits with status 2 (input or usage error) unless a command says
otherwise.  :func:`os_error` turns an operating-system error (no space, read-only,
permission denied) into such a one-line message.  Warnings say "this result may be wrong"; results keep them so that
reports can show them.
"""

from __future__ import annotations


class FdtoolError(Exception):
    """Base class of every error fdtool raises on purpose (bad input, bad settings)."""


class ReaderError(FdtoolError):
    """A log file cannot be read: missing, unknown format, truncated, corrupt."""


class MappingError(FdtoolError):
    """Canonical channels cannot be formed from a log (missing or ill-defined channels)."""


class ConfigError(FdtoolError):
    """An aircraft config or settings file is missing, malformed or inconsistent."""


class EstimationError(FdtoolError):
    """An estimation cannot be carried out (no data, singular problem, no usable maneuver)."""


class NoUsableManeuverError(EstimationError):
    """Every segment of the flight was rated poor (or none was found): nothing to estimate from.

    The flight fails, and its verdict says why (:func:`fdtool.verdict.failure_verdict`)."""


class OutputError(FdtoolError):
    """An output cannot be written: read-only or full disk, permission denied, a path that
    leaves the results folder, or a folder another run is writing."""


class OutputExistsError(OutputError):
    """An output (file or results folder) exists and ``--overwrite`` was not given."""


class WorkerError(FdtoolError):
    """A batch worker died (killed, out of memory) or ran past ``--timeout-s`` on a flight."""


class FdtoolWarning(UserWarning):
    """Base class of fdtool's warnings."""


class DataQualityWarning(FdtoolWarning):
    """The data can be used but something about it may spoil results (gaps, slow channels, NaNs)."""


class IdentifiabilityWarning(FdtoolWarning):
    """A parameter is poorly determined by the data (collinearity, no excitation, large σ)."""


class ConvergenceWarning(FdtoolWarning):
    """An iterative estimator stopped without meeting its convergence criteria."""


def os_error(e: OSError, what: str = "") -> str:
    """One line for an operating-system error: ``"<file>: <reason>"`` (``what`` first when given).

    ``OSError`` messages carry the errno and sometimes two file names; users need the
    file and the reason ("No space left on device", "Read-only file system").
    """
    reason = e.strerror or str(e) or type(e).__name__
    names = [str(n) for n in (e.filename, getattr(e, "filename2", None)) if n is not None]
    where = names[0] if names else ""
    head = f"{what}: " if what else ""
    return " ".join(f"{head}{where + ': ' if where else ''}{reason}".split())
