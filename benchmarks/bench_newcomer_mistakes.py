"""The newcomer's mistakes, made on purpose, and what railtune does with each.

Issue 19 began with a new user's session: the README only, some 70 mistakes made on
purpose (a key misspelt, a stiffness in MN/m, a speed in m/s, an output with the wrong
suffix, Ctrl-C in the middle of a solve, ...), about 55 of which gave exemplary one-line
errors.  This script makes them again, each in a fresh process on a copy of a shipped
problem file, and classifies what happened:

``refused``
    exit status 2 and one ``railtune: error:`` line naming the file (or the option),
    no traceback, no output file left;
``warned``
    the command ran and a ``railtune: warning:`` line (a ``RailtuneWarning`` in Python)
    named the slip;
``said``
    the command ran and its output said what it did about it (the mistake's own pattern);
``interrupted``
    Ctrl-C or SIGTERM: one ``railtune: interrupted`` (``terminated``) line, exit 130 (143),
    no output file written or left half-written;
``ok``
    the command ran as asked (for a "mistake" that is in fact allowed, such as a rail
    preset by its EN 13674-1 name);
``vague``
    refused, but on several lines or without naming the file;
``silent``
    the command ran and said nothing: a silently wrong result;
``traceback``
    a Python traceback, or a process killed by a signal;
``wrong``
    anything else: an exit status that does not mean what happened, an output file
    written by a refused or interrupted command;
``missed``
    the command ended before the signal was sent: the mistake was not made.

Each mistake lists the outcomes that are right for it (most: refused or warned).  Run::

    python -m benchmarks.bench_newcomer_mistakes            # all of them, about 3 minutes
    python -m benchmarks.bench_newcomer_mistakes --quick    # the fast ones, seconds
    python -m benchmarks.bench_newcomer_mistakes --pythonpath ../old-checkout  # another tree

The table and the counts go to standard output and, with ``--out FILE``, to a file
(``benchmarks/results/newcomer_mistakes.md`` holds this tree's, ``newcomer_mistakes_before.md``
the code's of before issue 19, commit 9b521ef).
"""

from __future__ import annotations

import argparse
import collections
import concurrent.futures
import dataclasses
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable
from pathlib import Path

import tomli_w

from benchmarks import common

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"

GOOD = ("refused", "warned", "said", "interrupted", "ok")
"""Outcomes that leave the user knowing what happened."""

Edit = Callable[[dict], None]


@dataclasses.dataclass(frozen=True)
class Mistake:
    """One mistake: the file it starts from, what is done to it, the command, what is right.

    ``argv`` is the command line after ``railtune``, with ``{file}`` for the edited
    problem file and ``{tmp}`` for the working folder; ``python`` instead is a script
    run with ``{file}`` and ``{tmp}`` filled in.  ``outputs`` are files (under
    ``{tmp}``) that a refused or interrupted command must not leave; ``kept`` files it
    must.  ``said`` is the pattern of standard output that counts as saying it.
    ``beside(folder, text)`` writes what the mistake needs beside the problem file
    (whose text it is given): an edited measurement, a folder of problems.
    """

    name: str
    what: str
    base: str | None = "paper-d595-damped.toml"
    edit: Edit | None = None
    text: Callable[[str], str] | None = None
    argv: tuple[str, ...] = ("receptance", "{file}")
    python: str | None = None
    right: tuple[str, ...] = ("refused",)
    said: str | None = None
    outputs: tuple[str, ...] = ()
    kept: tuple[str, ...] = ()
    interrupt: tuple[int, float] | None = None  # (signal, seconds after start)
    memory_gb: float | None = None  # resident memory at which it is killed, as out of memory
    beside: Callable[[Path, str], None] | None = None  # writes files beside the problem
    quick: bool = False


def put(path: str, value: object) -> Edit:
    """Return an edit setting ``section.key`` (dotted) to ``value``."""
    *sections, key = path.split(".")

    def edit(data: dict) -> None:
        table = data
        for section in sections:
            table = table.setdefault(section, {})
        table[key] = value
    return edit


def drop(path: str) -> Edit:
    """Return an edit removing ``section.key`` (or a whole section)."""
    *sections, key = path.split(".")

    def edit(data: dict) -> None:
        table = data
        for section in sections:
            table = table[section]
        table.pop(key, None)
    return edit


