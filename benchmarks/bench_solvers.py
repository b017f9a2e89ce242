"""Solvers compared on the same evaluator: IPOPT starts against scipy's DE and SLSQP.

For each chosen tuning problem (default: all ten of ``problems/tuning``, the eight
2-variable ones and the two 4-variable ones, ``tune-loss-factors`` and
``tune-mass-budget``):

- **IPOPT from the relaxation** (``railtune.tuning.solve``, the default);
- **IPOPT from the midpoint** of the bounds (``start = "given"`` with every ``initial``
  removed);
- **IPOPT multistart** (``start = "multistart"``, ``starts = 6``: the relaxation, the
  midpoint and four Latin-hypercube points, best kept);
- **differential evolution**: ``scipy.optimize.differential_evolution`` with its
  defaults (``polish=True``) and seed 0, on ``spec.merit(spec.damper_from_scaled(z))``
  over z in [0, 1]^n, an infeasible damper (mass or natural-frequency constraint) costing
  ``merit + 1000 |merit|``; also with ``polish=False``, the protocol of
  ``bench_tuning.py``;
- **SLSQP**: ``scipy.optimize.minimize(method="SLSQP")`` from the midpoint, bounds
  [0, 1], forward finite differences (scipy's default step), the constraints as scipy
  inequality constraints on relative margins (no receptance needed); the merit is divided
  by its absolute value at the midpoint (SLSQP's ``ftol`` is absolute), ``ftol = 1e-10``,
  ``maxiter = 200``.

Every method's result is evaluated by the same numpy evaluator (``spec.merit``); the gap
is relative to the best feasible result of this run (for band levels, in band energy:
``10^(gap_dB/10) - 1``).  Wall time: IPOPT, the whole ``railtune.tuning.solve`` call
(relaxation, NLP build, IPOPT and the result's receptances and metrics); scipy methods,
the optimiser call.  Evaluations: IPOPT, iterations (summed over the multistart's
starts); scipy, calls of the numpy merit (finite-difference calls included).

Run:  python -m benchmarks.bench_solvers [PROBLEM ...] [--quick] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import dataclasses
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import differential_evolution, minimize

import railtune
from benchmarks.common import SUITE, coarsen, machine, output_dir, resolve, with_start

ROOT = Path(__file__).resolve().parent.parent
PENALTY = 1e3
WITHIN = 0.5  # %: "reaches the best known"
METHODS = ("IPOPT from relaxation", "IPOPT from midpoint", "IPOPT multistart (6)",
           "DE (defaults, seed 0)", "DE (polish=False)", "SLSQP from midpoint (FD)")


def at_midpoint(problem):
    """Return ``problem`` started from the midpoint of the bounds (no ``initial`` values)."""
    spec = problem.tuning
    variables = tuple(dataclasses.replace(v, initial=None) for v in spec.variables)
    return with_start(dataclasses.replace(problem, tuning=dataclasses.replace(
        spec, variables=variables)), "given")


def gap(spec, merit: float, best: float) -> float:
    """Return how far ``merit`` is above ``best``, % (band levels: in band energy)."""
    if spec.objective.kind == "band-level":
        return (10 ** ((merit - best) / 10) - 1) * 100
    return (merit - best) / abs(best) * 100


class Counted:
    """The numpy merit of scaled variables, counting its calls."""

    def __init__(self, spec, penalty: bool, scale: float = 1.0) -> None:
        self.spec, self.penalty, self.scale, self.calls = spec, penalty, scale, 0

    def __call__(self, z: np.ndarray) -> float:
        """Return the (penalised, scaled) merit at scaled variables ``z``."""
        self.calls += 1
        damper = self.spec.damper_from_scaled(np.asarray(z, dtype=float))
        value = self.spec.merit(damper)
        if self.penalty and not self.spec.feasible(damper):
            value += PENALTY * abs(value)
        return value / self.scale


def run_ipopt(problem, how: str, starts: int) -> dict:
    """Solve with IPOPT started ``how``; return the method's row."""
    variant = {"relaxation": with_start(problem, "relaxation"),
               "midpoint": at_midpoint(problem),
               "multistart": with_start(problem, "multistart", starts=starts)}[how]
    clock = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the status is reported instead
        result = railtune.solve(variant)
    seconds = time.perf_counter() - clock
    return {"damper": result.damper, "seconds": seconds,
            "evaluations": result.solver.iterations, "status": result.status.value,
            "unit": "iterations"}


