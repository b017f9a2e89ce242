"""Best known optima of the hard problems (``problems/hard/*.toml``) and the search behind them.

The hard problems are multimodal by construction (every damper parameter free, a mass
budget, peak and band-level objectives, two-mass, three-mass and parallel models, tight and
loose bounds), so no single IPOPT run is trusted for their best known value.  Each row of
:data:`BEST_KNOWN` comes from :func:`search`, on the exact numpy evaluator (``spec.value``,
every line of the problem's grid):

- a **long multi-seed DE**: scipy's ``differential_evolution`` on the penalised merit of
  ``bench_solvers`` (an infeasible damper costs ``merit + 1000 |merit|``) over the scaled
  variables, for each seed, with a larger population than scipy's default and a
  tolerance (1e-8) that lets it run all its generations, where the default 0.01 stops it
  after a few (:data:`LONG_DE`), and its L-BFGS-B polish;
- **IPOPT polish** from each DE design: ``railtune.solve`` with ``start = "given"`` at it;
- ``railtune.solve`` as shipped (the relaxation start) and with ``start = "multistart"``
  (six starts), so that the basins IPOPT itself ends in are listed too.

The best feasible value of all of these is the row's value; every distinct end point is a
:class:`Basin`, named by the bounds it sits on (``k2 max``: k2 at its upper bound;
``budget``: the total-mass budget spent), its best value kept; end points within 1e-4
(relative) of each other count as one basin.  ``bench_hard`` measures railtune and DE
against these rows.

Run:  python -m benchmarks.hard_catalogue [PROBLEM ...] [--seeds N] [--quick] [--rows]
(``--rows`` prints the rows to paste here; a few minutes per problem on two cores.)
"""

from __future__ import annotations

import argparse
import sys
import textwrap
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from scipy.optimize import differential_evolution

import railtune
from benchmarks.bench_solvers import Counted, gap
from benchmarks.catalogue import started_at, timed_solve
from benchmarks.common import machine, with_start

HARD = Path(__file__).resolve().parent.parent / "problems" / "hard"
LONG_DE = {"popsize": 20, "maxiter": 150, "tol": 1e-8, "mutation": (0.5, 1.0),
           "recombination": 0.7, "polish": True}
"""The long DE's options (scipy's defaults: popsize 15, maxiter 1000, tol 0.01)."""
SEEDS = (0, 1, 2)
AT_BOUND = 1e-3  # scaled distance from a bound (or relative from the budget) counted as on it
SAME_VALUE = 1e-4  # relative: end points this close are one basin (its best one's bounds;
# a bound met to 1e-3 at one end and not at another must not split a basin)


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
    ends.append(("railtune.solve", timed_solve(problem)["damper"]))
    if not quick:
        multistart = with_start(problem, "multistart", starts=6)
        ends.append(("multistart (6)", timed_solve(multistart)["damper"]))
    options = {"popsize": 6, "maxiter": 5} if quick else {}
    for seed in seeds:
        damper, calls = long_de(spec, seed, **options)
        ends.append((f"long DE seed {seed}", damper))
        polished = timed_solve(started_at(problem, damper))["damper"]
        ends.append((f"IPOPT from long DE seed {seed}", polished))
        log(f"  {problem.name}: seed {seed}, {calls} merit calls, "
            f"{time.perf_counter() - clock:.0f} s", flush=True)
    basins: list[dict] = []
    for name, damper in ends:
        value, bounds = spec.value(damper), active_bounds(spec, damper)
        if not spec.feasible(damper):  # kept, so that where railtune ends is listed
            bounds += " (infeasible: " + "; ".join(spec.constraints.violations(damper)) + ")"
        same = [b for b in basins if ("infeasible" in b["bounds"]) == ("infeasible" in bounds)
                and abs(b["value"] - value) <= SAME_VALUE * abs(value)]
        if same:
            same[0]["found_by"].append(name)
            if spec.objective.merit(value) < spec.objective.merit(same[0]["value"]):
                same[0].update(value=value, damper=damper, bounds=bounds)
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


def _mapping(head: str, damper, indent: int) -> list[str]:
    """Return ``head{"k": v, ...},`` wrapped at 100 columns, continuation lines indented."""
    items = [f'"{k}": {v:.10g}' for k, v in damper.items()]
    lines, line = [], head + "{"
    for i, item in enumerate(items):
        item += "}," if i == len(items) - 1 else ","
        if len(line) + len(item) + 1 > 100:
            lines.append(line)
            line = " " * indent + item
        else:
            line += ("" if line.endswith("{") else " ") + item
    return [*lines, line]


