"""What each objective's optimum means on the paper's 595 mm track (docs/benchmarks.md).

Solves the shipped single-objective problems and prints every tuned design under
every metric, plus the PPR receptance, as a Markdown table.  (The full
objectives benchmark across the suite is ``bench_objectives``.)

Run:  python -m benchmarks.compare_objectives_d595 [--out FILE.md]
"""

from __future__ import annotations

import argparse

import numpy as np

import railtune
from benchmarks.common import SUITE

NAMES = ["tune-d595-peak", "tune-d595-band-average", "tune-d595-band-level",
         "tune-d595-decay-rate", "tune-fig5-above-ppr"]


def main(argv: list[str] | None = None) -> str:
    """Print (and with ``--out`` write) the comparison table; return it."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", help="also write the table to this Markdown file")
    args = parser.parse_args(argv)
    reference = railtune.load_problem(SUITE / "tune-d595-band-level.toml")
    spec = reference.tuning
    track = reference.track
    ppr = railtune.ppr_frequency(track)
    x0 = track.centre_mid_bay
    f_ppr = np.array([ppr])
    bare_ppr = abs(track.bare().receptance(f_ppr, x0, x0)[0, 0])
    rows = ["| design | natural frequencies (Hz) | peak (m/N) | band-average (m/N) | "
            "band level (dB) | decay rate 100-2000 Hz (dB/m) | at PPR vs bare (dB) |",
            "|---|---|---|---|---|---|---|"]
    paper = railtune.load_problem(SUITE.parent / "paper-d595-damped.toml").track.damper
    designs = [("paper's damper (not tuned)", paper)]
    for name in NAMES:
        result = railtune.solve(railtune.load_problem(SUITE / f"{name}.toml"))
        designs.append((f"{name} ({result.status.value})", result.damper))
    for label, damper in designs:
        at_ppr = abs(track.__class__(rail=track.rail, support=track.support, spacing=track.spacing,
                                     sleepers=track.sleepers, damper=damper)
                     .receptance(f_ppr, x0, x0)[0, 0])
        m = {k: spec.value(damper, k) for k in ("peak", "band-average", "band-level",
                                                  "decay-rate")}
        freqs = " / ".join(f"{f:.0f}" for f in damper.natural_frequencies())
        rows.append(f"| {label} | {freqs} | {m['peak']:.4g} | {m['band-average']:.4g} | "
                    f"{m['band-level']:.2f} | {m['decay-rate']:.2f} | "
                    f"{20 * np.log10(at_ppr / bare_ppr):.1f} |")
    text = "\n".join(rows)
    print(text)
    if args.out:
        from railtune.core.files import write_text_atomic

        write_text_atomic(args.out, text + "\n")
    return text


if __name__ == "__main__":
    main()
