"""Convex relaxation of damper tuning: the NLP's initial guess.

The physical tuning problem (the masses, stiffnesses and loss factors of a
damper model with n masses) is non-convex.  Its relaxation works on the
damper's dynamic stiffness instead:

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
   differentiated by :func:`railtune.derivatives.sensitivity.receptance_sensitivity`.  Each
   objective gives its own convex surrogate of itself on the linearised
   receptance (:mod:`railtune.tuning.relaxation.surrogates`): exact for
   the peak (second-order cones) and the band average (a Euclidean norm), a
   tangent majorant of the logarithm for the band level, and for the decay rate
   an upper bound on ``-DR`` built from the EN 15461 decay length (see each
   class).  Every surrogate is tight at the linearisation point.

   Scenarios combine as the spec says: ``worst`` through an epigraph variable,
   ``mean`` as the mean.  The model is solved by Clarabel (checked DCP); the
   peak on a working set of lines grown until it is the full model's solution
   (:func:`~railtune.tuning.relaxation.convex.solve_step`).  Energy factors are
   compressed to one row per line before their QR decomposition, and the band
   level's bands to one factor, so every model stays the size of one band.

3. **Trust region.**  A few steps, each re-linearised at the accepted point,
   with ``||w - w_prev||_1 <= radius * mass``.  A step is accepted only if the
   *true* merit (that of :meth:`TuningSpec.merit`) of the grid damper
   ``sum_j w_j kappa_j`` improves; the radius halves on a rejection or a poor
   prediction and doubles on a good one.  The trial's merit comes from its
   linearisation (the dual-number run gives the receptance too), which, the
   step accepted, is the next model's.  The first linearisation point is the
   midpoint damper's own modal representation, so the relaxation starts where
   the default NLP start is.

4. **Mapping to the physical damper.**  Two sets of candidates, all of them
   passive and inside the variable bounds:

   *cluster candidates*: the weights are grouped around their local maxima and
   each set of n of the dominant clusters becomes the n blocked-rail natural
   frequencies (and, for free masses, the modal-mass split) of the damper;

   *screened candidates*: every n-set of a coarse log grid of natural
   frequencies (with a few mass splits when masses are free, and free loss
   factors at their midpoint and maximum), ranked by the objective of the
   *linearised* receptance about the final grid damper (cheap: no engine run,
   all candidates as one batch), of which the best few are kept.

   Targets are moved into the natural-frequency bounds first, spread until the
   model can have them (:meth:`~railtune.model.dampers.Damper.realisable_targets`;
   a screened set the model cannot have is skipped instead, its wider
   neighbours being on the screen already), and turned into stiffnesses by the model's
   :meth:`~railtune.model.dampers.Damper.from_natural_frequencies` (every
   solution); masses are clipped into their bounds and scaled
   into the budget; free parameters are clipped into their bounds (fixed ones
   stay); free loss factors take their midpoint.  Cluster candidates that are
   then infeasible (a fixed stiffness moved a frequency out of its bounds) are
   repaired: the nearest feasible point in the scaled variables, by a small
   SLSQP problem on the constraints alone.  Every feasible candidate is
   evaluated on the true model (:meth:`TuningSpec.merit`'s numbers, from one
   engine run over all of them:
   :func:`~railtune.tuning.relaxation.evaluate.true_merits`) and the best is
   kept, unless the midpoint damper is better.  If no candidate is feasible,
   the best feasible of the midpoint, the given start (repaired if need be)
   and a grid of the design box is returned, and the ``note`` says so.
"""


from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from functools import partial

import numpy as np

from railtune.core.errors import RailtuneError
from railtune.model.dampers import Damper
from railtune.optim.status import SUCCESS, Status
from railtune.tuning.relaxation.convex import solve_step, surrogate_for
from railtune.tuning.relaxation.evaluate import linear_merits, true_merits
from railtune.tuning.relaxation.grid import GridDamper, absorber_grid, mass_range
from railtune.tuning.relaxation.linearise import linearise, true_merit
from railtune.tuning.relaxation.mapping import (
    box_points,
    candidate_key,
    cluster_candidates,
    distinct_feasible,
    project_into_box,
    repair_into_constraints,
    screen_candidates,
    weight_clusters,
)
from railtune.tuning.relaxation.modal import on_grid
from railtune.tuning.spec import TuningSpec

