"""Frequency-domain regression: exactness, seed 000's F-4 study (small sample), bad input.

The helpers ``f4_matrices`` and ``simulate_f4`` are also used by
``benchmarks/accuracy_fd.py`` (the 50-seed × 4-noise-level Monte Carlo).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy import signal

from fdtool.errors import ConfigError, EstimationError, IdentifiabilityWarning
from fdtool.estimation.frequency import fit_frequency_domain, fit_state_space_row, frequency_grid

G_FT = 32.174  # ft/s²
STATES = ("alpha", "u", "q", "theta")
#: seed 000 Table 5 "true values" (reference-models.md); Zq as recomputed there (0.9966).
F4_TRUTH = {"Z_alpha": -0.534, "Z_u": -1.27e-4, "Z_q": 0.9966, "Z_de": -0.056,
            "X_alpha": 27.24, "X_u": -0.012, "M_alpha": -7.74, "M_u": -2.6e-3, "M_q": -0.7173,
            "M_de": -11.3853}
#: seed 000 Table 5: σ of the estimation error of Zα, Mα, Mq, Mδ at 5/10/20 % noise.
SEED_SIGMA = {0.05: (0.019, 0.067, 0.022, 0.102), 0.10: (0.041, 0.128, 0.042, 0.193),
              0.20: (0.077, 0.264, 0.088, 0.402)}
DT = 0.01  # 100 Hz
DURATION = 15.0
F_BAND = frequency_grid(0.1, 2.0, 0.02)  # the EstimationSettings defaults


def f4_matrices() -> tuple[np.ndarray, np.ndarray]:
    """Linear F-4 longitudinal model (seed 000 eq. 33, nominal), states α rad, u ft/s, q rad/s, θ rad.

    ``Xδ = −q̄ S C_Dδe / m`` = 12.38 ft/s²/rad is computed from Table 2 (the seed's
    Table 5 does not list it); ``Xθ = −g``, ``Zθ = Mθ = 0`` in level flight.
    """
    t = F4_TRUTH
    A = np.array([[t["Z_alpha"], t["Z_u"], t["Z_q"], 0.0],
                  [t["X_alpha"], t["X_u"], 0.0, -G_FT],
                  [t["M_alpha"], t["M_u"], t["M_q"], 0.0],
                  [0.0, 0.0, 1.0, 0.0]])
    B = np.array([[t["Z_de"]], [283.2 * 530 * 0.1 / (39000 / G_FT)], [t["M_de"]], [0.0]])
    return A, B


def f4_doublets(t: np.ndarray, amp_deg: float = 2.0, starts: tuple[float, ...] = (1.0, 7.0),
                half_width: float = 0.5, ramp: float = 0.1) -> np.ndarray:
    """Stabilator doublets (rad) with a finite actuator rate (``ramp`` s per transition)."""
    d = np.zeros_like(t)
    for t1 in starts:
        knots = [t1, t1 + ramp, t1 + half_width, t1 + half_width + 2 * ramp, t1 + 2 * half_width + ramp,
                 t1 + 2 * half_width + 2 * ramp]
        d += np.interp(t, knots, [0, 1, 1, -1, -1, 0], left=0, right=0)
    return np.deg2rad(amp_deg) * d


def simulate_f4(seed: int, noise_level: float, dt: float = DT, duration: float = DURATION
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """States (N, 4) with seed 000's noise model and the noise-free input (N,).

    The input is piecewise linear, so ``scipy.signal.lsim`` with first-order hold
    is the exact discretisation of the continuous model.  (With a zero-order hold
    the sampled input represents a signal shifted by dt/2, which biases Mδ by
    ~0.7 % at 50 Hz — an artefact of the simulation, not of the estimator.)
    Noise: Gaussian on every state, none on the control, σ_j = level (max_j − min_j)/3
    (seed 000 eq. 35).
    """
    n = int(round(duration / dt)) + 1
    t = np.arange(n) * dt
    d = f4_doublets(t)
    A, B = f4_matrices()
    _, _, x = signal.lsim(signal.StateSpace(A, B, np.eye(4), np.zeros((4, 1))), d, t, interp=True)
    sigma = noise_level * (x.max(axis=0) - x.min(axis=0)) / 3.0
    rng = np.random.default_rng(seed)
    return t, x + rng.standard_normal(x.shape) * sigma, d


def fit_f4(x: np.ndarray, d: np.ndarray, dt: float = DT, freqs: np.ndarray = F_BAND, **kw):
    """The α̇ and q̇ rows as in seed 000 Table 5 (regressors α, u, q, δ)."""
    regs = ["alpha", "u", "q", "de"]
    su = ["rad", "ft/s", "rad/s", "rad"]
    ra = fit_state_space_row(x, d[:, None], dt, freqs, STATES, ["de"], "alpha", regressors=regs,
                             state_units=su, emit_warnings=False, **kw)
    rq = fit_state_space_row(x, d[:, None], dt, freqs, STATES, ["de"], "q", regressors=regs,
                             state_units=su, emit_warnings=False, **kw)
    return ra, rq


# ---------------------------------------------------------------------------------------------


def test_noise_free_regression_is_exact() -> None:
    rng = np.random.default_rng(3)
    n, dt = 600, 0.02
    t = np.arange(n) * dt
    X = np.column_stack([np.sin(2 * np.pi * 0.3 * t) + 0.2 * rng.standard_normal(n),
                         np.cos(2 * np.pi * 0.7 * t) * np.exp(-0.1 * t), rng.standard_normal(n) * 1e-3])
    theta = np.array([-0.4, -2.7, 580.0])
    y = X @ theta + 0.025  # the bias is removed exactly with the means
    r = fit_frequency_domain(X, y, dt, frequency_grid(0.1, 2.0, 0.05), ["Cm_alpha", "Cm_q", "Cm_de"], model="Cm")
    np.testing.assert_allclose(r.table.values, theta, rtol=1e-10)
    assert r.method == "fd" and r.table.method == "fd"
    assert r.fit["r2"] == pytest.approx(1.0, abs=1e-12)
    assert "Cm_0" not in r.table  # zero frequency excluded: the bias is not identifiable here
    np.testing.assert_allclose(r.residuals, 0, atol=1e-10 * np.max(np.abs(r.measured)))


def test_two_segments_stack_and_match_truth() -> None:
    rng = np.random.default_rng(4)
    segs_X, segs_y = [], []
    theta = np.array([1.5, -0.3])
    for n, bias in ((500, 1.0), (700, -3.0)):
        X = rng.standard_normal((n, 2)).cumsum(axis=0) * 0.05
        segs_X.append(X)
        segs_y.append(X @ theta + bias)  # each segment its own trim
    r = fit_frequency_domain(segs_X, segs_y, 0.02, frequency_grid(0.1, 1.5, 0.05), ["a", "b"],
                             segment_times=((0.0, 10.0), (20.0, 34.0)))
    np.testing.assert_allclose(r.table.values, theta, rtol=1e-10)
    assert r.fit["n_segments"] == 2 and r.segments == ((0.0, 10.0), (20.0, 34.0))
    assert r.measured.shape == (2 * frequency_grid(0.1, 1.5, 0.05).size,)


def test_state_space_rows_noise_free() -> None:
    # No numerical differentiation: jω·Z(ω) with the boundary terms estimated.
    t, x, d = simulate_f4(0, 0.0)
    ra, rq = fit_f4(x, d)
    assert ra.table.names == ("Z_alpha", "Z_u", "Z_q", "Z_de")
    assert rq.table.names == ("M_alpha", "M_u", "M_q", "M_de")
    assert rq.table.units == ("1/s^2", "1/(ft s)", "1/s", "1/s^2")
    for r in (ra, rq):
        for n in ("Z_alpha", "Z_q", "Z_de", "M_alpha", "M_q", "M_de"):
            if n in r.table:
                assert r.table.value(n) == pytest.approx(F4_TRUTH[n], rel=2e-3)
    assert rq.fit["r2"] > 0.99999


def test_boundary_terms_matter() -> None:
    # A record that does not end at rest: ignoring the boundary terms (as seed 000
    # does) biases the estimates, estimating them does not.
    t, x, d = simulate_f4(0, 0.0, duration=4.0)
    for boundary in ("estimate", "measured"):
        good = fit_f4(x, d, boundary=boundary)
        assert abs(good[0].table.value("Z_alpha") / F4_TRUTH["Z_alpha"] - 1) < 1e-4
        assert abs(good[1].table.value("M_q") / F4_TRUTH["M_q"] - 1) < 1e-3
    bad = fit_f4(x, d, boundary="ignore")
    assert abs(bad[0].table.value("Z_alpha") / F4_TRUTH["Z_alpha"] - 1) > 0.05
    assert abs(bad[1].table.value("M_q") / F4_TRUTH["M_q"] - 1) > 0.05


def test_f4_small_monte_carlo_5pct() -> None:
    """8 seeds at 5 % noise: errors within the seed's σ, own σ consistent with the scatter."""
    names = ("Z_alpha", "M_alpha", "M_q", "M_de")
    truth = np.array([F4_TRUTH[n] for n in names])
    est, se = [], []
    for seed in range(8):
        _, x, d = simulate_f4(seed, 0.05)
        ra, rq = fit_f4(x, d)
        est.append([ra.table.value("Z_alpha")] + [rq.table.value(n) for n in names[1:]])
        se.append([ra.table.se("Z_alpha")] + [rq.table.se(n) for n in names[1:]])
    est, se = np.array(est), np.array(se)
    mae = np.mean(np.abs(est - truth), axis=0)
    # With 8 seeds the mean absolute error scatters by ~25 %; the 50-seed benchmark is the judge.
    assert np.all(mae < 1.3 * np.array(SEED_SIGMA[0.05]))
    # Every estimate within 4 of its own σ; the σ not wildly off the scatter.
    assert np.all(np.abs(est - truth) < 4 * se)
    ratio = se.mean(axis=0) / est.std(axis=0, ddof=1)
    assert np.all((ratio > 0.5) & (ratio < 2.0))


