"""Unstable short-period reproduction (``configs/recipes/uac_regls*.toml``; recipe
``../shared/recipes/uac-regls.md``, Jategaonkar 2015 ``uAC_regLS``).

The two regressions are done here a second time in plain numpy (the 17-point differentiator of
the ATTAS test); fdtool's run from the config, by the command line of ``configs/recipes/README.md``,
must give the same six estimates and standard errors to 1e-6 relative.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from .helpers import readme_command, run_readme_command
from .test_attas_regls import diff17

pytestmark = pytest.mark.realdata

FILE = "unStabAC_sim_header.asc"


def numpy_uac(path) -> dict[str, tuple[float, float]]:
    """Parameter -> (estimate, conventional σ) of the Z and M rows, no intercepts."""
    T, _, W, Q, DE, AZ = np.loadtxt(path, skiprows=6).T
    X = np.column_stack([W, Q, DE])
    out = {}
    for row, z in (("Z", AZ), ("M", diff17(Q, float(np.median(np.diff(T)))))):
        theta, *_ = np.linalg.lstsq(X, z, rcond=None)
        res = z - X @ theta
        s2 = res @ res / (z.size - 3)
        se = np.sqrt(np.diag(s2 * np.linalg.inv(X.T @ X)))
        for name, th, sk in zip(("w", "q", "de"), theta, se):
            out[f"{row}_{name}"] = (float(th), float(sk))
    return out


def test_uac_regls_reproduced_by_numpy(flight_data_dir, tmp_path) -> None:
    path = flight_data_dir / "jategaonkar" / FILE
    if not path.exists():
        pytest.skip(f"{FILE} absent")
    out = run_readme_command("uac-regls", flight_data_dir, tmp_path / "uac")
    tab = pd.read_csv(out / "derivatives.csv")
    ref = numpy_uac(path)
    assert sorted(tab["parameter"]) == sorted(ref)
    assert (tab["n"] == 251).all()
    for _, row in tab.iterrows():
        th, se = ref[row["parameter"]]
        assert row["value"] == pytest.approx(th, rel=1e-6), row["parameter"]
        assert row["stderr"] == pytest.approx(se, rel=1e-6), row["parameter"]
    assert dict(zip(tab["parameter"], tab["recipe_name"]))["M_de"] == "Meta"
    # the record is noise-free: a_z is fitted to rounding, q_dot to the differentiator's error
    assert tab.loc[tab["model"] == "Z", "r2"].iloc[0] > 1 - 1e-9


def test_uac_readme_command_is_documented() -> None:
    cmd = readme_command("uac-regls")
    assert cmd.startswith("fdtool estimate ../shared/flight-data/jategaonkar/unStabAC_sim_header.asc ")
    assert "configs/recipes/uac_regls.toml" in cmd and "configs/recipes/uac_regls_settings.toml" in cmd
