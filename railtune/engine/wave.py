"""The O(N) wave engine for the receptance of the truncated track.

Paper eqs (33)-(36) write the response of an infinite free rail carrying point
springs (the supports, k_t, and the dampers, k_d) as a dense (2N-1)^2 linear
system per frequency.  Because the free rail's Green's function is a sum of two
exponentials, ``alpha_f(x) = sum_b a_b exp(-i k_b |x|)`` (see
:mod:`railtune.model.rail`), the same equations can be solved as a wave problem: in
every gap between springs the displacement is the sum of two right-going and two
left-going wave amplitudes ``u_b``, ``v_b``, a spring radiates ``a_b f`` into
both directions, and a point force does the same.

The solution sweeps *reflection matrices* in from both far ends, ``v = r u`` on
the right of the force and ``u = l v`` on its left.  Crossing a spring of
stiffness kappa (with ``e = 1^T (I + r)``, ``c = (I + r) a``)::

    zeta = kappa / (1 + kappa e.a)        r <- r - zeta c e^T

and moving a distance L multiplies entry ``r_bc`` by ``p_b p_c`` with
``p_b = exp(-i k_b L)``, ``|p_b| <= 1``: no growing exponential is ever formed,
so the recursion is stable at every frequency, above the Timoshenko cut-on too.
The force then gives a 2x2 system for the outgoing waves, and the waves are
marched out to the response points (``f = -zeta e.u``, ``u <- u + a f``).
The cost is O(N + n_response) per frequency, vectorised over frequencies.

Every operation is plain ``+ - * /``, so :func:`wave_receptance` runs unchanged
on numpy complex arrays and on CasADi :class:`~railtune.core.complexmath.SymComplex`
stiffnesses (the symbolic twin, :mod:`railtune.derivatives.symbolic`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from railtune.engine import scattering
from railtune.engine.freewaves import FreeWaves

__all__ = ["LINES_PER_RUN", "line_chunks", "wave_receptance"]

LINES_PER_RUN = 2048
"""The most frequency lines one run of the numeric engine carries (numbers or jets).

A run holds a few complex numbers per line, spring event and response point
(more on jets); lines are independent, so runs of at most this many lines give
the same numbers as one run and bound what a run holds however fine the grid.
A run this long is still dominated by its arithmetic, not by numpy's per-call
overhead.
"""


def line_chunks(n_lines: int, size: int | None = None) -> list[slice]:
    """Return consecutive slices of at most ``size`` of ``n_lines`` lines (one for none).

    ``size`` defaults to :data:`LINES_PER_RUN` (read at the call).
    """
    size = max(int(LINES_PER_RUN if size is None else size), 1)
    return [slice(i, min(i + size, n_lines)) for i in range(0, max(n_lines, 1), size)]

_RESPONSE = -1  # event kind of a response point (a spring of zero stiffness)

# (spacing, sleeper_kind, damper_kind or None[, infinite]): see wave_receptance's ``cell``;
# ``infinite`` is True or a number of squarings.
Cell = tuple[float, int, int | None] | tuple[float, int, int | None, bool | int]


class _Propagators:
    """Cache of ``p_1^2, p_1 p_2, p_2^2, p_1, p_2`` per distinct gap length."""

    def __init__(self, waves: FreeWaves) -> None:
        self._k = waves.k
        self._cache: dict[float, tuple] = {}

    def __call__(self, length: float) -> tuple:
        key = round(length, 12)
        hit = self._cache.get(key)
        if hit is None:
            if key == 0.0:
                hit = (1.0, 1.0, 1.0, 1.0, 1.0)
            else:
                p = np.exp(-1j * self._k * length)
                p1, p2 = p[:, 0], p[:, 1]
                hit = (p1 * p1, p1 * p2, p2 * p2, p1, p2)
            self._cache[key] = hit
        return hit


def _side_events(
    spring_x: np.ndarray,
    spring_kind: np.ndarray,
    response_x: np.ndarray,
    force_x: float,
    right: bool,
    half_offset: int,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return distances, kinds and source indices of the events on one side.

    A spring exactly at the force point is split into two halves, one on each
    side (kind ``k + half_offset``): two half springs at one point are exactly
    the spring, and it keeps a symmetric track's two sides identical, so that
    one sweep serves both.  Response points exactly at the force point are not
    events (they read W(x0)).
    """
    sign = 1.0 if right else -1.0
    offset = sign * (spring_x - force_x)
    at_force = np.abs(offset) <= 1e-12 * max(1.0, abs(force_x))
    s_sel = (offset > 0) | at_force
    r_sel = sign * (response_x - force_x) > 0
    dist = np.concatenate([np.where(at_force, 0.0, offset)[s_sel],
                           sign * (response_x[r_sel] - force_x)])
    spring_kinds = np.where(at_force, spring_kind + half_offset, spring_kind)[s_sel]
    kinds = np.concatenate(
        [spring_kinds, np.full(int(r_sel.sum()), _RESPONSE, dtype=int)]
    )
    index = np.concatenate([np.flatnonzero(s_sel), np.flatnonzero(r_sel)])
    order = np.lexsort((kinds, dist))  # by distance; springs before responses
    return dist[order], kinds[order], index[order]