def _text(head: str, text: str, indent: int) -> list[str]:
    """Return ``head("..." "..."),`` wrapped at 100 columns."""
    chunks = textwrap.wrap(text, 100 - indent - 4, drop_whitespace=False) or [""]
    if len(chunks) == 1:
        return [f'{head}"{chunks[0]}",']
    return [f'{head}("{chunks[0]}"', *(" " * indent + f'"{c}"' for c in chunks[1:-1]),
            " " * indent + f'"{chunks[-1]}"),']


def row_text(row: BestKnown) -> str:
    """Return ``row`` as Python source for :data:`BEST_KNOWN`."""
    lines = [f'    BestKnown(problem="{row.problem}", value={row.value:.12g}, '
             f'units="{row.units}",',
             *_mapping("              damper=", row.damper, 22),
             *_text("              found_by=", row.found_by, 24),
             f"              seeds={row.seeds!r},",
             "              basins=("]
    for b in row.basins:
        lines += [f"                  Basin(value={b.value:.12g},",
                  *_text("                        bounds=", b.bounds, 32),
                  *_mapping("                        damper=", b.damper, 32),
                  *_text("                        found_by=", b.found_by, 34)]
        lines[-1] = lines[-1][:-1] + "),"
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


# Rows printed by ``python -m benchmarks.hard_catalogue --rows`` (seeds 0-2, LONG_DE as above;
# AMD EPYC, 2 cores shared with other work, numpy 2.4.6, scipy 1.17.1, casadi 3.8.2, railtune at
# commit 85b2b4b), basins within SAME_VALUE of each other merged.  railtune.solve's basin is
# the one of that commit; a solve that changes it leaves the best known as it is.
BEST_KNOWN: tuple[BestKnown, ...] = (
    BestKnown(problem="hard-parallel-peak", value=1.18829397616e-08, units="m/N",
              damper={"m1": 4.149593373, "m2": 2.714406707, "m3": 0.3, "k1": 1560492.107,
                      "k2": 1020777.185, "k3": 1000000},
              found_by="railtune.solve",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=1.18829397616e-08,
                        bounds="m3 min, k3 min, budget",
                        damper={"m1": 4.149593373, "m2": 2.714406707, "m3": 0.3, "k1": 1560492.107,
                                "k2": 1020777.185, "k3": 1000000},
                        found_by="railtune.solve, multistart (6)"),
                  Basin(value=1.21473261335e-08,
                        bounds="m2 max, m3 min, k1 min, k3 min, budget",
                        damper={"m1": 0.8639998984, "m2": 6, "m3": 0.3, "k1": 1000000,
                                "k2": 2259671.328, "k3": 1000000},
                        found_by=("IPOPT from long DE seed 0, long DE seed 1, IPOPT from long DE "
                                  "seed 1, IPOPT from long DE seed 2, long DE seed 0, long DE "
                                  "seed 2")),
              )),
    BestKnown(problem="hard-three-mass-peak", value=1.13482700525e-08, units="m/N",
              damper={"m1": 1.109587828, "m2": 2.56299969, "m3": 0.3274125218, "k1": 1671300.766,
                      "k2": 299957275.8, "k3": 299145630.3, "eta1": 0.1035678318,
                      "eta2": 0.4999921797, "eta3": 0.4332635449},
              found_by="IPOPT from long DE seed 1",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=1.13482700525e-08,
                        bounds="k2 max, k3 max, eta2 max, budget",
                        damper={"m1": 1.109587828, "m2": 2.56299969, "m3": 0.3274125218,
                                "k1": 1671300.766, "k2": 299957275.8, "k3": 299145630.3,
                                "eta1": 0.1035678318, "eta2": 0.4999921797, "eta3": 0.4332635449},
                        found_by="IPOPT from long DE seed 1"),
                  Basin(value=1.13522258749e-08,
                        bounds="budget",
                        damper={"m1": 1.241290353, "m2": 2.119273914, "m3": 0.6372348235,
                                "k1": 1683598.794, "k2": 147405733, "k3": 12391778.67,
                                "eta1": 0.1012823297, "eta2": 0.3010123922, "eta3": 0.146952038},
                        found_by="long DE seed 0, long DE seed 2"),
                  Basin(value=1.13538018281e-08,
                        bounds="interior",
                        damper={"m1": 1.07435317, "m2": 2.503296591, "m3": 0.4107017728,
                                "k1": 1677651.185, "k2": 125244866, "k3": 17658902.61,
                                "eta1": 0.1010285928, "eta2": 0.3140630311, "eta3": 0.3167488264},
                        found_by="long DE seed 1"),
                  Basin(value=1.13485604648e-08,
                        bounds="k2 max, budget (infeasible: total mass 4 kg > 4 kg)",
                        damper={"m1": 1.650042031, "m2": 1.702434598, "m3": 0.6475982708,
                                "k1": 1670405.801, "k2": 299999976.3, "k3": 165648521.3,
                                "eta1": 0.1039859735, "eta2": 0.3825882198, "eta3": 0.3213109001},
                        found_by="IPOPT from long DE seed 0"),
                  Basin(value=1.13620295765e-08,
                        bounds="budget (infeasible: total mass 4.001 kg > 4 kg)",
                        damper={"m1": 0.3898879452, "m2": 3.171193999, "m3": 0.4401560174,
                                "k1": 1747501.582, "k2": 30196525.24, "k3": 12702838.91,
                                "eta1": 0.104974997, "eta2": 0.08606974989, "eta3": 0.3219244795},
                        found_by="IPOPT from long DE seed 2"),
                  Basin(value=1.14459042593e-08,
                        bounds="budget (infeasible: total mass 4 kg > 4 kg)",
                        damper={"m1": 0.4347268287, "m2": 0.3441119746, "m3": 3.221175717,
                                "k1": 1752368.526, "k2": 39723530.83, "k3": 293623914.7,
                                "eta1": 0.07630850389, "eta2": 0.1923143653, "eta3": 0.2548909501},
                        found_by="multistart (6)"),
                  Basin(value=1.14545459709e-08,
                        bounds=("m1 min, eta2 max, eta3 min, budget (infeasible: total mass 4.001"
                                " kg > 4 kg)"),
                        damper={"m1": 0.300000349, "m2": 0.6037725986, "m3": 3.096780883,
                                "k1": 1709279.921, "k2": 144884600.6, "k3": 261343428.5,
                                "eta1": 0.07614399099, "eta2": 0.4999994328, "eta3": 0.05041841859},
                        found_by="railtune.solve"),
              )),
    BestKnown(problem="hard-three-mass-peak-wide", value=1.01545200448e-08, units="m/N",
              damper={"m1": 6, "m2": 0.3282528184, "m3": 0.8357470738, "k1": 3327687.065,
                      "k2": 1771237.178, "k3": 1000000, "eta1": 0.05, "eta2": 0.4999999784,
                      "eta3": 0.4999999979},
              found_by="multistart (6)",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=1.01545200448e-08,
                        bounds="m1 max, k3 min, eta1 min, eta2 max, eta3 max, budget",
                        damper={"m1": 6, "m2": 0.3282528184, "m3": 0.8357470738, "k1": 3327687.065,
                                "k2": 1771237.178, "k3": 1000000, "eta1": 0.05,
                                "eta2": 0.4999999784, "eta3": 0.4999999979},
                        found_by="multistart (6), IPOPT from long DE seed 1"),
                  Basin(value=1.01812687738e-08,
                        bounds="k2 min, eta1 min, eta2 max, budget",
                        damper={"m1": 5.888287873, "m2": 0.5954262419, "m3": 0.6802867038,
                                "k1": 3365964.333, "k2": 1000000, "k3": 25984408.03, "eta1": 0.05,
                                "eta2": 0.5, "eta3": 0.3648552763},
                        found_by="railtune.solve"),
                  Basin(value=1.01823359439e-08,
                        bounds="m1 min, k2 max, k3 min, eta1 min, eta2 min, eta3 max, budget",
                        damper={"m1": 0.3000001993, "m2": 5.578570851, "m3": 1.285429021,
                                "k1": 3401548.022, "k2": 299999834.9, "k3": 1000000, "eta1": 0.05,
                                "eta2": 0.05, "eta3": 0.5},
                        found_by="IPOPT from long DE seed 2, IPOPT from long DE seed 0"),
                  Basin(value=1.02931130903e-08,
                        bounds="budget",
                        damper={"m1": 2.358925226, "m2": 3.779930869, "m3": 1.021279022,
                                "k1": 2998092.359, "k2": 169134380.6, "k3": 87778807.13,
                                "eta1": 0.1386755318, "eta2": 0.4496414249, "eta3": 0.1931125135},
                        found_by="long DE seed 0"),
                  Basin(value=1.0298966699e-08,
                        bounds="interior",
                        damper={"m1": 1.848724856, "m2": 0.4205664934, "m3": 4.867352119,
                                "k1": 3094750.766, "k2": 37994770.68, "k3": 284548833.8,
                                "eta1": 0.1347427399, "eta2": 0.3457669145, "eta3": 0.2427142629},
                        found_by="long DE seed 1, long DE seed 2"),
              )),
    BestKnown(problem="hard-two-mass-band-level", value=-167.681654805, units="dB re 1 m/N",
              damper={"m1": 3.499999995, "m2": 0.5000000447, "k1": 150110598.4, "k2": 299999969.1,
                      "eta1": 0.05, "eta2": 0.05000000487},
              found_by="multistart (6)",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=-167.681654805,
                        bounds="m2 min, k2 max, eta1 min, eta2 min, budget",
                        damper={"m1": 3.499999995, "m2": 0.5000000447, "k1": 150110598.4,
                                "k2": 299999969.1, "eta1": 0.05, "eta2": 0.05000000487},
                        found_by=("multistart (6), IPOPT from long DE seed 0, IPOPT from long DE "
                                  "seed 1, IPOPT from long DE seed 2, long DE seed 0, long DE "
                                  "seed 2, long DE seed 1")),
                  Basin(value=-167.549437434,
                        bounds="m2 min, eta1 min, eta2 max, budget",
                        damper={"m1": 3.500000051, "m2": 0.5, "k1": 76105870.58, "k2": 5264377.362,
                                "eta1": 0.05, "eta2": 0.5},
                        found_by="railtune.solve"),
              )),
    BestKnown(problem="hard-two-mass-peak", value=1.13482698444e-08, units="m/N",
              damper={"m1": 3.49706862, "m2": 0.5029314202, "k1": 1667127.875, "k2": 297501107.8,
                      "eta1": 0.1044826578, "eta2": 0.4995301927},
              found_by="long DE seed 0",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=1.13482698444e-08,
                        bounds="budget",
                        damper={"m1": 3.49706862, "m2": 0.5029314202, "k1": 1667127.875,
                                "k2": 297501107.8, "eta1": 0.1044826578, "eta2": 0.4995301927},
                        found_by=("long DE seed 0, long DE seed 1, long DE seed 2, IPOPT from "
                                  "long DE seed 2, multistart (6), IPOPT from long DE seed 0, "
                                  "IPOPT from long DE seed 1")),
                  Basin(value=1.14545225495e-08,
                        bounds="k2 max, budget (infeasible: total mass 4 kg > 4 kg)",
                        damper={"m1": 1.827333934, "m2": 2.172685949, "k1": 1691146.756,
                                "k2": 300000000, "eta1": 0.07857786612, "eta2": 0.474869909},
                        found_by="railtune.solve"),
              )),
    BestKnown(problem="hard-two-mass-peak-high", value=4.04777156492e-09, units="m/N",
              damper={"m1": 3.500000052, "m2": 0.5, "k1": 32437070.38, "k2": 4082968.139,
                      "eta1": 0.05, "eta2": 0.5},
              found_by="multistart (6)",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=4.04777156492e-09,
                        bounds="m2 min, eta1 min, eta2 max, budget",
                        damper={"m1": 3.500000052, "m2": 0.5, "k1": 32437070.38, "k2": 4082968.139,
                                "eta1": 0.05, "eta2": 0.5},
                        found_by="multistart (6), IPOPT from long DE seed 1"),
                  Basin(value=4.06583994733e-09,
                        bounds="eta2 max, budget",
                        damper={"m1": 3.498384407, "m2": 0.5015330435, "k1": 32401757.31,
                                "k2": 4107693.698, "eta1": 0.05411007842, "eta2": 0.4999300195},
                        found_by="long DE seed 1"),
                  Basin(value=4.0671392816e-09,
                        bounds="m2 min, eta1 min, budget",
                        damper={"m1": 3.500000052, "m2": 0.5, "k1": 35248109.22, "k2": 4634960.186,
                                "eta1": 0.05, "eta2": 0.3706394527},
                        found_by="railtune.solve"),
                  Basin(value=4.3280170344e-09,
                        bounds="budget",
                        damper={"m1": 2.959574937, "m2": 1.040073415, "k1": 30495919.64,
                                "k2": 151548037.6, "eta1": 0.2118285711, "eta2": 0.4914664842},
                        found_by="long DE seed 0, long DE seed 2"),
                  Basin(value=4.59570386619e-09,
                        bounds="m2 min, k2 min, eta2 min, budget",
                        damper={"m1": 3.500000052, "m2": 0.5, "k1": 24804036.04, "k2": 1000000,
                                "eta1": 0.1932973925, "eta2": 0.05},
                        found_by="IPOPT from long DE seed 2"),
                  Basin(value=5.9722194517e-09,
                        bounds="k2 min, eta2 min, budget",
                        damper={"m1": 0.9364253349, "m2": 3.0635747, "k1": 5318495.781,
                                "k2": 1000000, "eta1": 0.1160784036, "eta2": 0.05},
                        found_by="IPOPT from long DE seed 0"),
              )),
    BestKnown(problem="hard-two-mass-peak-loose", value=1.10371117496e-08, units="m/N",
              damper={"m1": 3.797022198, "m2": 0.2029778421, "k1": 1753780.415, "k2": 100000,
                      "eta1": 0.01, "eta2": 0.426890941},
              found_by="railtune.solve",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=1.10371117496e-08,
                        bounds="k2 min, eta1 min, budget",
                        damper={"m1": 3.797022198, "m2": 0.2029778421, "k1": 1753780.415,
                                "k2": 100000, "eta1": 0.01, "eta2": 0.426890941},
                        found_by="railtune.solve, multistart (6), IPOPT from long DE seed 0"),
                  Basin(value=1.13482694639e-08,
                        bounds="budget",
                        damper={"m1": 0.5385689498, "m2": 3.46143109, "k1": 1669262.347,
                                "k2": 552210345.8, "eta1": 0.1034864665, "eta2": 0.9974455114},
                        found_by="long DE seed 0, long DE seed 2, IPOPT from long DE seed 2"),
                  Basin(value=1.13496584697e-08,
                        bounds="budget",
                        damper={"m1": 2.194418322, "m2": 1.803864235, "k1": 1699628.971,
                                "k2": 15584260.92, "eta1": 0.09603420142, "eta2": 0.5242355871},
                        found_by="long DE seed 1"),
                  Basin(value=1.14421803971e-08,
                        bounds="budget (infeasible: total mass 4.027 kg > 4 kg)",
                        damper={"m1": 2.971546704, "m2": 1.055846403, "k1": 1675363.706,
                                "k2": 15686078.31, "eta1": 0.1011893088, "eta2": 0.6807938674},
                        found_by="IPOPT from long DE seed 1"),
              )),
    BestKnown(problem="hard-two-mass-peak-tight", value=1.13483181483e-08, units="m/N",
              damper={"m1": 2.999999162, "m2": 1.000000877, "k1": 1675552.487, "k2": 19999988.9,
                      "eta1": 0.1035169023, "eta2": 0.2999997775},
              found_by="railtune.solve",
              seeds=(0, 1, 2),
              basins=(
                  Basin(value=1.13483181483e-08,
                        bounds="m1 max, m2 min, k2 max, eta2 max, budget",
                        damper={"m1": 2.999999162, "m2": 1.000000877, "k1": 1675552.487,
                                "k2": 19999988.9, "eta1": 0.1035169023, "eta2": 0.2999997775},
                        found_by=("railtune.solve, multistart (6), IPOPT from long DE seed 0, "
                                  "IPOPT from long DE seed 1, IPOPT from long DE seed 2, long DE "
                                  "seed 1, long DE seed 2")),
                  Basin(value=1.1352422265e-08,
                        bounds="budget",
                        damper={"m1": 1.523204126, "m2": 2.474299548, "k1": 1811439.287,
                                "k2": 8255105.41, "eta1": 0.09336320633, "eta2": 0.2183366104},
                        found_by="long DE seed 0"),
              )),
)


def best_known(name: str) -> BestKnown | None:
    """Return the row of hard problem ``name``, or None."""
    return next((r for r in BEST_KNOWN if r.problem == name), None)


__all__ = ["BEST_KNOWN", "Basin", "BestKnown", "active_bounds", "best_known", "search"]

if __name__ == "__main__":
    sys.exit(main())
