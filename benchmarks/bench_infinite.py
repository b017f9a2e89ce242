"""Infinite periodic track: cost against the truncated engine, the truncation ripple, Bloch decay.

Three parts, all in one process on one machine:

- **Cost** (paper track with dampers, ``problems/paper-d595-infinite.toml``, 951 lines
  100-2000 Hz, point receptance at the centre mid-bay): the infinite model (springs within
  five bays of the point, the rest the limit of star powers of the bay), which has no N; the
  truncated wave engine (``sleepers = N``, star powers beyond the response points) and the
  straightforward truncated engine, the plain O(N) sweep over every spring
  (``railtune.engine.wave.wave_receptance`` without ``cell``), at N = 200, 800, 2000.
- **Ripple** (bare track, ``problems/paper-d595-bare-infinite.toml``): the point receptance
  1-2 kHz and around the pinned-pinned resonance for N = 200, 800, 2000 against the infinite
  track, with the size the least-decaying Bloch wave predicts for the end reflections
  (``infinite_ripple.png``).
- **Bloch decay** of both waves, with and without dampers, 20 Hz - 6.5 kHz, overlaid with the
  EN 15461 decay rate computed on the infinite track (``infinite_bloch.png``).

Writes ``infinite.md`` and the two plots to ``--out-dir`` (default ``benchmarks/results``;
with ``--quick``, small sizes and a temporary directory unless ``--out-dir`` is given).

Run:  python -m benchmarks.bench_infinite [--quick] [--out-dir benchmarks/results]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

import railtune
from benchmarks.common import best_time as _best
from benchmarks.common import machine as _machine
from benchmarks.common import output_dir
from railtune.analysis.bloch import bloch_waves
from railtune.analysis.compute import pinned_pinned_frequency
from railtune.engine import scattering
from railtune.engine.wave import wave_receptance

ROOT = Path(__file__).resolve().parent.parent
PROBLEMS = ROOT / "problems"
DAMPED = PROBLEMS / "paper-d595-infinite.toml"
BARE = PROBLEMS / "paper-d595-bare-infinite.toml"
DECAY_GRID = PROBLEMS / "paper-d595-decay-rate.toml"
SLEEPERS = (200, 800, 2000)
F_MIN, F_MAX = 100.0, 2000.0  # Hz, the cost case


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.abs(b)))


def point(track: railtune.Track, f: np.ndarray) -> np.ndarray:
    """Point receptance (m/N) at the centre mid-bay, railtune's engine (infinite or O(log N))."""
    x0 = track.centre_mid_bay
    return track.receptance(f, x0, [x0])


def sweep(track: railtune.Track, f: np.ndarray) -> np.ndarray:
    """Point receptance (m/N) by the plain O(N) wave sweep over every spring (no periodic tail)."""
    x0 = track.centre_mid_bay
    cols = wave_receptance(track.rail.free_waves(f), *track.springs(f), x0, np.array([x0]))
    return np.stack(cols, axis=-1)


def squarings(track: railtune.Track, f: np.ndarray) -> int:
    """Return the star-power squarings the infinite model needs on ``f`` (2^k bays)."""
    return scattering.limit_squarings(track.bay_scattering(f))


def timing(count: int = 951, repeat: int = 5, sleepers=SLEEPERS) -> dict:
    """Time the infinite model against the truncated engines; return the figures."""
    track = railtune.load_problem(DAMPED).track
    f = np.linspace(F_MIN, F_MAX, count)
    t_inf, exact = _best(lambda: point(track, f), repeat)
    rows = []
    for n in sleepers:
        finite = dataclasses.replace(track, sleepers=n)
        t_wave, a = _best(lambda finite=finite: point(finite, f), repeat)
        t_sweep, b = _best(lambda finite=finite: sweep(finite, f), repeat)
        rows.append({"sleepers": n, "wave_s": t_wave, "sweep_s": t_sweep,
                     "wave_vs_infinite": _rel(a, exact), "sweep_vs_wave": _rel(b, a)})
        print(f"N = {n}: truncated engine {t_wave * 1e3:.2f} ms, O(N) sweep "
              f"{t_sweep * 1e3:.2f} ms, infinite {t_inf * 1e3:.2f} ms", flush=True)
    bare = track.bare()
    t_bare, _ = _best(lambda: point(bare, f), repeat)
    return {"count": count, "repeat": repeat, "infinite_s": t_inf, "infinite_bare_s": t_bare,
            "decay_at_max": float(bloch_waves(track, f[-1:]).decay_db_per_m[0, 0]),
            "squarings": squarings(track, f), "squarings_bare": squarings(bare, f),
            "rows": rows}


