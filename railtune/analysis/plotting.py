"""Plots of receptance and decay-rate results (matplotlib, non-interactive)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from railtune.analysis.results import DecayRateResult, ReceptanceResult

__all__ = ["plot_decay_rate", "plot_receptance"]


def _figure():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(8, 4.8), layout="constrained")


def _save(fig, path: str | os.PathLike) -> None:
    import matplotlib.pyplot as plt

    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
        plt.close(fig)


def plot_receptance(
    result: ReceptanceResult,
    path: str | os.PathLike,
    *,
    bare: ReceptanceResult | None = None,
    ppr_hz: float | None = None,
    title: str = "",
) -> None:
    """Plot receptance magnitude (dB re 1 m/N) against log frequency to ``path``.

    Parameters
    ----------
    result : ReceptanceResult
        The receptance to plot, one curve per response point.
    path : path-like
        Output image (PNG, SVG, PDF by suffix).
    bare : ReceptanceResult, optional
        The bare track's receptance at the same points, drawn dashed.
    ppr_hz : float, optional
        Pinned-pinned resonance frequency of the bare track, marked.
    title : str
        Figure title.
    """
    fig, ax = _figure()
    several = result.x.size > 1
    for j, x in enumerate(result.x):
        where = f" at x = {x:.3f} m" if several else ""
        line, = ax.semilogx(result.frequency, result.magnitude_db()[:, j],
                            label=f"{result.label}{where}")
        if bare is not None:
            ax.semilogx(bare.frequency, bare.magnitude_db()[:, j], "--", color=line.get_color(),
                        alpha=0.7, label=f"bare track{where}")
    if ppr_hz is not None:
        ax.axvline(ppr_hz, color="grey", lw=0.8, ls=":")
        ax.annotate(f"PPR {ppr_hz:.0f} Hz", (ppr_hz, 0.97), xycoords=("data", "axes fraction"),
                    ha="left", va="top", fontsize=8, color="grey")
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Receptance magnitude (dB re 1 m/N)")
    ax.set_title(title or f"Receptance, force at x0 = {result.force_x:.3f} m")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_decay_rate(
    result: DecayRateResult,
    path: str | os.PathLike,
    *,
    bare: DecayRateResult | None = None,
    title: str = "",
) -> None:
    """Plot decay rate (dB/m) per one-third-octave band with the EN ISO 3095 limit."""
    fig, ax = _figure()
    ax.semilogx(result.band, result.decay_rate, "o-", label=result.label or "track")
    if bare is not None:
        ax.semilogx(bare.band, bare.decay_rate, "s--", alpha=0.7, label="bare track")
    has = ~np.isnan(result.iso3095_limit)
    if has.any():
        ax.step(result.band[has], result.iso3095_limit[has], where="mid", color="k", lw=1,
                label="EN ISO 3095 vertical limit (transcribed)")
    ax.set_yscale("log")
    ax.set_xticks(result.band, [f"{b:g}" for b in result.band], rotation=90, fontsize=7)
    ax.minorticks_off()
    ax.set_xlabel("One-third-octave band (Hz)")
    ax.set_ylabel("Track decay rate (dB/m)")
    ax.set_title(title or "Track decay rate (EN 15461)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_tuning(result, path: str | os.PathLike, *, band: tuple[float, float] | None = None,
                title: str = "") -> None:
    """Plot bare track, start and tuned design (dB re 1 m/N, log frequency), band marked.

    Parameters
    ----------
    result : railtune.tuning.solve.SolveResult
        A tuning result (its ``bare``, ``before`` and ``after`` receptances).
    path : path-like
        Output image.
    band : (float, float), optional
        The objective band, Hz, shaded.
    title : str
        Figure title.
    """
    fig, ax = _figure()
    several = result.after.x.size > 1
    for j, x in enumerate(result.after.x):
        where = f" at x = {x:.3f} m" if several else ""
        ax.semilogx(result.bare.frequency, result.bare.magnitude_db()[:, j], "--", color="grey",
                    label=f"bare track{where}")
        ax.semilogx(result.before.frequency, result.before.magnitude_db()[:, j], ":",
                    label=f"{result.before.label}{where}")
        ax.semilogx(result.after.frequency, result.after.magnitude_db()[:, j],
                    label=f"tuned{where}")
    if band is not None:
        ax.axvspan(band[0], band[1], color="tab:green", alpha=0.06,
                   label=f"objective band {band[0]:g}-{band[1]:g} Hz")
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Receptance magnitude (dB re 1 m/N)")
    ax.set_title(title or result.problem)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)


def plot_bloch(waves, path: str | os.PathLike, *, decay: DecayRateResult | None = None,
               title: str = "") -> None:
    """Plot the decay (dB/m) of both Bloch waves against frequency, EN 15461 overlaid.

    Parameters
    ----------
    waves : railtune.analysis.bloch.BlochWaves
        The Bloch waves.
    path : path-like
        Output image.
    decay : DecayRateResult, optional
        The track's EN 15461 decay rate per band, drawn as points.
    title : str
        Figure title.
    """
    fig, ax = _figure()
    ax.loglog(waves.frequency, waves.decay_db_per_m[:, 0], label="Bloch wave 1 (least decaying)")
    ax.loglog(waves.frequency, waves.decay_db_per_m[:, 1], "--", label="Bloch wave 2")
    if decay is not None:
        ax.loglog(decay.centre, decay.decay_rate, "ko", ms=4,
                  label="EN 15461 decay rate (transfer receptances)")
    ax.set_xlabel("Frequency (Hz)")
    ax.set_ylabel("Decay (dB/m)")
    ax.set_title(title or "Bloch waves of the periodic track")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    _save(fig, path)
