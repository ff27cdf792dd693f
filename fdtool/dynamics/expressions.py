"""Safe arithmetic expressions of parameters, states, inputs and constants.

Model configs write aerodynamic coefficients, matrix entries and transfer-function
coefficients as text::

    CD = "CD_0 + CD_u*V/V0 + CD_alpha*alpha"

:func:`parse_expression` reads such text with Python's :mod:`ast` and accepts only
a whitelist: numbers, names, ``+ - * / **``, unary ``-``/``+``, parentheses and
calls of the functions in :data:`FUNCTIONS`.  Anything else (attribute access,
subscripts, comparisons, lambdas, keyword arguments, strings...) is a
:class:`~fdtool.errors.ConfigError` naming the setting.  The accepted tree is
turned into fdtool's own small node classes and evaluated by walking them: no
``eval`` or ``exec`` of the text ever happens.

Expressions evaluate on numpy arrays (vectorised over whatever shape the values
have: a model evaluates all perturbed parameter sets of a finite-difference
Jacobian at once) and can be differentiated symbolically (:meth:`Expression.derivative`):
linear models get exact parameter sensitivities that way, and the
Kalman filters of the filter-error method and the EKF can use the same
derivatives of the state equations.

Expressions are picklable (they pickle as their text and any bound constants),
so models travel to forked workers.
"""

from __future__ import annotations

import ast
import math
import operator
from dataclasses import dataclass
from typing import Any, Callable, Iterable, Mapping

import numpy as np

from ..errors import ConfigError

# -- node classes ------------------------------------------------------------------


class _Node:
    """Base of the expression tree (immutable)."""

    __slots__ = ()

    def evaluate(self, ns: Mapping[str, Any]) -> Any:  # pragma: no cover - abstract
        raise NotImplementedError

    def symbols(self) -> set[str]:  # pragma: no cover - abstract
        raise NotImplementedError

    def diff(self, name: str) -> "_Node":  # pragma: no cover - abstract
        raise NotImplementedError

    def fold(self, consts: Mapping[str, float]) -> "_Node":  # pragma: no cover - abstract
        raise NotImplementedError

    def text(self) -> str:  # pragma: no cover - abstract
        raise NotImplementedError


@dataclass(frozen=True)
class _Num(_Node):
    value: float

    def evaluate(self, ns: Mapping[str, Any]) -> Any:
        return self.value

    def symbols(self) -> set[str]:
        return set()

    def diff(self, name: str) -> _Node:
        return _ZERO

    def fold(self, consts: Mapping[str, float]) -> _Node:
        return self

    def text(self) -> str:
        return repr(float(self.value))


@dataclass(frozen=True)
class _Sym(_Node):
    name: str

    def evaluate(self, ns: Mapping[str, Any]) -> Any:
        try:
            return ns[self.name]
        except KeyError:
            raise ConfigError(f"expression: no value for {self.name!r}") from None

    def symbols(self) -> set[str]:
        return {self.name}

    def diff(self, name: str) -> _Node:
        return _ONE if name == self.name else _ZERO

    def fold(self, consts: Mapping[str, float]) -> _Node:
        if self.name in consts:
            return _Num(float(consts[self.name]))
        return self

    def text(self) -> str:
        return self.name


_ZERO = _Num(0.0)
_ONE = _Num(1.0)


def _is(n: _Node, v: float) -> bool:
    return isinstance(n, _Num) and n.value == v


def _add(a: _Node, b: _Node) -> _Node:
    if _is(a, 0.0):
        return b
    if _is(b, 0.0):
        return a
    if isinstance(a, _Num) and isinstance(b, _Num):
        return _Num(a.value + b.value)
    return _Bin("+", a, b)


def _sub(a: _Node, b: _Node) -> _Node:
    if _is(b, 0.0):
        return a
    if _is(a, 0.0):
        return _neg(b)
    if isinstance(a, _Num) and isinstance(b, _Num):
        return _Num(a.value - b.value)
    return _Bin("-", a, b)


def _mul(a: _Node, b: _Node) -> _Node:
    if _is(a, 0.0) or _is(b, 0.0):
        return _ZERO
    if _is(a, 1.0):
        return b
    if _is(b, 1.0):
        return a
    if isinstance(a, _Num) and isinstance(b, _Num):
        return _Num(a.value * b.value)
    return _Bin("*", a, b)


