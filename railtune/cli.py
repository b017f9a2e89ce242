"""The ``railtune`` command line.

Bad input never shows a traceback: any :class:`~railtune.core.errors.RailtuneError`
(including problem-file errors, which name the file, section and key) is printed
on one line to standard error and the exit status is 2.  A solve that does not
converge prints a warning line on standard error and exits 1; its result file is
still written and says so.  Outputs are written only after everything has been
computed, each atomically, with the permissions the umask gives any new file.

Commands that write a plot select matplotlib's file-only "Agg" backend once, at
start-up; the library itself never touches the backend.

Each command imports what it needs when it runs: ``--help`` loads no numpy, the
analysis commands no CasADi or cvxpy, and only ``--plot`` loads matplotlib.
Before numpy loads, the BLAS libraries (numpy's OpenBLAS, CasADi's OpenBLAS and
OpenMP) are held to one thread each unless the user set
:data:`BLAS_THREAD_VARIABLES`: railtune's matrices are small, so further threads
only spin: on the paper's peak problem one thread took 5-20 % less CPU time
per solve, alone, two at once or in a batch, and was never measurably slower
(``python -m benchmarks.bench_startup --threads``).  ``railtune batch`` workers
inherit the setting.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import warnings
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from railtune import __version__
from railtune.core.errors import ConvergenceWarning, RailtuneError
from railtune.core.files import save_figure_atomic
from railtune.optim.status import SUCCEEDED

if TYPE_CHECKING:
    from railtune.analysis.noise.result import NoiseResult
    from railtune.problem import Problem

__all__ = ["BLAS_THREAD_VARIABLES", "main"]

EXIT_NOT_SOLVED = 1
EXIT_BAD_INPUT = 2

BLAS_THREAD_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")
"""Thread counts of OpenBLAS, OpenMP and MKL, set to 1 by :func:`main` where unset."""


def _one_blas_thread() -> None:
    """Set every unset :data:`BLAS_THREAD_VARIABLES` to 1, if numpy is not loaded yet.

    The libraries read them once, when they load; in a process that has
    loaded numpy already (``main`` called from Python) the caller's set-up
    stands and the environment is left alone.
    """
    if "numpy" in sys.modules:
        return
    for name in BLAS_THREAD_VARIABLES:
        os.environ.setdefault(name, "1")


def _command(sub, name: str, *, summary: str, description: str, out: tuple[str, str],
             plot: tuple[str, str]) -> argparse.ArgumentParser:
    """Add a subcommand that reads a problem file and writes a table and a plot."""
    cmd = sub.add_parser(name, help=summary, description=description)
    cmd.add_argument("problem", metavar="FILE.toml", help="problem file")
    cmd.add_argument("--out", metavar=out[0], help=out[1])
    cmd.add_argument("--plot", metavar=plot[0], help=plot[1])
    return cmd


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="railtune",
        description=(
            "Receptance, decay rate and rolling noise of a discretely supported rail with rail "
            "dampers (Timoshenko rail on pad-sleeper-ballast supports, a one-mass, two-mass, "
            "three-mass or parallel damper at every mid-bay), and tuning of the damper. Each "
            "command reads a TOML problem file; see README.md for the format."
        ),
    )
    parser.add_argument("--version", action="version", version=f"railtune {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    rec = _command(
        sub, "receptance",
        summary="receptance (m/N) of the problem's track at its response points",
        description=(
            "Compute the receptance alpha(x, x0, f) in m/N of the problem's track for a unit "
            "force at [excitation] force_at and the response points [excitation] response_at, "
            "on the [frequencies] grid. Prints a summary with the pinned-pinned resonance (PPR)."
        ),
        out=("r.csv", "write a CSV table: frequency_hz,x_m,receptance_re,receptance_im,"
                      "magnitude_db (one row per frequency and response point; dB re 1 m/N)"),
        plot=("r.png", "write a plot of magnitude in dB re 1 m/N against log frequency; with "
                       "a damper the bare track is overlaid and the damper's natural "
                       "frequencies are marked; the PPR is marked"),
    )
    rec.add_argument(
        "--method", choices=("wave", "dense"), default="wave",
        help="solver: 'wave' (default) is railtune's wave engine, O(log N) per frequency; "
             "'dense' is the paper's dense solve of eq (35), O(N^3) per frequency, for checking",
    )
    tdr = _command(
        sub, "decay-rate",
        summary="EN 15461 track decay rate (dB/m) per one-third-octave band",
        description=(
            "Compute the track decay rate per EN 15461 from transfer receptances at the 29 "
            "standard positions 0 ... 66 sleeper spacings from [excitation] force_at, with "
            "band energies over the problem's frequency lines in each one-third-octave band; "
            "the EN ISO 3095 vertical lower limit (as transcribed in the phonometry project) "
            "is listed for comparison. The track needs 66 spacings beyond the force."
        ),
        out=("tdr.csv", "write a CSV table: band_hz,decay_rate_db_per_m,"
                        "iso3095_vertical_limit_db_per_m (limit empty where EN ISO 3095 gives "
                        "none), with a damper decay_rate_bare_db_per_m, and with --measured "
                        "measured_bare_db_per_m,hybrid_db_per_m"),
        plot=("tdr.png", "write a plot of decay rate per band with the EN ISO 3095 limit; the "
                         "bare track is overlaid when the problem has a damper"),
    )
    tdr.add_argument(
        "--measured", metavar="tdr.csv",
        help="a site's measured bare-track decay rate (CSV band_hz,decay_rate_db_per_m): also "
             "report the hybrid prediction, measured + (model with damper - model bare), per "
             "band, next to the fully modelled one")
    _command(
        sub, "noise",
        summary="rolling noise radiated by the rail: L_WA in dB(A), bare and with the damper",
        description=(
            "Compute the sound power the rail radiates in rolling noise, per one-third-octave "
            "band and A-weighted in total (L_WA, dB(A) re 1 pW), at each [noise] speed: "
            "roughness (EN ISO 3095 limit or a CSV spectrum) through the contact filter, the "
            "rail's vibration at [excitation] force_at from its receptance with the wheel "
            "mass and contact spring, radiated over the EN 15461 decay length. Prints L_WA "
            "of the bare track, with the damper, the change Delta L_A and, with [noise] "
            "rail_share, the change of the total rolling noise (negative: quieter)."
        ),
        out=("noise.csv", "write a CSV table: speed_kmh,band_hz,wavelength_m,roughness_db,"
                          "contact_filter_db,rail_velocity_db,decay_rate_db_per_m,"
                          "radiation_ratio,sound_power_db,a_weighting_db and, with a damper, "
                          "sound_power_bare_db (one row per speed and band)"),
        plot=("noise.png", "write a plot of the A-weighted band spectra, bare and with the "
                           "damper, with the dB(A) totals in the legend"),
    )
    _command(
        sub, "solve",
        summary="tune the damper of a tuning problem (CasADi NLP, IPOPT, convex-relaxation start)",
        description=(
            "Tune the damper parameters given as ranges in [damper] for the [objective] "
            "(peak, band-average, band-level, decay-rate over a band, or noise), over the "
            "[[scenarios]], subject to [constraints], started as [solver] start says. Prints a "
            "summary in MN/m, kg and Hz: the tuned damper (a variable that ends on a bound is "
            "marked), every metric of the bare track, the [reference_damper] if given, the "
            "start and the tuned design side by side, and per one-third-octave band the "
            "insertion gain and the decay rate against the EN ISO 3095 limit. The status is "
            "'optimal' only for a converged, feasible solve."
        ),
        out=("result.json", "write the result as JSON, SI units: problem, status, converged, "
                            "objective, damper, natural_frequencies_hz, start, metrics, solver, "
                            "at_bound, comparison (written also when the solve does not "
                            "converge; exit status 1 then)"),
        plot=("tuned.png", "write the report figure: one-third-octave band levels, decay rate "
                           "per band with the EN ISO 3095 limit, and the narrow-band receptance "
                           "with the PPR and the natural frequencies marked, for the bare track, "
                           "the reference, the start and the tuned design"),
    )
    _command(
        sub, "bloch",
        summary="Bloch waves of the periodic track: propagation constants and decay (dB/m)",
        description=(
            "Compute the two Bloch waves of the problem's periodic bay (sleeper, damper) on the "
            "[frequencies] grid: multiplier per bay, propagation constant (Np/m, rad/m) and "
            "decay in dB/m, least-decaying first; the plot overlays the EN 15461 decay rate of "
            "the track computed from transfer receptances (sleepers = \"infinite\" or long "
            "enough)."
        ),
        out=("bloch.csv", "write a CSV table: frequency_hz,wave,multiplier_re,multiplier_im,"
                          "attenuation_np_per_m,wavenumber_rad_per_m,decay_db_per_m"),
        plot=("bloch.png", "write a plot of the decay of both Bloch waves against frequency "
                           "with the EN 15461 band decay rates"),
    )
    cal = sub.add_parser(
        "calibrate", help="fit the track's [support] ranges to a [measurement]",
        description=(
            "Fit the [support] parameters given as ranges to the [measurement] (an EN 15461 "
            "decay rate per band and/or a point receptance at the force point) by weighted "
            "least squares on dB, as an IPOPT NLP with a multistart over the box. Prints each "
            "fitted value with its standard error and 95 % interval, the parameters the data "
            "cannot pin down, and the rms residual in dB."),
    )
    cal.add_argument("problem", metavar="FILE.toml", help="problem file with a [measurement]")
    cal.add_argument("--out", metavar="fitted.toml",
                     help="write the fitted problem file: the input with the fitted values in "
                          "place of the ranges and without [measurement] (railtune solve it "
                          "to tune the damper on the measured track)")
    cal.add_argument("--plot", metavar="fit.png",
                     help="write a plot of measured against fitted (decay rate per band with "
                          "the EN ISO 3095 limit; receptance)")
    cal.add_argument("--json", metavar="fit.json",
                     help="write the fit as JSON: parameters (value, standard_error, "
                          "interval_95, identifiable), correlation, rms_residual_db, solver")
    batch = sub.add_parser(
        "batch",
        help="solve many tuning problems (local process pool or a Dask cluster), resumably",
        description=(
            "Solve every tuning problem given (files, or folders of .toml files), optionally "
            "once per objective kind, and write one result JSON per run (the railtune solve "
            "schema plus a 'batch' record with the problem file's SHA-256), its figure "
            "<run>.png and DIR/summary.csv (every metric with the band it was evaluated over, "
            "at_bound). A failing run is recorded with its error and the others complete; a "
            "rerun skips runs whose result exists for an unchanged problem file. Ctrl-C stops "
            "at once, keeping every finished result (exit status 130); rerun to resume. Exit "
            "status 0 if every run succeeded, 1 otherwise."
        ),
    )
    batch.add_argument("problems", nargs="+", metavar="PROBLEMS",
                       help="problem files and folders of .toml problem files")
    batch.add_argument("--out", required=True, metavar="DIR",
                       help="output folder for the <run>.json and <run>.png files and "
                            "summary.csv (created)")
    batch.add_argument("--objectives", metavar="KINDS",
                       help="comma-separated objective kinds (peak,band-average,band-level,"
                            "decay-rate,noise): solve each problem once per kind, same band")
    batch.add_argument("--workers", type=int, metavar="N",
                       help="local worker processes (default: the number of cores)")
    batch.add_argument("--scheduler", metavar="tcp://host:port",
                       help="send the runs to this existing Dask distributed scheduler instead "
                            "of the local pool (needs the batch extra: pip install "
                            "\".[batch]\")")
    batch.add_argument("--force", action="store_true",
                       help="rerun runs whose result already exists")
    batch.add_argument("--no-figures", action="store_true",
                       help="do not draw DIR/<run>.png for each solved run (the solve --plot "
                            "figure, drawn by default for the report)")
    batch.add_argument("--report", action="store_true",
                       help="then write DIR/report.html, as railtune report DIR does")
    report = sub.add_parser(
        "report",
        help="one self-contained HTML page of a batch folder: summary, objectives, figures",
        description=(
            "Write one self-contained HTML page (inline style and script, figures embedded) "
            "for the output folder of railtune batch: the summary table (click a header to "
            "sort), the objectives compared across runs (each problem's tuned objective "
            "value per objective kind, with its band), and each run's design and figure."
        ),
    )
    report.add_argument("folder", metavar="DIR", help="the --out folder of a railtune batch")
    report.add_argument("--out", metavar="report.html",
                        help="the HTML file to write (default: DIR/report.html)")
    return parser


def _use_file_backend() -> None:
    """Select matplotlib's "Agg" backend: the command line writes images, shows none."""
    import matplotlib

    matplotlib.use("Agg")


