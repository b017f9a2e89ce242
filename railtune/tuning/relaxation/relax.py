"""Convex relaxation of damper tuning: the NLP's initial guess.

The physical tuning problem (k1, k2, ... of a one- or two-mass damper) is
non-convex.  Its relaxation works on the damper's dynamic stiffness instead:

1. **Modal grid.**  Any chain of masses and springs hanging from the rail has,
   undamped, the dynamic stiffness ``k_d = sum_r m_r kappa_r(omega)``: a sum of
   single-mass absorbers, one per blocked-rail mode r, with the effective modal
   masses ``m_r`` (summing to the damper's mass).  The relaxation lets ``k_d``
   be *any* non-negative combination of 1 kg absorbers tuned to a log-spaced
   grid of frequencies f_j,

   ``k_d(omega) = sum_j w_j kappa_j(omega)``,
   ``kappa_j = chain_stiffness(omega, (k_j (1 + i eta),), (1,))``,
   ``k_j = (2 pi f_j)^2``,

   linear in the modal masses ``w_j >= 0`` (kg) with their sum in the mass
   budget.  ``eta`` is one loss factor for the whole grid: the strain-energy
   weighted mean modal loss factor of the midpoint damper.

2. **Linearised receptance.**  The receptance is a holomorphic function of k_d
   at every line (all dampers are identical), so about the current ``w``
   ``alpha ~ alpha_0 + (d alpha / d k_d) (k_d(w) - k_d(w_0))``, exactly
   differentiated by :func:`railtune.derivatives.sensitivity.receptance_sensitivity`.  The
   objective on the linearised receptance is convex in ``w``:

   ``peak``
       max |alpha| (second-order cones, complex numbers as 2-vectors): exact
       on the linearised model.
   ``band-average``
       sqrt(mean |alpha|^2), a Euclidean norm: exact on the linearised model.
   ``band-level``
       the logarithm majorised by its tangent,
       ``10 log10 E <= 10 log10 E_0 + 4.343 (E - E_0) / E_0``: an upper bound
       on the linearised level, tight at the current point.
   ``decay-rate``
       ``DR = 4.343 / S`` with the decay length ``S = sum_n dx_n E_n / E_0``
       (EN 15461).  The band energy at the force is convex in ``w``, so it is
       bounded below by its tangent ``L_0(w) <= E_0(w)``; then
       ``S <= sum_n dx_n E_n / L_0`` is a quadratic over a linear function
       (convex), and ``-4.343 / S`` is majorised by its tangent in ``S``.  The
       model minimises this upper bound on ``-DR`` (maximises a lower bound on
       the linearised decay rate), tight at the current point.

   Scenarios combine as the spec says: ``worst`` through an epigraph variable,
   ``mean`` as the mean.  The model is solved by Clarabel (checked DCP).

3. **Trust region.**  A few steps, each re-linearised at the accepted point,
   with ``||w - w_prev||_1 <= radius * mass``.  A step is accepted only if the
   *true* merit (:meth:`TuningSpec.merit`, numpy engine) of the grid damper
   ``sum_j w_j kappa_j`` improves; the radius halves on a rejection or a poor
   prediction and doubles on a good one.  The first linearisation point is the
   midpoint damper's own modal representation, so the relaxation starts where
   the default NLP start is.

4. **Mapping to the physical damper.**  Two sets of candidates, all of them
   passive and inside the variable bounds:

   *cluster candidates*: the weights are grouped around their local maxima and
   the dominant clusters become the blocked-rail natural frequencies (and, for
   free masses, the modal-mass split) of the damper;

   *screened candidates*: every pair of a coarse log grid of natural
   frequencies (with a few mass splits when masses are free, and free loss
   factors at their midpoint and maximum), ranked by the objective of the
   *linearised* receptance about the final grid damper (cheap: no engine run),
   of which the best few are kept.

   Targets are moved into the natural-frequency bounds first, spread until a
   two-mass chain can have them, and turned into stiffnesses by
   :meth:`TwoMassDamper.from_natural_frequencies` (both solutions) or
   ``k1 = m1 (2 pi f)^2``; masses are clipped into their bounds and scaled
   into the budget; free parameters are clipped into their bounds (fixed ones
   stay); free loss factors take their midpoint.  Cluster candidates that are
   then infeasible (a fixed stiffness moved a frequency out of its bounds) are
   repaired: the nearest feasible point in the scaled variables, by a small
   SLSQP problem on the constraints alone.  Every feasible candidate is
   evaluated on the true model (:meth:`TuningSpec.merit`) and the best is
   kept, unless the midpoint damper is better.  If no candidate is feasible,
   the best feasible of the midpoint, the given start (repaired if need be)
   and a grid of the design box is returned, and the ``note`` says so.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from dataclasses import dataclass
from functools import partial
from typing import Any

import cvxpy as cp
import numpy as np
import scipy.linalg
import scipy.optimize

from railtune.analysis.decay import position_weights
from railtune.core.complexmath import complex_stiffness
from railtune.core.errors import RailtuneError
from railtune.derivatives.sensitivity import receptance_sensitivity
from railtune.model.dampers import (
    Mounting,
    OneMassDamper,
    TwoMassDamper,
    chain_matrices,
    chain_stiffness,
)
from railtune.tuning.objectives import band_groups
from railtune.tuning.spec import Scenario, TuningSpec

__all__ = ["RelaxationResult", "relax"]

_DB = 10.0 / math.log(10.0)  # d(10 log10 E) / d(ln E), dB
_EN15461 = 4.343  # the decay-rate constant as EN 15461 and railtune.tuning.objectives write it
_OK = ("optimal", "optimal_inaccurate")


@dataclass(frozen=True)
class RelaxationResult:
    """The convex relaxation's outcome: a feasible damper to start the NLP from.

    Attributes
    ----------
    damper : TwoMassDamper or OneMassDamper
        The mapped physical damper: passive, inside the variable bounds and
        satisfying the spec's constraints.
    objective : float
        ``spec.value(damper)``, in the objective's units (m/N, dB re 1 m/N or
        dB/m).
    status : str
        cvxpy status of the last convex solve (``"optimal"`` when all went well).
    statuses : tuple of str
        cvxpy status of every convex solve, in order.
    solver : str
        The conic solver, ``"CLARABEL"``.
    is_dcp : bool
        True if every convex model was DCP.
    iterations : int
        Trust-region steps (convex solves).
    grid_hz : ndarray, shape (n_grid,)
        Tuning frequencies of the grid absorbers, Hz.
    weights : ndarray, shape (n_grid,)
        Final (accepted) modal masses of the grid absorbers, kg.
    relaxed_objective : float
        Optimal value of the last convex model, in the objective's units and
        sense: the linearised peak or band average (m/N), the majorised
        linearised band level (dB re 1 m/N), or the lower bound on the
        linearised decay rate (dB/m).  An estimate of the grid damper's value
        after the last step, not a bound on the physical problem.
    grid_objective : float
        ``spec.value`` of the final grid damper ``sum_j w_j kappa_j`` (true
        model, objective units).
    midpoint_objective : float
        ``spec.value(spec.midpoint())``, objective units, for comparison.
    seconds : float
        Wall-clock time of :func:`relax`, s.
    note : str
        What was done: steps accepted, which candidate was kept, fallbacks.
    """

    damper: Any
    objective: float
    status: str
    statuses: tuple[str, ...]
    solver: str
    is_dcp: bool
    iterations: int
    grid_hz: np.ndarray
    weights: np.ndarray
    relaxed_objective: float
    grid_objective: float
    midpoint_objective: float
    seconds: float
    note: str


# ------------------------------------------------------------------------- grid damper


@dataclass(frozen=True, kw_only=True)
class _GridDamper:
    """Non-negative combination of 1 kg single-mass absorbers (the relaxed damper).

    Attributes
    ----------
    grid_hz : ndarray
        Absorber tuning frequencies, Hz.
    weights : ndarray
        Modal masses, kg.
    eta : float
        Loss factor of every absorber spring.
    """

    grid_hz: np.ndarray
    weights: np.ndarray
    eta: float

    def stiffness_expression(self, omega: Any, values: dict[str, Any]) -> Any:
        """Return ``sum_j w_j kappa_j(omega)``, N/m (``values`` are not used)."""
        if values:
            raise RailtuneError("the relaxation's grid damper has no named parameters")
        return _absorbers(np.asarray(omega, dtype=float), self.grid_hz, self.eta) @ self.weights

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_d at ``frequency`` (Hz), complex N/m."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float).reshape(-1)
        return self.stiffness_expression(omega, {})


def _absorbers(omega: np.ndarray, grid_hz: np.ndarray, eta: float) -> np.ndarray:
    """Dynamic stiffness (N/m) of 1 kg absorbers tuned to ``grid_hz``, (n_omega, n_grid)."""
    k = complex_stiffness((2 * np.pi * grid_hz) ** 2, eta)[None, :]
    return chain_stiffness(omega[:, None], (k,), (1.0,))


# ------------------------------------------------------------------------- modal view


def _chain(damper) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """Masses, stiffnesses and loss factors of ``damper`` from the rail outwards."""
    if isinstance(damper, OneMassDamper):
        return (damper.m1,), (damper.k1,), (damper.eta1,)
    if damper.mounting is Mounting.M1_ON_RAIL:
        return ((damper.m1, damper.m2), (damper.k1, damper.k2), (damper.eta1, damper.eta2))
    return ((damper.m2, damper.m1), (damper.k2, damper.k1), (damper.eta2, damper.eta1))


def _modes(damper) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Blocked-rail modes of a chain damper: frequencies (Hz), modal masses (kg), loss factors.

    With M-normalised mode shapes phi_r of the clamped chain and the rigid
    influence vector iota = (1, ..., 1), the effective mass of mode r is
    ``(phi_r^T M iota)^2`` (they sum to the total mass) and, undamped,
    ``k_d(omega) = -omega^2 sum_r m_r omega_r^2 / (omega_r^2 - omega^2)``.
    The modal loss factor is the strain-energy weighted mean of the springs'.
    """
    masses, springs, etas = (np.array(v, dtype=float) for v in _chain(damper))
    n = masses.size
    lam, phi = scipy.linalg.eigh(*chain_matrices(masses, springs))
    modal_mass = (phi.T @ (masses * np.ones(n))) ** 2
    stretch = np.diff(np.vstack([np.zeros((1, n)), phi]), axis=0)  # spring i: phi_i - phi_{i-1}
    energy = springs[:, None] * stretch**2
    eta = (etas @ energy) / energy.sum(axis=0)
    return np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), modal_mass, eta