__all__ = ["RelaxationResult", "relax"]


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
    status : Status
        Status of the last convex solve (``Status.OPTIMAL`` when all went well;
        FAILED if no model was solved, was not DCP or the solver raised).
    message : str
        What the conic solver said: cvxpy's status of the last solve, or why
        there was none.
    statuses : tuple of Status
        Status of every convex solve, in order.
    solver : str
        The conic solver, ``"CLARABEL"``.
    is_dcp : bool
        True if every convex model was DCP.
    iterations : int
        Trust-region steps (one convex solve each, or a few for the peak's
        working set of lines; the ``note`` counts the solves).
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
    candidates : tuple of Damper
        Every feasible mapped candidate evaluated on the true model (cluster,
        screened, and the midpoint when feasible), best first; ``damper`` is
        the first.  :func:`railtune.tuning.solve.solve` polishes the best few
        structurally distinct ones.
    candidate_objectives : tuple of float
        ``spec.value`` of each of ``candidates``, objective units.
    """

    damper: Damper
    objective: float
    status: Status
    message: str
    statuses: tuple[Status, ...]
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
    candidates: tuple[Damper, ...] = ()
    candidate_objectives: tuple[float, ...] = ()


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
        candidates, the midpoint, the given start and a grid of the design box;
        or if the objective has no convex surrogate (a weighted sum, or a kind
        that defines none).
    """
    start = time.perf_counter()
    surrogate = surrogate_for(spec)  # a weighted sum or a kind without one: say so first
    objective = spec.single_objective()
    sign = -1.0 if objective.maximise else 1.0
    midpoint = project_into_box(spec, spec.midpoint())
    mid_merit = spec.merit(midpoint)  # also checks that the track holds the response points
    freqs, masses, etas = midpoint.modes()
    eta = float(np.sum(masses * etas) / np.sum(masses))
    grid_hz = absorber_grid(spec, grid_points, extend)
    mass = mass_range(spec)
    w = on_grid(freqs, masses, grid_hz)
    w *= float(np.clip(w.sum(), *mass)) / w.sum()
    current = GridDamper(grid_hz=grid_hz, weights=w, eta=eta)
    lins = [linearise(spec, s, current, 1.0) for s in spec.scenarios]
    scale = float(np.sqrt(np.mean(np.abs(lins[0].alpha) ** 2)))
    lins = [dataclasses.replace(lin, scale=scale) for lin in lins]
    merit = true_merit(spec, lins)
    unit = surrogate.unit(scale)

    status, message = Status.FAILED, "no convex model was solved (steps = 0)"
    statuses, is_dcp, iterations, accepted, solves = [], True, 0, 0, 0
    relaxed = merit
    for _ in range(steps):
        step = solve_step(spec, lins, w, radius, mass, scale, merit)
        is_dcp = is_dcp and step.is_dcp
        solves += step.solves
        status, message = step.status, step.message
        if not step.ran:  # not DCP, or the solver raised
            break
        iterations += 1
        statuses.append(status)
        if status not in SUCCESS:
            break
        assert step.value is not None and step.weights is not None  # a solved step has both
        predicted = merit + step.value * unit
        relaxed = predicted
        trial_w = np.maximum(step.weights, 0.0)
        trial_w *= float(np.clip(trial_w.sum(), *mass)) / max(trial_w.sum(), 1e-300)
        trial = dataclasses.replace(current, weights=trial_w)
        # the trial's linearisation gives its true merit too: accepted, it is the next model's
        trial_lins = [linearise(spec, s, trial, scale) for s in spec.scenarios]
        trial_merit = true_merit(spec, trial_lins)
        gain, promised = merit - trial_merit, merit - predicted
        if gain > 0:
            rho = gain / promised if promised > 0 else 1.0
            current, w, merit, accepted = trial, trial_w, trial_merit, accepted + 1
            lins = trial_lins
            radius = min(radius * 2 if rho > 0.75 else radius / 2 if rho < 0.25 else radius,
                         2.0)
        else:
            radius /= 2
        if promised <= 1e-4 * abs(merit) or radius < 1e-3:
            break

    # map to the physical damper: cluster candidates and the best of a linearised
    # screen (about the final grid damper), checked on the true model
    total = float(w.sum())
    raw = cluster_candidates(spec, weight_clusters(grid_hz, w), total, midpoint)
    mapped = distinct_feasible(spec, raw)
    repaired = 0
    if not mapped:  # move the cluster candidates into the constraints, the nearest way
        repair = partial(repair_into_constraints, spec)
        mapped = distinct_feasible(spec, [d for d in map(repair, raw[:4]) if d is not None])
        repaired = len(mapped)
    known = {candidate_key(spec, d) for d in mapped}
    screen = [d for d in distinct_feasible(spec, screen_candidates(spec, grid_hz, total, midpoint))
              if candidate_key(spec, d) not in known]
    order = np.argsort(linear_merits(spec, lins, screen), kind="stable")
    screen = [screen[i] for i in order[:screened]]
    candidates = mapped + screen
    scored = sorted(zip(true_merits(spec, candidates), (i < len(mapped) for i in
                                                        range(len(candidates))), candidates,
                        strict=True), key=lambda c: c[0])
    notes = [f"{accepted} of {iterations} trust-region steps accepted ({solves} convex solves), "
             f"grid damper {sign * merit:.6g} {spec.objective.units}",
             f"{len(mapped)} cluster and {len(screen)} screened candidates feasible"
             + (f" ({repaired} cluster candidates repaired into the constraints)"
                if repaired else "")]
    mid_ok = spec.feasible(midpoint)
    ranked = sorted([(float(m), i, d) for i, (m, _, d) in enumerate(scored)]
                    + ([(mid_merit, len(scored), midpoint)] if mid_ok else []),
                    key=lambda c: (c[0], c[1]))
    if scored:
        best_merit, from_cluster, best = scored[0]
        best_merit = float(best_merit)
        if mid_ok and mid_merit < best_merit:
            notes.append(f"the midpoint ({sign * mid_merit:.6g}) beats the best candidate "
                         f"({sign * best_merit:.6g}): kept the midpoint")
            best_merit, best = mid_merit, midpoint
        else:
            notes.append(f"kept the best {'cluster' if from_cluster else 'screened'} "
                         f"candidate (midpoint {sign * mid_merit:.6g}"
                         f"{'' if mid_ok else ', infeasible'})")
    else:
        starts = [midpoint, project_into_box(spec, spec.given())]
        fallback = sorted((spec.merit(d), i, d) for i, d in enumerate(distinct_feasible(
            spec, [*starts, *[d for d in map(partial(repair_into_constraints, spec), starts)
                              if d is not None], *box_points(spec, 5)])))
        if not fallback:
            raise RailtuneError(
                "the relaxation found no damper inside the design bounds that meets the "
                "constraints; check the constraints against the damper's ranges")
        best_merit, _, best = fallback[0]
        ranked = [(float(m), i, d) for m, i, d in fallback]
        notes.append("fallback: no mapped candidate was feasible; kept the best feasible of "
                     "the midpoint, the given start (as they are and repaired into the "
                     "constraints) and a grid of the design box")
    return RelaxationResult(
        damper=best, objective=sign * best_merit, status=status, message=message,
        statuses=tuple(statuses),
        solver="CLARABEL", is_dcp=is_dcp, iterations=iterations, grid_hz=grid_hz, weights=w,
        relaxed_objective=sign * relaxed, grid_objective=sign * merit,
        midpoint_objective=sign * mid_merit, seconds=time.perf_counter() - start,
        note="; ".join(notes),
        candidates=tuple(d for _, _, d in ranked),
        candidate_objectives=tuple(sign * m for m, _, _ in ranked))
