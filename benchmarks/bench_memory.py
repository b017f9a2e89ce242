"""Peak memory of every command against the number of frequency lines.

Each command runs in a fresh process (``python -m railtune COMMAND FILE --out ...``) on a
copy of a shipped problem file whose ``[frequencies] count`` is the number of lines; its
peak memory is the process's maximum resident set size (``os.wait4``'s ``ru_maxrss``).
Per command: the peak at each line count, the slope (a least-squares line through them,
bytes per line) and where that line reaches at 200 000 lines.  For the two solves
(``tune-d595-band-level``: one scenario, the force point; ``tune-d595-noise``: three
speeds, the 29 EN 15461 positions) the measured peak stands beside the estimate the solve
checks against its memory limit (:func:`railtune.tuning.memory.estimate_solve_bytes`),
and with ``--against DIR`` beside the same solves run from another source tree (the code
before the memory work, say), at line counts up to ``--against-max`` only.

Writes ``memory.md``.  Run:
python -m benchmarks.bench_memory [--lines N ...] [--against DIR] [--against-max N]
[--label TEXT] [--quick] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from benchmarks.common import machine, output_dir

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"

COMMANDS: tuple[tuple[str, str, Path], ...] = (
    ("receptance", "receptance", PROBLEMS / "paper-d595-noise.toml"),
    ("decay-rate", "decay-rate", PROBLEMS / "paper-d595-noise.toml"),
    ("noise", "noise", PROBLEMS / "paper-d595-noise.toml"),
    ("bloch", "bloch", PROBLEMS / "paper-d595-noise.toml"),
    ("solve (band-level)", "solve", PROBLEMS / "tuning" / "tune-d595-band-level.toml"),
    ("solve (noise)", "solve", PROBLEMS / "tuning" / "tune-d595-noise.toml"),
    ("calibrate", "calibrate", PROBLEMS / "calibration" / "site-a.toml"),
)
"""(label, command, problem file) of every command measured."""

SUFFIX = {"solve": ".json", "calibrate": ".toml"}
"""The ``--out`` suffix of each command (CSV for the others)."""

FULL_LINES = (1000, 5000, 10000, 20000)
QUICK_LINES = (100, 300)
EXTRAPOLATE = 200_000


def with_lines(source: Path, lines: int, folder: Path) -> Path:
    """Write ``source`` with ``[frequencies] count = lines`` into ``folder``; return the copy.

    The files beside it (a calibration's measurement CSV) are copied too.
    """
    text = source.read_text()
    head, sep, tail = text.partition("[frequencies]")
    tail, n = re.subn(r"^count\s*=\s*\d+", f"count = {lines}", tail, count=1, flags=re.M)
    if not sep or n != 1:
        raise SystemExit(f"bench_memory: {source} has no [frequencies] count to change")
    for other in source.parent.glob("*.csv"):
        shutil.copy(other, folder / other.name)
    path = folder / f"{source.stem}-{lines}.toml"
    path.write_text(head + sep + tail)
    return path


def peak_rss(command: str, problem: Path, folder: Path, tree: Path = ROOT) -> tuple[float, float]:
    """Return the peak resident memory (bytes) and wall time (s) of one command's process."""
    out = folder / f"out-{command}{SUFFIX.get(command, '.csv')}"
    env = {**os.environ, "PYTHONPATH": str(tree), "MPLBACKEND": "Agg"}
    errors = folder / "stderr.txt"
    start = time.perf_counter()
    with errors.open("w") as stderr:  # a file, not a pipe: wait4 must not wait on a full pipe
        proc = subprocess.Popen([sys.executable, "-m", "railtune", command, str(problem),
                                 "--out", str(out)], cwd=folder, env=env,
                                stdout=subprocess.DEVNULL, stderr=stderr)
        _, status, usage = os.wait4(proc.pid, 0)  # this child's own rusage
    seconds = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode not in (0, 1):  # 1: a solve or fit that did not converge
        raise SystemExit(f"bench_memory: {command} {problem.name} failed ({proc.returncode}): "
                         f"{errors.read_text().strip()}")
    return usage.ru_maxrss * 1024.0, seconds  # ru_maxrss is in KiB on Linux


def slope(lines: list[int], peaks: list[float]) -> tuple[float, float]:
    """Return the least-squares (bytes per line, bytes at no line) through the peaks."""
    per_line, intercept = np.polyfit(np.asarray(lines, dtype=float), np.asarray(peaks), 1)
    return float(per_line), float(intercept)


def estimate(problem: Path) -> float:
    """Return the solve's own estimate of its peak memory, bytes."""
    import railtune
    from railtune.tuning.memory import estimate_solve_bytes

    return estimate_solve_bytes(railtune.load_problem(problem).tuning)


def run(lines: tuple[int, ...], against: Path | None, against_max: int) -> dict:
    """Measure every command at every line count; return the figures by command label."""
    figures: dict = {}
    with tempfile.TemporaryDirectory(prefix="railtune-memory-") as tmp:
        folder = Path(tmp)
        for label, command, source in COMMANDS:
            rows = []
            for n in lines:
                problem = with_lines(source, n, folder)
                peak, seconds = peak_rss(command, problem, folder)
                row = {"lines": n, "peak": peak, "seconds": seconds}
                if command == "solve":
                    row["estimate"] = estimate(problem)
                    if against is not None and n <= against_max:
                        row["against"], row["against_seconds"] = peak_rss(
                            command, problem, folder, against)
                rows.append(row)
                print(f"{label:20s} {n:7d} lines: {peak / 1e6:8.1f} MB  {seconds:6.1f} s"
                      + (f"  estimate {row['estimate'] / 1e6:8.1f} MB" if "estimate" in row
                         else "")
                      + (f"  against {row['against'] / 1e6:8.1f} MB" if "against" in row
                         else ""), flush=True)
            figures[label] = rows
    return figures


def report(figures: dict, against: Path | None, label: str = "") -> str:
    """Return the Markdown report of :func:`run`'s figures."""
    lines = next(iter(figures.values()))
    counts = [r["lines"] for r in lines]
    out = ["# Peak memory against the number of frequency lines", "",
           f"Machine: {machine()}.", "",
           "Maximum resident set of a fresh `python -m railtune COMMAND FILE --out ...` "
           "process on a copy of the file with `[frequencies] count` lines; analysis commands "
           "on `paper-d595-noise.toml`, the solves on `tune-d595-band-level.toml` (one "
           "scenario, the force point) and `tune-d595-noise.toml` (three speeds, the 29 "
           "EN 15461 positions), calibrate on `calibration/site-a.toml`. The slope is a "
           f"least-squares line through the peaks; its value at {EXTRAPOLATE} lines is an "
           "extrapolation, not a run.", "",
           "| command | " + " | ".join(f"MB at {n}" for n in counts)
           + f" | slope (bytes per line) | GB at {EXTRAPOLATE} (extrapolated) |",
           "|---" * (len(counts) + 3) + "|"]
    for label, rows in figures.items():
        per_line, intercept = slope(counts, [r["peak"] for r in rows])
        out.append(f"| {label} | " + " | ".join(f"{r['peak'] / 1e6:.0f}" for r in rows)
                   + f" | {per_line:.0f} | {(intercept + per_line * EXTRAPOLATE) / 1e9:.2f} |")
    out += ["", "The solves' estimate (the figure the memory limit is checked against) beside "
            "the measured peak:", "",
            "| solve | lines | measured (MB) | estimate (MB) | estimate / measured | time (s) |",
            "|---|---|---|---|---|---|"]
    for label, rows in figures.items():
        for r in rows:
            if "estimate" in r:
                out.append(f"| {label} | {r['lines']} | {r['peak'] / 1e6:.0f} | "
                           f"{r['estimate'] / 1e6:.0f} | {r['estimate'] / r['peak']:.2f} | "
                           f"{r['seconds']:.1f} |")
    compared = [(label, r) for label, rows in figures.items() for r in rows if "against" in r]
    if compared and against is not None:
        name = f"`{against}`" + (f" ({label})" if label else "")
        out += ["", f"Against the source tree {name} (the same files, the same machine):",
                "", "| solve | lines | this tree (MB) | against (MB) | ratio | this tree (s) "
                "| against (s) |", "|---|---|---|---|---|---|---|"]
        for label, r in compared:
            out.append(f"| {label} | {r['lines']} | {r['peak'] / 1e6:.0f} | "
                       f"{r['against'] / 1e6:.0f} | {r['against'] / r['peak']:.2f} | "
                       f"{r['seconds']:.1f} | {r['against_seconds']:.1f} |")
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark, write ``memory.md`` and return the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, nargs="+", metavar="N",
                        help=f"line counts (default {' '.join(map(str, FULL_LINES))}; "
                             f"--quick: {' '.join(map(str, QUICK_LINES))})")
    parser.add_argument("--against", type=Path, metavar="DIR",
                        help="also run the solves from this source tree (its PYTHONPATH)")
    parser.add_argument("--against-max", type=int, default=10000, metavar="N",
                        help="run --against only up to N lines (default 10000)")
    parser.add_argument("--label", default="", metavar="TEXT",
                        help="what the --against tree is, for the report")
    parser.add_argument("--quick", action="store_true", help="tiny line counts, seconds")
    parser.add_argument("--out-dir", help="where memory.md goes (default benchmarks/results)")
    args = parser.parse_args(argv)
    lines = tuple(args.lines or (QUICK_LINES if args.quick else FULL_LINES))
    figures = run(lines, args.against, args.against_max)
    text = report(figures, args.against, args.label)
    (output_dir(args.out_dir, args.quick) / "memory.md").write_text(text)
    print(text)
    return figures


if __name__ == "__main__":
    main()
