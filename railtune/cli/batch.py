"""``railtune batch``: solve many tuning problems, resumably; optionally write the report."""

from __future__ import annotations

import argparse

from railtune.cli.result import EXIT_NOT_SOLVED, EXIT_OK, CommandResult, Output
from railtune.core.errors import RailtuneError

__all__ = ["run"]


def run(args: argparse.Namespace) -> CommandResult:
    """Run the batch (it writes its run files and summary itself, each atomically)."""
    from railtune.batch import run_batch

    if args.workers is not None and args.workers < 1:
        raise RailtuneError(f"--workers must be >= 1, got {args.workers}")
    kinds = [k.strip() for k in args.objectives.split(",")] if args.objectives else None
    report = run_batch(args.problems, args.out, objectives=kinds, workers=args.workers,
                       scheduler=args.scheduler, force=args.force,
                       figures=not args.no_figures)
    lines = [f"{len(report.records)} runs ({report.skipped} already done), "
             f"{report.failures} failed; results in {report.out_dir}/, summary in "
             f"{report.out_dir}/summary.csv"]
    lines += [f"  {record.batch.key}: {record.status}: {record.error or ''}"
              for record in report.records if not record.succeeded]
    outputs: tuple[Output, ...] = ()
    if args.report:
        from railtune.report import report_target, write_report

        target = report_target(report.out_dir)
        outputs = (Output(str(target), lambda path: write_report(report.out_dir, path)),)
    return CommandResult(tuple(lines), outputs,
                         exit_status=EXIT_OK if report.ok else EXIT_NOT_SOLVED)
