"""Bounded memory: per-line data held in pieces, the peak estimated and refused above a limit."""

import dataclasses
import tomllib
import tracemalloc

import numpy as np
import pytest

import railtune
from railtune.cli.main import main
from railtune.core.errors import RailtuneError
from railtune.derivatives.sensitivity import ReceptanceJets
from railtune.engine import wave
from railtune.model.track import DAMPER, SLEEPER
from railtune.problemfile.errors import ProblemFileError
from railtune.tuning import memory
from railtune.tuning.relaxation.evaluate import true_merits
from railtune.tuning.relaxation.grid import GridDamper, absorber_grid
from railtune.tuning.relaxation.linearise import linearise
from railtune.tuning.relaxation.modal import on_grid
from railtune.tuning.relaxation.surrogates import surrogate_of


def _noise_problem(problems_dir, lines: int):
    """Return ``tune-d595-noise`` (three speeds, 29 EN 15461 positions) on ``lines`` lines."""
    path = problems_dir / "tuning" / "tune-d595-noise.toml"
    data = tomllib.loads(path.read_text())
    data["frequencies"]["count"] = lines
    return railtune.build_problem(data, str(path))


def _grid(spec) -> GridDamper:
    """Return the relaxation's first grid damper of ``spec`` (its midpoint's modes)."""
    freqs, masses, etas = spec.midpoint().modes()
    grid_hz = absorber_grid(spec, 40, 1.25)
    return GridDamper(grid_hz=grid_hz, weights=on_grid(freqs, masses, grid_hz),
                      eta=float(np.sum(masses * etas) / np.sum(masses)))


# -- the same numbers, held in pieces ------------------------------------------------------


def test_jets_in_pieces_equal_one_run(problems_dir, monkeypatch):
    spec = _noise_problem(problems_dir, 300).tuning
    case = spec.scenarios[0].case
    f = case.frequency
    points = spec.objective.response_points(case)
    kd = spec.midpoint().dynamic_stiffness(f)

    def run():
        jets = ReceptanceJets(case.track, f, case.force_x, points,
                              {SLEEPER: case.track.support.dynamic_stiffness(f)}, (DAMPER,))
        return jets.evaluate([kd])

    whole = run()
    monkeypatch.setattr(wave, "LINES_PER_RUN", 37)  # 300 lines in 9 pieces
    pieces = run()
    for a, b in zip(whole, pieces, strict=True):
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)


def test_true_merits_in_pieces_equal_one_run_and_each_damper_alone(problems_dir, monkeypatch):
    spec = _noise_problem(problems_dir, 200).tuning
    dampers = [spec.damper_from_scaled(z) for z in ((0.2, 0.3), (0.5, 0.5), (0.9, 0.1))]
    whole = true_merits(spec, dampers)
    monkeypatch.setattr(wave, "LINES_PER_RUN", 150)  # one damper a group, two runs each
    pieces = true_merits(spec, dampers)
    np.testing.assert_allclose(pieces, whole, rtol=1e-12, atol=0)
    np.testing.assert_allclose(pieces, [spec.merit(d) for d in dampers], rtol=1e-12, atol=0)


def test_linearisation_without_the_matrix_a_gives_its_numbers(problems_dir):
    spec = _noise_problem(problems_dir, 200).tuning
    grid = _grid(spec)
    lin = linearise(spec, spec.scenarios[0], grid, 1e-9)
    a = lin.a  # the full matrix, formed only here
    w = grid.weights * 1.3
    np.testing.assert_allclose(lin.b, lin.alpha.reshape(-1) / lin.scale - a @ lin.weights,
                               rtol=1e-12, atol=1e-12 * np.max(np.abs(lin.b)))
    direct = np.max(np.abs(lin.b + a @ w).reshape(lin.alpha.shape), axis=1)
    np.testing.assert_allclose(lin.line_magnitudes(w), direct, rtol=1e-12)
    rows = lin.rows_at(np.arange(0, lin.frequency.size, 7))
    np.testing.assert_array_equal(lin.a_rows(rows), a[rows])


# -- what is held per line --------------------------------------------------------------------


