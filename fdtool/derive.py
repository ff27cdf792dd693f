"""Kinematic channels a log does not hold, derived from the ones it does (motion capture, GPS/INS).

A motion-capture flight (CogniPilot Cubs2: Qualisys pose at 100 Hz) logs position and
attitude only; a small autopilot may log velocity but no accelerometer at a useful rate.
The analysis needs body rates and specific forces, and the rigid-body kinematics give
them:

* **body rates** from the Euler angles: ``[p, q, r] = E(φ, θ)⁻¹ [φ̇, θ̇, ψ̇]``
  (:func:`fdtool.kinematics.equations.body_rates_from_euler`), the angle rates from
  smoothed differentiation (ψ unwrapped first);
* **inertial velocity** from the position: ``[v_N, v_E, v_D] = d/dt [x_N, x_E, x_D]``;
* **specific force** (what an accelerometer at the CG would read) from the inertial
  velocity and the attitude: ``f_body = Cᵀ (dv_NED/dt − [0, 0, g])`` with ``C`` the
  body-to-NED direction cosines, so ``a_z ≈ −g`` in level flight as the canonical
  convention says.

Differentiation amplifies noise by the frequency, so every derivative comes from the
global Fourier (Wiener) smoothed signal (:mod:`fdtool.dsp.smoothing`) with the cut-off
chosen from the signal's own noise floor.  Each derived channel says where it came from
(``source = "derived(phi,theta,psi)"``), the ``derive`` processing step records the
smoother's bandwidth and the estimated noise of every derived channel, and a
:class:`~fdtool.errors.DataQualityWarning` says the same to the user: derived rates and
accelerations carry the bandwidth of the pose, not of an IMU.

The noise of a derivative is estimated from the base signal's white-noise level σ (per
sample, at interval Δt) through an ideal differentiator up to the cut-off f_c:
``σ_ẋ = 2π σ √(2 Δt f_c³ / 3)`` and ``σ_ẍ = (2π)² σ √(2 Δt f_c⁵ / 5)``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from .errors import DataQualityWarning, MappingError
from .flight import Channel, FlightData, ProcessingStep

#: gravity used to remove it from the inertial acceleration, m/s² (standard gravity)
G0 = 9.80665

#: what can be derived, from what (canonical names); in the order the derivations run
DERIVATIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "velocity": (("vn", "ve", "vd"), ("pos_n", "pos_e", "pos_d")),
    "rates": (("p", "q", "r"), ("phi", "theta", "psi")),
    "specific_force": (("ax", "ay", "az"), ("vn", "ve", "vd", "phi", "theta", "psi")),
}


@dataclass(frozen=True)
class Derived:
    """What one derivation produced.

    Attributes
    ----------
    group : str
        Key of :data:`DERIVATIONS`.
    channels : tuple of str
        The derived channels.
    sources : tuple of str
        The channels they came from.
    cutoff_hz : tuple of float
        Smoothing cut-off of each differentiated signal, Hz (the bandwidth of the result).
    noise_std : tuple of float
        Estimated noise σ of each derived channel, in its SI unit: white noise of the source
        through an ideal differentiator up to the cut-off.  Content of the truth above the
        cut-off is not in the derived channel at all: the bandwidth is part of its accuracy.
    base_noise : tuple of float
        Noise σ of each differentiated source signal, in its unit (estimated by the smoother).
    """

    group: str
    channels: tuple[str, ...]
    sources: tuple[str, ...]
    cutoff_hz: tuple[float, ...]
    noise_std: tuple[float, ...]
    base_noise: tuple[float, ...] = ()

    def note(self) -> str:
        """One line for the user: what was derived, its bandwidth and noise."""
        unit = {"rates": ("deg/s", np.degrees(1.0)), "velocity": ("m/s", 1.0),
                "specific_force": ("m/s^2", 1.0)}[self.group]
        noise = ", ".join(f"{c} {s * unit[1]:.2g}" for c, s in zip(self.channels, self.noise_std))
        return (f"{', '.join(self.channels)} derived from {', '.join(self.sources)} by smoothed differentiation "
                f"(bandwidth {min(self.cutoff_hz):.2g}-{max(self.cutoff_hz):.2g} Hz; estimated noise {noise} "
                f"{unit[0]}): not a measurement, the bandwidth of the source")


def _smooth_diff(X: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """Fourier-smoothed columns of ``X``, their derivatives and the smoothing facts (cut-off, noise)."""
    from .dsp.differentiate import fourier_derivative_columns
    from .dsp.smoothing import fourier_smoothing_columns

    xs, xdot = fourier_derivative_columns(X, dt)
    _, infos = fourier_smoothing_columns(X, dt)
    return xs, xdot, infos


def derivative_noise(sigma: float, dt: float, cutoff_hz: float, order: int = 1) -> float:
    """Noise σ of the ``order``-th derivative of white noise σ (per sample, interval ``dt`` s) low-passed at ``cutoff_hz``.

    ``σ_d² = ∫_{−f_c}^{f_c} (2πf)^{2 order} σ² Δt df`` (white noise has the two-sided density σ² Δt).
    """
    k = 2 * order + 1
    return float((2 * np.pi) ** order * sigma * np.sqrt(2.0 * dt * cutoff_hz ** k / k))


def smoothed_attitude(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray,
                      dt: float) -> tuple[np.ndarray, np.ndarray, list[dict[str, Any]]]:
    """Fourier-smoothed Euler angles (rad, shape (3, N); ψ unwrapped), their rates (rad/s) and the smoothing facts."""
    xs, xdot, infos = _smooth_diff(np.column_stack([phi, theta, np.unwrap(psi)]), dt)
    return xs.T, xdot.T, infos


def rates_from_attitude(phi: np.ndarray, theta: np.ndarray, psi: np.ndarray, dt: float) -> tuple[np.ndarray, Derived]:
    """Body rates (rad/s, shape (3, N)) from Euler angles (rad) sampled every ``dt`` s."""
    from .kinematics.equations import body_rates_from_euler

    angles, rates, infos = smoothed_attitude(phi, theta, psi, dt)
    pqr = body_rates_from_euler(angles, rates)
    noise = tuple(derivative_noise(i["noise_std"], dt, i["cutoff_hz"]) for i in infos)
    return pqr, Derived("rates", ("p", "q", "r"), ("phi", "theta", "psi"),
                        tuple(i["cutoff_hz"] for i in infos), noise, tuple(i["noise_std"] for i in infos))


def velocity_from_position(pos: np.ndarray, dt: float) -> tuple[np.ndarray, Derived]:
    """Inertial NED velocity (m/s, shape (3, N)) from NED position (m, shape (3, N))."""
    _, vdot, infos = _smooth_diff(np.asarray(pos, dtype=np.float64).T, dt)
    noise = tuple(derivative_noise(i["noise_std"], dt, i["cutoff_hz"]) for i in infos)
    return vdot.T, Derived("velocity", ("vn", "ve", "vd"), ("pos_n", "pos_e", "pos_d"),
                           tuple(i["cutoff_hz"] for i in infos), noise, tuple(i["noise_std"] for i in infos))


def specific_force_from_velocity(vel: np.ndarray, phi: np.ndarray, theta: np.ndarray, psi: np.ndarray,
                                 dt: float, of_position: Derived | None = None) -> tuple[np.ndarray, Derived]:
    """Body-axis specific force (m/s², shape (3, N)) from NED velocity (m/s, (3, N)) and Euler angles (rad).

    ``f_body = Cᵀ (dv/dt − [0, 0, g])``: a level, unaccelerated aircraft reads ``a_z = −g``.
    ``C`` is formed from the smoothed attitude: gravity projected through the raw angles would
    add g·σ_angle of noise to every axis (0.017 m/s² for 0.1° of attitude noise).

    Parameters
    ----------
    of_position : Derived, optional
        When the velocity was itself derived from the position (:func:`velocity_from_position`):
        the velocity is then already smooth, so it is differentiated with the position's cut-off
        and the noise is that of a second derivative of the position.
    """
    from .dsp.differentiate import fourier_derivative_columns
    from .kinematics.equations import dcm_body_to_ned

    V = np.asarray(vel, dtype=np.float64).T
    if of_position is None:
        _, adot, infos = _smooth_diff(V, dt)
        cut = tuple(i["cutoff_hz"] for i in infos)
        noise_ned = np.array([derivative_noise(i["noise_std"], dt, i["cutoff_hz"]) for i in infos])
    else:
        cut = of_position.cutoff_hz
        adot = np.column_stack([fourier_derivative_columns(V[:, [j]], dt, cutoff_hz=cut[j])[1][:, 0]
                                for j in range(3)])
        noise_ned = np.array([derivative_noise(s, dt, c, order=2) for s, c in zip(of_position.base_noise, cut)])
    acc = adot.T - np.array([0.0, 0.0, G0])[:, None]
    angles, _, ainfos = smoothed_attitude(phi, theta, psi, dt)
    C = dcm_body_to_ned(*angles)  # (3, 3, N)
    f = np.einsum("jin,jn->in", C, acc)  # Cᵀ a
    # the rotation mixes the three axes: a body axis gets the root-mean-square of the NED noises,
    # plus gravity through the smoothed attitude's noise (white noise low-passed at the cut-off)
    att = np.array([i["noise_std"] * np.sqrt(2.0 * dt * i["cutoff_hz"]) for i in ainfos])
    noise = tuple(float(np.sqrt(np.mean(noise_ned ** 2) + (G0 * np.sqrt(np.mean(att ** 2))) ** 2)) for _ in range(3))
    sources = ("pos_n", "pos_e", "pos_d") if of_position is not None else ("vn", "ve", "vd")
    return f, Derived("specific_force", ("ax", "ay", "az"), sources + ("phi", "theta", "psi"), cut, noise,
                      tuple(noise_ned))


def derivable(names: Sequence[str]) -> set[str]:
    """Canonical channels that :func:`derive_kinematics` would add to a flight holding ``names``
    (a group only when none of its channels is logged, as there)."""
    have = set(names)
    out: set[str] = set()
    for made, needs in DERIVATIONS.values():
        if all(n in have or n in out for n in needs) and not any(m in have for m in made):
            out.update(made)
    return out


def derive_kinematics(flight: FlightData, groups: Sequence[str] | None = None) -> tuple[FlightData, tuple[Derived, ...]]:
    """Add the kinematic channels the flight lacks and its other channels give.

    Parameters
    ----------
    flight : FlightData
        A uniform flight of canonical channels (after mapping and resampling).
    groups : sequence of str, optional
        Derivations to try (keys of :data:`DERIVATIONS`); all by default.  A group runs only
        when none of its channels is logged and all its sources are present (a logged channel
        is never replaced).

    Returns
    -------
    (FlightData, tuple of Derived)
        The flight with the derived channels and a ``derive`` processing step (bandwidths,
        noise), and what was derived.  A :class:`DataQualityWarning` names each derivation.

    Raises
    ------
    MappingError
        The flight is not uniformly sampled, or an unknown group was asked for.
    """
    groups = tuple(DERIVATIONS) if groups is None else tuple(groups)
    bad = [g for g in groups if g not in DERIVATIONS]
    if bad:
        raise MappingError(f"derive: unknown derivation(s) {', '.join(bad)} (known: {', '.join(DERIVATIONS)})")
    where = flight.meta.get("path", flight.flight_id)
    done: list[Derived] = []
    for group in DERIVATIONS:
        made, needs = DERIVATIONS[group]
        if group not in groups or any(m in flight for m in made) or not all(n in flight for n in needs):
            continue
        if not flight.is_uniform:
            raise MappingError(f"{where}: deriving {', '.join(made)} needs a uniformly sampled flight (resample first)")
        t, dt = flight.time, flight.dt
        if t.size < 16:
            raise MappingError(f"{where}: too few samples ({t.size}) to derive {', '.join(made)}")
        v = {n: flight.values(n) for n in needs}
        if group == "velocity":
            arr, info = velocity_from_position(np.array([v["pos_n"], v["pos_e"], v["pos_d"]]), dt)
        elif group == "rates":
            arr, info = rates_from_attitude(v["phi"], v["theta"], v["psi"], dt)
        else:
            of_pos = next((d for d in done if d.group == "velocity"), None)
            arr, info = specific_force_from_velocity(np.array([v["vn"], v["ve"], v["vd"]]), v["phi"], v["theta"],
                                                     v["psi"], dt, of_position=of_pos)
        from .channels import canonical_unit

        src = f"derived({','.join(info.sources)})"
        new = [Channel(n, t, arr[i], canonical_unit(n), source=src, source_unit=canonical_unit(n),
                       meta={"derived": group, "cutoff_hz": info.cutoff_hz[min(i, len(info.cutoff_hz) - 1)],
                             "noise_std": info.noise_std[i]})
               for i, n in enumerate(made)]
        flight = flight.with_channels(new, ProcessingStep("derive", {
            "group": group, "channels": list(made), "sources": list(info.sources), "method": "fourier smoothed derivative",
            "cutoff_hz": list(info.cutoff_hz), "noise_std": list(info.noise_std),
            "source_noise_std": list(info.base_noise)}))
        warnings.warn(f"{where}: {info.note()}", DataQualityWarning, stacklevel=2)
        done.append(info)
    return flight, tuple(done)


__all__ = ["DERIVATIONS", "Derived", "derivable", "derive_kinematics", "derivative_noise", "rates_from_attitude",
           "specific_force_from_velocity", "velocity_from_position"]
