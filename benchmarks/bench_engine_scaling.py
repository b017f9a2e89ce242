"""Engine scaling: railtune's receptance against the dense eq-(35) solve and the O(N) sweep.

Case: the paper's 595 mm track with its damper (``problems/paper-d595-damped.toml``),
point receptance at the centre mid-bay, frequency lines linear over 100-2000 Hz.
Three ways to the same numbers, timed in one process on one machine:

- **wave engine** (``track.receptance(f, x0, [x0])``, railtune's default): reflection
  sweeps near the force, the periodic far part of each side composed by Redheffer star
  powers, O(log N) per frequency line;
- **O(N) sweep** (``railtune.engine.wave.wave_receptance`` without ``cell``): the same wave
  recursion over every spring;
- **dense eq (35)** (``method="dense"``): the paper's (2N-1)^2 solve per line, O(N^3).

Part 1 varies the number of sleepers N at a fixed grid; part 2 varies the number of
frequency lines at N = 200.  The dense solve is run on an evenly spaced subset of the
lines whenever the whole grid would exceed the time budget per point (``--dense-budget``,
for ``--dense-repeat`` runs, the best kept), and its time is scaled to the whole grid
(it costs the same per line: one LAPACK solve each); the report says where.  Where
even one line would take longer than ``--dense-max-line`` seconds, the dense solve is
skipped.

Run:  python -m benchmarks.bench_engine_scaling [--quick] [--out-dir benchmarks/results]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from pathlib import Path

import numpy as np

import railtune
from benchmarks.common import best_time as _best
from benchmarks.common import machine as _machine
from benchmarks.common import output_dir
from railtune.engine.wave import wave_receptance

ROOT = Path(__file__).resolve().parent.parent
PROBLEM = ROOT / "problems" / "paper-d595-damped.toml"
SLEEPERS = (50, 100, 200, 400, 800, 1000, 2000)
COUNTS = (100, 300, 1000, 3000, 10000)
F_MIN, F_MAX = 100.0, 2000.0  # Hz


def case_track(sleepers: int) -> railtune.Track:
    """Return the paper's damped 595 mm track with ``sleepers`` supports."""
    return dataclasses.replace(railtune.load_problem(PROBLEM).track, sleepers=sleepers)


def wave(track, f: np.ndarray) -> np.ndarray:
    """Point receptance (m/N) at the centre mid-bay by the wave engine, O(log N)."""
    x0 = track.centre_mid_bay
    return track.receptance(f, x0, [x0])


def sweep(track, f: np.ndarray) -> np.ndarray:
    """Point receptance (m/N) by the plain wave sweep over every spring, O(N)."""
    x0 = track.centre_mid_bay
    cols = wave_receptance(track.rail.free_waves(f), *track.springs(f), x0, np.array([x0]))
    return np.stack(cols, axis=-1)


def dense(track, f: np.ndarray) -> np.ndarray:
    """Point receptance (m/N) by the paper's dense solve of eq (35), O(N^3) per line."""
    x0 = track.centre_mid_bay
    return track.receptance(f, x0, [x0], method="dense")


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.abs(b)))


