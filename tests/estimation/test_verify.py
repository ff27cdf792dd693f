"""Verification: predicting a maneuver not used in the fit, and Theil's inequality coefficient."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.dynamics import build_model
from fdtool.errors import ConfigError
from fdtool.estimation.output_error import fit_output_error
from fdtool.estimation.verify import predict_maneuver, theil_inequality, verification_table

from .test_output_error import SP, sp_maneuvers


def test_theil_inequality_closed_form():
    z = np.sin(np.linspace(0, 6, 100))
    assert theil_inequality(z, z) == 0.0
    assert theil_inequality(z, np.zeros(100)) == pytest.approx(1.0)
    assert theil_inequality(z, -z) == pytest.approx(1.0)
    assert theil_inequality(z, 0.5 * z) == pytest.approx(0.5 / 1.5)


def test_prediction_of_a_maneuver_not_fitted():
    m, mans = sp_maneuvers(n_man=3, trims=((0.05, 0.0), (0.08, 0.0), (0.065, 0.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = fit_output_error(m, mans[:2])
    p = predict_maneuver(res, mans[2])
    assert p.good and max(p.theil) < 0.2 and all(r > 0.8 for r in p.r2)
    assert set(p.refitted) == {"Z_0", "M_0", "x0_alpha", "x0_q"}  # only the maneuver's nuisance
    none = predict_maneuver(res, mans[2], refit="none")
    assert none.refitted == () and max(none.theil) > max(p.theil)  # the fitted maneuvers' mean trim is off
    # a wrong model predicts badly
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        wrong = fit_output_error(build_model("sp", SP).with_values({"M_de": -3.0}).with_free({"M_de": False}),
                                 mans[:2])  # the control power held at half its value
    assert max(predict_maneuver(wrong, mans[2]).theil) > 2 * max(p.theil)
    rows = verification_table([p, none])
    assert len(rows) == 4 and {"theil", "rms", "r2", "output"} <= set(rows[0])
    assert "Theil U" in p.summary()
    with pytest.raises(ConfigError, match="refit"):
        predict_maneuver(res, mans[2], refit="all")
