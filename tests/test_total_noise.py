"""Total rolling noise: sleepers and wheel beside the rail, each against an independent route.

- the sleeper masses' displacement against the finite-element model, which has them as
  degrees of freedom of their own;
- the sleepers' band power against a sum over every support of the paper's dense eq (35);
- the infinite track's Bloch-tail sum against long truncated tracks;
- the baffled plate's radiation ratio against its limits and a brute-force Rayleigh integral;
- the wheel's band power against the CNOSSOS-EU table it comes from;
- every new CSV column recomputed from the model's formulas written out here.
"""

import dataclasses
import io
import math

import numpy as np
import pytest
from fe_model import FETrack
from scipy.special import j1

import railtune
from railtune.analysis.noise.cnossos import wheel_transfer_per_axle
from railtune.analysis.noise.model import (
    C_AIR,
    RHO_AIR,
    W_REF,
    noise_bands,
    rolling_noise,
    sound_power_level_a,
    source_band_powers,
)
from railtune.analysis.noise.radiation import (
    BaffledPlateRadiation,
    ConstantRadiation,
    baffled_plate_radiation_ratio,
)
from railtune.analysis.noise.sleeper import support_energy, support_positions
from railtune.analysis.noise.weighting import a_weighting
from railtune.analysis.noise.wheel import wheel_preset
from railtune.core.errors import RailtuneError


@pytest.fixture(scope="module")
def paper(problems_dir):
    return railtune.load_problem(problems_dir / "paper-d595-noise.toml")


def _lines(frequency, nominal):
    """Return the grid lines of a band: base-two edges 1000 2^(k/3) 2^(+-1/6), as railtune."""
    centre = 1000 * 2 ** (round(3 * math.log2(nominal / 1000)) / 3)
    return (frequency >= centre * 2 ** (-1 / 6)) & (frequency < centre * 2 ** (1 / 6))


def total_spec(problem, **changes):
    spec = dataclasses.replace(problem.noise, rail_share=None, sleeper_area=0.3125,
                               wheel=wheel_preset("cnossos-920mm"))
    return dataclasses.replace(spec, **changes) if changes else spec


# -- the sleepers' vibration ----------------------------------------------------------------


def test_sleeper_masses_move_as_the_fe_model_moves_them(paper):
    track = dataclasses.replace(paper.case.track, sleepers=20)
    frequency = np.array([80.0, 250.0, 700.0, 982.0, 2000.0, 4000.0])
    x0 = 9.5 * track.spacing
    fe = FETrack.from_track(track).first_mass_displacements(frequency, x0)[:, :20]
    ours = (track.support.sleeper_transmissibility(frequency)[:, None]
            * track.receptance(frequency, x0, track.sleeper_positions))
    assert np.max(np.abs(fe - ours)) < 1e-6 * np.max(np.abs(fe))


@pytest.mark.slow  # the dense eq (35) on 140 sleepers, about 15 s
def test_sleeper_band_power_equals_a_dense_sum_over_every_support(paper):
    """Each band's W_s from the model equals the sum over the supports of the dense eq (35)."""
    track = dataclasses.replace(paper.case.track, sleepers=140)  # EN 15461 needs >= 133
    grid = np.geomspace(175.0, 2300.0, 90)  # the 200-2000 Hz bands, 7 lines each
    case = dataclasses.replace(paper.case, track=track, force_x=69.5 * track.spacing,
                               frequency=grid)
    spec = total_spec(paper, band=(200.0, 2000.0), speeds=(100.0,))
    result = rolling_noise(case, spec)
    f = case.frequency
    x0 = case.force_x
    dense = track.receptance(f, x0, np.append(x0, track.sleeper_positions), method="dense")
    alpha_r, to_supports = dense[:, 0], dense[:, 1:]
    w = 2 * np.pi * f
    t = track.support.sleeper_transmissibility(f)
    force = 1 / (alpha_r - 1 / (spec.wheel_mass * w**2) + 1 / spec.contact_stiffness)
    velocity2 = np.sum(np.abs(w[:, None] * t[:, None] * to_supports * force[:, None]) ** 2,
                       axis=1)  # every sleeper's |v|^2 per unit roughness, summed
    bands = noise_bands(spec, f, track.rail.perimeter, 100.0, track.support)
    for i, band in enumerate(result.band):
        lines = _lines(f, band)
        mean = velocity2[lines].mean() * bands.excitation[i]
        sigma = BaffledPlateRadiation(length=1.25, width=0.25).ratio(np.array([bands.centre[i]]))
        expected = 10 * np.log10(RHO_AIR * C_AIR * sigma[0] * 0.3125 * mean / W_REF)
        assert result.sleeper_power_db[0, i] == pytest.approx(expected, abs=0.1)