def run_de(spec, polish: bool, maxiter: int) -> dict:
    """Differential evolution (scipy defaults, seed 0) on the penalised numpy merit."""
    merit = Counted(spec, penalty=True)
    clock = time.perf_counter()
    res = differential_evolution(merit, [(0.0, 1.0)] * len(spec.variables), seed=0,
                                 polish=polish, maxiter=maxiter)
    seconds = time.perf_counter() - clock
    status = "converged" if res.success else "maxiter"
    status += f" after {res.nit} generation{'s' if res.nit != 1 else ''}"
    return {"damper": spec.damper_from_scaled(res.x), "seconds": seconds,
            "evaluations": merit.calls, "status": status,
            "generations": res.nit, "unit": "merit calls"}


def run_slsqp(spec, maxiter: int) -> dict:
    """SLSQP from the midpoint, finite differences, constraints on the margins."""
    z0 = np.full(len(spec.variables), 0.5)
    scale = abs(spec.merit(spec.damper_from_scaled(z0)))
    merit = Counted(spec, penalty=False, scale=scale)
    constraints = []
    if spec.constraints.margins(spec.damper_from_scaled(z0)).size:
        constraints.append({"type": "ineq",
                            "fun": lambda z: spec.constraints.margins(spec.damper_from_scaled(z))})
    clock = time.perf_counter()
    res = minimize(merit, z0, method="SLSQP", bounds=[(0.0, 1.0)] * z0.size,
                   constraints=constraints, options={"ftol": 1e-10, "maxiter": maxiter})
    seconds = time.perf_counter() - clock
    return {"damper": spec.damper_from_scaled(res.x), "seconds": seconds,
            "evaluations": merit.calls + 1,  # + the scaling call
            "status": "converged" if res.success else f"stopped: {res.message}",
            "unit": "merit calls"}


def run_problem(problem, quick: bool) -> list[dict]:
    """Run every method on ``problem``; return the rows with gaps filled in."""
    spec = problem.tuning
    starts = 3 if quick else 6
    runs = [run_ipopt(problem, "relaxation", starts), run_ipopt(problem, "midpoint", starts),
            run_ipopt(problem, "multistart", starts),
            run_de(spec, True, 5 if quick else 1000), run_de(spec, False, 5 if quick else 1000),
            run_slsqp(spec, 10 if quick else 200)]
    for name, row in zip(METHODS, runs, strict=True):
        row["method"] = name.replace("(6)", f"({starts})")
        row["merit"] = spec.merit(row["damper"])
        row["feasible"] = spec.feasible(row["damper"])
        print(f"  {problem.name} / {row['method']}: {row['seconds']:.2f} s, "
              f"{row['evaluations']} {row['unit']}, merit {row['merit']:.6g}", flush=True)
    feasible = [r["merit"] for r in runs if r["feasible"]]
    best = min(feasible) if feasible else min(r["merit"] for r in runs)
    for row in runs:
        row["gap"] = gap(spec, row["merit"], best)
        row["best"] = best
    return runs


def _value(spec, merit: float) -> str:
    value = -merit if spec.objective.maximise else merit
    return f"{value:.5g} {spec.objective.units}"


def findings(results: list[tuple]) -> list[str]:
    """Return computed observations: evaluation cost, early DE stops, misses per method."""
    out = []
    calls = [(r["seconds"] / r["evaluations"] * 1e3) for _, rows in results for r in rows
             if r["unit"] == "merit calls" and r["method"].startswith("DE")]
    if calls:
        out.append(f"- One numpy merit evaluation (inside DE) costs {min(calls):.1f}-"
                   f"{max(calls):.1f} ms (median {np.median(calls):.1f} ms), depending on the "
                   f"lines, scenarios and response points (decay rate: 29 positions).")
    early = [(p.name, r) for p, rows in results for r in rows
             if r.get("generations") is not None and r["generations"] <= 3]
    if early:
        names = ", ".join(sorted({f"{n} ({r['method'].split(' (')[1].rstrip(')')}: "
                                  f"{r['generations']} generation"
                                  f"{'s' if r['generations'] != 1 else ''}, "
                                  f"gap {r['gap']:.2f} %)"
                                  for n, r in early}))
        out.append(f"- DE stopped after at most 3 generations on: {names}. Its default "
                   f"convergence test, std(population merit) <= 0.01 |mean merit|, is "
                   f"relative: on a band level of about -171 dB it accepts a spread of about "
                   f"1.7 dB at once, so without the polish (L-BFGS-B) DE returns its initial "
                   f"Latin-hypercube best.")
    methods = list(dict.fromkeys(r["method"] for _, rows in results for r in rows))
    for method in methods:
        misses = [(p.name, r["gap"]) for p, rows in results for r in rows
                  if r["method"] == method and (r["gap"] > WITHIN or not r["feasible"])]
        if misses:
            out.append(f"- {method} missed the best by more than {WITHIN} % on: "
                       + ", ".join(f"{n} ({g:.2f} %)" for n, g in misses) + ".")
    return out


