"""Objectives compared: what each objective kind's optimum buys and what it costs.

Every chosen tuning problem is solved (``railtune.tuning.solve``, IPOPT from the convex
relaxation) under each objective kind, ``peak``, ``band-average``, ``band-level`` and
``decay-rate``, on the problem's own band, track(s), grid, variables and constraints.
Every tuned design, the paper's damper and the bare track are then evaluated under
every metric (worst case over the problem's scenarios), plus

- the receptance change at the bare track's pinned-pinned resonance (PPR), evaluated
  at the PPR frequency itself (``railtune.ppr_frequency``, 1 Hz resolution), dB;
- the insertion gain against the bare track per one-third-octave band,
  ``10 log10(E_bare / E_tuned)`` with ``E`` the band energy (mean |alpha|^2 over the
  grid's lines inside both the band and the objective band, ``railtune.analysis.bands``), dB.

Problems that differ only in the objective kind of their file (same track, grid, band,
variables and constraints) are one study: their optima coincide.

Outputs (in ``--out-dir``, default ``benchmarks/results``): ``objectives.md`` and, per
study, ``objectives_<problem>_receptance.png`` (1 Hz grid) and
``objectives_<problem>_decay.png`` (EN 15461 decay rate on the problem's grid, with the
EN ISO 3095 curve).

Run:  python -m benchmarks.bench_objectives [PROBLEM ...] [--all] [--quick] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import railtune
from benchmarks.common import SUITE, coarsen, machine, output_dir, resolve
from railtune.analysis.bands import band_energy, third_octave_bands
from railtune.core.errors import RailtuneError
from railtune.objectives import OBJECTIVES, band_lines, objective

KINDS = tuple(OBJECTIVES)
UNITS = {kind: cls.units for kind, cls in OBJECTIVES.items()}

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "problems" / "paper-d595-damped.toml"
EXTRA = ("tune-uic60", "tune-robust-spacing")
LABEL = {"peak": "peak", "band-average": "band-average", "band-level": "band level",
         "decay-rate": "decay rate"}


# -- problem selection and variants ---------------------------------------------------------

def default_names() -> list[str]:
    """Return the single-scenario 595 mm suite problems plus tune-uic60 and tune-robust-spacing."""
    names = []
    for path in sorted(SUITE.glob("*.toml")):
        spec = railtune.load_problem(path).tuning
        scenarios = spec.scenarios
        if len(scenarios) == 1 and math.isclose(scenarios[0].case.track.spacing, 0.595):
            names.append(path.stem)
    return names + [n for n in EXTRA if n not in names]


def with_objective(problem, kind: str, start: str | None = None, starts: int = 6):
    """Return ``problem`` with the objective kind ``kind`` over the file's band.

    ``start`` replaces the file's [solver] start ("relaxation", "given", "multistart").
    """
    spec = problem.tuning
    solver = spec.solver if start is None else dataclasses.replace(spec.solver, start=start,
                                                                   starts=starts)
    return dataclasses.replace(problem, tuning=dataclasses.replace(
        spec, objective=objective(kind, spec.objective.band), solver=solver))


def fingerprint(problem) -> tuple:
    """Return what the optima depend on apart from the objective kind."""
    spec = problem.tuning
    scenarios = tuple((repr(s.case.track), s.case.frequency.tobytes(),
                       s.case.force_x, tuple(s.case.response_x)) for s in spec.scenarios)
    return (repr(spec.variables), repr(spec.constraints), spec.aggregate,
            tuple(spec.objective.band), scenarios)


def paper_damper(spec):
    """Return the paper's damper (Fig. 4 values) for the free parameters of ``spec``."""
    paper = railtune.load_problem(PAPER).track.damper
    return spec.damper({name: getattr(paper, name) for name in spec.names})


# -- evaluation -----------------------------------------------------------------------------

