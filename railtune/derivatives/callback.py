"""The receptance evaluated by the numpy engine inside CasADi: a callback with an exact Jacobian.

With every damper identical and every support identical, the track's receptance
on a frequency line is a holomorphic function of two complex numbers, the
support stiffness k_t(omega) and the damper stiffness k_d(omega) (eqs 25, 22):
every design variable of the damper reaches the receptance through k_d alone.
So the NLP needs no AD graph of the wave engine's recursion.  The engine runs
on :class:`~railtune.derivatives.jet.Jet` numbers, vectorised over the lines,
and returns alpha and its exact complex derivatives ``alpha' = d alpha / d k``
(:class:`~railtune.derivatives.sensitivity.ReceptanceJets`); a CasADi callback
(:class:`ReceptanceCallback`) hands CasADi alpha and the Jacobian of
(Re alpha, Im alpha) with respect to (Re k, Im k), which is block-diagonal over
the lines and, because alpha is holomorphic, made of the Cauchy-Riemann blocks::

    d(Re alpha, Im alpha) / d(Re k, Im k) = [[Re alpha', -Im alpha'],
                                             [Im alpha',  Re alpha']]

CasADi chains it with its own derivative of the small k_d(z) expression of the
design variables, so gradients and constraint Jacobians are exact.  The
objectives read ``|alpha|^2 = (Re alpha)^2 + (Im alpha)^2``, formed by CasADi
from these outputs (not holomorphic, so never differentiated as a complex
function: ``d|alpha|^2 / d Re k = 2 Re(conj(alpha) alpha')``,
``d|alpha|^2 / d Im k = -2 Im(conj(alpha) alpha')``).

Only the stiffnesses that depend on a variable are callback inputs (in tuning,
k_d; in a calibration of the supports, k_t as well): a constant k_t costs no
derivative.  IPOPT evaluates the objective, the constraints and their
derivatives at the same point one after another, so the jets keep their last
evaluation and the engine runs once per point.

The infinite track uses the fixed number of squarings of its symbolic twin
(:func:`railtune.derivatives.sensitivity.infinite_squarings`), O(log) as before.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import casadi as ca
import numpy as np

from railtune.core.interrupts import raise_if_pending
from railtune.derivatives.sensitivity import ReceptanceJets
from railtune.derivatives.symbolic import damper_rows, support_rows
from railtune.model.track import DAMPER, SLEEPER, Track

__all__ = ["ReceptanceCallback", "callback_receptance"]


def _complex(rows: Any) -> np.ndarray:
    """Return rows (Re, Im) of shape (2, n) as n complex numbers."""
    rows = np.asarray(rows, dtype=float)
    return rows[0] + 1j * rows[1]


def _stiffness(buffer: Any) -> np.ndarray:
    """Return the complex stiffness from the nonzero buffer of its (2, n) rows.

    Column-major: Re k and Im k of each line in turn, which is numpy's view of
    n complex numbers.
    """
    return np.frombuffer(buffer, dtype=np.float64).view(np.complex128).copy()


def _alpha_nonzeros(alpha: np.ndarray) -> np.ndarray:
    """Return alpha (n_frequency, n_response) as the column-major nonzeros of its rows.

    The rows are (2 n_response, n_frequency): Re alpha at the points, then Im
    alpha; column-major, line by line.
    """
    return np.concatenate([alpha.real, alpha.imag], axis=1).ravel()


def _alpha_rows(alpha: np.ndarray) -> np.ndarray:
    """Return alpha (n_frequency, n_response) as (2 n_response, n_frequency): Re rows, Im rows."""
    return np.concatenate([alpha.real, alpha.imag], axis=1).T


def _jacobian_sparsity(n_frequency: int, n_response: int) -> ca.Sparsity:
    """Return the pattern of d vec(alpha rows) / d vec(k rows): one 2m x 2 block per line.

    Output entry (r, l) of the (2m, n) alpha rows is number ``r + 2m l``
    (column-major), input entry (c, l) of the (2, n) stiffness rows ``c + 2 l``.
    """
    m2 = 2 * n_response
    rows = (m2 * (np.arange(2 * n_frequency) // 2))[:, None] + np.arange(m2)
    colind = np.arange(2 * n_frequency + 1) * m2
    return ca.Sparsity(m2 * n_frequency, 2 * n_frequency, colind.tolist(),
                       rows.ravel().tolist())


def _jacobian_nonzeros(deriv: np.ndarray) -> np.ndarray:
    """Return the nonzeros of one seed's Jacobian block in :func:`_jacobian_sparsity` order.

    Per line, the column d/d Re k holds (Re alpha', Im alpha') and the column
    d/d Im k holds (-Im alpha', Re alpha') (alpha is holomorphic in k).
    """
    return np.concatenate([deriv.real, deriv.imag, -deriv.imag, deriv.real], axis=1).ravel()


class ReceptanceCallback(ca.Callback):
    """CasADi function ``(k rows of each seeded kind) -> alpha rows``, numpy inside.

    Inputs: per seeded kind, the (2, n_frequency) rows Re k, Im k (N/m).
    Output: the (2 n_response, n_frequency) rows Re alpha, Im alpha (m/N), the
    layout of :func:`railtune.derivatives.symbolic.mapped_receptance`.  Its
    Jacobian is exact (:class:`_ReceptanceJacobian`); second derivatives are
    not provided (IPOPT runs with a quasi-Newton Hessian).

    The Python object must outlive every CasADi function that calls it.
    """

    def __init__(self, name: str, jets: ReceptanceJets) -> None:
        ca.Callback.__init__(self)
        self.jets = jets
        self._sparsity = _jacobian_sparsity(jets.n_frequency, jets.response_x.size)
        self._jacobian: _ReceptanceJacobian | None = None
        self.construct(name, {})

    def get_n_in(self) -> int:
        """One input per seeded stiffness."""
        return len(self.jets.seeded)

    def get_n_out(self) -> int:
        """One output, the alpha rows."""
        return 1

    def get_name_in(self, i: int) -> str:
        """``k_t`` for the support's stiffness, ``k_d`` for the damper's."""
        return {SLEEPER: "k_t", DAMPER: "k_d"}[self.jets.seeded[i]]

    def get_name_out(self, i: int) -> str:
        """``alpha``."""
        return "alpha"

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        """Dense (2, n_frequency)."""
        return ca.Sparsity.dense(2, self.jets.n_frequency)

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        """Dense (2 n_response, n_frequency)."""
        return ca.Sparsity.dense(2 * self.jets.response_x.size, self.jets.n_frequency)

    def has_eval_buffer(self) -> bool:
        """Return True: evaluate on CasADi's buffers (no DM conversions)."""
        return True

    def eval_buffer(self, arg: tuple, res: tuple) -> int:
        """Write the alpha rows at the given stiffness rows into ``res``.

        After a Ctrl-C in the solve it raises KeyboardInterrupt at once, on every
        call (:func:`railtune.core.interrupts.raise_if_pending`), whatever IPOPT
        makes of the first.
        """
        raise_if_pending()
        alpha, _ = self.jets.evaluate([_stiffness(a) for a in arg])
        if res[0] is not None:  # None: CasADi does not want the output
            np.frombuffer(res[0], dtype=np.float64)[:] = _alpha_nonzeros(alpha)
        return 0

    def has_jac_sparsity(self, oind: int, iind: int) -> bool:
        """Return True: the pattern is block-diagonal over the lines."""
        return True

    def get_jac_sparsity(self, oind: int, iind: int, symmetric: bool) -> ca.Sparsity:
        """Return the block-diagonal pattern (:func:`_jacobian_sparsity`)."""
        return self._sparsity

    def has_jacobian(self) -> bool:
        """Return True: the Jacobian is exact, from the jets."""
        return True

    def get_jacobian(self, name: str, inames: Sequence[str], onames: Sequence[str],
                     opts: Mapping[str, Any]) -> ca.Function:
        """Return the Jacobian callback (kept alive by this object)."""
        jacobian = _ReceptanceJacobian(name, self, inames, onames, opts)
        self._jacobian = jacobian
        return jacobian