def _sweep(dist, kinds, stiffness, a1, a2, prop, n_keep, start=None):
    """Sweep the reflection matrix from the far end of one side to the force.

    ``start`` is ``(r, distance)``: the reflection of everything beyond the
    events (the periodic tail) and where it applies; None for free rail.
    Returns the reflection at the force point and, for the ``n_keep`` events
    nearest the force, the stored ``(e1, e2, zeta)`` needed to march outwards.
    """
    r11 = r12 = r21 = r22 = 0.0
    stored: list = [None] * n_keep
    n = len(dist)
    if start is not None:
        (r11, r12, r21, r22), far = start
        inner = dist[n - 1] if n else 0.0
        p11, p12, p22, _, _ = prop(far - inner)
        r11, r12, r21, r22 = r11 * p11, r12 * p12, r21 * p12, r22 * p22
    for j in range(n - 1, -1, -1):
        e1 = 1.0 + r11 + r21
        e2 = 1.0 + r12 + r22
        kind = kinds[j]
        zeta = None
        if kind != _RESPONSE:
            kappa = stiffness[kind]
            c1 = a1 + r11 * a1 + r12 * a2
            c2 = a2 + r21 * a1 + r22 * a2
            zeta = kappa / (1.0 + kappa * (e1 * a1 + e2 * a2))
            z1 = zeta * c1
            z2 = zeta * c2
            r11 = r11 - z1 * e1
            r12 = r12 - z1 * e2
            r21 = r21 - z2 * e1
            r22 = r22 - z2 * e2
        if j < n_keep:
            stored[j] = (e1, e2, zeta)
        inner = dist[j - 1] if j > 0 else 0.0
        p11, p12, p22, _, _ = prop(dist[j] - inner)
        r11 = r11 * p11
        r12 = r12 * p12
        r21 = r21 * p12
        r22 = r22 * p22
    return (r11, r12, r21, r22), stored


def _periodic_tail(dist, kinds, cell, stiffness, a1, a2, prop):
    """Split off the periodic far part of one side and compose it by star powers.

    Between its end sleepers the truncated track repeats one bay; beyond the
    last response point of a side, its bays are composed in O(log m) Redheffer
    star products (:mod:`railtune.engine.scattering`) instead of being swept one by one.
    The repeating cell is taken mirror-symmetric, half a sleeper at each end
    (two half springs at one point are exactly one spring), so squaring it is
    cheap.  Returns the number of events left to sweep and the ``start`` for
    :func:`_sweep` (None when there is no tail worth composing).
    """
    if cell is None:
        return len(dist), None
    spacing, sleeper_kind, damper_kind, *rest = cell
    infinite = rest[0] if rest else False  # True, or a number of squarings (symbolic use)
    tol = 1e-9 * spacing
    responses = dist[kinds == _RESPONSE]
    sleepers = dist[kinds == sleeper_kind]
    reach = responses.max() if responses.size else 0.0
    candidates = sleepers[sleepers > reach + tol]
    if candidates.size < 4:
        return len(dist), None
    cut = candidates[0]
    bays = round((sleepers.max() - cut) / spacing)
    _, _, _, p1, p2 = prop(spacing / 2)
    damper = stiffness[damper_kind] if damper_kind is not None else None
    bay = scattering.symmetric_bay(stiffness[sleeper_kind], damper, a1, a2, p1, p2)
    half_sleeper = scattering.spring(0.5 * stiffness[sleeper_kind], a1, a2)
    if infinite:  # the periodic track goes on for ever: the limit of the star powers
        squarings = 40 if infinite is True else int(infinite)
        far = scattering.symmetric_limit_reflection(bay, squarings)
    else:
        far = scattering.symmetric_power_reflection(bay, bays, half_sleeper.rl)
    n_near = int(np.searchsorted(dist, cut - tol))
    return n_near, (scattering.reflect_through(half_sleeper, far), cut)


def _march(dist, kinds, stored, u1, u2, a1, a2, prop, out):
    """March outgoing waves from the force to the stored events, filling ``out``."""
    previous = 0.0
    for j, (e1, e2, zeta) in enumerate(stored):
        _, _, _, p1, p2 = prop(dist[j] - previous)
        previous = dist[j]
        u1 = u1 * p1
        u2 = u2 * p2
        w = e1 * u1 + e2 * u2
        if kinds[j] == _RESPONSE:
            out.append((j, w))
        else:
            f = -zeta * w
            u1 = u1 + a1 * f
            u2 = u2 + a2 * f