def _dense_point(track, f: np.ndarray, budget: float, max_line: float,
                 repeat: int = 2) -> dict:
    """Time the dense solve (best of ``repeat``) on as many lines of ``f`` as fit in ``budget`` s.

    Returns ``lines`` (used), ``seconds`` (for those lines), ``per_line`` (s) and
    ``values`` (on ``index``); ``skipped`` when one line exceeds ``max_line``.
    """
    mid = np.array([f[f.size // 2]])
    probe, _ = _best(lambda: dense(track, mid), 1)
    if probe > max_line:
        return {"skipped": True, "per_line": probe, "lines": 1}
    lines = int(np.clip(budget // (probe * repeat), 1, f.size))
    index = np.unique(np.round(np.linspace(0, f.size - 1, lines)).astype(int))
    seconds, values = _best(lambda: dense(track, f[index]), repeat)
    return {"skipped": False, "lines": index.size, "index": index, "seconds": seconds,
            "per_line": seconds / index.size, "values": values}


def scaling_in_sleepers(sleepers=SLEEPERS, count: int = 951, repeat: int = 3,
                        budget: float = 20.0, max_line: float = 60.0,
                        dense_repeat: int = 2) -> list[dict]:
    """Time the three methods for each N on ``count`` lines; return one row per N."""
    f = np.linspace(F_MIN, F_MAX, count)
    rows = []
    for n in sleepers:
        track = case_track(n)
        t_wave, a = _best(lambda track=track: wave(track, f), repeat)
        t_sweep, b = _best(lambda track=track: sweep(track, f), repeat)
        d = _dense_point(track, f, budget, max_line, dense_repeat)
        row = {"sleepers": n, "count": count, "wave_s": t_wave, "sweep_s": t_sweep,
               "sweep_diff": _rel(a, b), "dense_lines": d["lines"],
               "dense_skipped": d["skipped"], "dense_per_line_s": d["per_line"],
               "dense_s": d["per_line"] * count}
        if not d["skipped"]:
            row["dense_diff"] = _rel(a[d["index"]], d["values"])
        rows.append(row)
        print(f"N = {n}: wave {t_wave * 1e3:.2f} ms, sweep {t_sweep * 1e3:.2f} ms, dense "
              f"{row['dense_s']:.3g} s ({d['lines']} of {count} lines"
              f"{', skipped' if d['skipped'] else ''})", flush=True)
    return rows


def scaling_in_lines(sleepers: int = 200, counts=COUNTS, repeat: int = 3,
                     budget: float = 20.0, dense_repeat: int = 2) -> list[dict]:
    """Time the three methods against the number of lines at ``sleepers``; one row per count.

    The dense solve (best of ``dense_repeat``) is run on the whole grid while its
    repeats fit in ``budget`` seconds (estimated from a probe of 10 lines); otherwise
    its time is extrapolated from the per-line cost of the largest grid it was run on.
    """
    track = case_track(sleepers)
    probe_f = np.linspace(F_MIN, F_MAX, 10)
    probe, _ = _best(lambda: dense(track, probe_f), 1)
    per_line = probe / probe_f.size
    rows = []
    for count in counts:
        f = np.linspace(F_MIN, F_MAX, count)
        t_wave, a = _best(lambda f=f: wave(track, f), repeat)
        t_sweep, _ = _best(lambda f=f: sweep(track, f), repeat)
        row = {"count": count, "sleepers": sleepers, "wave_s": t_wave, "sweep_s": t_sweep}
        if per_line * count * dense_repeat <= budget:
            seconds, values = _best(lambda f=f: dense(track, f), dense_repeat)
            per_line = seconds / count
            row.update(dense_s=seconds, dense_measured=True, dense_diff=_rel(a, values))
        else:
            row.update(dense_s=per_line * count, dense_measured=False)
        rows.append(row)
        print(f"{count} lines: wave {t_wave * 1e3:.2f} ms, sweep {t_sweep * 1e3:.2f} ms, dense "
              f"{row['dense_s']:.3g} s{'' if row['dense_measured'] else ' (extrapolated)'}",
              flush=True)
    return rows


def _slope(x, y) -> float:
    """Least-squares slope of log y against log x."""
    return float(np.polyfit(np.log(np.asarray(x, float)), np.log(np.asarray(y, float)), 1)[0])


def plot(n_rows: list[dict], f_rows: list[dict], path: Path) -> None:
    """Write the log-log plot: cost per frequency line against N, and against line count."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4.6), layout="constrained")
    n = np.array([r["sleepers"] for r in n_rows], float)
    count = n_rows[0]["count"]
    per = {key: np.array([r[f"{key}_s"] for r in n_rows]) / count
           for key in ("wave", "sweep", "dense")}
    measured = np.array([not r["dense_skipped"] for r in n_rows])
    left.loglog(n, per["wave"], "o-", label="wave engine, star powers (railtune)")
    left.loglog(n, per["sweep"], "s-", label="wave sweep over every spring, O(N)")
    left.loglog(n[measured], per["dense"][measured], "^-", label="dense eq (35), O(N^3)")
    last = np.flatnonzero(measured)[-1] if measured.any() else None
    refs = [(1, n.size - 1, per["sweep"], ":")]
    if last is not None:
        refs.append((3, last, per["dense"], "--"))
    for power, at, values, style in refs:  # reference slopes through the largest N measured
        left.loglog(n, values[at] * (n / n[at]) ** power, style, color="grey", lw=0.8,
                    label=f"∝ N^{power}")
    left.set_xlabel("Sleepers N")
    left.set_ylabel("Time per frequency line (s)")
    left.set_title(f"Cost against N ({count} lines {F_MIN:g}-{F_MAX:g} Hz)")
    left.grid(True, which="both", alpha=0.3)
    left.legend(fontsize=8)

    lines = np.array([r["count"] for r in f_rows], float)
    right.loglog(lines, [r["wave_s"] for r in f_rows], "o-", label="wave engine (railtune)")
    right.loglog(lines, [r["sweep_s"] for r in f_rows], "s-", label="O(N) sweep")
    dense_s = np.array([r["dense_s"] for r in f_rows])
    meas = np.array([r["dense_measured"] for r in f_rows])
    right.loglog(lines[meas], dense_s[meas], "^-", color="tab:green", label="dense eq (35)")
    if (~meas).any():
        right.loglog(lines[~meas], dense_s[~meas], "^", mfc="none", color="tab:green",
                     label="dense eq (35), extrapolated")
    right.set_xlabel("Frequency lines")
    right.set_ylabel("Wall time (s)")
    right.set_title(f"Cost against line count (N = {f_rows[0]['sleepers']})")
    right.grid(True, which="both", alpha=0.3)
    right.legend(fontsize=8)
    fig.savefig(path, dpi=120)
    plt.close(fig)


def report(n_rows: list[dict], f_rows: list[dict], settings: dict) -> str:
    """Return the Markdown report."""
    count = n_rows[0]["count"]
    out = ["# Engine scaling", "",
           f"Machine: {_machine(libraries=False)}.", "",
           "Case: `problems/paper-d595-damped.toml` (595 mm, the paper's damper), point "
           f"receptance at the centre mid-bay, linear lines {F_MIN:g}-{F_MAX:g} Hz. Wave "
           f"engine and O(N) sweep: best of {settings['repeat']} runs; dense eq (35): best of "
           f"{settings['dense_repeat']} (numpy's LAPACK may use both cores). Times include the "
           f"free-rail waves and spring stiffnesses each method needs. 1-minute load average "
           f"at start / end: {settings['load'][0]:.2f} / {settings['load'][1]:.2f} (this process "
           f"alone is about 1; more means other work shared the 2 cores and the times, the "
           f"dense ones most, are inflated).", "",
           f"## Cost against the number of sleepers N ({count} lines)", "",
           f"The dense solve runs on an evenly spaced subset of the {count} lines when the "
           f"whole grid (times its repeats) would take more than {settings['budget']:g} s; its "
           f"time is then the "
           f"measured time per line times {count} (one LAPACK solve per line, so the cost is "
           f"linear in the lines). Max relative differences are against the wave engine.", "",
           "| N | wave engine (ms) | O(N) sweep (ms) | dense eq (35) (s) | dense lines run | "
           "dense / wave | sweep / wave | wave vs dense | wave vs sweep |",
           "|---|---|---|---|---|---|---|---|---|"]
    for r in n_rows:
        if r["dense_skipped"]:
            dense_cells = (f"skipped (1 line {r['dense_per_line_s']:.0f} s)", "0", "", "")
        else:
            scaled = "" if r["dense_lines"] == count else " (scaled)"
            dense_cells = (f"{r['dense_s']:.3g}{scaled}", f"{r['dense_lines']}",
                           f"{r['dense_s'] / r['wave_s']:.0f}×", f"{r['dense_diff']:.1e}")
        out.append(f"| {r['sleepers']} | {r['wave_s'] * 1e3:.2f} | {r['sweep_s'] * 1e3:.2f} | "
                   f"{dense_cells[0]} | {dense_cells[1]} | {dense_cells[2]} | "
                   f"{r['sweep_s'] / r['wave_s']:.1f}× | {dense_cells[3]} | "
                   f"{r['sweep_diff']:.1e} |")
    n = [r["sleepers"] for r in n_rows]
    wave_s = [r["wave_s"] for r in n_rows]
    sweep_s = [r["sweep_s"] for r in n_rows]
    dense_ok = [r for r in n_rows if not r["dense_skipped"] and r["sleepers"] >= 200]
    out += ["", f"Fitted exponents (time ∝ N^p, over all N): wave engine p = "
            f"{_slope(n, wave_s):.2f}, O(N) sweep p = {_slope(n, sweep_s):.2f}"]
    if len(dense_ok) >= 2:
        p_dense = _slope([r["sleepers"] for r in dense_ok], [r["dense_s"] for r in dense_ok])
        out[-1] += f", dense eq (35) p = {p_dense:.2f} (N ≥ 200)"
    out[-1] += (f". Wave engine at N = {n[-1]} costs {wave_s[-1] / wave_s[0]:.2f}× its "
                f"N = {n[0]} time; the O(N) sweep {sweep_s[-1] / sweep_s[0]:.1f}×.")
    out += ["", f"## Cost against the number of frequency lines (N = {f_rows[0]['sleepers']})",
            "", "| lines | wave engine (ms) | O(N) sweep (ms) | dense eq (35) (s) | "
            "dense / wave | sweep / wave | wave per line (µs) | wave vs dense |",
            "|---|---|---|---|---|---|---|---|"]
    for r in f_rows:
        flag = "" if r["dense_measured"] else " (extrapolated)"
        diff = f"{r['dense_diff']:.1e}" if r["dense_measured"] else ""
        out.append(f"| {r['count']} | {r['wave_s'] * 1e3:.2f} | {r['sweep_s'] * 1e3:.2f} | "
                   f"{r['dense_s']:.3g}{flag} | {r['dense_s'] / r['wave_s']:.0f}× | "
                   f"{r['sweep_s'] / r['wave_s']:.1f}× | "
                   f"{r['wave_s'] / r['count'] * 1e6:.2f} | {diff} |")
    lines = [r["count"] for r in f_rows]
    out += ["", f"Fitted exponents (time ∝ lines^p): wave engine p = "
            f"{_slope(lines, [r['wave_s'] for r in f_rows]):.2f}, O(N) sweep p = "
            f"{_slope(lines, [r['sweep_s'] for r in f_rows]):.2f}. The dense solve is "
            f"extrapolated (measured time per line × lines) where the whole grid would take "
            f"more than {settings['budget']:g} s.", "",
            "Plot: [engine_scaling.png](engine_scaling.png).", ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> dict:
    """Run the benchmark, write the report and the plot; return the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    parser.add_argument("--out-dir", help="where engine_scaling.md and engine_scaling.png go "
                        "(default benchmarks/results; --quick: a temporary directory)")
    parser.add_argument("--sleepers", type=int, nargs="+", default=list(SLEEPERS))
    parser.add_argument("--counts", type=int, nargs="+", default=list(COUNTS),
                        help="frequency line counts for part 2")
    parser.add_argument("--count", type=int, default=951, help="frequency lines for part 1")
    parser.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    parser.add_argument("--dense-repeat", type=int, default=2,
                        help="best of this many dense runs (each on the same lines)")
    parser.add_argument("--dense-budget", type=float, default=25.0,
                        help="seconds of dense solving per point before subsetting lines")
    parser.add_argument("--dense-max-line", type=float, default=60.0,
                        help="skip the dense solve where one line takes longer (s)")
    args = parser.parse_args(argv)
    if args.quick:
        args.sleepers, args.counts, args.count = [30, 60], [20, 50], 21
        args.repeat, args.dense_budget, args.dense_repeat = 1, 1.0, 1
    out_dir = output_dir(args.out_dir, args.quick)
    load = os.getloadavg()[0]
    n_rows = scaling_in_sleepers(args.sleepers, args.count, args.repeat, args.dense_budget,
                                 args.dense_max_line, args.dense_repeat)
    f_rows = scaling_in_lines(200 if not args.quick else args.sleepers[0], args.counts,
                              args.repeat, args.dense_budget, args.dense_repeat)
    text = report(n_rows, f_rows, {"repeat": args.repeat, "budget": args.dense_budget,
                                   "dense_repeat": args.dense_repeat,
                                   "load": (load, os.getloadavg()[0])})
    (out_dir / "engine_scaling.md").write_text(text)
    plot(n_rows, f_rows, out_dir / "engine_scaling.png")
    print(text)
    print(f"wrote {out_dir / 'engine_scaling.md'}")
    return {"sleepers": n_rows, "lines": f_rows}


if __name__ == "__main__":
    main()
