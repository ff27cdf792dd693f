"""Reproduction of SIDPAC's F-18 HARV data-compatibility analyses (``compat_lon_demo``, ``compat_lat_demo``).

fdtool, run by the commands of ``configs/recipes/README.md`` (the ``sidpac_lon`` /
``sidpac_lat`` presets, the HARV file read by fdtool's MATLAB reader and mapped by
column number), against an independent plain-numpy implementation of the same set-up
(``_sidpac_reference``) that reads SIDPAC's own input matrices: every estimate and
Cramér–Rao bound agrees to better than 1e-4 relative (measured: 4e-6 at worst, the a_z
bias and the a_x bound), and the initial states to 1e-6.

SIDPAC's saved estimates are not in these copies of the files, so they cannot be
compared; what the files keep of the saved run is its initial state ``x0``, which
differs from the public code's smoothed start (``test_saved_initial_state_is_not_the_public_codes``).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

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


_REFERENCE: dict[tuple[str, str], dict] = {}


def _reference(path, setup: str, x0=None) -> dict:
    """The independent implementation's result on SIDPAC's own input matrices (cached for the default x0)."""
    if x0 is not None:
        _, fdata, dt = load_sidpac_compat(path)
        return estimate(setup, *sidpac_arrays(fdata), dt, x0=x0)
    key = (str(path), setup)
    if key not in _REFERENCE:
        _, fdata, dt = load_sidpac_compat(path)
        _REFERENCE[key] = estimate(setup, *sidpac_arrays(fdata), dt)
    return _REFERENCE[key]


def _as_sidpac(name: str, value: float) -> float:
    """fdtool's value in SIDPAC's convention: a bias is a correction (opposite sign), a scale factor a fraction."""
    return value - 1.0 if name.endswith("scf") else -value


def test_saved_initial_state_is_not_the_public_codes(flight_data_dir):
    """The files' x0 (from SIDPAC's saved run) differs from the public code's 2 Hz smoothed start.

    That is the "slightly different version" of the recipe: with the saved x0 instead of the
    public one the longitudinal a_z bias moves by 51 % (4.4 CRB) and the θ scale factor by 6 %.
    """
    from scipy.io import loadmat

    path = _file(flight_data_dir, "lon")
    saved = loadmat(str(path))["x0"].ravel() * np.array([FT, FT, FT, 1.0, 1.0, 1.0])
    ref = _reference(path, "lon")
    assert abs(saved[2] - ref["x0"][2]) > 0.05  # w0: 34.78 m/s saved, 34.69 public
    other = _reference(path, "lon", x0=saved)
    k = ref["params"].index("az bias")
    assert abs(other["value"][k] - ref["value"][k]) > 3 * ref["crb"][k]


def _readme_command(repo_dir, heading: str) -> str:
    """The one command line in the fenced sh block directly under ``## heading`` of configs/recipes/README.md."""
    text = (repo_dir / "configs" / "recipes" / "README.md").read_text(encoding="utf-8")
    section = text.split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    block = section.split("```sh\n", 1)[1].split("```", 1)[0]
    lines = [ln for ln in block.splitlines() if ln.strip()]
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("setup", ["lon", "lat"])
def test_recipe_command_reproduces_sidpac(flight_data_dir, repo_dir, tmp_path, monkeypatch, setup):
    """The README's command (config + settings, the file read by fdtool's MATLAB reader) against the reference."""
    import json
    import shlex

    from fdtool.cli.main import main

    path = _file(flight_data_dir, setup)
    cmd = _readme_command(repo_dir, f"sidpac-compat: {setup}")
    argv = [str(tmp_path / "out") if a == "DIR" else a for a in shlex.split(cmd)]
    assert argv[0] == "fdtool" and "../shared/flight-data/sidpac/" + path.name in argv
    argv = [str(path) if a.endswith(path.name) else a for a in argv[1:]]  # wherever the data are here
    monkeypatch.chdir(repo_dir)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            main(argv)
        except SystemExit as e:
            assert e.code in (0, None)
    out = json.loads((tmp_path / "out" / "compat.json").read_text())
    assert out["info"]["converged"] and out["info"]["model"]["preset"] == f"sidpac_{setup}"
    ref = _reference(path, setup)
    assert [r["parameter"] for r in out["parameters"]] == [NAMES[n] for n in ref["params"]]
    rows = {r["parameter"]: r for r in out["parameters"]}
    for name, v, crb in zip(ref["params"], ref["value"], ref["crb"]):
        row = rows[NAMES[name]]
        assert row["determined"]
        # the recipe's own name beside fdtool's (SIDPAC's p_names: "alf scf", "the scf", "bta scf")
        assert row["recipe_name"].replace("alf", "alpha").replace("the ", "theta ").replace("bta", "beta") == name
        assert _as_sidpac(name, row["value"]) == pytest.approx(v, rel=1e-4), name
        assert row["stderr_conventional"] == pytest.approx(crb, rel=1e-4), name
    # the fixed initial states are the reference's smoothed start values (the integrated states only)
    x0 = {r["state"]: r for r in out["initial_states"]}
    for k, st in enumerate(("u", "v", "w", "phi", "theta", "psi")):
        if st in x0:
            assert x0[st]["fixed"] and x0[st]["value"] == pytest.approx(ref["x0"][k], rel=1e-6, abs=1e-9), st
    # the output noise the fit found is the reference's
    np.testing.assert_allclose([out["info"]["noise_std"][c] ** 2 for c in out["info"]["outputs"]], ref["R"],
                               rtol=1e-4)
    # every standard error is reported, and those well above the CRB say why
    for row in out["parameters"]:
        assert row["stderr"] >= row["stderr_conventional"] > 0
        assert (row["stderr_ratio"] > 3) == ("Cramer-Rao" in row["note"]), row["parameter"]
        # a correction the data do not establish is reported, not applied (compat.apply_significant_only)
        assert row["note"].startswith("not applied") == (not row["significant"]), row["parameter"]
        if row["note"]:
            assert any(k in row["note"] for k in ("residual colour", "model error", "noise on the measured inputs"))
    assert out["info"]["stderr_explained"] == [r["note"] for r in out["parameters"] if r["stderr_ratio"] > 3]