def _on_grid(freqs: np.ndarray, masses: np.ndarray, grid_hz: np.ndarray) -> np.ndarray:
    """Spread each modal mass over its two neighbouring grid points (linear in log f)."""
    w = np.zeros(grid_hz.size)
    lg = np.log(grid_hz)
    for f, m in zip(freqs, masses, strict=True):
        x = float(np.clip(math.log(f), lg[0], lg[-1]))
        j = int(np.clip(np.searchsorted(lg, x) - 1, 0, lg.size - 2))
        t = (x - lg[j]) / (lg[j + 1] - lg[j])
        w[j] += (1 - t) * m
        w[j + 1] += t * m
    return w


# ------------------------------------------------------------------------- the spec's ranges


def _fixed_or_bounds(spec: TuningSpec, name: str) -> tuple[float, float]:
    """(lower, upper) of a free parameter, or (value, value) of a fixed one."""
    for v in spec.variables:
        if v.name == name:
            return v.lower, v.upper
    value = getattr(spec.scenarios[0].case.track.damper, name)
    return value, value


def _mass_names(damper) -> tuple[str, ...]:
    return ("m1",) if isinstance(damper, OneMassDamper) else ("m1", "m2")


def _mass_range(spec: TuningSpec) -> tuple[float, float]:
    """Smallest and largest total damper mass the bounds and budget allow, kg."""
    base = spec.scenarios[0].case.track.damper
    lo = sum(_fixed_or_bounds(spec, m)[0] for m in _mass_names(base))
    hi = sum(_fixed_or_bounds(spec, m)[1] for m in _mass_names(base))
    if spec.constraints.total_mass_max is not None:
        hi = min(hi, spec.constraints.total_mass_max)
    return lo, max(hi, lo)


