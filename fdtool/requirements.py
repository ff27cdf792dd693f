"""Which canonical channels a run needs, derived from what it will do.

Nothing here is a fixed list: the channels follow from

* the **models** the estimation fits (a channel every axis's models use is required; one only an
  axis's models use is *wanted*: derived when possible, dropped with a warning when not) (:func:`fdtool.estimation.models.resolve_models` over the
  configured models, or the defaults of every axis): a coefficient's measured output needs the
  specific forces (``CX ← ax``, ``CZ ← az``, ``CL``/``CD`` ← ``ax, az, alpha``) or the three body
  rates (moments ``Cl Cm Cn``: ``I ω̇ + ω × Iω`` uses all of p, q, r) and the airspeed (q̄, and the
  rates made nondimensional); its state regressors (``alpha beta p q r``; ``u`` and ``alphadot``
  from ``V`` and ``alpha``) are needed as well.  Controls are not listed: any one will do and a
  model without its control drops it (:func:`fdtool.pipeline.check_controls`);
* the **compatibility check** when it runs: its inputs p, q, r, ax, ay, az
  (:data:`fdtool.kinematics.reconstruct.INPUTS`);
* the **derivations** (:mod:`fdtool.derive`): a needed channel the log lacks but the log's other
  channels give (rates from attitude, specific force from position or velocity, air data from
  the ground velocity) is not missing; :func:`derivation_groups` says which derivations to run.
"""

from __future__ import annotations

from typing import Sequence

from .aircraft import AircraftConfig
from .derive import DERIVATIONS, derivable
from .settings import Settings

#: canonical channels a coefficient output is formed from (besides V for q̄)
COEFFICIENT_CHANNELS: dict[str, tuple[str, ...]] = {
    "CX": ("ax",), "CY": ("ay",), "CZ": ("az",), "CL": ("ax", "az", "alpha"), "CD": ("ax", "az", "alpha"),
    "Cl": ("p", "q", "r"), "Cm": ("p", "q", "r"), "Cn": ("p", "q", "r"),
}
#: canonical channels a state-space output is differentiated from
STATE_CHANNELS: dict[str, tuple[str, ...]] = {
    "alpha_dot": ("alpha",), "u_dot": ("V",), "q_dot": ("q",), "beta_dot": ("beta",), "p_dot": ("p",),
    "r_dot": ("r",),
}
#: regressors that are flight states (not controls), and the channels they come from
STATE_REGRESSORS: dict[str, tuple[str, ...]] = {
    "alpha": ("alpha",), "beta": ("beta",), "p": ("p",), "q": ("q",), "r": ("r",), "u": ("V",), "V": ("V",),
    "alphadot": ("alpha",), "theta": ("theta",), "phi": ("phi",),
}


def model_channels(aircraft: AircraftConfig, settings: Settings) -> dict[str, dict[str, tuple[str, ...]]]:
    """The channels of each model the estimation may fit, by axis: ``{axis: {channel: reasons}}``.

    The configured models (``estimation.models``, the config's ``[models]``) when there are any,
    else the defaults of every axis (:data:`fdtool.vocabulary.DEFAULT_MODELS`).

    Raises
    ------
    ConfigError
        An unknown model name in ``estimation.models``.
    """
    from .estimation.models import resolve_models

    out: dict[str, dict[str, list[str]]] = {}
    for spec in resolve_models(settings.estimation.models, aircraft.extra, where=aircraft.path or aircraft.name):
        need = out.setdefault(spec.axis, {})

        def add(names: Sequence[str], why: str) -> None:
            for n in names:
                reasons = need.setdefault(n, [])
                if why not in reasons:
                    reasons.append(why)

        if spec.form == "coefficient":
            add(COEFFICIENT_CHANNELS.get(spec.output, ()) + ("V",), f"model {spec.name} (output {spec.output})")
        else:
            add(STATE_CHANNELS.get(spec.output, ()), f"model {spec.name} (output {spec.output})")
        for reg in spec.regressors:
            add(STATE_REGRESSORS.get(reg, ()), f"model {spec.name} (regressor {reg})")
    return {ax: {k: tuple(v) for k, v in need.items()} for ax, need in out.items()}


