"""The hard problems: railtune and DE measured against the best known optimum.

For every hard problem (``problems/hard/*.toml``: multimodal by construction, every damper
parameter free under a mass budget; best known value and basins from
``benchmarks.hard_catalogue``, a long multi-seed DE polished by IPOPT) and, for the
comparison, the paper's two-variable problems ``tune-d595-peak`` and ``tune-d595-band-level``
(best known from ``tests/optima.py``), in one process on the same numpy evaluator
(``spec.value``):

- **railtune**: ``railtune.solve`` as shipped (IPOPT from the convex relaxation): its value,
  gap to the best known, wall time of the whole call, and the bounds its design sits on;
- **DE (defaults)**: scipy's ``differential_evolution`` with its defaults, seed 0 and the
  polish, on the penalised merit (``bench_solvers.run_de``): gap and time;
- **DE to railtune's value**: the same DE without its convergence test, stopped once its
  best is within 0.05 % of railtune's value (``bench_scaling_nlp.run_de_to_target``, capped
  at 60 s): the time DE needs to get as close to the best known as railtune did.

The gap is ``(value - best) / |best|`` (band levels: in band energy,
``10^(delta_dB/10) - 1``).  The targets read: on every problem with four or more free
variables railtune within 0.5 % of the best known and at least 3x faster than DE to
railtune's value; on the two-variable problems no slower than DE (defaults).  Writes
``hard.md``.

Run:  python -m benchmarks.bench_hard [PROBLEM ...] [--quick] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import time
from pathlib import Path

import numpy as np

import railtune
from benchmarks.bench_scaling_nlp import CAP_S, run_de_to_target
from benchmarks.bench_solvers import gap, run_de
from benchmarks.catalogue import load_optima, timed_solve
from benchmarks.common import SUITE, coarsen, machine, output_dir
from benchmarks.hard_catalogue import HARD, active_bounds, best_known

PAPER = ("tune-d595-peak", "tune-d595-band-level")
"""The paper's two-variable problems, against which 'no slower than DE' is read."""
WITHIN = 0.5  # %: "within 0.5 % of the best known"
FASTER = 3.0  # railtune at least this many times faster than DE to its value
ROOT = Path(__file__).resolve().parent.parent


def _commit() -> str:
    """Return the measured tree's commit (and '+ changes' if it has uncommitted ones)."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, text=True,
                              capture_output=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "railtune"], cwd=ROOT,
                               text=True, capture_output=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + (" + uncommitted changes to railtune/" if dirty else "")


def problems(names: list[str], quick: bool) -> list[tuple[object, float | None, tuple]]:
    """Return (problem, best known value or None, catalogued basins) for each problem."""
    if quick:
        names = names or ["hard-two-mass-peak"]
    elif not names:
        names = [*sorted(p.stem for p in HARD.glob("*.toml")), *PAPER]
    optima = {row.problem: row for row in load_optima().OPTIMA}
    out = []
    for name in names:
        hard = HARD / f"{name}.toml"
        problem = railtune.load_problem(hard if hard.exists() else SUITE / f"{name}.toml")
        if quick:  # every 4th line: the catalogued optimum is not this problem's
            out.append((coarsen(problem, 4), None, ()))
            continue
        row = best_known(name)
        if row is not None:
            out.append((problem, row.value, row.basins))
        else:
            out.append((problem, optima[name].value if name in optima else None, ()))
    return out


def run(problem, best: float | None, quick: bool) -> dict:
    """Run railtune, DE (defaults) and DE to railtune's value on ``problem``."""
    spec = problem.tuning
    rows = {"railtune": timed_solve(problem),
            "DE": run_de(spec, polish=True, maxiter=5 if quick else 1000)}
    target = spec.merit(rows["railtune"]["damper"])
    rows["DE to railtune"] = run_de_to_target(spec, target, 2.0 if quick else CAP_S)
    for r in rows.values():
        r["value"] = spec.value(r["damper"])
        r["feasible"] = spec.feasible(r["damper"])
        r["bounds"] = active_bounds(spec, r["damper"])
    if best is None:  # the best of the run (quick, or a problem without a row)
        best = min((r["value"] for r in rows.values() if r["feasible"]),
                   key=spec.objective.merit, default=rows["railtune"]["value"])
    for r in rows.values():
        r["gap"] = _gap(spec, r["value"], best)
    return {"problem": problem, "best": best, "rows": rows}


def _gap(spec, value: float, best: float) -> float:
    """Return the gap (%) of objective ``value`` to ``best`` (band levels: in band energy)."""
    return gap(spec, spec.objective.merit(value), spec.objective.merit(best))


def _speed(r: dict, rows: dict) -> float:
    return r["seconds"] / rows["railtune"]["seconds"]


def _mark(r: dict) -> str:
    return "" if r["feasible"] else " (infeasible)"