def _traced_peak(fn) -> int:
    """Return the peak traced memory (bytes) of calling ``fn``, above what was held before."""
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        fn()
        return tracemalloc.get_traced_memory()[1] - before
    finally:
        tracemalloc.stop()


def test_noise_surrogate_holds_no_matrix_of_lines_by_points_by_grid(problems_dir):
    """The convex model of the noise holds a few receptance-sized arrays, not A.

    A, (lines x 29 points, 40 absorbers) complex, is 40 times the receptance: the model
    that formed it (as the relaxation did) peaked at some 24 times what the linearisation
    itself holds (receptance, derivative, absorbers); the bound is three times that.
    """
    import cvxpy as cp

    spec = _noise_problem(problems_dir, 1500).tuning
    grid = _grid(spec)
    lin = linearise(spec, spec.scenarios[0], grid, 1e-9)
    held = lin.alpha.nbytes + lin.deriv.nbytes + lin.kappa.nbytes
    surrogate = surrogate_of(spec.single_objective())
    w = cp.Variable(grid.weights.size)
    peak = _traced_peak(lambda: surrogate.model(spec.single_objective(), lin, w, 1e-9, 0.0))
    assert peak < 3 * held, f"{peak / 1e6:.1f} MB for {held / 1e6:.1f} MB held"


def test_true_merits_hold_one_group_of_candidates(problems_dir):
    """The candidates' receptances are held a group at a time, not all at once.

    Twelve candidates at once held twelve receptances and the engine's intermediates of
    twelve times the lines (well over 100 receptances); in pieces, one candidate's and one
    run's, some 15 receptances at these sizes.
    """
    spec = _noise_problem(problems_dir, 3000).tuning
    spec = dataclasses.replace(spec, scenarios=spec.scenarios[:1])
    case = spec.scenarios[0].case
    lines = spec.objective.lines(case.frequency).size
    one = lines * spec.objective.response_points(case).size * 16  # one receptance, bytes
    dampers = [spec.damper_from_scaled(np.array([z, 1 - z])) for z in np.linspace(0.1, 0.9, 12)]
    peak = _traced_peak(lambda: true_merits(spec, dampers))
    assert peak < 30 * one, f"{peak / 1e6:.1f} MB for {one / 1e6:.1f} MB per candidate"


# -- the estimate and the limit -----------------------------------------------------------------


def test_estimate_grows_linearly_with_the_lines(problems_dir):
    counts = (400, 800, 1200)
    estimates = [memory.estimate_solve_bytes(_noise_problem(problems_dir, n).tuning)
                 for n in counts]
    lines = [sum(spec_lines) for spec_lines in (
        [spec.objective.lines(s.case.frequency).size for s in spec.scenarios]
        for spec in (_noise_problem(problems_dir, n).tuning for n in counts))]
    slopes = np.diff(estimates) / np.diff(lines)
    np.testing.assert_allclose(slopes, slopes[0], rtol=1e-12)
    per_line = memory.LINE_BYTES + memory.POINT_BYTES * 29  # 29 EN 15461 positions
    np.testing.assert_allclose(slopes[0], per_line, rtol=1e-12)
    assert estimates[0] > memory.BASE_BYTES


def test_default_limit_is_half_the_machine():
    import os

    from railtune.optim.memory import default_memory_limit

    total = os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    assert default_memory_limit() == pytest.approx(total / 2 / 1e9)


def test_solve_refuses_above_the_limit_in_one_line(problems_dir):
    problem = railtune.load_problem(problems_dir / "tuning" / "tune-d595-noise.toml")
    with pytest.raises(RailtuneError) as caught:
        railtune.solve(problem, memory_limit=0.01)
    message = str(caught.value)
    assert "\n" not in message and "0.01 GB" in message and "fewer frequency lines" in message
    assert f"{memory.estimate_solve_bytes(problem.tuning) / 1e9:.3g} GB" in message


