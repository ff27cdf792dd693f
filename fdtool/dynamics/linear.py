"""Linear state-space models with named parameters: ẋ = A x + B u + b_x,  y = C x + D u + b_y.

Every entry of A, B, C, D and of the state-bias vector b_x is a number or an
expression of parameters and constants (:mod:`fdtool.dynamics.expressions`), so
one class covers

* **dimensional** models, entries that *are* parameters (``"M_q"``), with fixed
  entries as numbers (``1`` in θ̇ = q) or simple expressions (``"1 + Z_q_star"``);
* **nondimensional** models, entries built from nondimensional derivatives and the
  flight condition (``"qbar*S*c/Iy*Cm_alpha"``, ``"qbar*S*c/Iy*Cm_q*c/(2*V0)"``);
* **biases**: lumped state-equation biases b_x (``"L_0"``) that absorb the trim
  (Jategaonkar 2015 §3.5.2: then x(0) = 0 can be fixed), and output biases b_y
  (:class:`~fdtool.dynamics.model.DynamicModel` ``output_biases``).

Entries may not depend on states or inputs (that would not be linear).  The
derivatives of the matrices with respect to each parameter are symbolic, so the
sensitivities of output error (:func:`fdtool.dynamics.integrate.simulate_sensitivities`)
and the Jacobians of the filters are exact.  :meth:`LinearModel.frequency_response`
gives C (jωI − A)⁻¹ B + D and its parameter derivatives for the frequency-domain
output error (:mod:`fdtool.estimation.fdoe`).
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

import numpy as np

from ..errors import ConfigError
from .expressions import Expression
from .model import DynamicModel, Parameter


def _matrix(spec: Any, rows: int, cols: int, name: str, where: str, consts: Mapping[str, float],
            default: str) -> list[list[Expression]]:
    """Parse a matrix given as a list of rows of numbers/expressions (or the default)."""
    if spec is None:
        if default == "identity":
            if rows != cols:
                raise ConfigError(f"{where}: give {name} (the outputs are not the states)")
            return [[Expression(1.0 if i == j else 0.0) for j in range(cols)] for i in range(rows)]
        return [[Expression(0.0) for _ in range(cols)] for _ in range(rows)]
    if isinstance(spec, (str, int, float)) or not all(isinstance(r, (list, tuple)) for r in spec):
        raise ConfigError(f"{where}: {name} must be a list of {rows} rows of {cols} entries")
    if len(spec) != rows or any(len(r) != cols for r in spec):
        shape = (len(spec), *(sorted({len(r) for r in spec}) or [0]))
        raise ConfigError(f"{where}: {name} must be {rows} x {cols}, got {shape[0]} rows of "
                          f"{'/'.join(str(s) for s in shape[1:])} entries")
    return [[Expression(v, f"{where} {name}[{i}][{j}]").bind(consts) for j, v in enumerate(r)]
            for i, r in enumerate(spec)]


class LinearModel(DynamicModel):
    """ẋ = A(θ) x + B(θ) u + b_x(θ),  y = C(θ) x + D(θ) u + b_y(θ).

    Parameters
    ----------
    name, states, inputs, outputs, parameters, constants, initial_states, integrator, interpolation,
    output_biases, output_units, description
        As :class:`~fdtool.dynamics.model.DynamicModel`.
    A, B, C, D : list of lists, optional
        Entries (numbers or expression text).  C defaults to the identity (outputs =
        states, in order), D and B to zeros.
    state_biases : sequence, optional
        b_x, one entry per state (number or expression; default zeros).
    """

    kind = "linear"

    def __init__(self, name: str, states: Sequence[str], inputs: Sequence[str], outputs: Sequence[str],
                 parameters: Sequence[Parameter], A: Any = None, B: Any = None, C: Any = None, D: Any = None,
                 state_biases: Any = None, **kw: Any) -> None:
        super().__init__(name, states, inputs, outputs, parameters, **kw)
        where = f"model {self.name!r}"
        nx, nu, ny = self.n_states, self.n_inputs, self.n_outputs
        c = self.constants
        if C is None and list(self.outputs) != list(self.states):
            raise ConfigError(f"{where}: give C (the outputs {list(self.outputs)} are not the states "
                              f"{list(self.states)})")
        self._A = _matrix(A, nx, nx, "A", where, c, "zeros")
        self._B = _matrix(B, nx, nu, "B", where, c, "zeros")
        self._C = _matrix(C, ny, nx, "C", where, c, "identity")
        self._D = _matrix(D, ny, nu, "D", where, c, "zeros")
        if state_biases is None:
            self._bx = [Expression(0.0) for _ in range(nx)]
        else:
            if isinstance(state_biases, (str, int, float)) or len(state_biases) != nx:
                raise ConfigError(f"{where}: state_biases must list {nx} entries (one per state)")
            self._bx = [Expression(v, f"{where} state_biases[{i}]").bind(c) for i, v in enumerate(state_biases)]
        known = set(self.parameter_names)
        for label, mat in (("A", self._A), ("B", self._B), ("C", self._C), ("D", self._D), ("state_biases", [self._bx])):
            for row in mat:
                for e in row:
                    bad = sorted(e.symbols - known)
                    if bad:
                        raise ConfigError(f"{where}: {label} entry {e.text!r} uses {', '.join(bad)}, which are not "
                                          f"parameters or constants (entries of a linear model may not depend on "
                                          f"states or inputs)")
        self._flat = (self._A, self._B, self._C, self._D, [self._bx])
        # symbolic derivatives of every entry with respect to every parameter it uses
        self._deriv: dict[str, list[tuple[int, int, int, Expression]]] = {n: [] for n in self.parameter_names}
        for m, mat in enumerate(self._flat):
            for i, row in enumerate(mat):
                for j, e in enumerate(row):
                    for s in e.symbols:
                        self._deriv[s].append((m, i, j, e.derivative(s)))

    @property
    def is_linear(self) -> bool:
        return True

    def _eval_matrix(self, mat: list[list[Expression]], ns: Mapping[str, Any], k: int) -> np.ndarray:
        rows, cols = len(mat), (len(mat[0]) if mat else 0)
        out = np.zeros((k, rows, cols))
        for i, row in enumerate(mat):
            for j, e in enumerate(row):
                out[:, i, j] = e.value if e.is_constant else e(ns)
        return out

    def _batched_matrices(self, p: np.ndarray) -> tuple[np.ndarray, ...]:
        k = p.shape[0]
        ns = {n: p[:, i] for i, n in enumerate(self.parameter_names)}
        A = self._eval_matrix(self._A, ns, k)
        B = self._eval_matrix(self._B, ns, k)
        C = self._eval_matrix(self._C, ns, k)
        D = self._eval_matrix(self._D, ns, k)
        bx = self._eval_matrix([self._bx], ns, k)[:, 0, :]
        return A, B, C, D, bx

    def _evaluate(self, x: np.ndarray, u: np.ndarray, p: np.ndarray,
                  want_y: bool) -> tuple[np.ndarray, np.ndarray | None]:
        A, B, C, D, bx = self._batched_matrices(np.ascontiguousarray(p))
        us = "j" if u.ndim == 1 else "kj"
        xd = np.einsum("kij,kj->ki", A, x) + np.einsum(f"kij,{us}->ki", B, u) + bx
        if not want_y:
            return xd, None
        y = np.einsum("kij,kj->ki", C, x) + np.einsum(f"kij,{us}->ki", D, u)
        return xd, y

    def simulate_rk4(self, P: np.ndarray, X0: np.ndarray, U: np.ndarray, dt: float,
                     interpolation: str = "linear") -> np.ndarray:
        """Outputs of the RK4 simulation ``(k, N, n_y)``, computed as the linear map one RK4 step is.

        For ẋ = A x + f(t) one RK4 step is exactly x⁺ = Φ x + c₁ f(t_k) + c_m f(t_k + Δt/2) + c₂ f(t_k + Δt)
        (:func:`rk4_maps`), so the simulation is that recurrence: the same numbers as stepping
        :meth:`f` four times per sample (to rounding), at a fraction of the cost.

        Parameters
        ----------
        P : numpy.ndarray, shape (k, n_θ)
        X0 : numpy.ndarray, shape (k, n_x)
        U : numpy.ndarray, shape (N, n_u)
        dt : float
            s.
        interpolation : {"linear", "hold"}
        """
        A, B, C, D, bx = self._batched_matrices(np.ascontiguousarray(P))
        k, n = P.shape[0], U.shape[0]
        Phi, c1, cm, c2 = rk4_maps(A, dt)
        G = np.einsum("kij,nj->kni", B, U) + bx[:, None, :]  # f(t_i) = B u_i + b_x
        F = _forcing(G, c1, cm, c2, interpolation)
        X = np.empty((k, n, self.n_states))
        x = np.array(X0, dtype=float)
        for i in range(n):
            X[:, i] = x
            if i < n - 1:
                x = np.einsum("kij,kj->ki", Phi, x) + F[:, i]
        if not np.all(np.isfinite(X)):
            from .integrate import SimulationDiverged

            raise SimulationDiverged(f"model {self.name!r}: the simulation diverged")
        Y = np.einsum("kij,knj->kni", C, X) + np.einsum("kij,nj->kni", D, U)
        for j, i in self._bias_slots:
            Y[:, :, j] += P[:, i][:, None]
        return Y

    def matrices(self, p: Any) -> tuple[np.ndarray, ...]:
        """A, B, C, D, b_x, b_y at one parameter vector (b_y holds the output biases).

        Returns
        -------
        tuple of numpy.ndarray
            ``A (n_x, n_x)``, ``B (n_x, n_u)``, ``C (n_y, n_x)``, ``D (n_y, n_u)``, ``b_x (n_x,)``, ``b_y (n_y,)``.
        """
        pv = np.asarray(p, dtype=float).reshape(1, -1)
        A, B, C, D, bx = (m[0] for m in self._batched_matrices(pv))
        by = np.zeros(self.n_outputs)
        for j, i in self._bias_slots:
            by[j] += pv[0, i]
        return A, B, C, D, bx, by

    def matrix_derivatives(self, p: Any, free: Sequence[int]) -> tuple[np.ndarray, ...]:
        """Derivatives of A, B, C, D, b_x, b_y with respect to the parameters ``free`` (indices).

        Returns
        -------
        tuple of numpy.ndarray
            ``dA (m, n_x, n_x)``, ``dB (m, n_x, n_u)``, ``dC (m, n_y, n_x)``, ``dD (m, n_y, n_u)``,
            ``db_x (m, n_x)``, ``db_y (m, n_y)`` for ``m = len(free)``.
        """
        pv = np.asarray(p, dtype=float).ravel()
        ns = {n: pv[i] for i, n in enumerate(self.parameter_names)}
        nx, nu, ny = self.n_states, self.n_inputs, self.n_outputs
        m = len(free)
        out = [np.zeros((m, nx, nx)), np.zeros((m, nx, nu)), np.zeros((m, ny, nx)), np.zeros((m, ny, nu)),
               np.zeros((m, 1, nx))]
        dby = np.zeros((m, ny))
        for c, idx in enumerate(free):
            name = self.parameter_names[idx]
            for mat, i, j, d in self._deriv[name]:
                out[mat][c, i, j] = d.value if d.is_constant else float(d(ns))
            for jo, ib in self._bias_slots:
                if ib == idx:
                    dby[c, jo] += 1.0
        return out[0], out[1], out[2], out[3], out[4][:, 0, :], dby

    def jacobians(self, x: Any, u: Any, p: Any, rel_step: float = 1e-6) -> dict[str, np.ndarray]:
        """Exact ∂f/∂x = A, ∂f/∂θ, ∂g/∂x = C, ∂g/∂θ (see :meth:`DynamicModel.jacobians`)."""
        x = np.asarray(x, dtype=float).ravel()
        u = np.asarray(u, dtype=float).ravel()
        A, B, C, D, bx, by = self.matrices(p)
        free = range(self.n_parameters)
        dA, dB, dC, dD, dbx, dby = self.matrix_derivatives(p, free)
        fp = (dA @ x + dB @ u + dbx).T if self.n_parameters else np.zeros((self.n_states, 0))
        gp = (dC @ x + dD @ u + dby).T if self.n_parameters else np.zeros((self.n_outputs, 0))
        return {"fx": A, "fp": fp, "gx": C, "gp": gp}

    def frequency_response(self, p: Any, omega: Any, free: Sequence[int] = ()) -> tuple[np.ndarray, np.ndarray]:
        """H(jω) = C (jωI − A)⁻¹ B + D and its derivatives with respect to the parameters ``free``.

        Parameters
        ----------
        p : array_like, shape (n_θ,)
        omega : array_like, shape (M,)
            Angular frequencies, rad/s.
        free : sequence of int
            Parameter indices to differentiate with respect to.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            ``H (M, n_y, n_u)`` complex and ``dH (M, n_y, n_u, len(free))``.
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        A, B, C, D, _, _ = self.matrices(p)
        nx = self.n_states
        Mi = 1j * w[:, None, None] * np.eye(nx)[None] - A[None]
        X = np.linalg.solve(Mi, np.broadcast_to(B.astype(complex), (w.size,) + B.shape))  # (jωI − A)⁻¹ B
        H = np.einsum("ij,mjk->mik", C, X) + D[None]
        free = list(free)
        dH = np.zeros(H.shape + (len(free),), dtype=complex)
        if free:
            dA, dB, dC, dD, _, _ = self.matrix_derivatives(p, free)
            for c in range(len(free)):
                # d[(jωI − A)⁻¹ B] = (jωI − A)⁻¹ (dA X + dB)
                rhs = np.einsum("ij,mjk->mik", dA[c], X) + dB[c][None]
                dX = np.linalg.solve(Mi, rhs)
                dH[..., c] = np.einsum("ij,mjk->mik", dC[c], X) + np.einsum("ij,mjk->mik", C, dX) + dD[c][None]
        return H, dH

    def to_dict(self) -> dict[str, Any]:
        d = super().to_dict()
        d.update({k: [[e.text for e in row] for row in mat] for k, mat in
                  (("A", self._A), ("B", self._B), ("C", self._C), ("D", self._D))})
        d["state_biases"] = [e.text for e in self._bx]
        return d


