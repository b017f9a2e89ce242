"""Convex relaxation: feasible, passive starts that beat the midpoint; DCP and Clarabel."""

import dataclasses
import tomllib
from pathlib import Path

import cvxpy as cp
import numpy as np
import pytest

from railtune.model.dampers import OneMassDamper, TwoMassDamper
from railtune.objectives import OBJECTIVES, BandPower
from railtune.optim.status import Status
from railtune.problemfile.builder import build_problem
from railtune.tuning.relaxation import RelaxationResult, relax
from railtune.tuning.relaxation.convex import step_model
from railtune.tuning.relaxation.grid import GridDamper
from railtune.tuning.relaxation.linearise import linearise

RECEPTANCE_KINDS = tuple(k for k, c in OBJECTIVES.items() if not c.needs_noise)
"""The kinds computed from receptances alone (noise needs a [noise] section)."""

EXAMPLE = Path(__file__).resolve().parent.parent / "problems" / "tuning" / "tune-d595-peak.toml"


def example(kind=None, damper=None, constraints=None, scenarios=None, aggregate=None):
    """Return the example tuning problem with sections of its parsed TOML replaced."""
    data = tomllib.loads(EXAMPLE.read_text())
    if kind is not None:
        data["objective"]["kind"] = kind
    if aggregate is not None:
        data["objective"]["aggregate"] = aggregate
    if damper is not None:
        data["damper"] = damper
    if constraints is not None:
        data["constraints"] = constraints
    if scenarios is not None:
        data["scenarios"] = scenarios
    return build_problem(data, "tune-d595-variant.toml").tuning


FREE_K = {"min": 1e6, "max": 300e6}
TWO_MASS = {"model": "two-mass", "mounting": "m1-on-rail", "m1": 3.65, "m2": 3.514,
            "k1": FREE_K, "k2": FREE_K, "eta1": 0.35, "eta2": 0.25}
FREE_M = {"min": 0.3, "max": 5.0}
THREE_MASS = {"model": "three-mass", "m1": 2.0, "m2": 2.5, "m3": 2.664, "k1": FREE_K,
              "k2": FREE_K, "k3": FREE_K, "eta1": 0.35, "eta2": 0.25, "eta3": 0.25}

CASES = {
    "peak": {},
    "band-average": {"kind": "band-average"},
    "band-level": {"kind": "band-level"},
    "decay-rate": {"kind": "decay-rate"},
    "one-mass": {"kind": "band-average",
                 "damper": {"model": "one-mass", "m1": 7.164, "k1": FREE_K, "eta1": 0.35}},
    "free-masses": {"kind": "band-level",
                    "damper": {**TWO_MASS, "m1": {"min": 0.5, "max": 5.0},
                               "m2": {"min": 0.5, "max": 5.0}},
                    "constraints": {"total_mass_max": 6.0}},
    "high-frequency-bound": {"kind": "band-average",
                             "constraints": {"natural_frequency_high": {"min": 1100.0}}},
    "m2-on-rail": {"kind": "band-level", "damper": {**TWO_MASS, "mounting": "m2-on-rail"}},
    "two-scenarios-mean": {"kind": "band-average", "aggregate": "mean",
                           "scenarios": [{"name": "595 mm"},
                                         {"name": "544 mm", "support": {"spacing": 0.544}}]},
    "three-mass-frequency-bound": {"kind": "band-level", "damper": THREE_MASS,
                                   "constraints": {"natural_frequency_high": {"min": 1500.0}}},
    "three-mass-free-masses": {"kind": "band-level",
                               "damper": {**THREE_MASS, "mounting": "m3-on-rail",
                                          **dict.fromkeys(("m1", "m2", "m3"), FREE_M)},
                               "constraints": {"total_mass_max": 6.0}},
    "parallel-free-masses": {"kind": "band-level",
                             "damper": {"model": "parallel", "k1": FREE_K, "k2": FREE_K,
                                        "k3": FREE_K, "eta1": 0.35, "eta2": 0.25, "eta3": 0.25,
                                        **dict.fromkeys(("m1", "m2", "m3"), FREE_M)},
                             "constraints": {"total_mass_max": 6.0}},
}
# the midpoint must not beat the relaxation on these (the brief's acceptance cases)
MUST_BEAT_MIDPOINT = ("band-average", "band-level", "one-mass", "free-masses",
                      "three-mass-free-masses", "parallel-free-masses")


