"""Recursive Fourier transform: frequency-domain estimate histories (seed 000 eqs. 13–14).

The transform at each analysis frequency is a running sum,

    X_i(ω) = X_{i−1}(ω) + x_i e^{−jω i Δt} Δt                   (seed 000 eq. 13)

so the estimates can be updated as data arrive at a cost independent of the
record length.  Every ``update_every`` samples the running sums are turned into
the finite Fourier integral of the record so far (the end corrections of
:func:`fdtool.dsp.fourier.assemble_transform` only need the first and the last
four samples; the per-segment means are removed through the running transform
of a constant) and the regression of :mod:`fdtool.estimation.frequency` is solved,
with both standard errors.  The estimate at an update is therefore exactly the
batch estimate of the data up to that sample — in particular the last one equals
the batch estimate of the whole record.

The phase factors are computed directly from ``i Δt`` rather than by repeated
multiplication by ``e^{−jωΔt}`` (eq. 14): the same numbers without the rounding
drift of a long product.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pandas as pd

from ..dsp.fourier import discrete_sum, end_correction_name, assemble_transform
from ..errors import ConfigError, EstimationError
from .frequency import (_SegmentFT, _build_result, _check_common, _solve, _zoh_mask, fd_policy, input_zoh_mask,
                        state_row_problem)
from .results import EstimationResult

__all__ = ["EstimateHistory", "recursive_fd", "recursive_state_space_row"]


@dataclass(frozen=True)
class EstimateHistory:
    """Estimates over the record, one row per update.

    Attributes
    ----------
    names : tuple of str
        Parameter names.
    times : numpy.ndarray, shape (K,)
        Time of the last sample used at each update, s.
    values, stderr, stderr_conventional : numpy.ndarray, shape (K, p)
        Estimates and their standard errors (``stderr`` is the ``cov_type`` one);
        NaN where the problem could not be solved yet (too little data).
    units : tuple of str
        Parameter units.
    model : str
        Model name.
    cov_type : str
        ``"colored"`` or ``"conventional"``.
    final : EstimationResult
        The full result at the last update (equal to the batch fit of the record).
    """

    names: tuple[str, ...]
    times: np.ndarray
    values: np.ndarray
    stderr: np.ndarray
    stderr_conventional: np.ndarray
    units: tuple[str, ...]
    model: str
    cov_type: str
    final: EstimationResult

    def series(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(times, values, stderr)`` of parameter ``name``."""
        i = self.names.index(name)
        return self.times, self.values[:, i], self.stderr[:, i]

    def to_frame(self) -> pd.DataFrame:
        """Long table: ``time, parameter, value, stderr, stderr_conventional``."""
        k, p = self.values.shape
        return pd.DataFrame({
            "time": np.repeat(self.times, p),
            "parameter": np.tile(np.array(self.names, dtype=object), k),
            "value": self.values.ravel(),
            "stderr": self.stderr.ravel(),
            "stderr_conventional": self.stderr_conventional.ravel(),
        })