def ripple(lines: int = 2001, zoom_lines: int = 801, sleepers=SLEEPERS) -> dict:
    """Bare track, point receptance 1-2 kHz and 960-1000 Hz: truncated against infinite."""
    track = railtune.load_problem(BARE).track
    out = {}
    for key, f in (("band", np.linspace(1000.0, 2000.0, lines)),
                   ("zoom", np.linspace(960.0, 1000.0, zoom_lines))):
        exact = point(track, f)[:, 0]
        decay = bloch_waves(track, f).decay_db_per_m[:, 0]
        finite = {}
        for n in sleepers:
            t = dataclasses.replace(track, sleepers=n)
            a = point(t, f)[:, 0]
            path = 2 * (t.centre_mid_bay - 0.0)  # force to the (either) end and back, m
            finite[n] = {"values": a, "rel": np.abs(a - exact) / np.abs(exact),
                         "round_trip": 10 ** (-decay * path / 20), "path_m": path}
        out[key] = {"frequency": f, "exact": exact, "decay": decay, "finite": finite}
    f_pp = pinned_pinned_frequency(track.rail, track.spacing)
    out["f_pp"] = f_pp
    out["ppr_infinite_1hz"] = railtune.ppr_frequency(track)
    out["ppr_200_1hz"] = railtune.ppr_frequency(dataclasses.replace(track, sleepers=200))
    near = f_pp + np.array([-1e-2, -1e-4, 1e-4, 1e-2])
    out["near_f_pp"] = (near - f_pp, np.abs(point(track, near)[:, 0]))
    return out


def tdr_grid_dependence(steps=(1.0, 0.1, 0.01), rail_loss: float = 0.01) -> list[tuple]:
    """Return the bare infinite track's 1000 Hz band decay rate against the line spacing.

    One row ``(step (Hz), lines, decay rate on the undamped rail, decay rate with a rail
    loss factor of rail_loss)`` per step, dB/m.
    """
    track = railtune.load_problem(BARE).track
    lossy = dataclasses.replace(track, rail=dataclasses.replace(track.rail,
                                                                 loss_factor=rail_loss))
    lo, hi = 1000.0 * 2 ** (-1 / 6), 1000.0 * 2 ** (1 / 6)
    rows = []
    for step in steps:
        f = np.arange(np.ceil(lo / step) * step, hi, step)
        values = []
        for t in (track, lossy):
            result = railtune.decay_rate(t, frequency=f)
            values.append(float(result.decay_rate[list(result.band).index(1000.0)]))
        rows.append((step, f.size, *values))
    return rows


def bloch(lines: int = 1200, decay_lines: int | None = None) -> dict:
    """Bloch decay of both waves and the EN 15461 decay rate, with and without dampers."""
    problem = railtune.load_problem(DECAY_GRID)
    grid = problem.frequency
    if decay_lines is not None:
        grid = np.geomspace(grid[0], grid[-1], decay_lines)
    damped = dataclasses.replace(problem.track, sleepers="infinite")
    f = np.geomspace(20.0, 6500.0, lines)
    out = {"frequency": f, "cut_on": damped.rail.cut_on_frequency}
    for key, track in (("damped", damped), ("bare", damped.bare())):
        tdr = railtune.decay_rate(track, frequency=grid, force_x="mid-bay")
        out[key] = {"waves": bloch_waves(track, f), "tdr": tdr,
                    "bloch_at_bands": bloch_waves(track, tdr.centre).decay_db_per_m}
    return out


