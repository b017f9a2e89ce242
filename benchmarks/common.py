"""Helpers shared by the benchmark scripts (``python -m benchmarks.<script>`` from the root)."""

from __future__ import annotations

import dataclasses
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np


def machine(libraries: bool = True) -> str:
    """Return a one-line description of this machine (CPU model, cores) and versions."""
    model = "unknown CPU"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    text = (f"{model} ({os.cpu_count()} cores), {platform.machine()}, Python "
            f"{platform.python_version()}, numpy {np.__version__}")
    if libraries:
        import casadi
        import scipy

        text += f", scipy {scipy.__version__}, casadi {casadi.__version__}"
    return text


def best_time(fn, repeat: int) -> tuple[float, object]:
    """Return the best wall time (s) of ``repeat`` calls of ``fn`` and its last value."""
    best, value = float("inf"), None
    for _ in range(max(repeat, 1)):
        start = time.perf_counter()
        value = fn()
        best = min(best, time.perf_counter() - start)
    return best, value


def with_start(problem, start: str, **solver):
    """Return ``problem`` with another [solver] start (and solver options)."""
    spec = problem.tuning
    options = dataclasses.replace(spec.solver, start=start, **solver)
    return dataclasses.replace(problem, tuning=dataclasses.replace(spec, solver=options))


SUITE = Path(__file__).resolve().parent.parent / "problems" / "tuning"


def resolve(name: str, script: str) -> Path:
    """Return the problem file for a suite name (``tune-uic60``) or a path."""
    path = Path(name)
    if path.suffix == ".toml" and path.exists():
        return path
    path = SUITE / f"{name.removesuffix('.toml')}.toml"
    if not path.exists():
        raise SystemExit(f"{script}: no problem {name!r} (looked for {path})")
    return path


def coarsen(problem, step: int):
    """Return ``problem`` with every ``step``-th frequency line (quick runs)."""
    if step <= 1:
        return problem
    spec = problem.tuning
    scenarios = tuple(dataclasses.replace(s, case=dataclasses.replace(
        s.case, frequency=s.case.frequency[::step])) for s in spec.scenarios)
    case = dataclasses.replace(problem.case, frequency=problem.frequency[::step])
    return dataclasses.replace(problem, case=case,
                               tuning=dataclasses.replace(spec, scenarios=scenarios))


RESULTS = Path(__file__).resolve().parent / "results"


def output_dir(out_dir: str | None, quick: bool) -> Path:
    """Return (and create) the folder a benchmark script writes to.

    ``--out-dir`` if given, else a temporary folder for ``--quick`` (so a smoke
    run never overwrites the committed results), else ``benchmarks/results``.
    """
    path = Path(out_dir or (tempfile.mkdtemp(prefix="railtune-bench-") if quick else RESULTS))
    path.mkdir(parents=True, exist_ok=True)
    return path
