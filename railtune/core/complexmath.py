"""Complex arithmetic shared by the numpy engine and its CasADi twin.

CasADi has no complex type, so every formula in railtune that must exist both
numerically and symbolically is written with plain ``+ - * /`` on operands that
are either numpy complex arrays or :class:`SymComplex` pairs of CasADi
expressions.  The formula is then written once and cannot drift between the two
back ends (``STYLE.md``: one source of truth per formula).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["Dual", "SymComplex", "complex_stiffness", "is_symbolic"]


def _split(value: Any) -> tuple[Any, Any]:
    """Return the real and imaginary parts of a numeric or symbolic operand."""
    if isinstance(value, SymComplex):
        return value.re, value.im
    if isinstance(value, (int, float)):
        return float(value), 0.0
    if isinstance(value, complex):
        return value.real, value.imag
    if isinstance(value, np.ndarray) or np.isscalar(value):
        arr = np.asarray(value)
        re, im = np.real(arr), np.imag(arr)
        if arr.ndim == 0:
            return float(re), float(im)
        return re.reshape(-1, 1), im.reshape(-1, 1)
    # A real CasADi expression (SX, MX or DM).
    return value, 0.0


class SymComplex:
    """A complex number or column of complex numbers held as CasADi real parts.

    Parameters
    ----------
    re, im
        Real and imaginary parts: CasADi ``SX``/``MX``/``DM`` expressions of equal
        shape (column vectors broadcast elementwise), or floats.

    Notes
    -----
    Supports ``+``, ``-``, ``*``, ``/`` and unary ``-`` with other
    ``SymComplex`` values, Python and numpy numbers and numpy arrays (converted to
    columns).  Multiplication and division are elementwise, as for numpy arrays.
    """

    __slots__ = ("im", "re")
    __array_ufunc__ = None  # make numpy defer to our reflected operators

    def __init__(self, re: Any, im: Any = 0.0) -> None:
        self.re = re
        self.im = im

    def __add__(self, other: Any) -> SymComplex:
        o_re, o_im = _split(other)
        return SymComplex(self.re + o_re, self.im + o_im)

    __radd__ = __add__

    def __sub__(self, other: Any) -> SymComplex:
        o_re, o_im = _split(other)
        return SymComplex(self.re - o_re, self.im - o_im)

    def __rsub__(self, other: Any) -> SymComplex:
        o_re, o_im = _split(other)
        return SymComplex(o_re - self.re, o_im - self.im)

    def __neg__(self) -> SymComplex:
        return SymComplex(-self.re, -self.im)

    def __mul__(self, other: Any) -> SymComplex:
        o_re, o_im = _split(other)
        return SymComplex(
            self.re * o_re - self.im * o_im, self.re * o_im + self.im * o_re
        )

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> SymComplex:
        o_re, o_im = _split(other)
        den = o_re * o_re + o_im * o_im
        return SymComplex(
            (self.re * o_re + self.im * o_im) / den,
            (self.im * o_re - self.re * o_im) / den,
        )

    def __rtruediv__(self, other: Any) -> SymComplex:
        o_re, o_im = _split(other)
        den = self.re * self.re + self.im * self.im
        return SymComplex(
            (o_re * self.re + o_im * self.im) / den,
            (o_im * self.re - o_re * self.im) / den,
        )

    def abs2(self) -> Any:
        """Return the squared magnitude ``re**2 + im**2`` (a real expression)."""
        return self.re * self.re + self.im * self.im

    def __repr__(self) -> str:
        return f"SymComplex(re={self.re!r}, im={self.im!r})"


def is_symbolic(value: Any) -> bool:
    """Return True when ``value`` is a :class:`SymComplex` or a CasADi expression."""
    if isinstance(value, SymComplex):
        return True
    return type(value).__module__.startswith("casadi")


def complex_stiffness(stiffness: Any, loss_factor: Any) -> Any:
    """Return the hysteretic complex stiffness ``k (1 + i eta)``, paper eq (16).

    Works for floats and numpy arrays (returns numpy complex) and for CasADi
    expressions (returns :class:`SymComplex`).
    """
    if is_symbolic(stiffness) or is_symbolic(loss_factor):
        return SymComplex(stiffness, stiffness * loss_factor)
    return np.asarray(stiffness, dtype=float) * (1.0 + 1j * np.asarray(loss_factor))


class Dual:
    """Forward-mode derivative carrier: ``value + eps * deriv`` with ``eps**2 = 0``.

    Run through railtune's plain-arithmetic formulas (the wave engine), it gives
    a result and its exact complex derivative with respect to one holomorphic
    input, e.g. ``d alpha / d k_d`` per frequency, at the cost of about three
    evaluations.  Parts are numpy arrays or numbers.
    """

    __slots__ = ("deriv", "value")
    __array_ufunc__ = None

    def __init__(self, value: Any, deriv: Any = 0.0) -> None:
        self.value = value
        self.deriv = deriv

    @staticmethod
    def _parts(other: Any) -> tuple[Any, Any]:
        if isinstance(other, Dual):
            return other.value, other.deriv
        return other, 0.0

    def __add__(self, other: Any) -> Dual:
        v, d = self._parts(other)
        return Dual(self.value + v, self.deriv + d)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Dual:
        v, d = self._parts(other)
        return Dual(self.value - v, self.deriv - d)

    def __rsub__(self, other: Any) -> Dual:
        v, d = self._parts(other)
        return Dual(v - self.value, d - self.deriv)

    def __neg__(self) -> Dual:
        return Dual(-self.value, -self.deriv)

    def __mul__(self, other: Any) -> Dual:
        v, d = self._parts(other)
        return Dual(self.value * v, self.deriv * v + self.value * d)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Dual:
        v, d = self._parts(other)
        return Dual(self.value / v, (self.deriv * v - self.value * d) / (v * v))

    def __rtruediv__(self, other: Any) -> Dual:
        v, d = self._parts(other)
        return Dual(v / self.value, (d * self.value - v * self.deriv) / (self.value**2))
