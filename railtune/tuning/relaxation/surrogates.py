"""The objectives' convex surrogates on the linearised receptance, for the relaxation.

Each trust-region step of the relaxation minimises, per scenario, a convex model of
``(merit - offset) / unit`` in the grid weights ``w`` (kg), built from the scenario's
:class:`~railtune.tuning.relaxation.linearise.Linearisation` ``alpha / scale = b + A w``.
A :class:`Surrogate` gives that model and its unit; surrogates are registered by
objective kind in :data:`SURROGATES`.  An objective without one is not relaxed: a solve
that would start from the relaxation starts from the midpoint of the design box
(:func:`railtune.tuning.solve.solve` says so in the result).
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, TypeVar

import cvxpy as cp
import numpy as np

from railtune.analysis.decay import EN15461_CONSTANT, decay_length, position_weights
from railtune.core.errors import RailtuneError
from railtune.core.registry import Registry
from railtune.objectives import BandAverage, BandLevel, DecayRate, Noise, Objective, Peak
from railtune.tuning.relaxation.linearise import Linearisation

__all__ = ["SURROGATES", "Surrogate", "surrogate_of"]

_DB = 10.0 / math.log(10.0)  # d(10 log10 E) / d(ln E), dB

_O = TypeVar("_O", bound=Objective)

Model = tuple[cp.Expression, list[cp.Constraint]]
"""A convex model: the expression to minimise and the constraints it needs."""


class Surrogate(ABC):
    """A convex surrogate of one objective kind's merit on the linearised receptance.

    Attributes
    ----------
    line_working_set : bool
        True if the model is a largest-of-many over lines (the peak), which the
        step solves on a growing working set of lines.
    """

    line_working_set: ClassVar[bool] = False

    @abstractmethod
    def model(self, objective: Objective, lin: Linearisation, w: cp.Variable, scale: float,
              offset: float) -> Model:
        """Return the convex surrogate of ``(merit - offset) / unit`` and its constraints.

        Parameters
        ----------
        objective : Objective
            The objective (of the surrogate's kind).
        lin : Linearisation
            One scenario's receptance, linear in the grid weights, scaled by ``1 / scale``.
        w : cvxpy.Variable
            Grid weights (modal masses), kg.
        scale : float
            Receptance scale of ``lin``, m/N.
        offset : float
            Merit subtracted (the current merit), so that the model's numbers are small.
        """

    def unit(self, scale: float) -> float:
        """Merit units per unit of :meth:`model` for the receptance scale ``scale`` (m/N)."""
        return 1.0


def _as(objective: Objective, cls: type[_O]) -> _O:
    """Return ``objective`` as ``cls``: a surrogate models its own kind only."""
    if not isinstance(objective, cls):
        raise RailtuneError(f"the {cls.kind!r} surrogate models a {cls.__name__} objective, "
                            f"not {objective!r}")
    return objective


class PeakCones(Surrogate):
    """The peak: ``t - offset / scale`` with ``|alpha_i| / scale <= t`` (second-order cones).

    Complex numbers as 2-vectors; exact on the linearised model.
    """

    line_working_set: ClassVar[bool] = True

    def model(self, objective: Objective, lin: Linearisation, w: cp.Variable, scale: float,
              offset: float) -> Model:
        """Return ``t - offset / scale`` and the cones ``|alpha_i| / scale <= t``."""
        _as(objective, Peak)
        re, im = lin.parts(w)
        t = cp.Variable()
        return t - offset / scale, [cp.norm(cp.vstack([re, im]), 2, axis=0) <= t]

    def unit(self, scale: float) -> float:
        """Return ``scale``: the model is in units of the receptance scale, m/N."""
        return scale


class RootMeanSquare(Surrogate):
    """The band average: the Euclidean norm of the linearised receptances, exact."""

    def model(self, objective: Objective, lin: Linearisation, w: cp.Variable, scale: float,
              offset: float) -> Model:
        """Return ``sqrt(mean |alpha|^2) / scale - offset / scale``."""
        _as(objective, BandAverage)
        n_lines, n_points = lin.alpha.shape
        rows = np.arange(n_lines * n_points)
        r = lin.energy_factor(rows, np.full(rows.size, 1.0 / rows.size))
        return cp.norm(r[:, :-1] @ w + r[:, -1], 2) - offset / scale, []

    def unit(self, scale: float) -> float:
        """Return ``scale``: the model is in units of the receptance scale, m/N."""
        return scale


class LevelTangent(Surrogate):
    """The band level, each logarithm majorised by its tangent.

    ``10 log10 E <= 10 log10 E_0 + 4.343 (E - E_0) / E_0``: an upper bound on
    the linearised level, tight at the current point.
    """

    def model(self, objective: Objective, lin: Linearisation, w: cp.Variable, scale: float,
              offset: float) -> Model:
        """Return ``mean_b [L_b0 + 4.343 (E_b / E_b0 - 1)] - offset``, dB."""
        level = _as(objective, BandLevel)
        n_points = lin.alpha.shape[1]
        groups = level.groups(lin.frequency)
        power = np.abs(lin.alpha / scale) ** 2
        # the rows of band b scaled by 1 / sqrt(E_b0): the tangent is one sum of squares,
        # whose bands' factors combine into one (a model the size of one band)
        e0 = np.array([np.mean(power[g]) for g in groups])
        factors = [lin.energy_factor(lin.rows_at(g),
                                     np.full(g.size * n_points, 1.0 / (g.size * n_points * e)))
                   for g, e in zip(groups, e0, strict=True)]
        r = lin.summed_factor(factors)
        level0 = float(np.mean(10 * np.log10(e0 * scale**2)))
        return (level0 - _DB + _DB / len(groups) * cp.sum_squares(r[:, :-1] @ w + r[:, -1])
                - offset), []


class DecayTangent(Surrogate):
    """The decay rate: a tangent upper bound on ``-DR``, tight at the current point.

    The band energy at the force is convex in the weights, so it is bounded
    below by its tangent ``L_0(w) <= E_0(w)``; then ``S <= sum_n dx_n E_n /
    L_0`` is a quadratic over a linear function (convex), and ``-4.343 / S`` is
    majorised by its tangent in ``S``.  The model minimises this upper bound on
    ``-DR`` (maximises a lower bound on the linearised decay rate).
    """

    def model(self, objective: Objective, lin: Linearisation, w: cp.Variable, scale: float,
              offset: float) -> Model:
        """Return the tangent upper bound on ``-mean_b DR_b`` minus ``offset``, dB/m."""
        decay = _as(objective, DecayRate)
        n_points = lin.alpha.shape[1]
        groups = decay.groups(lin.frequency)
        power = np.abs(lin.alpha / scale) ** 2
        # each band normalised by its current force-point energy E_0 and decay length
        # S_0, so that every cone holds O(1) numbers
        dx = position_weights(decay.response_distances(lin.spacing))
        energy0 = np.array([np.mean(power[g], axis=0) for g in groups])  # (n_bands, n_points)
        s0 = decay_length(energy0, dx)  # m
        rate0 = EN15461_CONSTANT / s0
        r = np.vstack([lin.energy_factor(lin.rows_at(g), np.tile(dx, g.size) / (g.size * e[0] * s))
                       for g, e, s in zip(groups, energy0, s0, strict=True)])
        numerator = cp.reshape(r[:, :-1] @ w + r[:, -1], (w.size + 1, len(groups)), order="F")
        # |a|^2 >= 2 Re(conj(c) a) - |c|^2 at the force (c the current receptance): a
        # linear lower bound on each band's energy there, here divided by E_0
        slope, const = [], []
        for g, e in zip(groups, energy0, strict=True):
            force = g * n_points
            c = np.conj(lin.alpha[g, 0] / scale)
            slope.append(2 * np.real(c @ lin.a_rows(force)) / (g.size * e[0]))
            const.append(2 * np.real(c @ lin.b[force]) / (g.size * e[0]) - 1)
        tangent = np.array(slope) @ w + np.array(const)
        length = cp.Variable(len(groups))  # S_b / S_0 >= (sum_n dx_n E_n / S_0) / tangent
        cones = cp.SOC(tangent + length,
                       cp.vstack([2 * numerator,
                                  cp.reshape(tangent - length, (1, len(groups)), order="F")]),
                       axis=0)
        if decay.band_mean == "arithmetic":
            value = cp.sum(cp.multiply(rate0, length) - 2 * rate0) / len(groups)
        else:  # -4.343 / mean S majorised by its tangent in mean S (S_b = S_0b length_b)
            rate_h = EN15461_CONSTANT / float(np.mean(s0))
            value = rate_h * (s0 @ length) / float(np.sum(s0)) - 2 * rate_h
        return value - offset, [cones, tangent >= 0.05]


class NoiseTangent(Surrogate):
    """The rolling noise: ``L0 + 4.343 (T(w) / T0 - 1)``, the tangent of ``10 lg T``, dB(A).

    ``T(w) = sum_i a_i (C_i S_i0 / (4.343 E_0i,0)) sum_n Delta x_n E_ni(w)``,
    ``a_i = 10^(A_i/10)``: the rail's A-weighted sound power with each band's
    contact sum ``S_i`` and force-point energy ``E_0i`` frozen at the current
    point (the radiated power grows with the rail's mean-square vibration summed
    along it); with the sleepers plus ``sum_i a_i c_s,i mean_l omega^2 |T|^2
    sum_j |alpha_j(w)|^2 / |alpha_r0 + alpha_w + alpha_c|^2`` (the contact
    frozen), with the wheel plus its constant: exact at the current point and a
    convex quadratic in the weights.
    """

    def model(self, objective: Objective, lin: Linearisation, w: cp.Variable, scale: float,
              offset: float) -> Model:
        """Return ``L0 + 4.343 (T(w) / T0 - 1) - offset``, dB(A)."""
        from railtune.analysis.noise.model import W_REF, source_band_powers

        noise_objective = _as(objective, Noise)
        noise = lin.noise
        if noise is None:
            raise RailtuneError("the noise objective's surrogate needs the scenario's noise "
                                "constants")
        n_points = lin.alpha.shape[1]
        n_decay = noise_objective.n_decay
        power = np.abs(lin.alpha / scale) ** 2  # (n_lines, n_points)
        dx = position_weights(noise_objective.response_distances(lin.spacing))
        rates = noise_objective.band_rates(power, lin.spacing, noise)  # ratios: any scale
        sleepers = noise_objective.sleepers
        energy = np.sum(np.abs(lin.alpha[:, n_decay:]) ** 2, axis=1) if sleepers else None
        powers = source_band_powers(noise, lin.alpha[:, 0], rates, energy)
        a = 10 ** (noise.a_weighting_db / 10)
        factors = []
        for i, (lo, hi) in enumerate(noise.band_slices):
            lines = np.arange(lo, hi)
            rows = (lines[:, None] * n_points + np.arange(n_decay)).reshape(-1)
            # W_i(w) ~ W_i (sum_n dx_n E_n(w)) / (sum_n dx_n E_n(w0)): per-row weights
            row_w = (np.tile(dx, lines.size)
                     / (lines.size * float(dx @ power[lines, :n_decay].mean(axis=0))))
            factors.append(np.sqrt(a[i] * powers["rail"][i])
                           * lin.energy_factor(rows, row_w))
            if sleepers:
                assert noise.sleeper_transfer is not None
                assert noise.sleeper_coefficient is not None
                contact = lin.alpha[lines, 0] + noise.wheel_contact_receptance[lines]
                per_line = (a[i] * noise.sleeper_coefficient[i] * noise.line_weight[lines]
                            * noise.sleeper_transfer[lines] / np.abs(contact) ** 2 * scale**2)
                supports = np.arange(n_decay, n_points)
                rows = (lines[:, None] * n_points + supports).reshape(-1)
                factors.append(lin.energy_factor(rows, np.repeat(per_line, supports.size)))
        wheel = float(a @ np.asarray(powers["wheel"])) if "wheel" in powers else 0.0
        total0 = float(sum(a @ np.asarray(p) for p in powers.values()))
        level0 = 10 * math.log10(total0 / W_REF)  # L_WA at the current point
        r = lin.summed_factor(factors) / np.sqrt(total0)
        quadratic = cp.sum_squares(r[:, :-1] @ w + r[:, -1])
        return level0 - _DB + _DB * (quadratic + wheel / total0) - offset, []


SURROGATES: Registry[Surrogate] = Registry("convex surrogate", {
    "peak": PeakCones(),
    "band-average": RootMeanSquare(),
    "band-level": LevelTangent(),
    "decay-rate": DecayTangent(),
    "noise": NoiseTangent(),
})
"""The convex surrogates by objective kind; a kind not here is not relaxed."""


def surrogate_of(objective: Objective) -> Surrogate | None:
    """Return the convex surrogate of ``objective``'s kind, or None if it has none."""
    return SURROGATES.get(objective.kind)
