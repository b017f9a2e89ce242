"""Rolling noise: each ingredient against its source or defining integral, and the whole.

The A-weighting against the IEC 61672-1 table, the contact filters and the radiation ratio
against their defining integrals, every CSV column against an independent implementation,
and the physics on the paper's track.
"""

import copy
import math
import tomllib

import mpmath
import numpy as np
import pytest
from scipy import integrate

import railtune
from railtune.analysis.noise.contact import (
    CoherentPatch,
    IncoherentPatch,
    NoContactFilter,
    coherent_patch_filter,
    incoherent_patch_filter,
)
from railtune.analysis.noise.model import (
    RADIATING_LENGTH_DB,
    NoiseSpec,
    band_sound_power,
    noise_bands,
    rail_sound_power_level_a,
    total_change,
)
from railtune.analysis.noise.radiation import (
    ConstantRadiation,
    CylinderRadiation,
    cylinder_radiation_ratio,
)
from railtune.analysis.noise.roughness import RoughnessSpectrum, iso3095_limit
from railtune.analysis.noise.weighting import a_weighting
from railtune.core.complexmath import SymComplex
from railtune.problemfile.builder import build_problem

# IEC 61672-1:2013 Table 3, A-weighting (dB) at the nominal frequencies 10 Hz ... 20 kHz
IEC_A_TABLE = {
    10: -70.4, 12.5: -63.4, 16: -56.7, 20: -50.5, 25: -44.7, 31.5: -39.4, 40: -34.6,
    50: -30.2, 63: -26.2, 80: -22.5, 100: -19.1, 125: -16.1, 160: -13.4, 200: -10.9,
    250: -8.6, 315: -6.6, 400: -4.8, 500: -3.2, 630: -1.9, 800: -0.8, 1000: 0.0, 1250: 0.6,
    1600: 1.0, 2000: 1.2, 2500: 1.3, 3150: 1.2, 4000: 1.0, 5000: 0.5, 6300: -0.1,
    8000: -1.1, 10000: -2.5, 12500: -4.3, 16000: -6.6, 20000: -9.3,
}

# EN ISO 3095:2013 Figure 2 rail roughness limit (dB re 1 um), as listed in
# shared/notes/rolling-noise-data.md: wavelength m -> level
ISO_ROUGHNESS = {
    0.4: 17.1, 0.315: 15.0, 0.25: 13.0, 0.2: 11.0, 0.16: 9.0, 0.125: 7.0, 0.1: 4.9,
    0.08: 2.9, 0.063: 0.9, 0.05: -1.1, 0.04: -3.2, 0.0315: -5.0, 0.025: -5.6, 0.02: -6.2,
    0.016: -6.8, 0.0125: -7.4, 0.01: -8.0, 0.008: -8.6, 0.0063: -9.2, 0.005: -9.8,
    0.004: -10.4, 0.00315: -11.0,
}


# -- A-weighting -----------------------------------------------------------------------------


def test_a_weighting_reproduces_the_iec_61672_table_at_base_ten_centres():
    centres = 10.0 ** (1 + np.arange(len(IEC_A_TABLE)) / 10)  # 10 Hz ... 20 kHz, exact
    got = a_weighting(centres)
    table = np.array(list(IEC_A_TABLE.values()))
    np.testing.assert_allclose(got, table, atol=0.05)
    quoted = {100: -19.1, 160: -13.4, 500: -3.2, 1000: 0.0, 2000: 1.2, 5000: 0.5}
    for nominal, value in quoted.items():
        exact = 10 ** (round(10 * math.log10(nominal)) / 10)  # 10**(n/10) Hz
        assert abs(float(a_weighting(exact)) - value) <= 0.05, nominal
    assert float(a_weighting(1000.0)) == pytest.approx(0.0, abs=1e-12)


def test_a_weighting_at_base_two_centres_would_miss_the_table():
    # why the A-weighting is taken at 10**(n/10) Hz: 1000 * 2**(-10/3) = 99.2 Hz gives -19.3
    assert abs(float(a_weighting(1000 * 2 ** (-10 / 3))) - IEC_A_TABLE[100]) > 0.1


# -- roughness ---------------------------------------------------------------------------------


