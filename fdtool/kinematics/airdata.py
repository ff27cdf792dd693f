"""Air data without vanes: V, α, β from inertial velocity, attitude and an estimated wind, with σ.

Small UAVs and PX4 logs often have GNSS/INS velocity (``vn ve vd``) and attitude but
no α/β vanes, and sometimes no pitot (seed 001).  With a wind W (NED) the
air-relative body velocity is ``v_air = C_bn (v_ned − W)`` and V, α, β follow from
seed 002 eqs. 1.10–1.12.  The horizontal wind is estimated by least squares:

* with a measured airspeed ``V`` (pitot, no vanes): ``|v_ned − W| = V`` (the wind
  triangle), solved by Gauss–Newton;
* without it: the sideslip velocity is assumed zero on average (coordinated flight),
  ``e_yᵀ C_bn (v_ned − W) = 0``, which is linear in W.

The wind is ``constant`` or ``piecewise_linear`` in time (slowly varying; knots every
``knot_s`` seconds).  Either needs heading changes to separate the wind from the
aircraft's own velocity: a knot whose neighbourhood turns less than about ±10° is
merged into its neighbours, and a flight that never turns leaves the wind
undetermined (reported so, taken as zero: the air data are then ground-relative).
The vertical wind is taken as zero: without an α vane it cannot be told apart from
the angle of attack.

Standard errors: the residuals (turbulence, real sideslip) are far from white and, on
a small UAV, stay correlated for a good part of a short record (Dryden scale lengths
of hundreds of metres at low altitude: correlation times of about 10 s).  They are
modelled as first-order Gauss–Markov plus white noise, fitted by restricted maximum
likelihood, and the wind's covariance is the least-squares covariance under that
model (:func:`fdtool.kinematics.covariance.gauss_markov_cov`).  The per-sample σ of
V, α, β add to the wind's the turbulence the reconstruction cannot see: the gust that
is in the inertial but not in the air-relative velocity, ``δα ≈ w_g/V``,
``δβ ≈ v_g/V``.  Its level is the residual level (the along-track gust with a pitot,
the lateral gust plus real sideslip without) and is assumed the same on every axis
(isotropic turbulence: exact at altitude, conservative near the ground where
vertical gusts are weaker).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, Sequence

import numpy as np

from ..aircraft import AIR_DATA_SENSORS, AircraftConfig
from ..errors import EstimationError, IdentifiabilityWarning
from ..flight import Channel, FlightData
from ..settings import CompatSettings
from . import equations as eq
from .covariance import gauss_markov_cov, gauss_markov_noise, input_noise_std

#: wind models of the reconstruction
WIND_MODELS = ("constant", "piecewise_linear")
#: the heading spread a wind knot needs: smallest over summed eigenvalue of the normal matrix of the
#: heading directions (≈ δ²/3 for headings ±δ rad; 0.01 is about ±10°)
MIN_SPREAD = 0.01
#: a wind coefficient whose standard error exceeds this fraction of the airspeed is undetermined
SIGMA_LIMIT = 0.25
INERTIAL = ("vn", "ve", "vd", "phi", "theta", "psi")


@dataclass(frozen=True)
class WindEstimate:
    """A horizontal wind, constant or piecewise linear in time, with its covariance.

    Attributes
    ----------
    knots_s : numpy.ndarray
        Knot times, s (one entry for a constant wind).
    coef : numpy.ndarray, shape (K, 2)
        Wind north, east at the knots, m/s (NaN when undetermined).
    cov : numpy.ndarray, shape (2K, 2K)
        Covariance of ``coef`` flattened knot by knot (north, east, north, east...), (m/s)².
    model : str
        ``constant`` or ``piecewise_linear``.
    method : str
        ``airspeed`` (wind triangle with the pitot) or ``zero sideslip``.
    determined : bool
        Whether the data determine the wind.
    gust_std : float
        Residual level (turbulence plus the sensors' white noise; plus real sideslip
        without a pitot), m/s.
    lag : int
        Correlation time of the residuals' Gauss–Markov part, samples.
    note : str
        Why the wind is undetermined, or how the knots were merged.
    """

    knots_s: np.ndarray
    coef: np.ndarray
    cov: np.ndarray
    model: str
    method: str
    determined: bool
    gust_std: float = 0.0
    lag: int = 0
    note: str = ""

    def basis(self, t: np.ndarray) -> np.ndarray:
        """Basis functions at times ``t`` (s): shape (n, K); ones for a constant wind, hat functions otherwise."""
        return wind_basis(np.asarray(t, dtype=float), self.knots_s)

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Wind (3, n) (down = 0; zero where undetermined) and its standard errors (2, n) at times ``t``, m/s."""
        B = self.basis(t)
        c = np.where(np.isfinite(self.coef), self.coef, 0.0)
        W = np.zeros((3, B.shape[0]))
        W[:2] = (B @ c).T
        var = np.zeros((2, B.shape[0]))
        if self.determined:
            for k in range(2):
                sub = self.cov[k::2, k::2]
                var[k] = np.einsum("nk,kl,nl->n", B, sub, B)
        return W, np.sqrt(np.maximum(var, 0.0))

    def rows(self, confidence: float = 0.95) -> list[dict[str, Any]]:
        """Rows for the compatibility table: ``wind_n``/``wind_e`` (``wind_n@30s``… for knots)."""
        z = NormalDist().inv_cdf(0.5 + confidence / 2.0)
        out = []
        se = np.sqrt(np.maximum(np.diag(self.cov), 0.0)) if self.determined else np.full(2 * self.knots_s.size, np.nan)
        for i, tk in enumerate(self.knots_s):
            for k, comp in enumerate(("wind_n", "wind_e")):
                name = comp if self.knots_s.size == 1 else f"{comp}@{tk:g}s"
                det = bool(self.determined)
                v = float(self.coef[i, k]) if det else float("nan")
                s = float(se[2 * i + k]) if det else float("nan")
                out.append({"parameter": name, "value": v, "stderr": s,
                            "ci_low": v - z * s, "ci_high": v + z * s,
                            "significant": bool(det and abs(v) > z * s), "determined": det, "nominal": 0.0,
                            "stderr_conventional": float("nan"), "stderr_colored": s, "stderr_input": 0.0,
                            "stderr_ratio": float("nan"), "unit": "m/s",
                            "note": self.note if not det else "",
                            "source": f"inertial velocity ({self.method}, {self.model} wind)", "recipe_name": ""})
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        def fin(x: float) -> float | None:
            return float(x) if math.isfinite(x) else None

        se = np.sqrt(np.maximum(np.diag(self.cov), 0.0)) if self.determined else np.full(2 * self.knots_s.size, np.nan)
        return {"model": self.model, "method": self.method, "determined": self.determined,
                "knots_s": [float(x) for x in self.knots_s],
                "wind_ne_mps": [[fin(v) for v in row] for row in self.coef],
                "stderr_mps": [[fin(se[2 * i]), fin(se[2 * i + 1])] for i in range(self.knots_s.size)],
                "gust_std_mps": self.gust_std, "lag_samples": self.lag, "note": self.note}


