"""The differentiators on the ATTAS records (../shared/flight-data; skipped when absent): the segment ends."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fdtool.dsp.differentiate import derivative, smooth_differentiate

DT = 0.04


def _attas(flight_data_dir: Path, name: str) -> tuple[np.ndarray, np.ndarray]:
    from scipy.io import loadmat

    f = flight_data_dir / "jategaonkar" / f"{name}.mat"
    if not f.is_file():
        pytest.skip(f"{f} not found")
    d = loadmat(f)[name]
    return np.radians(d[:, 6:9]), np.radians(d[:, 16:19])  # p q r (rad/s), logged ṗ q̇ ṙ (rad/s²)


@pytest.mark.realdata
def test_ail1_start_is_accurate(flight_data_dir: Path) -> None:
    """Issue 15: at the fAttasAil1 start q̇ was −0.83 rad/s² against 0.02 logged (three glitch samples)."""
    w, wdot = _attas(flight_data_dir, "fAttasAil1")
    q, qdot = w[:, 1], wdot[:, 1]
    raw = derivative(q, DT, ends="raw")
    assert raw[0] == pytest.approx(-0.83, abs=0.01)  # the old end treatment, as the issue measured it
    d = derivative(q, DT)
    assert abs(d[0] - qdot[0]) < 0.02
    first = slice(0, 13)  # 0.5 s
    err = float(np.sqrt(np.mean((d - qdot)[first] ** 2)))
    mid = float(np.sqrt(np.mean((d - qdot)[13:-13] ** 2)))
    assert err < 2.0 * mid  # measured 0.010 against 0.009 in the middle (raw ends: 0.26)
    # the recipe's own differentiator, for the record: 0.19 at the first sample
    _, d17, _ = smooth_differentiate(q, DT, "spencer", "central17")
    assert d17[0] == pytest.approx(0.186, abs=0.005)


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["fAttasAil1", "fAttasElv1", "fAttasRud1"])
def test_attas_ends_within_the_logged_agreement(flight_data_dir: Path, name: str) -> None:
    w, wdot = _attas(flight_data_dir, name)
    d = derivative(w, DT)
    ends = np.r_[np.arange(13), np.arange(w.shape[0] - 13, w.shape[0])]
    edge = np.sqrt(np.mean((d - wdot)[ends] ** 2, axis=0))
    mid = np.sqrt(np.mean((d - wdot)[13:-13] ** 2, axis=0))
    # measured (first and last 0.5 s): at most 4.4× the mid-record disagreement with the logged
    # signals (the Ail1 q end, 0.040 rad/s²: four samples extrapolated), 0.026 elsewhere (raw ends:
    # 0.26 on Ail1 q)
    assert np.all(edge < 5.0 * mid + 0.003)
    assert np.all(edge < 0.045)