def _frequency_span(spec: TuningSpec) -> tuple[float, float]:
    """Range of natural frequencies (Hz) the design box and the constraints allow.

    Every natural frequency is monotone in each mass and stiffness, so the box's
    range is spanned by its corners.
    """
    names = spec.names
    values = []
    for corner in itertools.product(*[(v.lower, v.upper) for v in spec.variables]):
        values.extend(spec.damper(dict(zip(names, corner, strict=True))).natural_frequencies())
    lo, hi = min(values), max(values)
    c = spec.constraints
    if c.natural_frequency_low and c.natural_frequency_low[0] is not None:
        lo = max(lo, c.natural_frequency_low[0])
    one_mass = isinstance(spec.scenarios[0].case.track.damper, OneMassDamper)
    top = c.natural_frequency_low if one_mass else c.natural_frequency_high
    if top and top[1] is not None:
        hi = min(hi, top[1])
    return lo, max(hi, lo * 1.01)


def _grid(spec: TuningSpec, count: int, extend: float) -> np.ndarray:
    """Log-spaced tuning frequencies: the band widened by ``extend``, within reach."""
    lo, hi = spec.objective.band
    reach_lo, reach_hi = _frequency_span(spec)
    lo, hi = max(lo / extend, reach_lo), min(hi * extend, reach_hi)
    if not lo < hi:  # the reachable frequencies lie outside the widened band
        lo, hi = reach_lo, reach_hi
    return np.geomspace(lo, hi, count)


# ------------------------------------------------------------------------- convex model


@dataclass(frozen=True)
class _Linearisation:
    """One scenario's receptance, linear in the grid weights: ``alpha = b + A w``.

    ``a`` and ``b`` are scaled by ``1 / scale`` and have rows (line, point),
    lines varying slowest.  ``alpha`` and ``deriv`` are the true receptance
    (m/N) and its derivative by k_d (m/N per N/m) at the linearisation point,
    (n_lines, n_points); ``stiffness`` is k_d there (N/m, per line).
    """

    a: np.ndarray
    b: np.ndarray
    alpha: np.ndarray
    deriv: np.ndarray
    stiffness: np.ndarray
    frequency: np.ndarray
    spacing: float

    def receptance(self, stiffness: np.ndarray) -> np.ndarray:
        """Return the linearised receptance (m/N) for damper stiffness ``stiffness`` (N/m)."""
        return self.alpha + self.deriv * (stiffness - self.stiffness)[:, None]


def _points(spec: TuningSpec, scenario: Scenario) -> np.ndarray:
    case = scenario.case
    if spec.objective.needs_decay_positions:
        return case.force_x + spec.objective.response_distances(case.track.spacing)
    return np.asarray(case.response_x, dtype=float)