@dataclass
class Design:
    """A damper (None: the bare track) and everything measured on it."""

    label: str
    damper: object
    kind: str | None = None  # the objective it was tuned for
    status: str = "reference"
    start: str = ""  # where the winning IPOPT run started
    seconds: float = 0.0
    iterations: int = 0
    feasible: bool = True
    metrics: dict = field(default_factory=dict)
    ppr_db: float = float("nan")  # receptance change at the PPR vs bare, dB (worst scenario)
    gains: dict = field(default_factory=dict)  # nominal band (Hz) -> insertion gain, dB
    mean_gain: float = float("nan")
    below_iso: int | None = None  # bands below the EN ISO 3095 curve (worst scenario)
    iso_bands: int = 0  # bands with a limit

    def natural_frequencies_text(self) -> str:
        """Return the blocked-rail natural frequencies as "f1 / f2" (Hz), "" if bare."""
        if self.damper is None:
            return ""
        return " / ".join(f"{f:.0f}" for f in self.damper.natural_frequencies())


def _alpha(scenario, damper, frequency: np.ndarray) -> np.ndarray:
    problem = scenario.case
    track = dataclasses.replace(problem.track, damper=damper)
    return track.receptance(frequency, problem.force_x, np.array(problem.response_x))


def band_energies(spec, scenario, damper) -> dict[float, float]:
    """Return the one-third-octave band energies ((m/N)^2) on the objective band's lines.

    Mean |alpha|^2 over the grid lines inside the band and the objective band, averaged
    over the response points; keyed by nominal band centre, Hz.
    """
    f_all = scenario.case.frequency
    band = spec.objective.band
    idx = band_lines(f_all, band)
    f, alpha = f_all[idx], _alpha(scenario, damper, f_all[idx])
    out = {}
    for b in third_octave_bands(*band):
        energy = band_energy(f, alpha, b)
        if np.all(np.isfinite(energy)):
            out[b.nominal] = float(np.mean(energy))
    return out


def evaluate(spec, design: Design, context: dict) -> None:
    """Fill in the metrics, the PPR change and the insertion gains of ``design``."""
    for kind in KINDS:
        try:
            design.metrics[kind] = spec.value(design.damper, kind, aggregate="worst")
        except RailtuneError:
            design.metrics[kind] = None
    if design.damper is not None:
        design.feasible = spec.feasible(design.damper)
    ppr, gains = [], []
    for scenario, f_ppr, bare_ppr, bare_energy in zip(
            spec.scenarios, context["ppr_hz"], context["bare_ppr"], context["bare_energy"],
            strict=True):
        at = abs(_alpha(scenario, design.damper, np.array([f_ppr]))[0, 0])
        ppr.append(20 * math.log10(at / bare_ppr))
        energy = band_energies(spec, scenario, design.damper)
        gains.append({b: 10 * math.log10(bare_energy[b] / e) for b, e in energy.items()})
    design.ppr_db = max(ppr)  # the least reduction over the scenarios
    try:
        below = []
        for scenario in spec.scenarios:
            p = scenario.case
            tdr = railtune.decay_rate(dataclasses.replace(p.track, damper=design.damper),
                                      frequency=p.frequency, force_x=p.force_x)
            has = ~np.isnan(tdr.iso3095_limit)
            below.append(int(np.count_nonzero(tdr.decay_rate[has] < tdr.iso3095_limit[has])))
            design.iso_bands = int(np.count_nonzero(has))
        design.below_iso = max(below)
    except RailtuneError:
        design.below_iso = None
    design.gains = {b: min(g[b] for g in gains) for b in gains[0]}
    design.mean_gain = float(np.mean(list(design.gains.values())))