def test_iso3095_limit_is_the_transcribed_table_and_interpolates_in_log_wavelength():
    spectrum = iso3095_limit()
    lam = np.array(list(ISO_ROUGHNESS))
    np.testing.assert_allclose(spectrum.level_at(lam), list(ISO_ROUGHNESS.values()),
                               atol=1e-12)
    # between two points: linear in log(lambda), so the geometric mean gets the mean level
    mid = math.sqrt(0.2 * 0.16)
    assert float(spectrum.level_at(mid)) == pytest.approx((11.0 + 9.0) / 2, abs=1e-12)
    third = 0.2 ** (2 / 3) * 0.16 ** (1 / 3)  # a third of the way in log from 0.2 to 0.16
    assert float(spectrum.level_at(third)) == pytest.approx(11.0 - 2.0 / 3, abs=1e-12)
    assert spectrum.span == (0.00315, 0.4)


def test_a_wavelength_outside_the_spectrum_names_the_band_and_the_speed():
    with pytest.raises(railtune.RailtuneError) as info:  # a band given (the default narrows)
        NoiseSpec(speeds=(80.0, 160.0), band=(100.0, 5000.0))  # 100 Hz at 160 km/h: 0.444 m
    text = str(info.value)
    assert "160 km/h" in text and "100 Hz band" in text and "0.4444 m" in text
    assert "narrow band to [125, 5000] Hz" in text and "\n" not in text
    with pytest.raises(railtune.RailtuneError, match=r"at 40 km/h the 4000 Hz band sees 0\.002791"):
        NoiseSpec(speeds=(40.0,), band=(100.0, 5000.0))  # too short for the 3.15 mm end
    NoiseSpec(speeds=(80.0, 160.0), band=(125.0, 5000.0))  # covered


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize("text, words", [
    ("wavelength_m,level_db\n0.1,1.0\n0.2,2.0\n0.15,3.0\n", "strictly increasing or decreasing"),
    ("wavelength_m,level_db\n0.1,1.0\n0.1,2.0\n", "strictly increasing or decreasing"),
    ("wavelength_m,level_db\n0.1,nan\n0.2,2.0\n", "row 2"),
    ("wavelength_m,level_db\n0.1,1.0\ninf,2.0\n", "row 3"),
    ("wavelength_m,level_db\n0.1,one\n0.2,2.0\n", "must be two numbers"),
    ("wavelength_m,level_db\n0.1,1.0,7\n0.2,2.0\n", "must be two numbers"),
    ("lambda,L\n0.1,1.0\n0.2,2.0\n", "header wavelength_m,level_db"),
    ("wavelength_m,level_db\n0.1,1.0\n", "at least two"),
    ("wavelength_m,level_db\n-0.1,1.0\n0.2,2.0\n", "> 0 m"),
])
def test_roughness_csv_errors_are_one_line_naming_the_file(tmp_path, text, words):
    path = _write(tmp_path / "r.csv", text)
    with pytest.raises(railtune.RailtuneError) as info:
        RoughnessSpectrum.from_csv(path)
    assert str(path) in str(info.value) and words in str(info.value)
    assert "\n" not in str(info.value)


def test_roughness_csv_missing_or_unreadable(tmp_path):
    with pytest.raises(railtune.RailtuneError, match="not found"):
        RoughnessSpectrum.from_csv(tmp_path / "none.csv")
    binary = tmp_path / "bin.csv"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(railtune.RailtuneError, match="cannot be read"):
        RoughnessSpectrum.from_csv(binary)
    with pytest.raises(railtune.RailtuneError, match="cannot be read"):
        RoughnessSpectrum.from_csv(tmp_path)  # a folder


def test_roughness_csv_reads_either_order(tmp_path):
    path = _write(tmp_path / "r.csv", "wavelength_m,level_db\n0.2,2.0\n\n0.1,1.0\n0.05,4.0\n")
    spectrum = RoughnessSpectrum.from_csv(path)
    np.testing.assert_array_equal(spectrum.wavelength, [0.05, 0.1, 0.2])
    np.testing.assert_array_equal(spectrum.level, [4.0, 1.0, 2.0])


# -- contact filter ----------------------------------------------------------------------------


def _patch_average_2d(ka: float, b_over_a: float = 0.75) -> float:
    """|H|^2 of the uniform average of exp(i k x) over an ellipse (a = 1), by 2-D quadrature."""
    value, _ = integrate.dblquad(lambda y, x: math.cos(ka * x), -1, 1,
                                 lambda x: -b_over_a * math.sqrt(1 - x * x),
                                 lambda x: b_over_a * math.sqrt(1 - x * x), epsabs=1e-13)
    return (value / (math.pi * b_over_a)) ** 2


