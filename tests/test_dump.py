"""Writing a problem back as a problem file: the file loads as the same problem.

The round trip runs over every shipped problem; content is compared field by field
(numbers and arrays exactly), so a key the dump forgets or rounds shows as the field
that differs.  A problem built in Python is written too, with its data in CSV beside it.
"""

import dataclasses
import enum
import tomllib
from pathlib import Path

import numpy as np
import pytest

import railtune
from railtune.analysis.noise.roughness import RoughnessSpectrum
from railtune.core.errors import RailtuneError
from railtune.problemfile.builder import build_problem
from railtune.problemfile.dump import dump_problem, problem_tables

PROBLEMS = Path(__file__).resolve().parent.parent / "problems"
SHIPPED = sorted(PROBLEMS.rglob("*.toml"))


def content(value, skip=("source",)):
    """Return ``value`` as nested plain data: dataclass fields, arrays as bytes and shape."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return (type(value).__name__, {f.name: content(getattr(value, f.name), skip)
                                       for f in dataclasses.fields(value) if f.name not in skip})
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    if isinstance(value, (tuple, list)):
        return [content(v, skip) for v in value]
    if isinstance(value, dict):
        return {k: content(v, skip) for k, v in value.items()}
    if isinstance(value, enum.Enum):
        return value.value
    return value


def test_the_round_trip_covers_every_shipped_problem():
    assert len(SHIPPED) >= 30 and any(p.parent.name == "tuning" for p in SHIPPED)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: str(p.relative_to(PROBLEMS)))
def test_a_dumped_problem_loads_as_the_same_problem(path):
    problem = railtune.load_problem(path)
    tables = problem_tables(problem, folder=path.parent)
    again = build_problem(tables, str(path))
    assert content(again) == content(problem)
    lines = problem.frequency[:: max(1, problem.frequency.size // 8)]
    before = problem.track.receptance(lines, problem.force_x, problem.response_x)
    after = again.track.receptance(lines, again.force_x, again.response_x)
    assert np.asarray(after).tobytes() == np.asarray(before).tobytes()


def test_dump_writes_a_file_that_loads_with_its_header(tmp_path):
    problem = railtune.load_problem(PROBLEMS / "calibration" / "site-a.toml")
    out = tmp_path / "sub" / "copy.toml"
    out.parent.mkdir()
    text = dump_problem(problem, out, header="# written by a test\n\n")
    assert text.startswith("# written by a test\n") and out.read_text() == text
    tables = tomllib.loads(text)
    named = out.parent / tables["measurement"]["decay_rate"]  # relative to the new file
    assert named.resolve() == (PROBLEMS / "calibration" / "site-a-tdr.csv").resolve()
    again = railtune.load_problem(out)
    assert content(again, ("source",)) == content(problem, ("source",))


def test_without_tuning_the_design_variables_are_written_at_their_values(tmp_path):
    problem = railtune.load_problem(PROBLEMS / "tuning" / "tune-d595-peak.toml")
    tables = problem_tables(problem, tuning=False)
    assert "objective" not in tables and "scenarios" not in tables
    assert all(isinstance(v, (int, float, str)) for v in tables["damper"].values())
    again = build_problem(tables)
    assert again.tuning is None
    assert content(again.track) == content(problem.track)


def test_data_built_in_code_goes_beside_the_file_as_csv(tmp_path):
    problem = railtune.load_problem(PROBLEMS / "paper-d595-noise.toml")
    roughness = RoughnessSpectrum(np.array([1.0, 0.1, 0.001]), np.array([10.0, 0.0, -10.0]))
    noise = dataclasses.replace(problem.noise, roughness=roughness)
    problem = dataclasses.replace(problem, noise=noise, source="<memory>")
    with pytest.raises(RailtuneError, match="built in code") as caught:
        problem_tables(problem)
    assert caught.value.field == "noise.roughness"
    out = tmp_path / "built.toml"
    dump_problem(problem, out)
    assert tomllib.loads(out.read_text())["noise"]["roughness"] == "built.roughness.csv"
    again = railtune.load_problem(out)
    np.testing.assert_array_equal(again.noise.roughness.level, roughness.level)
    np.testing.assert_array_equal(again.noise.roughness.wavelength, roughness.wavelength)


def test_numpy_numbers_built_in_code_are_written_as_numbers():
    problem = railtune.load_problem(PROBLEMS / "paper-d595-bare.toml")
    support = dataclasses.replace(problem.track.support, pad_stiffness=np.float64(3e8))
    track = dataclasses.replace(problem.track, support=support, sleepers=np.int64(200))
    built = dataclasses.replace(problem, case=dataclasses.replace(problem.case, track=track))
    tables = problem_tables(built)
    assert type(tables["support"]["pad_stiffness"]) is float
    assert type(tables["support"]["sleepers"]) is int


def test_a_grid_a_file_cannot_say_is_refused_naming_the_key():
    problem = railtune.load_problem(PROBLEMS / "paper-d595-bare.toml")
    case = dataclasses.replace(problem.case, frequency=np.array([100.0, 150.0, 400.0]))
    with pytest.raises(RailtuneError, match="neither linear nor geometric") as caught:
        problem_tables(dataclasses.replace(problem, case=case))
    assert caught.value.field == "frequencies.scale"


def test_calibrate_fits_a_problem_built_in_python(tmp_path):
    from railtune.calibration.fit import CalibrationSpec
    from railtune.calibration.measurements import MeasuredDecayRate
    from railtune.optim.variables import DesignVariable

    site = railtune.load_problem(PROBLEMS / "calibration" / "site-a.toml")
    true = dataclasses.replace(site.track.support, pad_stiffness=400e6, pad_loss_factor=0.2)
    track = dataclasses.replace(site.track, support=true, sleepers=140, damper=None)
    x = track.centre_mid_bay
    case = railtune.Case(track=track, force_x=x, response_x=(x,), force_at="mid-bay",
                         frequency=np.geomspace(88.0, 5660.0, 200))
    measured = railtune.decay_rate(railtune.Problem(name="true", case=case))
    keep = (measured.band >= 100) & (measured.band <= 5000)
    spec = CalibrationSpec(
        (DesignVariable("pad_stiffness", 50e6, 2e9), DesignVariable("pad_loss_factor", 0.05, 0.6,
                                                                    log=False)),
        {"decay_rate": MeasuredDecayRate(measured.band[keep], measured.decay_rate[keep])})
    start = dataclasses.replace(track, support=dataclasses.replace(
        true, pad_stiffness=spec.parameters[0].midpoint, pad_loss_factor=0.325))
    problem = railtune.Problem(name="built", case=dataclasses.replace(case, track=start),
                               calibration=spec)
    result = railtune.calibrate(problem)
    assert result.fit.values["pad_stiffness"] == pytest.approx(400e6, rel=1e-3)
    assert result.problem.calibration is None
    assert result.problem.track.support.pad_stiffness == result.fit.values["pad_stiffness"]
    out = tmp_path / "fitted.toml"
    text = result.fitted_toml(out)
    assert text.startswith("# Fitted by railtune calibrate from <memory>")
    assert content(railtune.load_problem(out).case) == content(result.problem.case)


def test_a_material_a_file_cannot_name_is_refused_not_dropped():
    from railtune.model.materials import ConstantLoss

    @dataclasses.dataclass(frozen=True)
    class Stiffer(ConstantLoss):
        def complex_stiffness(self, stiffness, loss_factor, omega):
            return super().complex_stiffness(2 * stiffness, loss_factor, omega)

    problem = railtune.load_problem(PROBLEMS / "paper-d595-damped.toml")
    support = dataclasses.replace(problem.track.support, pad_material=Stiffer())
    track = dataclasses.replace(problem.track, support=support)
    built = dataclasses.replace(problem, case=dataclasses.replace(problem.case, track=track))
    with pytest.raises(RailtuneError, match="Stiffer material") as caught:
        problem_tables(built)
    assert caught.value.field == "support.pad_loss_factor"
    damper = dataclasses.replace(problem.track.damper, material=Stiffer())
    track = dataclasses.replace(problem.track, damper=damper)
    built = dataclasses.replace(problem, case=dataclasses.replace(problem.case, track=track))
    with pytest.raises(RailtuneError, match="the damper is of a Stiffer material"):
        problem_tables(built)


def test_solver_options_are_written_once_for_the_tuning_and_the_fit():
    problem = railtune.load_problem(PROBLEMS / "calibration" / "site-a.toml")
    assert "solver" not in problem_tables(problem)  # both at their own defaults
    tuning = dataclasses.replace(problem.tuning, solver=dataclasses.replace(
        problem.tuning.solver, max_iter=500))
    with pytest.raises(RailtuneError, match="different solver options") as caught:
        problem_tables(dataclasses.replace(problem, tuning=tuning))
    assert (caught.value.field, caught.value.value) == ("solver.max_iter", 500)
    calibration = dataclasses.replace(problem.calibration, solver=dataclasses.replace(
        problem.calibration.solver, max_iter=500))
    both = dataclasses.replace(problem, tuning=tuning, calibration=calibration)
    tables = problem_tables(both, folder=PROBLEMS / "calibration")
    assert tables["solver"] == {"max_iter": 500}
    again = build_problem(tables, str(PROBLEMS / "calibration" / "site-a.toml"))
    assert content(again) == content(both)