def test_file_limit_refuses_naming_file_key_and_value(problems_dir, tmp_path):
    text = (problems_dir / "tuning" / "tune-d595-band-level.toml").read_text()
    path = tmp_path / "small-limit.toml"
    path.write_text(text + "\n[solver]\nmemory_limit = 0.05\n")
    problem = railtune.load_problem(path)
    assert problem.tuning.solver.memory_limit == 0.05
    from railtune.problemfile.errors import in_file

    with pytest.raises(ProblemFileError) as caught, in_file(problem.source):
        railtune.solve(problem)
    (line,) = str(caught.value).splitlines()
    assert line.startswith(f"{path}: [solver] memory_limit = 0.05: the solve (")
    assert "would need about" in line and "more than the memory limit, 0.05 GB" in line


@pytest.mark.parametrize("value", ["-1.0", "0", "1e9", '"8 GB"'])
def test_bad_memory_limit_in_the_file_is_one_line(problems_dir, tmp_path, value):
    text = (problems_dir / "tuning" / "tune-d595-band-level.toml").read_text()
    path = tmp_path / "bad-limit.toml"
    path.write_text(text + f"\n[solver]\nmemory_limit = {value}\n")
    with pytest.raises(ProblemFileError) as caught:
        railtune.load_problem(path)
    (line,) = str(caught.value).splitlines()
    assert str(path) in line and "[solver] memory_limit" in line and "GB" in line


def test_cli_refuses_with_exit_2_one_line_and_no_output(problems_dir, tmp_path, capsys):
    out = tmp_path / "tuned.json"
    path = problems_dir / "tuning" / "tune-d595-noise.toml"
    assert main(["solve", str(path), "--out", str(out), "--memory-limit", "0.01"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"railtune: error: {path}: the solve (") and "would need" in line
    assert "0.01 GB" in line
    assert not out.exists()


def test_cli_refuses_a_bad_limit_option(problems_dir, tmp_path, capsys):
    path = problems_dir / "tuning" / "tune-d595-band-level.toml"
    assert main(["solve", str(path), "--memory-limit", "-3"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "memory_limit = -3.0" in line and "GB" in line


def test_a_solve_under_the_limit_runs(problems_dir):
    problem = railtune.load_problem(problems_dir / "tuning" / "tune-d595-band-level.toml")
    estimate = memory.estimate_solve_bytes(problem.tuning)
    result = railtune.solve(problem, memory_limit=2 * estimate / 1e9)
    assert result.converged


# -- the benchmark ---------------------------------------------------------------------------------


@pytest.mark.slow
def test_memory_benchmark_quick_measures_every_command(tmp_path):
    from benchmarks import bench_memory

    figures = bench_memory.main(["--quick", "--out-dir", str(tmp_path)])
    assert set(figures) == {label for label, _, _ in bench_memory.COMMANDS}
    assert all(r["peak"] > 10e6 for rows in figures.values() for r in rows)
    text = (tmp_path / "memory.md").read_text()
    assert "slope (bytes per line)" in text and "estimate / measured" in text


# -- calibrate: the same limit --------------------------------------------------------------------


def test_calibrate_refuses_above_the_limit(problems_dir, tmp_path, capsys):
    import shutil

    folder = problems_dir / "calibration"
    for name in ("site-a.toml", "site-a-tdr.csv"):
        shutil.copy(folder / name, tmp_path / name)
    path = tmp_path / "site-a.toml"
    out = tmp_path / "fitted.toml"
    assert main(["calibrate", str(path), "--out", str(out), "--memory-limit", "0.01"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith(f"railtune: error: {path}: the fit (") and "0.01 GB" in line
    assert not out.exists()
    path.write_text(path.read_text() + "\n[solver]\nmemory_limit = 0.02\n")
    with pytest.raises(ProblemFileError) as caught:
        railtune.calibrate(railtune.load_problem(path))
    (line,) = str(caught.value).splitlines()
    assert line.startswith(f"{path}: [solver] memory_limit = 0.02: the fit (")


def test_fit_estimate_counts_the_decay_rate_positions():
    from railtune.calibration.fit import (
        FIT_BASE_BYTES,
        FIT_LINE_BYTES,
        FIT_POINT_BYTES,
        estimate_fit_bytes,
    )

    assert estimate_fit_bytes(((1000, 29), (500, 1))) == pytest.approx(
        FIT_BASE_BYTES + 1000 * (FIT_LINE_BYTES + 29 * FIT_POINT_BYTES)
        + 500 * (FIT_LINE_BYTES + FIT_POINT_BYTES))
