"""Property-based: any mutation of a valid file is a valid problem or one clear error."""

import copy
import math
import tomllib
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import railtune
from railtune.problemfile.builder import build_problem

BASE = tomllib.loads(
    (Path(__file__).resolve().parent.parent / "problems" / "paper-d595-damped.toml").read_text()
)
BASE["frequencies"]["count"] = 5  # keep each example cheap
BASE["support"]["sleepers"] = 20
BASE["excitation"]["response_at"] = [1.0, "sleeper"]

PATHS = [(s, k) for s, table in BASE.items() if isinstance(table, dict) for k in table]
PATHS += [(None, "name"), (None, "description")]

VALUES = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-1e3, max_value=1e10),
    st.integers(min_value=-5, max_value=10**12),
    st.booleans(),
    st.text(max_size=12),
    st.sampled_from(["mid-bay", "sleeper", "force", "log", "linear", "two-mass", "one-mass",
                     "m2-on-rail", "UIC60", "euler-bernoulli"]),
    st.lists(st.one_of(st.floats(min_value=-10, max_value=200), st.just("force")), max_size=3),
    st.dictionaries(st.text(max_size=5), st.integers(), max_size=2),
)

MUTATION = st.one_of(
    st.tuples(st.just("set"), st.sampled_from(PATHS), VALUES),
    st.tuples(st.just("delete"), st.sampled_from(PATHS), st.none()),
    st.tuples(st.just("add"), st.sampled_from([None, "rail", "support", "damper"]),
              st.text(min_size=1, max_size=10)),
)


def _apply(data, mutation):
    kind, where, value = mutation
    if kind == "add":
        target = data if where is None else data[where]
        if value not in target:
            target[value] = 1.0
        return
    section, key = where
    target = data if section is None else data[section]
    if kind == "delete":
        target.pop(key, None)
    else:
        target[key] = value


@settings(max_examples=250, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(MUTATION, min_size=1, max_size=3))
def test_mutated_files_are_valid_or_refused_clearly(mutations):
    data = copy.deepcopy(BASE)
    for mutation in mutations:
        _apply(data, mutation)
    try:
        problem = build_problem(data, "case.toml")
    except railtune.ProblemFileError as exc:
        message = str(exc)
        assert message.startswith("case.toml: ")
        assert "\n" not in message and len(message) < 400
        return
    # A valid problem: everything is finite and in range, and it computes.
    assert problem.frequency.size >= 2 and all(math.isfinite(f) for f in problem.frequency)
    assert 0 <= problem.force_x <= problem.track.length
    if problem.frequency.size * problem.track.sleepers > 20_000:
        return  # valid, but too big to compute in a unit test
    values = railtune.receptance(problem).values
    assert values.shape == (problem.frequency.size, len(problem.response_x))
    assert all(math.isfinite(abs(v)) for v in values.ravel())


TUNING = tomllib.loads(
    (Path(__file__).resolve().parent.parent / "problems" / "tuning" / "tune-mass-budget.toml")
    .read_text()
)
TUNING["frequencies"]["count"] = 5
TUNING["support"]["sleepers"] = 20
TUNING["constraints"]["natural_frequency_low"] = {"min": 100.0, "max": 900.0}
TUNING["solver"] = {"start": "given", "max_iter": 50, "tol": 1e-8, "starts": 3}
TUNING["scenarios"] = [{"name": "d595", "support": {"spacing": 0.595}}]

TUNING_PATHS = [(s, k) for s in ("objective", "constraints", "solver") for k in TUNING[s]]
TUNING_PATHS += [("damper", "m1"), ("damper", "k2"), ("solver", "ipopt"), ("objective", "band")]
TUNING_VALUES = st.one_of(
    VALUES,
    st.sampled_from(["peak", "band-level", "decay-rate", "worst", "mean", "given", "multistart"]),
    st.fixed_dictionaries({}, optional={"min": st.floats(-10, 3000), "max": st.floats(-10, 3000),
                                        "initial": st.floats(0, 3000)}),
    st.fixed_dictionaries({"min": st.floats(0.5, 2.0), "max": st.floats(2.0, 500.0)}),
    st.lists(st.floats(min_value=-10, max_value=5000), min_size=2, max_size=2),
    st.floats(min_value=1.0, max_value=2000.0),
    st.integers(min_value=1, max_value=20),
)
SCENARIO = st.one_of(
    st.none(),
    st.lists(st.fixed_dictionaries({"name": st.sampled_from(["a", "b", "c"])},
                                   optional={"support": st.dictionaries(
                                       st.sampled_from(["spacing", "sleepers"]),
                                       st.one_of(st.floats(0.3, 0.8), st.integers(2, 30)),
                                       max_size=2)}),
             min_size=1, max_size=3, unique_by=lambda s: s["name"]),
    st.just([{"name": "a", "damper": {"k1": 1e7}}]),
    st.just([{"name": ""}]),
)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(TUNING_PATHS), TUNING_VALUES), max_size=3), SCENARIO)
def test_mutated_tuning_sections_are_valid_or_refused_clearly(edits, scenarios):
    data = copy.deepcopy(TUNING)
    for (section, key), value in edits:
        data[section][key] = value
    if scenarios is not None:
        data["scenarios"] = scenarios
    try:
        problem = build_problem(data, "case.toml")
    except railtune.ProblemFileError as exc:
        message = str(exc)
        assert message.startswith("case.toml") and "\n" not in message and len(message) < 400
        return
    spec = problem.tuning
    assert spec is not None and spec.variables and spec.scenarios
    lo, hi = spec.objective.band
    assert 0 < lo < hi
    assert spec.feasible(spec.given()) or spec.constraints.violations(spec.given())
