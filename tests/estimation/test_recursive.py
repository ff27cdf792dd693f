"""Recursive Fourier transform (seed 000 eqs. 13–14): histories end at the batch estimate and converge."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.errors import ConfigError, EstimationError
from fdtool.estimation.frequency import fit_frequency_domain, frequency_grid
from fdtool.estimation.recursive import recursive_fd, recursive_state_space_row

try:  # tests/estimation may or may not be a package (rootdir- or file-based import)
    from .test_frequency import DT, F4_TRUTH, F_BAND, STATES, fit_f4, simulate_f4
except ImportError:
    from test_frequency import DT, F4_TRUTH, F_BAND, STATES, fit_f4, simulate_f4  # type: ignore[no-redef]

SU = ["rad", "ft/s", "rad/s", "rad"]


def test_final_estimate_equals_batch_state_row() -> None:
    _, x, d = simulate_f4(1, 0.05)
    h = recursive_state_space_row(x, d[:, None], DT, F_BAND, STATES, ["de"], "q",
                                  regressors=["alpha", "u", "q", "de"], state_units=SU, update_every=50)
    batch = fit_f4(x, d)[1]
    assert h.names == batch.table.names and h.units == batch.table.units
    np.testing.assert_allclose(h.values[-1], batch.table.values, rtol=1e-9)
    np.testing.assert_allclose(h.stderr[-1], batch.table.stderr, rtol=1e-9)
    np.testing.assert_allclose(h.stderr_conventional[-1], batch.table.stderr_conventional, rtol=1e-9)
    np.testing.assert_allclose(h.final.table.values, batch.table.values, rtol=1e-9)
    assert h.times[-1] == pytest.approx(15.0)
    assert np.all(np.diff(h.times) > 0)


def test_intermediate_update_equals_batch_on_the_partial_record() -> None:
    rng = np.random.default_rng(7)
    n = 900
    X = rng.standard_normal((n, 2)).cumsum(axis=0) * 0.02
    y = X @ [0.8, -1.6] + 0.05 * rng.standard_normal(n) + 2.0
    f = frequency_grid(0.1, 1.5, 0.05)
    h = recursive_fd(X, y, 0.02, f, ["a", "b"], update_every=100, end_correction="trapezoid", t0=3.0)
    k = 4  # the update after 8 + 4·100 samples
    m = int(round((h.times[k] - 3.0) / 0.02)) + 1
    part = fit_frequency_domain(X[:m], y[:m], 0.02, f, ["a", "b"], end_correction="trapezoid",
                                emit_warnings=False)
    np.testing.assert_allclose(h.values[k], part.table.values, rtol=1e-9)
    np.testing.assert_allclose(h.stderr[k], part.table.stderr, rtol=1e-8)
    t, v, s = h.series("b")
    assert t.shape == v.shape == s.shape == h.times.shape
    frame = h.to_frame()
    assert list(frame.columns) == ["time", "parameter", "value", "stderr", "stderr_conventional"]
    assert len(frame) == 2 * h.times.size


def test_histories_converge() -> None:
    _, x, d = simulate_f4(3, 0.1)
    h = recursive_state_space_row(x, d[:, None], DT, F_BAND, STATES, ["de"], "q",
                                  regressors=["alpha", "u", "q", "de"], state_units=SU, update_every=25)
    t, v, s = h.series("M_alpha")
    early = np.argmin(np.abs(t - 3.0))
    late = t > 12.0
    # The σ shrinks as information accumulates (second doublet at 7 s) ...
    assert s[-1] < 0.7 * s[early]
    # ... the late estimates settle near the final one and the truth.
    assert np.all(np.abs(v[late] - v[-1]) < 2 * s[late])
    for name in ("M_alpha", "M_q", "M_de"):
        _, vv, ss = h.series(name)
        assert abs(vv[-1] - F4_TRUTH[name]) < 3 * ss[-1]
    # Before any excitation nothing can be estimated: NaN rather than noise.
    assert np.all(np.isnan(h.values[0]))


def test_bad_input() -> None:
    X = np.random.default_rng(0).standard_normal((200, 2))
    y = X @ [1.0, 2.0]
    f = frequency_grid(0.1, 1.0, 0.1)
    with pytest.raises(ConfigError, match="update_every"):
        recursive_fd(X, y, 0.02, f, ["a", "b"], update_every=0)
    with pytest.raises(EstimationError, match="N samples"):
        recursive_fd(X, y[:50], 0.02, f, ["a", "b"])
    with pytest.raises(EstimationError, match="NaN"):
        recursive_fd(np.where(X > 2.5, np.inf, X), y, 0.02, f, ["a", "b"])
    with pytest.raises(EstimationError, match="could not be solved"):
        recursive_fd(np.column_stack([X[:, 0], np.zeros(200)]), y, 0.02, f, ["a", "b"])


def test_plot_estimate_history(tmp_path) -> None:
    from fdtool.plotting.frequency import plot_estimate_history

    _, x, d = simulate_f4(1, 0.05)
    h = recursive_state_space_row(x, d[:, None], DT, F_BAND, STATES, ["de"], "q",
                                  regressors=["alpha", "u", "q", "de"], state_units=SU, update_every=100)
    fig = plot_estimate_history(h, truth=F4_TRUTH)
    assert len(fig.axes) == 4
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), h.values[:, 0])
    lo, hi = fig.axes[0].get_ylim()
    assert lo < F4_TRUTH["M_alpha"] < hi
    fig.savefig(tmp_path / "history.png")
    assert (tmp_path / "history.png").stat().st_size > 1000


def test_recursive_with_held_inputs_equals_batch() -> None:
    rng = np.random.default_rng(8)
    n = 600
    u = np.repeat(rng.standard_normal(n // 20), 20)  # steps held between samples
    X = np.column_stack([np.convolve(u, np.exp(-np.arange(50) * 0.05), "full")[:n] * 0.1, u])
    y = X @ [0.5, -1.2] + 0.01 * rng.standard_normal(n)
    f = frequency_grid(0.1, 2.0, 0.05)
    h = recursive_fd(X, y, 0.02, f, ["a", "u"], update_every=97, zoh=[False, True])
    b = fit_frequency_domain(X, y, 0.02, f, ["a", "u"], zoh=[False, True], emit_warnings=False)
    np.testing.assert_allclose(h.values[-1], b.table.values, rtol=1e-9)
    np.testing.assert_allclose(h.stderr[-1], b.table.stderr, rtol=1e-8)
