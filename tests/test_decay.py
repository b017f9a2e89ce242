"""EN 15461 decay rate: formula, positions, bands and the EN ISO 3095 curve."""

import dataclasses

import numpy as np
import pytest

import railtune
from railtune.analysis.bands import band_energy, third_octave_bands
from railtune.analysis.decay import (
    EN15461_POSITIONS,
    ISO3095_VERTICAL_LIMIT,
    decay_rate,
    decay_rate_from_receptance,
    position_weights,
)


def test_positions_and_weights():
    assert len(EN15461_POSITIONS) == 29 and EN15461_POSITIONS[-1] == 66
    dx = position_weights(np.array(EN15461_POSITIONS, dtype=float))
    assert dx[0] == 0.125 and dx[1] == 0.25 and dx[10] == pytest.approx(0.375)
    assert dx[-2] == 9.0 and dx[-1] == 12.0  # (66 - 48) / 2 and the last gap 66 - 54


@pytest.mark.parametrize("true_rate", [3.0, 10.0])
def test_exponential_decay_is_recovered(true_rate):
    """|alpha|^2 falling as 10^(-DR x / 10) gives DR back, to the quadrature error."""
    d = 0.6
    x = np.array(EN15461_POSITIONS) * d
    f = np.linspace(900.0, 1100.0, 11)
    values = np.tile(10 ** (-true_rate * x / 20), (f.size, 1)) * (1 + 0.5j)
    bands, rates, lines = decay_rate_from_receptance(f, x, values)
    assert [b.nominal for b in bands] == [1000.0]
    assert lines[0] == 11
    # trapezoid-like weights on the EN grid: about 1 % at these rates
    assert rates[0] == pytest.approx(true_rate, rel=0.02)


def test_band_energy_is_mean_square_inside_exact_edges():
    band = next(b for b in third_octave_bands(900, 1100) if b.nominal == 1000)
    assert band.lower == pytest.approx(1000 * 2 ** (-1 / 6)) and band.upper == pytest.approx(
        1000 * 2 ** (1 / 6))
    f = np.array([890.0, 891.0, 1000.0, 1122.0, 1123.0])
    values = np.array([[100.0], [1.0], [2.0j], [3.0], [100.0]])
    np.testing.assert_allclose(band_energy(f, values, band), [(1 + 4 + 9) / 3])


def test_bands_are_selected_by_nominal_frequency():
    assert [b.nominal for b in third_octave_bands(50.0, 5000.0)][::5] == [
        50.0, 160.0, 500.0, 1600.0, 5000.0]
    assert [b.nominal for b in third_octave_bands(100.0, 200.0)] == [100.0, 125.0, 160.0, 200.0]


def test_iso3095_curve_shipped_as_data():
    assert ISO3095_VERTICAL_LIMIT[250] == 2.0 and ISO3095_VERTICAL_LIMIT[800] == 2.19
    assert ISO3095_VERTICAL_LIMIT[5000] == 0.8 and 200 not in ISO3095_VERTICAL_LIMIT


def test_damper_raises_decay_around_ppr_and_track_result_shape(problems_dir):
    track = railtune.load_problem(problems_dir / "paper-d595-damped.toml").track
    track = dataclasses.replace(track, sleepers=140)
    f = np.geomspace(700.0, 1400.0, 120)
    damped = decay_rate(track, f)
    bare = decay_rate(track.bare(), f)
    assert list(damped.band) == [800.0, 1000.0, 1250.0]
    assert np.all(damped.decay_rate > bare.decay_rate)
    assert damped.decay_rate[1] > 4 * bare.decay_rate[1]  # 1.7 vs 0.22 dB/m at 1 kHz
    np.testing.assert_allclose(damped.distances, np.array(EN15461_POSITIONS) * track.spacing)


def test_decay_rate_at_a_given_force_point_and_too_short_track(problems_dir):
    track = railtune.load_problem(problems_dir / "paper-d595-bare.toml").track
    f = np.geomspace(900.0, 1100.0, 20)
    at_start = decay_rate(track, f, force_x=10.5 * track.spacing)
    assert at_start.force_x == pytest.approx(10.5 * 0.595)
    with pytest.raises(railtune.TrackTooShortError, match="at least 78 sleepers"):
        decay_rate(dataclasses.replace(track, sleepers=70), f, force_x=10.5 * track.spacing)
    with pytest.raises(railtune.TrackTooShortError, match="at least 133 sleepers"):
        decay_rate(dataclasses.replace(track, sleepers=132), f)
