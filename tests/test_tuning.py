"""Tuning: the CasADi NLP against the numpy engine, IPOPT against exhaustive search."""

import dataclasses
import re
import tomllib
import warnings

import numpy as np
import pytest

import railtune
from railtune.core.errors import ConvergenceWarning
from railtune.objectives import OBJECTIVES
from railtune.problemfile.builder import build_problem
from railtune.tuning.nlp import SMOOTH_HISTORY, TuningNlp
from railtune.tuning.solve import Status, solve

RECEPTANCE_KINDS = tuple(k for k, c in OBJECTIVES.items() if not c.needs_noise)
"""The kinds computed from receptances alone (noise needs a [noise] section)."""


def small(problems_dir, name, sleepers=40, count=60, start="given", **edits):
    """Return a cheap version of a shipped tuning problem (fewer sleepers and lines)."""
    text = (problems_dir / "tuning" / f"{name}.toml").read_text()
    text = re.sub(r"^sleepers = \d+", f"sleepers = {sleepers}", text, flags=re.M)
    text = re.sub(r"^count = \d+", f"count = {count}", text, flags=re.M)
    data = tomllib.loads(text)
    data.setdefault("solver", {})["start"] = start
    for path, value in edits.items():
        section, key = path.split("__")
        data.setdefault(section, {})[key] = value
    return build_problem(data, f"{name}.toml")


@pytest.mark.parametrize("kind", RECEPTANCE_KINDS)
def test_nlp_objective_equals_numpy_engine(problems_dir, kind):
    sleepers = 140 if kind == "decay-rate" else 40
    problem = small(problems_dir, "tune-d595-band-average", sleepers=sleepers,
                    objective__kind=kind)
    spec = problem.tuning
    damper = spec.damper({"k1": 40e6, "k2": 9e6})
    nlp = TuningNlp(spec, damper)
    power = nlp.powers(spec.scaled(damper))[0]
    _, alpha = spec.scenario_receptance(spec.scenarios[0], damper)
    np.testing.assert_allclose(power, np.abs(alpha) ** 2, rtol=1e-8)
    assert nlp.values(spec.scaled(damper))[0] == pytest.approx(spec.value(damper), rel=1e-8)


@pytest.mark.parametrize("name", ["tune-d595-band-average", "tune-d595-band-level",
                                  "tune-mass-budget", "tune-loss-factors"])
def test_gradient_against_finite_differences(problems_dir, name):
    problem = small(problems_dir, name)
    spec = problem.tuning
    nlp = TuningNlp(spec, spec.midpoint())
    rng = np.random.default_rng(1)
    z = rng.uniform(0.2, 0.8, len(spec.variables))
    _, grad = nlp.f_and_grad(z)
    grad = np.array(grad).ravel()
    h = 1e-6
    fd = np.array([(float(nlp.f_and_grad(z + h * e)[0]) - float(nlp.f_and_grad(z - h * e)[0]))
                   / (2 * h) for e in np.eye(z.size)])
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-8 * np.max(np.abs(fd)))


@pytest.mark.parametrize(("name", "kind"), [("tune-d595-band-average", "band-average"),
                                            ("tune-d595-band-average", "band-level"),
                                            ("tune-d595-band-average", "peak")])
def test_nlp_beats_exhaustive_search_on_two_variables(problems_dir, name, kind):
    """A 41 x 41 grid in (log k1, log k2) on the numpy engine finds nothing 0.5 % better."""
    problem = small(problems_dir, name, sleepers=30, count=40, start="relaxation",
                    objective__kind=kind)
    spec = problem.tuning
    result = solve(problem)
    assert result.status in (Status.OPTIMAL, Status.OPTIMAL_INACCURATE)
    grid = np.linspace(0.0, 1.0, 41)
    best = min(spec.merit(spec.damper_from_scaled(np.array([a, b]))) for a in grid for b in grid)
    tuned = spec.merit(result.damper)
    if kind == "band-level":  # dB: compare the energies the levels stand for
        assert 10 ** (tuned / 10) <= 10 ** (best / 10) * 1.005
    else:
        assert tuned <= best * 1.005