class _ReceptanceJacobian(ca.Callback):
    """The Jacobian of :class:`ReceptanceCallback`: one block per seeded stiffness.

    Inputs: the callback's inputs, then its (unused) output; outputs
    ``d vec(alpha rows) / d vec(k rows)`` per seeded kind.
    """

    def __init__(self, name: str, parent: ReceptanceCallback, inames: Sequence[str],
                 onames: Sequence[str], opts: Mapping[str, Any]) -> None:
        ca.Callback.__init__(self)
        self._parent = parent
        self._inames, self._onames = list(inames), list(onames)
        self.construct(name, opts)

    def get_n_in(self) -> int:
        """Return the number of the parent's inputs and outputs."""
        return len(self._inames)

    def get_n_out(self) -> int:
        """One block per seeded stiffness."""
        return len(self._onames)

    def get_name_in(self, i: int) -> str:
        """CasADi's names."""
        return self._inames[i]

    def get_name_out(self, i: int) -> str:
        """CasADi's names."""
        return self._onames[i]

    def get_sparsity_in(self, i: int) -> ca.Sparsity:
        """Return the parent's input sparsity; the nominal output is not read (empty)."""
        parent = self._parent
        if i < parent.n_in():
            return parent.sparsity_in(i)
        return ca.Sparsity(*parent.size_out(0))

    def get_sparsity_out(self, i: int) -> ca.Sparsity:
        """Return the block-diagonal pattern."""
        return self._parent._sparsity

    def has_eval_buffer(self) -> bool:
        """Return True: evaluate on CasADi's buffers (no DM conversions)."""
        return True

    def eval_buffer(self, arg: tuple, res: tuple) -> int:
        """Write each seeded stiffness's Jacobian block (its nonzeros) into ``res``."""
        raise_if_pending()
        parent = self._parent
        _, deriv = parent.jets.evaluate([_stiffness(a) for a in arg[:parent.n_in()]])
        for out, d in zip(res, deriv, strict=True):
            if out is not None:  # None: CasADi does not want this block
                np.frombuffer(out, dtype=np.float64)[:] = _jacobian_nonzeros(d)
        return 0


