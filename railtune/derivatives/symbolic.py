"""CasADi twin of the track model: k_t, k_d and the receptance as expressions.

The expressions are built by the very functions the numpy engine uses (the
support's and the dampers' ``stiffness_expression`` and
:func:`railtune.engine.wave.wave_receptance`), fed with
:class:`~railtune.core.complexmath.SymComplex` operands instead of numpy arrays, so
the numeric and symbolic models cannot drift apart.

What is symbolic: any of the support parameters (``pad_stiffness``,
``pad_loss_factor``, ``sleeper_mass``, ``ballast_stiffness``,
``ballast_loss_factor``) and the damper's parameters (its ``parameter_names``).  What is precomputed
numerically: everything that depends only on the rail and the geometry, i.e.
the free rail's wavenumbers and amplitudes and the wave propagators between
springs.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import casadi as ca
import numpy as np

from railtune.core.complexmath import SymComplex
from railtune.core.errors import RailtuneError
from railtune.derivatives.sensitivity import infinite_squarings
from railtune.engine.freewaves import FreeWaves
from railtune.engine.wave import wave_receptance
from railtune.model.dampers import Damper
from railtune.model.support import Support
from railtune.model.track import DynamicStiffness, Track

__all__ = [
    "damper_rows",
    "damper_stiffness_function",
    "mapped_receptance",
    "receptance_function",
    "stiffness_rows",
    "support_rows",
    "support_stiffness_function",
    "symbolic_receptance",
]

SUPPORT_PARAMETERS = Support.parameters


def _omega(frequency: np.ndarray) -> SymComplex:
    omega = 2 * np.pi * np.asarray(frequency, dtype=float).reshape(-1, 1)
    return SymComplex(ca.DM(omega), ca.DM.zeros(omega.shape[0], 1))


def _symbols(free: Sequence[str], allowed: Sequence[str], kind=ca.SX) -> tuple[Any, dict]:
    unknown = [name for name in free if name not in allowed]
    if unknown:
        raise RailtuneError(
            f"cannot make {unknown} symbolic: allowed names are {list(allowed)}"
        )
    p = kind.sym("p", len(free))
    return p, {name: p[i] for i, name in enumerate(free)}


def _support_expression(support: Support, omega: SymComplex, sym: dict) -> SymComplex:
    own = {name: value for name, value in sym.items() if name in SUPPORT_PARAMETERS}
    return SymComplex(0.0) + support.stiffness_expression(omega, own)


def _damper_expression(damper: DynamicStiffness, omega: SymComplex, sym: dict) -> SymComplex:
    return SymComplex(0.0) + damper.stiffness_expression(omega, sym)


def _function(name: str, p: Any, value: SymComplex) -> ca.Function:
    kind = type(p)
    re = value.re if isinstance(value.re, kind) else kind(value.re)
    im = value.im if isinstance(value.im, kind) else kind(value.im)
    return ca.Function(name, [p], [re, im], ["p"], ["re", "im"])


def support_stiffness_function(
    support: Support, frequency: np.ndarray, free: Sequence[str]
) -> ca.Function:
    """Return a CasADi function ``p -> (Re k_t, Im k_t)`` (N/m) at ``frequency``.

    Parameters
    ----------
    support : Support
        Values of the parameters that are not free.
    frequency : array_like
        Frequencies, Hz, shape (n,).
    free : sequence of str
        Support parameter names that make up ``p``, in order.
    """
    p, sym = _symbols(free, SUPPORT_PARAMETERS)
    return _function("k_t", p, _support_expression(support, _omega(frequency), sym))


def damper_stiffness_function(damper: Damper, frequency: np.ndarray, free: Sequence[str]
                              ) -> ca.Function:
    """Return a CasADi function ``p -> (Re k_d, Im k_d)`` (N/m) at ``frequency``."""
    p, sym = _symbols(free, damper.parameter_names)
    return _function("k_d", p, _damper_expression(damper, _omega(frequency), sym))


def receptance_function(
    track: Track,
    frequency: np.ndarray,
    force_x: float,
    response_x: Sequence[float],
    free: Sequence[str],
) -> ca.Function:
    """Return a CasADi function ``p -> (Re alpha, Im alpha)`` of the track.

    Parameters
    ----------
    track : Track
        The track; the values of non-free parameters are taken from it.
    frequency : array_like
        Frequencies, Hz, shape (n_frequency,).
    force_x : float
        Force position, m.
    response_x : sequence of float
        Response positions, m (n_response).
    free : sequence of str
        Names of the symbolic parameters (support and damper names), in order.

    Returns
    -------
    casadi.Function
        Outputs ``re`` and ``im`` of shape (n_frequency, n_response), m/N, the
        same receptance as :meth:`Track.receptance` (paper eq 36).
    """
    frequency = np.asarray(frequency, dtype=float).reshape(-1)
    # a Damper's parameters may be free; a relaxation mix (a DynamicStiffness only) has none
    damper_names = track.damper.parameter_names if isinstance(track.damper, Damper) else ()
    allowed = SUPPORT_PARAMETERS + damper_names
    p, sym = _symbols(free, allowed, ca.MX)
    out = symbolic_receptance(track, frequency, force_x, response_x, sym)
    n = np.atleast_1d(response_x).size
    return _function("alpha", p, SymComplex(out[:n, :].T, out[n:, :].T))


class _WaveInputs:
    """Free-rail amplitudes and propagators as CasADi inputs of a per-frequency function.

    Passed to :func:`railtune.engine.wave.wave_receptance` in place of numeric
    :class:`~railtune.engine.freewaves.FreeWaves`: every distinct gap length it asks for gets
    a pair of symbolic propagators, so one small function serves all frequencies
    and is evaluated with ``map`` on numeric data.
    """

    def __init__(self) -> None:
        self.a1 = SymComplex(ca.SX.sym("a1_re"), ca.SX.sym("a1_im"))
        self.a2 = SymComplex(ca.SX.sym("a2_re"), ca.SX.sym("a2_im"))
        self.lengths: dict[float, tuple] = {}

    def propagators(self, length: float) -> tuple:
        key = round(length, 12)
        if key == 0.0:
            return (1.0, 1.0, 1.0, 1.0, 1.0)
        if key not in self.lengths:
            i = len(self.lengths)
            p1 = SymComplex(ca.SX.sym(f"p1_re_{i}"), ca.SX.sym(f"p1_im_{i}"))
            p2 = SymComplex(ca.SX.sym(f"p2_re_{i}"), ca.SX.sym(f"p2_im_{i}"))
            self.lengths[key] = (p1 * p1, p1 * p2, p2 * p2, p1, p2)
        return self.lengths[key]

    def symbols(self) -> ca.SX:
        parts = [self.a1.re, self.a1.im, self.a2.re, self.a2.im]
        for *_, p1, p2 in self.lengths.values():
            parts += [p1.re, p1.im, p2.re, p2.im]
        return ca.vertcat(*parts)

    def data(self, waves: FreeWaves) -> np.ndarray:
        cols = [waves.a[:, 0].real, waves.a[:, 0].imag, waves.a[:, 1].real, waves.a[:, 1].imag]
        for length in self.lengths:
            p = waves.propagator(length)
            cols += [p[:, 0].real, p[:, 0].imag, p[:, 1].real, p[:, 1].imag]
        return np.array(cols)


def _row_omega(frequency: np.ndarray) -> SymComplex:
    return SymComplex(ca.DM(2 * np.pi * np.asarray(frequency, dtype=float).reshape(1, -1)), 0.0)


def support_rows(track: Track, frequency: np.ndarray, values: dict[str, Any]) -> Any:
    """Return the (2, n_frequency) rows Re k_t, Im k_t of the support, N/m (eq 25).

    The support parameters named in ``values`` (CasADi symbols or expressions)
    replace the track's; a ``DM`` (numeric) where none is named.
    """
    kt = _support_expression(track.support, _row_omega(frequency), values)
    return ca.vertcat(kt.re, kt.im)


def damper_rows(track: Track, frequency: np.ndarray, values: dict[str, Any]) -> Any:
    """Return the (2, n_frequency) rows Re k_d, Im k_d of the damper, N/m (eq 22).

    The damper parameters named in ``values`` replace the track's; zeros for a
    bare track; a ``DM`` (numeric) where none is named.
    """
    if track.damper is None:
        return ca.DM.zeros(2, np.asarray(frequency).size)
    kd = _damper_expression(track.damper, _row_omega(frequency), values)
    return ca.vertcat(kd.re, kd.im)


def stiffness_rows(track: Track, frequency: np.ndarray, values: dict[str, Any]) -> Any:
    """Return the (4, n_frequency) stiffness input of :func:`mapped_receptance`.

    Rows Re k_t, Im k_t, Re k_d, Im k_d (N/m, eqs 25 and 22): :func:`support_rows`
    over :func:`damper_rows`.
    """
    return ca.vertcat(support_rows(track, frequency, values),
                      damper_rows(track, frequency, values))


def symbolic_receptance(track: Track, frequency: np.ndarray, force_x: float,
                        response_x: Sequence[float], values: dict[str, Any]) -> Any:
    """Return the receptance as the mapped CasADi graph of the wave engine.

    ``values`` names the support and damper parameters that replace the
    track's (CasADi symbols or expressions).  Returns (2 n_response,
    n_frequency): Re alpha at the response points, then Im alpha, m/N
    (:func:`mapped_receptance` fed with :func:`stiffness_rows`).  CasADi
    differentiates the whole graph; the reference for
    :func:`railtune.derivatives.callback.callback_receptance`.
    """
    fmap, data = mapped_receptance(track, frequency, force_x, response_x)
    return fmap(stiffness_rows(track, frequency, values), ca.DM(data))


def mapped_receptance(track: Track, frequency: np.ndarray, force_x: float,
                      response_x: Sequence[float]) -> tuple[ca.Function, np.ndarray]:
    """Return a per-frequency receptance function mapped over ``frequency`` and its data.

    The function ``F(stiffness, data)`` takes ``stiffness`` (4, n_frequency) =
    rows Re k_t, Im k_t, Re k_d, Im k_d (N/m; k_d rows ignored for a bare track)
    and the numeric ``data`` returned here (free-rail amplitudes and propagators,
    precomputed from the rail and geometry), and returns (2 n_response,
    n_frequency): the real parts of alpha at the response points, then the
    imaginary parts, m/N.  The per-frequency expression is the wave engine's own
    code (O(log N) star powers), so it is exact and small (a few thousand
    operations), and CasADi differentiates it.
    """
    frequency = np.asarray(frequency, dtype=float).reshape(-1)
    response = np.array([track.check_position(float(x), "response position")
                         for x in np.atleast_1d(response_x)])
    inputs = _WaveInputs()
    kt = SymComplex(ca.SX.sym("kt_re"), ca.SX.sym("kt_im"))
    kd = SymComplex(ca.SX.sym("kd_re"), ca.SX.sym("kd_im"))
    force_x = track.check_position(float(force_x), "force position")
    points = np.append(response, force_x)
    x, kind, _ = track.springs(frequency[:1], (points.min(), points.max()))
    stiffness = [kt, kd] if track.damper is not None else [kt]
    cell = track.cell
    if track.infinite:
        cell = (*cell[:3], infinite_squarings(track, frequency))
    cols = wave_receptance(inputs, x, kind, stiffness, force_x, response, cell)
    cols = [SymComplex(0.0) + c for c in cols]
    out = ca.vertcat(*[ca.SX(c.re) for c in cols], *[ca.SX(c.im) for c in cols])
    one = ca.Function("alpha_f", [ca.vertcat(kt.re, kt.im, kd.re, kd.im), inputs.symbols()],
                      [out], ["stiffness", "data"], ["alpha"])
    data = inputs.data(track.rail.free_waves(frequency))
    return one.map(frequency.size), data
