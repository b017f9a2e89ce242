"""The convex model of one trust-region step: each objective's surrogate, solved by Clarabel."""

from __future__ import annotations

import math
from types import MappingProxyType
from typing import Any

import cvxpy as cp
import numpy as np

from railtune.analysis.decay import position_weights
from railtune.tuning.objectives import band_groups
from railtune.tuning.relaxation.linearise import Linearisation
from railtune.tuning.spec import TuningSpec
from railtune.tuning.status import Status

_DB = 10.0 / math.log(10.0)  # d(10 log10 E) / d(ln E), dB
_EN15461 = 4.343  # the decay-rate constant as EN 15461 and railtune.tuning.objectives write it

STATUS_MAP = MappingProxyType({
    cp.OPTIMAL: Status.OPTIMAL,
    cp.OPTIMAL_INACCURATE: Status.OPTIMAL_INACCURATE,
    cp.INFEASIBLE: Status.INFEASIBLE,
    cp.INFEASIBLE_INACCURATE: Status.INFEASIBLE,
    cp.UNBOUNDED: Status.FAILED,
    cp.UNBOUNDED_INACCURATE: Status.FAILED,
    cp.USER_LIMIT: Status.ITERATION_LIMIT,
})
"""cvxpy problem statuses mapped to railtune's; anything else is FAILED."""


def complex_rows(lin: Linearisation, w: cp.Variable) -> tuple[Any, Any]:
    """Real and imaginary parts of the scaled linearised receptance, one row per (line, point)."""
    return np.real(lin.a) @ w + np.real(lin.b), np.imag(lin.a) @ w + np.imag(lin.b)


def energy_factor(lin: Linearisation, rows: np.ndarray, weights: np.ndarray) -> np.ndarray:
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


def band_rows(group: np.ndarray, n_points: int) -> np.ndarray:
    """Rows of ``lin.a`` (line-major) of the lines ``group`` at every point."""
    return (group[:, None] * n_points + np.arange(n_points)).reshape(-1)


def surrogate(spec: TuningSpec, lin: Linearisation, w: cp.Variable, scale: float,
               offset: float) -> tuple[Any, list]:
    """Return the scenario's convex surrogate of ``(merit - offset)`` and constraints.

    In the scaled receptance units of ``lin`` (``scale`` m/N).  See the module
    docstring for each objective's surrogate.  Bands are vectorised (one cone
    block for all of them) to keep cvxpy's compilation quick.
    """
    kind = spec.objective.kind
    n_lines, n_points = lin.alpha.shape
    if kind == "peak":
        re, im = complex_rows(lin, w)
        t = cp.Variable()
        return t - offset / scale, [cp.norm(cp.vstack([re, im]), 2, axis=0) <= t]
    if kind == "band-average":
        rows = np.arange(n_lines * n_points)
        r = energy_factor(lin, rows, np.full(rows.size, 1.0 / rows.size))
        return cp.norm(r[:, :-1] @ w + r[:, -1], 2) - offset / scale, []
    groups = band_groups(lin.frequency, spec.objective.band)
    power = np.abs(lin.alpha / scale) ** 2
    if kind == "band-level":
        # mean_b [L_b0 + 4.343 (E_b / E_b0 - 1)]: rows of band b scaled by 1 / sqrt(E_b0)
        e0 = np.array([np.mean(power[g]) for g in groups])
        r = np.vstack([energy_factor(lin, band_rows(g, n_points),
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
    r = np.vstack([energy_factor(lin, band_rows(g, n_points),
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


def step_model(spec: TuningSpec, lins: list[Linearisation], w_prev: np.ndarray, radius: float,
           mass: tuple[float, float], scale: float, offset: float) -> tuple[cp.Problem,
                                                                             cp.Variable]:
    """Return the trust-region step's convex model, in ``(merit - offset) / unit``."""
    w = cp.Variable(w_prev.size, nonneg=True)
    constraints = [cp.sum(w) >= mass[0], cp.sum(w) <= mass[1],
                   cp.norm1(w - w_prev) <= radius * mass[1]]
    values = []
    for lin in lins:
        value, extra = surrogate(spec, lin, w, scale, offset)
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


def merit_unit(spec: TuningSpec, scale: float) -> float:
    """Merit units per model unit: the receptance scale for peak and band average."""
    return scale if spec.objective.kind in ("peak", "band-average") else 1.0