def report(results: list[tuple], seconds: float, quick: bool) -> str:
    """Return the Markdown report."""
    out = ["# Solvers compared", "",
           f"Machine: {machine()}. Whole run {seconds:.0f} s"
           f"{' (--quick: every 4th frequency line, short searches)' if quick else ''}.", "",
           "Every result is evaluated by the same numpy evaluator (`spec.merit`); gap = "
           "objective reached relative to the best feasible result of this run (band levels: "
           "in band energy, 10^(ΔdB/10) − 1; decay rate: the rate, maximised). IPOPT wall "
           "time is the whole `railtune.tuning.solve` call; its evaluations are IPOPT iterations "
           "(summed over the multistart's starts). DE and SLSQP evaluations are calls of "
           "the numpy merit (SLSQP: finite-difference calls included, plus one call to "
           "scale the merit). See the script's docstring for each method's settings.", "",
           "## Summary", "",
           f"| method | within {WITHIN} % of best | median gap (%) | worst gap (%) | "
           "total wall time (s) | median wall time (s) | median evaluations |",
           "|---|---|---|---|---|---|---|"]
    by_method: dict[str, list[dict]] = {}
    for _, rows in results:
        for r in rows:
            by_method.setdefault(r["method"], []).append(r)
    for method, rows in by_method.items():
        hits = sum(r["gap"] <= WITHIN and r["feasible"] for r in rows)
        gaps = [r["gap"] for r in rows]
        times = [r["seconds"] for r in rows]
        out.append(f"| {method} | {hits} of {len(rows)} | {np.median(gaps):.2f} | "
                   f"{max(gaps):.2f} | {sum(times):.1f} | {np.median(times):.2f} | "
                   f"{np.median([r['evaluations'] for r in rows]):.0f} "
                   f"{rows[0]['unit']} |")
    out += ["", *findings(results), "", "## Per problem", "",
            "| problem | variables | objective | best known | method | gap (%) | wall time (s) | "
            "evaluations | status |",
            "|---|---|---|---|---|---|---|---|---|"]
    for problem, rows in results:
        spec = problem.tuning
        for i, r in enumerate(rows):
            head = (f"{problem.name} | {len(spec.variables)} ({', '.join(spec.names)}) | "
                    f"{spec.objective.kind} | {_value(spec, r['best'])}" if i == 0
                    else " |  |  | ")
            status = r["status"] + ("" if r["feasible"] else ", infeasible")
            out.append(f"| {head} | {r['method']} | {r['gap']:.2f} | {r['seconds']:.2f} | "
                       f"{r['evaluations']} | {status} |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> list[tuple]:
    """Run the comparison and write ``solvers.md``; return (problem, rows) per problem."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*",
                        help="suite names (tune-uic60) or problem files; default: all ten")
    parser.add_argument("--quick", action="store_true",
                        help="one problem, every 4th frequency line, short searches")
    parser.add_argument("--out-dir", help="default benchmarks/results (--quick: a temp dir)")
    args = parser.parse_args(argv)
    if args.quick and not args.problems:
        args.problems = ["tune-d595-band-average"]
    names = args.problems or [p.stem for p in sorted(SUITE.glob("*.toml"))]
    out_dir = output_dir(args.out_dir, args.quick)
    clock = time.perf_counter()
    results = []
    for name in names:
        problem = railtune.load_problem(resolve(name, "bench_solvers"))
        problem = coarsen(problem, 4 if args.quick else 1)
        print(f"{problem.name}:", flush=True)
        results.append((problem, run_problem(problem, args.quick)))
    text = report(results, time.perf_counter() - clock, args.quick)
    (out_dir / "solvers.md").write_text(text)
    print(text)
    print(f"wrote {out_dir / 'solvers.md'}")
    return results


if __name__ == "__main__":
    main()