def report(results: list[dict], basins: dict, seconds: float, quick: bool,
           load: float) -> str:
    """Return the Markdown report (``load``: the 1-minute load average at the start)."""
    lines = ["# The hard problems: railtune and DE against the best known", "",
             f"Machine: {machine()}. railtune at commit {_commit()}. 1-minute load average "
             f"{load:.2f} at the start, {os.getloadavg()[0]:.2f} at the end. Total {seconds:.0f} s."
             + (" Quick run: every 4th line, gaps to the best of the run." if quick else ""),
             "", "Gap: to the best known value (`benchmarks/hard_catalogue.py`; the "
             "two-variable problems: `tests/optima.py`), relative (band levels: in band "
             "energy). Speed-up: DE's time to come within 0.05 % of railtune's value over "
             "railtune's time (`>`: DE had not arrived at the cap; the two-variable "
             "problems: DE at its defaults over railtune's time). "
             "Bounds: those railtune's design sits on.", "",
             "| problem | free | best known | railtune: gap (%) / time (s) | DE (defaults): "
             "gap (%) / time (s) | DE to railtune's value: time (s) | speed-up | "
             "railtune's bounds |", "|---|---|---|---|---|---|---|---|"]
    for res in results:
        spec, r = res["problem"].tuning, res["rows"]
        rt, de, to = r["railtune"], r["DE"], r["DE to railtune"]
        n = len(spec.variables)
        ratio = (to if n >= 4 else de)["seconds"] / rt["seconds"]
        arrived = "" if to["status"].startswith("within") else " (not reached)"
        above = "" if n < 4 or not arrived else "> "
        lines.append(
            f"| {res['problem'].name} | {n} | {res['best']:.6g} {spec.objective.units} | "
            f"{rt['gap']:.2f} / {rt['seconds']:.2f}{_mark(rt)} | "
            f"{de['gap']:.2f} / {de['seconds']:.2f}{_mark(de)} | "
            f"{to['seconds']:.2f}{arrived} | {above}{ratio:.1f}x | {rt['bounds']} |")
    many = [res for res in results if len(res["problem"].tuning.variables) >= 4]
    few = [res for res in results if len(res["problem"].tuning.variables) < 4]
    lines.append("")
    if many:
        close = [res for res in many if res["rows"]["railtune"]["gap"] <= WITHIN
                 and res["rows"]["railtune"]["feasible"]]
        ratios = [res["rows"]["DE to railtune"]["seconds"] / res["rows"]["railtune"]["seconds"]
                  for res in many]
        far = [f"{res['problem'].name} ({res['rows']['railtune']['gap']:.2f} %"
               f"{_mark(res['rows']['railtune'])})" for res in many if res not in close]
        lines += [
            f"- Four or more free variables: railtune within {WITHIN} % of the best known on "
            f"{len(close)} of {len(many)}" + (f"; not on {', '.join(far)}" if far else "") + ".",
            f"- At least {FASTER:.0f}x faster than DE to railtune's value on "
            f"{sum(x >= FASTER for x in ratios)} of {len(many)} (speed-up "
            f"{min(ratios):.1f}-{max(ratios):.1f}x, median {np.median(ratios):.1f}x).",
            "- DE at its defaults within 0.5 % of the best known on "
            f"{sum(res['rows']['DE']['gap'] <= WITHIN for res in many)} of {len(many)} "
            f"(largest gap {max(res['rows']['DE']['gap'] for res in many):.2f} %)."]
    if few:
        speeds = [f"{res['problem'].name} {_speed(res['rows']['DE'], res['rows']):.2f}x"
                  for res in few]
        lines.append("- Two free variables: DE (defaults) time / railtune time "
                     + ", ".join(speeds) + " (no slower than DE: 1.00x or more).")
    lines += ["", "## Basins seen", "",
              "Every end point of the catalogue's search (long DE of several seeds, IPOPT "
              "from each of its designs, railtune.solve and a 6-start multistart), by the "
              "bounds it sits on (`budget`: the mass budget spent), and where this run's "
              "railtune and DE (defaults) ended.", ""]
    for res in results:
        spec, r = res["problem"].tuning, res["rows"]
        caught = basins.get(res["problem"].name, ())
        if not caught:
            continue
        lines += [f"### {res['problem'].name}", "", "| value | gap (%) | bounds | found by |",
                  "|---|---|---|---|"]
        lines += [f"| {b.value:.6g} | {_gap(spec, b.value, res['best']):.2f} | {b.bounds} | "
                  f"{b.found_by} |" for b in caught]
        lines += ["", f"This run: railtune {r['railtune']['value']:.6g} ({r['railtune']['bounds']}"
                  f"{_mark(r['railtune'])}, {r['railtune']['status']}); DE (defaults) "
                  f"{r['DE']['value']:.6g} ({r['DE']['bounds']}{_mark(r['DE'])}).", ""]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> list[dict]:
    """Run every problem, write ``hard.md``, return the results."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", help="problem names (hard-two-mass-peak, "
                        "tune-d595-peak); default: every hard problem and the two paper ones")
    parser.add_argument("--quick", action="store_true",
                        help="one problem on every 4th line, short DE runs")
    parser.add_argument("--out-dir", help="where hard.md goes (default benchmarks/results; "
                        "--quick: a temporary directory)")
    args = parser.parse_args(argv)
    out = output_dir(args.out_dir, args.quick)
    clock, load = time.perf_counter(), os.getloadavg()[0]
    results, basins = [], {}
    for problem, best, caught in problems(args.problems, args.quick):
        res = run(problem, best, args.quick)
        results.append(res)
        basins[problem.name] = caught
        r = res["rows"]
        print(f"{problem.name}: " + "; ".join(
            f"{k} {v['seconds']:.2f} s, gap {v['gap']:.2f} %" for k, v in r.items()),
            flush=True)
    text = report(results, basins, time.perf_counter() - clock, args.quick, load)
    (out / "hard.md").write_text(text + "\n")
    print(f"wrote {out / 'hard.md'}")
    return results


if __name__ == "__main__":
    main()