def _linearise(spec: TuningSpec, scenario: Scenario, grid: _GridDamper, scale: float
               ) -> _Linearisation:
    case = scenario.case
    f = case.frequency[spec.objective.lines(case.frequency)]
    kappa = _absorbers(2 * np.pi * f, grid.grid_hz, grid.eta)
    track = dataclasses.replace(case.track, damper=grid)
    stiffness = kappa @ grid.weights
    alpha, deriv = receptance_sensitivity(track, f, case.force_x, _points(spec, scenario),
                                          damper_stiffness=stiffness)
    a = (deriv[:, :, None] * kappa[:, None, :]).reshape(-1, grid.weights.size) / scale
    b = alpha.reshape(-1) / scale - a @ grid.weights
    return _Linearisation(a, b, alpha, deriv, stiffness, f, case.track.spacing)


def _complex_rows(lin: _Linearisation, w: cp.Variable) -> tuple[Any, Any]:
    """Real and imaginary parts of the scaled linearised receptance, one row per (line, point)."""
    return np.real(lin.a) @ w + np.real(lin.b), np.imag(lin.a) @ w + np.imag(lin.b)


def _energy_factor(lin: _Linearisation, rows: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Return R, (n_grid + 1, n_grid + 1), with ``||R (w, 1)||^2 = sum weights |b + A w|^2``.

    The rows of ``[A b]`` (real and imaginary parts stacked, scaled by
    sqrt(weights)) are compressed to the triangular factor of their QR
    decomposition (zero-padded when there are fewer rows), so the conic model
    stays small however many lines and points there are.  Entries below 1e-10
    of the largest are rounding noise of the (numerically rank-deficient) factor
    and are set to zero: they would only spoil the conic solver's scaling.
    """
    root = np.sqrt(weights)[:, None]
    block = np.hstack([lin.a[rows], lin.b[rows, None]]) * root
    r = np.linalg.qr(np.vstack([np.real(block), np.imag(block)]), mode="r")
    r[np.abs(r) < 1e-10 * np.max(np.abs(r))] = 0.0
    return np.vstack([r, np.zeros((block.shape[1] - r.shape[0], block.shape[1]))])


def _band_rows(group: np.ndarray, n_points: int) -> np.ndarray:
    """Rows of ``lin.a`` (line-major) of the lines ``group`` at every point."""
    return (group[:, None] * n_points + np.arange(n_points)).reshape(-1)


def _surrogate(spec: TuningSpec, lin: _Linearisation, w: cp.Variable, scale: float,
               offset: float) -> tuple[Any, list]:
    """Return the scenario's convex surrogate of ``(merit - offset)`` and constraints.

    In the scaled receptance units of ``lin`` (``scale`` m/N).  See the module
    docstring for each objective's surrogate.  Bands are vectorised (one cone
    block for all of them) to keep cvxpy's compilation quick.
    """
    kind = spec.objective.kind
    n_lines, n_points = lin.alpha.shape
    if kind == "peak":
        re, im = _complex_rows(lin, w)
        t = cp.Variable()
        return t - offset / scale, [cp.norm(cp.vstack([re, im]), 2, axis=0) <= t]
    if kind == "band-average":
        rows = np.arange(n_lines * n_points)
        r = _energy_factor(lin, rows, np.full(rows.size, 1.0 / rows.size))
        return cp.norm(r[:, :-1] @ w + r[:, -1], 2) - offset / scale, []
    groups = band_groups(lin.frequency, spec.objective.band)
    power = np.abs(lin.alpha / scale) ** 2
    if kind == "band-level":
        # mean_b [L_b0 + 4.343 (E_b / E_b0 - 1)]: rows of band b scaled by 1 / sqrt(E_b0)
        e0 = np.array([np.mean(power[g]) for g in groups])
        r = np.vstack([_energy_factor(lin, _band_rows(g, n_points),
                                      np.full(g.size * n_points, 1.0 / (g.size * n_points * e)))
                       for g, e in zip(groups, e0, strict=True)])
        level0 = float(np.mean(10 * np.log10(e0 * scale**2)))
        return (level0 - _DB + _DB / len(groups) * cp.sum_squares(r[:, :-1] @ w + r[:, -1])
                - offset), []
    # decay-rate: columns are the EN 15461 positions, the first at the force.  Each
    # band is normalised by its current force-point energy E_0 and decay length S_0,
    # so that every cone holds O(1) numbers.
    dx = position_weights(spec.objective.response_distances(lin.spacing))
    energy0 = np.array([np.mean(power[g], axis=0) for g in groups])  # (n_bands, n_points)
    s0 = np.sum(energy0 / energy0[:, :1] * dx, axis=1)  # decay lengths, m
    rate0 = _EN15461 / s0
    r = np.vstack([_energy_factor(lin, _band_rows(g, n_points),
                                  np.tile(dx, g.size) / (g.size * e[0] * s))
                   for g, e, s in zip(groups, energy0, s0, strict=True)])
    numerator = cp.reshape(r[:, :-1] @ w + r[:, -1], (w.size + 1, len(groups)), order="F")
    # |a|^2 >= 2 Re(conj(c) a) - |c|^2 at the force (c the current receptance): a
    # linear lower bound on each band's energy there, here divided by E_0
    slope, const = [], []
    for g, e in zip(groups, energy0, strict=True):
        force = g * n_points
        c = np.conj(lin.alpha[g, 0] / scale)
        slope.append(2 * np.real(c @ lin.a[force]) / (g.size * e[0]))
        const.append(2 * np.real(c @ lin.b[force]) / (g.size * e[0]) - 1)
    tangent = np.array(slope) @ w + np.array(const)
    length = cp.Variable(len(groups))  # S_b / S_0 >= (sum_n dx_n E_n / S_0) / tangent
    cones = cp.SOC(tangent + length, cp.vstack([2 * numerator,
                                                cp.reshape(tangent - length, (1, len(groups)),
                                                           order="F")]), axis=0)
    value = cp.sum(cp.multiply(rate0, length) - 2 * rate0) / len(groups)
    return value - offset, [cones, tangent >= 0.05]


def _model(spec: TuningSpec, lins: list[_Linearisation], w_prev: np.ndarray, radius: float,
           mass: tuple[float, float], scale: float, offset: float) -> tuple[cp.Problem,
                                                                             cp.Variable]:
    """Return the trust-region step's convex model, in ``(merit - offset) / unit``."""
    w = cp.Variable(w_prev.size, nonneg=True)
    constraints = [cp.sum(w) >= mass[0], cp.sum(w) <= mass[1],
                   cp.norm1(w - w_prev) <= radius * mass[1]]
    values = []
    for lin in lins:
        value, extra = _surrogate(spec, lin, w, scale, offset)
        values.append(value)
        constraints += extra
    if len(values) == 1:
        objective = values[0]
    elif spec.aggregate == "mean":
        objective = sum(values) / len(values)
    else:  # worst: epigraph
        t = cp.Variable()
        constraints += [v <= t for v in values]
        objective = t
    return cp.Problem(cp.Minimize(objective), constraints), w


