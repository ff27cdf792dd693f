"""Frequency-domain output error: transfer functions (low-order equivalent systems) and state-space models.

SIDPAC's ``fdoe`` (Klein & Morelli 2006 §7.3): the finite Fourier transforms U(ω),
Z(ω) of each maneuver's inputs and measured outputs (:func:`fdtool.dsp.fourier.fourier_transform`,
cubic end correction as SIDPAC's ``fint``) are fitted by the model's response

    Y(ω) = H(jω; θ) U(ω)  [+ C (jωI − A)⁻¹ (x(0) − x(T) e^{−jωT})]

by maximum likelihood on the complex residuals V = Z − Y (:mod:`fdtool.estimation.ml`:
Gauss–Newton, the residual covariance re-estimated; complex circular Gaussian,
information 2 Re Σ Jᴴ R⁻¹ J).  H is a :class:`~fdtool.dynamics.transfer.TransferFunctionModel`
(with its equivalent time delay: ``tf``) or C (jωI − A)⁻¹ B + D of a
:class:`~fdtool.dynamics.linear.LinearModel` (``fdoe``).

The bracket is the *boundary term* of the finite transform of a record that does not
start and end at rest: ∫₀ᵀ ẋ e^{−jωt} dt = jωX − x(0) + x(T) e^{−jωT}.  With
``boundary = "estimate"`` x(0) and x(T) of every maneuver are estimated with the
parameters (nuisance; they are not in the table; on a frequency grid of whole multiples
of 1/T, where e^{−jωT} = 1, only their difference is); ``"none"`` drops the term, as
SIDPAC does, which biases the fit of a record that ends away from trim.  With the
boundary term each output's constant offset over the record is estimated too (a
constant's finite transform is not zero away from ω = 0); the model's own bias
parameters are held (the offsets take their place).

Besides the Cramér–Rao standard errors, the fit is rated as CIFER rates it
(Tischler & Remple 2012 §11.4): the cost

    J = (20/n_ω) Σ_ω W_γ [(|Ĥ| − |H|)² + 0.01745 (∠Ĥ − ∠H)²],   W_γ = [1.58 (1 − e^{−γ²})]²,

(magnitudes in dB, phases in deg) of the model against the measured frequency
response Ĥ and coherence γ² (:func:`fdtool.dsp.freqresp.frequency_response`), with
the guidelines J ≤ 100 (acceptable) and J ≤ 50 (nearly indistinguishable); per
parameter the Cramér–Rao bound and the insensitivity 1/√F_ii in percent of the
estimate, with the guidelines CR ≤ 20 % and insensitivity ≤ 10 %.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from typing import Any, Mapping, Sequence

import numpy as np

from ..dsp.fourier import fourier_transform
from ..errors import ConfigError, DataQualityWarning, EstimationError
from .ml import ALGORITHMS, MLSettings, maximum_likelihood
from .model_results import ModelFitExtra, settings_from_mapping, stderr_table
from .output_error import Maneuver
from .results import EstimationResult

DETRENDS = ("auto", "none", "first", "mean")
BOUNDARIES = ("estimate", "none")
#: CIFER's guidelines (Tischler & Remple 2012 §11.4)
J_ACCEPTABLE = 100.0
J_EXCELLENT = 50.0
CR_PERCENT_MAX = 20.0
INSENSITIVITY_PERCENT_MAX = 10.0
_WP = 0.01745  # CIFER's phase weight, dB² per deg²


@dataclass(frozen=True)
class FrequencyFitSettings:
    """Settings of the frequency-domain fits.

    Attributes
    ----------
    frequencies_hz : tuple of float
        Frequencies of the fit, Hz (≥ 2 per record length apart keeps them independent).
    detrend : {"auto", "none", "first", "mean"}
        Subtract nothing, each signal's first sample (records starting at trim) or its mean;
        ``auto``: ``first`` for state-space models (flight records about a trim), ``none``
        for transfer functions (perturbation data, SIDPAC's examples).
    boundary : {"estimate", "none"}
        Estimate each maneuver's x(0), x(T) boundary term and a constant offset of each
        output, or drop them (SIDPAC).
    algorithm, max_iter, tol, step_tol, noise
        As :class:`fdtool.estimation.ml.MLSettings` (noise ``diagonal`` or ``full``).
    rel_step : float
        Central-difference step relative to max(|θ|, 1).
    free, fixed : tuple of str
        Parameters to free or to hold, overriding the model's flags.
    confidence : float
    inputs_held : bool
        The inputs are held between samples (simulated or digitally commanded steps): their
        transforms are the exact integrals of the held signal (``end_correction="zoh"`` of
        :func:`fdtool.dsp.fourier.fourier_transform`); treated as smooth they would be shifted
        by half a sample, a phase error of ω Δt/2 that biases the control derivatives.
    response_window_s : tuple of float
        Windows of the measured frequency response the CIFER cost is computed against
        (default: :func:`fdtool.dsp.freqresp.frequency_response`'s).
    """

    frequencies_hz: tuple[float, ...] = ()
    detrend: str = "auto"
    boundary: str = "estimate"
    algorithm: str = "gauss-newton"
    max_iter: int = 50
    tol: float = 1e-8
    step_tol: float = 1e-4
    noise: str = "diagonal"
    rel_step: float = 1e-6
    free: tuple[str, ...] = ()
    fixed: tuple[str, ...] = ()
    confidence: float = 0.95
    inputs_held: bool = False
    response_window_s: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        if self.detrend not in DETRENDS:
            raise ConfigError(f"frequency-domain fit: detrend = {self.detrend!r}: use one of {', '.join(DETRENDS)}")
        if self.boundary not in BOUNDARIES:
            raise ConfigError(f"frequency-domain fit: boundary = {self.boundary!r}: use one of {', '.join(BOUNDARIES)}")
        if self.algorithm not in ALGORITHMS:
            raise ConfigError(f"frequency-domain fit: algorithm = {self.algorithm!r}: use {' or '.join(ALGORITHMS)}")
        if self.noise not in ("diagonal", "full"):
            raise ConfigError(f"frequency-domain fit: noise = {self.noise!r}: use 'diagonal' or 'full'")
        if not 0.0 < self.confidence < 1.0:
            raise ConfigError(f"frequency-domain fit: confidence = {self.confidence!r} must lie between 0 and 1")
        for k in ("frequencies_hz", "free", "fixed", "response_window_s"):
            object.__setattr__(self, k, tuple(getattr(self, k)))

    @classmethod
    def from_mapping(cls, d: Mapping[str, Any] | None, where: str = "frequency-domain fit settings",
                     base: "FrequencyFitSettings | None" = None) -> "FrequencyFitSettings":
        """From a TOML table (the model's ``[dynamics.<name>.fit]``), over ``base``; unknown keys are errors."""
        return settings_from_mapping(base or cls(), d, where)

    def to_dict(self) -> dict[str, Any]:
        """Plain form."""
        import dataclasses

        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class CiferRating:
    """How a frequency-domain fit rates by CIFER's measures.

    Attributes
    ----------
    cost : float
        J averaged over the frequency responses.
    costs : mapping of str to float
        J of each frequency response (``"q/de"``).
    cr_percent, insensitivity_percent : mapping of str to float
        Per parameter, % of |estimate|.
    acceptable, excellent : bool
        J ≤ 100, J ≤ 50 for every frequency response.
    flagged : tuple of str
        Parameters with CR > 20 % or insensitivity > 10 %.
    """

    cost: float
    costs: Mapping[str, float] = field(default_factory=dict)
    cr_percent: Mapping[str, float] = field(default_factory=dict)
    insensitivity_percent: Mapping[str, float] = field(default_factory=dict)
    acceptable: bool = True
    excellent: bool = True
    flagged: tuple[str, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form."""
        return {"cost": self.cost, "costs": dict(self.costs), "cr_percent": dict(self.cr_percent),
                "insensitivity_percent": dict(self.insensitivity_percent), "acceptable": self.acceptable,
                "excellent": self.excellent, "flagged": list(self.flagged)}


def cifer_cost(H_meas: np.ndarray, H_model: np.ndarray, coherence: np.ndarray) -> float:
    """CIFER's fit cost J of one frequency response (see the module docstring).

    Parameters
    ----------
    H_meas, H_model : array_like, complex, shape (n_ω,)
        Measured and model responses (same units).
    coherence : array_like, shape (n_ω,)
        γ² of the measured response.
    """
    Hm, Hc, g = (np.asarray(a) for a in (H_meas, H_model, coherence))
    ok = np.isfinite(Hm) & np.isfinite(Hc) & np.isfinite(g) & (np.abs(Hm) > 0) & (np.abs(Hc) > 0)
    if not np.any(ok):
        return float("nan")
    Hm, Hc, g = Hm[ok], Hc[ok], g[ok]
    w = (1.58 * (1.0 - np.exp(-g))) ** 2
    dmag = 20.0 * np.log10(np.abs(Hm) / np.abs(Hc))
    dph = np.degrees(np.angle(Hm / Hc))  # the phase difference wrapped to ±180°
    return float(20.0 / Hm.size * np.sum(w * (dmag ** 2 + _WP * dph ** 2)))


def _transforms(man: Maneuver, freqs: np.ndarray, detrend: str, held: bool) -> tuple[np.ndarray, np.ndarray]:
    u, z = man.inputs, man.outputs
    if detrend == "first":
        u, z = u - u[0], z - z[0]
    elif detrend == "mean":
        u, z = u - u.mean(axis=0), z - z.mean(axis=0)
    U = fourier_transform(u, man.dt, freqs, end_correction="zoh" if held else "cubic") if u.shape[1] \
        else np.zeros((freqs.size, 0), complex)
    Z = fourier_transform(z, man.dt, freqs)
    return U, Z


class FrequencyPredictor:
    """The frequency-domain prediction step Y = H U (+ boundary term), Jacobian by central differences.

    Parameters
    ----------
    model : LinearModel or TransferFunctionModel
    U : sequence of numpy.ndarray
        Input transforms of each maneuver, (M, n_u).
    omega : numpy.ndarray
        rad/s.
    durations : sequence of float
        T of each maneuver, s (the boundary term's e^{−jωT}).
    free : sequence of int
        Model parameter indices estimated.
    boundary : bool
        Estimate x(0) and x(T) of every maneuver.
    rel_step : float
    """

    def __init__(self, model: Any, U: Sequence[np.ndarray], omega: np.ndarray, durations: Sequence[float],
                 free: Sequence[int], boundary: bool, rel_step: float,
                 constants: Sequence[np.ndarray] | None = None) -> None:
        self.model = model
        self.U = list(U)
        self.omega = omega
        self.T = list(durations)
        self.free = list(free)
        self.base = model.values()
        self.tf = getattr(model, "kind", "") == "transfer_function"
        self.nx = self._order()
        self.boundary = boundary and self.nx > 0
        self.n_model = len(self.free)
        # On a grid of whole multiples of 1/T, e^{−jωT} = 1 and only x(0) − x(T) is identifiable:
        # such a record gets one boundary vector, the others two.
        self.merged = [bool(np.allclose(np.exp(-1j * omega * T), 1.0, atol=1e-6)) for T in self.T]
        # the transform of a constant 1 over each record: an output's offset enters through it
        self.K = list(constants) if constants is not None else [None] * len(self.U)
        self.ny = len(_io_names(model)[1])
        self.offsets = []
        off = self.n_model
        for mg in self.merged:
            self.offsets.append(off)
            if self.boundary:
                # on a grid of whole multiples of 1/T a constant's transform is zero: no offsets there
                off += self.nx if mg else 2 * self.nx + self.ny
        self.n_free = off
        self.rel_step = rel_step

    def _order(self) -> int:
        if self.tf:
            return self.model.state_space(self.base)[0].shape[0]
        return self.model.n_states

    def _full(self, theta: np.ndarray) -> np.ndarray:
        p = self.base.copy()
        p[self.free] = theta[:self.n_model]
        return p

    def _response(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """H (M, n_y, n_u) and the state-space A, C that carry the boundary term."""
        w = self.omega
        if self.tf:
            Hs, _ = self.model.response(p, w)
            A, _, C, _ = self.model.state_space(p)
            return Hs[:, None, None], A, C[None, :]
        A, B, C, D, _, _ = self.model.matrices(p)
        nx = A.shape[0]
        X = np.linalg.solve(1j * w[:, None, None] * np.eye(nx)[None] - A[None],
                            np.broadcast_to(B.astype(complex), (w.size,) + B.shape))
        return np.einsum("ij,mjk->mik", C, X) + D[None], A, C

    def predict(self, theta: np.ndarray) -> list[np.ndarray]:
        p = self._full(theta)
        H, A, C = self._response(p)
        out = []
        nx = self.nx
        if self.boundary:
            R = np.linalg.inv(1j * self.omega[:, None, None] * np.eye(nx)[None] - A[None])  # (M, nx, nx)
            CR = np.einsum("ij,mjk->mik", C, R)
        for k, U in enumerate(self.U):
            Y = np.einsum("mij,mj->mi", H, U)
            if self.boundary:
                off = self.offsets[k]
                if self.merged[k]:
                    term = np.broadcast_to(theta[off:off + nx], (self.omega.size, nx))
                    nb = nx
                else:
                    x0, xT = theta[off:off + nx], theta[off + nx:off + 2 * nx]
                    term = x0[None, :] - np.exp(-1j * self.omega * self.T[k])[:, None] * xT[None, :]
                    nb = 2 * nx
                Y = Y + np.einsum("mij,mj->mi", CR, term)
                if self.K[k] is not None and not self.merged[k]:
                    Y = Y + self.K[k][:, None] * theta[off + nb:off + nb + self.ny][None, :]
            out.append(Y)
        return out

    def predict_with_jacobian(self, theta: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        Y = self.predict(theta)
        J = [np.zeros(y.shape + (self.n_free,), dtype=complex) for y in Y]
        for c in range(self.n_free):
            h = self.rel_step * max(abs(theta[c]), 1.0)
            tp, tm = theta.copy(), theta.copy()
            tp[c] += h
            tm[c] -= h
            Yp, Ym = self.predict(tp), self.predict(tm)
            for k in range(len(Y)):
                J[k][:, :, c] = (Yp[k] - Ym[k]) / (2.0 * h)
        return Y, J


def _io_names(model: Any) -> tuple[tuple[str, ...], tuple[str, ...]]:
    if getattr(model, "kind", "") == "transfer_function":
        return (model.input,), (model.output,)
    return tuple(model.inputs), tuple(model.outputs)


def fit_frequency_output_error(model: Any, maneuvers: Sequence[Maneuver], settings: FrequencyFitSettings | None = None,
                               method: str | None = None, start: Mapping[str, float] | None = None) -> EstimationResult:
    """Frequency-domain output-error fit of a transfer function or a linear state-space model.

    Parameters
    ----------
    model : TransferFunctionModel or LinearModel
    maneuvers : sequence of Maneuver
        Records whose inputs/outputs are the model's (a transfer function: one input, one output).
    settings : FrequencyFitSettings, optional
        ``frequencies_hz`` is required (Hz).
    method : str, optional
        The result's method (default ``"tf"`` for a transfer function, ``"fdoe"`` otherwise).
    start : mapping, optional
        Start values overriding the model's.

    Returns
    -------
    EstimationResult
        ``table`` of the free model parameters (Cramér–Rao σ); ``measured``/``modelled`` the
        complex transforms (M·records, n_y); ``frequency_hz``; ``fit`` with cost, det_R,
        cifer_cost, n (frequencies × records), iterations, converged; ``extra["model_fit"]``
        (:class:`ModelFitExtra`), ``extra["cifer"]`` (:class:`CiferRating`),
        ``extra["frequency_response"]`` (the measured :class:`~fdtool.dsp.freqresp.FrequencyResponse`
        of the first maneuver at the fit frequencies).

    Raises
    ------
    EstimationError
        No maneuvers, no frequencies, frequencies above Nyquist, nothing free.
    ConfigError
        A model that is neither a transfer function nor linear; bad settings.
    """
    st = settings or FrequencyFitSettings()
    is_tf = getattr(model, "kind", "") == "transfer_function"
    if not is_tf and not getattr(model, "is_linear", False):
        raise ConfigError(f"model {model.name!r}: frequency-domain output error needs a transfer function or a "
                          f"linear model (kind {getattr(model, 'kind', '?')!r})")
    method = method or ("tf" if is_tf else "fdoe")
    mans = list(maneuvers)
    if not mans:
        raise EstimationError(f"model {model.name!r}: no maneuvers to fit")
    freqs = np.asarray(st.frequencies_hz, dtype=float)
    if freqs.size == 0:
        raise EstimationError(f"model {model.name!r}: no frequencies for the frequency-domain fit")
    nyq = min(0.5 / m.dt for m in mans)
    if np.any(freqs <= 0) or np.any(freqs >= nyq):
        raise EstimationError(f"model {model.name!r}: the fit frequencies must lie between 0 and the Nyquist "
                              f"frequency {nyq:g} Hz")
    ins, outs = _io_names(model)
    for k, m in enumerate(mans):
        if m.inputs.shape[1] != len(ins) or m.outputs.shape[1] != len(outs):
            raise EstimationError(f"maneuver {m.name or k + 1}: {m.inputs.shape[1]} inputs/{m.outputs.shape[1]} "
                                  f"outputs for a model with {len(ins)}/{len(outs)}")
        res_hz = 1.0 / (len(m) * m.dt)
        if freqs.min() < res_hz:
            warnings.warn(f"model {model.name!r}: {freqs.min():g} Hz is below the resolution 1/T = "
                          f"{res_hz:.3g} Hz of maneuver {m.name or k + 1}", DataQualityWarning, stacklevel=2)
        if freqs.size > 1 and np.min(np.diff(np.sort(freqs))) < 0.99 * res_hz:
            # closer than 1/T the residuals of neighbouring frequencies are correlated, and the
            # Cramér–Rao bound, which takes them as independent, is too small
            warnings.warn(f"model {model.name!r}: frequencies {np.min(np.diff(np.sort(freqs))):.3g} Hz apart, closer "
                          f"than the resolution 1/T = {res_hz:.3g} Hz of maneuver {m.name or k + 1}: the "
                          f"standard errors are too small", DataQualityWarning, stacklevel=2)
    if start:
        model = model.with_values(start) if hasattr(model, "with_values") else model
    names_all = list(model.parameter_names)
    unknown = [n for n in (*st.free, *st.fixed) if n not in names_all]
    if unknown:
        raise ConfigError(f"frequency-domain fit: free/fixed name(s) {', '.join(unknown)} are not parameters of "
                          f"{model.name!r}")
    notes: list[str] = []
    free = []
    for i, p in enumerate(model.parameters):
        want = (p.free or p.name in st.free) and p.name not in st.fixed
        if want and p.bias:
            notes.append(f"{model.name}: bias {p.name} held at {p.value:g} (the frequency-domain fit takes "
                         f"the records' offsets as nuisance terms instead)")
            continue
        if want:
            free.append(i)
    if not free:
        raise EstimationError(f"model {model.name!r}: nothing to estimate")
    omega = 2.0 * np.pi * freqs
    detrend = st.detrend if st.detrend != "auto" else ("none" if is_tf else "first")
    UZ = [_transforms(m, freqs, detrend, st.inputs_held) for m in mans]
    K = [fourier_transform(np.ones(len(m)), m.dt, freqs) for m in mans]
    pred = FrequencyPredictor(model, [u for u, _ in UZ], omega, [(len(m) - 1) * m.dt for m in mans], free,
                              st.boundary == "estimate", st.rel_step, K)
    theta0 = np.concatenate([model.values()[free], np.zeros(pred.n_free - len(free))])
    lo = np.concatenate([[model.parameters[i].lower for i in free], np.full(pred.n_free - len(free), -np.inf)])
    hi = np.concatenate([[model.parameters[i].upper for i in free], np.full(pred.n_free - len(free), np.inf)])
    names = [model.parameter_names[i] for i in free]
    bnames = []
    if pred.boundary:
        for k, mg in enumerate(pred.merged):
            for w in (("dx_",) if mg else ("x0_", "xT_")):
                bnames += [f"{w}{j + 1}_s{k + 1}" for j in range(pred.nx)]
            if not mg:
                bnames += [f"offset_{o}_s{k + 1}" for o in outs]
    ml = maximum_likelihood(pred, [z for _, z in UZ], theta0, lo, hi,
                            MLSettings(st.algorithm, st.max_iter, st.tol, st.step_tol, 10, st.noise),
                            names=names + bnames, colored=False)
    nf = len(free)
    cov = ml.cov_crb[:nf, :nf]
    n_eq = freqs.size * len(mans)
    units = [model.parameters[i].unit for i in free]
    recipe = [model.parameters[i].recipe_name for i in free]
    table, se_crb, se_col = stderr_table(names, ml.theta[:nf], cov, None, "conventional", st.confidence,
                                         2 * n_eq * len(outs), pred.n_free, method, units, model.name, recipe)
    notes += list(ml.warnings)
    # CIFER's rating against the measured frequency response of each maneuver
    from ..dsp.freqresp import frequency_response

    p_full = pred._full(ml.theta)
    H_model = pred._response(p_full)[0]
    costs: dict[str, float] = {}
    fr0 = None
    for k, m in enumerate(mans):
        try:
            fr = frequency_response(m.inputs, m.outputs, m.dt, freqs, st.response_window_s or None,
                                    input_names=ins, output_names=outs)
        except (EstimationError, ConfigError) as e:
            notes.append(f"{model.name}: no measured frequency response of maneuver {m.name or k + 1} for the "
                         f"CIFER cost ({e})")
            continue
        fr0 = fr0 or fr
        for j, o in enumerate(outs):
            for i, u in enumerate(ins):
                key = f"{o}/{u}" + (f" ({m.name or k + 1})" if len(mans) > 1 else "")
                # the conditioned response against the partial coherence for several inputs
                g = fr.coherence[:, j] if len(ins) == 1 else fr.partial_coherence[:, j, i]
                costs[key] = cifer_cost(fr.H[:, j, i], H_model[:, j, i], g)
    finite = [v for v in costs.values() if np.isfinite(v)]
    J = float(np.mean(finite)) if finite else float("nan")
    F = ml.information[:nf, :nf]
    crp, insp, flagged = {}, {}, []
    for i, n in enumerate(names):
        v = abs(float(ml.theta[i]))
        crp[n] = 100.0 * float(se_crb[i]) / v if v > 0 else float("inf")
        insp[n] = 100.0 / math.sqrt(F[i, i]) / v if v > 0 and F[i, i] > 0 else float("inf")
        if crp[n] > CR_PERCENT_MAX or insp[n] > INSENSITIVITY_PERCENT_MAX:
            flagged.append(n)
    rating = CiferRating(J, costs, crp, insp, bool(finite) and all(v <= J_ACCEPTABLE for v in finite),
                         bool(finite) and all(v <= J_EXCELLENT for v in finite), tuple(flagged))
    if finite and not rating.acceptable:
        notes.append(f"{model.name}: CIFER cost J = {max(finite):.0f} above {J_ACCEPTABLE:.0f} (the model does not "
                     f"match the measured frequency response)")
    if flagged:
        notes.append(f"{model.name}: poorly determined by CIFER's guidelines (CR > {CR_PERCENT_MAX:.0f} % or "
                     f"insensitivity > {INSENSITIVITY_PERCENT_MAX:.0f} %): {', '.join(flagged)}")
    for w in notes:
        warnings.warn(w, DataQualityWarning, stacklevel=2)
    Zs = np.concatenate([z for _, z in UZ])
    Ys = np.concatenate(ml.predictions)
    boundary = {}
    if pred.boundary:
        for k in range(len(mans)):
            off, nx = pred.offsets[k], pred.nx
            key = mans[k].name or f"s{k + 1}"
            if pred.merged[k]:
                boundary[key] = {"x0_minus_xT": ml.theta[off:off + nx].tolist()}
            else:
                boundary[key] = {"x0": ml.theta[off:off + nx].tolist(), "xT": ml.theta[off + nx:off + 2 * nx].tolist(),
                                 "output_offsets": dict(zip(outs, ml.theta[off + 2 * nx:off + 2 * nx + len(outs)]
                                                            .tolist()))}
    extra_fit = ModelFitExtra(
        outputs=outs, output_units=tuple(getattr(model, "output_units", {}).get(o, "") for o in outs)
        if not is_tf else (model.output_unit,), R=ml.R, stderr_crb=se_crb, stderr_colored=se_col,
        correlation=table.correlation, history=ml.history, converged=ml.converged, iterations=ml.n_iter,
        message=ml.message, at_bounds=tuple(n for n, b in zip(names, ml.at_bounds[:nf]) if b),
        fixed={p.name: p.value for i, p in enumerate(model.parameters) if i not in free}, model=model.to_dict(),
        settings=st.to_dict(), full_parameters=(p_full,))
    stats = {"cost": ml.cost, "det_R": float(np.real(np.linalg.det(ml.R))), "cifer_cost": J, "n": n_eq,
             "n_outputs": len(outs), "n_parameters": nf, "iterations": ml.n_iter, "converged": bool(ml.converged),
             "n_segments": len(mans)}
    return EstimationResult(
        model=model.name, method=method, table=table, fit=stats, frequency_hz=np.tile(freqs, len(mans)),
        measured=Zs, modelled=Ys, correlation=table.correlation,
        segments=tuple((float(m.time[0]), float(m.time[-1])) for m in mans), warnings=tuple(notes),
        extra={"model_fit": extra_fit, "cifer": rating, "frequency_response": fr0, "boundary": boundary,
               "outputs": list(outs), "inputs": list(ins), "model_object": model, "model_response": H_model,
               "maneuver_names": [m.name for m in mans]},
    )