def _write_outputs(lines: list[str], args: argparse.Namespace, **writers: Any) -> None:
    """Write each output the user asked for and add a "wrote PATH" line for it.

    ``writers`` maps an option (``out``, ``json``, ``plot``) to what writes it:
    a function of the path, or for ``plot`` a function returning the axes to save.
    """
    for option, write in writers.items():
        path = getattr(args, option, None)
        if not path:
            continue
        if option == "plot":
            _save_plot(write(), path)
        else:
            write(path)
        lines.append(f"wrote {path}")


def _save_plot(ax: Any, path: str | os.PathLike) -> None:
    """Save the figure of ``ax`` (axes, or an array of axes) to ``path`` atomically; release it."""
    import matplotlib.pyplot as plt

    figure = ax.figure if hasattr(ax, "figure") else ax.flat[0].figure
    try:
        save_figure_atomic(figure, path, dpi=120)
    finally:
        plt.close(figure)


def _batch(args: argparse.Namespace) -> str:
    from railtune.batch import run_batch

    if args.workers is not None and args.workers < 1:
        raise RailtuneError(f"--workers must be >= 1, got {args.workers}")
    kinds = [k.strip() for k in args.objectives.split(",")] if args.objectives else None
    report = run_batch(args.problems, args.out, objectives=kinds, workers=args.workers,
                       scheduler=args.scheduler, force=args.force,
                       figures=not args.no_figures)
    lines = [f"{len(report.records)} runs ({report.skipped} already done), "
             f"{report.failures} failed; results in {report.out_dir}/, summary in "
             f"{report.out_dir}/summary.csv"]
    for record in report.records:
        if record.get("status") not in SUCCEEDED:
            lines.append(f"  {record['batch']['key']}: {record.get('status')}: "
                         f"{record.get('error') or ''}")
    if args.report:
        from railtune.report import write_report

        lines.append(f"wrote {write_report(report.out_dir)}")
    args.exit_status = 0 if report.ok else EXIT_NOT_SOLVED
    return "\n".join(lines)


