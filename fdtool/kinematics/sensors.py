"""Where the sensors are, and the angular accelerations their lever arms need.

One job: sensor positions from the aircraft config (relative to the CG, body axes)
and a smoothed derivative of the body rates for the accelerometer lever arm.
"""

from __future__ import annotations

import numpy as np

from ..aircraft import AircraftConfig


def sensor_position(aircraft: AircraftConfig | None, name: str) -> np.ndarray:
    """Position of sensor ``name`` relative to the CG, m (body axes); zeros (at the CG) when not configured."""
    if aircraft is None or name not in aircraft.sensors:
        return np.zeros(3)
    return aircraft.sensor_position(name)


def accelerometer_position(aircraft: AircraftConfig | None) -> np.ndarray:
    """Accelerometer position, m: the ``accelerometer`` sensor, else the ``imu``, else the CG."""
    has_acc = aircraft is not None and "accelerometer" in aircraft.sensors
    return sensor_position(aircraft, "accelerometer" if has_acc else "imu")


def smoothed_derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """Smoothed time derivative over a 0.2 s window (rad/s² from rad/s, or any unit per s).

    The slope of a least-squares line (equivalently a quadratic Savitzky–Golay fit) over
    the window, ``Σ k x[i+k] / (dt Σ k²)``; central differences within half a window of
    the ends.

    Parameters
    ----------
    x : array, shape (n,)
        Samples.
    dt : float
        Sample interval, s.

    Returns
    -------
    array, shape (n,)
        dx/dt in the unit of ``x`` per second.
    """
    h = max(2, int(round(0.1 / dt)))
    out = np.gradient(x, dt)
    if x.size > 2 * h + 1:
        k = np.arange(-h, h + 1, dtype=float)
        # np.convolve flips the kernel, so pass it reversed to correlate with k
        out[h:-h] = np.convolve(x, k[::-1] / (dt * np.sum(k * k)), mode="valid")
    return out