def passive(damper) -> bool:
    """All masses and stiffnesses positive, all loss factors non-negative."""
    values = damper.values()
    return (all(values[n] > 0 for n in values if n[0] in "mk")
            and all(values[n] >= 0 for n in values if n.startswith("eta")))


@pytest.fixture(scope="module")
def results():
    out = {}
    for name, edits in CASES.items():
        spec = example(**edits)
        out[name] = (spec, relax(spec))
    return out


@pytest.mark.parametrize("name", list(CASES))
def test_relaxation_is_feasible_passive_and_convex(results, name):
    spec, result = results[name]
    assert isinstance(result, RelaxationResult)
    assert spec.feasible(result.damper), spec.constraints.violations(result.damper)
    assert passive(result.damper)
    assert type(result.damper) is type(spec.scenarios[0].case.track.damper)
    assert result.is_dcp
    assert result.solver == "CLARABEL"
    assert result.iterations >= 1
    assert result.statuses and all(s is Status.OPTIMAL for s in result.statuses)
    assert result.status == result.statuses[-1]
    assert result.objective == pytest.approx(spec.value(result.damper), rel=1e-12)
    assert result.midpoint_objective == pytest.approx(spec.value(spec.midpoint()), rel=1e-12)
    assert result.weights.shape == result.grid_hz.shape
    assert np.all(result.weights >= 0)
    assert np.all(np.diff(result.grid_hz) > 0)
    # fixed parameters stay fixed
    base = spec.scenarios[0].case.track.damper
    for key, value in base.values().items():
        if key not in spec.names:
            assert result.damper.values()[key] == value


@pytest.mark.parametrize("name", MUST_BEAT_MIDPOINT)
def test_relaxation_beats_the_midpoint(results, name):
    spec, result = results[name]
    assert spec.merit(result.damper) < spec.merit(spec.midpoint())


def test_example_helps(results):  # its time is measured by benchmarks/bench_relaxation, not here
    result = results["peak"][1]
    assert result.seconds > 0
    # the midpoint's peak is the 100 Hz track resonance; a damper tuned near it cuts it
    assert result.objective < 0.9 * result.midpoint_objective


def test_natural_frequency_bound_moves_the_high_mode(results):
    spec, result = results["high-frequency-bound"]
    assert result.damper.natural_frequencies()[1] >= 1100.0 * (1 - 1e-6)
    assert not spec.feasible(spec.midpoint())  # the midpoint's high mode is at 564 Hz


def test_candidates_moved_out_of_frequency_bounds_are_repaired():
    # k2 fixed: the k1 that from_natural_frequencies pairs with the target k2 is
    # kept, which moves the high mode out of its narrow window
    spec = example(kind="band-level", damper={**TWO_MASS, "k2": 20e6},
                   constraints={"natural_frequency_high": {"min": 900.0, "max": 905.0}})
    result = relax(spec)
    assert spec.feasible(result.damper)
    assert 900.0 * (1 - 1e-6) <= result.damper.natural_frequencies()[1] <= 905.0 * (1 + 1e-6)
    assert result.damper.k2 == 20e6
    assert "repaired" in result.note


def test_mass_budget_is_met(results):
    result = results["free-masses"][1]
    assert result.damper.total_mass <= 6.0 * (1 + 1e-6)
    assert result.weights.sum() <= 6.0 * (1 + 1e-6)


def test_decay_rate_rises(results):
    result = results["decay-rate"][1]
    assert result.objective > result.midpoint_objective