def _strips_incoherent(ka: float) -> float:
    """|H|^2 of line averages adding in power over a circle (a = 1): sum c^2 sinc^2 / sum c^2."""
    def sinc2(y):
        c = math.sqrt(1 - y * y)
        return c * c * (math.sin(ka * c) / (ka * c)) ** 2 if c > 0 else 0.0

    num, _ = integrate.quad(sinc2, -1, 1, epsabs=1e-14, limit=200)
    den, _ = integrate.quad(lambda y: 1 - y * y, -1, 1)
    return num / den


@pytest.mark.parametrize("ka", [0.3, 1.0, 2.5, 3.8317, 6.0, 11.0])
def test_point_contact_filters_equal_their_defining_integrals(ka):
    assert float(coherent_patch_filter(ka)) == pytest.approx(_patch_average_2d(ka), abs=1e-10)
    assert float(incoherent_patch_filter(ka)) == pytest.approx(_strips_incoherent(ka),
                                                               rel=1e-8, abs=1e-12)


@pytest.mark.parametrize("model, point", [
    (CoherentPatch(half_length=6e-3), lambda x: (2 * mpmath.besselj(1, x) / x) ** 2),
    (IncoherentPatch(half_length=5e-3), lambda x: 3 * mpmath.pi * mpmath.struveh(1, 2 * x)
     / (8 * x * x)),
])
def test_band_contact_filter_is_the_average_over_the_band_in_log_wavenumber(model, point):
    k = 2 * np.pi / np.array([0.1, 0.02, 0.01, 0.005, 0.00315])
    half = math.log(10) / 20  # base-ten band edges: centre * 10**(+-1/20)
    a = model.half_length
    expected = [mpmath.quad(lambda u: point(mpmath.e ** u * a), [math.log(kc) - half,
                                                                 math.log(kc) + half])
                / (2 * half) for kc in k]
    np.testing.assert_allclose(model.band_power(k), np.array(expected, dtype=float),
                               rtol=1e-10)


def test_contact_filter_limits_and_the_cnossos_filter():
    k_small, k_big = 2 * np.pi / 1.0, 2 * np.pi / 2e-4
    a = 6e-3
    # small ka: 1 - (ka)^2 / 4 (from 2 J1(x)/x = 1 - x^2/8) and 1 - 4 (ka)^2 / 15 (from the
    # Struve series H1(z) = 2 z^2 / (3 pi) (1 - z^2 / 15)), (ka)^2 averaged over the band
    h = math.log(10) / 20
    mean_x2 = (k_small * a) ** 2 * math.sinh(2 * h) / (2 * h)
    for model, c in ((CoherentPatch(), 1 / 4), (IncoherentPatch(), 4 / 15)):
        loss = 1 - float(model.band_power(np.array([k_small]))[0])
        assert loss == pytest.approx(c * mean_x2, rel=1e-3)
    # large ka: 4 / (pi (ka)^3) and 3 / (4 (ka)^2), averaged over the band (the coherent one
    # keeps a fraction of an oscillation of J1^2 within the band)
    x = k_big * a
    assert float(CoherentPatch().band_power(np.array([k_big]))[0]) == pytest.approx(
        4 / (np.pi * x**3) * math.sinh(3 * h) / (3 * h), rel=0.03)
    assert float(IncoherentPatch().band_power(np.array([k_big]))[0]) == pytest.approx(
        3 / (4 * x**2) * math.sinh(2 * h) / (2 * h), rel=1e-3)
    np.testing.assert_array_equal(NoContactFilter().band_power(np.array([1.0, 1e4])), [1, 1])
    # CNOSSOS-EU Table G-2 (as amended by (EU) 2021/1226), 50 kN, 920 mm wheel, 160 ... 3.15 mm
    lam = np.array([0.16, 0.125, 0.1, 0.08, 0.063, 0.05, 0.04, 0.0315, 0.025, 0.02, 0.016,
                    0.0125, 0.01, 0.008, 0.0063, 0.005, 0.004, 0.00315])
    cnossos = np.array([0.0, -0.1, -0.1, -0.3, -0.6, -1.1, -1.3, -3.5, -5.3, -8.0, -12.0,
                        -16.8, -17.7, -18.0, -21.5, -21.8, -22.8, -24.0])
    ours = 10 * np.log10(IncoherentPatch().band_power(2 * np.pi / lam))
    assert np.max(np.abs(ours - cnossos)) < 5.0