def _report(args: argparse.Namespace) -> str:
    from railtune.report import write_report

    return f"wrote {write_report(args.folder, args.out)}"


def _bloch(args: argparse.Namespace) -> str:
    import numpy as np

    from railtune.analysis.bloch import bloch_waves
    from railtune.analysis.compute import decay_rate

    problem = _load(args)
    waves = bloch_waves(problem.track, problem.frequency)
    try:
        decay = decay_rate(problem)
    except RailtuneError:
        decay = None  # a finite track too short for EN 15461: Bloch waves only
    lines = [f"{problem.name}: Bloch waves of the {problem.track.spacing:g} m bay, "
             f"{waves.frequency.size} frequencies"]
    for f in (250.0, 500.0, 1000.0, 2000.0):
        if waves.frequency[0] <= f <= waves.frequency[-1]:
            i = int(np.argmin(np.abs(waves.frequency - f)))
            lines.append(f"{waves.frequency[i]:g} Hz: decay {waves.decay_db_per_m[i, 0]:.3f} and "
                         f"{waves.decay_db_per_m[i, 1]:.3f} dB/m")
    _write_outputs(lines, args, out=waves.to_csv,
                   plot=lambda: waves.plot(decay=decay, title=problem.name))
    return "\n".join(lines)


def _solve(args: argparse.Namespace) -> str:
    from railtune.tuning.solve import solve
    from railtune.tuning.summary import solve_summary

    problem = _load(args)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)  # said below, on stderr
        result = solve(problem)
    assert problem.tuning is not None  # solve refuses a problem with nothing to tune
    lines = solve_summary(result, len(problem.tuning.scenarios))
    _write_outputs(lines, args, out=result.to_json, plot=lambda: result.plot(title=problem.name))
    if not result.converged:
        args.warning = (f"{problem.name}: the solve did not converge (IPOPT status "
                        f"{result.solver.ipopt_status}, status {result.status.value}); the "
                        f"result is IPOPT's last iterate")
        args.exit_status = EXIT_NOT_SOLVED
    return "\n".join(lines)


