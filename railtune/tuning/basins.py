"""Several basins, not one start: the starts a solve polishes, and the optima it reports.

A damper tuning problem often has more than one local optimum: a genuine
multi-mass design beside a degenerate one (a spring at its upper bound, so
that two masses move as one).  The relaxation's best candidate can sit in the
basin of the worse one, and IPOPT then polishes it to the worse optimum.
:func:`railtune.tuning.solve.solve` therefore polishes the best few
*structurally distinct* starts (:func:`distinct_starts`) taken from

- the relaxation's candidates (:attr:`RelaxationResult.candidates`), each
  mapped to the physical damper and scored on the true model, and
- a short population search on the numpy evaluator (:func:`population_search`),
  a few generations of differential evolution seeded with those candidates,

and reports the distinct local optima the polishes end in (:func:`basin_records`),
best first, so that a simpler design nearly as good as the best is seen.  When the
relaxation's screen already grids the whole design space (only the stiffnesses free,
:func:`screen_covers`), its damper is the one start.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from railtune.model.dampers import Damper
from railtune.objectives import WeightedSum
from railtune.optim.variables import at_bound, latin_hypercube
from railtune.tuning.records import BasinRecord
from railtune.tuning.spec import TuningSpec

__all__ = ["DISTINCT_DISTANCE", "SAME_OPTIMUM", "SEARCH_GENERATIONS", "SEARCH_POPULATION",
           "Polished", "basin_records", "distinct_starts", "population_search", "screen_covers",
           "shortfall"]

DISTINCT_DISTANCE = 0.25
"""Two starts with the same variables on bounds are distinct when some scaled variable
(``spec.scaled``, each bound range mapped to [0, 1]) differs by more than this."""

SAME_OPTIMUM = 1e-3
"""Two polished designs are the same local optimum when no scaled variable differs by
more than this (IPOPT's runs into one optimum agree to about 1e-7 there)."""

SEARCH_POPULATION = 20
"""Members of the population search, at least; the relaxation's candidates come first,
Latin-hypercube points fill the rest.  Never fewer than 3 per design variable."""

SEARCH_GENERATIONS = 10
"""Generations of the population search (one batched engine run of the population each)."""


def screen_covers(spec: TuningSpec) -> bool:
    """Return True when the relaxation's screen already grids the whole design space.

    That is when the free variables are exactly the damper's stiffnesses (its masses
    and loss factors fixed): a design is then its set of blocked-rail natural
    frequencies (the model's ``from_natural_frequencies``, every solution), and the
    screen tries every set of a log grid of them.  With a free mass or loss factor the
    screen tries only a few splits and values, and other basins can hide between them.
    """
    base = spec.base_damper
    stiffnesses = {n for n in base.values() if base.parameter_quantity(n) == "damper_stiffness"}
    return {v.name for v in spec.variables} == stiffnesses


def _signature(spec: TuningSpec, damper: Damper) -> tuple[tuple[str, str], ...]:
    return tuple(sorted(at_bound(spec.variables, damper.values()).items()))


def distinct_starts(spec: TuningSpec, pool: Sequence[tuple[str, Damper]], count: int
                    ) -> list[tuple[str, Damper]]:
    """Return the first ``count`` structurally distinct starts of ``pool``, in its order.

    A start is distinct from those already taken when its set of variables on a
    bound (:func:`~railtune.optim.variables.at_bound`: a spring at its upper bound
    is a rigid link, a mass at its lower bound a vestigial one) differs from each
    of theirs, or when it lies farther than :data:`DISTINCT_DISTANCE` from each of
    them in some scaled variable.  The first of ``pool`` is always taken.

    Parameters
    ----------
    spec : TuningSpec
        The tuning problem (its design variables scale the distance).
    pool : sequence of (str, Damper)
        Named starts, the preferred first (the relaxation's damper, then by merit).
    count : int
        The most starts to return (>= 1).
    """
    chosen: list[tuple[str, Damper, tuple, np.ndarray]] = []
    for name, damper in pool:
        sig, z = _signature(spec, damper), spec.scaled(damper)
        if all(sig != s or np.max(np.abs(z - y)) > DISTINCT_DISTANCE for _, _, s, y in chosen):
            chosen.append((name, damper, sig, z))
            if len(chosen) == count:
                break
    return [(name, damper) for name, damper, _, _ in chosen]


def _merits(spec: TuningSpec, dampers: list[Damper]) -> np.ndarray:
    """Return ``spec.merit`` of each damper.

    One batched engine run for an objective the relaxation evaluates
    (:func:`~railtune.tuning.relaxation.evaluate.true_merits`, the same numbers); one
    ``spec.merit`` per damper for a weighted sum (each term reads its own receptances)
    or an objective without a convex surrogate.
    """
    from railtune.tuning.relaxation.evaluate import true_merits
    from railtune.tuning.relaxation.surrogates import surrogate_of

    objective = spec.objective
    if isinstance(objective, WeightedSum) or surrogate_of(objective) is None:
        return np.array([spec.merit(d) for d in dampers])
    return true_merits(spec, dampers)


def population_search(spec: TuningSpec, seeds: Sequence[Damper], *,
                      population: int = SEARCH_POPULATION,
                      generations: int = SEARCH_GENERATIONS, seed: int = 0
                      ) -> tuple[list[tuple[float, Damper]], int]:
    """Return the feasible designs a short differential evolution evaluated, best first.

    Differential evolution (:func:`_evolve`: ``best1bin``, deferred updating so that a
    generation is one batched engine run,
    :func:`~railtune.tuning.relaxation.evaluate.true_merits`) on the scaled design
    variables, its first population ``seeds`` (feasible dampers, e.g. the
    relaxation's candidates, best first) filled up with Latin-hypercube points, no
    polish: IPOPT polishes what it finds.  A design that violates a constraint
    scores worse than every seed, the more the farther it is outside
    (``max(merit, worst seed) + |worst seed| (1 + 10 v)`` for the summed relative
    violation ``v`` of :meth:`~railtune.tuning.spec.Constraints.margins`).

    Parameters
    ----------
    spec : TuningSpec
        The tuning problem (not modified).
    seeds : sequence of Damper
        Feasible dampers to start the population from (at least one).
    population : int
        Members, at least (never fewer than three per design variable).
    generations : int
        Generations (each one engine run of the population).
    seed : int
        Seed of the Latin-hypercube fill and of the search (deterministic).

    Returns
    -------
    members : list of (float, Damper)
        Every feasible design it evaluated with its merit
        (:meth:`~railtune.tuning.spec.TuningSpec.merit`), best first (the best
        is the last population's best, as DE keeps it).
    evaluations : int
        Designs evaluated.
    """
    n = len(spec.variables)
    size = max(population, 3 * n, 5)
    z0 = np.array([spec.scaled(d) for d in seeds[:size]])
    init = np.vstack([z0, latin_hypercube(n, size - len(z0), seed)])
    worst = float(np.max(_merits(spec, list(seeds[:size]))))
    evaluated: list[tuple[float, Damper]] = []
    count = [0]

    def scores(zt: np.ndarray) -> np.ndarray:
        zs = np.atleast_2d(np.asarray(zt).T)
        dampers = [spec.damper_from_scaled(np.clip(z, 0.0, 1.0)) for z in zs]
        merit = _merits(spec, dampers)
        count[0] += len(dampers)
        for i, d in enumerate(dampers):
            v = float(np.sum(np.maximum(0.0, -spec.constraints.margins(d))))
            if v > 0:
                merit[i] = max(merit[i], worst) + abs(worst) * (1 + 10 * v)
            elif spec.feasible(d):
                evaluated.append((float(merit[i]), d))
        return merit

    _evolve(scores, init, generations, np.random.default_rng(seed))
    return sorted(evaluated, key=lambda m: m[0]), count[0]


SEARCH_CROSSOVER = 0.7
"""Crossover probability of the search (scipy's ``differential_evolution`` default)."""

SEARCH_MUTATION = (0.5, 1.0)
"""Range of the differential weight, drawn once per generation (scipy's default dither)."""


def _evolve(scores: Callable[[np.ndarray], np.ndarray], population: np.ndarray,
            generations: int, rng: np.random.Generator) -> None:
    """Run ``best1bin`` differential evolution with deferred updating on [0, 1]^n.

    Our own few lines rather than scipy's ``differential_evolution``: its path for a
    given seed changes between scipy releases (on scipy 1.13 the search missed the
    basins it finds on 1.17), and the search is part of what a solve returns, so it
    must not depend on the release.  numpy's ``Generator`` streams are stable.
    ``scores`` takes the population as columns (``(n, members)``, as scipy's
    vectorised form) and returns one score each; lower is better.
    """
    pop = np.array(population, dtype=float)
    size, n = pop.shape
    energies = np.asarray(scores(pop.T), dtype=float)
    for _ in range(generations):
        weight = rng.uniform(*SEARCH_MUTATION)
        best = pop[int(np.argmin(energies))]
        pairs = np.empty((size, 2), dtype=int)
        for i in range(size):  # two members other than i
            pick = rng.choice(size - 1, 2, replace=False)
            pairs[i] = pick + (pick >= i)
        mutant = best + weight * (pop[pairs[:, 0]] - pop[pairs[:, 1]])
        cross = rng.random((size, n)) < SEARCH_CROSSOVER
        cross[np.arange(size), rng.integers(n, size=size)] = True  # one variable at least
        trial = np.clip(np.where(cross, mutant, pop), 0.0, 1.0)
        trial_energies = np.asarray(scores(trial.T), dtype=float)
        better = trial_energies <= energies
        pop[better], energies[better] = trial[better], trial_energies[better]


def shortfall(units: str, maximise: bool, value: float, best: float) -> float:
    """Return how far ``value`` falls short of ``best``, as a fraction (0: as good).

    For a level in dB (``dB re ...``, ``dB(A) re ...``; not a decay rate in dB/m)
    the shortfall in energy, ``10^(delta/10) - 1``; otherwise relative,
    ``(value - best) / |best|``, with the sign turned for a maximised objective.
    """
    delta = best - value if maximise else value - best
    if units.startswith("dB") and not units.startswith("dB/"):
        return float(10 ** (delta / 10) - 1)
    return float(delta / abs(best)) if best else float(delta)


@dataclass(frozen=True, kw_only=True)
class Polished:
    """One polished start, as :func:`basin_records` reads it."""

    name: str
    damper: Damper
    value: float
    merit: float


def basin_records(spec: TuningSpec, polished: Sequence[Polished]) -> tuple[BasinRecord, ...]:
    """Return the distinct local optima among ``polished`` (converged, feasible), best first.

    Designs no scaled variable of which differs by more than :data:`SAME_OPTIMUM`
    are one optimum (the best of them is kept); each record's gap is its
    :func:`shortfall` from the first, in per cent.
    """
    runs = sorted(polished, key=lambda p: p.merit)
    kept: list[tuple[Polished, np.ndarray]] = []
    for p in runs:
        z = spec.scaled(p.damper)
        if all(np.max(np.abs(z - y)) > SAME_OPTIMUM for _, y in kept):
            kept.append((p, z))
    if not kept:
        return ()
    objective = spec.objective
    maximise = bool(getattr(objective, "maximise", False))  # a weighted sum is minimised
    best = kept[0][0].value
    return tuple(BasinRecord(value=p.value,
                             gap_percent=100 * shortfall(objective.units, maximise, p.value,
                                                         best),
                             damper=p.damper, at_bound=at_bound(spec.variables,
                                                                p.damper.values()),
                             start=p.name)
                 for p, _ in kept)