def test_colored_stderr_survives_frequency_oversampling() -> None:
    # Frequencies 0.005 Hz apart over a 15 s record are ~13x oversampled: the
    # conventional σ shrinks with the spacing, the coloured one must not.
    _, x, d = simulate_f4(11, 0.1)
    coarse = fit_f4(x, d, freqs=frequency_grid(0.1, 2.0, 0.0667))[1]
    fine = fit_f4(x, d, freqs=frequency_grid(0.1, 2.0, 0.005))[1]
    r_col = fine.table.se("M_alpha") / coarse.table.se("M_alpha")
    r_conv = fine.table.stderr_conventional[0] / coarse.table.stderr_conventional[0]
    assert 0.8 < r_col < 1.25
    assert r_conv < 0.6
    # Seed eq. 12 divides the complex residual sum by m − p: about √2 times ours.
    ratio = coarse.extra["stderr_seed_eq12"] / coarse.table.stderr_conventional
    np.testing.assert_allclose(ratio, np.sqrt(2), rtol=0.1)


def test_result_contents_and_warnings() -> None:
    _, x, d = simulate_f4(2, 0.2)
    with pytest.warns(IdentifiabilityWarning, match="Z_u"):
        ra = fit_state_space_row(x, d[:, None], DT, F_BAND, STATES, ["de"], "alpha",
                                 regressors=["alpha", "u", "q", "de"])
    assert any("Z_u is poorly determined" in w for w in ra.warnings)
    rq = fit_f4(x, d)[1]
    df = rq.to_frame()
    assert list(df["method"].unique()) == ["fd"] and df["model"].iloc[0] == "q_dot"
    assert rq.correlation.shape == (4, 4)
    np.testing.assert_allclose(np.diag(rq.correlation), 1.0)
    assert rq.fit["dof"] > 10 and rq.table.dof == rq.fit["dof"]
    assert rq.fit["condition_number"] >= 1
    assert 0 < rq.fit["s"] and rq.fit["pse"] > rq.fit["s"] ** 2
    assert rq.frequency_hz.shape == rq.measured.shape == rq.modelled.shape
    ci = rq.table.conf_int()
    assert np.all(ci[:, 0] < rq.table.values) and np.all(rq.table.values < ci[:, 1])
    conv = fit_state_space_row(x, d[:, None], DT, F_BAND, STATES, ["de"], "q", cov_type="conventional",
                               emit_warnings=False)
    np.testing.assert_allclose(conv.table.stderr, conv.table.stderr_conventional)