def _load(args: argparse.Namespace) -> Problem:
    """Load the problem file and print a warning line for each implausible damper.

    The warnings go to standard error at once, before the computation, which
    still runs.
    """
    from railtune.problemfile.builder import load_problem
    from railtune.problemfile.plausibility import damper_warnings

    problem = load_problem(args.problem)
    for text in damper_warnings(problem):
        print(f"railtune: warning: {text}", file=sys.stderr)
    return problem


def _damper_lines(problem: Problem) -> list[str]:
    """Return what the analysis commands print of the damper they use.

    On a tuning file the damper's free parameters are set to their ``initial``
    values or the midpoints of their ranges; the lines say which.
    """
    from railtune.model.dampers import Damper
    from railtune.problemfile.plausibility import natural_frequencies
    from railtune.tuning.summary import damper_line, parameter_text

    damper = problem.track.damper
    if not isinstance(damper, Damper):  # none (a problem file's damper is a Damper)
        return []
    lines = [f"damper: {damper_line(damper)}; natural frequencies (blocked rail) "
             + ", ".join(f"{f:.1f} Hz" for f in natural_frequencies(damper))]
    if problem.tuning is not None:
        used = [f"{parameter_text(damper, v.name)} ("
                + ("its initial value" if v.initial is not None else "the midpoint of its range")
                + ")" for v in problem.tuning.variables]
        lines.append(f"a tuning file: this analysis uses {', '.join(used)}; railtune solve "
                     f"tunes them")
    return lines