def _unit(spec: TuningSpec, scale: float) -> float:
    """Merit units per model unit: the receptance scale for peak and band average."""
    return scale if spec.objective.kind in ("peak", "band-average") else 1.0


# ------------------------------------------------------------------------- mapping


def _clusters(grid_hz: np.ndarray, w: np.ndarray) -> list[tuple[float, float]]:
    """Group the weights around their local maxima: (frequency Hz, mass kg), heaviest first.

    Every grid point with weight goes to the nearest local maximum of its run of
    non-zero weights; neighbouring maxima (plateaus) merge.  A cluster's
    frequency is the weight-averaged log frequency.
    """
    if w.max() <= 0:
        return []
    active = w > 1e-3 * w.max()
    n = w.size
    peaks = [j for j in range(n) if active[j] and (j == 0 or w[j] >= w[j - 1])
             and (j == n - 1 or w[j] >= w[j + 1])]
    peaks = [j for i, j in enumerate(peaks) if i == 0 or j - peaks[i - 1] > 1]
    run = np.cumsum(np.r_[0, np.diff(active.astype(int)) != 0])  # run label of each point
    members: dict[int, list[int]] = {p: [] for p in peaks}
    for j in np.flatnonzero(active):
        near = [p for p in peaks if run[p] == run[j]]
        members[min(near, key=lambda p: (abs(p - j), -w[p]))].append(int(j))
    out = []
    for idx in members.values():
        m = float(w[idx].sum())
        out.append((float(np.exp(np.sum(w[idx] * np.log(grid_hz[idx])) / m)), m))
    return sorted(out, key=lambda c: -c[1])


def _clip_into(value: float, bounds: tuple[float | None, float | None] | None) -> float:
    if bounds is None:
        return value
    lo, hi = bounds
    if lo is not None:
        value = max(value, lo * (1 + 1e-9))
    if hi is not None:
        value = min(value, hi * (1 - 1e-9))
    return value


def _fit_masses(spec: TuningSpec, masses: dict[str, float]) -> dict[str, float]:
    """Clip masses into their bounds (fixed ones stay) and scale them into the budget."""
    bounds = {m: _fixed_or_bounds(spec, m) for m in masses}
    out = {m: float(np.clip(v, *bounds[m])) for m, v in masses.items()}
    budget = spec.constraints.total_mass_max
    if budget is not None and sum(out.values()) > budget:
        floor = sum(bounds[m][0] for m in out)
        share = (budget * (1 - 1e-9) - floor) / (sum(out.values()) - floor)
        out = {m: bounds[m][0] + (v - bounds[m][0]) * share for m, v in out.items()}
    return out


def _min_ratio(ma: float, mb: float) -> float:
    """Smallest f_high / f_low of a chain rail - ka - ma - kb - mb (equal roots)."""
    mu = 1 + mb / ma
    x = (2 * mu - 1) + math.sqrt((2 * mu - 1) ** 2 - 1)
    return math.sqrt(x)


