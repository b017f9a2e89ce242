"""Unit slips (a speed in m/s, a grid in kHz, a damper in g or MN/m), in Python and the CLI."""

import tomllib
import warnings

import numpy as np
import pytest
from test_solve_report import toml_text

import railtune
from railtune.cli import main
from railtune.objectives import BandLevel, Peak
from railtune.objectives.base import partial_band_note
from railtune.problemfile.builder import build_problem

PAPER_DAMPER = {"m1": 3.65, "m2": 3.514, "k1": 50.63e6, "k2": 5.617e6, "eta1": 0.35,
                "eta2": 0.25}


def _slips(build):
    """Return the RailtuneWarning messages ``build()`` emits (every other warning an error)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        build()
    assert all(issubclass(w.category, railtune.RailtuneWarning) for w in caught), \
        [str(w.message) for w in caught]
    return [str(w.message) for w in caught]


def _track(**damper):
    rail = railtune.Rail(**railtune.RAIL_PRESETS["49E1"])
    support = railtune.Support(pad_stiffness=120e6, pad_loss_factor=0.3, sleeper_mass=131.0,
                               ballast_stiffness=60e6, ballast_loss_factor=0.6)
    return railtune.Track(rail=rail, support=support, spacing=0.595, sleepers=30,
                          damper=railtune.TwoMassDamper(**{**PAPER_DAMPER, **damper}))


def _case(frequency, **damper):
    track = _track(**damper)
    return railtune.Case(track=track, force_x=track.centre_mid_bay,
                         response_x=(track.centre_mid_bay,), frequency=frequency)


def _noise_file(problems_dir, **noise):
    data = tomllib.loads((problems_dir / "paper-d595-noise.toml").read_text())
    data["frequencies"]["count"] = 120
    data["noise"].update(noise)
    return data


def test_a_railtune_warning_is_a_user_warning_with_its_field():
    assert issubclass(railtune.RailtuneWarning, UserWarning)
    slip = railtune.RailtuneWarning("m/s?", field="noise.speed", value=22)
    assert (slip.field, slip.value) == ("noise.speed", 22)


def test_a_damper_in_grams_warns_in_python_where_it_is_built():
    with pytest.warns(railtune.RailtuneWarning, match=r"total mass 3654 kg per bay is "
                      r"implausible .* check the units \(masses in kg\)") as caught:
        railtune.TwoMassDamper(**{**PAPER_DAMPER, "m1": 3650.0})
    assert caught[0].filename == __file__  # the line that built it, not railtune's
    assert _slips(lambda: railtune.TwoMassDamper(**PAPER_DAMPER)) == []


def test_stiffnesses_in_mn_per_m_warn_when_the_damper_is_built():
    (slip,) = _slips(lambda: railtune.TwoMassDamper(**{**PAPER_DAMPER, "k1": 120.0,
                                                        "k2": 120.0}))
    assert slip.startswith("natural frequencies 0.572 Hz, 1.48 Hz: a rail damper is tuned")
    assert "120 MN/m is 120e6" in slip
    # said once: the problem does not say it again as natural frequencies off its grid
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", railtune.RailtuneWarning)
        slipped = _case(np.linspace(50.0, 2000.0, 20), k1=120.0, k2=120.0)
    assert _slips(lambda: railtune.Problem(name="units", case=slipped)) == []


def test_a_damper_tuned_off_the_grid_warns_when_the_problem_is_built():
    f = np.linspace(50.0, 2000.0, 20)
    slipped, plausible = _case(f, k1=3e9, k2=3e9), _case(f)
    (slip,) = _slips(lambda: railtune.Problem(name="units", case=slipped))
    assert "all lie outside the grid 50-2000 Hz" in slip and "120 MN/m is 120e6" in slip
    assert _slips(lambda: railtune.Problem(name="plausible", case=plausible)) == []
    # a case on an objective band the damper misses (as a solve restricts it) is no slip
    assert _slips(lambda: _case(np.linspace(1500.0, 2000.0, 5))) == []


def test_a_grid_in_khz_blames_the_grid_not_the_stiffness():
    (slip,) = _slips(lambda: _case(np.linspace(0.05, 5.0, 20)))
    assert slip.startswith("the frequency grid ends at 5 Hz, below 50 Hz")
    assert "given in kHz" in slip and "stiffness" not in slip


def test_a_speed_in_m_per_s_warns_naming_the_unit():
    slips = _slips(lambda: railtune.NoiseSpec(speeds=(22.0, 33.0, 44.0), band=(125.0, 1600.0)))
    assert slips == [f"a train speed of {v:g} km/h: rolling noise is rarely assessed below "
                     f"50 km/h; was it given in m/s? (speeds in km/h: {v:g} m/s is "
                     f"{3.6 * v:g} km/h)" for v in (22, 33, 44)]
    assert _slips(lambda: railtune.NoiseSpec(speeds=(50.0, 80.0), band=(125.0, 1600.0))) == []


def test_a_problem_file_warns_once_naming_the_file_and_key(problems_dir):
    data = _noise_file(problems_dir, speed=33.0, band=[125.0, 1600.0])
    assert _slips(lambda: build_problem(data, "n.toml")) == [
        "n.toml: [noise] speed = 33.0: a train speed of 33 km/h: rolling noise is rarely assessed "
        "below 50 km/h; was it given in m/s? (speeds in km/h: 33 m/s is 118.8 km/h)"]
    data = tomllib.loads((problems_dir / "paper-d595-damped.toml").read_text())
    data["frequencies"].update(min=0.05, max=5.0, count=20)
    (slip,) = _slips(lambda: build_problem(data, "khz.toml"))
    assert slip.startswith("khz.toml: [frequencies] max = 5.0: the frequency grid ends at 5 Hz")


def test_a_slip_that_makes_the_file_fail_is_said_with_the_error(problems_dir, tmp_path, capsys):
    path = tmp_path / "ms.toml"  # at 22 km/h the 2000 Hz band's wavelength is too short
    path.write_text(toml_text(_noise_file(problems_dir, speed=22.0)))
    assert main(["noise", str(path)]) == 2
    warning, error = capsys.readouterr().err.splitlines()
    assert warning.startswith(f"railtune: warning: {path}: [noise] speed = 22.0: a train speed "
                              f"of 22 km/h") and "given in m/s" in warning
    assert error.startswith("railtune: error: ")


def test_the_command_line_prints_each_slip_once(problems_dir, tmp_path, capsys):
    data = tomllib.loads((problems_dir / "paper-d595-damped.toml").read_text())
    data["support"]["sleepers"] = 30
    data["frequencies"].update(min=0.05, max=5.0, count=20)
    path = tmp_path / "khz.toml"
    path.write_text(toml_text(data))
    with warnings.catch_warnings():
        warnings.simplefilter("error", railtune.RailtuneWarning)  # none escapes as a warning
        assert main(["receptance", str(path)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert err == [f"railtune: warning: {path}: [frequencies] max = 5.0: the frequency grid ends "
                   f"at 5 Hz, below 50 Hz, where a track is hardly assessed; were the "
                   f"frequencies given in kHz? (frequencies in Hz: 5 kHz is 5000)"]


@pytest.mark.parametrize("speed", [*np.geomspace(1.0, 600.0, 40), 145.0, 160.0])
def test_the_default_band_works_at_every_speed_the_schema_accepts(speed):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", railtune.RailtuneWarning)  # below 50 km/h: m/s?
        spec = railtune.NoiseSpec(speeds=(float(speed),))
    assert spec.bands and all(spec.roughness.covers(lam) for lam in spec.wavelengths(speed))
    if 57.0 <= speed <= 140.0:  # the whole default: 100-5000 Hz, and no note
        assert spec.band == (100.0, 5000.0) and spec.band_note == ""
    else:
        assert spec.band_note.startswith(f"bands {spec.band[0]:g}-{spec.band[1]:g} Hz, chosen "
                                         f"from the speed")


def test_the_noise_command_says_the_band_it_chose_from_the_speed(problems_dir, tmp_path,
                                                                 capsys):
    data = _noise_file(problems_dir, speed=[80.0, 160.0])
    del data["noise"]["band"]
    path = tmp_path / "fast.toml"
    path.write_text(toml_text(data))
    assert main(["noise", str(path)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "bands 125-5000 Hz" in out[0]
    assert out[1] == ("bands 125-5000 Hz, chosen from the speed: the default 100-5000 Hz holds "
                      "wavelengths the roughness 'iso3095-limit' does not cover at 80, 160 km/h")
    assert railtune.NoiseSpec(speeds=(160.0,), band=(125.0, 5000.0)).band_note == ""


def test_an_objective_band_beyond_the_grid_is_said_once_with_what_is_optimised(problems_dir):
    data = tomllib.loads((problems_dir / "tuning" / "tune-d595-band-level.toml").read_text())
    assert _slips(lambda: build_problem(data, "t.toml")) == []  # band = grid: nothing to say
    data["objective"]["band"] = [50.0, 3000.0]
    assert _slips(lambda: build_problem(data, "t.toml")) == [
        "t.toml: [objective] band = [50.0, 3000.0]: the objective band 50-3000 Hz reaches beyond "
        "the frequency grid 100-2000 Hz: only 100-2000 Hz is optimised; widen the grid or narrow "
        "the band"]


def test_bands_read_only_in_part_are_named_with_the_share_read():
    frequency = np.geomspace(100.0, 2000.0, 200)
    level = BandLevel(band=(100.0, 2000.0))
    note = partial_band_note([level], frequency)
    assert "100 Hz over 100-111.4 Hz (47 % of 88.39-111.4 Hz)" in note
    assert "2000 Hz over 1782-2000 Hz (50 % of 1782-2245 Hz)" in note
    assert "125 Hz" not in note and "1600 Hz" not in note  # whole bands are not named
    # a grid past the end bands' edges: the band objective still keeps to its own band ...
    wide = np.geomspace(80.0, 2500.0, 300)
    assert "100 Hz over 100-111.4 Hz" in partial_band_note([level], wide)
    # ... a band given by its edges is read whole, and a peak has no bands to name
    assert partial_band_note([BandLevel(band=(88.4, 2245.0))], wide) == ""
    assert partial_band_note([Peak(band=(100.0, 2000.0))], frequency) == ""


def test_a_solve_reports_its_part_read_bands_in_its_record_and_summary(problems_dir):
    problem = railtune.load_problem(problems_dir / "tuning" / "tune-d595-band-level.toml")
    result = railtune.solve(problem)
    (note,) = result.objective.notes
    assert note.startswith("one-third-octave bands read only in part") and "100 Hz over" in note
    assert f"note: {note}" in result.summary().splitlines()
    assert type(result).from_dict(result.to_dict()).objective.notes == (note,)


def test_a_noise_solve_says_the_bands_chosen_from_the_speed(problems_dir, tmp_path):
    data = tomllib.loads((problems_dir / "tuning" / "tune-d595-noise.toml").read_text())
    data["noise"]["speed"] = [160.0]
    data["noise"].pop("band", None)
    data["frequencies"]["count"] = 150
    path = tmp_path / "fast.toml"
    path.write_text(toml_text(data))
    result = railtune.solve(railtune.load_problem(path))
    assert result.objective.notes == (
        "bands 125-5000 Hz, chosen from the speed: the default 100-5000 Hz holds wavelengths "
        "the roughness 'iso3095-limit' does not cover at 160 km/h",)


def test_a_rail_loss_factor_in_per_cent_warns_in_python_and_the_file(problems_dir):
    preset = {**railtune.RAIL_PRESETS["49E1"], "loss_factor": 2.0}
    (slip,) = _slips(lambda: railtune.Rail(**preset))
    assert slip.startswith("a rail loss factor of 2: a steel rail damps some 0.01 to 0.02")
    assert "2 % is 0.02" in slip
    assert _slips(lambda: railtune.Rail(**{**preset, "loss_factor": 0.02})) == []
    data = tomllib.loads((problems_dir / "paper-d595-damped.toml").read_text())
    data["rail"]["loss_factor"] = 2.0
    (line,) = _slips(lambda: build_problem(data, "t.toml"))  # once, naming file and key
    assert line.startswith("t.toml: [rail] loss_factor = 2.0: a rail loss factor of 2")