def _receptance(args: argparse.Namespace) -> str:
    import numpy as np

    from railtune.analysis.compute import ppr_frequency, receptance
    from railtune.model.dampers import Damper
    from railtune.problemfile.plausibility import natural_frequencies

    problem = _load(args)
    result = receptance(problem, method=args.method)
    track = problem.track
    ppr = ppr_frequency(track)
    bare = receptance(problem.track.bare(), frequency=problem.frequency, force_x=problem.force_x,
                      response_x=problem.response_x, method=args.method)
    lines = [
        f"{problem.name}: {problem.frequency.size} frequencies "
        f"{problem.frequency[0]:g}-{problem.frequency[-1]:g} Hz, force at x0 = "
        f"{problem.force_x:.4f} m, {result.x.size} response point(s)",
        f"bare-track pinned-pinned resonance (PPR): {ppr:.0f} Hz",
        *_damper_lines(problem),
    ]
    db, db_bare = result.magnitude_db(), bare.magnitude_db()
    for j, x in enumerate(result.x):
        i = int(np.argmax(db[:, j]))
        text = (f"x = {x:.4f} m: max {db[i, j]:.1f} dB re 1 m/N at {result.frequency[i]:g} Hz")
        if track.damper is not None:
            k = int(np.argmin(np.abs(result.frequency - ppr)))
            text += (f"; at {result.frequency[k]:g} Hz {db[k, j]:.1f} dB with damper, "
                     f"{db_bare[k, j]:.1f} dB bare")
        lines.append(text)
    def plot():
        natural = (natural_frequencies(track.damper) if isinstance(track.damper, Damper)
                   else None)
        return result.plot(bare=bare if track.damper is not None else None, ppr_hz=ppr,
                           natural_hz=natural, title=problem.name)

    _write_outputs(lines, args, out=result.to_csv, plot=plot)
    return "\n".join(lines)


