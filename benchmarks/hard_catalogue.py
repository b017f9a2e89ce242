"""Best known optima of the hard problems (``problems/hard/*.toml``) and the search behind them.

The hard problems are multimodal by construction (every damper parameter free, a mass
budget, peak and band-level objectives, two-mass, three-mass and parallel models, tight and
loose bounds), so no single IPOPT run is trusted for their best known value.  Each row of
:data:`BEST_KNOWN` comes from :func:`search`, on the exact numpy evaluator (``spec.value``,
every line of the problem's grid):

- a **long multi-seed DE**: scipy's ``differential_evolution`` on the penalised merit of
  ``bench_solvers`` (an infeasible damper costs ``merit + 1000 |merit|``) over the scaled
  variables, for each seed, with ``popsize``, ``maxiter`` and ``tol`` well above scipy's
  defaults (:data:`LONG_DE`) and its L-BFGS-B polish;
- **IPOPT polish** from each DE design: ``railtune.solve`` with ``start = "given"`` at it;
- ``railtune.solve`` as shipped (the relaxation start) and with ``start = "multistart"``
  (six starts), so that the basins IPOPT itself ends in are listed too.

The best feasible value of all of these is the row's value; every distinct end point is a
:class:`Basin`, named by the bounds it sits on (``k2 max``: k2 at its upper bound;
``budget``: the total-mass budget spent), its best value kept.  ``bench_basins`` measures
railtune and DE against these rows.

Run:  python -m benchmarks.hard_catalogue [PROBLEM ...] [--seeds N] [--quick] [--rows]
(``--rows`` prints the rows to paste here; a few minutes per problem on two cores.)
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from scipy.optimize import differential_evolution

import railtune
from benchmarks.bench_solvers import Counted, gap
from benchmarks.catalogue import started_at
from benchmarks.common import machine, with_start

HARD = Path(__file__).resolve().parent.parent / "problems" / "hard"
LONG_DE = {"popsize": 20, "maxiter": 150, "tol": 1e-8, "mutation": (0.5, 1.0),
           "recombination": 0.7, "polish": True}
"""The long DE's options (scipy's defaults: popsize 15, maxiter 1000, tol 0.01)."""
SEEDS = (0, 1, 2)
AT_BOUND = 1e-3  # scaled distance from a bound (or relative from the budget) counted as on it
SAME_VALUE = 1e-4  # relative: two end points this close with the same bounds are one basin


@dataclass(frozen=True, kw_only=True)
class Basin:
    """One end point the search reached: its value, design and the bounds it sits on.

    Attributes
    ----------
    value : float
        Objective value, in the row's units.
    damper : mapping of str to float
        Free parameters, SI units (kg, N/m, loss factors dimensionless).
    bounds : str
        The active bounds (``"k2 max, eta1 min, budget"``; ``"interior"`` if none),
        and the constraints an infeasible end point violates.
    found_by : str
        The methods that ended there.
    """

    value: float
    damper: Mapping[str, float]
    bounds: str
    found_by: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "damper", MappingProxyType(dict(self.damper)))


@dataclass(frozen=True, kw_only=True)
class BestKnown:
    """The best known optimum of one hard problem and the basins seen on the way.

    Attributes
    ----------
    problem : str
        Problem name (the file ``problems/hard/<problem>.toml``).
    value : float
        Best known objective value, in ``units``.
    units : str
        The objective's units.
    damper : mapping of str to float
        The best known design's free parameters, SI units.
    found_by : str
        The method that found it.
    seeds : tuple of int
        The long DE's seeds.
    basins : tuple of Basin
        Every distinct end point, best first, the infeasible ones last.
    """

    problem: str
    value: float
    units: str
    damper: Mapping[str, float]
    found_by: str
    seeds: tuple[int, ...] = SEEDS
    basins: tuple[Basin, ...] = field(default=(), compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "damper", MappingProxyType(dict(self.damper)))


def active_bounds(spec, damper) -> str:
    """Return the bounds ``damper`` sits on: ``"k2 max, eta1 min, budget"`` or ``"interior"``."""
    values = damper.values()
    out = []
    for v in spec.variables:
        z = v.to_scaled(values[v.name])
        if z <= AT_BOUND:
            out.append(f"{v.name} min")
        elif z >= 1 - AT_BOUND:
            out.append(f"{v.name} max")
    budget = spec.constraints.total_mass_max
    if budget is not None and damper.total_mass >= budget * (1 - AT_BOUND):
        out.append("budget")
    return ", ".join(out) or "interior"


def _solve(problem):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # the value is what counts here
        return railtune.solve(problem).damper


def long_de(spec, seed: int, **options) -> tuple[object, int]:
    """Return the long DE's design for ``seed`` and its number of merit calls."""
    merit = Counted(spec, penalty=True)
    res = differential_evolution(merit, [(0.0, 1.0)] * len(spec.variables), seed=seed,
                                 **{**LONG_DE, **options})
    return spec.damper_from_scaled(res.x), merit.calls


