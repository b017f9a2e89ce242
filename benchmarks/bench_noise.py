"""Rolling noise: the dB(A) the dampers buy, and what tuning for it gains over the proxies.

Every design is scored by ``railtune.rolling_noise`` on the track of
``problems/paper-d595-noise.toml`` (the paper's 595 mm track, UIC 49, rail loss factor
0.02, 600 log-spaced lines over the 125-5000 Hz bands, EN ISO 3095 limit roughness,
incoherent-patch contact filter, cylinder radiation ratio) at 80, 120 and 160 km/h:
``Delta L_A`` is the change of the rail's A-weighted sound power level from the bare track
(dB(A), negative: quieter).

1. The paper's damper and the designs of the objectives table in docs/benchmarks.md: each shipped
   ``tune-d595-<kind>`` problem (peak, band-average, band-level, decay-rate, tuned on their
   own loss-free rail over 100-2000 Hz) solved, its damper scored.
2. The paper's damper on 120 MN/m and on 800 MN/m pads.
3. On the noise problem's own track and bands (``tune-d595-noise``: k1 and k2 free):
   tuned for the noise (the loudest speed), and tuned for the proxies over the same
   125-5000 Hz bands on the same grid (band level; decay rate as the arithmetic mean of the
   bands; decay rate as their radiating-length, harmonic mean) -- each scored in dB(A): how
   much a proxy loses against the noise optimum.

Writes ``noise.md``.  Run:  python -m benchmarks.bench_noise [--quick] [--out-dir DIR]
"""

from __future__ import annotations

import argparse
import copy
import time
import tomllib
import warnings

import numpy as np

import railtune
from benchmarks.common import SUITE, machine, output_dir

PROBLEMS = SUITE.parent
PAPER = {"k1": 50.63e6, "k2": 5.617e6}  # N/m, the paper's damper (its masses and loss factors)
PADS = (120e6, 800e6)  # N/m: the soft and stiff pads of the TWINS-type studies


def _data(path, quick: bool) -> dict:
    data = tomllib.loads(path.read_text())
    if quick:
        data["frequencies"]["count"] = min(data["frequencies"]["count"], 150)
        data["support"]["sleepers"] = 140  # the EN 15461 positions need 133
    return data


def score(damper_values: dict, quick: bool, pad_stiffness: float = 120e6):
    """Return the rolling noise of the paper-d595-noise track with these damper values."""
    data = _data(PROBLEMS / "paper-d595-noise.toml", quick)
    data["damper"].update(damper_values)
    data["support"]["pad_stiffness"] = pad_stiffness
    return railtune.rolling_noise(railtune.build_problem(data, "paper-d595-noise.toml"))


def solve(data: dict, name: str):
    """Return the solve result of a problem built from ``data``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return railtune.solve(railtune.build_problem(data, name))


def _stiffnesses(result) -> dict:
    return {"k1": result.damper.k1, "k2": result.damper.k2}


def _row(label: str, values: dict, noise, extra: str = "") -> str:
    f = ", ".join(f"{n}" for n in (f"{values['k1'] / 1e6:.2f}", f"{values['k2'] / 1e6:.2f}"))
    cells = " | ".join(f"{d:+.2f}" for d in noise.delta_a)
    return f"| {label} | {f} | {cells} | {np.max(noise.level_a):.2f} |{extra}"


def part_one(quick: bool) -> tuple[list[str], dict]:
    """Return the table of the paper's damper and the shipped optima, scored in dB(A)."""
    rows, designs = [], {"paper's damper (not tuned)": PAPER}
    for kind in ("peak", "band-average", "band-level", "decay-rate"):
        data = _data(SUITE / f"tune-d595-{kind}.toml", quick)
        if quick:
            data["frequencies"]["count"] = 60
        designs[f"{kind}-optimal (as shipped)"] = _stiffnesses(solve(data, f"tune-d595-{kind}"))
    for label, values in designs.items():
        rows.append(_row(label, values, score(values, quick)))
    head = ["| design | k1 / k2 (MN/m) | ΔL_A 80 km/h | 120 km/h | 160 km/h | "
            "L_WA loudest (dB(A)) |", "|---|---|---|---|---|---|"]
    return head + rows, designs