def test_collinear_regressors_warn() -> None:
    rng = np.random.default_rng(5)
    a = rng.standard_normal(400).cumsum()
    X = np.column_stack([a, a + 0.05 * rng.standard_normal(400).cumsum()])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        r = fit_frequency_domain(X, X @ [1.0, 2.0] + rng.standard_normal(400), 0.05, F_BAND[:40], ["a", "b"])
    assert any("collinear" in w for w in r.warnings)


def test_bad_input() -> None:
    X = np.random.default_rng(0).standard_normal((200, 2))
    y = X @ [1.0, 2.0]
    f = frequency_grid(0.1, 1.0, 0.1)
    with pytest.raises(EstimationError, match="NaN"):
        fit_frequency_domain(np.where(X > 2.5, np.nan, X), y, 0.02, f, ["a", "b"])
    with pytest.raises(EstimationError, match="2 names|names"):
        fit_frequency_domain(X, y, 0.02, f, ["a"])
    with pytest.raises(EstimationError, match="samples"):
        fit_frequency_domain(X, y[:100], 0.02, f, ["a", "b"])
    with pytest.raises(EstimationError, match="'c' has no content"):
        fit_frequency_domain(np.column_stack([X[:, 0], np.full(200, 3.0)]), y, 0.02, f, ["a", "c"])
    with pytest.raises(ConfigError, match="Nyquist"):
        fit_frequency_domain(X, y, 0.02, [1.0, 30.0], ["a", "b"])
    with pytest.raises(ConfigError, match="positive"):
        fit_frequency_domain(X, y, 0.02, [0.0, 1.0], ["a", "b"])
    with pytest.raises(ConfigError, match="cov_type"):
        fit_frequency_domain(X, y, 0.02, f, ["a", "b"], cov_type="robust")
    with pytest.raises(EstimationError, match="real equations"):
        fit_frequency_domain(X, y, 0.02, [0.5], ["a", "b"])
    with pytest.raises(ConfigError, match="row"):
        fit_state_space_row(X, X[:, :1], 0.02, f, ["alpha", "q"], ["de"], "r")
    with pytest.raises(ConfigError, match="regressors"):
        fit_state_space_row(X, X[:, :1], 0.02, f, ["alpha", "q"], ["de"], "q", regressors=["beta"])
    with pytest.raises(ConfigError, match="freq_"):
        frequency_grid(0.0, 2.0, 0.02)