def plot_ripple(r: dict, path: Path) -> None:
    """Write infinite_ripple.png: receptance 1-2 kHz, PPR zoom, difference against prediction."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(11, 8), layout="constrained")
    grid = fig.add_gridspec(2, 2)
    top_left, top_right = fig.add_subplot(grid[0, 0]), fig.add_subplot(grid[0, 1])
    bottom = fig.add_subplot(grid[1, :])
    band, zoom = r["band"], r["zoom"]
    above = f"Bare track, 1-2 kHz: ripple ≤ {_ripple_db(band, 200, 1000.0, 2000.0):.2f} dB"
    for ax, part, title in ((top_left, band, above),
                            (top_right, zoom, "Around the pinned-pinned resonance")):
        db = 20 * np.log10(np.abs(part["finite"][200]["values"]))
        ax.plot(part["frequency"], db, lw=1.0, label="N = 200 (paper-d595-bare)")
        ax.plot(part["frequency"], 20 * np.log10(np.abs(part["exact"])), "k--", lw=1.0,
                label="infinite")
        ax.set_xlabel("Frequency (Hz)")
        ax.set_ylabel("|α| (dB re 1 m/N)")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    top_right.axvline(r["f_pp"], color="grey", lw=0.8, ls=":")
    f = np.concatenate([zoom["frequency"][zoom["frequency"] < 1000.0], band["frequency"]])
    for i, n in enumerate(sorted(band["finite"])):
        rel = np.concatenate([zoom["finite"][n]["rel"][zoom["frequency"] < 1000.0],
                              band["finite"][n]["rel"]])
        rt = np.concatenate([zoom["finite"][n]["round_trip"][zoom["frequency"] < 1000.0],
                             band["finite"][n]["round_trip"]])
        colour = f"C{i}"
        bottom.semilogy(f, np.maximum(rel, 1e-17), color=colour, lw=0.9,
                        label=f"N = {n}: |α_N − α_∞| / |α_∞|")
        trip = band["finite"][n]["path_m"]
        bottom.semilogy(f, rt, color=colour, ls="--", lw=0.9,
                        label=f"N = {n}: Bloch round trip 10^(−decay·{trip:.0f} m/20)")
    bottom.set_ylim(1e-16, 10)
    bottom.set_xlabel("Frequency (Hz)")
    bottom.set_ylabel("Relative difference")
    bottom.set_title("Truncated against infinite, and the least-decaying Bloch wave's round trip "
                     "to the ends")
    bottom.grid(True, which="both", alpha=0.3)
    bottom.legend(fontsize=7, ncol=3)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def plot_bloch(b: dict, path: Path) -> None:
    """Write infinite_bloch.png: decay of both Bloch waves and the EN 15461 decay rate."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8), layout="constrained", sharey=True)
    for ax, key, title in ((axes[0], "damped", "With the paper's damper"),
                           (axes[1], "bare", "Bare track")):
        waves, tdr = b[key]["waves"], b[key]["tdr"]
        ax.loglog(b["frequency"], waves.decay_db_per_m[:, 0], lw=1.0,
                  label="Bloch wave 1 (least decaying)")
        ax.loglog(b["frequency"], waves.decay_db_per_m[:, 1], "--", lw=1.0, label="Bloch wave 2")
        ax.loglog(tdr.centre, tdr.decay_rate, "ko", ms=4,
                  label="EN 15461 decay rate, infinite track")
        limit = np.isfinite(tdr.iso3095_limit)
        ax.loglog(tdr.centre[limit], tdr.iso3095_limit[limit], color="grey", ls=":", lw=1.0,
                  label="EN ISO 3095 lower limit")
        ax.axvline(b["cut_on"], color="grey", lw=0.8, ls="-.")
        ax.text(b["cut_on"], 30.0, "cut-on ", fontsize=8, color="grey", ha="right")
        ax.set_xlabel("Frequency (Hz)")
        ax.set_title(f"{title} (595 mm, infinite)")
        ax.grid(True, which="both", alpha=0.3)
        ax.set_ylim(1e-4, 200)
    axes[0].set_ylabel("Decay (dB/m)")
    axes[0].legend(fontsize=8, loc="lower left")
    fig.savefig(path, dpi=120)
    plt.close(fig)


def _band_max(part: dict, n: int, lo: float, hi: float, what: str = "rel") -> float:
    f = part["frequency"]
    sel = (f >= lo) & (f <= hi)
    return float(part["finite"][n][what][sel].max())


def _ripple_db(part: dict, n: int, lo: float, hi: float) -> float:
    f = part["frequency"]
    sel = (f >= lo) & (f <= hi)
    ratio = np.abs(part["finite"][n]["values"][sel]) / np.abs(part["exact"][sel])
    return float(np.abs(20 * np.log10(ratio)).max())