def _target_pairs(spec: TuningSpec, f_low: float, f_high: float, ma: float, mb: float
                  ) -> list[tuple[float, float]]:
    """Realisable (f_low, f_high) near the targets and inside the frequency bounds."""
    c = spec.constraints
    lo_b, hi_b = c.natural_frequency_low, c.natural_frequency_high
    f_low, f_high = _clip_into(f_low, lo_b), _clip_into(f_high, hi_b)
    ratio = _min_ratio(ma, mb) * 1.001
    if f_high / f_low >= ratio:
        return [(f_low, f_high)]
    g = math.sqrt(f_low * f_high)
    options = [(g / math.sqrt(ratio), g * math.sqrt(ratio)), (f_low, f_low * ratio),
               (f_high / ratio, f_high)]
    return [(a, b) for a, b in options
            if _clip_into(a, lo_b) == a and _clip_into(b, hi_b) == b][:1]


def _loss_factors(spec: TuningSpec, damper) -> dict[str, float]:
    """Return the damper's loss factors, free ones at their midpoint."""
    free = {v.name: v for v in spec.variables}
    names = ("eta1",) if isinstance(damper, OneMassDamper) else ("eta1", "eta2")
    return {n: free[n].midpoint if n in free else getattr(damper, n) for n in names}


def _project(spec: TuningSpec, damper):
    """Return the spec's damper with the free parameters of ``damper`` clipped."""
    return spec.damper({v.name: float(np.clip(getattr(damper, v.name), v.lower, v.upper))
                        for v in spec.variables})


def _mass_options(spec: TuningSpec, total: float, midpoint, splits: tuple[float, ...]
                  ) -> list[dict[str, float]]:
    """Damper masses to try: fixed ones, or ``total`` split as ``splits`` (m1 share)."""
    base = spec.scenarios[0].case.track.damper
    names = _mass_names(base)
    if not any(v.name in names for v in spec.variables):
        return [{n: getattr(base, n) for n in names}]
    if len(names) == 1:
        options = [{"m1": total}, {"m1": midpoint.m1}]
    else:
        options = [{"m1": total * r, "m2": total * (1 - r)} for r in splits]
        options.append({"m1": midpoint.m1, "m2": midpoint.m2})
    return [_fit_masses(spec, m) for m in options]


def _eta_options(spec: TuningSpec) -> list[dict[str, float]]:
    """Loss factors to try: the spec's, free ones at their midpoint and at their maximum."""
    base = spec.scenarios[0].case.track.damper
    mid = _loss_factors(spec, base)
    free = [v for v in spec.variables if v.name in mid]
    if not free:
        return [mid]
    return [mid, {**mid, **{v.name: v.upper for v in free}}]


def _build(spec: TuningSpec, targets: tuple[float, ...], masses: dict[str, float],
           etas: dict[str, float]) -> list:
    """Dampers with blocked-rail natural frequencies ``targets`` (Hz), projected on the box.

    The targets are first moved into the natural-frequency bounds (and, for a
    two-mass damper, spread until the chain can have them); the stiffnesses
    then follow from the masses.
    """
    base = spec.scenarios[0].case.track.damper
    if isinstance(base, OneMassDamper):
        f = _clip_into(targets[0], spec.constraints.natural_frequency_low)
        return [_project(spec, OneMassDamper(k1=masses["m1"] * (2 * math.pi * f) ** 2,
                                             **masses, **etas))]
    ma, mb = _chain(dataclasses.replace(base, **masses))[0]
    out = []
    for f_low, f_high in _target_pairs(spec, targets[0], targets[-1], ma, mb):
        try:
            dampers = TwoMassDamper.from_natural_frequencies(
                f_low=f_low, f_high=f_high, **masses, **etas, mounting=base.mounting)
        except RailtuneError:
            continue
        out += [_project(spec, d) for d in dampers]
    return out


def _cluster_candidates(spec: TuningSpec, clusters, total: float, midpoint) -> list:
    """Dampers whose modes sit at the dominant clusters of the relaxed weights.

    A two-mass damper takes each pair of the three heaviest clusters as
    (f_low, f_high); with free masses the splits whose modal masses best match
    the clusters' are kept.  A single cluster is paired with the midpoint's
    other mode, or split in two around it.
    """
    base = spec.scenarios[0].case.track.damper
    etas = _loss_factors(spec, base)
    if isinstance(base, OneMassDamper):
        return [d for f, _ in clusters[:3]
                for masses in _mass_options(spec, total, midpoint, ())
                for d in _build(spec, (f,), masses, etas)]
    pairs = []
    for a, b in itertools.combinations(clusters[:3], 2):
        (f_low, m_low), (f_high, m_high) = sorted([a, b])
        pairs.append((f_low, f_high, m_low / (m_low + m_high)))
    if len(clusters) == 1:
        f = clusters[0][0]
        low, high = midpoint.natural_frequencies()
        pairs += [(f / 1.5, f * 1.5, 0.5), (min(f, low), max(f, high), 0.5)]
    free_mass = any(v.name in ("m1", "m2") for v in spec.variables)
    out = []
    for f_low, f_high, low_share in pairs:
        scored = []
        for masses in _mass_options(spec, total, midpoint, (0.2, 0.35, 0.5, 0.65, 0.8)):
            for d in _build(spec, (f_low, f_high), masses, etas):
                modal = _modes(d)[1]
                scored.append((abs(modal[0] / modal.sum() - low_share), d))
        scored.sort(key=lambda s: s[0])
        out += [d for _, d in (scored[:2] if free_mass else scored)]
    return out


