"""An independent plain-numpy implementation of SIDPAC's data-compatibility analysis (the test's reference).

It follows the public ``compat_lon_demo`` / ``compat_lat_demo`` set-up as the recipe
``../shared/recipes/sidpac-compat.md`` describes it, written from the equations and
sharing no code with fdtool:

* state ``x = [u, v, w, φ, θ, ψ]`` (SIDPAC's order); inputs ``[ax, ay, az, p, q, r]``
  with SIDPAC's bias convention ``corrected = measured + b``; the states in ``ims``
  are replaced by their measured values wherever they are used;
* third-order Adams–Bashforth at the data rate, started by two midpoint
  (second-order Runge–Kutta) steps with the inputs averaged over the step;
* outputs ``[V, β, α, φ, θ, ψ]`` selected by ``imo``, each ``(1 + k)(y − y₀) + y₀``
  with ``y₀`` the model output at the first sample (k the fractional scale factor);
* initial state from SIDPAC's end-point smoother (``xsmep``, 2 Hz) of the measured
  states;
* maximum likelihood with unknown diagonal R: Gauss–Newton with central-difference
  sensitivities and R re-estimated every iteration, iterated until the step is below
  1e-8 standard errors; σ = Cramér–Rao bounds (the inverse information matrix).

Everything in SI units (m/s, m/s², rad) with g = 9.80665 m/s².
"""

from __future__ import annotations

import numpy as np

G = 9.80665
FT = 0.3048
DEG = np.pi / 180.0
IN_ORDER = ("ax", "ay", "az", "p", "q", "r")
OUT_ORDER = ("V", "beta", "alpha", "phi", "theta", "psi")

#: the two analyses: measured states (ims), outputs (imo) and parameters, in SIDPAC's notation
SETUPS = {
    "lon": {"ims": (0, 1, 0, 1, 0, 1), "imo": (1, 0, 1, 0, 1, 0),
            "params": ("ax bias", "az bias", "q bias", "alpha scf", "theta scf")},
    "lat": {"ims": (1, 0, 1, 0, 1, 0), "imo": (0, 1, 0, 1, 0, 1),
            "params": ("ay bias", "p bias", "r bias", "beta scf", "phi scf", "psi scf")},
}