def required_channels(aircraft: AircraftConfig, settings: Settings,
                      stop_after: str = "report") -> dict[str, tuple[str, ...]]:
    """The canonical channels a run up to ``stop_after`` cannot do without, each with what needs it.

    Those of the compatibility check when it runs, and those every axis's models need (the
    models of an axis are fitted only when its maneuvers are found: a channel only the lateral
    models use, ``beta``, is not required of a flight flown for the longitudinal axis, and a
    model without one of its regressors drops it with a warning).  The channels of one axis
    only are :func:`wanted_channels`.

    Parameters
    ----------
    aircraft : AircraftConfig
        Its ``[models]`` table (configured models).
    settings : Settings
        ``estimation.models`` (the models fitted) and ``compat.enabled``.
    stop_after : {"maneuvers", "compat", "estimate", "report"}
        The last stage: maneuver detection needs nothing in particular (it uses what there is),
        the compatibility check its inputs, estimation the models' channels.

    Returns
    -------
    dict of str to tuple of str
        Channel → what needs it (``"model Cm (output Cm)"``, ``"compat input"``), in a stable order.
    """
    from .kinematics.reconstruct import INPUTS as COMPAT_INPUTS

    need: dict[str, tuple[str, ...]] = {}
    if stop_after == "compat" or (stop_after in ("estimate", "report") and settings.compat.enabled):
        need.update({c: ("compat input",) for c in COMPAT_INPUTS})
    if stop_after in ("estimate", "report"):
        by_axis = model_channels(aircraft, settings)
        common = set.intersection(*(set(v) for v in by_axis.values())) if by_axis else set()
        for ax_need in by_axis.values():
            for c, why in ax_need.items():
                if c in common:
                    need[c] = tuple(dict.fromkeys(need.get(c, ()) + why))
    return need


def wanted_channels(aircraft: AircraftConfig, settings: Settings, stop_after: str = "report") -> dict[str, tuple[str, ...]]:
    """Channels a whole run uses that a run up to ``stop_after`` does not require (``alpha`` for the
    longitudinal models, ``beta`` for the lateral; the rates for maneuver detection alone): derived
    when the log lacks them and can give them, not an error when it cannot."""
    req = required_channels(aircraft, settings, stop_after)
    out: dict[str, tuple[str, ...]] = {c: why for c, why in required_channels(aircraft, settings).items()
                                       if c not in req}
    for ax_need in model_channels(aircraft, settings).values():
        for c, why in ax_need.items():
            if c not in req:
                out[c] = tuple(dict.fromkeys(out.get(c, ()) + why))
    return out


def derivation_groups(present: Sequence[str], wanted: Sequence[str]) -> tuple[str, ...]:
    """The derivations (keys of :data:`fdtool.derive.DERIVATIONS`) that give the ``wanted`` channels
    missing from ``present``, with those they rest on (velocity from position before the specific
    force), in the order :func:`fdtool.derive.derive_kinematics` runs them."""
    have = set(present)
    missing = set(wanted) - have
    can = derivable(sorted(have))
    groups: set[str] = set()
    for group, (made, _) in DERIVATIONS.items():
        if missing & set(made) & can:
            groups.add(group)
    # a group resting on a derived input needs that input's group too
    changed = True
    while changed:
        changed = False
        for group in list(groups):
            for n in DERIVATIONS[group][1]:
                if n in have:
                    continue
                for g, (made, _) in DERIVATIONS.items():
                    if n in made and g not in groups:
                        groups.add(g)
                        changed = True
    return tuple(g for g in DERIVATIONS if g in groups)


__all__ = ["COEFFICIENT_CHANNELS", "STATE_CHANNELS", "STATE_REGRESSORS", "derivation_groups", "model_channels",
           "required_channels", "wanted_channels"]
