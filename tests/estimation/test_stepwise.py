"""Stepwise regression chooses the true structure and reports its steps."""

from __future__ import annotations

import numpy as np
import pytest

from fdtool.errors import EstimationError
from fdtool.estimation.stepwise import stepwise


def test_recovers_structure() -> None:
    rng = np.random.default_rng(7)
    X = rng.standard_normal((400, 6))
    z = 2.0 * X[:, 0] - 1.0 * X[:, 3] + 0.5 * X[:, 5] + 0.3 + 0.2 * rng.standard_normal(400)
    res = stepwise(X, z, [f"x{i}" for i in range(6)], forced=np.ones((400, 1)))
    assert res.selected == ("x0", "x3", "x5")
    adds = [s["regressor"] for s in res.steps if s["action"] == "add"]
    assert adds[:3] == ["x0", "x3", "x5"]  # strongest first
    chosen = [s for s in res.steps if s["chosen"]]
    assert len(chosen) == 1 and chosen[0]["pse"] == min(s["pse"] for s in res.steps)
    assert all(k in res.steps[1] for k in ("F", "r2", "s", "pse", "included"))
    assert res.steps[-1]["r2"] > 0.95


def test_swr_example_if_present(flight_data_dir) -> None:
    """SIDPAC's synthetic stepwise case: the regressors of non-zero truth are kept."""
    from scipy.io import loadmat

    f = flight_data_dir / "sidpac" / "swr_example.mat"
    if not f.exists():
        pytest.skip("swr_example.mat absent")
    d = loadmat(f)
    X, z, p = d["x"], d["z"].ravel(), d["p_true"].ravel()
    res = stepwise(X, z, [f"x{i}" for i in range(X.shape[1])], forced=np.ones((len(z), 1)))
    truth = {f"x{i}" for i in range(X.shape[1]) if abs(p[i]) > 0}
    assert set(res.selected) == truth


def test_bad_input() -> None:
    with pytest.raises(EstimationError, match="names"):
        stepwise(np.ones((10, 2)), np.ones(10), ["a"])
    with pytest.raises(EstimationError, match="f_out"):
        stepwise(np.ones((10, 1)), np.ones(10), ["a"], f_in=2, f_out=4)