def wind_basis(t: np.ndarray, knots: np.ndarray) -> np.ndarray:
    """Constant (one knot) or piecewise-linear hat-function basis (n, K) at times ``t``."""
    if knots.size == 1:
        return np.ones((t.size, 1))
    B = np.zeros((t.size, knots.size))
    tc = np.clip(t, knots[0], knots[-1])
    j = np.clip(np.searchsorted(knots, tc, side="right") - 1, 0, knots.size - 2)
    frac = (tc - knots[j]) / (knots[j + 1] - knots[j])
    B[np.arange(t.size), j] = 1.0 - frac
    B[np.arange(t.size), j + 1] = frac
    return B


def _spread(psi: np.ndarray, weights: np.ndarray) -> float:
    """Heading spread: smallest over summed eigenvalue of Σ w (cos ψ, sin ψ)ᵀ(cos ψ, sin ψ)."""
    d = np.stack([np.cos(psi), np.sin(psi)], axis=1) * np.sqrt(weights)[:, None]
    ev = np.linalg.eigvalsh(d.T @ d)
    return float(ev[0] / max(float(np.sum(ev)), 1e-300))


def _knots(t: np.ndarray, psi: np.ndarray, model: str, knot_s: float) -> tuple[np.ndarray, str]:
    """Knot times for the wind: evenly spaced, then merged where the heading hardly changes."""
    if model == "constant":
        return np.array([float(t[0])]), ""
    T = float(t[-1] - t[0])
    K = max(2, int(round(T / knot_s)) + 1)
    knots = np.linspace(float(t[0]), float(t[-1]), K)
    merged = 0
    while knots.size > 2:
        B = wind_basis(t, knots)
        spreads = np.array([_spread(psi, B[:, k]) for k in range(knots.size)])
        worst = int(np.argmin(spreads))
        if spreads[worst] >= MIN_SPREAD:
            break
        # drop the worst-observed knot: its neighbours' hat functions take over its span
        if worst == 0:
            knots = np.delete(knots, 1)
        elif worst == knots.size - 1:
            knots = np.delete(knots, knots.size - 2)
        else:
            knots = np.delete(knots, worst)
        merged += 1
    note = f"{merged} knot(s) merged where the heading changed too little" if merged else ""
    if knots.size == 2 and min(_spread(psi, b) for b in wind_basis(t, knots).T) < MIN_SPREAD:
        return np.array([float(t[0])]), "heading changes too small for a varying wind; constant wind fitted"
    return knots, note


