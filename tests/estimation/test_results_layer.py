"""The results layer: one covariance policy (closed-form checks), ``conf_int(alpha)``, typed result
fields (and the one-release ``extra`` view), and the compatibility table as a DerivativeTable."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from scipy import stats

from fdtool.estimation import DerivativeTable, EstimationResult, apply_policy, compat_table, t_quantile
from fdtool.estimation.covariance import effective_dof
from fdtool.estimation.frequency import independent_equations

from ..report._results import ols_result


def test_policy_floor_effective_samples_and_dof_closed_form() -> None:
    # parameter 0: corrected σ twice the conventional; parameter 1: "whiter than white" (half of it)
    cov_conv = np.diag([1.0, 4.0])
    cov_col = np.diag([4.0, 1.0])
    n, k = 1000, 3
    pol = apply_policy(cov_col, cov_conv, n, k)
    # rule 1: the second is floored at its conventional σ (2), the first keeps its corrected σ (2)
    # rule 2: N_eff = N (σ_conv/σ)² -> 250 and 1000; rule 3: variance × N_eff/(N_eff − k)
    np.testing.assert_allclose(pol.n_effective, [250.0, 1000.0])
    np.testing.assert_allclose(pol.stderr, [2.0 * math.sqrt(250 / 247), 2.0 * math.sqrt(1000 / 997)], rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(np.diag(pol.cov)), pol.stderr, rtol=1e-12)
    np.testing.assert_allclose(pol.stderr_colored, [2.0, 1.0])
    np.testing.assert_allclose(pol.stderr_conventional, [1.0, 2.0])
    # rule 4: floor(min N_eff) − k, unless a Satterthwaite dof is smaller
    assert pol.dof == 247 and pol.cov_type == "colored"
    assert apply_policy(cov_col, cov_conv, n, k, satterthwaite=np.array([12.7, np.nan])).dof == 12
    assert effective_dof(np.array([2.0]), 3) == 1  # never below one
    # the conventional covariance as it is, with N − k dof
    conv = apply_policy(cov_col, cov_conv, n, k, cov_type="conventional")
    np.testing.assert_allclose(conv.stderr, [1.0, 2.0])
    assert conv.dof == 997


def test_policy_white_scale_counts_independent_data() -> None:
    # a frequency grid 4x finer than 1/T: the conventional variance is 4x too small as a floor
    cov_conv, cov_col = np.diag([1.0]), np.diag([2.0])
    plain = apply_policy(cov_col, cov_conv, 400, 2)
    scaled = apply_policy(cov_col, cov_conv, 100, 2, white_scale=4.0)
    assert plain.stderr[0] == pytest.approx(math.sqrt(2.0) * math.sqrt(200 / 198))
    assert scaled.stderr[0] == pytest.approx(2.0 * math.sqrt(100 / 98))  # floored at the white σ, 2
    # 2 m min(1, Δf T): 50 frequencies 0.02 Hz apart over a 20 s and a 100 s segment
    f = 0.1 + 0.02 * np.arange(50)
    assert independent_equations(f, [20.0, 100.0]) == pytest.approx(2 * 50 * 0.4 + 2 * 50 * 1.0)


def test_t_quantile_is_scipys() -> None:
    assert t_quantile(0.95, 10) == pytest.approx(stats.t.ppf(0.975, 10), rel=1e-14)
    assert t_quantile(0.9, 0) == pytest.approx(stats.norm.ppf(0.95), rel=1e-14)


def test_conf_int_alpha() -> None:
    t = ols_result().table
    np.testing.assert_array_equal(t.conf_int(), t.conf_int(alpha=1 - t.confidence))
    wide, narrow = t.conf_int(alpha=0.01), t.conf_int(alpha=0.10)
    assert np.all(wide[:, 0] < narrow[:, 0]) and np.all(wide[:, 1] > narrow[:, 1])
    np.testing.assert_allclose(narrow[:, 1] - t.values, stats.t.ppf(0.95, t.dof) * t.stderr, rtol=1e-12)
    for bad in (0.0, 1.0, -0.1):
        with pytest.raises(ValueError, match="alpha"):
            t.conf_int(alpha=bad)


def test_typed_fields_and_the_one_release_extra_view() -> None:
    r = ols_result()
    new = EstimationResult(model=r.model, method="ee", table=r.table, segment_slices=((0, 10), (10, 20)),
                           output_unit="1", stderr_colored=r.table.stderr)
    assert new.extra["segment_slices"] == ((0, 10), (10, 20)) and new.extra["output_unit"] == "1"
    old = EstimationResult(model=r.model, method="fd", table=r.table,
                           extra={"segment_index": [0, 0, 1], "agreement": {"with": "ee", "parameters": {}},
                                  "residual_spectrum": [1.0]})
    np.testing.assert_array_equal(old.segment_index, [0, 0, 1])
    assert old.agreement["with"] == "ee" and old.extra["residual_spectrum"] == [1.0]
    assert old.segment_slices == () and old.output_unit == ""


def test_estimator_results_carry_typed_fields() -> None:
    from .helpers import simulate

    from fdtool.estimation import estimate
    from fdtool.settings import EstimationSettings

    fl, ac, _ = simulate(3, duration=12.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, [(fl.t_start, fl.t_end)], EstimationSettings(models=("Cm",)))
    ee, fd = res
    assert ee.segment_slices == ((0, len(ee.measured)),) and ee.output_unit == "1"
    assert ee.agreement["with"] == "fd" and fd.agreement["with"] == "ee"
    assert fd.segment_index is not None and fd.segment_index.shape == fd.frequency_hz.shape
    for r in res:  # the policy's floor, both methods: the reported σ never below the conventional one
        assert np.all(r.table.stderr >= r.table.stderr_conventional * (1 - 1e-12))
        assert r.stderr_colored is not None and r.stderr_colored.shape == r.table.stderr.shape


def test_compat_table_is_a_derivative_table() -> None:
    from fdtool.aircraft import AircraftConfig
    from fdtool.kinematics import reconstruct

    from ..kinematics._truth import make_flight

    fl, _ = make_flight(21, duration_s=12.0, errors={"q_bias": 0.01})
    ac = AircraftConfig(name="t", wing_area_m2=20.0, span_m=10.0, chord_m=2.0, mass_kg=3000.0, Ixx_kgm2=5e3,
                        Iyy_kgm2=8e3, Izz_kgm2=1.2e4)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = reconstruct(fl, ac, segments=[(fl.t_start, fl.t_end)])
    t = compat_table(res)
    assert isinstance(t, DerivativeTable) and t.method == "compat" and t.dof == 0
    assert t.names == tuple(res.table["parameter"])
    det = res.table["determined"].to_numpy(dtype=bool)
    ci = t.conf_int()
    np.testing.assert_allclose(ci[det, 0], res.table["ci_low"].to_numpy(dtype=float)[det], rtol=1e-9, atol=1e-15)
    np.testing.assert_allclose(ci[det, 1], res.table["ci_high"].to_numpy(dtype=float)[det], rtol=1e-9, atol=1e-15)
    assert t.value("q_bias") == pytest.approx(0.01, abs=4 * t.se("q_bias"))