# -- radiation ratio ---------------------------------------------------------------------------


def _cylinder_sigma_from_surface_power(ka: float) -> float:
    """Return the line dipole's sigma from its exact solution's surface intensity (mpmath).

    p = rho c U cos(theta) * (-i H1(ka) / H1'(ka)) on r = a (e^{i w t}, H = H^(2)); the power per
    unit length is (a pi / 2) Re(p_1 U*) and the reference rho c (2 pi a) U^2 / 4.
    """
    h = lambda x: mpmath.hankel2(1, x)  # noqa: E731
    impedance = -1j * h(ka) / mpmath.diff(h, ka)
    return float(mpmath.re(impedance) * (math.pi / 2) / (2 * math.pi / 4))


@pytest.mark.parametrize("ka", [0.05, 0.3, 1.0, 3.0, 10.0])
def test_cylinder_radiation_ratio_equals_the_surface_power_of_the_exact_solution(ka):
    assert float(cylinder_radiation_ratio(ka)) == pytest.approx(
        _cylinder_sigma_from_surface_power(ka), rel=1e-9)


def test_cylinder_radiation_ratio_limits():
    assert float(cylinder_radiation_ratio(1e-2)) == pytest.approx(np.pi / 2 * 1e-6, rel=1e-3)
    assert float(cylinder_radiation_ratio(80.0)) == pytest.approx(1.0, abs=1e-3)
    sigma = CylinderRadiation().ratio(np.array([100.0, 500.0, 1000.0]), 0.586)
    np.testing.assert_allclose(sigma, [0.008, 0.61, 0.97], atol=0.005)  # the docstring's
    assert np.all(np.diff(CylinderRadiation().ratio(np.geomspace(50, 700, 30), 0.586)) > 0)


# -- the damper-dependent step ------------------------------------------------------------------


def _bands(speed=100.0, **spec):
    frequency = np.geomspace(88.0, 5660.0, 300)
    noise = NoiseSpec(speeds=(speed,), band=(125.0, 4000.0), **spec)
    return noise_bands(noise, frequency, 0.6, speed), frequency


def test_pure_exponential_field_band_change_is_the_decay_rate_ratio():
    bands, frequency = _bands()
    rng = np.random.default_rng(1)
    alpha = (rng.normal(size=frequency.size) + 1j * rng.normal(size=frequency.size)) * 1e-9
    alpha = alpha[bands.line_index]
    before = rng.uniform(0.3, 10, size=bands.band.size)
    after = before * rng.uniform(1.1, 5, size=bands.band.size)
    w_before = np.array(band_sound_power(bands, alpha, before))
    w_after = np.array(band_sound_power(bands, alpha, after))
    np.testing.assert_allclose(10 * np.log10(w_after / w_before), 10 * np.log10(before / after),
                               rtol=0, atol=1e-12)
    # one ratio in every band: the A-weighted total moves by the same dB
    level = rail_sound_power_level_a(bands, alpha, before)
    assert rail_sound_power_level_a(bands, alpha, before * 3) - level == pytest.approx(
        -10 * math.log10(3), abs=1e-12)
    # 8.686 / Delta is exactly twice the EN 15461 decay length of an exponential field
    from railtune.analysis.decay import EN15461_POSITIONS, decay_length, en15461_decay_rate
    x = np.array(EN15461_POSITIONS) * 0.6
    energy = np.exp(-2 * 0.23 * x)
    dx = np.diff(np.r_[x, 2 * x[-1] - x[-2]]) / 2  # any weights: the identity is exact
    assert RADIATING_LENGTH_DB / en15461_decay_rate(energy, dx) == pytest.approx(
        2 * decay_length(energy, dx), rel=1e-15)


def test_damper_dependent_step_is_the_same_for_casadi():
    import casadi as ca

    bands, _ = _bands(120.0)
    rng = np.random.default_rng(2)
    n = bands.line_index.size
    alpha = (rng.normal(size=n) + 1j * rng.normal(size=n)) * 3e-9
    decay = rng.uniform(0.5, 8, size=bands.band.size)
    re, im, d = ca.MX.sym("re", n), ca.MX.sym("im", n), ca.MX.sym("d", bands.band.size)
    level = rail_sound_power_level_a(bands, SymComplex(re, im), d)
    f = ca.Function("level", [re, im, d], [level])
    assert float(f(alpha.real, alpha.imag, decay)) == pytest.approx(
        rail_sound_power_level_a(bands, alpha, decay), abs=1e-10)


