"""``railtune.tuning.solve``: tune a damper and return an immutable, complete result."""

from __future__ import annotations

import dataclasses
import json
import os
import time
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.analysis.results import ReceptanceResult
from railtune.core.errors import ConvergenceWarning, ProblemFileError, RailtuneError
from railtune.core.files import write_text_atomic
from railtune.model.case import Case
from railtune.tuning.nlp import TuningNlp, latin_hypercube
from railtune.tuning.objectives import KINDS, UNITS, Objective, WeightedSum
from railtune.tuning.problem import Problem
from railtune.tuning.spec import TuningSpec
from railtune.tuning.status import SUCCESS, Status

__all__ = ["SolveResult", "Status", "solve"]


@dataclass(frozen=True, eq=False)
class SolveResult:
    """Result of :func:`solve`; never mutated, never the problem's own objects.

    Attributes
    ----------
    problem : str
        Problem name.
    status : Status
        ``OPTIMAL`` only when IPOPT converged and the damper is feasible.
    objective : dict
        ``kind``, ``value`` (tuned design, aggregated over scenarios), ``units``.
    damper : object
        The tuned damper (all parameters, free and fixed).
    natural_frequencies_hz : tuple of float
        Blocked-rail natural frequencies of the tuned damper in its mounting.
    start : dict
        ``source`` ("relaxation", "given", "midpoint", "multistart:<best>"),
        ``damper`` and ``objective`` of the start.
    metrics : dict
        The tuned design under every objective kind (worst case over scenarios),
        keyed by kind, each ``{"value", "units"}``; None where not computable
        (decay rate on a track too short for the EN 15461 positions).
    solver : dict
        ``iterations``, ``seconds`` (whole solve), ``ipopt_status``,
        ``relaxation_seconds`` and ``starts`` (for multistart).
    bare, before, after : ReceptanceResult
        Receptance of the first scenario at its response points on its full
        grid: bare track, start design, tuned design.
    relaxation : object or None
        The convex relaxation's own result, when it was used.
    """

    problem: str
    status: Status
    objective: dict
    damper: Any
    natural_frequencies_hz: tuple[float, ...]
    start: dict
    metrics: dict
    solver: dict
    bare: ReceptanceResult
    before: ReceptanceResult
    after: ReceptanceResult
    relaxation: Any = None

    @property
    def success(self) -> bool:
        """True if the solve converged (optimal or optimal-inaccurate)."""
        return self.status in SUCCESS

    def to_dict(self) -> dict:
        """Return the JSON-ready content (see the README for the schema)."""
        return {
            "problem": self.problem,
            "status": self.status.value,
            "objective": self.objective,
            "damper": _damper_dict(self.damper),
            "natural_frequencies_hz": list(self.natural_frequencies_hz),
            "start": {**self.start, "damper": _damper_dict(self.start["damper"])},
            "metrics": self.metrics,
            "solver": self.solver,
        }

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write atomically to ``path``) the result as JSON."""
        text = json.dumps(self.to_dict(), indent=2) + "\n"
        if path is not None:
            write_text_atomic(path, text)
        return text


def _damper_dict(damper) -> dict:
    out = {"model": damper.model,
           "mounting": getattr(getattr(damper, "mounting", None), "value", None)}
    for name in ("m1", "m2", "k1", "k2", "eta1", "eta2"):
        out[name] = getattr(damper, name, None)
    return out


def metrics(spec: TuningSpec, damper) -> dict:
    """Return ``damper`` under every objective kind, worst case over the scenarios."""
    out = {}
    for kind in KINDS:
        try:
            value = spec.value(damper, kind, aggregate="worst")
        except RailtuneError:
            value = None
        out[kind] = {"value": value, "units": UNITS[kind]}
    return out


def _receptance(case: Case, damper, label: str) -> ReceptanceResult:
    values = case.with_damper(damper).receptance()
    return ReceptanceResult(frequency=case.frequency, x=np.array(case.response_x),
                            force_x=case.force_x, values=values, label=label)


def _starts(spec: TuningSpec) -> tuple[list[tuple[str, Any]], Any]:
    """Return the named starting dampers and the relaxation result (or None)."""
    how = spec.solver.start
    if how == "given":
        return [("given", spec.given())], None
    from railtune.tuning.relaxation.relax import relax

    if isinstance(spec.objective, WeightedSum):  # relax the heaviest term
        heaviest = max(spec.objective.terms, key=lambda t: t[0])[1]
        relaxation = relax(dataclasses.replace(spec, objective=heaviest))
    else:
        relaxation = relax(spec)
    starts = [("relaxation", relaxation.damper)]
    if how == "multistart":
        starts.append(("midpoint", spec.midpoint()))
        for i, z in enumerate(latin_hypercube(len(spec.variables), max(spec.solver.starts - 2, 0))):
            starts.append((f"sample-{i + 1}", spec.damper_from_scaled(z)))
    return starts, relaxation


def solve(problem: Problem, objective: Objective | WeightedSum | None = None) -> SolveResult:
    """Tune the damper of a tuning problem (CasADi NLP, IPOPT, relaxation start).

    Parameters
    ----------
    problem : Problem
        A problem with design variables and an objective (``problem.tuning``).
    objective : Objective or WeightedSum, optional
        Replaces the file's objective, e.g. a weighted sum of objective kinds
        (``WeightedSum(((1.0, Objective("band-level", band)), (0.5, Objective(
        "decay-rate", band))))``); the problem itself is not changed.

    Returns
    -------
    SolveResult
        Immutable; a non-converged solve returns its last iterate with a status
        other than optimal, and warns.

    Raises
    ------
    ProblemFileError
        If the problem has nothing to tune.
    """
    spec = problem.tuning
    if spec is not None and objective is not None:
        for scenario in spec.scenarios:
            objective.lines(scenario.case.frequency)
        spec = dataclasses.replace(spec, objective=objective)
    if spec is None:
        raise ProblemFileError(
            f"{problem.source}: nothing to tune: give damper parameters as ranges, e.g. "
            f"k1 = {{ min = 1e6, max = 300e6 }}, and an [objective]")
    clock = time.perf_counter()
    starts, relaxation = _starts(spec)
    relaxation_seconds = time.perf_counter() - clock
    nlp = TuningNlp(spec, starts[0][1])
    runs = []
    for name, damper in starts:
        run = nlp.solve(spec.scaled(damper), spec.solver.max_iter, spec.solver.tol,
                        spec.solver.ipopt)
        tuned = spec.damper_from_scaled(run.z)
        runs.append((name, damper, run, tuned, spec.merit(tuned), spec.feasible(tuned)))
    converged = [r for r in runs if r[2].status in SUCCESS and r[5]]
    pool = converged or runs
    name, start_damper, run, tuned, _, feasible = min(pool, key=lambda r: r[4])
    status = run.status
    if status is Status.OPTIMAL and not feasible:
        status = Status.OPTIMAL_INACCURATE
    seconds = time.perf_counter() - clock
    source = name if spec.solver.start != "multistart" else f"multistart:{name}"
    value = spec.value(tuned)
    result = SolveResult(
        problem=problem.name,
        status=status,
        objective={"kind": spec.objective.kind, "value": value,
                   **({"terms": [{"weight": w, "kind": t.kind, "band_hz": list(t.band)}
                                 for w, t in spec.objective.terms]}
                      if isinstance(spec.objective, WeightedSum) else {}),
                   "units": spec.objective.units, "band_hz": list(spec.objective.band),
                   "aggregate": spec.aggregate},
        damper=tuned,
        natural_frequencies_hz=tuple(float(f) for f in tuned.natural_frequencies()),
        start={"source": source, "damper": start_damper, "objective": spec.value(start_damper)},
        metrics=metrics(spec, tuned),
        solver={"iterations": int(sum(r[2].iterations for r in runs)), "seconds": seconds,
                "ipopt_status": run.ipopt_status, "relaxation_seconds": relaxation_seconds,
                "starts": len(runs), "nlp_build_seconds": nlp.build_seconds},
        bare=_receptance(spec.scenarios[0].case, None, "bare track"),
        before=_receptance(spec.scenarios[0].case, start_damper, f"start ({source})"),
        after=_receptance(spec.scenarios[0].case, tuned, "tuned"),
        relaxation=relaxation,
    )
    if not result.success:
        warnings.warn(f"{problem.name}: the solve did not converge ({run.ipopt_status}); the "
                      f"result is IPOPT's last iterate", ConvergenceWarning, stacklevel=2)
    return result

