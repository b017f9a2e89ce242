"""The tuning NLP: CasADi expressions of k_d and the track receptance, solved by IPOPT.

What is symbolic and what is precomputed
----------------------------------------
Only damper parameters are design variables, so everything that depends on the
rail, the supports and the geometry is computed once per scenario, numerically:
the free rail's wave amplitudes and propagators (:class:`~railtune.engine.freewaves.FreeWaves`)
and the support stiffness k_t(omega) (eq 25) on the objective's lines.  The
damper stiffness k_d(omega) (eqs 22, 25) is a CasADi expression of the design
variables, and the receptance is the wave engine's own per-frequency expression
(:func:`railtune.derivatives.symbolic.mapped_receptance`: exact, O(log N) star products of
the periodic bays), mapped over the lines.  CasADi differentiates it all
(gradients and constraint Jacobians exact); IPOPT's Hessian is its
limited-memory quasi-Newton approximation, which avoids second derivatives of
the large mapped expression.

Scaling
-------
IPOPT sees each variable as z in [0, 1] (log for masses and stiffnesses) and
objectives normalised by their value at the start: the peak through an epigraph
``|alpha_i|^2 / ref^2 <= tau`` (smooth, no max()), band averages as
``mean |alpha|^2 / ref^2``, band levels as ``(L - L_start) / 10 dB`` and the
decay rate as ``-DR / DR_start``.  Several scenarios combine as the worst
(epigraph over scenarios) or the mean.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from railtune.analysis.decay import position_weights
from railtune.derivatives.symbolic import mapped_receptance, stiffness_rows
from railtune.tuning.ipopt import run_ipopt
from railtune.tuning.objectives import Objective, WeightedSum, band_groups
from railtune.tuning.spec import TuningSpec
from railtune.tuning.status import Status

__all__ = ["NlpRun", "TuningNlp", "latin_hypercube"]

@dataclass(frozen=True)
class NlpRun:
    """One IPOPT run: status, final scaled variables, iterations and time."""

    status: Status
    ipopt_status: str
    z: np.ndarray
    iterations: int
    seconds: float


class _Scenario:
    """Symbolic power |alpha|^2 of one scenario on the objective's lines."""

    def __init__(self, spec: TuningSpec, scenario, z: ca.MX, physical: dict) -> None:
        case = scenario.case
        objective = spec.objective
        track = case.track
        idx = objective.lines(case.frequency)
        self.frequency = case.frequency[idx]
        self.spacing = track.spacing
        x0 = case.force_x
        if objective.needs_decay_positions:
            response = x0 + objective.response_distances(track.spacing)
        else:
            response = np.array(case.response_x)
        fmap, data = mapped_receptance(track, self.frequency, x0, response)
        out = fmap(stiffness_rows(track, self.frequency, physical), ca.DM(data))
        n = response.size
        re, im = out[:n, :].T, out[n:, :].T  # (n_lines, n_response)
        self.power = re * re + im * im


def _reported_value(objective: Objective, scen: _Scenario) -> Any:
    """Return the objective in its own units (m/N, dB, dB/m) as an expression."""
    if objective.kind == "peak":
        return ca.sqrt(ca.mmax(scen.power[objective.lines(scen.frequency).tolist(), :]))
    value = _smooth_value(objective, scen)
    return ca.sqrt(value) if objective.kind == "band-average" else value


def _smooth_value(objective: Objective, scen: _Scenario) -> Any:
    """Return the objective as a smooth expression of the scenario's power (not peak)."""
    p = scen.power
    if objective.kind == "band-average":
        return ca.sum1(ca.sum2(p)) / p.numel()
    groups = band_groups(scen.frequency, objective.band)
    if objective.kind == "band-level":
        levels = [10 * ca.log10(ca.sum1(ca.sum2(p[g.tolist(), :])) / (g.size * p.shape[1]))
                  for g in groups]
        return sum(levels) / len(levels)
    weights = ca.DM(position_weights(objective.response_distances(scen.spacing)))
    rates = []
    for g in groups:
        energy = ca.sum1(p[g.tolist(), :]) / g.size  # (1, 29)
        rates.append(4.343 / ca.mtimes(energy / energy[0], weights))
    return sum(rates) / len(rates)


