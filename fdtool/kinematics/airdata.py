"""Air data without vanes or pitot: V, α, β from inertial velocity, attitude and a constant wind.

Small UAVs and PX4 logs often have GNSS/INS velocity (``vn ve vd``) and attitude but
no α/β vanes, and sometimes no pitot (seed 001).  With a constant wind W (NED) the
air-relative body velocity is ``v_air = C_bn (v_ned − W)`` and V, α, β follow from
seed 002 eqs. 1.10–1.12.  The horizontal wind is estimated by least squares:

* with a measured airspeed ``V`` (pitot but no vanes): ``|v_ned − W| = V`` (the wind
  triangle), solved by Gauss–Newton;
* without it: the sideslip velocity is assumed zero on average (coordinated flight),
  ``e_yᵀ C_bn (v_ned − W) = 0``, which is linear in W.

Either needs heading changes to separate the wind from the aircraft's own velocity;
when the normal matrix is near-singular the wind is reported as undetermined and
taken as zero.  The vertical wind is taken as zero (it is not separable from the
angle of attack without a vane).  Standard errors use a Bartlett-tapered
coloured-residual correction because the residuals (real sideslip, turbulence) are
far from white.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import EstimationError
from ..flight import Channel, FlightData
from . import equations as eq


@dataclass(frozen=True)
class AirDataResult:
    """Wind estimate and the flight with V, α, β and wind channels added.

    Attributes
    ----------
    flight : FlightData
        Input flight plus those of ``V`` (m/s), ``alpha``, ``beta`` (rad) it lacked, and
        ``wind_n wind_e wind_d`` (m/s).
    wind : numpy.ndarray
        Wind (north, east, down), m/s (NaN components when undetermined).
    stderr : numpy.ndarray
        Standard errors of ``wind``, m/s.
    method : str
        ``"airspeed"`` (wind triangle with measured V) or ``"zero sideslip"``.
    determined : bool
        Whether the data determine the horizontal wind.
    warnings : tuple of str
        Problems found.
    """

    flight: FlightData
    wind: np.ndarray
    stderr: np.ndarray
    method: str
    determined: bool
    confidence: float = 0.95
    warnings: tuple[str, ...] = field(default_factory=tuple)

    def rows(self) -> list[dict[str, Any]]:
        """Rows for the compatibility table (``wind_n``, ``wind_e``)."""
        from statistics import NormalDist

        z = NormalDist().inv_cdf(0.5 + self.confidence / 2.0)
        out = []
        for k, name in enumerate(("wind_n", "wind_e")):
            v, s = float(self.wind[k]), float(self.stderr[k])
            det = bool(self.determined)
            out.append({"parameter": name, "value": v if det else float("nan"), "stderr": s if det else float("nan"),
                        "ci_low": v - z * s if det else float("nan"), "ci_high": v + z * s if det else float("nan"),
                        "significant": bool(det and abs(v) > z * s), "determined": det, "nominal": 0.0,
                        "stderr_conventional": s if det else float("nan"), "unit": "m/s",
                        "note": f"from inertial velocity ({self.method})" if det else
                        "heading changes too small to separate wind from ground speed; wind taken as 0"})
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        return {"method": self.method, "determined": self.determined,
                "wind_ned_mps": [None if not math.isfinite(x) else float(x) for x in self.wind],
                "stderr_mps": [None if not math.isfinite(x) else float(x) for x in self.stderr],
                "warnings": list(self.warnings)}


def _bartlett_cov(J: np.ndarray, e: np.ndarray) -> np.ndarray:
    """(JᵀJ)⁻¹ Jᵀ Ω J (JᵀJ)⁻¹ with Ω from the Bartlett-tapered residual autocovariance."""
    n = e.size
    L = max(1, n // 10)
    JtJi = np.linalg.inv(J.T @ J)
    mid = np.zeros((J.shape[1], J.shape[1]))
    e = e - e.mean()
    for tau in range(L + 1):
        r = float(np.dot(e[: n - tau], e[tau:])) / n * (1.0 - tau / (L + 1))
        blk = J[: n - tau].T @ J[tau:]
        mid += r * (blk if tau == 0 else blk + blk.T)
    return JtJi @ mid @ JtJi


def estimate_wind(vned: np.ndarray, phi: np.ndarray, theta: np.ndarray, psi: np.ndarray,
                  V: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, str, bool]:
    """Constant horizontal wind from inertial velocity and attitude.

    Parameters
    ----------
    vned : array, shape (3, n)
        Inertial velocity north, east, down, m/s.
    phi, theta, psi : array, shape (n,)
        Euler angles, rad.
    V : array, shape (n,), optional
        Measured true airspeed, m/s; without it the zero-sideslip condition is used.

    Returns
    -------
    wind : array (3,)
        Wind north, east, down (down fixed at 0), m/s.
    stderr : array (3,)
        Standard errors, m/s.
    method : str
        ``"airspeed"`` or ``"zero sideslip"``.
    determined : bool
        False when the normal matrix is near-singular (too little heading change).
    """
    C = eq.dcm_body_to_ned(phi, theta, psi)  # (3, 3, n)
    if V is not None:
        method = "airspeed"
        W = np.zeros(2)
        for _ in range(20):
            d = vned[:2] - W[:, None]
            rng_ = np.sqrt(d[0] ** 2 + d[1] ** 2 + vned[2] ** 2)
            e = V - rng_
            # e = V − |v − W|, so de/dW = (v − W)/|v − W|; Gauss–Newton: J δ = −e
            J = (d / np.maximum(rng_, 1e-6)).T
            step, *_ = np.linalg.lstsq(J, -e, rcond=None)
            W = W + step
            if np.max(np.abs(step)) < 1e-6:
                break
        d = vned[:2] - W[:, None]
        rng_ = np.sqrt(d[0] ** 2 + d[1] ** 2 + vned[2] ** 2)
        e = V - rng_
        J = (d / np.maximum(rng_, 1e-6)).T
    else:
        method = "zero sideslip"
        # body y component of v_air: C[:, 1]ᵀ (v − W) = 0  →  C[0,1] W_n + C[1,1] W_e = C[:,1]ᵀ v
        J = np.stack([C[0, 1], C[1, 1]], axis=1)
        y = np.einsum("in,in->n", C[:, 1], vned)
        W, *_ = np.linalg.lstsq(J, y, rcond=None)
        e = y - J @ W
    JtJ = J.T @ J
    ev = np.linalg.eigvalsh(JtJ)
    # the wind is separable only if the aircraft's heading changes: with (nearly) unit rows the
    # smaller eigenvalue over the trace is the spread of directions (≈ δ²/3 for headings ±δ rad);
    # 0.01 corresponds to about ±10° of heading change
    determined = bool(ev[0] > 0.01 * max(float(np.sum(ev)), 1e-300))
    if not determined:
        return np.array([np.nan, np.nan, 0.0]), np.array([np.nan, np.nan, 0.0]), method, False
    cov = _bartlett_cov(J, e)
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    return np.array([W[0], W[1], 0.0]), np.array([se[0], se[1], 0.0]), method, True


def airdata_from_inertial(flight: FlightData, confidence: float = 0.95,
                          wind: tuple[float, float, float] | None = None,
                          wind_source: str = "given") -> AirDataResult:
    """Add V, α, β (and the wind) to a flight that has inertial velocity and attitude.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight with ``vn ve vd`` (m/s) and ``phi theta psi`` (rad); an
        optional ``V`` (m/s) is used for the wind triangle.
    confidence : float
        Level of the wind's confidence intervals.
    wind : (float, float, float), optional
        Known wind north, east, down (m/s); estimated when omitted.
    wind_source : str
        Where a known ``wind`` comes from (recorded as the method).

    Returns
    -------
    AirDataResult
        The flight with ``V``, ``alpha``, ``beta``, ``wind_n``, ``wind_e``, ``wind_d`` channels.

    Raises
    ------
    EstimationError
        Inertial velocity or attitude missing.
    """
    need = [c for c in ("vn", "ve", "vd", "phi", "theta", "psi") if c not in flight]
    if need:
        raise EstimationError(f"air data from inertial velocity: flight {flight.flight_id!r} lacks "
                              f"{', '.join(need)}")
    t = flight.time
    vned = np.stack([flight.values(c) for c in ("vn", "ve", "vd")])
    phi, theta, psi = (flight.values(c) for c in ("phi", "theta", "psi"))
    warn: list[str] = []
    if wind is not None:
        W = np.asarray(wind, dtype=float)
        se = np.zeros(3)
        method, det = wind_source, True
    else:
        W, se, method, det = estimate_wind(vned, phi, theta, psi, flight.values("V") if "V" in flight else None)
        if not det:
            warn.append(f"air data from inertial velocity: flight {flight.flight_id!r} has too little heading "
                        f"change to estimate the wind; wind taken as zero, so V, alpha, beta are ground-relative")
            import warnings

            from ..errors import IdentifiabilityWarning
            warnings.warn(warn[-1], IdentifiabilityWarning, stacklevel=2)
    Wu = np.where(np.isfinite(W), W, 0.0)
    C = eq.dcm_body_to_ned(phi, theta, psi)
    vb = np.einsum("jin,jn->in", C, vned - Wu[:, None])  # C_bn = C_nbᵀ
    V, alpha, beta = eq.air_data(vb)
    chans = [Channel("V", t, V, "m/s", source="vn ve vd phi theta psi wind"),
             Channel("alpha", t, alpha, "rad", source="vn ve vd phi theta psi wind"),
             Channel("beta", t, beta, "rad", source="vn ve vd phi theta psi wind")]
    chans = [c for c in chans if c.name not in flight]  # measured air data are kept
    chans += [Channel(f"wind_{c}", t, np.full(t.size, Wu[k]), "m/s", source=f"constant wind ({method})")
              for k, c in enumerate("ned")]
    return AirDataResult(flight.with_channels(chans), W, se, method, det, confidence, tuple(warn))