def test_spec_is_untouched_and_result_frozen():
    spec = example(kind="band-average")
    problem = spec.scenarios[0].case
    before = (spec.variables, spec.constraints, problem.track, problem.frequency.copy())
    result = relax(spec)
    assert (spec.variables, spec.constraints, problem.track) == before[:3]
    np.testing.assert_array_equal(problem.frequency, before[3])
    with pytest.raises(dataclasses.FrozenInstanceError):
        result.objective = 0.0


@pytest.mark.parametrize("mounting", TwoMassDamper.mountings)
def test_modal_decomposition_is_exact_when_undamped(mounting):
    damper = TwoMassDamper(m1=3.65, m2=3.514, k1=50.63e6, k2=5.617e6, eta1=0.0, eta2=0.0,
                           mounting=mounting)
    freqs, masses, _ = damper.modes()
    np.testing.assert_allclose(freqs, damper.natural_frequencies(), rtol=1e-12)
    assert masses.sum() == pytest.approx(damper.total_mass, rel=1e-12)
    grid = GridDamper(grid_hz=freqs, weights=masses, eta=0.0)
    f = np.array([50.0, 300.0, 900.0, 2000.0])
    np.testing.assert_allclose(grid.dynamic_stiffness(f), damper.dynamic_stiffness(f),
                               rtol=1e-12)
    one = OneMassDamper(m1=2.0, k1=8e6, eta1=0.2)
    freqs, masses, etas = one.modes()
    assert (freqs[0], masses[0], etas[0]) == pytest.approx(
        (one.natural_frequencies()[0], 2.0, 0.2), rel=1e-12)


@pytest.mark.parametrize("kind", RECEPTANCE_KINDS)
def test_convex_model_is_tight_at_the_linearisation_point(kind):
    """With no room to move, the model's value is the true merit (a surrogate check)."""
    spec = example(kind=kind)
    grid_hz = np.geomspace(80.0, 2500.0, 30)
    weights = np.zeros(30)
    weights[[8, 20]] = [4.0, 3.164]
    grid = GridDamper(grid_hz=grid_hz, weights=weights, eta=0.3)
    merit = spec.merit(grid)
    scale = 1e-9
    lins = [linearise(spec, s, grid, scale) for s in spec.scenarios]
    problem, _ = step_model(spec, lins, weights, 1e-6, (7.164, 7.164), scale, merit)
    assert problem.is_dcp()
    problem.solve(solver=cp.CLARABEL)
    assert problem.status == "optimal"
    unit = scale if kind in ("peak", "band-average") else 1.0
    assert merit + problem.value * unit == pytest.approx(merit, rel=1e-5)


# -- the lean relaxation: each shortcut gives the numbers of the long way ---------------------


def test_energy_factor_is_the_weighted_sum_of_squares():
    """Per-line compression (many points) and row-block QR give the same quadratic form."""
    rng = np.random.default_rng(0)
    grid = GridDamper(grid_hz=np.geomspace(80.0, 2500.0, 30), weights=rng.uniform(0, 0.5, 30),
                      eta=0.3)
    for kind in ("band-level", "decay-rate"):  # one point; 29 points
        spec = example(kind=kind)
        lin = linearise(spec, spec.scenarios[0], grid, 1e-9)
        rows = lin.rows_at(np.arange(0, lin.frequency.size, 3))
        weights = rng.uniform(0.1, 1.0, rows.size)
        r = lin.energy_factor(rows, weights)
        assert r.shape == (31, 31) and np.allclose(r, np.triu(r))
        for w in (grid.weights, rng.uniform(0, 1, 30), np.zeros(30)):
            direct = np.sum(weights * np.abs(lin.b[rows] + lin.a[rows] @ w) ** 2)
            assert np.sum((r @ np.append(w, 1.0)) ** 2) == pytest.approx(direct, rel=1e-9)