def test_noise_bands_hold_the_constants():
    bands, _ = _bands(90.0, contact_filter=NoContactFilter(),
                      radiation_ratio=ConstantRadiation(value=0.5))
    assert bands.band.tolist() == [125, 160, 200, 250, 315, 400, 500, 630, 800, 1000, 1250, 1600,
                                   2000, 2500, 3150, 4000]
    np.testing.assert_allclose(bands.coefficient, 1.21 * 343 * 0.5 * 0.6 * 8.686
                               * (1e-6 * 10 ** (bands.roughness_db / 20)) ** 2)
    omega = 2 * np.pi * bands.frequency
    np.testing.assert_allclose(bands.wheel_contact_receptance,
                               -1 / (600 * omega**2) + 1 / 1.2e9)
    for start, stop in bands.band_slices:
        np.testing.assert_allclose(bands.line_weight[start:stop],
                                   omega[start:stop] ** 2 / (stop - start))
    with pytest.raises(ValueError):
        bands.line_weight[0] = 1.0


# -- rail share --------------------------------------------------------------------------------


def test_rail_share_total_change():
    assert total_change(-4.0, 0.0) == pytest.approx(0.0, abs=1e-15)
    assert total_change(-4.0, 1.0) == pytest.approx(-4.0, abs=1e-12)
    # by hand: 10 lg(0.5 + 0.5 * 10**-0.3) = 10 lg(0.5 + 0.250594) = 10 lg 0.750594
    assert total_change(-3.0, 0.5) == pytest.approx(-1.24595, abs=1e-5)
    assert total_change(2.0, 0.25) > 0  # louder is positive


# -- the whole table against an independent implementation --------------------------------------


def _paper_noise_data(problems_dir, **noise):
    data = tomllib.loads((problems_dir / "paper-d595-noise.toml").read_text())
    data["frequencies"]["count"] = 240
    data["noise"].update(noise)
    return data


def _independent(frequency, alpha, decay_band, decay, speeds, band_nominal, perimeter, sigma,
                 wheel_mass, contact_stiffness):
    """Return L_v, L_W per band and L_WA, per speed, written from the model's formulas."""
    n = np.round(10 * np.log10(band_nominal)).astype(int)
    f_exact = 10.0 ** (n / 10)
    k = n - 30
    lower, upper = 1000 * 2 ** (k / 3 - 1 / 6), 1000 * 2 ** (k / 3 + 1 / 6)
    rates = np.array([decay[list(decay_band).index(b)] for b in band_nominal])
    a_w = 20 * np.log10(12194.217**2 * f_exact**4 / (
        (f_exact**2 + 20.598997**2) * np.sqrt(f_exact**2 + 107.65265**2)
        * np.sqrt(f_exact**2 + 737.86223**2) * (f_exact**2 + 12194.217**2)))
    a_w -= 20 * np.log10(12194.217**2 * 1e12 / ((1e6 + 20.598997**2) * np.sqrt(
        1e6 + 107.65265**2) * np.sqrt(1e6 + 737.86223**2) * (1e6 + 12194.217**2)))
    lam_table = np.array(sorted(ISO_ROUGHNESS))
    lev_table = np.array([ISO_ROUGHNESS[x] for x in lam_table])
    out = []
    for v in speeds:
        lam = v / 3.6 / f_exact
        level = np.interp(np.log(lam), np.log(lam_table), lev_table)
        r2 = (1e-6 * 10 ** (level / 20)) ** 2
        v2 = []
        for lo, hi in zip(lower, upper, strict=True):
            inside = (frequency >= lo) & (frequency < hi)
            w = 2 * np.pi * frequency[inside]
            a = alpha[inside]
            ratio = a / (a - 1 / (wheel_mass * w**2) + 1 / contact_stiffness)
            v2.append(np.mean(w**2 * np.abs(ratio) ** 2))
        v2 = r2 * np.array(v2)
        power = 1.21 * 343 * sigma * perimeter * v2 * 8.686 / rates
        lw = 10 * np.log10(power / 1e-12)
        out.append({"wavelength": lam, "roughness": level, "velocity": 10 * np.log10(
            v2 / 25e-16), "power": lw, "a": a_w, "decay": rates,
            "lwa": 10 * np.log10(np.sum(10 ** ((lw + a_w) / 10)))})
    return out


