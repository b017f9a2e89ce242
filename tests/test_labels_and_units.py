"""What a newcomer reads: install lines, the version, key descriptions, legends, axes, report.

Each test reads the text or the figure a user sees (the README, the help, an error
message, the problem-file reference, a figure's legend and tick labels, the batch
report) and checks it says what a railway-acoustics engineer expects.
"""

import importlib.util
import math
import re
import sys
import tomllib

import pytest
from conftest import ROOT

from railtune.cli import main
from railtune.core.extras import install_line

README = (ROOT / "README.md").read_text()
PROBLEMS = ROOT / "problems"


def _pages():
    return {"README.md": README, **{p.name: p.read_text() for p in (ROOT / "docs").glob("*.md")}}


# --- install lines and the version --------------------------------------------------------


def test_every_batch_install_line_is_the_one_the_readme_gives(capsys, monkeypatch, tmp_path):
    line = install_line("batch")
    assert line == 'pip install ".[batch]"' and line in README
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"][
        "optional-dependencies"]
    assert "batch" in extras
    from railtune.core.extras import EXTRAS

    assert set(EXTRAS) == set(extras)  # the extras named are the ones declared
    for name, text in _pages().items():  # no other spelling anywhere in the docs
        for found in re.findall(r"`(pip install[^`]*\[batch\][^`]*)`", text):
            assert found == line, (name, found)
    with pytest.raises(SystemExit):
        main(["batch", "--help"])
    assert line in " ".join(capsys.readouterr().out.split())
    # without dask.distributed, --scheduler's error gives the same line
    monkeypatch.setitem(sys.modules, "distributed", None)
    status = main(["batch", str(PROBLEMS / "tuning" / "tune-d595-peak.toml"),
                   "--out", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err
    assert status == 2 and line in err, err


def test_version_is_printed_and_listed_in_the_readme(capsys):
    with pytest.raises(SystemExit) as stop:
        main(["--version"])
    assert stop.value.code == 0
    declared = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert capsys.readouterr().out.strip() == f"railtune {declared}"
    import railtune

    assert railtune.__version__ == declared  # the fallback of an uninstalled tree agrees
    assert "`railtune --version`" in README


# --- the problem-file reference -------------------------------------------------------------


def test_the_support_keys_say_they_are_per_rail_seat():
    from railtune.problemfile.schema import SCHEMA

    support = {k.name: k.description for k in SCHEMA["support"].keys}
    assert "per half sleeper" in support["ballast_stiffness"]
    assert "per half sleeper" in support["ballast_loss_factor"]
    assert "half a sleeper" in support["sleeper_mass"]
    assert "per rail seat" in support["pad_stiffness"]
    spec = importlib.util.spec_from_file_location(
        "problem_file_reference", ROOT / "docs" / "problem_file_reference.py")
    reference = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(reference)
    page = reference.render()
    row = next(r for r in page.splitlines() if r.startswith("| `ballast_stiffness`"))
    assert "per half sleeper" in row and "N/m" in row


# --- figures: what each command draws --------------------------------------------------------


def _drawn(monkeypatch, tmp_path, *argv):
    """Run a command with --plot; return what its figure shows, per axes.

    For each axes: its x and y scales, the tick labels inside the view of each log
    axis (after drawing, as the saved image shows them) and the legend's texts.
    """
    import railtune.cli.common as common

    seen = []

    def capture(figure, target, **_):
        figure.canvas.draw()
        for ax in figure.axes:
            if not ax.axison:
                continue
            shown = {}
            for axis, scale, labels, (low, high), place in (
                    ("x", ax.get_xscale(), ax.get_xticklabels(), ax.get_xlim(), 0),
                    ("y", ax.get_yscale(), ax.get_yticklabels(), ax.get_ylim(), 1)):
                if scale == "log":
                    low, high = sorted((low, high))
                    shown[axis] = [t.get_text() for t in labels if t.get_visible()
                                   and low <= t.get_position()[place] <= high]
            legend = ax.get_legend()
            seen.append({"log": shown, "legend": [t.get_text() for t in legend.get_texts()]
                         if legend else []})

    monkeypatch.setattr(common, "save_figure_atomic", capture)
    assert main([*argv, "--plot", str(tmp_path / "figure.png")]) in (0, 1)
    assert seen
    return seen


COMMANDS = {
    "receptance": ["receptance", "paper-d595-over-sleeper.toml"],
    "decay-rate": ["decay-rate", "paper-d595-decay-rate.toml"],
    "noise": ["noise", "paper-d595-noise-total.toml"],
    "bloch": ["bloch", "paper-d595-infinite.toml"],
    "solve": ["solve", "tuning/tune-d595-band-level.toml"],
    "calibrate": ["calibrate", "calibration/site-a.toml"],
}


def _is_125(text):
    """Whether a tick label is a plain number 1, 2 or 5 times a power of ten."""
    if not re.fullmatch(r"\d+(\.\d+)?", text):  # no 10^k, no "1k", no exponent
        return False
    mantissa = float(text) / 10 ** math.floor(math.log10(float(text)))
    return any(math.isclose(mantissa, m) for m in (1, 2, 5))


@pytest.mark.parametrize("command", COMMANDS)
def test_every_log_axis_is_labelled_at_1_2_5_steps_in_plain_numbers(command, monkeypatch,
                                                                    tmp_path):
    name, problem = COMMANDS[command]
    axes = _drawn(monkeypatch, tmp_path, name, str(PROBLEMS / problem))
    logs = [labels for ax in axes for labels in ax["log"].values()]
    assert logs, f"{command}: no log axis"
    for labels in logs:
        assert len(labels) >= 2 and all(_is_125(t) for t in labels), (command, labels)
    if command in ("receptance", "solve"):  # the paper's 50/100-2000 Hz grids
        assert ["100", "200", "500", "1000", "2000"] == [
            t for t in axes[-1]["log"]["x"] if float(t) >= 100]
    if command == "bloch":  # the decay in dB/m, log too: no 10^0, 10^1
        assert {"1", "10"} <= set(axes[0]["log"]["y"])


def test_the_decay_rate_legend_says_with_damper_and_bare_track(monkeypatch, tmp_path):
    (ax,) = _drawn(monkeypatch, tmp_path, "decay-rate",
                   str(PROBLEMS / "paper-d595-decay-rate.toml"))
    assert ax["legend"][:2] == ["with damper", "bare track"]


def test_multi_point_receptance_legends_give_the_distance_from_the_force(monkeypatch,
                                                                         tmp_path):
    # paper-d595-over-sleeper: force over a sleeper, response there, at mid-bay (d/2),
    # at the next sleeper (d) and two spacings on
    (ax,) = _drawn(monkeypatch, tmp_path, "receptance",
                   str(PROBLEMS / "paper-d595-over-sleeper.toml"))
    curves = [t for t in ax["legend"] if t.startswith(("with damper", "bare track"))]
    assert curves == [f"{design}, {where}"
                      for where in ("point (at the force)",
                                    "transfer 0.297 m from the force",
                                    "transfer 0.595 m from the force",
                                    "transfer 1.19 m from the force")
                      for design in ("with damper", "bare track")]
    assert not any("x = " in t for t in ax["legend"])  # no absolute positions


def test_two_response_points_either_side_of_the_force_say_which_side():
    import matplotlib.pyplot as plt

    import railtune

    problem = railtune.load_problem(PROBLEMS / "paper-d595-damped.toml")
    x0 = problem.force_x
    result = railtune.receptance(problem, frequency=[100.0, 200.0],
                                 response_x=[x0 - 0.3, x0, x0 + 0.3])
    (ax,) = result.plot().axes
    try:
        labels = [t.get_text() for t in ax.get_legend().get_texts()]
    finally:
        plt.close(ax.figure)
    name = result.label
    assert labels == [f"{name}, transfer 0.3 m from the force (x < x0)",
                      f"{name}, point (at the force)",
                      f"{name}, transfer 0.3 m from the force (x > x0)"]


# --- the pinned-pinned resonance's width ---------------------------------------------------


@pytest.mark.parametrize("eta", [0.0, 0.01])
def test_the_ppr_width_is_the_half_power_band_of_the_bare_receptance(eta):
    import dataclasses

    import numpy as np

    import railtune

    track = railtune.load_problem(PROBLEMS / "paper-d595-bare.toml").track
    track = dataclasses.replace(track, rail=dataclasses.replace(track.rail, loss_factor=eta))
    width = railtune.ppr_width(track)
    # the band of a 5 mHz scan where |alpha|^2 stays above half its peak
    f = np.arange(960.0, 1010.0, 0.005)
    power = np.abs(track.receptance(f, track.centre_mid_bay, track.centre_mid_bay)[:, 0]) ** 2
    above = f[power >= power.max() / 2]
    assert width == pytest.approx(above[-1] - above[0], abs=0.01)
    # the rail's damping makes the width: no loss factor 0.43 Hz, 0.01 about 18 Hz
    assert width == pytest.approx(0.43 if eta == 0 else 17.8, rel=0.05)


@pytest.mark.parametrize("eta", [0.0, 0.02])
def test_the_ppr_note_gives_the_width_and_only_when_the_grid_misses_it(eta, monkeypatch,
                                                                     tmp_path):
    # 381 lines 100-2000 Hz: 5 Hz apart
    text = (PROBLEMS / "tuning" / "tune-d595-band-level.toml").read_text()
    assert "\nloss_factor = 0.0\n" in text
    path = tmp_path / "tune.toml"
    path.write_text(text.replace("\nloss_factor = 0.0\n", f"\nloss_factor = {eta}\n"))
    axes = _drawn(monkeypatch, tmp_path, "solve", str(path))
    notes = [t for ax in axes for t in ax["legend"] if t.startswith("note:")]
    if eta == 0:  # 0.43 Hz wide: missed by 5 Hz lines
        assert notes == ["note: 5 Hz lines under-sample the bare track's\nPPR, 0.43 Hz wide "
                         "at half power: its peak is drawn too low"]
    else:  # 37 Hz wide: resolved, no note (and never a "~2 Hz")
        assert notes == []


# --- the batch report -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_batch(tmp_path_factory):
    """Return the folder of a batch of one small problem under two objective kinds."""
    from railtune.batch import run_batch

    folder = tmp_path_factory.mktemp("problems")
    text = (PROBLEMS / "tuning" / "tune-d595-band-average.toml").read_text()
    text = re.sub(r"^sleepers = \d+", "sleepers = 30", text, flags=re.M)
    text = re.sub(r"^count = \d+.*$", "count = 40", text, flags=re.M)
    (folder / "small.toml").write_text(text)
    out = tmp_path_factory.mktemp("batch") / "out"
    report = run_batch([folder], out, objectives=["peak", "band-level"], workers=1,
                       progress=False, figures=False)
    assert [r.status for r in report.records] == ["optimal", "optimal"]
    return out


def _summary_cells(page):
    """Return the summary table's headings and its rows' cells (texts), from the HTML."""
    from html.parser import HTMLParser

    class Table(HTMLParser):
        def __init__(self):
            super().__init__()
            self.inside, self.cell, self.head, self.rows = False, None, [], []

        def handle_starttag(self, tag, attrs):
            if tag == "table":
                self.inside = dict(attrs).get("id") == "summary"
            elif self.inside and tag == "tr":
                self.rows.append([])
            elif self.inside and tag in ("th", "td"):
                self.cell = ""

        def handle_data(self, data):
            if self.cell is not None:
                self.cell += data

        def handle_endtag(self, tag):
            if tag == "table":
                self.inside = False
            elif self.inside and tag in ("th", "td"):
                (self.head if tag == "th" else self.rows[-1]).append(self.cell)
                self.cell = None

    table = Table()
    table.feed(page)
    return table.head, [r for r in table.rows if r]


def test_the_report_heads_its_columns_in_words_with_units(small_batch):
    from railtune.batch import SUMMARY_COLUMNS
    from railtune.report import HEADINGS, IMPROVEMENT_HEADING, render_report

    assert set(HEADINGS) == set(SUMMARY_COLUMNS)  # every column has its words
    head, _ = _summary_cells(render_report(small_batch))
    assert not [h for h in head if "_" in h.replace("L_WA", "")]  # no code names
    for heading in ("peak receptance (m/N)", "band level (dB re 1 m/N)",
                    "L_WA (dB(A) re 1 pW)", "mean decay rate (dB/m)",
                    "objective band (Hz)", "lowest natural frequency (Hz)", "time (s)",
                    IMPROVEMENT_HEADING):
        assert heading in head, heading
    assert head.index(IMPROVEMENT_HEADING) == head.index("objective units") + 1


def test_the_report_shows_each_runs_improvement_over_the_bare_track(small_batch):
    from railtune.batch import read_record
    from railtune.core.display import show_number
    from railtune.report import IMPROVEMENT_HEADING, render_report

    page = render_report(small_batch)
    head, rows = _summary_cells(page)
    column = head.index(IMPROVEMENT_HEADING)
    for row in rows:
        objective = read_record(small_batch / f"{row[0]}.json").result.objective
        units = objective.improvement_units
        shown = f"{show_number(objective.improvement['bare'], units)} {units}"
        assert units == "dB" and row[column] == shown
        assert f"improvement of the objective over the bare track: {shown}" in page
        assert f"{shown} better than bare" in page  # the objectives compared