def fit_wind(t: np.ndarray, vned: np.ndarray, phi: np.ndarray, theta: np.ndarray, psi: np.ndarray,
             V: np.ndarray | None = None, model: str = "constant", knot_s: float = 60.0) -> WindEstimate:
    """Horizontal wind from inertial velocity and attitude (and the pitot airspeed, when there is one).

    Parameters
    ----------
    t : array, shape (n,)
        Time, s.
    vned : array, shape (3, n)
        Inertial velocity north, east, down, m/s.
    phi, theta, psi : array, shape (n,)
        Euler angles, rad.
    V : array, shape (n,), optional
        Measured true airspeed, m/s; without it the zero-sideslip condition is used.
    model : str
        ``constant`` or ``piecewise_linear``.
    knot_s : float
        Knot spacing of the piecewise-linear wind, s.

    Returns
    -------
    WindEstimate
    """
    if model not in WIND_MODELS:
        raise EstimationError(f"compat.wind_model = {model!r}: use one of {', '.join(WIND_MODELS)}")
    knots, note = _knots(t, psi, model, knot_s)
    model_used = "constant" if knots.size == 1 else model
    B = wind_basis(t, knots)
    K = knots.size
    method = "airspeed" if V is not None else "zero sideslip"
    V_ref = float(np.nanmedian(V)) if V is not None else float(np.median(np.linalg.norm(vned, axis=0)))
    nan = WindEstimate(knots, np.full((K, 2), np.nan), np.full((2 * K, 2 * K), np.nan), model_used, method, False,
                       note="heading changes too small to separate the wind from the ground speed; wind taken as 0")
    if _spread(psi, np.ones(t.size)) < MIN_SPREAD:
        return nan
    C = eq.dcm_body_to_ned(phi, theta, psi)  # (3, 3, n)
    c, J, y = _solve_wind(B, vned, C, V)
    # the noise model comes from the constant-wind fit: a varying wind absorbs the turbulence's
    # slow part as "wind" and leaves residuals that look whiter than the turbulence is (measured:
    # knot intervals covering 66-86 % instead of 95 %); the constant fit leaves it (and any real
    # drift) in the residuals, which errs on the safe side
    J0, y0 = (J, y) if K == 1 else _solve_wind(np.ones((t.size, 1)), vned, C, V)[1:]
    # a small UAV's record spans few turbulence correlation times: the parametric Gauss–Markov
    # covariance (restricted ML) is honest there, a truncated correlation sum is not
    noise = gauss_markov_noise(J0, y0)
    cov_flat = gauss_markov_cov(J, noise)
    lag = int(round(noise.tau_samples))
    # the per-sample air-data σ take the residual level: gusts (plus real sideslip without a pitot)
    # and the sensors' white noise
    gust2 = noise.gust_var + noise.white_var
    # reorder (north knots, east knots) to knot by knot (north, east, north, east...)
    order = np.ravel(np.column_stack([np.arange(K), K + np.arange(K)]))
    cov = cov_flat[np.ix_(order, order)]
    se = np.sqrt(np.maximum(np.diag(cov), 0.0))
    if not np.all(np.isfinite(se)) or np.max(se) > SIGMA_LIMIT * V_ref:
        worst = float(np.nanmax(se)) if np.any(np.isfinite(se)) else float("nan")
        return WindEstimate(knots, np.full((K, 2), np.nan), np.full((2 * K, 2 * K), np.nan), model_used, method,
                            False, note=f"wind standard error {worst:.3g} m/s exceeds {SIGMA_LIMIT:g} of the "
                                        f"airspeed ({SIGMA_LIMIT * V_ref:.3g} m/s); wind taken as 0")
    return WindEstimate(knots, c, cov, model_used, method, True, math.sqrt(max(gust2, 0.0)), lag, note)


