"""The frequency-domain solve projects each segment's boundary terms out (FWL): same numbers as the dense
stacked problem, which is kept here as the reference."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np
import pytest

from fdtool.errors import EstimationError
from fdtool.estimation.frequency import (
    _coloured_scale,
    _covariance_kernel,
    _dirichlet_matrices,
    _fit_statistics,
    _SegmentFT,
    _sigma_blocks,
    _smoothing_weights,
    _solve,
    _stacked,
    _transform_segments,
)


def solve_dense(segs: Sequence[_SegmentFT], freqs_hz: np.ndarray, p: int,
           names: Sequence[str] = ()) -> dict[str, Any]:
    """The stacked (dense) problem, the reference: every segment's boundary terms are columns of one matrix."""
    omega = 2 * np.pi * freqs_hz
    m = freqs_hz.size
    q_tot = sum(s.G.shape[1] for s in segs)
    P = p + q_tot
    # Nuisance columns sit after the p physical ones; build [X | G] per segment.
    A_c = np.vstack([np.hstack([s.X, np.zeros((m, q_tot), dtype=complex)]) for s in segs])
    c0 = 0
    for i, s in enumerate(segs):
        A_c[i * m:(i + 1) * m, p + c0:p + c0 + s.G.shape[1]] = s.G
        c0 += s.G.shape[1]
    Y_c = np.concatenate([s.Y for s in segs])
    n_eq = 2 * Y_c.size
    if n_eq <= P:
        raise EstimationError(f"frequency-domain fit: {n_eq} real equations for {P} parameters; "
                              f"use more frequencies or segments")
    A = _stacked(A_c)
    b = _stacked(Y_c)
    # Column scaling before the QR-based solve keeps the result exact to rounding
    # even when regressors differ by orders of magnitude (rad vs ft/s).
    scale = np.sqrt(np.sum(A * A, axis=0))
    if np.any(scale == 0) or not np.all(np.isfinite(scale)):
        bad = int(np.flatnonzero(~(scale > 0))[0])
        what = repr(names[bad]) if bad < len(names) else ("boundary term" if bad >= p else str(bad))
        raise EstimationError(f"frequency-domain fit: regressor {what} has no content in the frequency band "
                              f"(constant or zero signal)")
    As = A / scale
    sv = np.linalg.svd(As, compute_uv=False)
    if sv[-1] <= sv[0] * 1e-13:
        raise EstimationError("frequency-domain fit: the regressors are linearly dependent in the frequency band")
    theta_s, *_ = np.linalg.lstsq(As, b, rcond=None)
    theta = theta_s / scale
    G_inv = np.linalg.inv(As.T @ As) / np.outer(scale, scale)  # [Re(XᴴX)]⁻¹
    G_inv = 0.5 * (G_inv + G_inv.T)
    model_c = A_c @ theta
    e_c = Y_c - model_c
    rss = float(np.sum(np.abs(e_c) ** 2))

    # Conventional: independent real equations with equal variance.
    s2 = rss / (n_eq - P)
    cov_conv = s2 * G_inv
    cov_seed = rss / max(Y_c.size - P, 1) * G_inv  # seed 000 eq. 12 (complex sum / (m − p))

    # Coloured: sandwich with a stationary equation error of spectrum S(ω).
    T = np.array([s.n * s.dt for s in segs])
    E = e_c.reshape(len(segs), m)
    half = 3.0 / float(np.mean(T))
    raw = np.sum(np.abs(E) ** 2, axis=0) / np.sum(T)  # pooled |E|²/T
    smooth = _smoothing_weights(freqs_hz, half)
    raw_s = np.maximum(smooth @ raw, 1e-300)
    A_seg = [_stacked(A_c[i * m:(i + 1) * m]) for i in range(len(segs))]
    # The fit absorbs residual power where the regressors have it (low
    # frequencies, where the information is): |ê|² underestimates S there.  Choose
    # S so that the *expected* smoothed residual spectrum E|ê_k|² = diag(R Σ(S) R)
    # matches the observed one (a local leverage correction; a few fixed-point steps).
    S = raw_s.copy()
    # segments of equal length share their kernels (one evaluation per distinct length)
    by_len: dict[tuple[int, float], np.ndarray] = {}
    for s in segs:
        if (s.n, s.dt) not in by_len:
            by_len[(s.n, s.dt)] = _covariance_kernel(omega, s.n, s.dt)
    kernels = [by_len[(s.n, s.dt)] for s in segs]
    AGs = [Ai @ G_inv for Ai in A_seg]
    for _ in range(4):
        sigs = _sigma_blocks(S, kernels)
        SAs = [Sig @ Ai for Ai, Sig in zip(A_seg, sigs)]
        AtSA = sum(Ai.T @ SA for Ai, SA in zip(A_seg, SAs))
        expected = np.zeros(m)
        for Ai, AG, Sig, SA in zip(A_seg, AGs, sigs, SAs):
            d = np.diag(Sig) - 2.0 * np.sum(AG * SA, axis=1) + np.sum((AG @ AtSA) * AG, axis=1)
            expected += d[:m] + d[m:]
        expected /= np.sum(T)
        S = S * raw_s / np.maximum(smooth @ expected, 1e-300)
    sigs = _sigma_blocks(S, kernels)
    AtSA = np.zeros((P, P))
    AtSSA = np.zeros((P, P))
    tr_S = 0.0
    tr_SS = 0.0
    for Ai, Sig in zip(A_seg, sigs):
        SA = Sig @ Ai
        AtSA += Ai.T @ SA
        AtSSA += SA.T @ SA
        tr_S += float(np.trace(Sig))
        tr_SS += float(np.sum(Sig * Sig))
    GA = G_inv @ AtSA
    tr_RS = tr_S - float(np.trace(GA))
    tr_RSRS = tr_SS - 2.0 * float(np.sum(G_inv * AtSSA)) + float(np.sum(GA * GA.T))
    kappa, dof = _coloured_scale(rss, tr_RS, tr_RSRS, n_eq, P)
    cov_col = kappa * (G_inv @ AtSA @ G_inv)
    cov_col = 0.5 * (cov_col + cov_col.T)
    return {
        "theta": theta, "cov_conv": cov_conv, "cov_col": cov_col, "cov_seed": cov_seed, "s2": s2,
        "kappa": kappa, "dof": dof, **_fit_statistics(freqs_hz, E, T, Y_c, rss, dof, P, _stacked(A_c[:, :p])),
        "measured": Y_c, "modelled": model_c, "spectrum": kappa * S, "n_eq": n_eq, "P": P,
    }




