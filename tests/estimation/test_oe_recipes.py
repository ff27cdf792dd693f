"""The output-error reproductions of ../shared/recipes/jategaonkar-oem.md against independent implementations.

Each test runs fdtool from the recipe's config and settings (``configs/recipes/``), the
way ``configs/recipes/README.md`` runs it (the command under the recipe's heading, the
``fdtool estimate`` pipeline: read, map, resample, estimate, write ``derivatives.csv``), and an independent plain-numpy implementation of the
same set-up written here: the data loaded with numpy/scipy, the model equations written
out, its own RK4 (inputs averaged at the half steps, as FVSysID's ``ruku4``), its own
Gauss–Newton with the diagonal R relaxed each iteration on forward-difference
sensitivities, and central differences for the final σ (forward differences are not
accurate enough for σ: CL_0 and CL_u are nearly collinear, V/V0 ≈ 1, and the
ill-conditioned information matrix amplifies their error to 2e-4).  Every estimate and Cramér–Rao standard error must agree to about 1e-4
relative.
"""

from __future__ import annotations

import math
import shlex
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import scipy.io as sio

from fdtool.cli.main import main

pytestmark = pytest.mark.realdata

D2R = math.pi / 180.0
RTOL = 1e-4


def rk4(f, x0, U, dt):
    """States at the samples of ẋ = f(x, u), inputs averaged between samples at the half steps."""
    n = U.shape[0]
    X = np.empty((n, len(x0)))
    x = np.array(x0, dtype=float)
    for k in range(n):
        X[k] = x
        if k == n - 1:
            break
        u1, u2 = U[k], U[k + 1]
        um = 0.5 * (u1 + u2)
        k1 = f(x, u1)
        k2 = f(x + 0.5 * dt * k1, um)
        k3 = f(x + 0.5 * dt * k2, um)
        k4 = f(x + dt * k3, u2)
        x = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return X


def jacobian(sim, theta, central=True):
    """d(outputs)/d(theta) by central (steps 1e-5 max(|theta|, 1)) or forward (1e-7) differences."""
    cols = []
    y0 = None if central else sim(theta)
    for j in range(theta.size):
        h = (1e-5 if central else 1e-7) * max(abs(theta[j]), 1.0)
        tp, tm = theta.copy(), theta.copy()
        tp[j] += h
        tm[j] -= h
        cols.append((sim(tp) - sim(tm)) / (2 * h) if central else (sim(tp) - y0) / h)
    return np.stack(cols, axis=-1)


def gauss_newton(sim, Z, theta0, max_iter=40):
    """ML output error, diagonal R: returns the estimates and their Cramér–Rao standard errors."""
    theta = np.array(theta0, dtype=float)

    def cost(th):
        V = Z - sim(th)
        r = np.mean(V * V, axis=0)
        return V, r, float(np.sum(np.log(r)))

    V, r, c = cost(theta)
    for _ in range(max_iter):
        # forward differences steer the iterations (their error moves the optimum by far less than 1e-4 σ);
        # the standard errors at the end take central ones
        J = jacobian(sim, theta, central=False)
        W = 1.0 / r
        F = np.einsum("nip,i,niq->pq", J, W, J)
        G = np.einsum("nip,i,ni->p", J, W, V)
        step = np.linalg.solve(F, G)
        sig = np.sqrt(np.diag(np.linalg.inv(F)))
        for _ in range(10):  # halve the step while the likelihood does not improve
            V1, r1, c1 = cost(theta + step)
            if c1 <= c:
                break
            step = step / 2
        theta = theta + step
        V, r, c = V1, r1, c1
        if np.max(np.abs(step) / sig) < 1e-7:
            break
    J = jacobian(sim, theta)
    F = np.einsum("nip,i,niq->pq", J, 1.0 / np.mean(V * V, axis=0), J)
    return theta, np.sqrt(np.diag(np.linalg.inv(F)))


def readme_command(repo: Path, heading: str) -> list[str]:
    """The words of the command under ``## heading`` of configs/recipes/README.md."""
    text = (repo / "configs" / "recipes" / "README.md").read_text()
    block = text.split(f"## {heading}\n", 1)[1].lstrip("\n")
    assert block.startswith("```sh\n"), f"## {heading} is not followed directly by a sh block"
    return shlex.split(block[len("```sh\n"):].split("```", 1)[0].replace("\\\n", " "))


