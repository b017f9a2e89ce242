"""What more masses buy: two-mass, three-mass and parallel dampers of the paper's total mass.

Every design has the paper's damper mass per bay, 7.164 kg (3.65 + 3.514 kg), on the
paper's 595 mm track, and is tuned by ``railtune.solve`` (IPOPT from the convex
relaxation; ``multistart`` as a check) for the band level and for the decay rate over
100-2000 Hz (one-third-octave bands, 5 Hz lines):

* two-mass, the paper's masses, k1 and k2 free (``tune-d595-band-level``);
* two-mass, masses free under the 7.164 kg budget;
* three-mass chain, 2.388 kg each, k1-k3 free (``tune-three-mass``);
* three-absorber parallel damper, 2.388 kg each, k1-k3 free (``tune-parallel``).

Prints a Markdown table: each design under both metrics and its gain over the best
two-mass design.  ``--quick`` uses every fourth line and only the band level.

Run:  python -m benchmarks.compare_damper_models [--quick] [--out FILE.md]
"""

from __future__ import annotations

import argparse
import copy
import time
import tomllib
import warnings

import railtune
from benchmarks.common import SUITE, coarsen, machine, with_start
from railtune.objectives import objective

BAND = (100.0, 2000.0)
TOTAL_MASS = 3.65 + 3.514  # kg per bay, the paper's damper


def _variant(name: str, damper: dict | None = None, constraints: dict | None = None):
    """Return the suite problem ``name`` with its [damper] (and [constraints]) replaced."""
    data = tomllib.loads((SUITE / f"{name}.toml").read_text())
    if damper is not None:
        data = copy.deepcopy(data)
        data["damper"] = damper
    if constraints is not None:
        data["constraints"] = constraints
    return railtune.build_problem(data, f"{name} (variant)")


def designs() -> list[tuple[str, object]]:
    """Return the (label, problem) pairs compared."""
    free_masses = {"model": "two-mass", "mounting": "m1-on-rail",
                   "m1": {"min": 0.5, "max": 6.0}, "m2": {"min": 0.5, "max": 6.0},
                   "k1": {"min": 1e6, "max": 300e6}, "k2": {"min": 1e6, "max": 300e6},
                   "eta1": 0.35, "eta2": 0.25}
    return [
        ("two-mass, paper masses", railtune.load_problem(SUITE / "tune-d595-band-level.toml")),
        ("two-mass, masses free (<= 7.164 kg)",
         _variant("tune-d595-band-level", free_masses, {"total_mass_max": TOTAL_MASS})),
        ("three-mass chain, 3 x 2.388 kg", railtune.load_problem(SUITE / "tune-three-mass.toml")),
        ("parallel, 3 x 2.388 kg", railtune.load_problem(SUITE / "tune-parallel.toml")),
    ]


def _solve(problem, kind: str, start: str):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", railtune.ConvergenceWarning)
        return railtune.solve(with_start(problem, start), objective(kind, BAND))


def main(argv: list[str] | None = None) -> str:
    """Run the comparison; print and return the Markdown report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="every 4th line, band level only")
    parser.add_argument("--out", help="also write the report to this Markdown file")
    args = parser.parse_args(argv)
    kinds = ("band-level",) if args.quick else ("band-level", "decay-rate")
    starts = ("relaxation",) if args.quick else ("relaxation", "multistart")
    rows = []
    for label, problem in designs():
        problem = coarsen(problem, 4 if args.quick else 1)
        spec = problem.tuning
        for kind in kinds:
            best = None
            for start in starts:
                clock = time.perf_counter()
                result = _solve(problem, kind, start)
                seconds = time.perf_counter() - clock
                merit = spec.value(result.damper, kind)
                better = best is None or (merit > best[1] if kind == "decay-rate"
                                          else merit < best[1])
                if better:
                    best = (result, merit, start, seconds)
            result, _, start, seconds = best
            damper = result.damper
            rows.append({
                "design": label, "tuned for": kind, "start": start,
                "status": result.status.value, "seconds": seconds,
                "band_level": spec.value(damper, "band-level"),
                "decay_rate": spec.value(damper, "decay-rate") if not args.quick else None,
                "frequencies": " / ".join(f"{f:.0f}" for f in damper.natural_frequencies()),
                "mass": damper.total_mass,
            })
    reference = {kind: next(r for r in rows if r["tuned for"] == kind) for kind in kinds}
    lines = [f"Machine: {machine()}", "",
             "| design | tuned for | natural frequencies (Hz) | mass (kg) | band level "
             "(dB re 1 m/N) | gain (dB) | decay rate (dB/m) | gain (dB/m) | best start | status |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ref = reference[r["tuned for"]]
        dr = "" if r["decay_rate"] is None else f"{r['decay_rate']:.2f}"
        gain_dr = ("" if r["decay_rate"] is None
                   else f"{r['decay_rate'] - ref['decay_rate']:+.2f}")
        lines.append(f"| {r['design']} | {r['tuned for']} | {r['frequencies']} | {r['mass']:.3f} "
                     f"| {r['band_level']:.2f} | {ref['band_level'] - r['band_level']:+.2f} | "
                     f"{dr} | {gain_dr} | {r['start']} | {r['status']} |")
    lines += ["", "Gains are against the first row tuned for the same metric (two-mass, paper "
              "masses); band-level gain = how many dB lower the mean band level is."]
    text = "\n".join(lines)
    print(text)
    if args.out:
        from railtune.core.files import write_text_atomic

        write_text_atomic(args.out, text + "\n")
    return text


if __name__ == "__main__":
    main()
