"""``railtune solve``: tune the damper of a tuning problem."""

from __future__ import annotations

import argparse

from railtune.cli.common import file_output, load, plot_output, warned
from railtune.cli.result import EXIT_NOT_SOLVED, EXIT_OK, CommandResult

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
        result = solve(problem)
    outputs = (*file_output(args.out, result.to_json),
               *plot_output(args.plot, lambda: result.plot(title=problem.name)))
    if not result.converged:
        notes += (f"{problem.name}: the solve did not converge (IPOPT status "
                  f"{result.solver.ipopt_status}, status {result.status.value}); the result "
                  f"is IPOPT's last iterate",)
    return CommandResult(tuple(result.summary().splitlines()), outputs, notes,
                         EXIT_OK if result.converged else EXIT_NOT_SOLVED)
