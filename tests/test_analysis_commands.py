"""railtune receptance and decay-rate: the damper they use, the plot's legend, the bare column."""

import csv
import os

import matplotlib
import numpy as np
import pytest

import railtune
from railtune.cli import main

matplotlib.use("Agg")  # the tests draw on off-screen figures
import matplotlib.pyplot as plt

os.environ.setdefault("MPLBACKEND", "Agg")


def _coarse(problems_dir, tmp_path, name, **replace):
    text = (problems_dir / name).read_text()
    for old, new in replace.items():
        text = text.replace(old, new)
    path = tmp_path / name.replace("/", "-")
    path.write_text(text)
    return path


def test_receptance_of_a_tuning_file_says_which_damper_values_it_used(problems_dir, tmp_path,
                                                                      capsys):
    path = _coarse(problems_dir, tmp_path, "tuning/tune-d595-band-average.toml",
                   **{"count = 381": "count = 40", "sleepers = 200": "sleepers = 30",
                      "k2 = { min = 1e6, max = 300e6 }":
                          "k2 = { min = 1e6, max = 300e6, initial = 9e6 }"})
    assert main(["receptance", str(path)]) == 0
    text = capsys.readouterr().out
    assert ("ranges analysed --at start: k1 = 17.32 MN/m (geometric midpoint of 1 ... 300 "
            "MN/m, no initial), k2 = 9 MN/m (initial); railtune solve tunes the damper") in text
    assert "damper: m1 = 3.65 kg, m2 = 3.514 kg, k1 = 17.32 MN/m, k2 = 9 MN/m" in text


def test_receptance_of_an_analysis_file_prints_its_damper_only(problems_dir, tmp_path, capsys):
    path = _coarse(problems_dir, tmp_path, "paper-d595-damped.toml",
                   **{"count = 1951": "count = 40"})
    assert main(["receptance", str(path)]) == 0
    text = capsys.readouterr().out
    assert "damper: m1 = 3.65 kg, m2 = 3.514 kg, k1 = 50.63 MN/m, k2 = 5.617 MN/m" in text
    assert "natural frequencies (blocked rail) 189.8 Hz, 628.3 Hz" in text
    assert "ranges analysed" not in text


def test_receptance_plot_legend_and_marks(problems_dir):
    problem = railtune.load_problem(problems_dir / "paper-d595-damped.toml")
    result = railtune.receptance(problem)
    bare = railtune.receptance(problem.track.bare(), frequency=problem.frequency,
                               force_x=problem.force_x, response_x=problem.response_x)
    natural = problem.track.damper.natural_frequencies()
    (ax,) = result.plot(bare=bare, ppr_hz=982.0, natural_hz=natural).axes
    try:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
        assert labels == ["with damper", "bare track", "pinned-pinned resonance (bare) 982 Hz",
                          "damper natural frequencies 190, 628 Hz"]
        marks = ax.collections[0].get_segments()
        assert [s[0][0] for s in marks] == pytest.approx(natural)
        assert not ax.texts  # the PPR is named in the legend, not by text on the curves
    finally:
        plt.close(ax.figure)


def test_decay_rate_csv_has_the_bare_column_of_the_printed_table(problems_dir, tmp_path,
                                                                 capsys):
    path = _coarse(problems_dir, tmp_path, "paper-d595-decay-rate.toml",
                   **{"count = 1500": "count = 200"})
    out = tmp_path / "tdr.csv"
    assert main(["decay-rate", str(path), "--out", str(out)]) == 0
    printed = {}
    for line in capsys.readouterr().out.splitlines()[2:]:
        parts = line.split()
        if parts and parts[0].replace(".", "").isdigit():
            printed[float(parts[0])] = float(parts[-1])
    rows = list(csv.DictReader(out.open()))
    assert list(rows[0]) == ["band_hz", "decay_rate_db_per_m",
                             "iso3095_vertical_limit_db_per_m", "decay_rate_bare_db_per_m"]
    bare = {float(r["band_hz"]): float(r["decay_rate_bare_db_per_m"]) for r in rows}
    assert set(bare) == set(printed)
    np.testing.assert_allclose([bare[b] for b in printed], list(printed.values()), atol=5e-4)


def test_decay_rate_csv_without_damper_has_no_bare_column(problems_dir, tmp_path):
    path = _coarse(problems_dir, tmp_path, "paper-d595-decay-rate.toml",
                   **{"count = 1500": "count = 200"})
    text = path.read_text()
    start = text.index("[damper]")
    end = text.index("\n[", start) + 1
    path.write_text(text[:start] + text[end:])
    out = tmp_path / "tdr.csv"
    assert main(["decay-rate", str(path), "--out", str(out)]) == 0
    assert out.read_text().splitlines()[0] == ("band_hz,decay_rate_db_per_m,"
                                               "iso3095_vertical_limit_db_per_m")