def _screen_candidates(spec: TuningSpec, grid_hz: np.ndarray, total: float, midpoint
                       ) -> list:
    """Dampers with modes on a coarse frequency grid: every pair, masses and loss factors."""
    base = spec.scenarios[0].case.track.damper
    free_mass = any(v.name in ("m1", "m2") for v in spec.variables)
    freqs = np.geomspace(grid_hz[0], grid_hz[-1], 16 if free_mass else 24)
    if isinstance(base, OneMassDamper):
        targets = [(f,) for f in np.geomspace(grid_hz[0], grid_hz[-1], grid_hz.size)]
    else:
        targets = list(itertools.combinations(freqs, 2))
    return [d for masses in _mass_options(spec, total, midpoint, (0.25, 0.5, 0.75))
            for etas in _eta_options(spec) for t in targets
            for d in _build(spec, t, masses, etas)]


def _aggregate(spec: TuningSpec, values: list[float]) -> float:
    """Return the merit from per-scenario values, as :meth:`TuningSpec.merit` does."""
    if spec.aggregate == "mean":
        value = float(np.mean(values))
    else:
        value = float(min(values) if spec.objective.maximise else max(values))
    return -value if spec.objective.maximise else value


def _linear_merit(spec: TuningSpec, lins: list[_Linearisation], damper) -> float:
    """Return the merit of ``damper`` on the linearised receptances (a cheap estimate)."""
    values = [spec.objective.evaluate(lin.frequency,
                                      lin.receptance(damper.dynamic_stiffness(lin.frequency)),
                                      lin.spacing) for lin in lins]
    return _aggregate(spec, values)


def _key(spec: TuningSpec, damper) -> tuple[float, ...]:
    return tuple(round(math.log(getattr(damper, v.name)) if v.log else getattr(damper, v.name),
                       7) for v in spec.variables)


def _distinct_feasible(spec: TuningSpec, dampers: list) -> list:
    seen, out = set(), []
    for d in dampers:
        key = _key(spec, d)
        if key not in seen and spec.feasible(d):
            seen.add(key)
            out.append(d)
    return out


def _repair(spec: TuningSpec, damper):
    """Return the feasible damper nearest ``damper`` in the scaled variables, or None.

    A small SLSQP problem on the constraint margins only (natural frequencies
    and mass: no receptance is evaluated).
    """
    if spec.feasible(damper):
        return damper
    z0 = spec.scaled(damper)
    if spec.constraints.margins(damper).size == 0:
        return None
    result = scipy.optimize.minimize(
        lambda z: float(np.sum((z - z0) ** 2)), z0, jac=lambda z: 2 * (z - z0),
        method="SLSQP", bounds=[(0.0, 1.0)] * z0.size,
        constraints=[{"type": "ineq",
                      "fun": lambda z: spec.constraints.margins(
                          spec.damper_from_scaled(z)) - 1e-7}],
        options={"maxiter": 200, "ftol": 1e-12})
    repaired = spec.damper_from_scaled(result.x)
    return repaired if spec.feasible(repaired) else None


def _box_points(spec: TuningSpec, levels: int) -> list:
    """Dampers on a grid of ``levels`` per scaled variable (at most ~100 points)."""
    n = len(spec.variables)
    while levels > 2 and levels**n > 100:
        levels -= 1
    z = (np.arange(levels) + 0.5) / levels
    return [spec.damper_from_scaled(np.array(p)) for p in itertools.product(z, repeat=n)]


# ------------------------------------------------------------------------- entry point