def rk4_maps(A: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The matrices of one RK4 step of ẋ = A x + f(t) over h: x⁺ = Φ x + c₁ f₁ + c_m f_m + c₂ f₂.

    With M = hA: Φ = I + M + M²/2 + M³/6 + M⁴/24, c₁ = h (I + M + M²/2 + M³/4)/6,
    c_m = h (4I + 2M + M²/2)/6 (the two half-step stages together), c₂ = h I/6.
    ``A`` may be batched ``(..., n, n)``.
    """
    n = A.shape[-1]
    eye = np.broadcast_to(np.eye(n), A.shape)
    M = h * A
    M2 = M @ M
    M3 = M2 @ M
    Phi = eye + M + M2 / 2.0 + M3 / 6.0 + (M3 @ M) / 24.0
    c1 = h * (eye + M + M2 / 2.0 + M3 / 4.0) / 6.0
    cm = h * (4.0 * eye + 2.0 * M + M2 / 2.0) / 6.0
    c2 = h * eye / 6.0
    return Phi, c1, cm, c2


def _forcing(G: np.ndarray, c1: np.ndarray, cm: np.ndarray, c2: np.ndarray, interpolation: str) -> np.ndarray:
    """Per-step forcing ``(k, N − 1, n)`` from f at the samples ``G (k, N, n)`` (f is affine in u)."""
    f1, f2 = G[:, :-1], G[:, 1:]
    if interpolation == "linear":
        fm = 0.5 * (f1 + f2)
        return (np.einsum("kij,knj->kni", c1, f1) + np.einsum("kij,knj->kni", cm, fm)
                + np.einsum("kij,knj->kni", c2, f2))
    return np.einsum("kij,knj->kni", c1 + cm + c2, f1)