def _solve_wind(B: np.ndarray, vned: np.ndarray, C: np.ndarray,
                V: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Wind coefficients (K, 2) on basis B (n, K), and the regression (J, y) at the solution.

    With the pitot: Gauss–Newton on ``e = V − |v − W|`` (``J = ∂e/∂c``, ``y = −e``, so that
    ``y ≈ J δc``); without: the linear zero-sideslip regression ``C[:,1]ᵀ v = J c``.
    Columns of J: north coefficients, then east.
    """
    K = B.shape[1]
    if V is None:
        # body y component of v_air: C[:, 1]ᵀ (v − W) = 0  →  C[0,1] W_n + C[1,1] W_e = C[:,1]ᵀ v
        J = np.concatenate([C[0, 1][:, None] * B, C[1, 1][:, None] * B], axis=1)
        y = np.einsum("in,in->n", C[:, 1], vned)
        sol, *_ = np.linalg.lstsq(J, y, rcond=None)
        return np.stack([sol[:K], sol[K:]], axis=1), J, y

    def linearised(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        d = vned[:2] - (B @ c).T
        rng = np.sqrt(d[0] ** 2 + d[1] ** 2 + vned[2] ** 2)
        # e = V − |v − W|, so de/dW = (v − W)/|v − W| (horizontal); dW/dc = basis
        u = (d / np.maximum(rng, 1e-6)).T  # (n, 2)
        return np.concatenate([u[:, :1] * B, u[:, 1:] * B], axis=1), -(V - rng)

    c = np.zeros((K, 2))
    for _ in range(30):
        J, y = linearised(c)
        step, *_ = np.linalg.lstsq(J, y, rcond=None)
        c = c + np.stack([step[:K], step[K:]], axis=1)
        if np.max(np.abs(step)) < 1e-7:
            break
    J, y = linearised(c)
    return c, J, y


def estimate_wind(vned: np.ndarray, phi: np.ndarray, theta: np.ndarray, psi: np.ndarray,
                  V: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, str, bool]:
    """Constant horizontal wind from inertial velocity and attitude (see :func:`fit_wind`).

    Returns
    -------
    wind : array (3,)
        Wind north, east, down (down fixed at 0), m/s (NaN north/east when undetermined).
    stderr : array (3,)
        Standard errors, m/s.
    method : str
        ``"airspeed"`` or ``"zero sideslip"``.
    determined : bool
        False when the heading changes too little (or the σ is too large).
    """
    est = fit_wind(np.arange(np.shape(psi)[0], dtype=float), vned, phi, theta, psi, V)
    se = np.sqrt(np.maximum(np.diag(est.cov), 0.0)) if est.determined else np.full(2, np.nan)
    return (np.array([est.coef[0, 0], est.coef[0, 1], 0.0]), np.array([se[0], se[1], 0.0]), est.method,
            est.determined)


@dataclass(frozen=True)
class AirDataResult:
    """Wind estimate and the flight with V, α, β and wind channels added.

    Attributes
    ----------
    flight : FlightData
        Input flight plus those of ``V`` (m/s), ``alpha``, ``beta`` (rad) it lacked (each with
        ``meta["reconstructed"] = True`` and its provenance), and ``wind_n wind_e wind_d`` (m/s).
    wind : numpy.ndarray
        Mean wind (north, east, down) over the flight, m/s (NaN components when undetermined).
    stderr : numpy.ndarray
        Standard errors of ``wind``, m/s.
    method : str
        ``"airspeed"`` (wind triangle with measured V), ``"zero sideslip"`` or where a given wind came from.
    determined : bool
        Whether the data determine the horizontal wind.
    confidence : float
        Level of the intervals of :meth:`rows`.
    warnings : tuple of str
        Problems found.
    sigma : dict of str to numpy.ndarray
        Per-sample standard errors of the reconstructed ``V`` (m/s), ``alpha``, ``beta`` (rad)
        and of ``wind_n``, ``wind_e`` (m/s).
    estimate : WindEstimate or None
        The wind fit (None when the wind was given).
    """

    flight: FlightData
    wind: np.ndarray
    stderr: np.ndarray
    method: str
    determined: bool
    confidence: float = 0.95
    warnings: tuple[str, ...] = field(default_factory=tuple)
    sigma: dict[str, np.ndarray] = field(default_factory=dict)
    estimate: WindEstimate | None = None

    def rows(self) -> list[dict[str, Any]]:
        """Rows for the compatibility table (``wind_n``, ``wind_e``, or one pair per knot)."""
        if self.estimate is not None:
            return self.estimate.rows(self.confidence)
        return []

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary."""
        d: dict[str, Any] = {"method": self.method, "determined": self.determined,
                             "wind_ned_mps": [None if not math.isfinite(x) else float(x) for x in self.wind],
                             "stderr_mps": [None if not math.isfinite(x) else float(x) for x in self.stderr],
                             "warnings": list(self.warnings)}
        if self.estimate is not None:
            d["fit"] = self.estimate.to_dict()
        d["sigma_median"] = {k: float(np.median(v)) for k, v in self.sigma.items()}
        return d


def _air_sigma(vb: np.ndarray, C: np.ndarray, W_sigma_cov: np.ndarray, gust_std: float,
               V_meas_sigma: float | None) -> dict[str, np.ndarray]:
    """Per-sample σ of V, α, β: the wind's uncertainty propagated plus the unseen gust.

    The gust level is ``gust_std`` on every axis (isotropic turbulence), except that the
    lateral one is at least the spread of the reconstructed sideslip velocity: that
    spread holds the lateral gust plus the real sideslip, an upper bound that matters
    with a pitot, whose wind triangle sees only the along-track gust.
    """
    u, v, w = vb
    V = np.sqrt(u * u + v * v + w * w)
    uw = np.maximum(u * u + w * w, 1e-12)
    # d(V, α, β)/d v_air (body), each (3, n)
    gV = vb / np.maximum(V, 1e-6)
    ga = np.stack([-w / uw, np.zeros_like(u), u / uw])
    gb = np.stack([-u * v, uw, -w * v]) / (np.maximum(V, 1e-6) ** 2 * np.sqrt(uw))
    # d v_air / d W_h = −C_bn[:, :2] = −(C_nb[:2, :])ᵀ, (3, 2, n)
    dW = -np.transpose(C[:2], (1, 0, 2))
    out = {}
    lateral = max(gust_std, float(np.std(v)))
    for name, grad, gust in (("V", gV, gust_std), ("alpha", ga, gust_std / V), ("beta", gb, lateral / V)):
        g2 = np.einsum("in,ikn->kn", grad, dW)  # (2, n)
        var_w = np.einsum("kn,kln,ln->n", g2, W_sigma_cov, g2)
        out[name] = np.sqrt(np.maximum(var_w, 0.0) + gust ** 2)
    if V_meas_sigma is not None:
        out["V"] = np.full(u.shape, V_meas_sigma)
    return out


def gust_level(vned: np.ndarray, C: np.ndarray, W: np.ndarray, V: np.ndarray | None) -> float:
    """Turbulence level (m/s) in the residuals of a given wind ``W`` (3, n): wind triangle or body-y velocity."""
    d = vned - W
    if V is not None:
        e = V - np.sqrt(np.sum(d * d, axis=0))
        return math.sqrt(max(float(np.var(e)) - input_noise_std(V) ** 2, 0.0))
    return float(np.std(np.einsum("in,in->n", C[:, 1], d)))


def airdata_from_inertial(flight: FlightData, confidence: float = 0.95,
                          wind: tuple[float, float, float] | None = None, wind_source: str = "given",
                          wind_model: str = "constant", knot_s: float = 60.0,
                          wind_cov: np.ndarray | None = None) -> AirDataResult:
    """Add V, α, β (and the wind) to a flight that has inertial velocity and attitude.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight with ``vn ve vd`` (m/s) and ``phi theta psi`` (rad); an
        optional ``V`` (m/s, the pitot) is used for the wind triangle and kept.
    confidence : float
        Level of the wind's confidence intervals.
    wind : (float, float, float), optional
        Known constant wind north, east, down (m/s); estimated when omitted.
    wind_source : str
        Where a known ``wind`` comes from (recorded as the method).
    wind_model : str
        ``constant`` or ``piecewise_linear`` (estimated wind only).
    knot_s : float
        Knot spacing of the piecewise-linear wind, s.
    wind_cov : array (2, 2), optional
        Covariance of a known wind's north and east components, (m/s)².

    Returns
    -------
    AirDataResult
        The flight with ``V``, ``alpha``, ``beta``, ``wind_n``, ``wind_e``, ``wind_d`` channels.

    Raises
    ------
    EstimationError
        Inertial velocity or attitude missing.
    """
    need = [c for c in INERTIAL if c not in flight]
    if need:
        raise EstimationError(f"air data from inertial velocity: flight {flight.flight_id!r} lacks "
                              f"{', '.join(need)}")
    t = flight.time
    vned = np.stack([flight.values(c) for c in ("vn", "ve", "vd")])
    phi, theta, psi = (flight.values(c) for c in ("phi", "theta", "psi"))
    pitot = flight.values("V") if "V" in flight else None
    warn: list[str] = []
    C = eq.dcm_body_to_ned(phi, theta, psi)
    est = None
    if wind is not None:
        W = np.asarray(wind, dtype=float)
        Wt = np.repeat(W[:, None], t.size, axis=1)
        wc = np.zeros((2, 2)) if wind_cov is None else np.asarray(wind_cov, dtype=float)
        Wcov = np.repeat(wc[:, :, None], t.size, axis=2)
        se = np.array([math.sqrt(max(wc[0, 0], 0.0)), math.sqrt(max(wc[1, 1], 0.0)), 0.0])
        method, det, gust = wind_source, True, gust_level(vned, C, Wt, pitot)
    else:
        est = fit_wind(t, vned, phi, theta, psi, pitot, wind_model, knot_s)
        method, det, gust = est.method, est.determined, est.gust_std
        Wt, _ = est.at(t)
        B = est.basis(t)
        if det:
            Wcov = np.stack([np.stack([np.einsum("nk,kl,nl->n", B, est.cov[a::2, b::2], B) for b in range(2)])
                             for a in range(2)])
            mean_B = B.mean(axis=0)
            mcov = np.array([[mean_B @ est.cov[a::2, b::2] @ mean_B for b in range(2)] for a in range(2)])
            W = np.array([*(mean_B @ est.coef), 0.0])
            se = np.array([math.sqrt(max(mcov[0, 0], 0.0)), math.sqrt(max(mcov[1, 1], 0.0)), 0.0])
        else:
            Wcov = np.zeros((2, 2, t.size))
            W = np.array([np.nan, np.nan, 0.0])
            se = np.array([np.nan, np.nan, 0.0])
            warn.append(f"air data from inertial velocity: the wind of flight {flight.flight_id!r} is not "
                        f"determined ({est.note}), so V, alpha, beta are ground-relative")
            warnings.warn(warn[-1], IdentifiabilityWarning, stacklevel=2)
    vb = np.einsum("jin,jn->in", C, vned - Wt)  # C_bn = C_nbᵀ
    V, alpha, beta = eq.air_data(vb)
    sig = _air_sigma(vb, C, Wcov, gust, input_noise_std(pitot) if pitot is not None else None)
    if est is not None:
        _, wse = est.at(t)
        sig["wind_n"], sig["wind_e"] = wse
    prov = f"vn ve vd phi theta psi{' V' if pitot is not None else ''} + wind ({method})"
    meta_common = {"reconstructed": True, "method": f"no-vane air data, {method}",
                   "wind_model": est.model if est is not None else "given",
                   "assumes": "no vertical wind; turbulence isotropic for the sigma"}
    chans = []
    for name, val, unit in (("V", V, "m/s"), ("alpha", alpha, "rad"), ("beta", beta, "rad")):
        if name in flight:
            continue  # measured air data are kept
        chans.append(Channel(name, t, val, unit, source=prov, source_unit=unit,
                             meta={**meta_common, "stderr_median": float(np.median(sig[name]))}))
    chans += [Channel(f"wind_{c}", t, Wt[k], "m/s", source=f"{'constant' if est is None else est.model} wind "
                      f"({method})", source_unit="m/s", meta={"reconstructed": True})
              for k, c in enumerate("ned")]
    return AirDataResult(flight.with_channels(chans), W, se, method, det, confidence, tuple(warn), sig, est)


def air_data_kind(aircraft: AircraftConfig | None) -> str:
    """The air-data sensors of an aircraft (``AircraftConfig.air_data``; ``auto`` without a config)."""
    kind = getattr(aircraft, "air_data", "auto") if aircraft is not None else "auto"
    return kind if kind in AIR_DATA_SENSORS else "auto"


def not_measured(flight: FlightData, aircraft: AircraftConfig | None) -> list[str]:
    """Air-data channels of ``flight`` that are not measurements of this aircraft.

    Reconstructed channels (``meta["reconstructed"]``), α and β of an aircraft without
    vanes (``air_data = "pitot"``, e.g. an autopilot's synthetic angle of attack), and
    V as well without a pitot (``air_data = "none"``).
    """
    kind = air_data_kind(aircraft)
    out = []
    for c in ("V", "alpha", "beta", "wind_n", "wind_e", "wind_d"):
        if c not in flight:
            continue
        if flight[c].meta.get("reconstructed") or (kind in ("pitot", "none") and c in ("alpha", "beta")) \
                or (kind == "none" and c == "V"):
            out.append(c)
    return out


def air_data_required(required: Sequence[str], aircraft: AircraftConfig | None) -> tuple[str, ...]:
    """The channels to ask of a log whose stages need ``required``, for this aircraft's air-data sensors.

    For an aircraft without vanes (``air_data = "pitot"``) α and β are not asked of the
    log but the inertial velocity and attitude (:data:`INERTIAL`) are, from which
    :func:`no_vane_air_data` reconstructs them; without any air-data sensor
    (``"none"``) V as well.  Other aircraft: ``required`` unchanged.

    Parameters
    ----------
    required : sequence of str
        Canonical channels the stages need (e.g. ``fdtool.vocabulary.REQUIRED_CHANNELS``).
    aircraft : AircraftConfig or None

    Returns
    -------
    tuple of str
        In the order of ``required``, then the inertial channels added.
    """
    kind = air_data_kind(aircraft)
    if kind not in ("pitot", "none"):
        return tuple(required)
    reconstructed = ("alpha", "beta") + (("V",) if kind == "none" else ())
    kept = tuple(c for c in required if c not in reconstructed)
    return kept + tuple(c for c in INERTIAL if c not in kept)


def needs_air_data(flight: FlightData, aircraft: AircraftConfig | None) -> bool:
    """Whether V, α or β must be reconstructed for this flight and aircraft (and can be)."""
    missing = [c for c in ("V", "alpha", "beta") if c not in flight or c in not_measured(flight, aircraft)]
    return bool(missing) and all(c in flight for c in INERTIAL)


def no_vane_air_data(flight: FlightData, aircraft: AircraftConfig | None = None,
                     settings: CompatSettings | None = None) -> AirDataResult:
    """V, α, β for an aircraft without vanes: the function the pipeline calls before the later stages.

    Parameters
    ----------
    flight : FlightData
        Uniform canonical flight with ``vn ve vd phi theta psi`` and optionally ``V``.
    aircraft : AircraftConfig, optional
        ``air_data`` says which air-data sensors the aircraft has (``[sensors] air_data``):
        ``pitot`` (no vanes: logged α, β are ignored and reconstructed), ``none`` (V too),
        ``auto``/``vanes`` (only channels the log lacks are reconstructed).
    settings : CompatSettings, optional
        ``wind_model``, ``wind_knot_s``, ``confidence``.

    Returns
    -------
    AirDataResult
        ``.flight`` has ``V``, ``alpha``, ``beta`` (reconstructed ones with
        ``meta["reconstructed"]``, their provenance in ``source`` and ``meta``) and the wind.

    Raises
    ------
    EstimationError
        The flight lacks inertial velocity or attitude.
    """
    s = settings or CompatSettings()
    drop = not_measured(flight, aircraft)
    fl = flight.drop(drop) if drop else flight
    return airdata_from_inertial(fl, confidence=s.confidence, wind_model=s.wind_model, knot_s=s.wind_knot_s)