def _div(a: _Node, b: _Node) -> _Node:
    if _is(a, 0.0):
        return _ZERO
    if _is(b, 1.0):
        return a
    if isinstance(a, _Num) and isinstance(b, _Num) and b.value != 0.0:
        return _Num(a.value / b.value)
    return _Bin("/", a, b)


def _pow(a: _Node, b: _Node) -> _Node:
    if _is(b, 0.0):
        return _ONE
    if _is(b, 1.0):
        return a
    if isinstance(a, _Num) and isinstance(b, _Num):
        return _Num(a.value ** b.value)
    return _Bin("**", a, b)


def _neg(a: _Node) -> _Node:
    if isinstance(a, _Num):
        return _Num(-a.value)
    if isinstance(a, _Neg):
        return a.a
    return _Neg(a)


_BIN_EVAL: dict[str, Callable[[Any, Any], Any]] = {
    "+": operator.add, "-": operator.sub, "*": operator.mul, "/": operator.truediv, "**": operator.pow,
}
_BIN_MAKE: dict[str, Callable[[_Node, _Node], _Node]] = {"+": _add, "-": _sub, "*": _mul, "/": _div, "**": _pow}


@dataclass(frozen=True)
class _Bin(_Node):
    op: str
    a: _Node
    b: _Node

    def evaluate(self, ns: Mapping[str, Any]) -> Any:
        return _BIN_EVAL[self.op](self.a.evaluate(ns), self.b.evaluate(ns))

    def symbols(self) -> set[str]:
        return self.a.symbols() | self.b.symbols()

    def diff(self, name: str) -> _Node:
        a, b = self.a, self.b
        da, db = a.diff(name), b.diff(name)
        if self.op == "+":
            return _add(da, db)
        if self.op == "-":
            return _sub(da, db)
        if self.op == "*":
            return _add(_mul(da, b), _mul(a, db))
        if self.op == "/":
            return _sub(_div(da, b), _div(_mul(a, db), _mul(b, b)))
        # a ** b
        if not b.symbols() or _is(db, 0.0):
            return _mul(_mul(b, _pow(a, _sub(b, _ONE))), da)
        return _mul(self, _add(_mul(db, _Fn("log", (a,))), _div(_mul(b, da), a)))

    def fold(self, consts: Mapping[str, float]) -> _Node:
        return _BIN_MAKE[self.op](self.a.fold(consts), self.b.fold(consts))

    def text(self) -> str:
        return f"({self.a.text()} {self.op} {self.b.text()})"


@dataclass(frozen=True)
class _Neg(_Node):
    a: _Node

    def evaluate(self, ns: Mapping[str, Any]) -> Any:
        return -self.a.evaluate(ns)

    def symbols(self) -> set[str]:
        return self.a.symbols()

    def diff(self, name: str) -> _Node:
        return _neg(self.a.diff(name))

    def fold(self, consts: Mapping[str, float]) -> _Node:
        return _neg(self.a.fold(consts))

    def text(self) -> str:
        return f"(-{self.a.text()})"


def _step(x: Any) -> Any:
    """Heaviside step (1 where x > 0, ½ at 0): the derivative of max/min/abs pieces."""
    return np.heaviside(x, 0.5)


#: function name -> (numpy implementation, number of arguments)
FUNCTIONS: dict[str, tuple[Callable[..., Any], int]] = {
    "sin": (np.sin, 1), "cos": (np.cos, 1), "tan": (np.tan, 1),
    "asin": (np.arcsin, 1), "acos": (np.arccos, 1), "atan": (np.arctan, 1), "atan2": (np.arctan2, 2),
    "sinh": (np.sinh, 1), "cosh": (np.cosh, 1), "tanh": (np.tanh, 1),
    "exp": (np.exp, 1), "log": (np.log, 1), "sqrt": (np.sqrt, 1), "abs": (np.abs, 1),
    "sign": (np.sign, 1), "min": (np.minimum, 2), "max": (np.maximum, 2),
}
_INTERNAL = {"_step": (_step, 1)}
#: named constants every expression knows
BUILTIN_CONSTANTS = {"pi": math.pi, "e": math.e}


