"""The hard problems' catalogue (``benchmarks/hard_catalogue.py``) holds what it says.

Each row's best known design is evaluated again on the numpy engine: feasible, at the row's
value, and no worse than any basin the search listed.  No solve runs here; the search that
made the rows is ``python -m benchmarks.hard_catalogue``.
"""

import math

import pytest
from conftest import ROOT

import railtune
from benchmarks.hard_catalogue import BEST_KNOWN, HARD, active_bounds

FILES = sorted(HARD.glob("*.toml"))


def test_every_hard_problem_has_one_row():
    names = [row.problem for row in BEST_KNOWN]
    assert len(names) == len(set(names))
    assert sorted(names) == sorted(p.stem for p in FILES)
    assert HARD == ROOT / "problems" / "hard" and len(FILES) >= 5


@pytest.mark.parametrize("row", BEST_KNOWN, ids=lambda r: r.problem)
def test_the_best_known_design_is_feasible_at_its_value_and_best(row):
    problem = railtune.load_problem(HARD / f"{row.problem}.toml")
    spec = problem.tuning
    assert problem.name == row.problem and spec.objective.units == row.units
    assert sorted(row.damper) == sorted(spec.names)
    assert len(spec.names) >= 4  # multimodal by construction: every parameter free
    damper = spec.damper(dict(row.damper))
    assert spec.feasible(damper), spec.constraints.violations(damper)
    assert math.isclose(spec.value(damper), row.value, rel_tol=1e-8)
    assert row.basins and row.basins[0].value == row.value
    assert row.basins[0].bounds == active_bounds(spec, damper)
    feasible = [b for b in row.basins if "infeasible" not in b.bounds]
    merit = spec.objective.merit
    assert all(merit(row.value) <= merit(b.value) for b in feasible)