def relax(spec: TuningSpec, *, grid_points: int = 40, extend: float = 1.25, steps: int = 5,
          radius: float = 1.0, screened: int = 6) -> RelaxationResult:
    """Return a feasible damper from the convex relaxation of ``spec``.

    Parameters
    ----------
    spec : TuningSpec
        The tuning problem (not modified).
    grid_points : int
        Number of absorber tuning frequencies, log-spaced over the objective
        band widened by ``extend`` and cut to the natural frequencies the
        design box and constraints allow.
    extend : float
        Factor by which the grid reaches below and above the band.
    steps : int
        Largest number of trust-region steps (convex solves).
    radius : float
        Initial trust-region radius: ``||w - w_prev||_1 <= radius * mass``.
    screened : int
        Number of dampers from the linearised screen of a coarse (f_low,
        f_high) grid that are evaluated on the true model, besides the
        cluster candidates and the midpoint.

    Returns
    -------
    RelaxationResult
        The mapped damper, its objective, the convex solves' status and the
        grid weights; see the module docstring for the method.

    Raises
    ------
    RailtuneError
        If no feasible damper is found among the mapped (and repaired)
        candidates, the midpoint, the given start and a grid of the design box.
    """
    start = time.perf_counter()
    sign = -1.0 if spec.objective.maximise else 1.0
    midpoint = _project(spec, spec.midpoint())
    freqs, masses, etas = _modes(midpoint)
    eta = float(np.sum(masses * etas) / np.sum(masses))
    grid_hz = _grid(spec, grid_points, extend)
    mass = _mass_range(spec)
    w = _on_grid(freqs, masses, grid_hz)
    w *= float(np.clip(w.sum(), *mass)) / w.sum()
    current = _GridDamper(grid_hz=grid_hz, weights=w, eta=eta)
    merit = spec.merit(current)
    alpha = spec.scenario_receptance(spec.scenarios[0], current)[1]
    scale = float(np.sqrt(np.mean(np.abs(alpha) ** 2)))
    unit = _unit(spec, scale)

    status, statuses, is_dcp, iterations, accepted = "not solved", [], True, 0, 0
    relaxed = merit
    lins = [_linearise(spec, s, current, scale) for s in spec.scenarios]
    for _ in range(steps):
        problem, variable = _model(spec, lins, w, radius, mass, scale, merit)
        dcp = problem.is_dcp()
        is_dcp = is_dcp and dcp
        if not dcp:
            status = "not DCP"
            break
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.SolverError as exc:
            status = f"solver error: {exc}"
            break
        iterations += 1
        status = problem.status
        statuses.append(status)
        if status not in _OK:
            break
        predicted = merit + float(problem.value) * unit
        relaxed = predicted
        trial_w = np.maximum(np.asarray(variable.value, dtype=float), 0.0)
        trial_w *= float(np.clip(trial_w.sum(), *mass)) / max(trial_w.sum(), 1e-300)
        trial = dataclasses.replace(current, weights=trial_w)
        trial_merit = spec.merit(trial)
        gain, promised = merit - trial_merit, merit - predicted
        if gain > 0:
            rho = gain / promised if promised > 0 else 1.0
            current, w, merit, accepted = trial, trial_w, trial_merit, accepted + 1
            lins = [_linearise(spec, s, current, scale) for s in spec.scenarios]
            radius = min(radius * 2 if rho > 0.75 else radius / 2 if rho < 0.25 else radius,
                         2.0)
        else:
            radius /= 2
        if promised <= 1e-4 * abs(merit) or radius < 1e-3:
            break

    # map to the physical damper: cluster candidates and the best of a linearised
    # screen (about the final grid damper), checked on the true model
    total = float(w.sum())
    raw = _cluster_candidates(spec, _clusters(grid_hz, w), total, midpoint)
    mapped = _distinct_feasible(spec, raw)
    repaired = 0
    if not mapped:  # move the cluster candidates into the constraints, the nearest way
        mapped = _distinct_feasible(spec, [d for d in map(partial(_repair, spec), raw[:4])
                                           if d is not None])
        repaired = len(mapped)
    screen = _distinct_feasible(spec, _screen_candidates(spec, grid_hz, total, midpoint))
    screen.sort(key=lambda d: _linear_merit(spec, lins, d))
    known = {_key(spec, d) for d in mapped}
    screen = [d for d in screen if _key(spec, d) not in known][:screened]
    scored = sorted([(spec.merit(d), i < len(mapped), d)
                     for i, d in enumerate(mapped + screen)], key=lambda c: c[0])
    notes = [f"{accepted} of {iterations} trust-region steps accepted, grid damper "
             f"{sign * merit:.6g} {spec.objective.units}",
             f"{len(mapped)} cluster and {len(screen)} screened candidates feasible"
             + (f" ({repaired} cluster candidates repaired into the constraints)"
                if repaired else "")]
    mid_ok = spec.feasible(midpoint)
    mid_merit = spec.merit(midpoint)
    if scored:
        best_merit, from_cluster, best = scored[0]
        if mid_ok and mid_merit < best_merit:
            notes.append(f"the midpoint ({sign * mid_merit:.6g}) beats the best candidate "
                         f"({sign * best_merit:.6g}): kept the midpoint")
            best_merit, best = mid_merit, midpoint
        else:
            notes.append(f"kept the best {'cluster' if from_cluster else 'screened'} "
                         f"candidate (midpoint {sign * mid_merit:.6g}"
                         f"{'' if mid_ok else ', infeasible'})")
    else:
        starts = [midpoint, _project(spec, spec.given())]
        fallback = sorted((spec.merit(d), i, d) for i, d in enumerate(_distinct_feasible(
            spec, [*starts, *[d for d in map(partial(_repair, spec), starts) if d is not None],
                   *_box_points(spec, 5)])))
        if not fallback:
            raise RailtuneError(
                "the relaxation found no damper inside the design bounds that meets the "
                "constraints; check [constraints] against the [damper] ranges")
        best_merit, _, best = fallback[0]
        notes.append("fallback: no mapped candidate was feasible; kept the best feasible of "
                     "the midpoint, the given start (as they are and repaired into the "
                     "constraints) and a grid of the design box")
    return RelaxationResult(
        damper=best, objective=sign * best_merit, status=status, statuses=tuple(statuses),
        solver="CLARABEL", is_dcp=is_dcp, iterations=iterations, grid_hz=grid_hz, weights=w,
        relaxed_objective=sign * relaxed, grid_objective=sign * merit,
        midpoint_objective=sign * mid_merit, seconds=time.perf_counter() - start,
        note="; ".join(notes))