def both(*edits: Edit) -> Edit:
    """Return the edits one after the other."""
    def edit(data: dict) -> None:
        for e in edits:
            e(data)
    return edit


def rename(path: str, new: str) -> Edit:
    """Return an edit renaming ``section.key`` to ``new`` (a misspelt key)."""
    *sections, key = path.split(".")

    def edit(data: dict) -> None:
        table = data
        for section in sections:
            table = table[section]
        table[new] = table.pop(key)
    return edit


def rename_section(old: str, new: str) -> Edit:
    def edit(data: dict) -> None:
        data[new] = data.pop(old)
    return edit


def measured(edit: Callable[[list[str]], list[str]]) -> Callable[[Path, str], None]:
    """Return a ``beside`` rewriting the copied measurement ``site-a-tdr.csv``'s lines."""
    def write(folder: Path, text: str) -> None:
        csv = folder / "site-a-tdr.csv"
        csv.write_text("\n".join(edit(csv.read_text().splitlines())) + "\n")
    return write


def suite(counts: tuple[int, ...]) -> Callable[[Path, str], None]:
    """Return a ``beside`` writing ``suite/run<i>.toml``: the problem on each line count."""
    def write(folder: Path, text: str) -> None:
        (folder / "suite").mkdir()
        for i, count in enumerate(counts):
            data = tomllib.loads(text)
            data["name"] = f"run{i}"
            data["frequencies"]["count"] = count
            (folder / "suite" / f"run{i}.toml").write_text(tomli_w.dumps(data))
    return write


COARSE = put("frequencies.count", 120)  # the analysis and tuning files, fast
BAND_LEVEL = "tuning/tune-d595-band-level.toml"
NOISE = "paper-d595-noise.toml"
NOISE_TUNING = "tuning/tune-d595-noise.toml"
SITE = "calibration/site-a.toml"
PY_TRACK = """
import railtune
rail = railtune.Rail(**railtune.RAIL_PRESETS["UIC49"])
support = railtune.Support(pad_stiffness=120e6, pad_loss_factor=0.3, sleeper_mass=131.0,
                           ballast_stiffness=60e6, ballast_loss_factor=0.6)
"""

