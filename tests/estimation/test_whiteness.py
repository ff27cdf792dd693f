"""Residual whiteness: the band and the Ljung-Box test on white and coloured sequences."""

from __future__ import annotations

import numpy as np

from fdtool.estimation.whiteness import residual_whiteness


def test_white_noise_passes_and_coloured_noise_fails():
    rng = np.random.default_rng(0)
    p_white = [residual_whiteness(rng.normal(size=1000)).p_value for _ in range(40)]
    # p-values of white noise are uniform: about 5 % below 0.05
    assert np.mean(np.array(p_white) < 0.05) < 0.2
    e = rng.normal(size=1000)
    ar = np.empty(1000)
    ar[0] = e[0]
    for k in range(1, 1000):
        ar[k] = 0.6 * ar[k - 1] + e[k]
    w = residual_whiteness(ar, "q")
    assert w.p_value < 1e-6 and not w.white and w.acf[0] > 0.5
    assert w.bound == np.float64(1.959963984540054) / np.sqrt(1000)


def test_records_are_pooled_without_products_across_joins():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=500), rng.normal(size=500) + 100.0  # different means: removed per record
    w = residual_whiteness([a, b])
    assert w.n == 1000 and abs(w.acf[0]) < 0.15 and w.dof == 25
    d = w.to_dict()
    assert d["white"] == w.white and len(d["acf"]) == 25
