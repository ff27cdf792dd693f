"""ATTAS equation-error reproduction (``configs/recipes/attas_regls*.toml``; recipe
``../shared/recipes/attas-regls.md``, Jategaonkar 2015 ``attas_regLS``).

The recipe is implemented here a second time in plain numpy (scipy only to open the .mat files),
step by step as the recipe writes it, with no fdtool estimation code; fdtool's run from the
config, by the command line of ``configs/recipes/README.md``, must give the same 20 estimates
and standard errors to 1e-6 relative.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from .helpers import RECIPES, readme_command, run_readme_command

pytestmark = pytest.mark.realdata

FILES = ("fAttasElv1", "fAttasAil1", "fAttasRud1")
DEG = np.pi / 180.0
#: step 1: instrument biases (m/s², rad/s)
ACC_BIAS = np.array([6.76242e-3, -1.50664e-3, 8.39892e-2])
RATE_BIAS = np.array([1.02555e-3, 3.40891e-3, 9.96192e-4])
BOOM = np.array([13.080, -0.010, -0.027])
ACCEL = np.array([-1.010, 0.886, 0.103])
MREF = np.array([-0.02, -0.01, -0.12])
MASS, IX, IY, IZ, IXZ = 17631.0, 1.33367e5, 2.52687e5, 3.59593e5, 1.14420e4
S, CBAR, BREF = 64.0, 3.159, 10.75
ENG_Y, ENG_Z = 2.990, -0.652
C17 = np.array([0.888888888876, -0.311111111099, 0.113131313125, -0.035353535351, 0.008702408702,
                -0.001554001554, 0.000177600178, -0.000009712510])
SPENCER = np.array([74, 67, 46, 21, 3, -5, -6, -3]) / 320.0
FIVE = np.array([34, 24, 7]) / 96.0


def spencer(x: np.ndarray) -> np.ndarray:
    """Step 3: Spencer's 15-point filter, 5-point (34, 24, 7)/96 at points 4-7 from each end, ends raw."""
    n = x.size
    y = x.copy()
    for i in range(n):
        if 7 <= i <= n - 8:
            y[i] = SPENCER[0] * x[i] + sum(SPENCER[k] * (x[i - k] + x[i + k]) for k in range(1, 8))
        elif 3 <= i <= 6 or n - 7 <= i <= n - 4:
            y[i] = FIVE[0] * x[i] + FIVE[1] * (x[i - 1] + x[i + 1]) + FIVE[2] * (x[i - 2] + x[i + 2])
    return y


def diff17(x: np.ndarray, dt: float) -> np.ndarray:
    """Step 4: 17-point central difference; 5-point (2/3, -1/12) at points 3-9 from each end;
    the first and last 2 points copy the 3rd from their end."""
    n = x.size
    d = np.empty(n)
    for i in range(2, n - 2):
        if 9 <= i <= n - 10:
            d[i] = sum(C17[k - 1] * (x[i + k] - x[i - k]) for k in range(1, 9)) / dt
        else:
            d[i] = (2 / 3 * (x[i + 1] - x[i - 1]) - 1 / 12 * (x[i + 2] - x[i - 2])) / dt
    d[:2] = d[2]
    d[-2:] = d[-3]
    return d


