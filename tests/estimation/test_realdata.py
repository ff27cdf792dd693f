"""Real flights (../shared/flight-data; skipped when absent): Twin Otter and ATTAS.

Plausibility of the estimates in the conventions of the files (elevator trailing
edge down positive): Cm_alpha < 0, Cm_q < 0, Cm_de < 0, Cl_p < 0, Cn_r < 0,
Cn_beta > 0; corrected standard errors at least the conventional ones; the
coefficients fdtool computes match SIDPAC's pre-computed ones.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.estimation import compute_coefficients, estimate
from fdtool.settings import EstimationSettings

from .helpers import ATTAS, load_attas, load_twin_otter

pytestmark = pytest.mark.realdata


def _res(results, model, method="ee"):
    return next(r for r in results if r.model == model and r.method == method)


def _file(root, rel):
    f = root / rel
    if not f.exists():
        pytest.skip(f"{rel} absent")
    return f


def test_twin_otter_coefficients_match_sidpac(flight_data_dir) -> None:
    fl, ac, sid = load_twin_otter(_file(flight_data_dir, "sidpac/totter_lon_020213f1_018.mat"))
    cd = compute_coefficients(fl, ac)
    # SIDPAC columns 61-66: CX CY CZ Cl Cm Cn.  The moments and CY agree to rounding.
    for i, name in ((1, "CY"), (3, "Cl"), (4, "Cm"), (5, "Cn")):
        np.testing.assert_allclose(cd[name], sid[:, i], atol=1e-6 * max(1.0, np.abs(sid[:, i]).max()))
    # CX, CZ: the same time history (columns 11-13) up to a constant, and that constant is the
    # mean difference to the raw accelerometers (columns 53-55): SIDPAC's CX, CZ carry the
    # accelerometer biases that columns 11-13 have removed.  Thrust is removed as here.
    fl_raw, _, _ = load_twin_otter(_file(flight_data_dir, "sidpac/totter_lon_020213f1_018.mat"), raw_accel=True)
    cd_raw = compute_coefficients(fl_raw, ac)
    for i, name in ((0, "CX"), (2, "CZ")):
        d = cd[name] - sid[:, i]
        assert d.std() < 1e-4 and abs(d.mean()) > 1e-3
        assert abs((cd_raw[name] - sid[:, i]).mean()) < 1e-4, name


def test_twin_otter_longitudinal(flight_data_dir) -> None:
    fl, ac, _ = load_twin_otter(_file(flight_data_dir, "sidpac/totter_lon_020213f1_018.mat"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ac, [(fl.t_start, fl.t_end)], EstimationSettings(models=("CZ", "Cm")))
    for method in ("ee", "fd"):
        cm = _res(res, "Cm", method).table
        assert cm.value("Cm_alpha") < 0 and cm.value("Cm_q") < 0 and cm.value("Cm_de") < 0
        assert _res(res, "CZ", method).table.value("CZ_alpha") < 0
    ee = _res(res, "Cm").table
    assert np.all(ee.stderr >= ee.stderr_conventional)
    assert _res(res, "Cm").fit["r2"] > 0.95


def test_attas_longitudinal(flight_data_dir) -> None:
    fl = load_attas(_file(flight_data_dir, "jategaonkar/fAttasElv1.mat"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = estimate(fl, ATTAS, [(fl.t_start, fl.t_end)], EstimationSettings(models=("CZ", "Cm")))
    for method in ("ee", "fd"):
        cm = _res(res, "Cm", method).table
        assert cm.value("Cm_alpha") < 0 and cm.value("Cm_q") < 0 and cm.value("Cm_de") < 0
    assert _res(res, "Cm").fit["r2"] > 0.9


def test_attas_lateral_two_segments(flight_data_dir) -> None:
    fl = load_attas(_file(flight_data_dir, "jategaonkar/fAttasAilRud1.mat"))
    t = fl["p"].time
    gap = int(np.argmax(np.diff(t)))  # aileron run, then rudder run 30 s later
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        flu = fl.resample(25.0)
        res = estimate(flu, ATTAS, [(0.0, t[gap]), (t[gap + 1], t[-1])],
                       EstimationSettings(models=("CY", "Cl", "Cn")))
    for method in ("ee", "fd"):
        cl, cn = _res(res, "Cl", method).table, _res(res, "Cn", method).table
        assert cl.value("Cl_p") < 0 and cl.value("Cl_beta") < 0
        assert cn.value("Cn_r") < 0 and cn.value("Cn_beta") > 0
    assert _res(res, "Cn").table.names[-2:] == ("Cn_0_s1", "Cn_0_s2")
