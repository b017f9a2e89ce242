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
on a shared machine; the report puts them side by side.  ``--rounds N``
alternates N times and keeps each tree's fastest process (its profile too).
``--threads N`` sets ``OPENBLAS_NUM_THREADS`` for the measured processes
(default: as inherited).

Run:  python -m benchmarks.bench_relaxation [PROBLEM ...] [--quick] [--repeat N] [--rounds N]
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
    ("band grouping", "railtune.objectives.base", "band_groups"),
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


def dpp_probe(name: str = "tune-d595-peak", steps: int = 5) -> dict:
    """Time cvxpy's canonicalisation of the peak's step model: rebuilt per step, or DPP.

    The model of every line (the relaxation's before the working set) at the
    start point, solved ``steps`` times: built anew each time (what the
    relaxation does), and built once with ``cp.Parameter`` s for the
    linearisation's data and the trust-region centre and radius (DPP:
    canonicalised once, then only the parameters are mapped).
    """
    import cvxpy as cp
    import numpy as np

    import railtune
    from railtune.tuning.relaxation.convex import step_model
    from railtune.tuning.relaxation.grid import GridDamper, absorber_grid, mass_range
    from railtune.tuning.relaxation.linearise import linearise
    from railtune.tuning.relaxation.mapping import project_into_box
    from railtune.tuning.relaxation.modal import on_grid

    spec = railtune.load_problem(SUITE / f"{name}.toml").tuning
    midpoint = project_into_box(spec, spec.midpoint())
    freqs, masses, _ = midpoint.modes()
    grid_hz = absorber_grid(spec, 40, 1.25)
    mass = mass_range(spec)
    w0 = on_grid(freqs, masses, grid_hz)
    grid = GridDamper(grid_hz=grid_hz, weights=w0, eta=0.3)
    merit = spec.merit(grid)
    lin = linearise(spec, spec.scenarios[0], grid, 1.0)
    scale = float(np.sqrt(np.mean(np.abs(lin.alpha) ** 2)))
    lin = linearise(spec, spec.scenarios[0], grid, scale)
    rebuilt = []
    for _ in range(steps):
        clock = time.perf_counter()
        problem, _ = step_model(spec, [lin], w0, 1.0, mass, scale, merit)
        problem.solve(solver=cp.CLARABEL)
        rebuilt.append((time.perf_counter() - clock, problem.compilation_time))
    rows, n = lin.a.shape
    w = cp.Variable(n, nonneg=True)
    t = cp.Variable()
    a_re, a_im, b_re, b_im = (cp.Parameter(shape) for shape in ((rows, n), (rows, n), rows, rows))
    centre, radius = cp.Parameter(n, nonneg=True), cp.Parameter(nonneg=True)
    problem = cp.Problem(cp.Minimize(t - merit / scale), [
        cp.sum(w) >= mass[0], cp.sum(w) <= mass[1], cp.norm1(w - centre) <= radius * mass[1],
        cp.norm(cp.vstack([a_re @ w + b_re, a_im @ w + b_im]), 2, axis=0) <= t])
    dpp = []
    for _ in range(steps):
        for parameter, value in ((a_re, lin.a.real), (a_im, lin.a.imag), (b_re, lin.b.real),
                                 (b_im, lin.b.imag), (centre, w0), (radius, 1.0)):
            parameter.value = value
        clock = time.perf_counter()
        problem.solve(solver=cp.CLARABEL)
        dpp.append((time.perf_counter() - clock, problem.compilation_time))
    return {"problem": name, "lines": int(lin.frequency.size), "steps": steps,
            "is_dpp": bool(problem.is_dcp(dpp=True)), "rebuilt": rebuilt, "dpp": dpp}


def dpp_lines(probe: dict) -> list[str]:
    """Return the report's paragraph on the DPP probe."""
    rebuilt, dpp = probe["rebuilt"], probe["dpp"]
    later = [c for _, c in dpp[1:]]
    return ["### Parametrised (DPP) model against one built per step", "",
            f"The peak's step model on all {probe['lines']} lines of {probe['problem']} "
            f"(`is_dcp(dpp=True)`: {probe['is_dpp']}), solved {probe['steps']} times. Built "
            f"anew per step: canonicalisation {_ms(min(c for _, c in rebuilt))}-"
            f"{_ms(max(c for _, c in rebuilt))} ms a step, {_ms(sum(c for _, c in rebuilt))} "
            f"ms in all. Built once with parameters: {_ms(dpp[0][1])} ms the first time, "
            f"{_ms(min(later))}-{_ms(max(later))} ms after, "
            f"{_ms(sum(c for _, c in dpp))} ms in all. Dense parameter matrices make the first "
            "DPP canonicalisation dear, and a relaxation takes at most five steps; the "
            "working set of lines changes the peak model's shape from step to step anyway.", ""]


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
           f"process per problem, the fastest of {args.rounds} such process"
           f"{'es' if args.rounds > 1 else ''}"
           + (f"; *before* is {args.label or f'the tree in `{args.against}`'}, measured "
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
    parser.add_argument("--label", help="how the report names the --against tree "
                                        "(default: its path)")
    parser.add_argument("--rounds", type=int, default=1,
                        help="alternations of the trees; each keeps its fastest (default 1)")
    parser.add_argument("--threads", help="OPENBLAS_NUM_THREADS for the measured processes")
    parser.add_argument("--out-dir", help="default benchmarks/results (--quick: a temp dir)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--step", type=int, default=1, help=argparse.SUPPRESS)
    parser.add_argument("--dpp-probe", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:
        print(json.dumps(worker(args.worker, args.repeat or 1, args.step)))
        return []
    if args.dpp_probe:
        print(json.dumps(dpp_probe()))
        return []
    from benchmarks.common import output_dir

    args.repeat = args.repeat or (1 if args.quick else 3)
    names = args.problems or (["tune-d595-peak"] if args.quick else list(DEFAULT))
    step = 4 if args.quick else 1
    out_dir = output_dir(args.out_dir, args.quick)
    clock = time.perf_counter()
    pairs = []
    for name in names:
        after = before = None
        for _ in range(max(args.rounds, 1)):
            mine = measure(ROOT, name, args.repeat, step, args.threads)
            after = mine if after is None or mine["wall"] < after["wall"] else after
            if args.against:
                theirs = measure(Path(args.against).resolve(), name, args.repeat, step,
                                 args.threads)
                before = theirs if before is None or theirs["wall"] < before["wall"] else before
        print(f"{after['problem']}: {_ms(after['wall'])} ms wall, {_ms(after['cpu'])} ms CPU"
              + (f" (against: {_ms(before['wall'])} ms wall, {_ms(before['cpu'])} ms CPU)"
                 if before else ""), flush=True)
        pairs.append((after, before))
    text = report(pairs, args, time.perf_counter() - clock)
    if not args.quick:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        if args.threads is not None:
            env["OPENBLAS_NUM_THREADS"] = args.threads
        proc = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--dpp-probe"],
                              env=env, capture_output=True, text=True, check=True)
        text += "\n" + "\n".join(dpp_lines(json.loads(proc.stdout.strip().splitlines()[-1])))
    (out_dir / "relaxation.md").write_text(text)
    print(text)
    print(f"wrote {out_dir / 'relaxation.md'}")
    return pairs


if __name__ == "__main__":
    main()
