"""Where the convex relaxation's time goes, stage by stage, on suite problems.

For each problem, in a fresh process (after one warm-up call of ``relax``, so
imports and caches are paid): the wall and CPU time of
``railtune.tuning.relaxation.relax(spec)``, best of ``--repeat``; then one
profiled call whose time is split into stages.  Stage times are inclusive (a
stage's callees count in it too) and the profiled call runs a little slower
than the timed ones:

- **model build**: ``convex.step_model``: the objectives' surrogates (their QR
  energy factors) and the cvxpy expressions;
- **canonicalisation**: cvxpy's ``compilation_time`` of each solve;
- **Clarabel**: the solver's own ``solve_time``;
- **DCP checks**: ``Problem.is_dcp``;
- **linearisation**: ``receptance_sensitivity``, the engine on dual numbers;
- **true-model runs**: ``Track.receptance``, the numpy engine (``spec.merit``
  and the candidates' evaluations; a batched run counts once);
- **candidates**: generating them (``cluster_candidates``,
  ``screen_candidates``: the models' ``from_natural_frequencies`` solves), the
  linearised ranking (``linear_merit`` / ``linear_merits``), the feasibility
  checks and the SLSQP repair (``repair_into_constraints``);
- **band grouping**: ``objectives.band_groups`` (inside the evaluations above).

It also records the last conic model's size (variables, rows, second-order
cones) and the relaxation's outcome (objective, note).

``--against DIR`` measures the railtune tree in ``DIR`` (for instance the code
before a change, ``git archive <commit> | tar -x -C DIR``) the same way,
problem by problem alternating with this tree, so that both see the same load
on a shared machine; the report puts them side by side.  ``--threads N`` sets
``OPENBLAS_NUM_THREADS`` for the measured processes (default: as inherited).

Run:  python -m benchmarks.bench_relaxation [PROBLEM ...] [--quick] [--repeat N]
                                            [--against DIR] [--threads N] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SUITE = ROOT / "problems" / "tuning"
DEFAULT = ("tune-d595-peak", "tune-d595-band-level", "tune-d595-decay-rate", "tune-mass-budget",
           "tune-robust-spacing", "tune-three-mass", "tune-parallel")

# (stage, module, attribute path): wrapped where they exist (the two trees differ)
STAGES = (
    ("model build", "railtune.tuning.relaxation.convex", "step_model"),
    ("linearisation (dual engine)", "railtune.derivatives.sensitivity",
     "receptance_sensitivity"),
    ("true-model runs (numpy engine)", "railtune.model.track", "Track.receptance"),
    ("spec.merit calls", "railtune.tuning.spec", "TuningSpec.merit"),
    ("cluster candidates", "railtune.tuning.relaxation.mapping", "cluster_candidates"),
    ("screen candidates", "railtune.tuning.relaxation.mapping", "screen_candidates"),
    ("linearised ranking", "railtune.tuning.relaxation.mapping", "linear_merit"),
    ("linearised ranking", "railtune.tuning.relaxation.evaluate", "linear_merits"),
    ("feasibility checks", "railtune.tuning.spec", "TuningSpec.feasible"),
    ("SLSQP repair", "railtune.tuning.relaxation.mapping", "repair_into_constraints"),
    ("band grouping", "railtune.tuning.objectives", "band_groups"),
)
SOLVER_STAGES = ("canonicalisation", "Clarabel", "DCP checks")


# -- the worker: runs in the measured tree ------------------------------------------------------


def _wrap(stages: dict, label: str, module: str, path: str) -> None:
    """Time ``module.path`` under ``label``, in every loaded module that bound it by name."""
    import importlib

    try:
        owner = importlib.import_module(module)
    except ImportError:
        return
    *outer, name = path.split(".")
    for part in outer:
        owner = getattr(owner, part, None)
    original = getattr(owner, name, None) if owner is not None else None
    if original is None:
        return

    def timed(*args, **kwargs):
        clock = time.perf_counter()
        try:
            return original(*args, **kwargs)
        finally:
            entry = stages.setdefault(label, [0.0, 0])
            entry[0] += time.perf_counter() - clock
            entry[1] += 1

    setattr(owner, name, timed)
    if not outer:  # functions imported by name elsewhere (from m import f)
        for other in list(sys.modules.values()):
            if other is not None and getattr(other, name, None) is original:
                setattr(other, name, timed)


def _wrap_solver(stages: dict, last: dict) -> None:
    import cvxpy as cp

    solve, is_dcp = cp.Problem.solve, cp.Problem.is_dcp

    def timed_solve(self, *args, **kwargs):
        result = solve(self, *args, **kwargs)
        for label, seconds in (("canonicalisation", self.compilation_time),
                               ("Clarabel", self.solver_stats.solve_time)):
            entry = stages.setdefault(label, [0.0, 0])
            entry[0] += seconds or 0.0
            entry[1] += 1
        last["problem"] = self
        return result

    def timed_dcp(self, *args, **kwargs):
        clock = time.perf_counter()
        try:
            return is_dcp(self, *args, **kwargs)
        finally:
            entry = stages.setdefault("DCP checks", [0.0, 0])
            entry[0] += time.perf_counter() - clock
            entry[1] += 1

    cp.Problem.solve, cp.Problem.is_dcp = timed_solve, timed_dcp


def _cone_sizes(problem) -> dict:
    import cvxpy as cp

    data = problem.get_problem_data(cp.CLARABEL)[0]
    dims = data["dims"]
    return {"variables": int(data["A"].shape[1]), "rows": int(data["A"].shape[0]),
            "nonzeros": int(data["A"].nnz), "second_order_cones": len(dims.soc),
            "cone_rows": int(sum(dims.soc)),
            "quadratic_objective": data.get("P") is not None and data["P"].nnz > 0}


def worker(name: str, repeat: int, step: int) -> dict:
    """Measure one problem in this process; return the figures (JSON-ready)."""
    import dataclasses

    import railtune
    from railtune.tuning.relaxation.relax import relax

    path = Path(name) if name.endswith(".toml") else SUITE / f"{name}.toml"
    spec = railtune.load_problem(path).tuning
    if step > 1:  # every step-th line (quick runs)
        scenarios = tuple(dataclasses.replace(s, case=dataclasses.replace(
            s.case, frequency=s.case.frequency[::step])) for s in spec.scenarios)
        spec = dataclasses.replace(spec, scenarios=scenarios)
    relax(spec)  # warm-up: imports, caches
    wall, cpu = [], []
    for _ in range(max(repeat, 1)):
        w0, c0 = time.perf_counter(), time.process_time()
        result = relax(spec)
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    stages: dict = {}
    last: dict = {}
    for label, module, attribute in STAGES:
        _wrap(stages, label, module, attribute)
    _wrap_solver(stages, last)
    clock = time.perf_counter()
    profiled = relax(spec)
    total = time.perf_counter() - clock
    return {"problem": path.stem, "wall": min(wall), "cpu": min(cpu), "profiled": total,
            "stages": stages, "size": _cone_sizes(last["problem"]) if last else {},
            "iterations": result.iterations, "objective": result.objective,
            "midpoint": result.midpoint_objective, "units": spec.objective.units,
            "note": profiled.note, "variables": len(spec.variables),
            "load": os.getloadavg()[0]}


# -- the driver ---------------------------------------------------------------------------------


def measure(tree: Path, name: str, repeat: int, step: int, threads: str | None) -> dict:
    """Run :func:`worker` for ``name`` in a fresh process on the railtune in ``tree``."""
    env = {**os.environ, "PYTHONPATH": str(tree)}
    if threads is not None:
        env["OPENBLAS_NUM_THREADS"] = threads
    proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--worker", name,
                           "--repeat", str(repeat), "--step", str(step)],
                          env=env, capture_output=True, text=True, check=False)
    if proc.returncode:
        raise SystemExit(f"bench_relaxation: {name} on {tree} failed:\n{proc.stderr}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.0f}"


def stage_table(rows: list[dict], label: str) -> list[str]:
    """Return the Markdown table of stage times (ms, calls) per problem."""
    stages = list(dict.fromkeys([s for s, _, _ in STAGES] + list(SOLVER_STAGES)))
    present = [s for s in stages if any(s in r["stages"] for r in rows)]
    out = [f"### Stages, {label} (one profiled call; ms, calls in brackets; inclusive)", "",
           "| stage | " + " | ".join(r["problem"] for r in rows) + " |",
           "|---|" + "---|" * len(rows)]
    for s in present:
        cells = []
        for r in rows:
            t, n = r["stages"].get(s, (0.0, 0))
            cells.append(f"{_ms(t)} ({n})" if n else "–")
        out.append(f"| {s} | " + " | ".join(cells) + " |")
    out.append("| **profiled call** | " + " | ".join(_ms(r["profiled"]) for r in rows) + " |")
    sizes = [r["size"] for r in rows]
    if all(sizes):
        out.append("| last model: variables / rows / SOC cones | "
                   + " | ".join(f"{z['variables']} / {z['rows']} / {z['second_order_cones']}"
                                + (" + QP" if z["quadratic_objective"] else "") for z in sizes)
                   + " |")
    return out


def report(pairs: list[tuple[dict, dict | None]], args, seconds: float) -> str:
    """Return the Markdown report."""
    from benchmarks.common import machine

    against = any(b is not None for _, b in pairs)
    out = ["# Where the relaxation's time goes", "",
           f"Machine: {machine(libraries=False)}; 1-minute load average "
           f"{min(a['load'] for a, _ in pairs):.1f}-{max(a['load'] for a, _ in pairs):.1f} "
           f"during the run (2 cores: above 2 the timings stretch). OPENBLAS_NUM_THREADS: "
           f"{args.threads or os.environ.get('OPENBLAS_NUM_THREADS', 'unset (OpenBLAS default)')}."
           f" Whole run {seconds:.0f} s"
           f"{' (--quick: one problem, every 4th frequency line)' if args.quick else ''}.", "",
           f"Time of `relax(spec)`: best of {args.repeat} calls after a warm-up, in a fresh "
           "process per problem" + (f"; *before* is the tree in `{args.against}`, measured "
                                    "alternately with this one (*after*)." if against else "."),
           "", "| problem | variables | " + ("before: wall / CPU (ms) | after: wall / CPU (ms) | "
                                             "after / before (CPU) | objective before | "
                                             "objective after |" if against else
                                             "wall / CPU (ms) | objective | midpoint |"),
           "|---|---|" + ("---|" * 5 if against else "---|" * 3)]
    for after, before in pairs:
        if against:
            out.append(f"| {after['problem']} | {after['variables']} | {_ms(before['wall'])} / "
                       f"{_ms(before['cpu'])} | {_ms(after['wall'])} / {_ms(after['cpu'])} | "
                       f"{after['cpu'] / before['cpu']:.2f} | {before['objective']:.6g} | "
                       f"{after['objective']:.6g} {after['units']} |")
        else:
            out.append(f"| {after['problem']} | {after['variables']} | {_ms(after['wall'])} / "
                       f"{_ms(after['cpu'])} | {after['objective']:.6g} {after['units']} | "
                       f"{after['midpoint']:.6g} |")
    if against:
        out += ["", f"Total CPU: before {sum(b['cpu'] for _, b in pairs):.2f} s, after "
                f"{sum(a['cpu'] for a, _ in pairs):.2f} s; wall: before "
                f"{sum(b['wall'] for _, b in pairs):.2f} s, after "
                f"{sum(a['wall'] for a, _ in pairs):.2f} s."]
    out.append("")
    if against:
        out += [*stage_table([b for _, b in pairs], "before"), ""]
    out += [*stage_table([a for a, _ in pairs], "after" if against else "this tree"), ""]
    out += ["### What each relaxation did", ""]
    for after, before in pairs:
        if before is not None:
            out.append(f"- {after['problem']}, before: {before['note']}")
        out.append(f"- {after['problem']}{', after' if against else ''}: {after['note']}")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> list[tuple[dict, dict | None]]:
    """Measure the problems and write ``relaxation.md``; return (this, against) per problem."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*", help=f"suite names; default: {', '.join(DEFAULT)}")
    parser.add_argument("--quick", action="store_true",
                        help="one problem (tune-d595-peak), every 4th line, one call")
    parser.add_argument("--repeat", type=int, default=None, help="timed calls (default 3)")
    parser.add_argument("--against", help="another railtune source tree to measure alongside")
    parser.add_argument("--threads", help="OPENBLAS_NUM_THREADS for the measured processes")
    parser.add_argument("--out-dir", help="default benchmarks/results (--quick: a temp dir)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--step", type=int, default=1, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.repeat or 1, args.step)))
        return []
    from benchmarks.common import output_dir

    args.repeat = args.repeat or (1 if args.quick else 3)
    names = args.problems or (["tune-d595-peak"] if args.quick else list(DEFAULT))
    step = 4 if args.quick else 1
    out_dir = output_dir(args.out_dir, args.quick)
    clock = time.perf_counter()
    pairs = []
    for name in names:
        after = measure(ROOT, name, args.repeat, step, args.threads)
        before = (measure(Path(args.against).resolve(), name, args.repeat, step, args.threads)
                  if args.against else None)
        print(f"{after['problem']}: {_ms(after['wall'])} ms wall, {_ms(after['cpu'])} ms CPU"
              + (f" (against: {_ms(before['wall'])} ms wall, {_ms(before['cpu'])} ms CPU)"
                 if before else ""), flush=True)
        pairs.append((after, before))
    text = report(pairs, args, time.perf_counter() - clock)
    (out_dir / "relaxation.md").write_text(text)
    print(text)
    print(f"wrote {out_dir / 'relaxation.md'}")
    return pairs


if __name__ == "__main__":
    main()
