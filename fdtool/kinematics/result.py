"""The result of a data-compatibility run: :class:`CompatibilityResult`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from ..flight import FlightData
from .._json import jsonable

#: columns of :attr:`CompatibilityResult.table` (the first seven are the contract of docs/interfaces.md)
TABLE_COLUMNS = ("parameter", "value", "stderr", "ci_low", "ci_high", "significant", "determined",
                 "nominal", "stderr_conventional", "stderr_colored", "stderr_input", "stderr_ratio", "unit",
                 "note", "source", "recipe_name")


def undetermined_warnings(table: pd.DataFrame, flight_id: str) -> list[str]:
    """One warning per undetermined row of a compatibility table (the only place such warnings are made).

    Building the warnings from the final table means a table and its warnings cannot
    disagree: a parameter the table reports as determined never gets a warning.
    """
    return [f"compat: parameter {row['parameter']} is not determined by flight {flight_id!r} ({row['note']})"
            for _, row in table.iterrows() if not row["determined"]]



@dataclass(frozen=True)
class CompatibilityResult:
    """Instrument errors found by kinematic reconstruction, and the corrected flight.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per instrument-error parameter: ``parameter, value, stderr, ci_low, ci_high,
        significant, determined`` plus ``nominal`` (value meaning "no error": 1 for scale
        factors, 0 otherwise), ``stderr_conventional`` (Cramér–Rao bound, white residuals,
        exact inputs: what SIDPAC reports), ``stderr_colored`` (coloured-residual corrected),
        ``stderr_input`` (the part caused by noise on the measured inputs), ``stderr_ratio``
        (``stderr / stderr_conventional``), ``unit`` (SI), ``note`` (why a parameter is
        undetermined, or why ``stderr_ratio`` exceeds 3), ``source`` (which estimator gave
        the row) and ``recipe_name`` (``compat.recipe_names``).  ``stderr`` is the standard
        error the intervals use (``info["intervals"]`` says which):
        ``sqrt(stderr_colored² + stderr_input²)`` by default, ``sqrt(stderr_conventional² +
        stderr_input²)`` with ``cov_type = "conventional"``.  ``significant`` means
        ``|value − nominal| > z·stderr`` at the confidence level.  Undetermined parameters
        have ``value = NaN`` and ``determined = False``.
    residuals : dict
        Per output channel: ``rms``, ``mean``, ``std`` of measured − reconstructed (SI units),
        ``n``, ``unit`` and the colour evidence ``lag1_autocorrelation``,
        ``correlation_time_s``, ``n_over_neff``, ``explained_r2``, ``explained_by``
        (:func:`fdtool.kinematics.residuals.residual_statistics`).
    corrected : FlightData
        The input flight with the estimated errors removed (same channel names).
    initial_states : pandas.DataFrame
        Estimated initial states per segment (``segment, state, value, stderr, unit``).
    segments : list of (float, float)
        Segments fitted, s.
    time : numpy.ndarray
        Time of the fitted samples, s (segments concatenated).
    measured, reconstructed : dict of str to numpy.ndarray
        Output channels on ``time`` (SI), for plots.
    warnings : tuple of str
        Warnings raised during the run.
    skipped : list of (str, str)
        Checks (parameters, corrections) that could not run, with the reason.
    info : dict
        Fit details: ``iterations``, ``converged``, ``cov_type``, ``intervals`` (what
        ``stderr`` is), ``lags`` (coloured-residual correction), ``outputs``, ``inputs``,
        ``mode`` (``"air data"`` or ``"inertial"``), ``model`` (preset, measured states,
        integrator, initial states, scale convention, instrument errors), ``wind`` (for
        the no-vane mode), ``stderr_explained`` (the notes of rows whose ``stderr_ratio``
        exceeds 3), ``cost``.
    """

    table: pd.DataFrame
    residuals: dict[str, dict[str, Any]]
    corrected: FlightData
    initial_states: pd.DataFrame
    segments: list[tuple[float, float]]
    time: np.ndarray
    measured: dict[str, np.ndarray]
    reconstructed: dict[str, np.ndarray]
    warnings: tuple[str, ...] = ()
    skipped: list[tuple[str, str]] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def _cell(self, name: str, column: str) -> float:
        row = self.table.loc[self.table["parameter"] == name]
        if row.empty:
            raise KeyError(f"no compatibility parameter {name!r}")
        return float(row[column].iloc[0])

    def value(self, name: str) -> float:
        """Estimated value of parameter ``name`` (SI; NaN when undetermined)."""
        return self._cell(name, "value")

    def stderr(self, name: str) -> float:
        """Standard error of parameter ``name`` (SI; NaN when undetermined)."""
        return self._cell(name, "stderr")

    def plot(self, ax: Any = None) -> Any:
        """Measured versus reconstructed outputs (see :func:`fdtool.plotting.compat.plot_compat`)."""
        from ..plotting.compat import plot_compat

        return plot_compat(self, ax=ax)

    def summary(self) -> str:
        """A human-readable table (angles in deg, rates in deg/s)."""
        lines = [f"data compatibility: {len(self.table)} parameters, {len(self.segments)} segment(s), "
                 f"mode {self.info.get('mode', '?')}, converged={self.info.get('converged')}"]
        if self.info.get("intervals"):
            lines.append(f"  intervals: {self.info['intervals']}")
        for _, row in self.table.iterrows():
            f, u = _human(row["unit"])
            if not row["determined"]:
                lines.append(f"  {row['parameter']:<12} undetermined  ({row['note']})")
                continue
            star = " *" if row["significant"] else ""
            crb = row.get("stderr_conventional", float("nan"))
            lines.append(f"  {row['parameter']:<12} {row['value'] * f:>10.4g} ± {row['stderr'] * f:<9.3g} {u}{star}"
                         f"  (CRB {crb * f:.3g})")
        for name, r in self.residuals.items():
            f, u = _human(r["unit"])
            lines.append(f"  residual {name:<6} rms {r['rms'] * f:.4g} {u}  mean {r['mean'] * f:.3g}")
        for note in self.info.get("stderr_explained", ()):
            lines.append(f"  {note}")
        for check, reason in self.skipped:
            lines.append(f"  skipped {check}: {reason}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (goes to ``compat.json``); NaN becomes ``null``."""
        return jsonable({
            "parameters": self.table.to_dict(orient="records"),
            "initial_states": self.initial_states.to_dict(orient="records"),
            "residuals": self.residuals,
            "segments": [list(s) for s in self.segments],
            "warnings": list(self.warnings),
            "skipped": [{"check": c, "reason": r} for c, r in self.skipped],
            "info": self.info,
            "flight_id": self.corrected.flight_id,
        })


def _human(unit: str) -> tuple[float, str]:
    """Factor and unit to show an SI quantity to a person (:func:`fdtool.units.human_unit`)."""
    from ..units import human_unit

    return human_unit(unit)
