"""The peak memory of a solve, estimated before it starts, and the limit it must stay under.

A solve holds, per scenario and per objective it reads, a few arrays of the objective's
frequency lines at its response points: the linearised receptance and its derivative in
the relaxation, the NLP callback's receptance, Jacobian blocks and CasADi's work vectors
of the objective, and the comparison's metrics at the tuned design.  Everything else (the
engine's runs, the relaxation's candidates) is evaluated in pieces of a bounded number of
lines (:data:`railtune.engine.wave.LINES_PER_RUN`), so the peak grows linearly in the
lines, and is estimated as

``BASE_BYTES + sum over scenarios and objectives of lines (LINE_BYTES + POINT_BYTES points)``

with no term in the number of design variables: the relaxation works on its grid of
absorbers whatever the damper, and the NLP's Jacobian blocks are per line, not per variable.
The constants are measured (``python -m benchmarks.bench_memory``, the maximum resident set
of a ``railtune solve`` process on ``problems/tuning`` files with 1 000 to 20 000 grid lines):
the noise solve (``tune-d595-noise``: three scenarios, the 29 EN 15461 positions) grows by
7.5 kB per objective line and scenario between 10 000 and 20 000 lines, the band-level solve
(``tune-d595-band-level``: one scenario, one response point) by 3.8 kB per line (the
least-squares slope; it flattens as the lines grow), and both peaks lie some 180 MB above
that.  :data:`LINE_BYTES` and :data:`POINT_BYTES` are those two slopes, rounded up, and
:data:`BASE_BYTES` the offset, so that the estimate lies above every peak measured.
"""

from __future__ import annotations

from railtune.optim.memory import check_peak
from railtune.tuning.spec import TuningSpec

__all__ = ["BASE_BYTES", "LINE_BYTES", "POINT_BYTES", "check_memory", "estimate_solve_bytes",
           "peak_bytes"]

BASE_BYTES = 200e6
"""Bytes of a solve process before its lines count: the libraries and a small problem."""

LINE_BYTES = 4e3
"""Bytes per objective line and scenario, whatever the number of response points."""

POINT_BYTES = 0.14e3
"""Bytes per objective line, scenario and response point."""

def peak_bytes(lines: int, points: int) -> float:
    """Return the bytes one scenario's objective adds to the peak: ``lines`` at ``points``."""
    return lines * (LINE_BYTES + POINT_BYTES * points)


def _objective_samples(spec: TuningSpec) -> list[tuple[int, int]]:
    """Return (lines, response points) of each objective the criterion reads, per scenario."""
    return [(leaf.lines(scenario.case.frequency).size, leaf.response_points(scenario.case).size)
            for scenario in spec.scenarios for leaf in spec.objective.leaves]


def _estimate(samples: list[tuple[int, int]]) -> float:
    return BASE_BYTES + sum(peak_bytes(lines, points) for lines, points in samples)


def estimate_solve_bytes(spec: TuningSpec) -> float:
    """Return the estimated peak memory of solving ``spec``, bytes (see the module docstring).

    Per scenario and per objective the criterion reads (the terms of a weighted sum each
    count), its lines on the scenario's grid and its response points.
    """
    return _estimate(_objective_samples(spec))


def check_memory(spec: TuningSpec, limit: float | None = None, source: str = "") -> float:
    """Refuse a solve whose estimated peak exceeds the memory limit; return the estimate, bytes.

    Parameters
    ----------
    spec : TuningSpec
        The tuning problem.
    limit : float, optional
        The memory limit, GB, given by the caller; None: the spec's
        ``solver.memory_limit``, or where that is None too, half the machine's memory
        (:func:`railtune.optim.memory.default_memory_limit`).
    source : str
        Where the problem came from, named in a refusal under the caller's ``limit``
        or the default (one under the spec's names its field, ``solver.memory_limit``).

    Raises
    ------
    RailtuneError
        If the estimate exceeds the limit (one line: the estimate, the limit and what
        to do), or if ``limit`` is not a plausible memory size
        (:func:`railtune.optim.memory.check_peak`).
    """
    samples = _objective_samples(spec)  # the lines are found once, for both
    estimate = _estimate(samples)
    lines = sum(n for n, _ in samples)
    check_peak(estimate, f"the solve ({lines} objective lines in all over "
                         f"{len(spec.scenarios)} scenario(s))", limit,
               spec.solver.memory_limit, source,
               "fewer frequency lines (a coarser grid) or fewer scenarios")
    return estimate