def record(M: np.ndarray) -> dict[str, np.ndarray]:
    """Steps 1-6 on one file: the outputs and regressors of the six models."""
    dt = float(np.median(np.diff(M[:, 0])))
    acc = M[:, 1:4] - ACC_BIAS
    raw_rates = M[:, 6:9] * DEG
    p, q, r = (raw_rates - RATE_BIAS).T
    al, be, V = M[:, 12] * DEG, M[:, 13] * DEG, M[:, 14]
    x, y, z = BOOM
    u = V * np.cos(be) * np.cos(al) + y * r - z * q
    v = V * np.sin(be) + z * p - x * r
    w = V * np.cos(be) * np.sin(al) + x * q - y * p
    Vc = np.sqrt(u**2 + v**2 + w**2)
    alc, bec = np.arctan(w / u), np.arcsin(v / Vc)
    als, bes, Vs = spencer(alc), spencer(bec), spencer(Vc)
    pd_, qd, rd = (diff17(spencer(s), dt) for s in (p, q, r))
    x, y, z = ACCEL
    ax = acc[:, 0] + x * (q**2 + r**2) - y * (p * q - rd) - z * (p * r + qd)
    ay = acc[:, 1] - x * (p * q + rd) + y * (r**2 + p**2) - z * (q * r - pd_)
    az = acc[:, 2] - x * (p * r - qd) - y * (q * r + pd_) + z * (p**2 + q**2)
    qbar = 0.5 * M[:, 33] * V**2  # the airspeed as logged (the recipe does not say which)
    F, dF = M[:, 36] + M[:, 37], M[:, 36] - M[:, 37]
    qS = qbar * S
    CX, CY, CZ = (MASS * ax - F) / qS, MASS * ay / qS, MASS * az / qS
    CD = -CX * np.cos(als) - CZ * np.sin(als)
    CL = CX * np.sin(als) - CZ * np.cos(als)
    Cl = (IX * pd_ - IXZ * rd - IXZ * p * q - (IY - IZ) * q * r) / (qS * BREF)
    Cm = (IY * qd + (p**2 - r**2) * IXZ - p * r * (IZ - IX) - F * ENG_Z) / (qS * CBAR)
    Cn = (IZ * rd - IXZ * pd_ + IXZ * q * r - (IX - IY) * p * q - dF * ENG_Y) / (qS * BREF)
    x, y, z = MREF
    Cl = Cl - CZ * y / BREF + CY * z / BREF
    Cm = Cm - CX * z / CBAR + CZ * x / CBAR
    Cn = Cn - CY * x / BREF + CX * y / BREF
    # step 7: rates of the regressors as logged (the recipe's quirk), V the smoothed CG airspeed
    pu, qu, ru = raw_rates.T
    return {"CD": CD, "CL": CL, "Cm": Cm, "CY": CY, "Cl": Cl, "Cn": Cn, "alpha": als, "beta": bes,
            "phat": pu * BREF / Vs, "qhat": qu * CBAR / Vs, "rhat": ru * BREF / Vs,
            "de": M[:, 21] * DEG, "da": (M[:, 28] - M[:, 27]) / 2 * DEG, "dr": M[:, 29] * DEG}


MODELS = {"CD": ("alpha",), "CL": ("alpha",), "Cm": ("alpha", "qhat", "de"), "CY": ("beta",),
          "Cl": ("beta", "phat", "rhat", "da"), "Cn": ("beta", "phat", "rhat", "dr")}
NAME = {"alpha": "alpha", "beta": "beta", "phat": "p", "qhat": "q", "rhat": "r", "de": "de", "da": "da", "dr": "dr"}


def numpy_attas(folder) -> dict[str, tuple[float, float]]:
    """Steps 1-8: parameter -> (estimate, conventional σ), one intercept per model for all three files."""
    from scipy.io import loadmat

    recs = [record(loadmat(str(folder / f"{f}.mat"))[f]) for f in FILES]
    out = {}
    for coef, regs in MODELS.items():
        X = np.vstack([np.column_stack([d[k] for k in regs] + [np.ones(d[coef].size)]) for d in recs])
        zz = np.concatenate([d[coef] for d in recs])
        theta, *_ = np.linalg.lstsq(X, zz, rcond=None)
        res = zz - X @ theta
        s2 = res @ res / (zz.size - X.shape[1])
        se = np.sqrt(np.diag(s2 * np.linalg.inv(X.T @ X)))
        for k, th, sk in zip(list(regs) + ["0"], theta, se):
            out[f"{coef}_{NAME.get(k, k)}"] = (float(th), float(sk))
    return out


def test_attas_regls_reproduced_by_numpy(flight_data_dir, tmp_path) -> None:
    folder = flight_data_dir / "jategaonkar"
    if not all((folder / f"{f}.mat").exists() for f in FILES):
        pytest.skip("ATTAS files absent")
    out = run_readme_command("attas-regls", flight_data_dir, tmp_path / "attas")
    tab = pd.read_csv(out / "derivatives.csv")
    ref = numpy_attas(folder)
    assert len(tab) == len(ref) == 20
    assert set(tab["parameter"]) == set(ref)
    assert (tab["n"] == 626 + 751 + 751).all()
    for _, row in tab.iterrows():
        th, se = ref[row["parameter"]]
        assert row["value"] == pytest.approx(th, rel=1e-6, abs=1e-12), row["parameter"]
        assert row["stderr"] == pytest.approx(se, rel=1e-6), row["parameter"]
        assert row["stderr_conventional"] == pytest.approx(se, rel=1e-6)
    # the recipe's names beside fdtool's
    names = dict(zip(tab["parameter"], tab["recipe_name"]))
    assert names["Cm_q"] == "Cmq" and names["Cl_0"] == "Cl0" and names["Cn_dr"] == "Cndr"


def test_attas_readme_command_is_documented() -> None:
    cmd = readme_command("attas-regls")
    assert cmd.startswith("fdtool estimate ") and "../shared/flight-data/jategaonkar/fAttasElv1.mat" in cmd
    assert "configs/recipes/attas_regls.toml" in cmd and (RECIPES / "attas_regls_settings.toml").exists()
