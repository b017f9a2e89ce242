"""``railtune solve``: tune the damper of a tuning problem."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from railtune.cli.common import file_output, load, plot_output, warned
from railtune.cli.result import EXIT_NOT_SOLVED, EXIT_OK, CommandResult

if TYPE_CHECKING:
    from railtune.problem import Problem
    from railtune.tuning.solve import SolveResult

__all__ = ["run"]


def run(args: argparse.Namespace) -> CommandResult:
    """Solve; a solve that does not converge keeps its result and exits 1 with a warning."""
    import warnings

    from railtune.core.errors import ConvergenceWarning
    from railtune.problemfile.errors import in_file
    from railtune.tuning.solve import solve

    problem, notes = load(args.problem)
    with warned(notes), in_file(problem.source), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # said below, on stderr
        result = solve(problem, memory_limit=getattr(args, "memory_limit", None))
    outputs = (*file_output(args.out, result.to_json),
               *file_output(getattr(args, "out_problem", None),
                            lambda path: _write_tuned(problem, result, path)),
               *plot_output(args.plot, lambda: result.plot(title=problem.name)))
    if not result.converged:
        notes += (f"{problem.name}: the solve did not converge (IPOPT status "
                  f"{result.solver.ipopt_status}, status {result.status.value}); the result "
                  f"is IPOPT's last iterate",)
    return CommandResult(tuple(result.summary().splitlines()), outputs, notes,
                         EXIT_OK if result.converged else EXIT_NOT_SOLVED)


def _header(problem: Problem, result: SolveResult, date: str) -> str:
    """Return the comment lines heading the tuned problem file: objective, status, date."""
    objective = result.objective
    scenarios = (f", {objective.aggregate} of {objective.scenarios} scenarios"
                 if objective.scenarios > 1 else "")
    lines = [f"# Tuned by railtune solve from {problem.source} on {date}",
             f"#   objective {objective.kind} over {objective.band_hz[0]:g}-"
             f"{objective.band_hz[1]:g} Hz{scenarios}: {objective.value:.6g} {objective.units}"
             f" (start {result.start.source}: {result.start.objective:.6g})",
             f"#   status {result.status.value}"
             + ("" if result.converged else " (IPOPT's last iterate, not a converged design)")]
    if result.at_bound:
        lines.append("#   on a bound: " + ", ".join(f"{name} ({side})"
                                                   for name, side in result.at_bound.items()))
    return "\n".join(lines) + "\n\n"


def _write_tuned(problem: Problem, result: SolveResult, path: str) -> None:
    """Write ``problem`` with the tuned damper and no tuning sections to ``path``, atomically."""
    import datetime

    from railtune.problem import tuned_problem
    from railtune.problemfile.dump import dump_problem

    date = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    dump_problem(tuned_problem(problem, result.damper), path, tuning=False,
                 header=_header(problem, result, date))