def test_scenarios_worst_and_mean(problems_dir):
    problem = small(problems_dir, "tune-robust-spacing")
    spec = problem.tuning
    assert [s.name for s in spec.scenarios] == ["d595", "d544"]
    assert spec.scenarios[1].case.track.spacing == 0.544
    result = solve(problem)
    assert result.success
    per = [spec.scenario_value(s, result.damper) for s in spec.scenarios]
    assert result.objective.value == pytest.approx(max(per))
    mean = small(problems_dir, "tune-robust-spacing", objective__aggregate="mean")
    assert solve(mean).objective.value == pytest.approx(
        np.mean([mean.tuning.scenario_value(s, solve(mean).damper)
                 for s in mean.tuning.scenarios]), rel=1e-9)


@pytest.mark.parametrize(("kind", "aggregate"), [("decay-rate", "worst"),
                                               ("band-level", "worst"), ("band-level", "mean")])
def test_scenario_optimum_is_the_aggregate_optimum(problems_dir, kind, aggregate):
    """No local search on the numpy engine improves the aggregated value of the NLP's optimum.

    Catches scenarios normalised by their own start values (the worst case then bounds
    the largest relative term, the mean becomes a weighted mean): on this problem the
    worst-case decay rate then stopped 2.1 % short of the optimum (5.95 against 6.08 dB/m).
    """
    import scipy.optimize

    problem = small(problems_dir, "tune-robust-spacing", sleepers=140,
                    objective__aggregate=aggregate, objective__kind=kind)
    spec = problem.tuning
    result = solve(problem)
    assert result.success
    z0 = spec.scaled(result.damper)
    polish = scipy.optimize.minimize(lambda z: spec.merit(spec.damper_from_scaled(z)), z0,
                                     method="Nelder-Mead", bounds=[(0, 1)] * z0.size,
                                     options={"xatol": 1e-10, "fatol": 1e-15, "maxiter": 600})
    tuned = spec.merit(result.damper)
    assert tuned - polish.fun <= 1e-7 * abs(tuned)


def test_mass_budget_is_respected(problems_dir):
    problem = small(problems_dir, "tune-mass-budget")
    result = solve(problem)
    assert result.success
    assert result.damper.total_mass <= 6.0 * (1 + 1e-6)


def test_natural_frequency_constraint_is_respected(problems_dir):
    problem = small(problems_dir, "tune-fig5-above-ppr")
    result = solve(problem)
    assert result.success
    assert result.natural_frequencies_hz[1] >= 982.0 * (1 - 1e-6)
    low = small(problems_dir, "tune-d595-band-level",
                constraints__natural_frequency_low={"min": 300.0, "max": 400.0})
    result = solve(low)
    assert 300.0 * (1 - 1e-6) <= result.natural_frequencies_hz[0] <= 400.0 * (1 + 1e-6)


def test_result_is_immutable_and_problem_untouched(problems_dir):
    problem = small(problems_dir, "tune-d595-band-average")
    before = problem.track.damper
    result = solve(problem)
    assert problem.track.damper == before
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.status = Status.FAILED
    data = result.to_dict()
    for key in ("problem", "status", "objective", "damper", "natural_frequencies_hz", "start",
                "metrics", "solver"):
        assert key in data
    assert set(data["damper"]) >= {"model", "mounting", "m1", "m2", "k1", "k2", "eta1", "eta2"}
    assert set(data["metrics"]) == {*OBJECTIVES, "noise-change"}
    assert data["metrics"]["noise"]["value"] is None  # no [noise] section


def test_iteration_limit_is_not_optimal(problems_dir):
    problem = small(problems_dir, "tune-d595-band-level", solver__max_iter=2)
    with pytest.warns(railtune.ConvergenceWarning, match="did not converge"):
        result = solve(problem)
    assert result.status is Status.ITERATION_LIMIT and not result.success