def search(problem, seeds=SEEDS, quick: bool = False, log=print) -> BestKnown:
    """Search ``problem`` (long multi-seed DE, IPOPT polish, railtune's own solves).

    Returns the row: the best feasible value and design, and every basin seen.
    """
    spec = problem.tuning
    ends: list[tuple[str, object]] = []
    clock = time.perf_counter()
    ends.append(("railtune.solve", _solve(problem)))
    if not quick:
        ends.append(("multistart (6)", _solve(with_start(problem, "multistart", starts=6))))
    options = {"popsize": 6, "maxiter": 5} if quick else {}
    for seed in seeds:
        damper, calls = long_de(spec, seed, **options)
        ends.append((f"long DE seed {seed}", damper))
        ends.append((f"IPOPT from long DE seed {seed}", _solve(started_at(problem, damper))))
        log(f"  {problem.name}: seed {seed}, {calls} merit calls, "
            f"{time.perf_counter() - clock:.0f} s", flush=True)
    basins: list[dict] = []
    for name, damper in ends:
        value, bounds = spec.value(damper), active_bounds(spec, damper)
        if not spec.feasible(damper):  # kept, so that where railtune ends is listed
            bounds += " (infeasible: " + "; ".join(spec.constraints.violations(damper)) + ")"
        same = [b for b in basins if b["bounds"] == bounds
                and abs(b["value"] - value) <= SAME_VALUE * abs(value)]
        if same:
            same[0]["found_by"].append(name)
            if spec.objective.merit(value) < spec.objective.merit(same[0]["value"]):
                same[0].update(value=value, damper=damper)
        else:
            basins.append({"value": value, "damper": damper, "bounds": bounds,
                           "found_by": [name]})
    basins.sort(key=lambda b: ("infeasible" in b["bounds"], spec.objective.merit(b["value"])))
    rows = tuple(Basin(value=b["value"], damper={n: float(b["damper"].values()[n])
                                                 for n in spec.names},
                       bounds=b["bounds"], found_by=", ".join(b["found_by"])) for b in basins)
    best = rows[0]
    return BestKnown(problem=problem.name, value=best.value, units=spec.objective.units,
                     damper=best.damper, found_by=best.found_by.split(", ")[0],
                     seeds=tuple(seeds), basins=rows)


def row_text(row: BestKnown) -> str:
    """Return ``row`` as Python source for :data:`BEST_KNOWN`."""
    def mapping(damper) -> str:
        return "{" + ", ".join(f'"{k}": {v:.10g}' for k, v in damper.items()) + "}"

    lines = [f'    BestKnown(problem="{row.problem}", value={row.value:.12g}, '
             f'units="{row.units}",',
             f"              damper={mapping(row.damper)},",
             f'              found_by="{row.found_by}", seeds={row.seeds!r},',
             "              basins=("]
    for b in row.basins:
        lines += [f"                  Basin(value={b.value:.12g}, bounds=\"{b.bounds}\",",
                  f"                        damper={mapping(b.damper)},",
                  f'                        found_by="{b.found_by}"),']
    lines.append("              )),")
    return "\n".join(lines)


def load(name: str):
    """Return the hard problem ``name`` (``hard-two-mass-peak``) or a problem file path."""
    path = Path(name)
    if path.suffix != ".toml":
        path = HARD / f"{name}.toml"
    if not path.exists():
        raise SystemExit(f"hard_catalogue: no problem {name!r} (looked for {path})")
    return railtune.load_problem(path)


def main(argv: list[str] | None = None) -> int:
    """Search every hard problem (or those named); print each row and its basins."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", help="hard problem names; default: all")
    parser.add_argument("--seeds", type=int, default=len(SEEDS),
                        help=f"long DE seeds 0..N-1 (default {len(SEEDS)})")
    parser.add_argument("--quick", action="store_true", help="a tiny DE (a smoke run)")
    parser.add_argument("--rows", action="store_true", help="print rows for BEST_KNOWN")
    args = parser.parse_args(argv)
    names = args.problems or sorted(p.stem for p in HARD.glob("*.toml"))
    known = {row.problem: row for row in BEST_KNOWN}
    print(f"Machine: {machine()}. Long DE: {LONG_DE}.")
    pasted = []
    for name in names:
        problem = load(name)
        clock = time.perf_counter()
        row = search(problem, range(args.seeds), quick=args.quick)
        old = known.get(name)
        moved = "" if old is None else (
            f"; catalogued {old.value:.10g}, gap of the new best "
            f"{gap(problem.tuning, row.value, old.value):+.3f} %")
        print(f"{name}: best {row.value:.10g} {row.units} by {row.found_by}{moved} "
              f"({time.perf_counter() - clock:.0f} s)")
        for b in row.basins:
            print(f"  {b.value:.10g} (+{gap(problem.tuning, b.value, row.value):.3f} %), "
                  f"{b.bounds}: {b.found_by}")
        pasted.append(row_text(row))
    if args.rows:
        print("\nBEST_KNOWN: tuple[BestKnown, ...] = (\n" + "\n".join(pasted) + "\n)")
    return 0


BEST_KNOWN: tuple[BestKnown, ...] = ()


def best_known(name: str) -> BestKnown | None:
    """Return the row of hard problem ``name``, or None."""
    return next((r for r in BEST_KNOWN if r.problem == name), None)


__all__ = ["BEST_KNOWN", "Basin", "BestKnown", "active_bounds", "best_known", "search"]

if __name__ == "__main__":
    sys.exit(main())
