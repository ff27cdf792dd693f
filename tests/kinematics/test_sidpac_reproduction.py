"""Reproduction of SIDPAC's F-18 HARV data-compatibility analyses (``compat_lon_demo``, ``compat_lat_demo``).

fdtool, run with the ``sidpac_lon`` / ``sidpac_lat`` presets, against an independent
plain-numpy implementation of the same set-up (``_sidpac_reference``) that reads
SIDPAC's own input matrices: every estimate and Cramér–Rao bound agrees to better than
1e-4 relative (measured: 4e-6 at worst, the a_z bias and the a_x bound), and the
initial states to rounding.

SIDPAC's saved estimates are not in these copies of the files, so they cannot be
compared; what the files keep of the saved run is its initial state ``x0``, which
differs from the public code's smoothed start (``test_saved_initial_state_is_not_the_public_codes``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from fdtool.kinematics import reconstruct
from fdtool.settings import CompatSettings

from ._real import FT, load_sidpac_compat
from ._sidpac_reference import estimate, sidpac_arrays

pytestmark = pytest.mark.realdata

#: SIDPAC's parameter names -> fdtool's
NAMES = {"ax bias": "ax_bias", "ay bias": "ay_bias", "az bias": "az_bias", "p bias": "p_bias", "q bias": "q_bias",
         "r bias": "r_bias", "alpha scf": "alpha_scale", "beta scf": "beta_scale", "phi scf": "phi_scale",
         "theta scf": "theta_scale", "psi scf": "psi_scale"}


def _file(flight_data_dir, setup: str):
    path = flight_data_dir / "sidpac" / f"compat_{setup}_example.mat"
    if not path.exists():
        pytest.skip(f"{path} not found")
    return path


def _as_sidpac(name: str, value: float) -> float:
    """fdtool's value in SIDPAC's convention: a bias is a correction (opposite sign), a scale factor a fraction."""
    return value - 1.0 if name.endswith("scf") else -value


@pytest.mark.parametrize("setup", ["lon", "lat"])
def test_fdtool_reproduces_the_independent_sidpac_implementation(flight_data_dir, setup):
    fl, fdata, dt = load_sidpac_compat(_file(flight_data_dir, setup))
    ref = estimate(setup, *sidpac_arrays(fdata), dt)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = reconstruct(fl, None, CompatSettings(preset=f"sidpac_{setup}"))
    assert res.info["converged"]
    tb = res.table.set_index("parameter")
    assert list(tb.index) == [NAMES[n] for n in ref["params"]]
    for name, v, crb in zip(ref["params"], ref["value"], ref["crb"]):
        row = tb.loc[NAMES[name]]
        assert row["determined"]
        assert _as_sidpac(name, row["value"]) == pytest.approx(v, rel=1e-4), name
        assert row["stderr_conventional"] == pytest.approx(crb, rel=1e-4), name
    # the fixed initial states are the reference's smoothed start values (the integrated states only)
    x0 = res.initial_states.set_index("state")["value"]
    order = ("u", "v", "w", "phi", "theta", "psi")
    for k, st in enumerate(order):
        if st in x0.index:
            assert x0[st] == pytest.approx(ref["x0"][k], rel=1e-9, abs=1e-12), st
    # the output noise the fit found is the reference's
    np.testing.assert_allclose([res.info["noise_std"][c] ** 2 for c in res.info["outputs"]], ref["R"], rtol=1e-4)
    # every standard error is reported, and the ones well above the CRB say why
    for _, row in res.table.iterrows():
        assert row["stderr"] >= row["stderr_conventional"] > 0
        assert (row["stderr_ratio"] > 3) == bool(row["note"]), row["parameter"]
        if row["note"]:
            assert any(k in row["note"] for k in ("residual colour", "model error", "noise on the measured inputs"))
    assert res.info["stderr_explained"] == [n for n in res.table["note"] if n]


def test_saved_initial_state_is_not_the_public_codes(flight_data_dir):
    """The files' x0 (from SIDPAC's saved run) differs from the public code's 2 Hz smoothed start.

    That is the "slightly different version" of the recipe: with the saved x0 instead of the
    public one the longitudinal a_z bias moves by 51 % (4.4 CRB) and the θ scale factor by 6 %.
    """
    from scipy.io import loadmat

    path = _file(flight_data_dir, "lon")
    fl, fdata, dt = load_sidpac_compat(path)
    saved = loadmat(str(path))["x0"].ravel() * np.array([FT, FT, FT, 1.0, 1.0, 1.0])
    ref = estimate("lon", *sidpac_arrays(fdata), dt)
    assert abs(saved[2] - ref["x0"][2]) > 0.05  # w0: 34.78 m/s saved, 34.69 public
    other = estimate("lon", *sidpac_arrays(fdata), dt, x0=saved)
    k = ref["params"].index("az bias")
    assert abs(other["value"][k] - ref["value"][k]) > 3 * ref["crb"][k]