def recursive_fd(X: np.ndarray, y: np.ndarray, dt: float, freqs_hz: np.ndarray | Sequence[float],
                 names: Sequence[str], *, update_every: int = 25, y_dot_of: np.ndarray | None = None,
                 boundary: str = "estimate", model: str = "", units: Sequence[str] | None = None,
                 confidence: float = 0.95, cov_type: str = "colored", t0: float = 0.0,
                 end_correction: bool | str = True, zoh: Sequence[bool] | None = None,
                 min_samples: int = 8) -> EstimateHistory:
    """Estimate histories of ``y (+ ż) = X θ`` by the recursive Fourier transform.

    Parameters
    ----------
    X : numpy.ndarray, shape (N, p)
        Regressors over the record (one segment), uniformly sampled.
    y : numpy.ndarray, shape (N,)
        Output (zeros when the output is only ``ż``).
    dt : float
        Sample interval, s.
    freqs_hz : array_like
        Analysis frequencies, Hz.
    names : sequence of str
        Parameter names.
    update_every : int
        Samples between updates (the estimates are refreshed every
        ``update_every·dt`` s).
    y_dot_of : numpy.ndarray, shape (N,), optional
        Signal whose derivative is added to the output (``jω`` times its transform).
    boundary, model, units, confidence, cov_type, end_correction, zoh
        As in :func:`fdtool.estimation.frequency.fit_frequency_domain`.
    t0 : float
        Time of the first sample, s (for ``times``).
    min_samples : int
        No estimate before this many samples.

    Returns
    -------
    EstimateHistory

    Raises
    ------
    ConfigError
        Bad ``update_every`` or settings shared with the batch fit.
    EstimationError
        Bad data, or no update could be solved at all.
    """
    Xa = np.asarray(X, dtype=np.float64)
    if Xa.ndim == 1:
        Xa = Xa[:, None]
    ya = np.asarray(y, dtype=np.float64)
    za = None if y_dot_of is None else np.asarray(y_dot_of, dtype=np.float64)
    if Xa.ndim != 2 or ya.shape != (Xa.shape[0],) or (za is not None and za.shape != ya.shape):
        raise EstimationError(f"recursive_fd: X must be (N, p) with y (and y_dot_of) of N samples, got "
                              f"{Xa.shape}, {ya.shape}")
    for what, a in (("X", Xa), ("y", ya), ("y_dot_of", za)):
        if a is not None and not np.all(np.isfinite(a)):
            raise EstimationError(f"recursive_fd: {what} contains NaN or infinite values")
    n_tot, p = Xa.shape
    f = _check_common(freqs_hz, dt, names, p, boundary, cov_type, confidence)
    if not (isinstance(update_every, (int, np.integer)) and update_every >= 1):
        raise ConfigError(f"recursive_fd: update_every must be a positive number of samples, got {update_every!r}")
    corr = end_correction_name(end_correction)
    zoh_mask = _zoh_mask(zoh, p)
    zoh_idx = np.flatnonzero(zoh_mask) if zoh_mask is not None else np.zeros(0, dtype=int)
    theta = 2 * np.pi * f * dt
    omega = 2 * np.pi * f
    # Columns carried through the recursion: X, y, z (optional) and a constant (for the means).
    cols = [Xa, ya[:, None]] + ([za[:, None]] if za is not None else []) + [np.ones((n_tot, 1))]
    data = np.hstack(cols)
    iz = p + 1 if za is not None else None
    S = np.zeros((f.size, data.shape[1]), dtype=complex)
    sums = np.zeros(data.shape[1])
    ends = list(range(max(min_samples, 8), n_tot + 1, update_every))
    if not ends or ends[-1] != n_tot:
        ends.append(n_tot)
    times, vals, ses, ses_c = [], [], [], []
    done = 0
    last_sol = None
    for n in ends:
        block = data[done:n]
        # Seed 000 eq. 13, a block of samples at a time.
        # chirp-z (direct where the grid is not uniform): blocks of equal length share one plan
        S += discrete_sum(block, theta, "chirpz") * np.exp(-1j * theta * done)[:, None]
        sums += block.sum(axis=0)
        done = n
        head, tail = data[:4], data[n - 1::-1][:4]
        raw = assemble_transform(S, head, tail, n, theta, dt, corr)
        if zoh_idx.size:
            raw[:, zoh_idx] = assemble_transform(S[:, zoh_idx], head[:, zoh_idx], tail[:, zoh_idx], n, theta, dt,
                                                 "zoh")
        mean = sums / n
        F1 = raw[:, -1]
        Fc = raw[:, :-1] - np.outer(F1, mean[:-1])  # transforms of the mean-removed signals
        FX, FY = Fc[:, :p], Fc[:, p]
        G = np.zeros((f.size, 0), dtype=complex)
        if iz is not None:
            FY = FY + 1j * omega * Fc[:, iz]
            T = (n - 1) * dt
            g_end = np.exp(-1j * omega * T) - F1 / T
            g_start = 1.0 - F1 / T
            zc_end, zc_start = data[n - 1, iz] - mean[iz], data[0, iz] - mean[iz]
            if boundary == "measured":
                FY = FY + zc_end * g_end - zc_start * g_start
            elif boundary == "estimate":
                G = np.column_stack([g_end, g_start])
        times.append(t0 + (n - 1) * dt)
        try:
            sol = _solve([_SegmentFT(X=FX, Y=FY, G=G, n=n, dt=dt)], f, p, names)
        except EstimationError:
            vals.append(np.full(p, np.nan))
            ses.append(np.full(p, np.nan))
            ses_c.append(np.full(p, np.nan))
            last_sol = None
            continue
        # each update's ±σ under the covariance policy of the batch estimates
        pol = fd_policy(sol, p, cov_type)
        vals.append(sol["theta"][:p])
        ses.append(pol.stderr)
        ses_c.append(pol.stderr_conventional)
        last_sol = sol
    if last_sol is None:
        raise EstimationError(f"recursive_fd: the {model or 'model'} regression could not be solved on the whole "
                              f"record ({n_tot} samples)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        final = _build_result(last_sol, list(names), units, model, confidence, cov_type, f, 1,
                              ((t0, t0 + (n_tot - 1) * dt),), emit_warnings=False,
                              extra={"boundary": boundary if za is not None else "none"})
    return EstimateHistory(names=tuple(names), times=np.array(times), values=np.array(vals), stderr=np.array(ses),
                           stderr_conventional=np.array(ses_c), units=tuple(units) if units else ("",) * p,
                           model=model, cov_type=cov_type, final=final)


def recursive_state_space_row(x: np.ndarray, u: np.ndarray, dt: float, freqs_hz: np.ndarray | Sequence[float],
                              state_names: Sequence[str], input_names: Sequence[str], row: str, *,
                              regressors: Sequence[str] | None = None, prefix: str | None = None,
                              state_units: Sequence[str] | None = None,
                              input_units: Sequence[str] | None = None, update_every: int = 25,
                              boundary: str = "estimate", confidence: float = 0.95, cov_type: str = "colored",
                              t0: float = 0.0, end_correction: bool | str = True,
                              input_hold: str = "smooth") -> EstimateHistory:
    """Estimate histories of one state-space row (e.g. ``M_alpha, M_q, M_de`` over a flight).

    Parameters are those of :func:`fdtool.estimation.frequency.fit_state_space_row`
    (one segment: ``x`` (N, n_x), ``u`` (N, n_u)) and of :func:`recursive_fd`.
    """
    X_segs, y_segs, z_segs, names, units = state_row_problem(x, u, state_names, input_names, row, regressors,
                                                             prefix, state_units, input_units)
    if len(X_segs) != 1:
        raise EstimationError("recursive_state_space_row: one segment (the record in time order) is expected")
    regs = regressors if regressors is not None else list(state_names) + list(input_names)
    zoh = input_zoh_mask(input_hold, regs, input_names)
    return recursive_fd(X_segs[0], y_segs[0], dt, freqs_hz, names, update_every=update_every,
                        y_dot_of=z_segs[0], boundary=boundary, model=f"{row}_dot", units=units,
                        confidence=confidence, cov_type=cov_type, t0=t0, end_correction=end_correction, zoh=zoh)