def run_fdtool(repo: Path, data: Path, heading: str, out: Path, monkeypatch) -> pd.DataFrame:
    """Run the README's command of ``heading`` (from the repository root, ``../shared/flight-data`` the
    fixture's folder, ``DIR`` = ``out``) and return fdtool's rows of ``derivatives.csv``."""
    words = readme_command(repo, heading)
    assert words[:2] == ["fdtool", "estimate"]
    args = [w.replace("../shared/flight-data", str(data)) if w.startswith("../shared/flight-data") else
            (str(out) if w == "DIR" else w) for w in words[1:]]
    monkeypatch.chdir(repo)
    try:
        main(args + ["--no-figures"])
    except SystemExit as e:  # a failure exits non-zero with its one-line error on stderr
        assert e.code in (0, None), f"fdtool {' '.join(args)} exited {e.code}"
    frame = pd.read_csv(out / "derivatives.csv", keep_default_na=False, na_values=[""])
    assert list(frame.columns[:3]) == ["model", "parameter", "recipe_name"]
    assert set(frame["method"]) == {"oe"}
    return frame


def compare(frame: pd.DataFrame, names, theta, sigma, convert=None):
    assert list(frame["parameter"]) == list(names)
    rows = frame.set_index("parameter")
    for n, v, s in zip(names, theta, sigma):
        fv, fs = float(rows.at[n, "value"]), float(rows.at[n, "stderr_conventional"])
        if convert and n in convert:
            fv = convert[n](fv)
        assert fv == pytest.approx(v, rel=RTOL, abs=RTOL * s), f"{n}: fdtool {fv!r}, independent {v!r}"
        assert fs == pytest.approx(s, rel=RTOL), f"sigma of {n}: fdtool {fs!r}, independent {s!r}"
    # the table's sigma is the Cramér–Rao bound, as the recipe reports it
    assert set(frame["cov_type"]) == {"conventional"}
    assert np.allclose(frame["stderr"], frame["stderr_conventional"], rtol=1e-12)


def test_hfb320_output_error(flight_data_dir, repo_dir, tmp_path, monkeypatch):
    """Test case 4: nonlinear longitudinal model with thrust, x0 fixed, RK4 at the data rate."""
    path = flight_data_dir / "jategaonkar" / "hfb320_1_10.asc"
    d = np.loadtxt(path)
    U = d[:, [1, 3]]                       # elevator (rad), thrust (N)
    Z = d[:, [4, 5, 6, 7, 8, 9, 10]]       # V, alpha, theta, q, qdot, ax, az
    g, SbyM, ScbyIy, lTbyIy, V0, m, sT, rho, cbar2 = 9.80665, 4.0280e-3, 8.0027e-4, -7.0153e-6, 104.67, 7472.0, \
        0.0524, 0.792, 1.215
    x0 = np.array([106.023, 0.111685, 0.104887, -0.00332659])

    def coeffs(th, V, al, q, de):
        CD = th[0] + th[1] * V / V0 + th[2] * al
        CL = th[3] + th[4] * V / V0 + th[5] * al
        Cm = th[6] + th[7] * V / V0 + th[8] * al + th[9] * q * cbar2 / V0 + th[10] * de
        return CD, CL, Cm

    def sim(th):
        def f(x, u):
            V, al, the, q = x
            de, F = u
            qb = 0.5 * rho * V * V
            CD, CL, Cm = coeffs(th, V, al, q, de)
            return np.array([-SbyM * qb * CD + F * math.cos(al + sT) / m + g * math.sin(al - the),
                             -SbyM * qb / V * CL - F * math.sin(al + sT) / (m * V) + q + g * math.cos(al - the) / V,
                             q,
                             ScbyIy * qb * Cm + lTbyIy * F])
        X = rk4(f, x0, U, 0.1)
        V, al, the, q = X.T
        de, F = U.T
        qb = 0.5 * rho * V * V
        CD, CL, Cm = coeffs(th, V, al, q, de)
        CX = CL * np.sin(al) - CD * np.cos(al)
        CZ = -CL * np.cos(al) - CD * np.sin(al)
        return np.column_stack([V, al, the, q, ScbyIy * qb * Cm + lTbyIy * F,
                                qb * SbyM * CX + F * math.cos(sT) / m, qb * SbyM * CZ - F * math.sin(sT) / m])

    start = [5.67516e-03, 7.72612e-03, 6.74256e-01, -3.18267e-01, 2.60317e-01, 5.37576e+00,
             4.98218e-02, 1.89182e-02, -4.98586e-01, -2.58439e+01, -9.90687e-01]
    theta, sigma = gauss_newton(sim, Z, start)
    names = ["CD_0", "CD_u", "CD_alpha", "CL_0", "CL_u", "CL_alpha", "Cm_0", "Cm_u", "Cm_alpha", "Cm_q", "Cm_de"]
    frame = run_fdtool(repo_dir, flight_data_dir, "hfb320-oem", tmp_path / "out", monkeypatch)
    compare(frame, names, theta, sigma)
    assert dict(zip(frame["parameter"], frame["recipe_name"]))["CD_u"] == "CDV"


def _attas(path: Path, name: str) -> np.ndarray:
    return sio.loadmat(str(path))[name]


