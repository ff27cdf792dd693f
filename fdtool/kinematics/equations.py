"""Rigid-body kinematic equations for data compatibility (pure functions on arrays).

Body axes x forward, y right, z down; earth axes north-east-down; SI units and
radians throughout.  The translational equations are written for the
air-relative body velocity ``(u, v, w)`` in a constant wind, which obeys the same
equations as the inertial velocity (a constant NED wind vector seen from the
rotating body changes exactly by the transport term ``-ω × V``).

References: seed 002 §1.3.6 eqs. 1.4–1.12 (with accelerations as specific force
in m/s², so ``az ≈ -g`` in level flight); seed 001 eq. 15 (vane lever arm);
Klein & Morelli (2006) §10.2; Jategaonkar (2015) Ch. 10.
"""

from __future__ import annotations

from typing import Mapping

import numpy as np

#: standard gravity, m/s²
G0 = 9.80665


def translational_rates(
    uvw: np.ndarray, pqr: np.ndarray, accel: np.ndarray, phi: np.ndarray, theta: np.ndarray, g: float = G0
) -> np.ndarray:
    """Body-axis translational kinematics (seed 002 eqs. 1.4–1.6).

    Parameters
    ----------
    uvw : array, shape (3, ...)
        Body velocity components u, v, w, m/s.
    pqr : array, shape (3, ...)
        Body rates p, q, r, rad/s.
    accel : array, shape (3, ...)
        Specific force at the CG ax, ay, az, m/s² (accelerometer reading; ``az ≈ -g`` level).
    phi, theta : array
        Bank and pitch angles, rad.
    g : float
        Gravity, m/s².

    Returns
    -------
    array, shape (3, ...)
        u̇, v̇, ẇ in m/s².
    """
    u, v, w = uvw
    p, q, r = pqr
    ax, ay, az = accel
    st, ct = np.sin(theta), np.cos(theta)
    sp, cp = np.sin(phi), np.cos(phi)
    return np.stack([
        r * v - q * w - g * st + ax,
        p * w - r * u + g * ct * sp + ay,
        q * u - p * v + g * ct * cp + az,
    ])


def euler_rates(phi: np.ndarray, theta: np.ndarray, pqr: np.ndarray) -> np.ndarray:
    """Euler-angle kinematics (seed 002 eqs. 1.7–1.9).

    Parameters
    ----------
    phi, theta : array
        Bank and pitch angles, rad (singular at θ = ±90°).
    pqr : array, shape (3, ...)
        Body rates, rad/s.

    Returns
    -------
    array, shape (3, ...)
        φ̇, θ̇, ψ̇ in rad/s.
    """
    p, q, r = pqr
    sp, cp = np.sin(phi), np.cos(phi)
    qr = q * sp + r * cp
    return np.stack([p + np.tan(theta) * qr, q * cp - r * sp, qr / np.cos(theta)])


def body_rates_from_euler(angles: np.ndarray, angle_rates: np.ndarray) -> np.ndarray:
    """Inverse of :func:`euler_rates`: body rates from Euler angles and their rates.

    Parameters
    ----------
    angles : array, shape (3, ...)
        φ, θ, ψ, rad.
    angle_rates : array, shape (3, ...)
        φ̇, θ̇, ψ̇, rad/s.

    Returns
    -------
    array, shape (3, ...)
        p, q, r in rad/s.
    """
    phi, theta, _ = angles
    dphi, dtheta, dpsi = angle_rates
    sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
    return np.stack([dphi - dpsi * st, dtheta * cp + dpsi * ct * sp, -dtheta * sp + dpsi * ct * cp])


