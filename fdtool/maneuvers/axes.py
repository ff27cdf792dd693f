"""The two axes as maneuver detection sees them: responses, inputs, regressors (:class:`AxisSpec`).

The channel lists come from :mod:`fdtool.vocabulary`, the one place that says
which controls and responses belong to an axis.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..vocabulary import (AXIS_ATTITUDE, AXIS_CONTROLS, AXIS_REGRESSORS, AXIS_RESPONSES, AXIS_RATES, CONTROLS,
                          RATED_MODELS)


@dataclass(frozen=True)
class AxisSpec:
    """The channels maneuver detection uses for one axis.

    Attributes
    ----------
    name : str
        ``"longitudinal"`` or ``"lateral"``.
    responses : tuple of str
        Response channels (SNR, spectrum).
    inputs : tuple of str
        Control channels.
    regressors : tuple of str
        Regressors of the default models (rates are made nondimensional with
        the aircraft geometry for the standard errors).
    extra : tuple of str
        Further channels reported in the evidence (attitude, acceleration).
    """

    name: str
    responses: tuple[str, ...]
    inputs: tuple[str, ...]
    regressors: tuple[str, ...]
    extra: tuple[str, ...]


def _spec(axis: str) -> AxisSpec:
    return AxisSpec(axis, AXIS_RESPONSES[axis], AXIS_CONTROLS[axis], AXIS_REGRESSORS[axis], AXIS_ATTITUDE[axis])


LONGITUDINAL = _spec("longitudinal")
LATERAL = _spec("lateral")
AXIS_SPECS = (LONGITUDINAL, LATERAL)

#: coefficient -> regressors (besides the bias ``_0``) of the models whose standard errors a segment's
#: rating predicts (:func:`fdtool.maneuvers.rating.predicted_stderr`)
PREDICTED_MODELS: dict[str, dict[str, tuple[str, ...]]] = {
    axis: {coef: AXIS_REGRESSORS[axis] for coef in coefs} for axis, coefs in RATED_MODELS.items()}

__all__ = ["AXIS_RATES", "AXIS_SPECS", "AxisSpec", "CONTROLS", "LATERAL", "LONGITUDINAL", "PREDICTED_MODELS"]