def report(t: dict, r: dict, b: dict, grid_rows: list) -> str:
    """Return the Markdown report."""
    count = t["count"]
    inf_ms = t["infinite_s"] * 1e3
    out = ["# Infinite periodic track", "",
           f"Machine: {_machine(libraries=False)}.", "",
           "## Cost", "",
           f"Paper track with its damper (`problems/paper-d595-infinite.toml`), {count} lines "
           f"{F_MIN:g}-{F_MAX:g} Hz, point receptance at the centre mid-bay, best of "
           f"{t['repeat']} runs. The infinite model has no N: it sweeps the springs within five "
           f"bays of the point and replaces the rest by the limit of the bay's star powers "
           f"({t['squarings']} squarings, 2^{t['squarings']} bays, on this grid; the bare track "
           f"needs {t['squarings_bare']}). Its time is **{inf_ms:.2f} ms** for every row. "
           "\"Truncated engine\" is railtune's finite track (star powers beyond the point, "
           "O(log N)); \"O(N) sweep\" the plain sweep over every spring "
           "(`wave_receptance` without `cell`), the straightforward truncated engine.", "",
           "| N | infinite (ms) | truncated engine (ms) | O(N) sweep (ms) | "
           "infinite / truncated | O(N) sweep / infinite | max rel. difference truncated vs "
           "infinite | sweep vs truncated |",
           "|---|---|---|---|---|---|---|---|"]
    for row in t["rows"]:
        out.append(f"| {row['sleepers']} | {inf_ms:.2f} | {row['wave_s'] * 1e3:.2f} | "
                   f"{row['sweep_s'] * 1e3:.2f} | {t['infinite_s'] / row['wave_s']:.2f}× | "
                   f"{row['sweep_s'] / t['infinite_s']:.1f}× | "
                   f"{row['wave_vs_infinite']:.1e} | {row['sweep_vs_wave']:.1e} |")
    top = t["decay_at_max"]
    trip = 2 * (SLEEPERS[0] - 1) / 2 * 0.595
    out += ["", f"Bare infinite track, same grid: {t['infinite_bare_s'] * 1e3:.2f} ms.", "",
            f"The difference truncated vs infinite at N = {SLEEPERS[0]} is the truncation itself "
            f"(at {F_MAX:g} Hz the least-decaying Bloch wave decays {top:.3f} dB/m, so the "
            f"{trip:.0f} m round trip to the ends costs only {top * trip:.0f} dB), not an error of "
            "either engine.", ""]

    band, zoom = r["band"], r["zoom"]
    out += ["## Ripple of the truncated bare track", "",
            "Point receptance at the centre mid-bay of `problems/paper-d595-bare-infinite.toml` "
            "against the same track cut to N sleepers (N = 200 is "
            "`problems/paper-d595-bare.toml`). rt is the least-decaying Bloch wave's amplitude "
            "after the round trip force -> end -> force (2 x 59.2 m at N = 200).", "",
            "| band | N | max rel. difference | max ripple (dB) | least-decaying decay (dB/m) "
            "| rt |",
            "|---|---|---|---|---|---|"]
    for part, lo, hi in ((zoom, 970.0, 982.5), (band, 1000.0, 1200.0), (band, 1200.0, 1500.0),
                         (band, 1500.0, 2000.0)):
        f = part["frequency"]
        sel = (f >= lo) & (f <= hi)
        decay = part["decay"][sel]
        for n in sorted(part["finite"]):
            rt = part["finite"][n]["round_trip"][sel]
            out.append(f"| {lo:g}-{hi:g} Hz | {n} | {_band_max(part, n, lo, hi):.1e} | "
                       f"{_ripple_db(part, n, lo, hi):.3g} | {decay.min():.3f}-"
                       f"{decay.max():.3f} | {rt.min():.1e}-{rt.max():.1e} |")
    dfs, mags = r["near_f_pp"]
    n0 = SLEEPERS[0]
    end = band["frequency"] == band["frequency"].max()
    decay_end = float(band["decay"][end][0])
    path = band["finite"][n0]["path_m"]
    upper = band["frequency"] >= 1500.0
    reflected = float(np.median(band["finite"][n0]["rel"][upper]
                                / band["finite"][n0]["round_trip"][upper]))
    below = (zoom["frequency"] >= 970.0) & (zoom["frequency"] <= 982.5)
    out += ["", f"Above the PPR (1-2 kHz) the ripple at N = {n0} is small, at most "
            f"{_ripple_db(band, n0, 1000.0, 2000.0):.3f} dB: the wave does come back at "
            f"{-decay_end * path:.0f} dB (2 kHz, {decay_end:.3f} dB/m over {path:.0f} m), but "
            f"the two ends of the truncated track together return only about "
            f"{100 * reflected:.0f} % of it (median |α_N − α_∞| / (|α_∞| rt) over 1.5-2 kHz). "
            f"The large ripple is just *below* the PPR, 970-982.5 Hz, where the least-decaying "
            f"wave decays only {zoom['decay'][below].min():.3f}-{zoom['decay'][below].max():.3f}"
            " dB/m.", "",
            f"The bare infinite track on this undamped rail (loss factor 0) is singular at the "
            f"pinned-pinned frequency f_pp = {r['f_pp']:.3f} Hz: |α| = "
            + ", ".join(f"{m:.2e} m/N at {df:+.0e} Hz" for df, m in zip(dfs, mags, strict=True))
            + " from f_pp (∝ |f − f_pp|^(−1/2)). The peak found on a 1 Hz grid "
            f"(`railtune.ppr_frequency`) is {r['ppr_infinite_1hz']:g} Hz for the infinite "
            f"track and {r['ppr_200_1hz']:g} Hz for N = 200; the height depends on how close a "
            "line falls to f_pp. The EN 15461 decay rate of the 1000 Hz band (which holds f_pp) "
            "depends on the line spacing for the same reason: "
            + ", ".join(f"{dr:.3f} dB/m at {step:g} Hz lines ({lines})"
                        for step, lines, dr, _ in grid_rows)
            + "; with a rail loss factor of 0.01: "
            + ", ".join(f"{lossy:.4f}" for *_, lossy in grid_rows) + " dB/m.", "",
            "![ripple](infinite_ripple.png)", ""]

    out += ["## Bloch decay and the EN 15461 decay rate", "",
            "Decay of both Bloch waves of the bay (`bloch_waves`) and the EN "
            "15461 decay rate of the infinite track from its transfer receptances "
            "(`railtune.decay_rate`, the 1500 log lines of `problems/paper-d595-decay-rate.toml`,"
            " force at mid-bay). The EN 15461 value weights the near field, where the second "
            "wave adds decay, so it mostly lies above the least-decaying wave's decay at the band "
            "centre; it is a band average, so it lies below it where the decay changes steeply "
            "inside the band (200-315 Hz) and in the bare track's 1000 Hz band, whose "
            "average is dominated by the singular PPR.", "",
            "| band (Hz) | EN 15461, damped (dB/m) | Bloch 1 / 2, damped | EN 15461, bare "
            "(dB/m) | Bloch 1 / 2, bare |",
            "|---|---|---|---|---|"]
    dam, bare = b["damped"], b["bare"]
    for i, band_hz in enumerate(dam["tdr"].band):
        out.append(f"| {band_hz:g} | {dam['tdr'].decay_rate[i]:.3f} | "
                   f"{dam['bloch_at_bands'][i, 0]:.3f} / {dam['bloch_at_bands'][i, 1]:.1f} | "
                   f"{bare['tdr'].decay_rate[i]:.3f} | {bare['bloch_at_bands'][i, 0]:.3f} / "
                   f"{bare['bloch_at_bands'][i, 1]:.1f} |")
    out += ["", f"(Bloch values at the band centres; the bare 1000 Hz band centre lies "
            f"{1000.0 - r['f_pp']:.1f} Hz above f_pp.)", "", "![Bloch decay](infinite_bloch.png)",
            ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark, write the report and the plots; return the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    parser.add_argument("--out-dir", help="where infinite.md and the plots go (default "
                        "benchmarks/results; --quick: a temporary directory)")
    parser.add_argument("--count", type=int, default=951, help="frequency lines of the cost case")
    parser.add_argument("--repeat", type=int, default=5, help="best of this many runs")
    args = parser.parse_args(argv)
    sizes = {"ripple": (2001, 801), "bloch": (1200, None), "steps": (1.0, 0.1, 0.01)}
    if args.quick:
        args.count, args.repeat = 41, 1
        sizes = {"ripple": (201, 81), "bloch": (120, 200), "steps": (1.0,)}
    out_dir = output_dir(args.out_dir, args.quick)
    t = timing(args.count, args.repeat)
    r = ripple(*sizes["ripple"])
    grid_rows = tdr_grid_dependence(sizes["steps"])
    b = bloch(*sizes["bloch"])
    text = report(t, r, b, grid_rows)
    (out_dir / "infinite.md").write_text(text)
    plot_ripple(r, out_dir / "infinite_ripple.png")
    plot_bloch(b, out_dir / "infinite_bloch.png")
    print(text)
    print(f"wrote {out_dir / 'infinite.md'}")
    return {"timing": t, "ripple": r, "bloch": b, "tdr_grid": grid_rows}


if __name__ == "__main__":
    main()