def callback_receptance(track: Track, frequency: np.ndarray, force_x: float,
                        response_x: Sequence[float], values: dict[str, Any]
                        ) -> tuple[Any, ReceptanceCallback | None]:
    """Return the receptance as a numpy-evaluated CasADi callback of the stiffnesses.

    The same quantity as :func:`railtune.derivatives.symbolic.symbolic_receptance`:
    ``values`` names the support and damper parameters that replace the
    track's (CasADi symbols or expressions); k_t and k_d are CasADi
    expressions of them (:func:`~railtune.derivatives.symbolic.support_rows`,
    :func:`~railtune.derivatives.symbolic.damper_rows`), and the receptance is
    :class:`ReceptanceCallback` of those that are not constant.

    Returns
    -------
    alpha : casadi.MX or casadi.DM, shape (2 n_response, n_frequency)
        Re alpha at the response points, then Im alpha, m/N.
    callback : ReceptanceCallback or None
        The callback in ``alpha``, which the caller must keep alive while it
        uses ``alpha`` (None when nothing is symbolic: ``alpha`` is numeric).
    """
    frequency = np.asarray(frequency, dtype=float).reshape(-1)
    rows = {SLEEPER: support_rows(track, frequency, values)}
    if track.damper is not None:
        rows[DAMPER] = damper_rows(track, frequency, values)
    fixed = {k: _complex(r) for k, r in rows.items() if isinstance(r, ca.DM)}
    seeded = [k for k in rows if k not in fixed]
    jets = ReceptanceJets(track, frequency, force_x, np.atleast_1d(response_x), fixed, seeded)
    if not seeded:
        alpha, _ = jets.evaluate([])
        return ca.DM(_alpha_rows(alpha)), None
    callback = ReceptanceCallback("alpha", jets)
    return callback(*[rows[k] for k in seeded]), callback