def _decay_rate(args: argparse.Namespace) -> str:
    import numpy as np

    from railtune.analysis.compute import decay_rate
    from railtune.problemfile.errors import in_file

    problem = _load(args)
    measured = None
    if args.measured:  # read first: a bad file is refused before any computing
        from railtune.calibration.measurements import read_decay_rate

        measured = read_decay_rate(args.measured)
    with in_file(problem.source):
        result = decay_rate(problem)
    bare = None
    if problem.track.damper is not None:
        bare = decay_rate(problem.track.bare(), frequency=problem.frequency,
                          force_x=problem.force_x)
    hybrid = None
    if measured is not None:
        from railtune.calibration.hybrid import hybrid_decay_rate

        hybrid = hybrid_decay_rate(measured, result, bare)
    columns = {}
    if hybrid is not None:
        columns = {"measured_bare_db_per_m": dict(zip(hybrid.band.tolist(),
                                                      hybrid.measured.tolist(), strict=True)),
                   "hybrid_db_per_m": dict(zip(hybrid.band.tolist(), hybrid.hybrid.tolist(),
                                               strict=True))}
    lines = [f"{problem.name}: track decay rate, force at x0 = {problem.force_x:.4f} m",
             "band_hz  decay_rate_db_per_m  iso3095_limit" + ("  bare" if bare else "")
             + ("  measured_bare  hybrid" if hybrid is not None else "")]
    for i, band in enumerate(result.band):
        lim = result.iso3095_limit[i]
        row = f"{band:7g}  {result.decay_rate[i]:19.3f}  {'' if np.isnan(lim) else lim:>13}"
        if bare is not None:
            row += f"  {bare.decay_rate[i]:.3f}"
        for values in columns.values():
            row += f"  {values[float(band)]:13.3f}" if float(band) in values else f"  {'':>13}"
        lines.append(row)
    if hybrid is not None:
        lines.append(f"hybrid = measured bare ({args.measured}) + (model with damper - model "
                     f"bare), per band")
    _write_outputs(lines, args, out=lambda path: result.to_csv(path, bare=bare, columns=columns),
                   plot=lambda: result.plot(bare=bare, title=problem.name))
    return "\n".join(lines)


def _noise(args: argparse.Namespace) -> str:
    from railtune.analysis.noise.model import rolling_noise
    from railtune.problemfile.errors import in_file

    problem = _load(args)
    with in_file(problem.source):  # refuses a problem without [noise], saying what to add
        result = rolling_noise(problem)
    spec = problem.noise
    assert spec is not None
    if result.sources == ("rail",):
        lines = [f"{problem.name}: rolling noise of the rail, bands {result.band[0]:g}-"
                 f"{result.band[-1]:g} Hz, roughness {spec.roughness.name}, contact at x0 = "
                 f"{problem.force_x:.4f} m"]
        lines += _rail_noise_lines(result, spec.rail_share)
    else:
        lines = [f"{problem.name}: rolling noise of the {', '.join(result.sources)}, bands "
                 f"{result.band[0]:g}-{result.band[-1]:g} Hz, roughness {spec.roughness.name}, "
                 f"contact at x0 = {problem.force_x:.4f} m"]
        lines += _source_noise_lines(result)
    _write_outputs(lines, args, out=result.to_csv, plot=lambda: result.plot(title=problem.name))
    return "\n".join(lines)