MISTAKES: tuple[Mistake, ...] = (
    # -- the problem file: keys, sections, syntax ----------------------------------------
    Mistake("key-misspelt", "pad_stifness for pad_stiffness",
            edit=rename("support.pad_stiffness", "pad_stifness"), quick=True),
    Mistake("section-misspelt", "[dampr] for [damper]", edit=rename_section("damper", "dampr"),
            quick=True),
    Mistake("toml-unclosed-string", 'name = "paper-d595 (no closing quote)',
            text=lambda t: t.replace('name = "paper-d595-damped"', 'name = "paper-d595'),
            quick=True),
    Mistake("toml-duplicate-key", "m1 given twice",
            text=lambda t: t.replace("m1 = 3.65", "m1 = 3.65\nm1 = 3.7")),
    Mistake("empty-file", "an empty problem file", text=lambda t: ""),
    Mistake("missing-file", "a file that does not exist", base=None,
            argv=("receptance", "{tmp}/nofile.toml"), quick=True),
    Mistake("folder-for-file", "a folder given for the problem file", base=None,
            argv=("receptance", "{tmp}")),
    Mistake("json-for-toml", "a solve JSON given as the problem", base=None,
            text=None, argv=("receptance", "{tmp}/result.json"),
            python=None),
    Mistake("unknown-command", "railtune tune (for solve)", argv=("tune", "{file}")),
    Mistake("string-number", 'ballast_stiffness = "60e6"',
            edit=put("support.ballast_stiffness", "60e6")),
    # -- units ----------------------------------------------------------------------------
    Mistake("k1-in-MN-per-m", "k1 = 50.63 (MN/m meant)", edit=put("damper.k1", 50.63),
            right=("warned", "refused")),
    Mistake("m1-in-grams", "m1 = 3650 (grams)", edit=put("damper.m1", 3650.0),
            right=("warned", "refused")),
    Mistake("eta-in-percent", "eta1 = 35 (per cent)", edit=put("damper.eta1", 35.0)),
    Mistake("eta-negative", "eta1 = -0.35", edit=put("damper.eta1", -0.35), quick=True),
    Mistake("grid-in-kHz", "frequencies 0.05-2 (kHz)",
            edit=both(put("frequencies.min", 0.05), put("frequencies.max", 2.0)),
            right=("warned", "refused")),
    Mistake("spacing-in-mm", "spacing = 595 (mm)", edit=put("support.spacing", 595.0)),
    Mistake("pad-in-kN-per-mm", "pad_stiffness = 120 (kN/mm meant)",
            edit=put("support.pad_stiffness", 120.0), right=("warned", "refused")),
    Mistake("E-in-GPa", "youngs_modulus = 210 (GPa)", edit=put("rail.youngs_modulus", 210.0)),
    Mistake("I-in-cm4", "second_moment_of_area = 1816 (cm^4)",
            edit=put("rail.second_moment_of_area", 1816.0)),
    Mistake("mass-in-grams-per-m", "mass_per_length = 49300",
            edit=put("rail.mass_per_length", 49300.0)),
    Mistake("speed-in-m-per-s", "speeds 22/33/44 (m/s for 80/120/160 km/h)", base=NOISE,
            edit=both(COARSE, put("noise.speed", [22.0, 33.0, 44.0]),
                      put("noise.band", [100.0, 1000.0])),
            argv=("noise", "{file}"), right=("warned",)),
    Mistake("speed-with-unit", 'speed = "80 km/h"', base=NOISE,
            edit=put("noise.speed", "80 km/h"), argv=("noise", "{file}")),
    Mistake("speed-zero", "speed = 0", base=NOISE, edit=put("noise.speed", 0.0),
            argv=("noise", "{file}")),
    # -- values out of their domain -------------------------------------------------------
    Mistake("grid-reversed", "frequencies min 2000, max 50",
            edit=both(put("frequencies.min", 2000.0), put("frequencies.max", 50.0))),
    Mistake("grid-no-lines", "count = 0", edit=put("frequencies.count", 0)),
    Mistake("grid-fractional-count", "count = 10.5", edit=put("frequencies.count", 10.5)),
    Mistake("grid-scale-misspelt", 'scale = "logarithmic"',
            edit=put("frequencies.scale", "logarithmic")),
    Mistake("sleepers-one", "sleepers = 1", edit=put("support.sleepers", 1)),
    Mistake("sleepers-negative", "sleepers = -200", edit=put("support.sleepers", -200)),
    Mistake("pad-negative", "pad_stiffness = -120e6",
            edit=put("support.pad_stiffness", -120e6)),
    Mistake("rail-loss-large", "rail loss_factor = 2 (per cent meant)",
            edit=put("rail.loss_factor", 2.0), right=("warned", "refused")),
    Mistake("response-off-track", "response_at = 10 km", edit=put("excitation.response_at",
                                                                  10000.0)),
    Mistake("force-misspelt", 'force_at = "midbay"', edit=put("excitation.force_at", "midbay")),
    Mistake("theory-misspelt", 'theory = "timoshenko-beam"',
            edit=put("rail.theory", "timoshenko-beam")),
    Mistake("model-misspelt", 'model = "twomass"', edit=put("damper.model", "twomass")),
    Mistake("mounting-misspelt", 'mounting = "m1-on-rial"',
            edit=put("damper.mounting", "m1-on-rial")),
    Mistake("preset-unknown", 'preset = "UIC61"', edit=put("rail.preset", "UIC61")),
    Mistake("preset-spaced", 'preset = "60 E1"', edit=put("rail.preset", "60 E1")),
    Mistake("preset-en-name", 'preset = "60E1", the EN 13674-1 name (allowed)',
            edit=both(put("rail", {"preset": "60E1"}), COARSE), right=("ok",)),
    Mistake("roughness-unknown", 'roughness = "iso3095"', base=NOISE,
            edit=put("noise.roughness", "iso3095"), argv=("noise", "{file}")),
    Mistake("contact-filter-unknown", 'contact_filter = "patch"', base=NOISE,
            edit=put("noise.contact_filter", "patch"), argv=("noise", "{file}")),
    Mistake("default-band-fast", "no [noise] band at 160 km/h (the default must work)",
            base=NOISE, edit=both(COARSE, put("noise.speed", [160.0]), drop("noise.band")),
            argv=("noise", "{file}"), right=("said",), said=r"chosen from the speed"),
    # -- the analysis commands on the wrong file ------------------------------------------
    Mistake("noise-without-noise", "railtune noise on a file with no [noise]",
            argv=("noise", "{file}")),
    Mistake("receptance-on-ranges", "receptance on a tuning file (its ranges)",
            base=BAND_LEVEL, edit=COARSE, right=("said",), said=r"ranges analysed"),
    Mistake("decay-on-ranges", "decay-rate on a tuning file", base=BAND_LEVEL, edit=COARSE,
            argv=("decay-rate", "{file}"), right=("said",), said=r"ranges analysed"),
    Mistake("bloch-on-ranges", "bloch on a tuning file", base=BAND_LEVEL, edit=COARSE,
            argv=("bloch", "{file}"), right=("said",), said=r"ranges analysed"),
    Mistake("at-misspelt", "--at middle", base=BAND_LEVEL,
            argv=("receptance", "{file}", "--at", "middle")),
    # -- tuning files ---------------------------------------------------------------------
    Mistake("range-reversed", "k1 = {min = 300e6, max = 1e6}", base=BAND_LEVEL,
            edit=put("damper.k1", {"min": 300e6, "max": 1e6}), argv=("solve", "{file}"),
            quick=True),
    Mistake("range-initial-outside", "k1 initial outside its range", base=BAND_LEVEL,
            edit=put("damper.k1", {"min": 1e6, "max": 300e6, "initial": 500e6}),
            argv=("solve", "{file}")),
    Mistake("range-no-max", "k1 = {min = 1e6}", base=BAND_LEVEL,
            edit=put("damper.k1", {"min": 1e6}), argv=("solve", "{file}")),
    Mistake("range-loss-negative", "eta1 = {min = -0.1, max = 0.5}", base=BAND_LEVEL,
            edit=put("damper.eta1", {"min": -0.1, "max": 0.5}), argv=("solve", "{file}")),
    Mistake("objective-misspelt", 'kind = "bandlevel"', base=BAND_LEVEL,
            edit=put("objective.kind", "bandlevel"), argv=("solve", "{file}")),
    Mistake("objective-band-reversed", "band = [2000, 100]", base=BAND_LEVEL,
            edit=put("objective.band", [2000.0, 100.0]), argv=("solve", "{file}")),
    Mistake("objective-band-beyond-grid", "band = [50, 3000] on a 100-2000 Hz grid",
            base=BAND_LEVEL, edit=both(COARSE, put("objective.band", [50.0, 3000.0])),
            argv=("solve", "{file}"), right=("warned",)),
    Mistake("objective-band-off-grid", "band = [3000, 4000] on a 100-2000 Hz grid",
            base=BAND_LEVEL, edit=put("objective.band", [3000.0, 4000.0]),
            argv=("solve", "{file}")),
    Mistake("objective-band-part-bands", "band 100-2000 Hz on a 100-2000 Hz grid: end "
            "bands read in part", base=BAND_LEVEL, edit=COARSE, argv=("solve", "{file}"),
            right=("said",), said=r"read only in part"),
    Mistake("aggregate-misspelt", 'aggregate = "worse"', base=BAND_LEVEL,
            edit=put("objective.aggregate", "worse"), argv=("solve", "{file}")),
    Mistake("start-misspelt", 'start = "relax"', base=BAND_LEVEL,
            edit=put("solver.start", "relax"), argv=("solve", "{file}")),
    Mistake("solve-analysis-file", "solve on a file with nothing to tune",
            argv=("solve", "{file}")),
    Mistake("noise-objective-band", "[objective] band given to a noise objective",
            base=NOISE_TUNING, edit=put("objective.band", [100.0, 2000.0]),
            argv=("solve", "{file}")),
    Mistake("noise-objective-no-noise", "a noise objective without [noise]",
            base=NOISE_TUNING, edit=drop("noise"), argv=("solve", "{file}")),
    # -- outputs --------------------------------------------------------------------------
    Mistake("out-json-for-csv", "receptance --out r.json (it writes CSV)",
            argv=("receptance", "{file}", "--out", "{tmp}/r.json"), outputs=("r.json",),
            quick=True),
    Mistake("plot-txt", "--plot p.txt", argv=("receptance", "{file}", "--plot", "{tmp}/p.txt"),
            outputs=("p.txt",)),
    Mistake("out-missing-folder", "--out into a folder that does not exist",
            argv=("receptance", "{file}", "--out", "{tmp}/no/such/r.csv")),
    Mistake("out-problem-json", "solve --out-problem tuned.json", base=BAND_LEVEL,
            argv=("solve", "{file}", "--out-problem", "{tmp}/tuned.json"),
            outputs=("tuned.json",)),
    Mistake("solve-out-csv", "solve --out result.csv", base=BAND_LEVEL,
            argv=("solve", "{file}", "--out", "{tmp}/result.csv"), outputs=("result.csv",)),
    Mistake("calibrate-out-json", "calibrate --out fit.json (it writes the fitted TOML)",
            base=SITE, argv=("calibrate", "{file}", "--out", "{tmp}/fit.json"),
            outputs=("fit.json",)),
    # -- calibration ----------------------------------------------------------------------
    Mistake("calibrate-one-band", "one measured band for four support parameters",
            base=SITE, argv=("calibrate", "{file}", "--out", "{tmp}/fit.toml"),
            outputs=("fit.toml",),
            beside=measured(lambda lines: ["band_hz,decay_rate_db_per_m", "1000,1.5"])),
    Mistake("calibrate-missing-csv", "the measurement file is not there", base=SITE,
            edit=put("measurement.decay_rate", "nothere.csv"), argv=("calibrate", "{file}")),
    Mistake("calibrate-bad-header", "the CSV's header misspelt", base=SITE,
            argv=("calibrate", "{file}"), beside=measured(lambda lines: ["band,tdr", *lines[1:]])),
    Mistake("measured-outside-bands", "decay-rate --measured with an 80 Hz row", base=SITE,
            argv=("decay-rate", "{file}", "--measured", "{tmp}/site-a-tdr.csv"),
            right=("said", "warned"), said=r"80 Hz",
            beside=measured(lambda lines: [lines[0], "80,9.1", *lines[1:]])),
    Mistake("solve-before-calibrate", "solve on a file still to be calibrated", base=SITE,
            argv=("solve", "{file}")),
    Mistake("calibrate-tuning-file", "calibrate on a tuning file", base=BAND_LEVEL,
            argv=("calibrate", "{file}")),
    # -- batch ----------------------------------------------------------------------------
    Mistake("batch-same-file-twice", "batch given one file twice", base=BAND_LEVEL,
            argv=("batch", "{file}", "{file}", "--out", "{tmp}/runs")),
    Mistake("batch-missing-file", "batch given a file that does not exist", base=None,
            argv=("batch", "{tmp}/nothere.toml", "--out", "{tmp}/runs")),
    Mistake("batch-empty-folder", "batch given a folder without problem files", base=None,
            argv=("batch", "{tmp}/empty", "--out", "{tmp}/runs")),
    # -- interrupts -----------------------------------------------------------------------
    Mistake("ctrl-c-solve", "Ctrl-C during a noise solve", base=NOISE_TUNING,
            edit=put("frequencies.count", 20000),  # a minute or more
            argv=("solve", "{file}", "--out", "{tmp}/t.json"), right=("interrupted",),
            outputs=("t.json",), interrupt=(signal.SIGINT, 6.0)),
    Mistake("ctrl-c-calibrate", "Ctrl-C during a calibration", base=SITE,
            edit=put("frequencies.count", 6000),  # some 20 s
            argv=("calibrate", "{file}", "--out", "{tmp}/fit.toml"), right=("interrupted",),
            outputs=("fit.toml",), interrupt=(signal.SIGINT, 5.0)),
    Mistake("ctrl-c-noise", "Ctrl-C during railtune noise", base=NOISE,
            edit=put("frequencies.count", 300000),  # some 20 s
            argv=("noise", "{file}", "--out", "{tmp}/n.csv"), right=("interrupted",),
            outputs=("n.csv",), interrupt=(signal.SIGINT, 5.0)),
    Mistake("sigterm-batch", "SIGTERM to a batch of three noise solves", base=NOISE_TUNING,
            argv=("batch", "{tmp}/suite", "--out", "{tmp}/runs", "--workers", "2"),
            right=("interrupted",), kept=("runs/summary.csv",),
            interrupt=(signal.SIGTERM, 8.0),
            beside=suite((3000, 12000, 16000))),  # the first ends before the signal
    # -- memory ---------------------------------------------------------------------------
    Mistake("noise-solve-huge-grid", "a noise solve on 1 000 000 lines (more than the "
            "machine holds)", base=NOISE_TUNING, edit=put("frequencies.count", 1_000_000),
            argv=("solve", "{file}", "--out", "{tmp}/t.json"), outputs=("t.json",),
            memory_gb=6.0),
    # -- the Python API -------------------------------------------------------------------
    Mistake("py-damper-grams", "TwoMassDamper(m1=3650, ...)", base=None,
            python="import railtune\nrailtune.TwoMassDamper(m1=3650, m2=3.514, k1=50.63e6, "
                   "k2=5.617e6, eta1=0.35, eta2=0.25)", right=("warned",), quick=True),
    Mistake("py-k-in-MN", "a damper with k = 120 on a track", base=None,
            python=PY_TRACK + "d = railtune.TwoMassDamper(m1=3.65, m2=3.514, k1=120, k2=120, "
            "eta1=0.35, eta2=0.25)\nt = railtune.Track(rail=rail, support=support, "
            "spacing=0.595, sleepers=30, damper=d)\nrailtune.Case(track=t, force_x="
            "t.centre_mid_bay, response_x=(t.centre_mid_bay,), "
            "frequency=__import__('numpy').linspace(50, 2000, 50))", right=("warned",)),
    Mistake("py-grid-kHz", "a Case on a grid in kHz", base=None,
            python=PY_TRACK + "t = railtune.Track(rail=rail, support=support, spacing=0.595, "
            "sleepers=30)\nrailtune.Case(track=t, force_x=t.centre_mid_bay, response_x="
            "(t.centre_mid_bay,), frequency=__import__('numpy').linspace(0.05, 2, 50))",
            right=("warned",)),
    Mistake("py-speed-m-per-s", "NoiseSpec(speeds=(22, 33, 44))", base=None,
            python="import railtune\nrailtune.NoiseSpec(speeds=(22.0, 33.0, 44.0))",
            right=("warned",)),
    Mistake("py-preset-unknown", 'RAIL_PRESETS["UIC61"]', base=None,
            python='import railtune\nrailtune.RAIL_PRESETS["UIC61"]', quick=True),
    Mistake("py-preset-en-name", 'Rail(**RAIL_PRESETS["60E1"]) (allowed)', base=None,
            python='import railtune\nrailtune.Rail(**railtune.RAIL_PRESETS["60E1"])',
            right=("ok",)),
    Mistake("py-load-missing", "load_problem of a missing file", base=None,
            python='import railtune\nrailtune.load_problem("nothere.toml")'),
    Mistake("py-solve-nothing", "railtune.solve on a problem with nothing to tune",
            python='import railtune\nrailtune.solve(railtune.load_problem("{file}"))'),
    Mistake("py-support-negative", "Support(pad_stiffness=-1, ...)", base=None,
            python="import railtune\nrailtune.Support(pad_stiffness=-1.0, pad_loss_factor=0.3, "
                   "sleeper_mass=131.0, ballast_stiffness=60e6, ballast_loss_factor=0.6)"),
    Mistake("py-no-speeds", "NoiseSpec(speeds=())", base=None,
            python="import railtune\nrailtune.NoiseSpec(speeds=())"),
)