def test_infinite_track_sum_equals_long_truncated_tracks(paper):
    infinite = railtune.load_problem(paper.source.replace("paper-d595-noise",
                                                          "paper-d595-infinite"))
    track = infinite.case.track
    frequency = np.array([100.0, 300.0, 600.0, 982.0, 1500.0, 2500.0])
    x0 = infinite.case.force_x
    ours = support_energy(track, frequency, x0)
    for n in (400, 1200):
        finite = dataclasses.replace(track, sleepers=n)
        shift = (n // 2 - 1) * track.spacing  # the same place in a bay, mid-track
        long = support_energy(finite, frequency, x0 + shift)
        tol = 0.01 if n == 1200 else 0.2
        assert np.max(np.abs(10 * np.log10(long / ours))) < tol, n
        assert np.all(long <= ours * (1 + 1e-9)) or n == 1200  # a truncated sum is a part


def test_bloch_tail_does_not_depend_on_where_it_starts(paper, monkeypatch):
    import railtune.analysis.noise.sleeper as sleeper

    infinite = railtune.load_problem(paper.source.replace("paper-d595-noise",
                                                          "paper-d595-infinite"))
    frequency = np.geomspace(100, 5000, 9)
    base = support_energy(infinite.case.track, frequency, infinite.case.force_x)
    for near in (1, 6):
        monkeypatch.setattr(sleeper, "NEAR_BAYS", near)
        again = support_energy(infinite.case.track, frequency, infinite.case.force_x)
        np.testing.assert_allclose(again, base, rtol=1e-10)


def test_support_positions_cover_the_truncated_track(paper):
    track = paper.case.track
    np.testing.assert_array_equal(support_positions(track, paper.case.force_x),
                                  track.sleeper_positions)


# -- radiation ratio of the sleeper ---------------------------------------------------------


def test_baffled_plate_limits():
    k = np.array([0.01, 0.05])
    np.testing.assert_allclose(baffled_plate_radiation_ratio(k, 1.25, 0.25),
                               k**2 * 1.25 * 0.25 / (2 * np.pi), rtol=2e-3)
    high = baffled_plate_radiation_ratio(np.array([150.0, 300.0]), 1.25, 0.25)
    np.testing.assert_allclose(high, 1.0, atol=0.02)


def _rayleigh_brute_force(k, points, area):
    """Sigma = (k / (2 pi S)) sum sum sin(k r) / r dS dS' over a cloud of equal-area cells."""
    p = points
    r = np.hypot(p[:, None, 0] - p[None, :, 0], p[:, None, 1] - p[None, :, 1])
    cell = area / len(p)
    with np.errstate(invalid="ignore", divide="ignore"):
        kernel = np.where(r > 0, np.sin(k * r) / r, k)
    return k / (2 * np.pi * area) * kernel.sum() * cell**2


@pytest.mark.parametrize("k", [2.0, 8.0, 20.0])
def test_baffled_plate_against_a_brute_force_rayleigh_integral(k):
    """The reduced 2-D quadrature against the 4-D double surface integral, midpoint rule."""
    a, b, n = 0.6, 0.25, (96, 40)
    u = (np.arange(n[0]) + 0.5) / n[0] * a
    v = (np.arange(n[1]) + 0.5) / n[1] * b
    points = np.array([(x, y) for x in u for y in v])
    brute = _rayleigh_brute_force(k, points, a * b)
    assert baffled_plate_radiation_ratio(np.array([k]), a, b)[0] == pytest.approx(brute,
                                                                                rel=3e-3)


def test_the_same_rayleigh_integral_gives_the_circular_piston():
    """The brute-force integral of the test above reproduces 1 - J1(2ka)/(ka) on a disc."""
    radius, k, n = 0.3, 9.0, 70
    g = (np.arange(n) + 0.5) / n * 2 * radius - radius
    x, y = np.meshgrid(g, g)
    inside = x**2 + y**2 <= radius**2
    points = np.column_stack([x[inside], y[inside]])
    area = points.shape[0] * (2 * radius / n) ** 2
    ka = k * radius
    assert _rayleigh_brute_force(k, points, area) == pytest.approx(1 - j1(2 * ka) / ka,
                                                                   rel=5e-3)


def test_plate_quadrature_is_converged():
    k = np.array([5.0, 40.0, 90.0])
    import railtune.analysis.noise.radiation as radiation

    ours = radiation.baffled_plate_radiation_ratio(k, 1.25, 0.25)
    doubled = radiation.baffled_plate_radiation_ratio(np.append(k, 2 * 90.0), 1.25, 0.25)[:3]
    np.testing.assert_allclose(ours, doubled, rtol=1e-8)  # more points: the same values


# -- the wheel ------------------------------------------------------------------------------


def test_wheel_band_power_is_the_cnossos_table_per_contact(paper):
    spec = total_spec(paper)
    result = rolling_noise(paper.case, spec)
    table = wheel_transfer_per_axle(920)
    per_axle = dict(zip(table.band_hz.tolist(), table.level_db.tolist(), strict=True))
    for s in range(len(result.speeds)):
        for i, band in enumerate(result.band):
            expected = (result.roughness_db[s, i] + result.contact_filter_db[s, i]
                        + per_axle[float(band)] - 10 * math.log10(2))
            assert result.wheel_power_db[s, i] == pytest.approx(expected, abs=1e-9)


# -- the total and the CSV ------------------------------------------------------------------


def _csv(text):
    lines = text.strip().splitlines()
    header = lines[0].split(",")
    values = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
    return {name: values[:, j] for j, name in enumerate(header)}


def test_every_new_csv_column_recomputed_independently(paper):
    spec = total_spec(paper)
    result = rolling_noise(paper.case, spec)
    table = _csv(result.to_csv())
    n_band = len(result.band)
    case = paper.case
    f = case.frequency
    for name in ("sleeper_power_db", "sleeper_power_bare_db", "wheel_power_db",
                 "total_power_db", "total_power_bare_db"):
        assert name in table
    for s, speed in enumerate(result.speeds):
        rows = slice(s * n_band, (s + 1) * n_band)
        bands = noise_bands(spec, f, case.track.rail.perimeter, speed, case.track.support)
        for damped, suffix in ((True, ""), (False, "_bare")):
            track = case.track if damped else case.track.bare()
            alpha = track.receptance(f, case.force_x, np.append(case.force_x,
                                                                track.sleeper_positions))
            w = 2 * np.pi * f
            force2 = 1 / np.abs(alpha[:, 0] - 1 / (spec.wheel_mass * w**2)
                                + 1 / spec.contact_stiffness) ** 2
            t2 = np.abs(track.support.sleeper_transmissibility(f)) ** 2
            v2 = w**2 * t2 * np.sum(np.abs(alpha[:, 1:]) ** 2, axis=1) * force2
            sleeper = []
            for i, band in enumerate(result.band):
                lines = _lines(f, band)
                sigma = bands.sleeper_radiation_ratio[i]
                sleeper.append(RHO_AIR * C_AIR * sigma * 0.3125 * bands.excitation[i]
                               * v2[lines].mean())
            np.testing.assert_allclose(table[f"sleeper_power{suffix}_db"][rows],
                                       10 * np.log10(np.array(sleeper) / 1e-12), atol=2e-6)
            rail = table["sound_power_db" if damped else "sound_power_bare_db"][rows]
            wheel = table["wheel_power_db"][rows]
            total = 10 * np.log10(10 ** (rail / 10) + 10 ** (wheel / 10)
                                  + np.array(sleeper) / 1e-12)
            np.testing.assert_allclose(table[f"total_power{suffix}_db"][rows], total,
                                       atol=2e-6)


def test_total_level_is_the_a_weighted_sum_of_the_sources(paper):
    spec = total_spec(paper)
    result = rolling_noise(paper.case, spec)
    a = a_weighting(result.centre)
    for bare in (False, True):
        per = [result.source_power_db(name, bare) for name in ("rail", "sleeper", "wheel")]
        expected = 10 * np.log10(sum(np.sum(10 ** ((p + a) / 10), axis=1) for p in per))
        np.testing.assert_allclose(result.level_a_total(bare), expected, atol=1e-9)
    np.testing.assert_allclose(sum(result.share_a(name) for name in result.sources), 1.0)
    # the rail-only fields are those of a rail-only calculation
    rail_only = rolling_noise(paper.case, dataclasses.replace(paper.noise))
    np.testing.assert_allclose(result.level_a, rail_only.level_a, atol=1e-9)


def test_total_changes_less_than_the_rail_and_the_wheel_not_at_all(paper):
    result = rolling_noise(paper.case, total_spec(paper))
    rail_change = result.delta_a
    assert np.all(result.delta_a_total < 0) and np.all(result.delta_a_total > rail_change)
    np.testing.assert_array_equal(result.source_power_db("wheel", bare=True),
                                  result.source_power_db("wheel"))


def test_the_damper_dependent_step_is_the_same_for_casadi(paper):
    import casadi as ca

    from railtune.core.complexmath import SymComplex

    spec = total_spec(paper, speeds=(120.0,))
    case = paper.case
    bands = noise_bands(spec, case.frequency, case.track.rail.perimeter, 120.0, case.track.support)
    alpha = case.track.receptance(case.frequency, case.force_x, [case.force_x])[:, 0]
    alpha = alpha[bands.line_index]
    energy = support_energy(case.track, case.frequency, case.force_x)[bands.line_index]
    rates = np.linspace(1.0, 8.0, len(bands.band))
    numeric = sound_power_level_a(bands, alpha, rates, energy)
    re, im, e = (ca.MX.sym(n, alpha.size) for n in ("re", "im", "e"))
    expression = sound_power_level_a(bands, SymComplex(re, im), list(rates), e)
    value = ca.Function("f", [re, im, e], [expression])(alpha.real, alpha.imag, energy)
    assert float(value) == pytest.approx(float(numeric), abs=1e-10)
    powers = source_band_powers(bands, alpha, rates, energy)
    assert set(powers) == {"rail", "sleeper", "wheel"}


# -- the specification ----------------------------------------------------------------------


@pytest.mark.parametrize("changes, words", [
    ({"rail_share": 0.8}, "rail_share = 0.8 with a wheel"),
    ({"sources": ("rail", "ballast")}, "unknown source 'ballast'"),
    ({"sources": ("rail", "rail")}, "twice"),
    ({"sources": "rail"}, "must be a list"),
])
def test_bad_sources_are_refused(paper, changes, words):
    with pytest.raises(RailtuneError, match=words):
        total_spec(paper, **changes)


def test_an_undescribed_source_is_refused(paper):
    with pytest.raises(RailtuneError, match="names 'wheel' but it is not described: give wheel"):
        dataclasses.replace(paper.noise, rail_share=None, sources=("rail", "wheel"))
    with pytest.raises(RailtuneError, match="sleeper_area"):
        dataclasses.replace(paper.noise, sources=("sleeper",))


def test_sources_default_to_what_is_described_and_select(paper):
    assert paper.noise.summed_sources == ("rail",)
    assert total_spec(paper).summed_sources == ("rail", "sleeper", "wheel")
    picked = total_spec(paper, sources=("wheel", "rail"))
    assert picked.summed_sources == ("rail", "wheel")
    result = rolling_noise(paper.case, picked)
    assert result.sleeper_power_db is None and "sleeper_power_db" not in result.to_csv()
    assert isinstance(total_spec(paper, sleeper_radiation_ratio=ConstantRadiation(value=1.0)
                                 ).sleeper_radiation, ConstantRadiation)


def test_replacing_a_described_source_resolves_afresh(paper):
    """The fields keep what was given: a replaced area or wheel is what is summed."""
    rail_only = dataclasses.replace(paper.noise, rail_share=None)
    both = dataclasses.replace(rail_only, sleeper_area=0.3125, wheel=wheel_preset("cnossos-920mm"))
    assert both.summed_sources == ("rail", "sleeper", "wheel")
    wider = dataclasses.replace(both, sleeper_area=0.6)
    assert wider.sleeper_radiation.length == pytest.approx(0.6 / 0.25)
    assert dataclasses.replace(wider, sleeper_area=None, wheel=None).summed_sources == ("rail",)


def test_the_plot_shows_every_source(paper, tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    result = rolling_noise(paper.case, total_spec(paper, speeds=(80.0, 160.0)))
    ax = result.plot().axes
    labels = " ".join(line.get_label() for line in ax[0].get_lines())
    assert "sleeper" in labels and "wheel" in labels and "total" in labels
    buffer = io.BytesIO()
    ax[0].figure.savefig(buffer, format="png")
    assert buffer.tell() > 10_000
