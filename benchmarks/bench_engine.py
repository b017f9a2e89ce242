"""Engine speed: railtune's O(N) wave engine against the paper's dense eq-(35) solve.

Case: the paper's 595 mm track with its damper, N = 200 sleepers, 951
frequencies over 100-2000 Hz, point receptance at the centre mid-bay.  Both
methods run in this process, so the printed ratio is measured on one machine in
one run.  Also reports the cost of N = 2000 against N = 200.

Run:  python -m benchmarks.bench_engine [--count 951] [--repeat 3] [--quick]
"""

from __future__ import annotations

import argparse
import dataclasses
import platform
from pathlib import Path

import numpy as np

import railtune
from benchmarks.common import best_time as _best_time

PROBLEM = Path(__file__).resolve().parent.parent / "problems" / "paper-d595-damped.toml"


def run(count: int = 951, repeat: int = 3, sleepers: tuple[int, int] = (200, 2000),
        dense_repeat: int = 1) -> dict:
    """Time both methods; return the figures (seconds, ratios, agreement)."""
    track = railtune.load_problem(PROBLEM).track
    small, large = (dataclasses.replace(track, sleepers=n) for n in sleepers)
    f = np.linspace(100.0, 2000.0, count)

    def wave(t):
        return t.receptance(f, t.centre_mid_bay, t.centre_mid_bay)

    t_wave, a = _best_time(lambda: wave(small), repeat)
    t_dense, b = _best_time(
        lambda: small.receptance(f, small.centre_mid_bay, small.centre_mid_bay, method="dense"),
        dense_repeat,
    )
    t_large, _ = _best_time(lambda: wave(large), repeat)
    return {
        "count": count,
        "sleepers": sleepers,
        "wave_s": t_wave,
        "dense_s": t_dense,
        "speedup": t_dense / t_wave,
        "large_s": t_large,
        "scaling": t_large / t_wave,
        "max_rel_diff": float(np.max(np.abs(a - b) / np.abs(b))),
    }


def main() -> None:
    """Print the benchmark figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--count", type=int, default=951, help="number of frequencies")
    parser.add_argument("--repeat", type=int, default=3,
                        help="repeats (best time) of the wave engine")
    parser.add_argument("--quick", action="store_true", help="small sizes, for a smoke test")
    args = parser.parse_args()
    if args.quick:
        r = run(count=21, repeat=1, sleepers=(40, 400))
    else:
        r = run(count=args.count, repeat=args.repeat)
    n_small, n_large = r["sleepers"]
    print(f"machine: {platform.machine()}, {platform.processor() or 'cpu'}, "
          f"python {platform.python_version()}, numpy {np.__version__}")
    print(f"case: paper-d595-damped, {r['count']} frequencies 100-2000 Hz, point receptance "
          f"at the centre mid-bay")
    print(f"N = {n_small}: wave engine {r['wave_s'] * 1e3:.1f} ms, dense eq (35) "
          f"{r['dense_s']:.2f} s, speed-up {r['speedup']:.0f}x (target >= 100x)")
    print(f"max relative difference wave vs dense: {r['max_rel_diff']:.1e} (target <= 1e-9)")
    print(f"N = {n_large}: wave engine {r['large_s'] * 1e3:.1f} ms, {r['scaling']:.1f}x the "
          f"N = {n_small} time (target <= 12x)")


if __name__ == "__main__":
    main()