@dataclass(frozen=True)
class _Fn(_Node):
    name: str
    args: tuple[_Node, ...]

    def evaluate(self, ns: Mapping[str, Any]) -> Any:
        fn = (FUNCTIONS.get(self.name) or _INTERNAL[self.name])[0]
        return fn(*(a.evaluate(ns) for a in self.args))

    def symbols(self) -> set[str]:
        out: set[str] = set()
        for a in self.args:
            out |= a.symbols()
        return out

    def diff(self, name: str) -> _Node:
        n = self.name
        if n in ("sign", "_step"):
            return _ZERO
        if n in ("atan2", "min", "max"):
            y, x = self.args
            dy, dx = y.diff(name), x.diff(name)
            if n == "atan2":  # d atan2(y, x) = (x dy − y dx)/(x² + y²)
                return _div(_sub(_mul(x, dy), _mul(y, dx)), _add(_mul(x, x), _mul(y, y)))
            sel = _Fn("_step", (_sub(y, x),)) if n == "max" else _Fn("_step", (_sub(x, y),))
            # max(a, b): da where a > b, db elsewhere (min the other way round)
            return _add(_mul(sel, dy), _mul(_sub(_ONE, sel), dx))
        (a,) = self.args
        da = a.diff(name)
        if _is(da, 0.0):
            return _ZERO
        inner: _Node
        if n == "sin":
            inner = _Fn("cos", (a,))
        elif n == "cos":
            inner = _neg(_Fn("sin", (a,)))
        elif n == "tan":
            inner = _add(_ONE, _pow(self, _Num(2.0)))
        elif n == "asin":
            inner = _div(_ONE, _Fn("sqrt", (_sub(_ONE, _mul(a, a)),)))
        elif n == "acos":
            inner = _neg(_div(_ONE, _Fn("sqrt", (_sub(_ONE, _mul(a, a)),))))
        elif n == "atan":
            inner = _div(_ONE, _add(_ONE, _mul(a, a)))
        elif n == "sinh":
            inner = _Fn("cosh", (a,))
        elif n == "cosh":
            inner = _Fn("sinh", (a,))
        elif n == "tanh":
            inner = _sub(_ONE, _pow(self, _Num(2.0)))
        elif n == "exp":
            inner = self
        elif n == "log":
            inner = _div(_ONE, a)
        elif n == "sqrt":
            inner = _div(_Num(0.5), self)
        elif n == "abs":
            inner = _Fn("sign", (a,))
        else:  # pragma: no cover - every whitelisted function is handled above
            raise ConfigError(f"expression: no derivative of {n}()")
        return _mul(inner, da)

    def fold(self, consts: Mapping[str, float]) -> _Node:
        args = tuple(a.fold(consts) for a in self.args)
        if all(isinstance(a, _Num) for a in args):
            return _Num(float(_Fn(self.name, args).evaluate({})))
        return _Fn(self.name, args)

    def text(self) -> str:
        return f"{self.name}({', '.join(a.text() for a in self.args)})"


# -- parsing -----------------------------------------------------------------------

_BINOPS = {ast.Add: "+", ast.Sub: "-", ast.Mult: "*", ast.Div: "/", ast.Pow: "**"}


def _convert(node: ast.AST, where: str, text: str) -> _Node:
    def bad(what: str) -> ConfigError:
        return ConfigError(f"{where}: {what} is not allowed in the expression {text!r} "
                           f"(use numbers, names, + - * / **, parentheses and {', '.join(sorted(FUNCTIONS))})")

    if isinstance(node, ast.Expression):
        return _convert(node.body, where, text)
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
            raise bad(f"the constant {node.value!r}")
        return _Num(float(node.value))
    if isinstance(node, ast.Name):
        if node.id in BUILTIN_CONSTANTS:
            return _Num(BUILTIN_CONSTANTS[node.id])
        if node.id.startswith("_"):
            raise bad(f"the name {node.id!r} (names may not start with '_')")
        return _Sym(node.id)
    if isinstance(node, ast.BinOp):
        op = _BINOPS.get(type(node.op))
        if op is None:
            raise bad(f"the operator {type(node.op).__name__}")
        return _BIN_MAKE[op](_convert(node.left, where, text), _convert(node.right, where, text))
    if isinstance(node, ast.UnaryOp):
        if isinstance(node.op, ast.USub):
            return _neg(_convert(node.operand, where, text))
        if isinstance(node.op, ast.UAdd):
            return _convert(node.operand, where, text)
        raise bad(f"the operator {type(node.op).__name__}")
    if isinstance(node, ast.Call):
        if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
            name = node.func.id if isinstance(node.func, ast.Name) else ast.dump(node.func)
            raise bad(f"a call of {name!r}")
        if node.keywords:
            raise bad("a keyword argument")
        nargs = FUNCTIONS[node.func.id][1]
        if len(node.args) != nargs:
            raise ConfigError(f"{where}: {node.func.id}() takes {nargs} argument(s) in {text!r}")
        return _Fn(node.func.id, tuple(_convert(a, where, text) for a in node.args))
    raise bad(f"'{type(node).__name__}'")