def _problem(k: int, boundary: str, seed: int) -> tuple[list[_SegmentFT], np.ndarray]:
    rng = np.random.default_rng(seed)
    dt, f = 0.02, np.arange(0.1, 2.0 + 1e-9, 0.04)
    X_segs, y_segs, z_segs = [], [], []
    for _ in range(k):
        n = int(rng.integers(300, 700))
        t = np.arange(n) * dt
        u = np.sign(np.sin(2 * np.pi * rng.uniform(0.2, 0.6) * t))
        x = np.convolve(u, np.exp(-np.arange(60) * dt * 2.0), "full")[:n] * dt
        X = np.column_stack([x, np.gradient(x, dt), u]) + 0.01 * rng.standard_normal((n, 3))
        z = x * 0.7 + 0.02 * np.cumsum(rng.standard_normal(n)) * dt  # coloured equation error
        X_segs.append(X)
        y_segs.append(X @ np.array([-1.2, -0.4, 0.8]) + 0.05 * np.convolve(rng.standard_normal(n), np.ones(9) / 9, "same"))
        z_segs.append(z)
    zs = z_segs if boundary != "none" else None
    return _transform_segments(X_segs, y_segs, zs, dt, f, boundary if zs else "measured", "chirpz", True), f


@pytest.mark.parametrize("k,boundary", [(1, "estimate"), (3, "estimate"), (6, "estimate"), (2, "measured"),
                                        (3, "none")])
def test_projected_solve_equals_the_stacked_problem(k: int, boundary: str) -> None:
    segs, f = _problem(k, boundary, seed=k)
    p = 3
    a, b = solve_dense(segs, f, p), _solve(segs, f, p)
    np.testing.assert_allclose(b["theta"], a["theta"], rtol=1e-8, atol=1e-12)
    for key in ("cov_conv", "cov_col", "cov_seed"):
        np.testing.assert_allclose(b[key][:p, :p], a[key][:p, :p], rtol=1e-7, atol=1e-14, err_msg=key)
    for key in ("s2", "kappa", "dof", "r2", "s", "pse", "condition_number"):
        assert b[key] == pytest.approx(a[key], rel=1e-7), key
    np.testing.assert_allclose(b["modelled"], a["modelled"], rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(b["spectrum"], a["spectrum"], rtol=1e-7)
    assert (b["n_eq"], b["P"]) == (a["n_eq"], a["P"])


def test_regressor_in_the_span_of_the_boundary_terms_is_dependent() -> None:
    segs, f = _problem(1, "estimate", seed=4)
    s = segs[0]
    bad = _SegmentFT(X=np.column_stack([s.X[:, :2], s.G[:, 0]]), Y=s.Y, G=s.G, n=s.n, dt=s.dt)
    with pytest.raises(EstimationError, match="linearly dependent"):
        _solve([bad], f, 3)


def test_sigma_blocks_are_the_complex_error_covariance() -> None:
    """Σ = diag(√S₂) K diag(√S₂) is the [Re; Im] covariance of E with E[EĒᴴ] = √(SₖSₗ)D(ωₖ−ωₗ),
    E[EEᵀ] = √(SₖSₗ)D(ωₖ+ωₗ), written out from the complex moments."""
    rng = np.random.default_rng(7)
    omega = 2 * np.pi * np.linspace(0.1, 1.5, 12)
    S = rng.uniform(0.5, 2.0, omega.size)
    n, dt = 301, 0.02
    d_diff, d_sum = _dirichlet_matrices(omega, n, dt)
    sq = np.sqrt(np.outer(S, S))
    C, Pm = sq * d_diff, sq * d_sum  # E[E Ē^T], E[E E^T]
    cov_re = 0.5 * (C + Pm).real
    cov_im = 0.5 * (C - Pm).real
    cov_re_im = 0.5 * (Pm - C).imag
    want = np.block([[cov_re, cov_re_im], [cov_re_im.T, cov_im]])
    K = _covariance_kernel(omega, n, dt)
    other = _covariance_kernel(omega, n + 50, dt)
    sigs = _sigma_blocks(S, [K, other, K])
    np.testing.assert_allclose(sigs[0], want, rtol=1e-12, atol=1e-15 * np.abs(want).max())
    assert sigs[2] is sigs[0]  # equal-length segments share their matrix
    assert not np.allclose(sigs[1], sigs[0])