def test_every_csv_column_recomputed_independently(problems_dir, tmp_path):
    data = _paper_noise_data(problems_dir, speed=[100.0, 140.0], contact_filter="none",
                             radiation_ratio=0.8, band=[125.0, 4000.0], rail_share=0.4)
    del data["noise"]["contact_half_length"]
    problem = build_problem(data, str(tmp_path / "p.toml"))
    result = railtune.rolling_noise(problem)
    rows = [line.split(",") for line in result.to_csv().splitlines()]
    assert rows[0] == ["speed_kmh", "band_hz", "wavelength_m", "roughness_db",
                       "contact_filter_db", "rail_velocity_db", "decay_rate_db_per_m",
                       "radiation_ratio", "sound_power_db", "a_weighting_db",
                       "sound_power_bare_db"]
    table = np.array(rows[1:], dtype=float)
    nominal = np.array([125, 160, 200, 250, 315, 400, 500, 630, 800, 1000, 1250, 1600, 2000,
                        2500, 3150, 4000.0])
    assert table.shape == (2 * nominal.size, 11)

    frequency, x0 = problem.frequency, problem.force_x
    damped = railtune.receptance(problem).values[:, 0]
    bare_track = problem.track.bare()
    bare = railtune.receptance(bare_track, frequency=frequency, force_x=x0).values[:, 0]
    dr = railtune.decay_rate(problem)
    dr_bare = railtune.decay_rate(bare_track, frequency=frequency, force_x=x0)
    common = dict(speeds=(100.0, 140.0), band_nominal=nominal, perimeter=0.586, sigma=0.8,
                  wheel_mass=600.0, contact_stiffness=1.2e9)
    with_damper = _independent(frequency, damped, dr.band, dr.decay_rate, **common)
    without = _independent(frequency, bare, dr_bare.band, dr_bare.decay_rate, **common)
    for s, speed in enumerate((100.0, 140.0)):
        rows_s = table[s * nominal.size:(s + 1) * nominal.size]
        mine, mine_bare = with_damper[s], without[s]
        np.testing.assert_array_equal(rows_s[:, 0], speed)
        np.testing.assert_array_equal(rows_s[:, 1], nominal)
        np.testing.assert_allclose(rows_s[:, 2], mine["wavelength"], rtol=1e-7)
        np.testing.assert_allclose(rows_s[:, 3], mine["roughness"], atol=2e-6)
        np.testing.assert_allclose(rows_s[:, 4], 0.0, atol=2e-6)
        np.testing.assert_allclose(rows_s[:, 5], mine["velocity"], atol=2e-6)
        np.testing.assert_allclose(rows_s[:, 6], mine["decay"], atol=2e-6)
        np.testing.assert_allclose(rows_s[:, 7], 0.8, rtol=1e-7)
        np.testing.assert_allclose(rows_s[:, 8], mine["power"], atol=2e-6)
        np.testing.assert_allclose(rows_s[:, 9], mine["a"], atol=2e-6)
        np.testing.assert_allclose(rows_s[:, 10], mine_bare["power"], atol=2e-6)
        assert result.level_a[s] == pytest.approx(mine["lwa"], abs=1e-9)
        assert result.level_a_bare[s] == pytest.approx(mine_bare["lwa"], abs=1e-9)
        change = mine["lwa"] - mine_bare["lwa"]
        assert result.delta_a[s] == pytest.approx(change, abs=1e-9)
        assert result.total_change[s] == pytest.approx(
            10 * math.log10(0.6 + 0.4 * 10 ** (change / 10)), abs=1e-9)


def test_result_is_frozen_and_plots_on_given_axes(problems_dir, tmp_path):
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    problem = build_problem(_paper_noise_data(problems_dir, speed=120.0), "p.toml")
    result = railtune.rolling_noise(problem)
    with pytest.raises(ValueError):
        result.sound_power_db[0, 0] = 0.0
    fig, ax = plt.subplots()
    assert result.plot(ax=ax) is fig  # every result's plot returns the figure it drew on
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == [f"120 km/h, with damper: {result.level_a[0]:.1f} dB(A)",
                      f"120 km/h, bare: {result.level_a_bare[0]:.1f} dB(A)"]
    plt.close(fig)
    bare = build_problem({k: v for k, v in _paper_noise_data(problems_dir, speed=120.0).items()
                          if k != "damper"}, "p.toml")
    plain = railtune.rolling_noise(bare)
    assert plain.level_a_bare is None and plain.delta_a is None and plain.total_change is None
    assert "sound_power_bare_db" not in plain.to_csv().splitlines()[0]
    assert plain.level_a[0] == pytest.approx(result.level_a_bare[0], abs=1e-9)