class Expression:
    """A parsed arithmetic expression (see the module docstring).

    Parameters
    ----------
    text : str or float
        The expression (``"CL_0 + CL_alpha*alpha"``) or a number.
    where : str
        Setting named in error messages (``"[dynamics.hfb.coefficients] CD"``).

    Attributes
    ----------
    text : str
        The source text.
    symbols : frozenset of str
        Names the expression needs.
    """

    __slots__ = ("text", "where", "_node", "symbols", "_consts")

    def __init__(self, text: str | float, where: str = "expression", _node: _Node | None = None,
                 _consts: Mapping[str, float] | None = None) -> None:
        self.text = str(text) if not isinstance(text, str) else text
        self.where = where
        self._consts = dict(_consts or {})
        if _node is None:
            if isinstance(text, bool):
                raise ConfigError(f"{where}: {text!r} is not an expression")
            if isinstance(text, (int, float)):
                _node = _Num(float(text))
            else:
                if not isinstance(text, str) or not text.strip():
                    raise ConfigError(f"{where}: empty expression")
                try:
                    tree = ast.parse(text.strip(), mode="eval")
                except SyntaxError as e:
                    raise ConfigError(f"{where}: cannot parse {text!r}: {e.msg}") from None
                _node = _convert(tree, where, text)
            if self._consts:
                _node = _node.fold(self._consts)
        self._node = _node
        self.symbols = frozenset(_node.symbols())

    def __call__(self, ns: Mapping[str, Any]) -> Any:
        """Value with the names taken from ``ns`` (numbers or numpy arrays)."""
        try:
            return self._node.evaluate(ns)
        except ConfigError as e:
            raise ConfigError(f"{self.where}: {str(e).removeprefix('expression: ')} in {self.text!r}") from None

    @property
    def is_constant(self) -> bool:
        """True when the expression needs no names (a number)."""
        return not self.symbols

    @property
    def value(self) -> float:
        """The number of a constant expression."""
        if not self.is_constant:
            raise ConfigError(f"{self.where}: {self.text!r} is not a constant (needs {', '.join(sorted(self.symbols))})")
        return float(self._node.evaluate({}))

    def bind(self, constants: Mapping[str, float]) -> "Expression":
        """A copy with the given names replaced by numbers (folded where possible)."""
        consts = {k: float(v) for k, v in constants.items() if k in self.symbols}
        if not consts:
            return self
        return Expression(self.text, self.where, self._node.fold(consts), {**self._consts, **consts})

    def derivative(self, name: str) -> "Expression":
        """Symbolic derivative with respect to ``name`` (an :class:`Expression`)."""
        return Expression(f"d({self.text})/d{name}", self.where, self._node.diff(name))

    def canonical(self) -> str:
        """Fully parenthesised text of the (folded) tree, for tests and debugging."""
        return self._node.text()

    def __reduce__(self) -> tuple[Any, ...]:
        # Derivatives have no source text of their own: pickle their tree (plain frozen dataclasses).
        return (Expression, (self.text, self.where, self._node, self._consts))

    def __repr__(self) -> str:
        return f"Expression({self.text!r})"


def parse_expression(text: str | float, where: str = "expression") -> Expression:
    """Parse ``text`` into an :class:`Expression` (see the module docstring).

    Raises
    ------
    ConfigError
        Unparsable text or a construct outside the whitelist, naming ``where``.
    """
    return Expression(text, where)


def check_names(expr: Expression, known: Iterable[str], where: str) -> None:
    """Raise :class:`ConfigError` when ``expr`` uses a name outside ``known``."""
    unknown = sorted(expr.symbols - set(known))
    if unknown:
        raise ConfigError(f"{where}: unknown name(s) {', '.join(unknown)} in {expr.text!r} "
                          f"(known: {', '.join(sorted(known))})")