def test_triangular_factor_of_a_tall_matrix_in_blocks():
    from railtune.tuning.relaxation.linearise import triangular_factor

    rows = np.random.default_rng(1).normal(size=(2000, 41))
    r = triangular_factor(rows)
    assert r.shape == (41, 41) and np.allclose(r, np.triu(r))
    np.testing.assert_allclose(r.T @ r, rows.T @ rows, rtol=1e-10, atol=1e-9)
    short = triangular_factor(rows[:5])  # fewer rows than columns: zero-padded
    assert short.shape == (41, 41) and not short[5:].any()


def test_batched_candidate_evaluation_matches_one_by_one():
    """One engine run over stacked lines gives spec.merit exactly; the linear ranking too."""
    from railtune.tuning.relaxation.evaluate import linear_merits, stiffness_table, true_merits

    for edits in ({}, CASES["decay-rate"], CASES["two-scenarios-mean"],
                  CASES["parallel-free-masses"]):
        spec = example(**edits)
        dampers = [spec.damper_from_scaled(np.full(len(spec.variables), z))
                   for z in (0.2, 0.5, 0.7)]
        np.testing.assert_array_equal(true_merits(spec, dampers),
                                      [spec.merit(d) for d in dampers])
        f = spec.scenarios[0].case.frequency
        np.testing.assert_array_equal(stiffness_table(dampers, f),
                                      [d.dynamic_stiffness(f) for d in dampers])
        grid = GridDamper(grid_hz=np.geomspace(80.0, 2500.0, 30), eta=0.3,
                          weights=np.where(np.isin(np.arange(30), [8, 20]), 3.0, 0.0))
        lins = [linearise(spec, s, grid, 1e-9) for s in spec.scenarios]
        one_by_one = [spec.objective.merit(spec.objective.aggregate(
            [spec.objective.value(BandPower.of(lin.frequency, lin.receptance(
                d.dynamic_stiffness(lin.frequency)), lin.spacing)) for lin in lins],
            spec.aggregate)) for d in dampers]
        np.testing.assert_allclose(linear_merits(spec, lins, dampers), one_by_one, rtol=1e-13)


@pytest.mark.parametrize("kind", RECEPTANCE_KINDS)
def test_objective_values_of_a_batch(kind):
    spec = example(kind=kind)
    f, alpha = spec.scenario_receptance(spec.scenarios[0], spec.midpoint())
    power = np.abs(alpha) ** 2 * np.array([1.0, 0.5, 2.0])[:, None, None]
    power[1, ::7] *= 3.0
    from railtune.tuning.relaxation.evaluate import batch_values

    spacing = spec.scenarios[0].case.track.spacing
    values = batch_values(spec.objective, BandPower(frequency=f, power=power, spacing=spacing))
    one_by_one = [spec.objective.value(BandPower(frequency=f, power=p, spacing=spacing))
                  for p in power]
    np.testing.assert_allclose(values, one_by_one, rtol=1e-13)


def test_band_groups_are_the_bands_lines():
    from railtune.analysis.bands import third_octave_bands
    from railtune.objectives import band_groups

    rng = np.random.default_rng(2)
    for f, band in ((np.linspace(100.0, 2000.0, 381), (100.0, 2000.0)),
                    (np.linspace(440.0, 2240.0, 361), (447.0, 2239.0)),
                    (rng.uniform(10.0, 3000.0, 500), (80.0, 2500.0)),
                    (np.array([1000.0]), (900.0, 1100.0))):
        expected = [g for b in third_octave_bands(*band) if (g := np.flatnonzero(
            (f >= b.lower) & (f < b.upper) & (f >= band[0] * (1 - 1e-12))
            & (f <= band[1] * (1 + 1e-12)))).size]
        groups = band_groups(f, band)
        assert len(groups) == len(expected)
        for g, e in zip(groups, expected, strict=True):
            np.testing.assert_array_equal(g, e)