def sidpac_arrays(fdata: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inputs ``u`` (n, 12: ax ay az p q r u v w φ θ ψ) and all outputs ``z`` (n, 6) in SI from a HARV ``fdata``.

    HARV columns (1-based): 2 V ft/s, 3 β deg, 4 α deg, 5–7 p q r deg/s, 8–10 φ θ ψ deg,
    48–50 ax ay az g (SIDPAC's ``harv2sid`` puts 48–50 in its columns 11–13).
    """
    V = fdata[:, 1] * FT
    b, a = fdata[:, 2] * DEG, fdata[:, 3] * DEG
    u = np.column_stack([fdata[:, 47:50] * G, fdata[:, 4:7] * DEG,
                         V * np.cos(a) * np.cos(b), V * np.sin(b), V * np.sin(a) * np.cos(b), fdata[:, 7:10] * DEG])
    z = np.column_stack([V, b, a, fdata[:, 7:10] * DEG])
    return u, z


def smoothed_start(x: np.ndarray, f_hz: float, dt: float) -> np.ndarray:
    """SIDPAC ``xsmep`` at the first sample: one-sided low-pass of samples 2..4, line extrapolated to sample 1."""
    npts = x.shape[0]
    nmid = int(round(npts / 2.0 - 0.1))
    f2 = f_hz + np.pi / (nmid * dt)
    w1, w2 = 2 * np.pi * f_hz, 2 * np.pi * f2
    h = np.zeros(nmid + 1)
    h[0] = f_hz + f2
    for i in range(1, nmid + 1):
        ti = i * dt
        h[i] = (np.pi / (2 * ti)) * (np.sin(w2 * ti) + np.sin(w1 * ti)) / (np.pi ** 2 - ((w2 - w1) * ti) ** 2)
    h = h / (h[0] + 2 * h[1:].sum())
    smooth = np.zeros((3, x.shape[1]))
    for row, i in enumerate((1, 2, 3)):
        acc = h[0] * x[i]
        for k in range(1, nmid + 1):
            acc = acc + 2 * h[k] * x[i + k]
        smooth[row] = acc
    tt = dt * np.array([1.0, 2.0, 3.0])
    slope = ((tt - tt.mean())[:, None] * (smooth - smooth.mean(axis=0))).sum(axis=0) / ((tt - tt.mean()) ** 2).sum()
    return smooth.mean(axis=0) - slope * tt.mean()


def _xdot(x: np.ndarray, ui: np.ndarray, bias: np.ndarray, ims: tuple[int, ...]) -> np.ndarray:
    """dcmp-style state derivative for columns x (6, B), one input sample ui (12,), biases (6, B)."""
    s = [ui[6 + k] + 0 * x[k] if ims[k] else x[k] for k in range(6)]
    u, v, w, ph, th, _ = s
    ax, ay, az, p, q, r = (ui[k] + bias[k] for k in range(6))
    psidot = (np.sin(ph) * q + np.cos(ph) * r) / np.cos(th)
    return np.array([r * v - q * w - G * np.sin(th) + ax,
                     -r * u + p * w + G * np.cos(th) * np.sin(ph) + ay,
                     q * u - p * v + G * np.cos(th) * np.cos(ph) + az,
                     p + np.sin(th) * psidot,
                     np.cos(ph) * q - np.sin(ph) * r,
                     psidot])


def model_outputs(P: np.ndarray, names: tuple[str, ...], u: np.ndarray, dt: float, x0: np.ndarray,
                  ims: tuple[int, ...], imo: tuple[int, ...]) -> np.ndarray:
    """Outputs (n, m, B) for parameter columns P (np, B) in SIDPAC's parameterisation."""
    B = P.shape[1]
    bias, scf = np.zeros((6, B)), np.zeros((6, B))
    for j, nm in enumerate(names):
        chan, kind = nm.split()
        if kind == "bias":
            bias[IN_ORDER.index(chan)] = P[j]
        else:
            scf[OUT_ORDER.index(chan)] = P[j]
    n = u.shape[0]
    x = np.zeros((n, 6, B))
    x[0] = x0[:, None]
    back = []
    for i in range(n - 1):
        f0 = _xdot(x[i], u[i], bias, ims)
        back.insert(0, f0)
        if i < 2:
            xmid = x[i] + 0.5 * dt * f0
            x[i + 1] = x[i] + dt * _xdot(xmid, 0.5 * (u[i] + u[i + 1]), bias, ims)
        else:
            x[i + 1] = x[i] + dt * (23.0 * back[0] - 16.0 * back[1] + 5.0 * back[2]) / 12.0
        back = back[:3]
    for k in range(6):
        if ims[k]:
            x[:, k] = u[:, 6 + k, None]
    vt = np.sqrt(x[:, 0] ** 2 + x[:, 1] ** 2 + x[:, 2] ** 2)
    raw = (vt, np.arcsin(x[:, 1] / vt), np.arctan2(x[:, 2], x[:, 0]), x[:, 3], x[:, 4], x[:, 5])
    ys = [(1.0 + scf[k]) * (raw[k] - raw[k][0]) + raw[k][0] for k in range(6) if imo[k]]
    return np.stack(ys, axis=1)


def _sensitivities(p: np.ndarray, names: tuple[str, ...], args: tuple) -> np.ndarray:
    h = 0.5 * np.maximum(0.01 * np.abs(p), 1e-4)
    cols = np.concatenate([p[:, None] + np.diag(h), p[:, None] - np.diag(h)], axis=1)
    Y = model_outputs(cols, names, *args)
    return (Y[:, :, : p.size] - Y[:, :, p.size:]) / (2.0 * h)


def estimate(setup: str, u: np.ndarray, z_all: np.ndarray, dt: float, x0: np.ndarray | None = None,
             max_iter: int = 60) -> dict[str, object]:
    """Run one SIDPAC analysis; returns ``params`` (names), ``value``, ``crb`` (σ), ``x0``, ``R``, ``iterations``."""
    spec = SETUPS[setup]
    ims, imo, names = spec["ims"], spec["imo"], spec["params"]
    if x0 is None:
        x0 = smoothed_start(u[:, 6:12], 2.0, dt)
    z = z_all[:, np.array(imo, dtype=bool)]
    args = (u, dt, x0, ims, imo)
    p = np.zeros(len(names))
    for it in range(1, max_iter + 1):
        e = z - model_outputs(p[:, None], names, *args)[:, :, 0]
        rinv = 1.0 / np.mean(e ** 2, axis=0)
        S = _sensitivities(p, names, args)
        M = np.einsum("nmi,m,nmj->ij", S, rinv, S)
        step = np.linalg.solve(M, np.einsum("nmi,m,nm->i", S, rinv, e))
        p = p + step
        if np.all(np.abs(step) < 1e-8 * np.sqrt(np.diag(np.linalg.inv(M)))):
            break
    e = z - model_outputs(p[:, None], names, *args)[:, :, 0]
    R = np.mean(e ** 2, axis=0)
    S = _sensitivities(p, names, args)
    M = np.einsum("nmi,m,nmj->ij", S, 1.0 / R, S)
    return {"params": names, "value": p, "crb": np.sqrt(np.diag(np.linalg.inv(M))), "x0": x0, "R": R,
            "iterations": it}
