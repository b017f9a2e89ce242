"""Several basins, not one start: what each piece of the solve's start choice buys.

On every shipped tuning problem with four or more free variables, on the paper's
two-variable peak problem and on a held-back-like problem (the paper track,
``tune-two-mass-six-free`` with its peak over 400-1500 Hz under a 4 kg budget, at full size
and on a coarse copy, 96 lines and 60 sleepers; the coarse one is the problem of
``tests/test_basins.py``, whose relaxation start alone ends in the degenerate basin, k2 at
its upper bound), ``railtune.solve`` with

- ``one``: ``[solver] basins = 1``, IPOPT from the relaxation's damper alone (the old solve);
- ``candidates``: two distinct starts, the second the best distinct relaxation candidate;
- ``search``: two distinct starts from a short population search seeded with the
  candidates (the default);
- ``search-3``: three of them;

each timed in process (one run, the problem loaded), with its gap to the best value any
of them or DE reached; and scipy's ``differential_evolution`` (defaults, seed 0, no polish)
on the numpy evaluator, timed until it first comes within 0.5 % of that best (the most
favourable reading for DE, which cannot know it is there), capped in time.

Run:  python -m benchmarks.bench_basins [--quick] [--out benchmarks/results/basins.md]
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import os
import time
import tomllib
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution

import railtune
from benchmarks.common import machine
from railtune.tuning import solve as solve_module
from railtune.tuning.basins import shortfall

ROOT = Path(__file__).resolve().parent.parent
TUNING = ROOT / "problems" / "tuning"

PROBLEMS = ("tune-two-mass-six-free", "tune-three-mass-nine-free", "tune-mass-budget",
            "tune-parallel-mass-budget", "tune-loss-factors", "tune-d595-peak")
"""The shipped problems measured: every one with four or more free variables, and the
paper's two-variable peak."""

VARIANTS = {"one": (1, True), "candidates": (2, False), "search": (2, True),
            "search-3": (3, True)}
"""Each variant's ``[solver] basins`` and whether the population search runs."""

DE_SECONDS = 60.0
"""Longest DE run (s); a run stopped there says it did not come within 0.5 %."""


def held_back(coarse: bool):
    """Return the held-back-like problem: six free, peak over 400-1500 Hz, 4 kg budget."""
    text = (TUNING / "tune-two-mass-six-free.toml").read_text()
    changes = [("band = [100.0, 2000.0]", "band = [400.0, 1500.0]"),
               ("total_mass_max = 7.164", "total_mass_max = 4.0"),
               ('name = "tune-two-mass-six-free"',
                f'name = "held-back-like{"-coarse" if coarse else ""}"')]
    if coarse:
        changes += [("count = 381", "count = 96"), ("sleepers = 200", "sleepers = 60")]
    for old, new in changes:
        text = text.replace(old, new)
    return railtune.build_problem(tomllib.loads(text), "held-back.toml")


def solve_variant(problem, basins: int, search: bool):
    """Return ``railtune.solve`` of ``problem`` (``basins``, the search on or off) and its time."""
    spec = problem.tuning
    spec = dataclasses.replace(spec, solver=dataclasses.replace(spec.solver, basins=basins))
    problem = dataclasses.replace(problem, tuning=spec)
    original = solve_module._starts
    solve_module._starts = functools.partial(original, search=search)
    try:
        t0 = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = railtune.solve(problem)
        return result, time.perf_counter() - t0
    finally:
        solve_module._starts = original


def de_time_to(spec, target: float, cap: float, seed: int = 0
               ) -> tuple[float | None, float, float]:
    """Return when DE (defaults) first came within 0.5 % of ``target`` (None: never).

    Also its best value and how long it ran (to its own convergence, or ``cap`` s).
    Infeasible designs score ``merit + 1e3 |merit|``.
    """
    objective = spec.objective
    state = {"reached": None, "best": np.inf, "start": time.perf_counter()}

    def merit(z):
        damper = spec.damper_from_scaled(np.asarray(z))
        value = spec.merit(damper)
        if not spec.feasible(damper):
            return value + 1e3 * abs(value)
        state["best"] = min(state["best"], value)
        sign = -1.0 if objective.maximise else 1.0
        if state["reached"] is None and shortfall(objective.units, objective.maximise,
                                                  sign * value, target) <= 0.005:
            state["reached"] = time.perf_counter() - state["start"]
        return value

    def stop(*_args, **_kwargs) -> bool:
        return time.perf_counter() - state["start"] > cap

    differential_evolution(merit, [(0.0, 1.0)] * len(spec.variables), seed=seed,
                           polish=False, callback=stop)
    sign = -1.0 if objective.maximise else 1.0
    return state["reached"], sign * state["best"], time.perf_counter() - state["start"]


def run(quick: bool) -> str:
    """Measure every problem and return the Markdown report."""
    problems = [(name, railtune.load_problem(TUNING / f"{name}.toml")) for name in PROBLEMS]
    problems += [("held-back-like", held_back(False)), ("held-back-like-coarse",
                                                         held_back(True))]
    if quick:
        problems = [problems[-1]]
    cap = 5.0 if quick else DE_SECONDS
    load = os.getloadavg()[0]
    lines = ["# Several basins: the solve's starts, problem by problem", "",
             f"{machine()}; one run each, in process (problem loaded); DE capped at {cap:g} s; "
             f"load average at the start {load:.2f} (other processes share the machine).", "",
             "| problem | free | variant | value | gap to best (%) | time (s) | starts | "
             "search (s) | local optima found (gap %) |",
             "|---|---|---|---|---|---|---|---|---|"]
    summary = []
    for name, problem in problems:
        spec = problem.tuning
        objective = spec.objective
        results = {v: solve_variant(problem, *VARIANTS[v]) for v in VARIANTS}
        values = [r.objective.value for r, _ in results.values()]
        pick = max if objective.maximise else min
        reached, de_best, de_seconds = de_time_to(spec, pick(values), cap)
        best = pick([*values, de_best])
        for variant, (result, seconds) in results.items():
            gap = 100 * shortfall(objective.units, objective.maximise, result.objective.value,
                                  best)
            found = ", ".join(f"{b.gap_percent:+.3f}" for b in result.basins)
            lines.append(f"| {name} | {len(spec.variables)} | {variant} | "
                         f"{result.objective.value:.10g} | {gap:+.4f} | {seconds:.2f} | "
                         f"{result.solver.starts} | {result.solver.search_seconds:.2f} | "
                         f"{found} |")
        default = results["search"][1]
        ended = (f"stopped after {de_seconds:.1f} s "
                 f"({'the cap' if de_seconds >= cap else 'converged'}) at {de_best:.10g}")
        de_text = (f"DE first within 0.5 % after {reached:.2f} s ({reached / default:.2f}x the "
                   f"default solve's {default:.2f} s), {ended}" if reached is not None else
                   f"DE never within 0.5 %: {ended} (the default solve {default:.2f} s)")
        summary.append(f"- {name}: {de_text}")
    return "\n".join([*lines, "", *summary, ""])


def main() -> None:
    """Run the benchmark and print (and optionally write) its report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true",
                        help="the coarse held-back-like problem only, DE capped at 5 s")
    parser.add_argument("--out", help="also write the report (Markdown) here")
    args = parser.parse_args()
    report = run(args.quick)
    print(report)
    if args.out:
        Path(args.out).write_text(report)


if __name__ == "__main__":
    main()
