"""Forward-mode derivatives with several seeds at once: the :class:`Jet` number.

A jet carries a value and its derivatives with respect to a few holomorphic
inputs, ``value + sum_s deriv[s] * eps_s`` with ``eps_s eps_t = 0``.  Run
through railtune's plain-arithmetic formulas (the wave engine), it gives the
receptance and its exact complex derivatives ``d alpha / d k_d`` (and
``d alpha / d k_t``) per frequency line, vectorised over the lines.

It is :class:`~railtune.core.complexmath.Dual` with the derivatives stacked
on a leading axis, so that a second seed costs one array axis instead of a
second pass, and with the arithmetic kept to the fewest array operations
(a product with a number that carries no derivative scales both parts, one
operation each, instead of forming ``value * 0``): the engine's cost is then
about three plain evaluations, which is what lets the NLP evaluate the track
with numpy at every IPOPT iteration.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["Jet"]


class Jet:
    """A value and its derivatives with respect to several seeds: ``v + sum_s d_s eps_s``.

    Parameters
    ----------
    value : ndarray or number
        The value, shape ``S`` (e.g. one complex number per frequency line).
    deriv : ndarray
        The derivatives, shape ``(n_seed, *S)`` (broadcastable): ``deriv[s]``
        is the derivative with respect to seed ``s``; for one seed, shape ``S``
        (numpy's broadcasting of a leading axis of one costs more than the
        arithmetic on a few hundred lines).

    Notes
    -----
    Supports ``+``, ``-``, ``*``, ``/`` and unary ``-`` with other jets (of the
    same seeds) and with numbers and numpy arrays that carry no derivative.
    The rules are those of the dual numbers (``eps_s eps_t = 0``); the
    quotient is written ``q = a / b``, ``dq = (da - q db) / b``.
    """

    __slots__ = ("deriv", "value")
    __array_ufunc__ = None  # make numpy defer to our reflected operators

    def __init__(self, value: Any, deriv: Any) -> None:
        self.value = value
        self.deriv = deriv

    def __add__(self, other: Any) -> Jet:
        if type(other) is Jet:
            return Jet(self.value + other.value, self.deriv + other.deriv)
        return Jet(self.value + other, self.deriv)

    __radd__ = __add__

    def __sub__(self, other: Any) -> Jet:
        if type(other) is Jet:
            return Jet(self.value - other.value, self.deriv - other.deriv)
        return Jet(self.value - other, self.deriv)

    def __rsub__(self, other: Any) -> Jet:
        return Jet(other - self.value, -self.deriv)

    def __neg__(self) -> Jet:
        return Jet(-self.value, -self.deriv)

    def __mul__(self, other: Any) -> Jet:
        if type(other) is Jet:
            return Jet(self.value * other.value,
                       self.value * other.deriv + self.deriv * other.value)
        return Jet(self.value * other, self.deriv * other)

    __rmul__ = __mul__

    def __truediv__(self, other: Any) -> Jet:
        if type(other) is Jet:
            q = self.value / other.value
            return Jet(q, (self.deriv - q * other.deriv) / other.value)
        return Jet(self.value / other, self.deriv / other)

    def __rtruediv__(self, other: Any) -> Jet:
        q = other / self.value
        return Jet(q, self.deriv * (-q / self.value))

    def __repr__(self) -> str:
        return f"Jet(value={self.value!r}, deriv={self.deriv!r})"

    @staticmethod
    def seeded(value: np.ndarray, seed: int, n_seed: int) -> Jet:
        """Return ``value`` as a jet with unit derivative for seed ``seed`` of ``n_seed``."""
        value = np.asarray(value)
        if n_seed == 1:
            return Jet(value, np.ones_like(value))
        deriv = np.zeros((n_seed, *value.shape), dtype=value.dtype)
        deriv[seed] = 1.0
        return Jet(value, deriv)