class TuningNlp:
    """The NLP of a tuning problem, built once and solved from any start.

    Parameters
    ----------
    spec : TuningSpec
        The tuning problem.
    reference : damper
        The damper whose objective values normalise the NLP (usually the start).
    """

    def __init__(self, spec: TuningSpec, reference) -> None:
        start = time.perf_counter()
        self.spec = spec
        n = len(spec.variables)
        z = ca.MX.sym("z", n)
        physical = {v.name: v.to_physical(z[i]) for i, v in enumerate(spec.variables)}
        objective = spec.objective
        weighted = isinstance(objective, WeightedSum)
        first = spec if not weighted else dataclasses.replace(
            spec, objective=objective.terms[0][1])
        scenarios = [_Scenario(first, s, z, physical) for s in spec.scenarios]
        self._power = ca.Function("power", [z], [s.power for s in scenarios])
        ref_powers = self.powers(spec.scaled(reference))
        worst = spec.aggregate == "worst"
        constraints, lower, upper = [], [], []
        extra = 0
        if weighted:
            merits = []
            for s in spec.scenarios:
                merit = 0
                for weight, term in objective.terms:
                    scen = _Scenario(dataclasses.replace(spec, objective=term), s, z, physical)
                    value = _reported_value(term, scen)
                    merit = merit + weight * (-value if term.maximise else value)
                merits.append(merit)
            self._values = ca.Function("values", [z], merits)
            scale = abs(float(self.values(spec.scaled(reference))[0])) or 1.0
            terms = [m / scale for m in merits]
        if objective.kind == "peak":
            refs = [float(np.max(p)) for p in ref_powers]
            self._peak_scales = [max(refs)] * len(refs) if worst else refs
            taus = ca.MX.sym("tau", 1 if worst else len(scenarios))
            for i, s in enumerate(scenarios):
                tau = taus[0] if worst else taus[i]
                constraints.append(ca.vec(s.power) / self._peak_scales[i] - tau)
                lower.append(np.full(s.power.numel(), -np.inf))
                upper.append(np.zeros(s.power.numel()))
            f = taus[0] if worst else ca.sum1(taus) / len(scenarios)
            x = ca.vertcat(z, taus)
            extra = taus.numel()
        elif not weighted:
            values = [_smooth_value(objective, s) for s in scenarios]
            ref_fn = ca.Function("ref", [z], values)
            refs = [float(v) for v in (ref_fn(spec.scaled(reference)) if len(values) > 1
                                       else [ref_fn(spec.scaled(reference))])]
            if objective.kind == "band-average":
                terms = [v / r for v, r in zip(values, refs, strict=True)]
            elif objective.kind == "band-level":
                terms = [(v - r) / 10 for v, r in zip(values, refs, strict=True)]
            else:
                terms = [-v / abs(r) for v, r in zip(values, refs, strict=True)]
        if objective.kind != "peak":
            if worst and len(terms) > 1:
                tau = ca.MX.sym("tau")
                for t in terms:
                    constraints.append(t - tau)
                    lower.append(np.array([-np.inf]))
                    upper.append(np.array([0.0]))
                f, x, extra = tau, ca.vertcat(z, tau), 1
                self._terms = ca.Function("terms", [z], [ca.vertcat(*terms)])
            else:
                f, x = sum(terms) / len(terms), z
        if not weighted:
            self._values = ca.Function("values", [z], [_reported_value(objective, s)
                                                        for s in scenarios])
        self._add_damper_constraints(physical, constraints, lower, upper)
        self.n = n
        self.extra = extra
        g = ca.vertcat(*constraints) if constraints else ca.MX(0, 1)
        self.lbg = np.concatenate(lower) if lower else np.zeros(0)
        self.ubg = np.concatenate(upper) if upper else np.zeros(0)
        self.nlp = {"x": x, "f": f, "g": g}
        self.f_and_grad = ca.Function("f_grad", [x], [f, ca.gradient(f, x)])
        self.build_seconds = time.perf_counter() - start

    def _add_damper_constraints(self, physical, constraints, lower, upper) -> None:
        spec = self.spec
        damper = spec.scenarios[0].case.track.damper
        values = {**damper.values(), **physical}
        c = spec.constraints
        if c.total_mass_max is not None and any(m in physical for m in damper.mass_names):
            constraints.append(damper.total_mass_expression(values) / c.total_mass_max)
            lower.append(np.array([-np.inf]))
            upper.append(np.array([1.0]))
        freqs = damper.natural_frequency_expressions(values)
        for bounds, value in ((c.natural_frequency_low, freqs[0]),
                              (c.natural_frequency_high, freqs[-1])):
            if bounds is None:
                continue
            lo, hi = bounds
            ref = hi if hi is not None else lo
            constraints.append(value / ref)
            lower.append(np.array([lo / ref if lo is not None else -np.inf]))
            upper.append(np.array([hi / ref if hi is not None else np.inf]))

    def powers(self, z: np.ndarray) -> list[np.ndarray]:
        """Return |alpha|^2 per scenario (lines x points) at scaled variables ``z``."""
        out = self._power(z)
        return [np.array(p) for p in (out if isinstance(out, (list, tuple)) else [out])]

    def values(self, z: np.ndarray) -> list[float]:
        """Return the objective per scenario, in its units, from the CasADi expressions."""
        out = self._values(z)
        return [float(v) for v in (out if isinstance(out, (list, tuple)) else [out])]

    def initial_x(self, z0: np.ndarray) -> np.ndarray:
        """Return the full starting vector: ``z0`` and epigraph variables just feasible."""
        if not self.extra:
            return np.asarray(z0, dtype=float)
        if self.spec.objective.kind == "peak":
            ratios = [float(np.max(p)) / s for p, s in zip(self.powers(z0), self._peak_scales,
                                                           strict=True)]
            taus = [max(ratios)] if self.extra == 1 else ratios
        else:
            taus = [float(np.max(np.array(self._terms(z0))))]
        return np.concatenate([z0, np.asarray(taus) + 1e-9 + 1e-6 * np.abs(taus)])

    def solve(self, z0: np.ndarray, max_iter: int, tol: float, ipopt: dict) -> NlpRun:
        """Run IPOPT from scaled variables ``z0``; return the run (never raises on failure)."""
        lbx = np.concatenate([np.zeros(self.n), np.full(self.extra, -np.inf)])
        ubx = np.concatenate([np.ones(self.n), np.full(self.extra, np.inf)])
        x0 = self.initial_x(np.clip(z0, 0.0, 1.0))
        run = run_ipopt(self.nlp, x0, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg,
                        max_iter=max_iter, tol=tol, options=ipopt)
        z = np.clip(run.x[: self.n], 0.0, 1.0)
        return NlpRun(run.status, run.ipopt_status, z, run.iterations, run.seconds)


def latin_hypercube(n: int, count: int, seed: int = 0) -> np.ndarray:
    """Return ``count`` Latin-hypercube points in [0, 1]^n (deterministic)."""
    rng = np.random.default_rng(seed)
    cut = (np.arange(count)[:, None] + rng.random((count, n))) / count
    for j in range(n):
        cut[:, j] = cut[rng.permutation(count), j]
    return cut