def climb_rate(uvw: np.ndarray, phi: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """Rate of climb ḣ = −v_down from body velocity and attitude, m/s."""
    u, v, w = uvw
    return u * np.sin(theta) - v * np.sin(phi) * np.cos(theta) - w * np.cos(phi) * np.cos(theta)


def dcm_body_to_ned(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Direction-cosine matrix from body to NED axes (3-2-1 Euler sequence).

    Returns
    -------
    array, shape (3, 3, ...)
        ``C[i, j]`` so that ``v_ned[i] = Σ_j C[i, j] v_body[j]``.
    """
    sf, cf = np.sin(phi), np.cos(phi)
    st, ct = np.sin(theta), np.cos(theta)
    ss, cs = np.sin(psi), np.cos(psi)
    return np.array([
        [ct * cs, sf * st * cs - cf * ss, cf * st * cs + sf * ss],
        [ct * ss, sf * st * ss + cf * cs, cf * st * ss - sf * cs],
        [-st + 0 * sf, sf * ct, cf * ct],
    ])


def air_data(uvw: np.ndarray) -> np.ndarray:
    """True airspeed, angle of attack and sideslip from body velocity (seed 002 eqs. 1.10–1.12).

    Parameters
    ----------
    uvw : array, shape (3, ...)
        Air-relative body velocity, m/s.

    Returns
    -------
    array, shape (3, ...)
        V (m/s), α (rad), β (rad).
    """
    u, v, w = uvw
    V = np.sqrt(u * u + v * v + w * w)
    alpha = np.arctan2(w, u)
    beta = np.arcsin(np.clip(v / np.where(V > 0, V, 1.0), -1.0, 1.0))
    return np.stack([V, alpha, beta])


def body_velocity(V: np.ndarray, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Body velocity u, v, w (m/s) from V (m/s), α and β (rad); the inverse of :func:`air_data`."""
    cb = np.cos(beta)
    return np.stack([V * np.cos(alpha) * cb, V * np.sin(beta), V * np.sin(alpha) * cb])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of two arrays with the vector along axis 0 (shape (3, ...))."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def sensor_velocity(uvw: np.ndarray, pqr: np.ndarray, position_m: np.ndarray) -> np.ndarray:
    """Air-relative velocity at a sensor away from the CG: V_s = V_cg + ω × r.

    Parameters
    ----------
    uvw : array, shape (3, ...)
        Body velocity at the CG, m/s.
    pqr : array, shape (3, ...)
        Body rates, rad/s.
    position_m : array, shape (3,)
        Sensor position relative to the CG, body axes, m.

    Returns
    -------
    array, shape (3, ...)
        Body velocity at the sensor, m/s.
    """
    r = np.asarray(position_m, dtype=float).reshape((3,) + (1,) * (np.ndim(uvw) - 1))
    return uvw + cross(pqr, np.broadcast_to(r, np.shape(pqr)))


def vane_angles(uvw: np.ndarray, pqr: np.ndarray, alpha_pos_m: np.ndarray, beta_pos_m: np.ndarray,
                pitot_pos_m: np.ndarray | None = None) -> np.ndarray:
    """Airspeed, α and β as seen by a pitot and vanes mounted away from the CG.

    The exact form of the lever-arm correction; to first order
    ``α_vane ≈ α + (p y_a − q x_a)/V`` (seed 001 eq. 15 solved for the vane reading) and
    ``β_vane ≈ β + (r x_b − p z_b)/V``.

    Parameters
    ----------
    uvw : array, shape (3, ...)
        Body velocity at the CG, m/s.
    pqr : array, shape (3, ...)
        Body rates, rad/s.
    alpha_pos_m, beta_pos_m : array, shape (3,)
        α- and β-vane positions relative to the CG, m.
    pitot_pos_m : array, shape (3,), optional
        Pitot position relative to the CG, m (the CG when omitted).

    Returns
    -------
    array, shape (3, ...)
        V at the pitot (m/s), α at the α vane (rad), β at the β vane (rad).
    """
    va = sensor_velocity(uvw, pqr, alpha_pos_m)
    vb = sensor_velocity(uvw, pqr, beta_pos_m)
    vp = sensor_velocity(uvw, pqr, pitot_pos_m if pitot_pos_m is not None else np.zeros(3))
    V = np.sqrt(np.sum(vp * vp, axis=0))
    alpha = np.arctan2(va[2], va[0])
    Vb = np.sqrt(np.sum(vb * vb, axis=0))
    beta = np.arcsin(np.clip(vb[1] / np.where(Vb > 0, Vb, 1.0), -1.0, 1.0))
    return np.stack([V, alpha, beta])


def accel_at_sensor(accel_cg: np.ndarray, pqr: np.ndarray, pqr_dot: np.ndarray, position_m: np.ndarray) -> np.ndarray:
    """Specific force read by an accelerometer away from the CG.

    ``a_s = a_cg + ω̇ × r + ω × (ω × r)``.

    Parameters
    ----------
    accel_cg : array, shape (3, ...)
        Specific force at the CG, m/s².
    pqr, pqr_dot : array, shape (3, ...)
        Body rates (rad/s) and angular accelerations (rad/s²).
    position_m : array, shape (3,)
        Accelerometer position relative to the CG, m.

    Returns
    -------
    array, shape (3, ...)
        Specific force at the sensor, m/s².
    """
    r = np.broadcast_to(np.asarray(position_m, dtype=float).reshape((3,) + (1,) * (np.ndim(pqr) - 1)), np.shape(pqr))
    return accel_cg + cross(pqr_dot, r) + cross(pqr, cross(pqr, r))


def accel_to_cg(accel_meas: np.ndarray, pqr: np.ndarray, pqr_dot: np.ndarray, position_m: np.ndarray) -> np.ndarray:
    """Specific force at the CG from an accelerometer away from it (inverse of :func:`accel_at_sensor`), m/s²."""
    return accel_meas - (accel_at_sensor(np.zeros_like(accel_meas), pqr, pqr_dot, position_m))


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a ⊗ b`` of quaternions stored along axis 0 as (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ])


def quat_from_euler(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """Quaternion (w, x, y, z along axis 0) of the body-to-NED rotation for 3-2-1 Euler angles (rad)."""
    cf, sf = np.cos(phi / 2), np.sin(phi / 2)
    ct, st = np.cos(theta / 2), np.sin(theta / 2)
    cs, ss = np.cos(psi / 2), np.sin(psi / 2)
    return np.stack([cf * ct * cs + sf * st * ss, sf * ct * cs - cf * st * ss,
                     cf * st * cs + sf * ct * ss, cf * ct * ss - sf * st * cs])


def quat_to_dcm(q: np.ndarray) -> np.ndarray:
    """Body-to-NED direction-cosine matrices (3, 3, ...) of unit quaternions (4, ...)."""
    w, x, y, z = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


def _prefix_product(dq: np.ndarray) -> np.ndarray:
    """Inclusive prefix product ``dq[:, 0] ⊗ dq[:, 1] ⊗ … ⊗ dq[:, k]`` along axis 1.

    A two-level blocked scan: time is cut into about √n blocks; the products inside all
    blocks advance together (one vectorised multiplication per position in a block),
    then the block totals are chained, then each block is multiplied by the product of
    the blocks before it.  That is about 2√n small vectorised steps plus one large one,
    instead of n sequential updates; the order of the factors (earlier on the left) is kept.
    """
    _, n, B = dq.shape
    m = max(1, int(np.ceil(np.sqrt(n))))
    nb = -(-n // m)
    P = np.zeros((4, nb * m, B))
    P[0] = 1.0  # identity quaternions pad the last block
    P[:, :n] = dq
    P = P.reshape(4, nb, m, B)
    for j in range(1, m):
        P[:, :, j] = quat_multiply(P[:, :, j - 1], P[:, :, j])
    E = np.empty((4, nb, B))  # product of the blocks before each block
    E[:, 0] = np.array([1.0, 0.0, 0.0, 0.0])[:, None]
    for b in range(1, nb):
        E[:, b] = quat_multiply(E[:, b - 1], P[:, b - 1, m - 1])
    P = quat_multiply(E[:, :, None, :], P)
    return P.reshape(4, nb * m, B)[:, :n]


def _columns(pqr: np.ndarray, accel: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """Rates and specific forces broadcast to (3, n, B) for initial-state columns x0 (7, B); whether x0 was (7,)."""
    pqr = np.asarray(pqr, dtype=float)
    accel = np.asarray(accel, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    squeeze = x0.ndim == 1
    if squeeze:
        x0 = x0[:, None]
    B, n = x0.shape[1], pqr.shape[1]
    W = np.broadcast_to(pqr[:, :, None] if pqr.ndim == 2 else pqr, (3, n, B))
    A = np.broadcast_to(accel[:, :, None] if accel.ndim == 2 else accel, (3, n, B))
    return W, A, x0, squeeze


def integrate(
    dt: float,
    pqr: np.ndarray,
    accel: np.ndarray,
    x0: np.ndarray,
    g: float = G0,
) -> np.ndarray:
    """Integrate the kinematic equations driven by sampled rates and specific forces.

    The attitude is propagated as a quaternion: over each sample interval the rate is
    taken as varying linearly between samples, whose rotation vector is
    ``ω̄ dt + (ω_k × ω_{k+1}) dt²/12`` (mean rate plus the two-sample coning term), and
    the increments are chained by a vectorised prefix product.  The velocity is
    integrated in NED axes, ``v̇_ned = C_nb a + g``, by the trapezoidal rule, which is
    the same motion as seed 002 eqs. 1.4–1.9 written in body axes; the Euler angles
    and the body velocity are read back from the attitude.  Everything is vectorised
    over time, so several trajectories (columns) cost little more than one — which is
    how the estimator gets its finite-difference sensitivities.  At 50 Hz and body
    rates up to about 1 rad/s the integration error stays well below sensor noise.

    Parameters
    ----------
    dt : float
        Sample interval, s.
    pqr : array, shape (3, n) or (3, n, B)
        Body rates at the samples, rad/s.
    accel : array, shape (3, n) or (3, n, B)
        Specific force at the CG at the samples, m/s².
    x0 : array, shape (7,) or (7, B)
        Initial state u, v, w (m/s, body axes), φ, θ, ψ (rad), h (m).
    g : float
        Gravity, m/s².

    Returns
    -------
    array, shape (7, n) or (7, n, B)
        States u, v, w (m/s), φ, θ, ψ (rad; ψ continuous, not wrapped), h (m) at the samples.
    """
    W, A, x0, squeeze = _columns(pqr, accel, x0)
    B, n = x0.shape[1], W.shape[1]
    # attitude: rotation vector of each interval, then the quaternion increments
    rv = 0.5 * (W[:, :-1] + W[:, 1:]) * dt + cross(W[:, :-1], W[:, 1:]) * (dt * dt / 12.0)
    ang = np.sqrt(np.sum(rv * rv, axis=0))
    half = 0.5 * ang
    # sin(x/2)/x, continued smoothly through x = 0
    k = np.where(ang > 1e-12, np.sin(half) / np.where(ang > 1e-12, ang, 1.0), 0.5 - ang * ang / 48.0)
    dq = np.concatenate([np.cos(half)[None], rv * k[None]], axis=0)  # (4, n-1, B)
    q0 = quat_from_euler(x0[3], x0[4], x0[5])  # (4, B)
    q = np.empty((4, n, B))
    q[:, 0] = q0
    if n > 1:
        q[:, 1:] = quat_multiply(q0[:, None, :], _prefix_product(dq))
    q /= np.sqrt(np.sum(q * q, axis=0))
    C = quat_to_dcm(q)  # (3, 3, n, B)
    # velocity in NED axes: v̇ = C a + g
    f = C[:, 0] * A[0] + C[:, 1] * A[1] + C[:, 2] * A[2]  # (3, n, B)
    f[2] += g
    v = np.empty((3, n, B))
    v[:, 0] = C[:, 0, 0] * x0[0] + C[:, 1, 0] * x0[1] + C[:, 2, 0] * x0[2]
    if n > 1:
        v[:, 1:] = v[:, :1] + np.cumsum(0.5 * dt * (f[:, :-1] + f[:, 1:]), axis=1)
    uvw = C[0] * v[0] + C[1] * v[1] + C[2] * v[2]  # C_bn = C_nbᵀ: uvw_j = Σ_i C_ij v_i
    h = np.empty((n, B))
    h[0] = x0[6]
    if n > 1:
        h[1:] = x0[6] - np.cumsum(0.5 * dt * (v[2, :-1] + v[2, 1:]), axis=0)
    phi = np.unwrap(np.arctan2(C[2, 1], C[2, 2]), axis=0)
    theta = np.arcsin(np.clip(-C[2, 0], -1.0, 1.0))
    psi = np.unwrap(np.arctan2(C[1, 0], C[0, 0]), axis=0)
    # the same branch as the initial angles (x0 may hold ψ = 7 rad, a continuous heading)
    phi = phi + 2 * np.pi * np.round((x0[3] - phi[0]) / (2 * np.pi))
    psi = psi + 2 * np.pi * np.round((x0[5] - psi[0]) / (2 * np.pi))
    out = np.stack([uvw[0], uvw[1], uvw[2], phi, theta, psi, h])  # (7, n, B)
    return out[:, :, 0] if squeeze else out


def state_rates(x: np.ndarray, pqr: np.ndarray, accel: np.ndarray, g: float = G0) -> np.ndarray:
    """Time derivative of the Euler-angle kinematic state (seed 002 eqs. 1.4–1.9 and ḣ).

    Parameters
    ----------
    x : array, shape (7, ...)
        u, v, w (m/s, body axes), φ, θ, ψ (rad), h (m).
    pqr : array, shape (3, ...)
        Body rates, rad/s.
    accel : array, shape (3, ...)
        Specific force at the CG, m/s².
    g : float
        Gravity, m/s².

    Returns
    -------
    array, shape (7, ...)
        u̇, v̇, ẇ (m/s²), φ̇, θ̇, ψ̇ (rad/s), ḣ (m/s).
    """
    uvw, phi, theta = x[:3], x[3], x[4]
    return np.concatenate([translational_rates(uvw, pqr, accel, phi, theta, g), euler_rates(phi, theta, pqr),
                           climb_rate(uvw, phi, theta)[None]])


#: third-order Adams–Bashforth weights of f(t_i), f(t_{i-1}), f(t_{i-2})
AB3_WEIGHTS = (23.0 / 12.0, -16.0 / 12.0, 5.0 / 12.0)


def integrate_euler(
    dt: float,
    pqr: np.ndarray,
    accel: np.ndarray,
    x0: np.ndarray,
    measured: Mapping[int, np.ndarray] | None = None,
    g: float = G0,
) -> np.ndarray:
    """Integrate the Euler-angle body-axis kinematics by third-order Adams–Bashforth.

    The state ``(u, v, w, φ, θ, ψ, h)`` obeys :func:`state_rates`.  States listed in
    ``measured`` are not integrated: wherever the equations need them, their measured
    value at that instant is used (and they are returned as measured).  The first two
    steps are second-order Runge–Kutta (midpoint) steps, with the inputs and measured
    states averaged over the interval for the midpoint; from the third sample on the
    step is ``x_{i+1} = x_i + dt (23 f_i − 16 f_{i−1} + 5 f_{i−2}) / 12`` with
    ``f_i`` the state rates at sample i.  That is the integration of SIDPAC's
    data-compatibility model (Klein & Morelli 2006, §10.2); it is sequential in time
    but vectorised over columns (parameter perturbations).

    Parameters
    ----------
    dt : float
        Sample interval, s.
    pqr, accel : array, shape (3, n) or (3, n, B)
        Body rates (rad/s) and CG specific force (m/s²) at the samples.
    x0 : array, shape (7,) or (7, B)
        Initial state (measured states' entries are ignored).
    measured : mapping of int to array, optional
        State index (0..5) → measured samples, shape (n,) or (n, B).
    g : float
        Gravity, m/s².

    Returns
    -------
    array, shape (7, n) or (7, n, B)
        States at the samples (measured ones as given).
    """
    W, A, x0, squeeze = _columns(pqr, accel, x0)
    B, n = x0.shape[1], W.shape[1]
    meas = {int(k): np.broadcast_to(np.asarray(v, dtype=float).reshape(n, -1), (n, B))
            for k, v in (measured or {}).items()}

    def rates(x: np.ndarray, w: np.ndarray, a: np.ndarray, m: dict[int, np.ndarray]) -> np.ndarray:
        # state_rates written out for (7, B) columns: the loop over time makes the per-call
        # overhead of small array operations the cost, so each term is computed once
        u, v, ww, phi, theta = (m[k] if k in m else x[k] for k in range(5))
        p, q, r = w
        sp, cp, st, ct = np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta)
        qr = q * sp + r * cp
        out = np.empty_like(x)
        out[0] = r * v - q * ww - g * st + a[0]
        out[1] = p * ww - r * u + g * ct * sp + a[1]
        out[2] = q * u - p * v + g * ct * cp + a[2]
        out[3] = p + st / ct * qr
        out[4] = q * cp - r * sp
        out[5] = qr / ct
        out[6] = u * st - v * sp * ct - ww * cp * ct
        return out

    X = np.empty((7, n, B))
    X[:, 0] = x0
    f1 = f2 = None  # rates one and two samples back
    c0, c1, c2 = AB3_WEIGHTS
    for i in range(n - 1):
        xi = X[:, i]
        f0 = rates(xi, W[:, i], A[:, i], {k: v[i] for k, v in meas.items()})
        if i < 2:
            xm = xi + 0.5 * dt * f0
            mid = {k: 0.5 * (v[i] + v[i + 1]) for k, v in meas.items()}
            X[:, i + 1] = xi + dt * rates(xm, 0.5 * (W[:, i] + W[:, i + 1]), 0.5 * (A[:, i] + A[:, i + 1]), mid)
        else:
            X[:, i + 1] = xi + dt * (c0 * f0 + c1 * f1 + c2 * f2)
        f1, f2 = f0, f1
    for k, v in meas.items():
        X[k] = v
    return X[:, :, 0] if squeeze else X