def test_attas_lateral_output_error(flight_data_dir, repo_dir, tmp_path, monkeypatch):
    """Test case 1: linear p, r model, measured beta as an input, five outputs with biases, x0 = 0."""
    jd = flight_data_dir / "jategaonkar"
    d = _attas(jd / "fAttasAilRud1.mat", "fAttasAilRud1")  # exactly fAttasAil1 followed by fAttasRud1
    U = np.column_stack([(d[:, 28] - d[:, 27]) * 0.5 * D2R, d[:, 29] * D2R, d[:, 13] * D2R])
    Z = np.column_stack([d[:, 16] * D2R, d[:, 18] * D2R, d[:, 2], d[:, 6] * D2R, d[:, 8] * D2R])

    def sim(th):
        Lp, Lr, Lda, Ldr, Lb, Np, Nr, Nda, Ndr, Nb, Yp, Yr, Yda, Ydr, Yb, bx1, bx2, by1, by2, by3, by4, by5 = th
        A = np.array([[Lp, Lr], [Np, Nr]])
        B = np.array([[Lda, Ldr, Lb], [Nda, Ndr, Nb]])
        bx = np.array([bx1, bx2])
        X = rk4(lambda x, u: A @ x + B @ u + bx, [0.0, 0.0], U, 0.04)
        pdot = X @ A[0] + U @ B[0]
        rdot = X @ A[1] + U @ B[1]
        ay = X @ np.array([Yp, Yr]) + U @ np.array([Yda, Ydr, Yb])
        return np.column_stack([pdot + by1, rdot + by2, ay + by3, X[:, 0] + by4, X[:, 1] + by5])

    start = [-3.53744, 0.475534, -4.93279, 0.73334, -4.34076, -0.086939, -0.169526, -0.192049, -0.74855,
             1.55155, 0.0364, 2.130, 0.740, 2.279, -5.193] + [0.02] * 7
    theta, sigma = gauss_newton(sim, Z, start)
    names = ["L_p", "L_r", "L_da", "L_dr", "L_beta", "N_p", "N_r", "N_da", "N_dr", "N_beta", "ay_p", "ay_r",
             "ay_da", "ay_dr", "ay_beta", "L_0", "N_0", "pdot_0", "rdot_0", "ay_0", "p_0", "r_0"]
    frame = run_fdtool(repo_dir, flight_data_dir, "attas-tc1-oem", tmp_path / "out", monkeypatch)
    assert set(frame["n"]) == {len(Z)}
    compare(frame, names, theta, sigma)


def test_attas_short_period_output_error(flight_data_dir, repo_dir, tmp_path, monkeypatch):
    """Test case 11: two maneuvers, shared Z0/M0, both started from the first sample of fAttasElv1."""
    jd = flight_data_dir / "jategaonkar"
    recs = [_attas(jd / f"{n}.mat", n) for n in ("fAttasElv1", "fAttasElv2")]
    x0 = np.array([recs[0][0, 12] * D2R, recs[0][0, 7] * D2R])

    def sim(th):
        Z0, Za, Zq, Zde, M0, Ma, Mq, Mde = th
        A = np.array([[Za, 1.0 + Zq], [Ma, Mq]])  # the book's (1 + Zq)
        B = np.array([Zde, Mde])
        b = np.array([Z0, M0])
        out = []
        for d in recs:
            U = d[:, [21]] * D2R
            out.append(rk4(lambda x, u: A @ x + B * u[0] + b, x0, U, 0.04))
        return np.concatenate(out)

    Z = np.concatenate([np.column_stack([d[:, 12] * D2R, d[:, 7] * D2R]) for d in recs])
    start = [-2.52504e-03, -2.13832e-01, 2.78189e-02, 1.66147e-01, 2.71618e-01, -2.73646e+00, -1.08034e+00,
             -3.18940e+00]
    theta, sigma = gauss_newton(sim, Z, start)
    names = ["Z_0", "Z_alpha", "Z_q", "Z_de", "M_0", "M_alpha", "M_q", "M_de"]
    frame = run_fdtool(repo_dir, flight_data_dir, "attas-tc11-oem", tmp_path / "out", monkeypatch)
    assert set(frame["n"]) == {len(Z)}  # both maneuvers, every sample
    # fdtool's Z_q is the whole coefficient of q: the book's Zq is Z_q - 1 (same standard error)
    compare(frame, names, theta, sigma, convert={"Z_q": lambda v: v - 1.0})


def test_recipe_readme_commands(repo_dir):
    """configs/recipes/README.md has the three commands, each under its heading, naming existing configs."""
    for head in ("hfb320-oem", "attas-tc1-oem", "attas-tc11-oem"):
        words = readme_command(repo_dir, head)
        assert words[:3] == ["fdtool", "estimate", words[2]] and words[2].startswith("../shared/flight-data/")
        for word in words:
            if word.startswith("configs/"):
                assert (repo_dir / word).exists(), word
        assert words[words.index("--out") + 1] == "DIR"