_HARNESS = """
import sys, warnings
code = sys.argv[1]
import railtune
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    try:
        exec(compile(code, "<mistake>", "exec"), {})
    except railtune.RailtuneError as exc:
        print("railtune: error:", exc, file=sys.stderr)
        sys.exit(2)
for w in caught:  # railtune's own warnings (RailtuneWarning, or older trees' UserWarnings)
    if w.category.__module__.startswith("railtune"):
        print("railtune: warning:", w.message, file=sys.stderr)
"""


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What one mistake did: its class, exit status and the lines that show it."""

    mistake: Mistake
    outcome: str
    status: int
    stdout: str
    stderr: str
    seconds: float

    @property
    def right(self) -> bool:
        """True if the outcome is one of those right for the mistake."""
        return self.outcome in self.mistake.right


def _prepare(mistake: Mistake, tmp: Path) -> Path | None:
    """Write the mistake's problem file (and what it needs beside it) into ``tmp``."""
    (tmp / "empty").mkdir()
    (tmp / "result.json").write_text('{"problem": "x", "status": "optimal"}\n')
    if mistake.base is None:
        return None
    source = PROBLEMS / mistake.base
    for sibling in source.parent.glob("*.csv"):  # a calibration file's measurements
        shutil.copy(sibling, tmp / sibling.name)
    text = source.read_text()
    if mistake.edit is not None:
        data = tomllib.loads(text)
        mistake.edit(data)
        text = tomli_w.dumps(data)
    if mistake.text is not None:
        text = mistake.text(text)
    path = tmp / source.name
    path.write_text(text)
    if mistake.beside is not None:
        mistake.beside(tmp, text)
    return path