def test_plot_fd_fit(tmp_path) -> None:
    from fdtool.plotting.frequency import plot_fd_fit

    _, x, d = simulate_f4(0, 0.05)
    rq = fit_f4(x, d)[1]
    fig = plot_fd_fit(rq)
    am, ap = fig.axes[:2]
    line = am.get_lines()[0]
    np.testing.assert_allclose(line.get_ydata(), np.abs(rq.measured))
    np.testing.assert_allclose(am.get_lines()[1].get_ydata(), np.abs(rq.modelled))
    fig.savefig(tmp_path / "fd_fit.png")
    assert (tmp_path / "fd_fit.png").stat().st_size > 1000
    from fdtool.estimation.results import DerivativeTable, EstimationResult
    empty = EstimationResult("Cm", "ee", DerivativeTable((), [], [], [], np.zeros((0, 0)), 0))
    with pytest.raises(ValueError, match="no frequency-domain fit"):
        plot_fd_fit(empty)


def _coloured_problem() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Regressors of a 3-2-1-1-like maneuver (α-, q-, δ-like) and the truth of ``y = Xθ + e``."""
    dt, n = 0.02, 1000
    u = np.zeros(n)
    u[50:200], u[200:300], u[300:350], u[350:400] = 1, -1, 1, -1
    b, a = signal.butter(2, 0.8, fs=1 / dt)
    a1 = signal.lfilter(b, a, u)
    X = np.column_stack([a1, np.gradient(a1, dt), u])
    return X, np.array([-0.04, -0.27, -0.058]), frequency_grid(0.1, 2.0, 0.02)


def test_colored_stderr_matches_scatter_with_coloured_residuals() -> None:
    """AR(1) equation error (ρ = 0.9) over a 20 s record, frequencies 2.5× oversampled."""
    X, theta, f = _coloured_problem()
    est, se, se_c = [], [], []
    for seed in range(40):
        e = signal.lfilter([1.0], [1.0, -0.9], np.random.default_rng(seed).standard_normal(X.shape[0])) * 2e-3
        r = fit_frequency_domain(X, X @ theta + e, 0.02, f, ["a", "q", "u"], emit_warnings=False)
        est.append(r.table.values)
        se.append(r.table.stderr)
        se_c.append(r.table.stderr_conventional)
    sd = np.std(est, axis=0, ddof=1)
    ratio = np.mean(se, axis=0) / sd
    assert np.all((ratio > 0.75) & (ratio < 1.3))  # 300 seeds: 1.00–1.05 (benchmarks/accuracy_fd.py)
    assert np.all(np.mean(se_c, axis=0) / sd < 0.85)  # the conventional σ is too small


@pytest.mark.realdata
def test_attas_elevator_jomega_agrees_with_logged_qdot(flight_data_dir) -> None:
    """DLR ATTAS elevator 3211s (two runs as two segments): the q̇ row from jω·Q(ω)
    agrees with a time-domain fit to the *logged* pitch acceleration."""
    from scipy.io import loadmat

    xs, us, qd, regs = [], [], [], []
    for name in ("fAttasElv1", "fAttasElv2"):
        path = flight_data_dir / "jategaonkar" / f"{name}.mat"
        if not path.is_file():
            pytest.skip(f"{path} not found")
        D = loadmat(path)[name]
        r = np.deg2rad
        xs.append(np.column_stack([r(D[:, 12]), D[:, 14], r(D[:, 7]), r(D[:, 10])]))  # α, V, q, θ
        us.append(r(D[:, 21])[:, None])  # elevator
        qd.append(r(D[:, 17]))  # logged q̇
        regs.append(np.column_stack([xs[-1][:, 0], xs[-1][:, 2], us[-1][:, 0]]))
    dt = 0.04
    f = frequency_grid(0.1, 2.0, 0.02)
    fd = fit_state_space_row(xs, us, dt, f, ["alpha", "V", "q", "theta"], ["de"], "q",
                             regressors=["alpha", "q", "de"], emit_warnings=False)
    # Time domain, each run with its own bias, on the logged q̇.
    X = np.vstack([np.column_stack([g, np.full(len(g), k == 0), np.full(len(g), k == 1)])
                   for k, g in enumerate(regs)]).astype(float)
    y = np.concatenate(qd)
    th, *_ = np.linalg.lstsq(X, y, rcond=None)
    e = y - X @ th
    se_td = np.sqrt(np.diag(e @ e / (len(y) - 5) * np.linalg.inv(X.T @ X)))[:3]
    assert fd.fit["r2"] > 0.97
    assert np.all(fd.table.values < 0)  # statically stable, damped, elevator-down pitches nose down
    comb = np.sqrt(fd.table.stderr ** 2 + se_td ** 2)
    assert np.all(np.abs(fd.table.values - th[:3]) < 3 * comb)


def test_post_failure_split_stabilator(repo_dir) -> None:
    """Seed 000 study C1/C3 sample flight (6-DOF, 5 % noise): after the left stabilator
    sticks at 15 s the right one is a separate input; its pitch and the
    failure-induced rolling-moment derivatives are recovered from jω transforms."""
    import json

    import fdtool

    path = repo_dir / "sample_data" / "f4_failure.mcap"
    if not path.is_file():
        pytest.skip(f"{path} not found")
    # the MCAP carries autopilot topics: read it through the config's channel map
    raw = fdtool.apply_mapping(fdtool.read(path), fdtool.load_aircraft(repo_dir / "configs" / "f4.toml"))
    fl = raw.resample(raw["q"].rate_hz)
    post = json.loads(path.with_name(path.name + ".truth.json").read_text())["failures"][0]["dimensional_post"]
    m = fl.time >= 16.0

    def cols(names: list[str]) -> np.ndarray:
        return np.column_stack([fl.values(n)[m] for n in names])

    u = cols(["de_left", "de_right"])
    assert np.ptp(u[:, 0]) == 0.0  # stuck: its derivatives are not identifiable after the failure
    f = frequency_grid(0.1, 2.0, 0.02)
    rq = fit_state_space_row(cols(["alpha", "V", "q", "theta"]), u, fl.dt, f, ["alpha", "V", "q", "theta"],
                             ["de_left", "de_right"], "q", regressors=["alpha", "V", "q", "de_right"],
                             emit_warnings=False)
    rp = fit_state_space_row(cols(["beta", "p", "r", "phi"]), u, fl.dt, f, ["beta", "p", "r", "phi"],
                             ["de_left", "de_right"], "p", regressors=["beta", "p", "r", "de_right"],
                             emit_warnings=False)
    assert rq.table.value("M_de_right") == pytest.approx(post["M_de_right"], rel=0.03)
    assert rq.table.value("M_alpha") == pytest.approx(post["M_alpha"], rel=0.03)
    # The rolling moment of the asymmetric stabilator: present, significant, right size.
    L = rp.table.value("L_de_right")
    assert abs(L) > 20 * rp.table.se("L_de_right")
    assert L == pytest.approx(post["L_de_right"], rel=0.05)
    assert rp.table.value("L_p") == pytest.approx(post["L_p"], rel=0.1)
    # Including the stuck side is refused with a message naming the problem.
    with pytest.raises(EstimationError, match="'L_de_left' has no content"):
        fit_state_space_row(cols(["beta", "p", "r", "phi"]), u, fl.dt, f, ["beta", "p", "r", "phi"],
                            ["de_left", "de_right"], "p", emit_warnings=False)


def _short_segments_problem() -> tuple[list[np.ndarray], np.ndarray, np.ndarray]:
    """Three 3 s doublet segments at 50 Hz (frequencies 0.02 Hz apart: ~17× oversampled)."""
    dt, n = 0.02, 150
    u = np.zeros(n)
    u[10:35], u[35:60] = 1, -1
    b, a = signal.butter(2, 1.0, fs=1 / dt)
    a1 = signal.lfilter(b, a, u)
    X1 = np.column_stack([a1, np.gradient(a1, dt), u])
    return [X1 * (1 + 0.3 * k) for k in range(3)], np.array([-0.4, -0.27, -0.58]), frequency_grid(0.1, 2.0, 0.02)


def test_colored_stderr_short_segments() -> None:
    Xs, theta, f = _short_segments_problem()
    est, se, se_c = [], [], []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        ys = [X @ theta + 0.01 * rng.standard_normal(X.shape[0]) for X in Xs]
        r = fit_frequency_domain(Xs, ys, 0.02, f, ["a", "q", "u"], emit_warnings=False)
        est.append(r.table.values)
        se.append(r.table.stderr)
        se_c.append(r.table.stderr_conventional)
    sd = np.std(est, axis=0, ddof=1)
    ratio = np.mean(se, axis=0) / sd
    assert np.all((ratio > 0.75) & (ratio < 1.3))  # 200 seeds: 0.96–0.99
    assert np.all(np.mean(se_c, axis=0) / sd < 0.4)  # conventional: ~4× too small
    assert 10 < r.table.dof < 100  # ~ 2 × band × duration per segment, not 2M


def test_zoh_inputs_of_fdtool_sim() -> None:
    """fdtool.sim holds the controls between samples (zero-order hold): transformed as
    held steps the q̇ row is exact; read as smooth signals the inputs lead by dt/2."""
    from fdtool.sim import simulate_flight

    r = simulate_flight("f4", "de:doublet@2,width=0.5,amp=2;de:doublet@8,width=0.5,amp=2", 15.0, dt=0.02,
                        fidelity="linear", noise=0.0, seed=1)
    F, truth = r.true_flight, r.truth["dimensional"]
    x = np.column_stack([F.values(n) for n in ("alpha", "V", "q", "theta")])
    u = F.values("de")[:, None]
    kw = dict(regressors=["alpha", "V", "q", "de"], emit_warnings=False)
    held = fit_state_space_row(x, u, F.dt, F_BAND, ["alpha", "V", "q", "theta"], ["de"], "q", input_hold="zoh", **kw)
    smooth = fit_state_space_row(x, u, F.dt, F_BAND, ["alpha", "V", "q", "theta"], ["de"], "q", **kw)
    for name in ("M_alpha", "M_q", "M_de"):
        assert held.table.value(name) == pytest.approx(truth[name], rel=2e-3)
    assert abs(smooth.table.value("M_q") / truth["M_q"] - 1) > 0.05
    with pytest.raises(ConfigError, match="input_hold"):
        fit_state_space_row(x, u, F.dt, F_BAND, ["alpha", "V", "q", "theta"], ["de"], "q", input_hold="foh", **kw)
    with pytest.raises(EstimationError, match="zoh"):
        fit_frequency_domain(x, u[:, 0], F.dt, F_BAND, ["a", "V", "q", "th"], zoh=[True])