def context_for(spec) -> dict:
    """Return the bare track's PPR frequency, PPR receptance and band energies per scenario."""
    ppr_hz, bare_ppr, bare_energy, caveats = [], [], [], []
    for scenario in spec.scenarios:
        track = scenario.case.track
        f = railtune.ppr_frequency(track)
        ppr_hz.append(f)
        bare_ppr.append(abs(_alpha(scenario, None, np.array([f]))[0, 0]))
        bare_energy.append(band_energies(spec, scenario, None))
        if getattr(track, "infinite", False):  # no end radiation: the bare PPR peak may be sharp
            fine = railtune.ppr_frequency(track, resolution=0.01)
            peak = abs(_alpha(scenario, None, np.array([fine]))[0, 0])
            caveats.append(
                f"scenario {scenario.name}: on the infinite track the bare PPR peak is far "
                f"sharper than the 1 Hz grid: |alpha| is {20 * math.log10(bare_ppr[-1]):.1f} dB "
                f"re 1 m/N at {f:g} Hz (1 Hz resolution, used in the PPR column) but "
                f"{20 * math.log10(peak):.1f} dB at {fine:.2f} Hz (0.01 Hz); with a lossless "
                f"rail (loss factor {track.rail.loss_factor:g}) it grows as the grid is "
                f"refined, so the PPR column is resolution-dependent here")
    return {"ppr_hz": ppr_hz, "bare_ppr": bare_ppr, "bare_energy": bare_energy,
            "caveats": caveats}


def _tune(problem, kind: str, start: str | None, notes: list) -> Design | None:
    """Solve ``problem`` for ``kind``; return the design (None if it cannot be posed)."""
    clock = time.perf_counter()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            result = railtune.solve(with_objective(problem, kind, start))
    except RailtuneError as exc:
        notes.append(f"{kind}: not solved ({exc})")
        return None
    notes += [f"{kind}: {w.message}" for w in caught if issubclass(w.category, RuntimeWarning)]
    design = Design(f"{kind}-optimal", result.damper, kind=kind, status=result.status.value,
                    start=result.start.source, seconds=time.perf_counter() - clock,
                    iterations=result.solver.iterations)
    print(f"  {problem.name} / {kind} ({design.start}): {design.status}, "
          f"{design.seconds:.1f} s", flush=True)
    return design


def _beaten_by(design: Design, designs: list[Design]) -> Design | None:
    """Return a feasible design better than ``design`` on its own metric, if any."""
    own = design.metrics.get(design.kind)
    for other in designs:
        value = other.metrics.get(design.kind)
        if (other is not design and other.damper is not None and other.feasible
                and value is not None and own is not None
                and _better(design.kind, value, own)
                and abs(value - own) > 1e-6 * abs(own)):
            return other
    return None


def run_study(problem, kinds=KINDS, start: str | None = None) -> dict:
    """Tune ``problem`` under each objective kind and evaluate every design under every metric.

    ``start`` None keeps each file's start (the convex relaxation).  A tuned design
    that another feasible design beats on its own metric stopped at a local optimum:
    it is solved again with ``start = "multistart"`` (6 starts) and the better of the
    two kept, with a note.
    """
    spec = problem.tuning
    context = context_for(spec)
    designs = [Design("bare track", None), Design("paper's damper (not tuned)",
                                                  paper_damper(spec))]
    notes: list[str] = []
    for kind in kinds:
        design = _tune(problem, kind, start, notes)
        if design is not None:
            designs.append(design)
    for design in designs:
        evaluate(spec, design, context)
    for i, design in enumerate(designs):
        if not design.kind or start == "multistart":
            continue
        rival = _beaten_by(design, designs)
        if rival is None:
            continue
        retry = _tune(problem, design.kind, "multistart", notes)
        if retry is None:
            continue
        evaluate(spec, retry, context)
        first = (f"{design.kind}: IPOPT from {design.start} stopped at a local optimum "
                 f"({_fmt(design.kind, design.metrics[design.kind])} {UNITS[design.kind]}, "
                 f"{design.natural_frequencies_text()} Hz; {rival.label} has "
                 f"{_fmt(design.kind, rival.metrics[design.kind])})")
        if retry.feasible and _better(design.kind, retry.metrics[design.kind],
                                      design.metrics[design.kind]):
            retry.seconds += design.seconds
            designs[i] = retry
            notes.append(f"{first}; the multistart (6 starts, best from "
                         f"{retry.start.removeprefix('multistart:')}) reached "
                         f"{_fmt(design.kind, retry.metrics[design.kind])} "
                         f"{UNITS[design.kind]} at {retry.natural_frequencies_text()} Hz, "
                         f"shown in the table (time: both solves)")
        else:
            notes.append(f"{first}; a multistart (6 starts) did not improve on it")
    return {"problem": problem, "spec": spec, "designs": designs, "context": context,
            "notes": notes}