def _classify(mistake: Mistake, tmp: Path, status: int, out: str, err: str) -> str:
    """Return the outcome class of a finished command (see the module docstring)."""
    lines = [line for line in err.splitlines() if line.strip()]
    errors = [line for line in lines  # ours, or argparse's (usage, then "railtune X: error:")
              if re.match(r"railtune(\.py)?( [a-z-]+)?: error:|usage:", line)]
    if "[ended before the signal was sent]" in err:
        return "missed"  # the mistake was not made: a bigger case is needed
    if "[killed after the time limit]" in err or "[left running:" in err:
        return "wrong"  # hung, or left its workers behind
    if "Traceback" in err or status < 0 or "[killed above" in err:
        return "traceback"  # a traceback, or killed by a signal (out of memory, say)
    left = [name for name in mistake.outputs if (tmp / name).exists()]
    missing = [name for name in mistake.kept if not (tmp / name).exists()]
    if mistake.interrupt is not None:
        interrupted = [line for line in lines
                       if line.startswith(("railtune: interrupted", "railtune: terminated"))]
        if status in (130, 143) and interrupted and not left and not missing:
            return "interrupted"
        return "wrong"
    if status == 2:
        if left:
            return "wrong"
        error_lines = [line for line in lines if not line.startswith("railtune: warning:")
                       and not line.startswith("usage:") and not line.startswith(" ")]
        named = (mistake.base is None or Path(mistake.base).name in err
                 or "--" in err or "argument" in err)
        if errors and len(error_lines) == 1 and named:
            return "refused"
        return "vague"
    if status in (0, 1):
        if any(line.startswith("railtune: warning:") for line in lines):
            return "warned"
        if mistake.said and re.search(mistake.said, out):
            return "said"
        return "ok" if "ok" in mistake.right and status == 0 else "silent"
    return "wrong"