def _rail_noise_lines(result: NoiseResult, rail_share: float | None) -> list[str]:
    """Return one line per speed: the rail's L_WA bare, damped and the change."""
    lines = []
    bare, delta = result.level_a_bare, result.delta_a  # both None without a damper
    for s, speed in enumerate(result.speeds):
        if bare is None or delta is None:
            lines.append(f"{speed:g} km/h: L_WA {result.level_a[s]:.1f} dB(A)")
            continue
        text = (f"{speed:g} km/h: L_WA bare {bare[s]:.1f} dB(A), with damper "
                f"{result.level_a[s]:.1f} dB(A), change {delta[s]:+.2f} dB(A)")
        if result.total_change is not None:
            text += (f"; total rolling noise (rail share {rail_share:g}) "
                     f"{result.total_change[s]:+.2f} dB(A)")
        lines.append(text)
    return lines


def _source_noise_lines(result: NoiseResult) -> list[str]:
    """Return a table per speed: each source's and the total's L_WA, bare, damped, change."""
    damped = result.level_a_bare is not None
    names = [*result.sources, "total"]
    width = max(len(n) for n in names) + 2
    header = (f"{'source':<{width}}{'bare':>12}{'with damper':>14}{'change':>10}{'share':>8}"
              if damped else f"{'source':<{width}}{'L_WA':>12}{'share':>8}")
    lines = []
    for s, speed in enumerate(result.speeds):
        lines += [f"{speed:g} km/h (L_WA in dB(A) re 1 pW; share of the A-weighted total "
                  f"with the track as given):", header]
        for name in names:
            level = (result.level_a_total() if name == "total"
                     else result.source_level_a(name))[s]
            share = 1.0 if name == "total" else float(result.share_a(name)[s])
            if not damped:
                lines.append(f"{name:<{width}}{level:>12.1f}{share:>8.0%}")
                continue
            bare = (result.level_a_total(bare=True) if name == "total"
                    else result.source_level_a(name, bare=True))[s]
            lines.append(f"{name:<{width}}{bare:>12.1f}{level:>14.1f}{level - bare:>+10.2f}"
                         f"{share:>8.0%}")
    return lines


_PLOT_FORMATS = (".png", ".svg", ".pdf", ".jpg", ".jpeg", ".eps", ".ps", ".tif", ".tiff",
                 ".webp")


def _calibrate(args: argparse.Namespace) -> str:
    import numpy as np

    from railtune.core.display import show
    from railtune.problemfile.builder import load_problem
    from railtune.problemfile.calibration import UNITS, calibrate

    problem = load_problem(args.problem)
    result = calibrate(problem)
    fit = result.fit
    measured = ", ".join(
        f"{kind.replace('_', ' ')} (rms residual {rms:.2f} dB)" for kind, rms in
        fit.rms_db.items())
    lines = [f"{problem.name}: {fit.status.value} after {fit.iterations} IPOPT iterations over "
             f"{fit.starts} start(s), {fit.seconds:.2f} s",
             f"fitted to: {measured}"]
    for name, value in fit.values.items():
        unit = UNITS[name]
        lo, hi = fit.interval[name]
        flag = "  (not identifiable)" if name in fit.not_identifiable else ""
        lines.append(f"  {name} = {show(value, unit)} +- {show(fit.standard_error[name], unit)} "
                     f"(95 %: {show(lo, unit)} ... {show(hi, unit)}){flag}")
    if fit.not_identifiable:
        lines.append("not identifiable from these data: " + "; ".join(
            f"{name}: {why}" for name, why in fit.not_identifiable.items()))
    names = list(fit.values)
    strong = [f"{names[i]} / {names[j]} {fit.correlation[i, j]:+.2f}"
              for i in range(len(names)) for j in range(i + 1, len(names))
              if abs(fit.correlation[i, j]) > 0.9]
    if strong:
        lines.append("strongly correlated: " + "; ".join(strong))
    lines += [f"note: {note}" for note in _measurement_notes(problem)]
    _write_outputs(lines, args, out=result.fitted_toml, json=result.to_json,
                   plot=lambda: np.atleast_1d(result.plot())[0])
    if not result.converged:
        args.exit_status = 1
        args.warning = (f"{problem.name}: the fit did not converge (IPOPT status "
                        f"{fit.status.value}); the values are its last iterate")
    return "\n".join(lines)


