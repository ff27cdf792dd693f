"""Transfer-function models with an equivalent time delay (low-order equivalent systems).

    H(s) = (b_m s^m + … + b_0) / (a_n s^n + … + a_0) · e^{−τ s}

from one input to one output, every coefficient a number or an expression of
named parameters (:mod:`fdtool.dynamics.expressions`)::

    [dynamics.roll_mode]
    kind = "transfer_function"
    #: estimator settings from the config's ``[fit]`` table
    fit_options: dict[str, Any] = {}
    input = "da"
    output = "p"
    numerator = ["L_da"]             # highest power of s first (as MATLAB and scipy write them)
    denominator = [1, "-L_p"]        # p/δa = L_δa / (s − L_p)
    delay = "tau"                    # s; 0 or absent: no delay

With ``numerator_order`` / ``denominator_order`` instead of the lists, the
parameters are ``b_m … b_0`` and ``a_{n−1} … a_0`` of a monic denominator (SIDPAC's
``tfest``/``loest`` form) plus ``tau`` when ``delay = true``.

The frequency response and its exact parameter derivatives feed the
frequency-domain fits (:mod:`fdtool.estimation.transfer`); :meth:`simulate` gives
the time response (controllable canonical form, RK4 with linearly interpolated
input, the delayed input by linear interpolation) for verification plots.
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .expressions import Expression
from .model import Parameter


class TransferFunctionModel:
    """H(s) e^{−τs} from ``input`` to ``output`` (see the module docstring).

    Parameters
    ----------
    name : str
    input, output : str
        Channel names (canonical: ``de``, ``q``...).
    parameters : sequence of Parameter
    numerator, denominator : sequence
        Coefficients, highest power first (numbers or expression text).
    delay : str or float
        Equivalent time delay τ, s (expression or number).
    constants : mapping, optional
        Numbers the expressions use.
    input_unit, output_unit : str
        Units of the input and output (the gain's unit is their ratio).
    description : str
    """

    kind = "transfer_function"

    def __init__(self, name: str, input: str, output: str, parameters: Sequence[Parameter],  # noqa: A002
                 numerator: Sequence[Any], denominator: Sequence[Any], delay: Any = 0.0,
                 constants: Mapping[str, float] | None = None, input_unit: str = "", output_unit: str = "",
                 description: str = "") -> None:
        where = f"model {name!r}"
        self.name = str(name)
        self.input = str(input)
        self.output = str(output)
        self.parameters = tuple(parameters)
        self.parameter_names = tuple(p.name for p in self.parameters)
        self.constants = {str(k): float(v) for k, v in (constants or {}).items()}
        self.input_unit = input_unit
        self.output_unit = output_unit
        self.description = description
        if len(set(self.parameter_names)) != len(self.parameter_names):
            raise ConfigError(f"{where}: a parameter is listed twice")
        if not len(numerator) or not len(denominator):
            raise ConfigError(f"{where}: numerator and denominator must each have at least one coefficient")
        self._num = [Expression(v, f"{where} numerator[{i}]").bind(self.constants) for i, v in enumerate(numerator)]
        self._den = [Expression(v, f"{where} denominator[{i}]").bind(self.constants) for i, v in enumerate(denominator)]
        self._tau = Expression(delay if delay is not None else 0.0, f"{where} delay").bind(self.constants)
        if len(self._num) > len(self._den):
            raise ConfigError(f"{where}: improper transfer function (numerator order {len(self._num) - 1} > "
                              f"denominator order {len(self._den) - 1})")
        known = set(self.parameter_names)
        for e in self._num + self._den + [self._tau]:
            bad = sorted(e.symbols - known)
            if bad:
                raise ConfigError(f"{where}: {e.where.split(' ', 2)[-1]} = {e.text!r} uses {', '.join(bad)}, "
                                  f"which are not parameters or constants")
        if self._den[0].is_constant and self._den[0].value == 0.0:
            raise ConfigError(f"{where}: the leading denominator coefficient is zero")
        self._d = {n: ([e.derivative(n) for e in self._num], [e.derivative(n) for e in self._den],
                       self._tau.derivative(n)) for n in self.parameter_names}

    # -- parameters -----------------------------------------------------------------

    @property
    def n_parameters(self) -> int:
        """Number of parameters."""
        return len(self.parameters)

    def values(self) -> np.ndarray:
        """Start values ``(n_θ,)``."""
        return np.array([p.value for p in self.parameters], dtype=float)

    def with_values(self, values: Mapping[str, float]) -> "TransferFunctionModel":
        """A copy whose parameters start at ``values`` (name → value, clipped into the bounds)."""
        import copy

        new = copy.copy(self)
        new.parameters = tuple(Parameter(p.name, min(max(float(values[p.name]), p.lower), p.upper), p.free, p.lower,
                                         p.upper, p.unit, p.recipe_name, p.bias, p.note) if p.name in values else p
                               for p in self.parameters)
        return new

    def _ns(self, p: Any) -> dict[str, float]:
        pv = np.asarray(p, dtype=float).ravel()
        if pv.size != self.n_parameters:
            raise ValueError(f"model {self.name!r}: {pv.size} parameter values for {self.n_parameters} parameters")
        return {n: float(v) for n, v in zip(self.parameter_names, pv)}

    def coefficients(self, p: Any) -> tuple[np.ndarray, np.ndarray, float]:
        """Numerator, denominator (highest power first) and delay τ (s) at ``p``."""
        ns = self._ns(p)
        num = np.array([float(e(ns)) for e in self._num])
        den = np.array([float(e(ns)) for e in self._den])
        return num, den, float(self._tau(ns))

    def poles(self, p: Any) -> np.ndarray:
        """Roots of the denominator, 1/s."""
        return np.roots(self.coefficients(p)[1])

    # -- frequency response ---------------------------------------------------------

    def response(self, p: Any, omega: Any, free: Sequence[int] = ()) -> tuple[np.ndarray, np.ndarray]:
        """H(jω) e^{−jωτ} and its derivatives with respect to the parameters ``free`` (indices).

        Parameters
        ----------
        p : array_like, shape (n_θ,)
        omega : array_like, shape (M,)
            rad/s.
        free : sequence of int

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``H (M,)`` complex ([output]/[input]) and ``dH (M, len(free))``.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        s = 1j * w
        ns = self._ns(p)
        num, den, tau = self.coefficients(p)
        N = np.polyval(num, s)
        Dn = np.polyval(den, s)
        E = np.exp(-s * tau)
        H = N / Dn * E
        free = list(free)
        dH = np.zeros((w.size, len(free)), dtype=complex)
        for c, idx in enumerate(free):
            dnum, dden, dtau = self._d[self.parameter_names[idx]]
            dn = np.array([float(e(ns)) for e in dnum])
            dd = np.array([float(e(ns)) for e in dden])
            dN = np.polyval(dn, s) if np.any(dn) else 0.0
            dD = np.polyval(dd, s) if np.any(dd) else 0.0
            dt_ = float(dtau(ns))
            dH[:, c] = (dN / Dn - N * dD / (Dn * Dn)) * E - s * dt_ * H
        return H, dH

    # -- time response --------------------------------------------------------------

    def state_space(self, p: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """Controllable canonical form (A, B, C, D) of the rational part at ``p``."""
        num, den, _ = self.coefficients(p)
        a0 = den[0]
        den = den / a0
        num = num / a0
        n = den.size - 1
        num = np.concatenate([np.zeros(n + 1 - num.size), num])
        D = float(num[0])
        c = num[1:] - D * den[1:]  # strictly proper remainder, highest power first
        A = np.zeros((n, n))
        if n:
            A[0, :] = -den[1:]
            A[1:, :-1] = np.eye(n - 1)
        B = np.zeros(n)
        if n:
            B[0] = 1.0
        return A, B, c, D

    def simulate(self, p: Any, u: Any, dt: float) -> np.ndarray:
        """Output for the input samples ``u`` (N,) from rest, sample interval ``dt`` (s).

        The delayed input u(t − τ) is interpolated linearly (the first sample held
        before the record starts); the rational part is integrated by RK4 with the input
        interpolated linearly between samples.
        """
        A, B, C, D = self.state_space(p)
        tau = self.coefficients(p)[2]
        u = np.asarray(u, dtype=float).ravel()
        t = np.arange(u.size) * dt
        ud = np.interp(t - tau, t, u, left=u[0]) if tau else u
        u0 = ud[0]
        v = ud - u0  # from rest at the first input value: the steady response to u0 is added back
        n = A.shape[0]
        x = np.zeros(n)
        y = np.empty(u.size)
        for i in range(u.size):
            y[i] = C @ x + D * v[i]
            if i == u.size - 1 or n == 0:
                continue
            u1, u2 = v[i], v[i + 1]
            um = 0.5 * (u1 + u2)
            k1 = A @ x + B * u1
            k2 = A @ (x + 0.5 * dt * k1) + B * um
            k3 = A @ (x + 0.5 * dt * k2) + B * um
            k4 = A @ (x + dt * k3) + B * u2
            x = x + (dt / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
        num, den, _ = self.coefficients(p)
        dc = num[-1] / den[-1] if den[-1] != 0 else 0.0
        return y + dc * u0

    def to_dict(self) -> dict[str, Any]:
        """Plain description."""
        return {"name": self.name, "kind": self.kind, "input": self.input, "output": self.output,
                "numerator": [e.text for e in self._num], "denominator": [e.text for e in self._den],
                "delay": self._tau.text, "parameters": [p.to_dict() for p in self.parameters],
                "constants": dict(self.constants)}

    def __repr__(self) -> str:
        return f"TransferFunctionModel({self.name!r}: {self.output}/{self.input}, {self.n_parameters} parameters)"


def default_transfer_parameters(numerator_order: int, denominator_order: int, delay: bool,
                                start: Mapping[str, float] | None = None) -> tuple[list[Parameter], list[str], list[Any], Any]:
    """Parameters ``b_m … b_0``, ``a_{n−1} … a_0`` (monic denominator) and ``tau`` of SIDPAC's form.

    Returns
    -------
    (list of Parameter, list of str, list, str or float)
        The parameters, the numerator and denominator coefficient lists, and the delay.
    """
    if numerator_order < 0 or denominator_order < 1 or numerator_order > denominator_order:
        raise ConfigError(f"transfer function orders {numerator_order}/{denominator_order}: need "
                          f"0 <= numerator order <= denominator order, denominator order >= 1")
    start = dict(start or {})
    num = [f"b_{i}" for i in range(numerator_order, -1, -1)]
    den_names = [f"a_{i}" for i in range(denominator_order - 1, -1, -1)]
    params = [Parameter(n, float(start.get(n, 1.0 if n == "b_0" else 0.0))) for n in num]
    # a stable start: (s + 1)^n
    for n in den_names:
        i = int(n.split("_")[1])
        params.append(Parameter(n, float(start.get(n, math.comb(denominator_order, i)))))
    tau: Any = 0.0
    if delay:
        params.append(Parameter("tau", float(start.get("tau", 0.0)), lower=0.0, unit="s"))
        tau = "tau"
    return params, num, [1.0] + den_names, tau
