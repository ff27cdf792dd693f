"""Verification: prediction of a maneuver not used in the fit.

A model that only fits the maneuvers it was estimated from is not yet a model.
The identified parameters are held and the model is simulated over another
maneuver with its measured inputs (Klein & Morelli 2006 §12.2; Jategaonkar 2015
§11.3; CIFER's time-domain verification).  What such a maneuver cannot tell the
model — where it starts and the trim offsets of the sensors — is estimated on it,
and nothing else: the initial states and the per-maneuver biases (``refit="nuisance"``,
the usual practice), or taken from the first measured samples (``refit="none"``).

Measures per output: the fit error (rms of the residuals, output units), R², and
Theil's inequality coefficient

    U = √mean((z − y)²) / (√mean(z²) + √mean(y²))

between 0 (perfect) and 1; U below about 0.25–0.3 is a good prediction (Jategaonkar
2015 §11.3.2).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import ConfigError, EstimationError
from .results import EstimationResult

#: Theil coefficient below which a prediction counts as good (Jategaonkar 2015 §11.3.2)
THEIL_GOOD = 0.3


def theil_inequality(z: Any, y: Any) -> float:
    """Theil's inequality coefficient of a prediction ``y`` of measurements ``z`` (see the module docstring)."""
    z = np.asarray(z, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    den = math.sqrt(float(np.mean(z * z))) + math.sqrt(float(np.mean(y * y)))
    return math.sqrt(float(np.mean((z - y) ** 2))) / den if den > 0 else float("nan")


@dataclass(frozen=True)
class Prediction:
    """A model's prediction of one maneuver.

    Attributes
    ----------
    model : str
    maneuver : str
        Label of the predicted maneuver.
    time : numpy.ndarray
        (N,), s.
    outputs : tuple of str
    measured, predicted : numpy.ndarray
        (N, n_y), output units.
    rms : tuple of float
        Fit error per output (rms of measured − predicted).
    r2 : tuple of float
    theil : tuple of float
        Theil's U per output.
    refitted : tuple of str
        Quantities estimated on this maneuver (initial states, biases).
    """

    model: str
    maneuver: str
    time: np.ndarray
    outputs: tuple[str, ...]
    measured: np.ndarray
    predicted: np.ndarray
    rms: tuple[float, ...]
    r2: tuple[float, ...]
    theil: tuple[float, ...]
    refitted: tuple[str, ...] = ()

    @property
    def residuals(self) -> np.ndarray:
        """measured − predicted."""
        return self.measured - self.predicted

    @property
    def good(self) -> bool:
        """Every output's Theil coefficient below :data:`THEIL_GOOD`."""
        return all(t < THEIL_GOOD for t in self.theil)

    def summary(self) -> str:
        """One line per output."""
        lines = [f"{self.model}: prediction of {self.maneuver or 'a maneuver'}"
                 + (f" (re-estimated: {', '.join(self.refitted)})" if self.refitted else "")]
        for o, e, r, u in zip(self.outputs, self.rms, self.r2, self.theil):
            lines.append(f"  {o:<10} rms {e:<10.4g} R² {r:<8.3f} Theil U {u:.3f}{'' if u < THEIL_GOOD else '  (poor)'}")
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready form (statistics only)."""
        return {"model": self.model, "maneuver": self.maneuver, "outputs": list(self.outputs),
                "rms": list(self.rms), "r2": list(self.r2), "theil": list(self.theil),
                "refitted": list(self.refitted), "good": self.good}


def _stats(model: str, name: str, t: np.ndarray, outs: Sequence[str], z: np.ndarray, y: np.ndarray,
           refitted: Sequence[str]) -> Prediction:
    rms, r2, th = [], [], []
    for j in range(z.shape[1]):
        e = z[:, j] - y[:, j]
        rms.append(float(np.sqrt(np.mean(e * e))))
        ss = float(np.sum((z[:, j] - z[:, j].mean()) ** 2))
        r2.append(1.0 - float(np.sum(e * e)) / ss if ss > 0 else float("nan"))
        th.append(theil_inequality(z[:, j], y[:, j]))
    return Prediction(model, name, t, tuple(outs), z, y, tuple(rms), tuple(r2), tuple(th), tuple(refitted))


def _estimates(result: EstimationResult) -> dict[str, float]:
    """Shared estimates by name; per-maneuver ones (``_s<k>``) averaged under their base name."""
    vals: dict[str, list[float]] = {}
    for n, v in zip(result.table.names, result.table.values):
        base = n.rsplit("_s", 1)[0] if "_s" in n and n.rsplit("_s", 1)[1].isdigit() else n
        vals.setdefault(base, []).append(float(v))
    return {k: float(np.mean(v)) for k, v in vals.items()}


def predict_maneuver(result: EstimationResult, maneuver: Any, refit: str = "nuisance",
                     model: Any = None) -> Prediction:
    """Predict a maneuver with the parameters of a fit.

    Parameters
    ----------
    result : EstimationResult
        An ``oe`` / ``fdoe`` / ``tf`` result (its ``extra["model_object"]`` is the model).
    maneuver : Maneuver
        The maneuver to predict (inputs and measured outputs in the model's order;
        :func:`fdtool.estimation.output_error.maneuvers_from_flight` builds it from a flight).
    refit : {"nuisance", "none"}
        Estimate the initial states and per-maneuver biases on this maneuver (state-space
        models), or take the initial states from the first measured samples (and the
        fitted maneuvers' mean biases).
    model : DynamicModel or TransferFunctionModel, optional
        The model (default: the result's).

    Returns
    -------
    Prediction

    Raises
    ------
    ConfigError
        Unknown ``refit`` or a result without a model.
    EstimationError
        A maneuver that does not match the model.
    """
    if refit not in ("nuisance", "none"):
        raise ConfigError(f"refit = {refit!r}: use 'nuisance' or 'none'")
    model = model if model is not None else (result.extra or {}).get("model_object")
    if model is None:
        raise ConfigError(f"result {result.model!r} ({result.method}) has no model to predict with")
    est = _estimates(result)
    name = getattr(maneuver, "name", "") or ""
    if getattr(model, "kind", "") == "transfer_function":
        p = np.array([est.get(n, v) for n, v in zip(model.parameter_names, model.values())])
        if maneuver.inputs.shape[1] != 1 or maneuver.outputs.shape[1] != 1:
            raise EstimationError(f"maneuver {name}: a transfer function predicts one output from one input")
        z = maneuver.outputs
        y = model.simulate(p, maneuver.inputs[:, 0], maneuver.dt)[:, None]
        refitted: tuple[str, ...] = ()
        if refit == "nuisance":
            # the record's offset of the output (trim) is the only nuisance of a transfer function
            off = float(np.mean(z[:, 0] - y[:, 0]))
            y = y + off
            refitted = (f"{model.output} offset",)
        return _stats(model.name, name, maneuver.time, (model.output,), z, y, refitted)
    from .output_error import OutputErrorSettings, fit_output_error

    values = {n: est[n] for n in model.parameter_names if n in est}
    m = model.with_values(values)
    if refit == "nuisance":
        free = {p.name: (p.bias and p.free) for p in m.parameters}
        m = m.with_free(free)
        if not any(free.values()) and m.n_states == 0:
            refit = "none"
    if refit == "nuisance":
        st = OutputErrorSettings(initial_states="own", biases="own", cov_type="conventional")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fit = fit_output_error(m, [maneuver], st)
        y = np.asarray(fit.modelled)
        return _stats(model.name, name, maneuver.time, model.outputs, maneuver.outputs, y,
                      tuple(fit.table.names))
    from ..dynamics.integrate import simulate
    from .output_error import _Layout

    x0 = _Layout._x0(m, maneuver)
    y = simulate(m, m.values(), x0, maneuver.inputs, maneuver.dt)[0]
    return _stats(model.name, name, maneuver.time, model.outputs, maneuver.outputs, y, ())


def verification_table(predictions: Sequence[Prediction]) -> list[dict[str, Any]]:
    """Rows (model, maneuver, output, rms, r2, theil) of several predictions, for tables and reports."""
    rows = []
    for p in predictions:
        for o, e, r, u in zip(p.outputs, p.rms, p.r2, p.theil):
            rows.append({"model": p.model, "maneuver": p.maneuver, "output": o, "rms": e, "r2": r, "theil": u})
    return rows


__all__ = ["Prediction", "predict_maneuver", "theil_inequality", "verification_table", "THEIL_GOOD"]