def _measurement_notes(problem: Problem) -> tuple[str, ...]:
    """Return the notes of the problem's measurements (rows ignored, datasets skipped)."""
    spec = problem.calibration
    if spec is None:
        return ()
    return tuple(n for m in (spec.decay_rate, spec.receptance) if m is not None
                 for n in m.notes)


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse unwritable outputs before any computing, so nothing partial is left.

    An output must name a file (not a folder) in an existing folder that can be
    written; an existing file must be writable; ``--out`` and ``--plot`` must
    differ.  The messages name the path as the user gave it.
    """
    from pathlib import Path

    if args.command in ("batch", "report"):  # their own checks, before any work
        return
    given = [(o, p) for o, p in (("--out", args.out), ("--plot", args.plot),
                                 ("--json", getattr(args, "json", None))) if p]
    for option, path in given:
        target = Path(path)
        parent = target.parent
        if target.is_dir():
            raise RailtuneError(f"{option} {path}: is a folder; give a file name, e.g. "
                                f"{target / Path(_OUTPUT_EXAMPLES[option]).name}")
        if not parent.is_dir():
            raise RailtuneError(f"{option} {path}: folder {parent} does not exist; create it "
                                f"or choose another path")
        if not os.access(parent, os.W_OK | os.X_OK):
            raise RailtuneError(f"{option} {path}: folder {parent} is not writable; choose "
                                f"another path")
        if target.exists() and not os.access(target, os.W_OK):
            raise RailtuneError(f"{option} {path}: the file exists and is not writable; "
                                f"choose another path or make it writable")
        if option == "--plot" and target.suffix.lower() not in _PLOT_FORMATS:
            raise RailtuneError(f"--plot {path}: unknown image format; use one of "
                                f"{', '.join(_PLOT_FORMATS)}")
    for (a, first), (b, second) in itertools.combinations(given, 2):
        if Path(first).resolve() == Path(second).resolve():
            raise RailtuneError(f"{a} and {b} are the same file {first}; give two names")


_OUTPUT_EXAMPLES = {"--out": "result.csv", "--plot": "plot.png", "--json": "fit.json"}


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; return the exit status.

    0 ok; 1 a solve that did not converge or a batch with failed runs; 2 bad
    input; 130 interrupted.
    """
    _one_blas_thread()
    args = _parser().parse_args(argv)
    commands = {"receptance": _receptance, "decay-rate": _decay_rate, "noise": _noise,
                "solve": _solve, "batch": _batch, "report": _report, "bloch": _bloch,
                "calibrate": _calibrate}
    try:
        _check_outputs(args)
        if getattr(args, "plot", None):
            _use_file_backend()
        if args.command == "batch":  # the workers draw <run>.png; forked or spawned, they
            os.environ["MPLBACKEND"] = "Agg"  # read the backend from the environment
        text = commands[args.command](args)
    except RailtuneError as exc:
        print(f"railtune: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # an output path that cannot be written
        target = exc.filename or ""
        print(f"railtune: error: cannot write {target}: {exc.strerror or exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # a batch says what it kept (BatchInterrupted)
        print(f"railtune: interrupted{': ' if str(exc) else ''}{exc}", file=sys.stderr)
        return 130
    status = getattr(args, "exit_status", 0)
    try:
        print(text)
    except BrokenPipeError:  # e.g. piped into `head`
        sys.stderr.close()
        return status
    if getattr(args, "warning", None):
        print(f"railtune: warning: {args.warning}", file=sys.stderr)
    return status


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