def test_minimal_section_takes_the_defaults_of_the_dataclasses(problems_dir):
    data = _paper_noise_data(problems_dir)
    data["noise"] = {"speed": 100.0}
    spec = build_problem(data, "p.toml").noise
    default = NoiseSpec(speeds=(100.0,))
    assert spec.speeds == (100.0,) and spec.roughness.name == default.roughness.name
    for name in ("contact_filter", "wheel_mass", "contact_stiffness", "radiation_ratio",
                 "rail_share", "band"):
        assert getattr(spec, name) == getattr(default, name), name
    assert default.contact_filter == IncoherentPatch(half_length=6e-3)
    assert default.radiation_ratio == CylinderRadiation() and default.band == (100.0, 5000.0)
    data["noise"] = {"speed": [90, 110.0], "contact_filter": "coherent-patch",
                     "contact_half_length": 0.005, "radiation_ratio": 0.7}
    spec = build_problem(data, "p.toml").noise
    assert spec.speeds == (90.0, 110.0)
    assert spec.contact_filter == CoherentPatch(half_length=0.005)
    assert spec.radiation_ratio == ConstantRadiation(value=0.7)


def test_rail_without_perimeter_and_problem_without_noise_are_refused(problems_dir):
    data = _paper_noise_data(problems_dir)
    del data["rail"]["preset"]
    with pytest.raises(railtune.RailtuneError, match="needs its cross-section perimeter in m "
                       r"\(a rail preset gives it\)") as caught:
        railtune.rolling_noise(build_problem(data, "p.toml"))
    assert (caught.value.field, caught.value.value) == ("rail.perimeter", None)
    data["rail"]["perimeter"] = 0.6
    assert railtune.rolling_noise(build_problem(data, "p.toml")).level_a.size == 3
    del data["noise"]
    with pytest.raises(railtune.RailtuneError, match="no rolling-noise spec to compute with: "
                       "give one, with at least the train speed") as caught:
        railtune.rolling_noise(build_problem(data, "p.toml"))
    assert caught.value.field == "noise.speed" and "p.toml" not in str(caught.value)


def test_presets_carry_perimeters_and_the_receptance_ignores_them(problems_dir):
    assert {name: p["perimeter"] for name, p in railtune.RAIL_PRESETS.items()} == {
        "49E1": 0.586, "54E1": 0.633, "60E1": 0.6765,
        "UIC49": 0.586, "UIC54": 0.633, "UIC60": 0.6765}
    data = tomllib.loads((problems_dir / "paper-d595-damped.toml").read_text())
    data["frequencies"]["count"] = 30
    with_p = build_problem(data)
    other = copy.deepcopy(data)
    other["rail"]["perimeter"] = 1.5
    np.testing.assert_array_equal(railtune.receptance(with_p).values,
                                  railtune.receptance(build_problem(other)).values)


# -- the paper's track ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def paper_noise(problems_dir):
    return railtune.rolling_noise(railtune.load_problem(problems_dir / "paper-d595-noise.toml"))


def test_paper_damper_reduces_the_rail_noise_at_every_speed(paper_noise):
    assert paper_noise.speeds.tolist() == [80.0, 120.0, 160.0]
    assert np.all(paper_noise.delta_a < -1.0)
    assert np.all(paper_noise.level_a_bare > paper_noise.level_a)
    assert np.all(np.diff(paper_noise.level_a) > 0)  # louder with speed
    assert np.all(np.diff(paper_noise.level_a_bare) > 0)


def test_damper_buys_more_on_soft_pads_than_on_stiff_pads(problems_dir, paper_noise):
    data = tomllib.loads((problems_dir / "paper-d595-noise.toml").read_text())
    data["support"]["pad_stiffness"] = 800e6
    stiff = railtune.rolling_noise(build_problem(data, "stiff.toml"))
    assert np.all(stiff.delta_a < 0)
    assert np.all(paper_noise.delta_a < stiff.delta_a)  # more negative on the 120 MN/m pads
