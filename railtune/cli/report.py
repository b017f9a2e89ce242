"""``railtune report``: one self-contained HTML page of a batch folder."""

from __future__ import annotations

import argparse

from railtune.cli.result import CommandResult, Output

__all__ = ["run"]


def run(args: argparse.Namespace) -> CommandResult:
    """Check the folder and the target now; the page is built and written as the output."""
    from railtune.report import report_target, write_report

    target = report_target(args.folder, args.out)
    return CommandResult((), (Output(str(target), lambda path: write_report(args.folder,
                                                                            path)),))