@pytest.mark.parametrize("edits", [{}, {"scenarios": [{"name": "595 mm"}, {
    "name": "544 mm", "support": {"spacing": 0.544}}]}])
def test_peak_working_set_step_equals_the_full_model(edits):
    """The peak's step on a grown working set of lines is the step on every line."""
    from railtune.tuning.relaxation.convex import solve_step

    spec = example(**edits)
    grid = GridDamper(grid_hz=np.geomspace(80.0, 2500.0, 30), eta=0.3,
                      weights=np.where(np.isin(np.arange(30), [3, 12]), 3.582, 0.0))
    merit = spec.merit(grid)
    lins = [linearise(spec, s, grid, 1e-9) for s in spec.scenarios]
    args = (grid.weights, 1.0, (7.164, 7.164), 1e-9, merit)
    step = solve_step(spec, lins, *args)
    problem, _ = step_model(spec, lins, *args)
    problem.solve(solver=cp.CLARABEL)
    assert step.status is Status.OPTIMAL and step.is_dcp and step.ran
    assert step.lines < sum(lin.frequency.size for lin in lins)
    assert step.value == pytest.approx(problem.value, rel=1e-5)
    # the working set's solution is as good on every line as the full model's
    full = max(np.max(lin.line_magnitudes(step.weights)) for lin in lins)
    assert full - merit / 1e-9 == pytest.approx(problem.value, rel=1e-5)


def test_working_set_grows_when_the_peak_moves():
    """Above the track resonance the peak moves out of the starting set: it grows."""
    from railtune.objectives import Peak
    from railtune.tuning.relaxation.convex import solve_step

    spec = dataclasses.replace(example(), objective=Peak(band=(300.0, 2000.0)))
    grid = GridDamper(grid_hz=np.geomspace(80.0, 2500.0, 30), eta=0.3,
                      weights=np.where(np.isin(np.arange(30), [10, 25]), 3.582, 0.0))
    merit = spec.merit(grid)
    lins = [linearise(spec, s, grid, 1e-9) for s in spec.scenarios]
    args = (grid.weights, 1.0, (7.164, 7.164), 1e-9, merit)
    step = solve_step(spec, lins, *args)
    assert step.status is Status.OPTIMAL
    assert step.solves == 2 and step.lines < lins[0].frequency.size
    problem, _ = step_model(spec, lins, *args)
    problem.solve(solver=cp.CLARABEL)
    assert step.value == pytest.approx(problem.value, rel=1e-5)


@pytest.mark.slow
def test_relaxation_benchmark_runs():
    import subprocess
    import sys

    root = Path(__file__).resolve().parent.parent
    proc = subprocess.run([sys.executable, "-m", "benchmarks.bench_relaxation", "--quick"],
                          cwd=root, capture_output=True, text=True, check=True)
    assert "Stages" in proc.stdout and "canonicalisation" in proc.stdout
    assert "tune-d595-peak" in proc.stdout


def test_a_parallel_damper_with_free_loss_factors_relaxes():
    """The loss-factor options are set on each screened candidate of any damper model.

    They were set with ``dataclasses.replace``, which a ParallelDamper (its loss factors
    are not fields of its own) refused with a TypeError.
    """
    root = Path(__file__).resolve().parent.parent
    data = tomllib.loads((root / "problems" / "hard" / "hard-parallel-peak.toml").read_text())
    data["frequencies"]["count"] = 40
    data["support"]["sleepers"] = 40
    for name in ("eta1", "eta2", "eta3"):
        data["damper"][name] = {"min": 0.05, "max": 0.5}
    spec = build_problem(data, "parallel.toml").tuning
    result = relax(spec)
    assert spec.feasible(result.damper)
    assert {n: result.damper.values()[n] for n in ("eta1", "eta2", "eta3")} != {
        "eta1": 0.3, "eta2": 0.3, "eta3": 0.3}  # loss factors set from the options, not kept
    assert result.objective <= result.midpoint_objective