def _session(group: int) -> list[Path]:
    """Return the /proc entries of the live processes of session ``group``."""
    found = []
    for proc in Path("/proc").iterdir():
        if not proc.name.isdigit():
            continue
        try:
            if os.getsid(int(proc.name)) == group and \
                    (proc / "stat").read_text().split()[2] != "Z":
                found.append(proc)
        except (OSError, IndexError):
            continue
    return found


def _resident(group: int) -> int:
    """Return the resident memory of the processes of session ``group``, bytes."""
    total = 0
    for proc in _session(group):
        try:
            total += int((proc / "statm").read_text().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, IndexError, ValueError):
            continue
    return total


def _watch(proc: subprocess.Popen, memory_gb: float | None, timeout: float) -> str:
    """Wait for ``proc``; kill it, as the kernel would, if its session passes ``memory_gb``.

    Returns a note for standard error ("" if it ended by itself).  The kill is
    what running out of memory on the 24 GB machine would do later; here it spares
    the machine, which others share.
    """
    if memory_gb is None:
        proc.wait(timeout=timeout)
        return ""
    deadline = time.monotonic() + timeout
    while proc.poll() is None:
        if _resident(proc.pid) > memory_gb * 2**30:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return f"\n[killed above {memory_gb:g} GB resident, as out of memory]"
        if time.monotonic() > deadline:
            raise subprocess.TimeoutExpired(proc.args, timeout)
        time.sleep(0.2)
    return ""