def part_two(quick: bool) -> list[str]:
    """Return the table of the paper's damper on soft and on stiff pads."""
    lines = ["| pads | L_WA bare 80 / 120 / 160 km/h (dB(A)) | ΔL_A 80 km/h | 120 km/h | "
             "160 km/h |", "|---|---|---|---|---|"]
    for pad in PADS:
        noise = score(PAPER, quick, pad)
        bare = " / ".join(f"{b:.1f}" for b in noise.level_a_bare)
        lines.append(f"| {pad / 1e6:.0f} MN/m | {bare} | "
                     + " | ".join(f"{d:+.2f}" for d in noise.delta_a) + " |")
    return lines


PROXIES = {
    "band level, 125-5000 Hz": {"kind": "band-level", "band": [125.0, 5000.0]},
    "decay rate, arithmetic mean, 125-5000 Hz": {"kind": "decay-rate",
                                                  "band": [125.0, 5000.0]},
    "decay rate, radiating-length mean, 125-5000 Hz": {
        "kind": "decay-rate", "band": [125.0, 5000.0], "band_mean": "radiating-length"},
}


def part_three(quick: bool) -> tuple[list[str], dict]:
    """Return the table of noise-tuned against proxy-tuned designs (same track, bands)."""
    base = _data(SUITE / "tune-d595-noise.toml", quick)
    runs = {"noise (loudest speed)": solve(copy.deepcopy(base), "tune-d595-noise")}
    for label, objective in PROXIES.items():
        data = copy.deepcopy(base)
        data["objective"] = dict(objective)
        runs[label] = solve(data, f"tune-d595-noise ({objective['kind']})")
    scored = {label: score(_stiffnesses(r), quick) for label, r in runs.items()}
    best = np.max(scored["noise (loudest speed)"].level_a)
    lines = ["| tuned for | k1 / k2 (MN/m) | ΔL_A 80 km/h | 120 km/h | 160 km/h | L_WA loudest "
             "(dB(A)) | loss against the noise optimum (dB(A)) | natural frequencies (Hz) |",
             "|---|---|---|---|---|---|---|---|"]
    for label, run in runs.items():
        noise = scored[label]
        freqs = " / ".join(f"{f:.0f}" for f in run.natural_frequencies_hz)
        lines.append(_row(label, _stiffnesses(run), noise,
                          f" {np.max(noise.level_a) - best:+.2f} | {freqs} |"))
    return lines, {label: (run, scored[label]) for label, run in runs.items()}


def main(argv: list[str] | None = None) -> dict:
    """Run the three parts, write ``noise.md``, return the scored designs."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="coarse grids, for a smoke test")
    parser.add_argument("--out-dir", help="where noise.md goes (default benchmarks/results; "
                        "--quick: a temporary directory)")
    args = parser.parse_args(argv)
    out = output_dir(args.out_dir, args.quick)
    clock = time.perf_counter()
    one, designs = part_one(args.quick)
    two = part_two(args.quick)
    three, tuned = part_three(args.quick)
    text = "\n".join([
        "# Rolling noise: the dB(A) a damper buys", "",
        f"Machine: {machine()}. Total {time.perf_counter() - clock:.0f} s"
        + (" (--quick: coarse grids, not the figures to quote)." if args.quick else "."), "",
        "Scored on the track of `problems/paper-d595-noise.toml` (rail only; ΔL_A: change "
        "from the bare track, dB(A); L_WA re 1 pW). See the script's docstring.", "",
        "## 1. The paper's damper and the objectives' optima", "", *one, "",
        "## 2. Soft against stiff pads (the paper's damper)", "", *two, "",
        "## 3. Tuned for the noise against tuned for a proxy (same track, bands and grid)", "",
        *three, ""])
    (out / "noise.md").write_text(text)
    print(text)
    return {"designs": designs, "tuned": tuned}


if __name__ == "__main__":
    main()
