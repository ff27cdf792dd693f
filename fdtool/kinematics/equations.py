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


def integrate(
    dt: float,
    pqr: np.ndarray,
    accel: np.ndarray,
    x0: np.ndarray,
    g: float = G0,
) -> np.ndarray:
    """Integrate the kinematic equations driven by sampled rates and specific forces.

    Second-order Runge–Kutta (Heun) with the inputs taken at the sample times, i.e.
    linearly interpolated between samples.  At 50 Hz and body rates below about
    1 rad/s the integration error stays well below sensor noise over a minute.
    Several trajectories (columns) are integrated in one pass, which is how the
    estimator gets its finite-difference sensitivities cheaply.

    Parameters
    ----------
    dt : float
        Sample interval, s.
    pqr : array, shape (3, n) or (3, n, B)
        Body rates at the samples, rad/s.
    accel : array, shape (3, n) or (3, n, B)
        Specific force at the CG at the samples, m/s².
    x0 : array, shape (7,) or (7, B)
        Initial state u, v, w (m/s), φ, θ, ψ (rad), h (m).
    g : float
        Gravity, m/s².

    Returns
    -------
    array, shape (7, n) or (7, n, B)
        States at the sample times.
    """
    pqr = np.asarray(pqr, dtype=float)
    accel = np.asarray(accel, dtype=float)
    x0 = np.asarray(x0, dtype=float)
    squeeze = x0.ndim == 1
    if squeeze:
        x0 = x0[:, None]
    B = x0.shape[1]
    n = pqr.shape[1]
    if pqr.ndim == 2:
        pqr = np.broadcast_to(pqr[:, :, None], (3, n, B))
    if accel.ndim == 2:
        accel = np.broadcast_to(accel[:, :, None], (3, n, B))
    # inputs as (n, 3, B) contiguous so each step reads one block
    W = np.ascontiguousarray(np.moveaxis(pqr, 1, 0))
    A = np.ascontiguousarray(np.moveaxis(accel, 1, 0))
    out = np.empty((n, 7, B))
    x = x0.copy()
    out[0] = x
    h2 = 0.5 * dt

    def f(x: np.ndarray, w: np.ndarray, a: np.ndarray) -> np.ndarray:
        u, v, ww, phi, theta = x[0], x[1], x[2], x[3], x[4]
        p, q, r = w[0], w[1], w[2]
        st, ct = np.sin(theta), np.cos(theta)
        sp, cp = np.sin(phi), np.cos(phi)
        qr = q * sp + r * cp
        d = np.empty_like(x)
        d[0] = r * v - q * ww - g * st + a[0]
        d[1] = p * ww - r * u + g * ct * sp + a[1]
        d[2] = q * u - p * v + g * ct * cp + a[2]
        d[3] = p + st / ct * qr
        d[4] = q * cp - r * sp
        d[5] = qr / ct
        d[6] = u * st - v * sp * ct - ww * cp * ct
        return d

    for k in range(n - 1):
        k0 = f(x, W[k], A[k])
        xp = x + dt * k0
        k1 = f(xp, W[k + 1], A[k + 1])
        x = x + h2 * (k0 + k1)
        out[k + 1] = x
    res = np.moveaxis(out, 0, 1)
    return res[:, :, 0] if squeeze else res