def run(mistake: Mistake, pythonpath: Path) -> Outcome:
    """Make ``mistake`` in a fresh process with ``pythonpath``'s railtune; classify it."""
    with tempfile.TemporaryDirectory(prefix=f"mistake-{mistake.name}-") as folder:
        tmp = Path(folder)
        path = _prepare(mistake, tmp)
        fill = {"file": str(path) if path else "", "tmp": str(tmp)}
        env = {**os.environ, "PYTHONPATH": str(pythonpath), "MPLBACKEND": "Agg"}
        if mistake.python is not None:
            argv = [sys.executable, "-c", _HARNESS, mistake.python.format(**fill)]
        else:
            argv = [sys.executable, "-m", "railtune",
                    *(a.format(**fill) for a in mistake.argv)]
        clock = time.perf_counter()
        with open(tmp / ".stdout", "w+") as stdout, open(tmp / ".stderr", "w+") as stderr:
            # files, not pipes: workers a killed command leaves behind would hold a pipe open
            proc = subprocess.Popen(argv, cwd=tmp, env=env, stdout=stdout, stderr=stderr,
                                    text=True, start_new_session=True)
            killed = ""
            try:
                if mistake.interrupt is not None:
                    sig, after = mistake.interrupt
                    try:
                        proc.wait(timeout=after)
                        killed = "\n[ended before the signal was sent]"
                    except subprocess.TimeoutExpired:
                        proc.send_signal(sig)
                killed += _watch(proc, mistake.memory_gb, 600.0)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
                killed = "\n[killed after the time limit]"
            seconds = time.perf_counter() - clock
            time.sleep(0.5)  # what the command started has had time to end
            killed += _orphans(proc.pid)
            stdout.seek(0)
            stderr.seek(0)
            out, err = stdout.read(), stderr.read() + killed
        outcome = _classify(mistake, tmp, proc.returncode, out, err)
    out, err = (text.replace(str(tmp), "$TMP") for text in (out, err))
    return Outcome(mistake, outcome, proc.returncode, out, err, seconds)