BAD = [
    ({"damper__k1": {"min": 5e7, "max": 1e7}}, ["[damper] k1.min", "below max"]),
    ({"damper__k1": {"min": 1e6, "max": 3e8, "initial": 1e9}}, ["[damper] k1.initial",
                                                                "within min"]),
    ({"damper__k1": {"min": 1e6}}, ["[damper] k1.max is missing"]),
    ({"support__pad_stiffness": {"min": 1e6, "max": 3e8}}, ["[support] pad_stiffness",
                                                            "[measurement]"]),
    ({"objective__band": [3000.0, 4000.0]}, ["[objective] band", "is empty"]),
    ({"objective__band": [2000.0, 100.0]}, ["[objective] band", "f_low < f_high"]),
    ({"objective__kind": "rms"}, ["[objective] kind", "band-average"]),
    ({"constraints__total_mass_max": 5.0, "damper__m1": {"min": 3.0, "max": 4.0}},
     ["[constraints] total_mass_max", "infeasible", "at least 6.514 kg"]),
    ({"constraints__natural_frequency_high": {"min": 50000.0}},
     ["natural_frequency_high.min", "infeasible"]),
    ({"solver__start": "random"}, ["[solver] start", "multistart"]),
    ({"solver__max_iter": 0}, ["[solver] max_iter"]),
    ({"solver__ipopt": {"no_such_option": 3}}, ["[solver] ipopt.no_such_option = 3",
                                                "No such IPOPT option"]),
    ({"solver__ipopt": {"max_iter": "abc"}}, ["[solver] ipopt.max_iter", "refused by IPOPT"]),
]


@pytest.mark.parametrize(("edits", "words"), BAD)
def test_bad_tuning_input(problems_dir, edits, words):
    with pytest.raises(railtune.ProblemFileError) as info:
        small(problems_dir, "tune-d595-band-average", **edits)
    message = str(info.value)
    assert "\n" not in message and message.startswith("tune-d595-band-average.toml: ")
    for word in words:
        assert word in message


def test_weighted_sum_of_objectives(problems_dir):
    """Python API: a weighted sum composes objective kinds; NLP and numpy agree."""
    from railtune.objectives import WeightedSum, objective

    problem = small(problems_dir, "tune-d595-band-level", sleepers=140, count=60)
    ws = WeightedSum(((1.0, objective("band-level", (100.0, 2000.0))),
                      (2.0, objective("decay-rate", (447.0, 2239.0)))))
    spec = dataclasses.replace(problem.tuning, objective=ws)
    damper = spec.damper({"k1": 60e6, "k2": 20e6})
    nlp = TuningNlp(spec, damper)
    expected = (spec.scenario_value(spec.scenarios[0], damper, "band-level")
                - 2.0 * dataclasses.replace(spec, objective=ws.terms[1][1]).value(damper))
    assert nlp.values(spec.scaled(damper))[0] == pytest.approx(expected, rel=1e-9)
    assert spec.value(damper) == pytest.approx(expected, rel=1e-12)
    result = solve(problem, ws)
    assert result.success and result.objective.kind == "weighted-sum"
    assert result.objective.value <= result.start.objective + 1e-9
    assert problem.tuning.objective.kind == "band-level"  # the problem is untouched
    with pytest.raises(railtune.RailtuneError, match="weighted-sum terms"):
        WeightedSum(((1.0, objective("peak", (100.0, 2000.0))),))


def test_smooth_objectives_keep_a_longer_quasi_newton_history(problems_dir):
    """Nine variables: railtune's 20 BFGS pairs converge, faster than IPOPT's default 6.

    What railtune sets is asserted exactly; how IPOPT fares with 6 pairs is IPOPT's
    (seen: 200 iterations without converging on most versions, fewer on some), so only
    the direction is asserted.
    """
    runs = {}
    for history in (None, 6):  # None: railtune's default for a smooth objective
        ipopt = {} if history is None else {"limited_memory_max_history": history}
        problem = small(problems_dir, "tune-three-mass-nine-free", sleepers=40, count=96,
                        start="given", solver__ipopt=ipopt)
        if history is None:
            nlp = TuningNlp(problem.tuning, problem.tuning.midpoint())
            assert nlp.ipopt_defaults["limited_memory_max_history"] == SMOOTH_HISTORY == 20
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)  # 6 pairs may not converge
            runs[history] = solve(problem)
    assert runs[None].status is Status.OPTIMAL
    assert runs[None].solver.iterations < 100
    assert (runs[6].status is Status.ITERATION_LIMIT
            or runs[6].solver.iterations > runs[None].solver.iterations)
    assert runs[None].objective.value <= runs[6].objective.value + 0.1  # dB: the same basin
    spec = small(problems_dir, "tune-d595-peak").tuning
    peak = TuningNlp(spec, spec.midpoint())
    assert "limited_memory_max_history" not in peak.ipopt_defaults  # the epigraph keeps 6
