"""What ``railtune solve`` reports: the comparison record, at_bound, the printed summary."""

import json
import os
import re
import tomllib

import numpy as np
import pytest

from railtune.cli import main
from railtune.problemfile.builder import build_problem
from railtune.tuning.comparison import at_bound
from railtune.tuning.solve import solve

os.environ.setdefault("MPLBACKEND", "Agg")

REFERENCE = {"model": "two-mass", "mounting": "m1-on-rail", "m1": 3.65, "m2": 3.514,
             "k1": 40e6, "k2": 9e6, "eta1": 0.35, "eta2": 0.25}


def coarse_data(problems_dir, name="tune-d595-band-average", sleepers=140, count=60,
                reference=True):
    """Return a shipped tuning problem, coarse; 140 sleepers reach the EN 15461 positions."""
    data = tomllib.loads((problems_dir / "tuning" / f"{name}.toml").read_text())
    data["support"]["sleepers"] = sleepers
    data["frequencies"]["count"] = count
    if reference:
        data["reference_damper"] = dict(REFERENCE)
    return data


def toml_text(data):
    """Write the (flat) problem dictionaries back as TOML."""
    def value(v):
        if isinstance(v, dict):
            return "{ " + ", ".join(f"{k} = {value(x)}" for k, x in v.items()) + " }"
        return json.dumps(v)
    lines = [f"{k} = {value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for section, table in data.items():
        if isinstance(table, dict):
            lines += [f"[{section}]", *(f"{k} = {value(v)}" for k, v in table.items())]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def result(problems_dir):
    return solve(build_problem(coarse_data(problems_dir), "coarse.toml"))


def test_comparison_has_every_design_and_metric_in_si(result):
    data = json.loads(result.to_json())
    designs = data["comparison"]["designs"]
    assert list(designs) == ["bare", "reference", "start", "tuned"]
    assert designs["bare"]["damper"] is None and designs["bare"]["total_mass_kg"] == 0.0
    assert designs["reference"]["damper"]["k1"] == 40e6  # N/m: the JSON stays SI
    assert designs["tuned"]["damper"] == data["damper"]
    assert designs["tuned"]["metrics"] == data["metrics"]
    assert designs["start"]["damper"] == data["start"]["damper"]
    for record in designs.values():
        assert set(record["metrics"]) == {"peak", "band-average", "band-level", "decay-rate",
                                          "noise", "noise-change"}
    # the bare track's metric is the track's own, evaluated without a damper
    assert designs["bare"]["metrics"]["band-average"]["value"] > \
        designs["tuned"]["metrics"]["band-average"]["value"]
    assert len(designs["reference"]["natural_frequencies_hz"]) == 2


def test_band_gains_are_level_differences_of_the_band_energies(result):
    bands = json.loads(result.to_json())["comparison"]["bands"]
    assert bands["band_hz"][0] == 100.0 and bands["band_hz"][-1] == 2000.0
    level = {k: np.array(v) for k, v in bands["level_db"].items()}
    np.testing.assert_allclose(bands["insertion_gain_db"], level["bare"] - level["tuned"])
    np.testing.assert_allclose(bands["insertion_gain_vs_reference_db"],
                               level["reference"] - level["tuned"])
    # the level of one band from the receptance itself: mean |alpha|^2 over the band's lines
    f, alpha = result.after.frequency, result.after.values[:, 0]
    inside = (f >= 1000 * 2 ** (-1 / 6)) & (f < 1000 * 2 ** (1 / 6))
    i = bands["band_hz"].index(1000.0)
    assert level["tuned"][i] == pytest.approx(10 * np.log10(np.mean(np.abs(alpha[inside]) ** 2)))


def test_decay_rate_per_band_against_the_iso3095_limit(result):
    bands = json.loads(result.to_json())["comparison"]["bands"]
    limit = bands["iso3095_limit_db_per_m"]
    assert limit[bands["band_hz"].index(100.0)] is None  # no limit below 250 Hz
    for name, rates in bands["decay_rate_db_per_m"].items():
        expected = [b for b, r, lim in zip(bands["band_hz"], rates, limit, strict=True)
                    if lim is not None and r < lim]
        assert bands["below_limit_hz"][name] == expected
    assert bands["below_limit_hz"]["bare"]  # the bare 595 mm track fails some bands
    decay = result.comparison.decay["tuned"]
    i = list(decay.band).index(500.0)
    assert bands["decay_rate_db_per_m"]["tuned"][bands["band_hz"].index(500.0)] == \
        pytest.approx(decay.decay_rate[i])


def test_a_short_track_has_no_decay_rate_but_still_the_gains(problems_dir):
    result = solve(build_problem(coarse_data(problems_dir, sleepers=30), "short.toml"))
    bands = json.loads(result.to_json())["comparison"]["bands"]
    assert bands["decay_rate_db_per_m"] is None and bands["below_limit_hz"] == {}
    assert len(bands["insertion_gain_db"]) == len(bands["band_hz"])


def test_without_reference_there_is_no_reference_column(problems_dir):
    data = coarse_data(problems_dir, sleepers=30, reference=False)
    result = solve(build_problem(data, "plain.toml"))
    record = json.loads(result.to_json())["comparison"]
    assert list(record["designs"]) == ["bare", "start", "tuned"]
    assert record["bands"]["insertion_gain_vs_reference_db"] is None


def test_at_bound_in_json_and_marked_in_the_summary(problems_dir, tmp_path, capsys):
    path = tmp_path / "tune.toml"
    path.write_text(toml_text(coarse_data(problems_dir)))
    out = tmp_path / "tuned.json"
    assert main(["solve", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["at_bound"] == {"k2": "upper"}  # this box is too small for k2
    assert data["damper"]["k2"] == pytest.approx(300e6)
    assert "\n  k2 = 300 MN/m (upper bound)\n" in text
    # units people read; the comparison table side by side
    assert re.search(r"tuned damper: m1 = 3\.65 kg, m2 = 3\.514 kg, k1 = [\d.]+ MN/m, "
                     r"k2 = 300 MN/m, eta1 = 0\.35, eta2 = 0\.25", text)
    assert "reference damper: m1 = 3.65 kg, m2 = 3.514 kg, k1 = 40 MN/m, k2 = 9 MN/m" in text
    header = next(line for line in text.splitlines() if line.startswith("metric "))
    assert header.split()[1:] == ["bare", "track", "reference", "start", "tuned"]
    row = next(line for line in text.splitlines() if line.startswith("band-level (dB re 1 m/N)"))
    assert re.fullmatch(r"band-level \(dB re 1 m/N\)(\s+-\d+\.\d){4}", row)  # one decimal
    assert "band (Hz)  gain vs bare (dB)  gain vs reference (dB)  decay rate (dB/m)" in text
    assert "bands below the EN ISO 3095 vertical limit:" in text
    assert re.search(r"\n  bare track: [\d, ]+ Hz\n", text)


def test_at_bound_relative_to_the_bound_or_the_range(problems_dir):
    data = coarse_data(problems_dir, sleepers=30, reference=False)
    data["damper"]["eta1"] = {"min": 0.1, "max": 0.5}
    spec = build_problem(data, "eta.toml").tuning
    assert at_bound(spec, spec.damper({"k1": 1e6 * 1.0009, "k2": 5e7, "eta1": 0.3})) == \
        {"k1": "lower"}
    assert at_bound(spec, spec.damper({"k1": 1e6 * 1.002, "k2": 5e7, "eta1": 0.3})) == {}
    # a linear variable: 0.1 % of the range (0.4), not of the bound
    assert at_bound(spec, spec.damper({"k1": 5e7, "k2": 5e7, "eta1": 0.5 - 0.0003})) == \
        {"eta1": "upper"}
    assert at_bound(spec, spec.damper({"k1": 5e7, "k2": 5e7, "eta1": 0.5 - 0.0005})) == {}


def test_a_reference_damper_with_a_range_is_refused(problems_dir, tmp_path, capsys):
    data = coarse_data(problems_dir, sleepers=30)
    data["reference_damper"]["k1"] = {"min": 1e6, "max": 3e8}
    path = tmp_path / "tune.toml"
    path.write_text(toml_text(data))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "[reference_damper] k1" in err
    assert "compared against, not tuned: give a number in N/m" in err


def test_a_reference_damper_is_validated_like_the_damper(problems_dir, tmp_path, capsys):
    data = coarse_data(problems_dir, sleepers=30)
    data["reference_damper"]["k3"] = 1e6
    path = tmp_path / "tune.toml"
    path.write_text(toml_text(data))
    assert main(["solve", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "[reference_damper]" in err and "k3" in err


def test_noise_levels_of_every_design(problems_dir, capsys, tmp_path):
    data = coarse_data(problems_dir, "tune-d595-noise", count=150)
    data["solver"] = {"start": "given"}
    path = tmp_path / "noise.toml"
    path.write_text(toml_text(data))
    out = tmp_path / "noise.json"
    assert main(["solve", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    designs = json.loads(out.read_text())["comparison"]["designs"]
    assert designs["bare"]["metrics"]["noise-change"]["value"] == 0.0
    for name in ("reference", "start", "tuned"):
        assert designs[name]["metrics"]["noise-change"]["value"] < 0
        assert designs[name]["metrics"]["noise"]["value"] < \
            designs["bare"]["metrics"]["noise"]["value"]
    assert re.search(r"\nL_WA \(dB\(A\) re 1 pW\)(\s+\d+\.\d){4}\n", text)
    assert re.search(r"\nDelta L_A \(dB\(A\)\)\s+0\.0(\s+-\d+\.\d){3}\n", text)


def _labels(ax):
    return [t.get_text() for t in ax.get_legend().get_texts()]


def test_report_figure_has_three_panels(result):
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    axes = result.plot().axes
    try:
        assert len(axes) == 3 and set(plt.get_fignums()) - before == {axes[0].figure.number}
        levels, decay, narrow = axes
        designs = ["bare track", "reference damper", "start (relaxation)", "tuned"]
        assert _labels(levels)[:4] == designs
        assert _labels(decay)[:5] == [*designs, "EN ISO 3095 vertical limit (transcribed)"]
        labels = _labels(narrow)
        assert labels[:4] == designs
        assert "pinned-pinned resonance (bare) 982 Hz" in labels
        natural = ", ".join(f"{f:.0f}" for f in result.natural_frequencies_hz)
        assert f"tuned damper natural frequencies {natural} Hz" in labels
        # 60 lines over 100-2000 Hz are 32 Hz apart: the 0.43 Hz wide bare PPR is missed
        assert any(t.startswith("note: 32.2 Hz lines under-sample the bare") for t in labels)
        # the band levels are those of the comparison record over the objective band
        tuned = levels.get_lines()[3]
        bands = result.comparison.bands
        np.testing.assert_allclose(tuned.get_ydata(), bands.level_db["tuned"])
        # readable log-axis labels: 100, 200, 500, 1000, 2000
        axes[0].figure.canvas.draw()
        for ax in axes:
            shown = [t.get_text() for t in ax.get_xticklabels()
                     if ax.get_xlim()[0] <= t.get_position()[0] <= ax.get_xlim()[1]]
            assert shown == ["100", "200", "500", "1000", "2000"]
    finally:
        plt.close(axes[0].figure)


def test_plot_on_one_axes_draws_the_receptance_panel(result):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    try:
        assert result.plot(ax) is fig  # the figure of the one panel drawn on ax
        assert len(ax.collections) == 2  # the PPR and the natural frequencies
        assert _labels(ax)[:4] == ["bare track", "reference damper", "start (relaxation)",
                                   "tuned"]
    finally:
        plt.close(fig)


def test_ppr_undersampled_by_a_coarse_grid():
    from railtune.analysis.plotting import ppr_undersampled

    assert ppr_undersampled(np.arange(100.0, 2000.0, 5.0), 982.0, 2.0) == 5.0
    assert ppr_undersampled(np.arange(100.0, 2000.0, 0.5), 982.0, 2.0) is None
    assert ppr_undersampled(np.arange(100.0, 2000.0, 0.5), 982.0, 0.4) == 0.5
    assert ppr_undersampled(np.arange(100.0, 500.0, 5.0), 982.0, 2.0) is None  # off the grid
    assert ppr_undersampled(np.arange(100.0, 2000.0, 5.0), 982.0, None) is None  # unknown


def test_solve_plot_of_a_short_track_says_why_there_is_no_decay_rate(problems_dir, tmp_path,
                                                                     capsys):
    path = tmp_path / "short.toml"
    path.write_text(toml_text(coarse_data(problems_dir, sleepers=30)))
    plot = tmp_path / "tuned.png"
    assert main(["solve", str(path), "--plot", str(plot)]) == 0
    assert "decay rate: the track is too short for the EN 15461 positions" in \
        capsys.readouterr().out
    assert plot.stat().st_size > 30_000