def wave_receptance(
    waves: Any,
    spring_x: np.ndarray,
    spring_kind: np.ndarray,
    stiffness: Sequence[Any],
    force_x: float,
    response_x: np.ndarray,
    cell: Cell | None = None,
) -> list:
    """Return the receptance of a free rail carrying point springs.

    Parameters
    ----------
    waves : FreeWaves
        The free rail's waves at the frequencies of interest (n_frequency), or
        an object with ``a1``, ``a2`` and ``propagators(length)`` returning
        ``(p1^2, p1 p2, p2^2, p1, p2)`` (the symbolic per-frequency twin).
    spring_x : ndarray of float, shape (n_spring,)
        Spring positions along the rail, m.
    spring_kind : ndarray of int, shape (n_spring,)
        Index into ``stiffness`` of each spring.
    stiffness : sequence
        Dynamic stiffness per kind, N/m: complex arrays of shape (n_frequency,)
        or :class:`~railtune.core.complexmath.SymComplex` columns.
    force_x : float
        Position of the unit force, m.
    response_x : ndarray of float, shape (n_response,)
        Response positions, m.
    cell : (spacing, sleeper_kind, damper_kind or None[, infinite]), optional
        Declares the springs a regular track: sleepers every ``spacing`` m
        (kind ``sleeper_kind``) with a damper of kind ``damper_kind`` at each
        mid-bay.  Beyond the response points its bays are then composed by star
        powers, O(log N) instead of O(N).  With ``infinite`` true the track
        repeats for ever beyond the last given sleeper on each side (the
        springs need only cover the response points and a few bays more).
        None sweeps every spring.

    Returns
    -------
    list
        One receptance per response point, m/N, each of the same type as the
        stiffnesses (complex array of shape (n_frequency,) or SymComplex).
    """
    spring_x = np.asarray(spring_x, dtype=float)
    spring_kind = np.asarray(spring_kind, dtype=int)
    response_x = np.asarray(response_x, dtype=float).reshape(-1)
    if not hasattr(waves, "propagators"):  # numeric FreeWaves
        a1, a2 = waves.a[:, 0], waves.a[:, 1]
        prop = _Propagators(waves)
    else:  # symbolic waves (railtune.derivatives.symbolic): amplitudes and propagators as inputs
        a1, a2, prop = waves.a1, waves.a2, waves.propagators
    stiffness = list(stiffness) + [0.5 * k for k in stiffness]  # halves for the force point
    half_offset = len(stiffness) // 2
    # Per side: event distances, kinds, source indices, reflection at the force, stored events.
    sides: dict[bool, tuple[np.ndarray, np.ndarray, np.ndarray, scattering.Mat, list]] = {}
    for right in (True, False):
        dist, kinds, index = _side_events(spring_x, spring_kind, response_x, force_x, right,
                                          half_offset)
        responses = np.flatnonzero(kinds == _RESPONSE)
        n_keep = int(responses[-1]) + 1 if responses.size else 0
        mirror = sides.get(True)
        if (not right and mirror is not None and n_keep == 0 and not mirror[4]
                and len(dist) == len(mirror[0]) and np.array_equal(kinds, mirror[1])
                and np.allclose(dist, mirror[0], rtol=0, atol=1e-12 * max(1.0, abs(force_x)))):
            sides[right] = (dist, kinds, index, mirror[3], [])  # symmetric: same reflection
            continue
        n_near, start = _periodic_tail(dist, kinds, cell, stiffness, a1, a2, prop)
        refl, stored = _sweep(dist[:n_near], kinds[:n_near], stiffness, a1, a2, prop, n_keep,
                              start)
        sides[right] = (dist, kinds, index, refl, stored)

    (r11, r12, r21, r22) = sides[True][3]
    (l11, l12, l21, l22) = sides[False][3]
    # Outgoing waves at the force: (I - l r) u+ = (I + l) a, v+ = r u+.
    m11 = 1.0 - (l11 * r11 + l12 * r21)
    m12 = -(l11 * r12 + l12 * r22)
    m21 = -(l21 * r11 + l22 * r21)
    m22 = 1.0 - (l21 * r12 + l22 * r22)
    b1 = a1 + l11 * a1 + l12 * a2
    b2 = a2 + l21 * a1 + l22 * a2
    det = m11 * m22 - m12 * m21
    u1 = (m22 * b1 - m12 * b2) / det
    u2 = (m11 * b2 - m21 * b1) / det
    v1 = r11 * u1 + r12 * u2
    v2 = r21 * u1 + r22 * u2
    at_force = u1 + u2 + v1 + v2

    result: list = [at_force] * response_x.size
    for right, (w1, w2) in ((True, (u1, u2)), (False, (v1 + a1, v2 + a2))):
        dist, kinds, index, _, stored = sides[right]
        found: list = []
        _march(dist, kinds, stored, w1, w2, a1, a2, prop, found)
        for j, w in found:
            result[index[j]] = w
    return result