def _orphans(group: int) -> str:
    """Return a note naming the processes of session ``group`` still running ("" if none).

    They are what the command left behind (a batch's workers); they are killed.
    """
    alive = [proc.name for proc in _session(group)]
    if not alive:
        return ""
    try:
        os.killpg(group, signal.SIGKILL)
    except OSError:
        pass
    return f"\n[left running: {len(alive)} process(es) of the command, killed]"


def table(outcomes: list[Outcome]) -> list[str]:
    """Return the Markdown table of the outcomes and the counts."""
    counts = collections.Counter(o.outcome for o in outcomes)
    right = sum(o.right for o in outcomes)
    lines = [f"{len(outcomes)} mistakes: {right} handled as they should be; "
             + ", ".join(f"{counts[k]} {k}" for k in (*GOOD, "vague", "silent", "traceback",
                                                     "wrong", "missed") if counts[k]),
             "", "| mistake | what | outcome | right? | exit | first line |",
             "|---|---|---|---|---:|---|"]
    for o in outcomes:
        shown = next((line for line in o.stderr.splitlines()
                      if line.startswith(("railtune:", "Traceback", "["))), "")
        if not shown:
            shown = next(iter(o.stdout.splitlines()[-1:]), "")
        shown = shown.replace("|", "\\|")[:160]
        lines.append(f"| {o.mistake.name} | {o.mistake.what.replace('|', '/')} | {o.outcome} | "
                     f"{'yes' if o.right else 'NO'} | {o.status} | {shown} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="only the fast mistakes")
    parser.add_argument("--pythonpath", type=Path, default=ROOT,
                        help="the tree whose railtune makes the mistakes (default: this one)")
    parser.add_argument("--only", help="comma-separated mistake names")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--out", type=Path, help="also write the report (Markdown) there")
    args = parser.parse_args(argv)
    chosen = [m for m in MISTAKES if (m.quick or not args.quick)
              and (not args.only or m.name in args.only.split(","))]
    with concurrent.futures.ThreadPoolExecutor(args.workers) as pool:
        outcomes = list(pool.map(lambda m: run(m, args.pythonpath.resolve()), chosen))
    lines = table(outcomes)
    print("\n".join(lines))
    machine = common.machine(libraries=False)
    if args.out is not None:
        tree = args.pythonpath.resolve()
        which = "this tree" if tree == ROOT else f"the railtune of `{tree}`"
        args.out.write_text(f"# The newcomer's mistakes\n\n`python -m "
                            f"benchmarks.bench_newcomer_mistakes` with {which}, on {machine}.\n\n"
                            + "\n".join(lines) + "\n")
    return 0 if all(o.right for o in outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