# -- plots ----------------------------------------------------------------------------------

def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _styles(designs):
    tuned = iter(["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple"])
    for d in designs:
        if d.damper is None:
            yield d, {"color": "grey", "ls": "--", "lw": 1.2}
        elif d.kind is None:
            yield d, {"color": "k", "ls": ":", "lw": 1.2}
        else:
            yield d, {"color": next(tuned), "ls": "-", "lw": 1.2}


def plot_receptances(study: dict, path: Path) -> None:
    """Overlay the designs' and the bare track's receptance magnitude (dB re 1 m/N)."""
    plt = _pyplot()
    spec = study["spec"]
    scenarios = spec.scenarios
    fig, axes = plt.subplots(len(scenarios), 1, figsize=(8.5, 4.6 * len(scenarios)),
                             layout="constrained", squeeze=False)
    for ax, scenario, f_ppr in zip(axes[:, 0], scenarios, study["context"]["ppr_hz"],
                                   strict=True):
        grid = scenario.case.frequency
        f = np.arange(math.ceil(grid.min()), math.floor(grid.max()) + 1.0, 1.0)
        for design, style in _styles(study["designs"]):
            alpha = _alpha(scenario, design.damper, f)[:, 0]
            ax.semilogx(f, 20 * np.log10(np.abs(alpha)), label=design.label, **style)
        lo, hi = spec.objective.band
        ax.axvspan(lo, hi, color="tab:green", alpha=0.05,
                   label=f"objective band {lo:g}-{hi:g} Hz")
        ax.axvline(f_ppr, color="grey", lw=0.8, ls=":")
        ax.annotate(f"PPR {f_ppr:.0f} Hz", (f_ppr, 0.97), xycoords=("data", "axes fraction"),
                    ha="left", va="top", fontsize=8, color="grey")
        ax.set_xlabel("Frequency (Hz)")
        ax.set_ylabel("Point receptance (dB re 1 m/N)")
        ax.set_title(f"{study['problem'].name}, scenario {scenario.name}: designs tuned per "
                     f"objective (1 Hz lines)", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_decay_rates(study: dict, path: Path) -> bool:
    """Overlay the designs' EN 15461 decay-rate spectra with the EN ISO 3095 curve.

    Returns False (and writes nothing) when a track is too short for the positions.
    """
    plt = _pyplot()
    spec = study["spec"]
    scenarios = spec.scenarios
    results = []
    try:
        for scenario in scenarios:
            p = scenario.case
            results.append([(d, style, railtune.decay_rate(
                dataclasses.replace(p.track, damper=d.damper), frequency=p.frequency,
                force_x=p.force_x)) for d, style in _styles(study["designs"])])
    except RailtuneError:
        return False
    fig, axes = plt.subplots(len(scenarios), 1, figsize=(8.5, 4.6 * len(scenarios)),
                             layout="constrained", squeeze=False)
    for ax, scenario, rows in zip(axes[:, 0], scenarios, results, strict=True):
        for design, style, tdr in rows:
            ax.semilogx(tdr.band, tdr.decay_rate, marker="o", ms=3, label=design.label,
                        **style)
        tdr = rows[0][2]
        has = ~np.isnan(tdr.iso3095_limit)
        if has.any():
            ax.step(tdr.band[has], tdr.iso3095_limit[has], where="mid", color="k", lw=1.6,
                    alpha=0.6, label="EN ISO 3095 vertical limit (transcribed)")
        ax.set_yscale("log")
        ax.set_xticks(tdr.band, [f"{b:g}" for b in tdr.band], rotation=90, fontsize=7)
        ax.minorticks_off()
        ax.set_xlabel("One-third-octave band (Hz)")
        ax.set_ylabel("Track decay rate (dB/m)")
        ax.set_title(f"{study['problem'].name}, scenario {scenario.name}: EN 15461 decay rate "
                     f"on the problem's grid", fontsize=10)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return True


# -- report ---------------------------------------------------------------------------------

def _params(spec, damper) -> str:
    if damper is None:
        return ""
    cells = []
    for v in spec.variables:
        value = damper.values()[v.name]
        if v.name.startswith("k"):
            cells.append(f"{v.name} {value / 1e6:.2f} MN/m")
        elif v.name.startswith("m"):
            cells.append(f"{v.name} {value:.2f} kg")
        else:
            cells.append(f"{v.name} {value:.2f}")
    return ", ".join(cells)


def _fmt(kind: str, value) -> str:
    if value is None:
        return "n/a"
    if kind in ("peak", "band-average"):
        return f"{value:.4g}"
    return f"{value:.2f}"


def _better(kind: str, a: float, b: float) -> bool:
    return a > b if kind == "decay-rate" else a < b


def _best(designs, kind):
    """Return the best tuned, feasible design on metric ``kind`` (or None)."""
    pool = [d for d in designs if d.kind and d.feasible and d.metrics.get(kind) is not None]
    if not pool:
        return None
    best = pool[0]
    for d in pool[1:]:
        if _better(kind, d.metrics[kind], best.metrics[kind]):
            best = d
    return best


def _cost(kind: str, value: float, best: float) -> str:
    """Return how much worse ``value`` is than ``best`` on metric ``kind``, in words."""
    if kind in ("peak", "band-average"):
        return f"{(value / best - 1) * 100:+.1f} % {LABEL[kind]}"
    if kind == "band-level":
        return f"{value - best:+.2f} dB band level"
    return f"{value - best:+.2f} dB/m ({(value / best - 1) * 100:+.0f} %) decay rate"


def _gain(kind: str, own: float, other: float) -> str:
    """Return how much better ``own`` is than ``other`` on metric ``kind``."""
    if kind in ("peak", "band-average"):
        return f"{(1 - own / other) * 100:.1f} % lower"
    if kind == "band-level":
        return f"{other - own:.2f} dB lower"
    return f"{own - other:.2f} dB/m higher"


def study_paragraph(study: dict) -> list[str]:
    """Return the bullet points stating what each objective buys and costs, with numbers."""
    designs = study["designs"]
    tuned = [d for d in designs if d.kind]
    paper = designs[1]
    ppr_best = min((d for d in tuned if d.feasible), key=lambda d: d.ppr_db, default=None)
    gain_best = max((d for d in tuned if d.feasible), key=lambda d: d.mean_gain, default=None)
    out = []
    for d in tuned:
        own = d.metrics[d.kind]
        others = [o for o in tuned if o is not d and o.metrics.get(d.kind) is not None]
        text = (f"- **{d.label}** ({d.natural_frequencies_text()} Hz): {LABEL[d.kind]} "
                f"{_fmt(d.kind, own)} {UNITS[d.kind]}")
        if others:
            runner = others[0]
            for o in others[1:]:
                if _better(d.kind, o.metrics[d.kind], runner.metrics[d.kind]):
                    runner = o
            text += (f", {_gain(d.kind, own, runner.metrics[d.kind])} than the best other "
                     f"optimum ({runner.label})")
        if paper.metrics.get(d.kind) is not None:
            text += f" and {_gain(d.kind, own, paper.metrics[d.kind])} than the paper's damper"
        costs = []
        for kind in KINDS:
            best = _best(designs, kind)
            if kind == d.kind or best is None or d.metrics.get(kind) is None:
                continue
            costs.append(f"{_cost(kind, d.metrics[kind], best.metrics[kind])} (against "
                         f"{best.label})")
        if costs:
            text += ". Costs: " + "; ".join(costs)
        text += f". At the PPR it changes the receptance by {d.ppr_db:+.1f} dB"
        if ppr_best is not None and ppr_best is not d:
            text += (f", giving up {d.ppr_db - ppr_best.ppr_db:.1f} dB of PPR reduction to the "
                     f"{ppr_best.label} design ({ppr_best.ppr_db:+.1f} dB)")
        text += f"; mean insertion gain over the bands {d.mean_gain:.2f} dB"
        if gain_best is not None and gain_best is not d:
            text += f" ({gain_best.label}: {gain_best.mean_gain:.2f} dB)"
        if not d.feasible or d.status != "optimal":
            text += f" [status {d.status}{', infeasible' if not d.feasible else ''}]"
        out.append(text + ".")
    return out


def study_section(study: dict, names: list[str], plots: dict) -> list[str]:
    """Return the Markdown section of one study."""
    spec, problem = study["spec"], study["problem"]
    designs = study["designs"]
    lo, hi = spec.objective.band
    scen = ", ".join(f"{s.name} ({s.case.track.spacing * 1e3:.0f} mm, PPR {f:.0f} Hz)"
                     for s, f in zip(spec.scenarios, study["context"]["ppr_hz"], strict=True))
    title = names[0] if len(names) == 1 else " = ".join(names)
    out = ["", f"## {title}", ""]
    if len(names) > 1:
        out += [f"These files differ only in their objective kind (same track, grid, band, "
                f"variables and constraints), so they are one study; plots are named after "
                f"{problem.name}.", ""]
    constraints = [c for c in (
        f"total mass ≤ {spec.constraints.total_mass_max:g} kg"
        if spec.constraints.total_mass_max is not None else None,
        f"natural frequency low in {spec.constraints.natural_frequency_low} Hz"
        if spec.constraints.natural_frequency_low else None,
        f"natural frequency high in {spec.constraints.natural_frequency_high} Hz"
        if spec.constraints.natural_frequency_high else None) if c]
    f = spec.scenarios[0].case.frequency
    out += [f"Free: {', '.join(spec.names)}; constraints: {'; '.join(constraints) or 'none'}; "
            f"scenarios: {scen}"
            f"{f' ({spec.aggregate} case reported)' if len(spec.scenarios) > 1 else ''}; "
            f"metrics over "
            f"{lo:g}-{hi:g} Hz on the problem's {f.size} lines {f.min():g}-{f.max():g} Hz.",
            "",
            "| design | status | tuned parameters | natural frequencies (Hz) | peak (m/N) | "
            "band-average (m/N) | band level (dB re 1 m/N) | decay rate (dB/m) | "
            "at PPR vs bare (dB) | mean insertion gain (dB) | bands below EN ISO 3095 | "
            "solve (s) |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    best = {kind: _best(designs, kind) for kind in KINDS}
    for d in designs:
        cells = []
        for kind in KINDS:
            cell = _fmt(kind, d.metrics.get(kind))
            cells.append(f"**{cell}**" if best[kind] is d else cell)
        freqs = d.natural_frequencies_text()
        status = d.status + ("" if d.feasible else ", infeasible")
        if d.start:
            status += f" (start: {d.start})"
        ppr = f"{d.ppr_db:+.1f}" if d.damper is not None else "0"
        gain = f"{d.mean_gain:.2f}" if d.damper is not None else "0"
        seconds = f"{d.seconds:.1f}" if d.kind else ""
        iso = f"{d.below_iso} of {d.iso_bands}" if d.below_iso is not None else "n/a"
        out.append(f"| {d.label} | {status} | {_params(spec, d.damper)} | {freqs} | "
                   f"{' | '.join(cells)} | {ppr} | {gain} | {iso} | {seconds} |")
    shown = [d for d in designs if d.damper is not None]
    out += ["", "Insertion gain against the bare track per one-third-octave band, "
            "10 log10(E_bare / E_design), dB" + (" (worst scenario)" if len(spec.scenarios) > 1
                                                  else "") + ":", "",
            "| band (Hz) | " + " | ".join(d.label for d in shown) + " |",
            "|---|" + "---|" * len(shown)]
    for b in shown[0].gains:
        out.append(f"| {b:g} | " + " | ".join(f"{d.gains[b]:.2f}" for d in shown) + " |")
    out += ["", "What each objective buys and costs (costs against the best tuned design on "
            "each metric):", "", *study_paragraph(study)]
    notes = study["context"]["caveats"] + study["notes"]
    if notes:
        out += ["", "Notes: " + "; ".join(notes) + "."]
    links = [f"[{k}]({v})" for k, v in plots.items()]
    if links:
        out += ["", "Plots: " + ", ".join(links) + "."]
    return out


def _span(values: list[float], digits: int) -> str:
    lo, hi = f"{min(values):.{digits}f}", f"{max(values):.{digits}f}"
    return lo if lo == hi else f"{lo} to {hi}"


def summary(studies: list[dict]) -> list[str]:
    """Return the cross-study paragraph (ranges of what each optimum buys and gives up)."""
    out = ["## Summary", ""]
    shaky = [s["problem"].name for s in studies if s["context"]["caveats"]]
    for kind in KINDS:
        give, buy, other, at_ppr, best_ppr, count = [], [], [], [], [], 0
        for study in studies:
            tuned = [d for d in study["designs"] if d.kind]
            own = next((d for d in tuned if d.kind == kind), None)
            feasible = [d for d in tuned if d.feasible]
            if own is None or not feasible:
                continue
            count += 1
            if not study["context"]["caveats"]:  # PPR column well defined
                give.append(own.ppr_db - min(d.ppr_db for d in feasible))
                at_ppr.append(own.ppr_db)
                best_ppr.append(min(d.ppr_db for d in feasible))
            rivals = [d.metrics[kind] for d in tuned if d is not own
                      and d.metrics.get(kind) is not None]
            if rivals:
                runner = min(rivals) if kind != "decay-rate" else max(rivals)
                value = own.metrics[kind]
                if kind in ("peak", "band-average"):
                    buy.append((1 - value / runner) * 100)
                elif kind == "band-level":
                    buy.append(runner - value)
                else:
                    buy.append(value - runner)
            other.append(max(d.mean_gain for d in feasible) - own.mean_gain)
        if not count:
            continue
        unit = {"peak": "% lower peak", "band-average": "% lower rms receptance",
                "band-level": "dB lower band level", "decay-rate": "dB/m higher decay rate"}
        buys = (f"buys {_span(buy, 2)} {unit[kind]} than the best other optimum; "
                if buy else "")
        caveat = (" (negative: another tuned design is better on this metric; see the "
                  "study's notes)" if buy and min(buy) < 0 else "")
        ppr = (f"at the PPR it changes the receptance by {_span(at_ppr, 1)} dB (the best "
               f"tuned design of each study: {_span(best_ppr, 1)} dB), giving up "
               f"{_span(give, 1)} dB of PPR reduction; " if give else "")
        out.append(f"- **{kind}-optimal** ({count} {'study' if count == 1 else 'studies'}): "
                   f"{buys}{ppr}it gives up {_span(other, 2)} dB of mean insertion gain "
                   f"against the best tuned design of each study{caveat}.")
    if shaky:
        out += ["", f"PPR figures exclude {', '.join(shaky)}: the bare infinite track's PPR "
                f"peak is not resolved by a 1 Hz grid (see the study's notes)."]
    return out


def main(argv: list[str] | None = None) -> list[dict]:
    """Run the comparison, write the report and plots; return the studies."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("problems", nargs="*",
                        help="suite names (tune-uic60) or problem files; default: the "
                             "single-scenario 595 mm problems, tune-uic60, tune-robust-spacing")
    parser.add_argument("--all", action="store_true", help="every problem in problems/tuning")
    parser.add_argument("--kinds", nargs="+", default=list(KINDS), choices=KINDS)
    parser.add_argument("--start", choices=("relaxation", "given", "multistart"),
                        help="IPOPT start for every solve (default: each file's, the "
                             "relaxation; a local optimum found is re-solved by multistart)")
    parser.add_argument("--quick", action="store_true",
                        help="one problem on every 4th frequency line (smoke test)")
    parser.add_argument("--out-dir", help="default benchmarks/results (--quick: a temp dir)")
    args = parser.parse_args(argv)
    if args.quick and not args.problems:
        args.problems = ["tune-d595-band-level"]
    names = ([p.stem for p in sorted(SUITE.glob("*.toml"))] if args.all
             else args.problems or default_names())
    out_dir = output_dir(args.out_dir, args.quick)
    clock = time.perf_counter()
    groups: dict[tuple, list] = {}
    for name in names:
        problem = railtune.load_problem(resolve(name, "bench_objectives"))
        problem = coarsen(problem, 4 if args.quick else 1)
        groups.setdefault(fingerprint(problem), []).append(problem)
    studies, sections = [], []
    for members in groups.values():
        problem = members[0]
        print(f"{problem.name}:", flush=True)
        study = run_study(problem, args.kinds, args.start)
        plots = {}
        path = out_dir / f"objectives_{problem.name}_receptance.png"
        plot_receptances(study, path)
        plots["receptance"] = path.name
        path = out_dir / f"objectives_{problem.name}_decay.png"
        if plot_decay_rates(study, path):
            plots["decay rate"] = path.name
        study["plots"] = plots
        studies.append(study)
        sections += study_section(study, [p.name for p in members], plots)
    seconds = time.perf_counter() - clock
    header = ["# Objectives compared", "",
              f"Machine: {machine()}. Whole run {seconds:.0f} s"
              f"{' (--quick: every 4th frequency line)' if args.quick else ''}.", "",
              "Each problem is tuned (railtune.solve, IPOPT from the convex relaxation unless "
              "--start says otherwise) under every objective kind on its own band; a tuned "
              "design that another feasible design beats on its own metric has stopped at a "
              "local optimum and is solved again by multistart (6 starts; the study's notes "
              "say where). Every design is then evaluated under every metric, worst case over "
              "the scenarios. **Bold**: best tuned feasible "
              "design on that metric. \"At PPR vs bare\": receptance change at the bare "
              "track's pinned-pinned resonance frequency (1 Hz resolution; the 5 Hz grids "
              "under-sample the bare peak, under 1 Hz wide at half power on a rail without "
              "loss), negative = lower. Insertion gain: "
              "10 log10(E_bare / E_design) per one-third-octave band over the grid lines in "
              "the objective band; for one scenario its mean over the bands equals the band-level "
              "reduction (several scenarios: the worst scenario per band). "
              "The paper's damper is m1 3.65 kg, m2 3.514 kg, k1 50.63 MN/m, k2 5.617 MN/m, "
              "eta1 0.35, eta2 0.25 (free parameters set to these values).", ""]
    text = "\n".join(header + summary(studies) + sections) + "\n"
    (out_dir / "objectives.md").write_text(text)
    print(text)
    print(f"wrote {out_dir / 'objectives.md'}")
    return studies


if __name__ == "__main__":
    main()
