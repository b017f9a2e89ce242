"""Drawing of result objects on matplotlib axes.

Each function draws one kind of result on the axes it is given and returns
them, so that scripts and notebooks compose figures; the results' own
``plot(ax=None)`` methods call these.  Nothing here selects a matplotlib
backend: pyplot is imported only to create a figure when no axes are given,
and the caller's backend (a notebook's, a GUI's, or the command line's "Agg")
is left as it is.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "band_levels",
    "draw_band_levels",
    "draw_bloch",
    "draw_decay_comparison",
    "draw_decay_rate",
    "draw_noise",
    "draw_receptance",
    "draw_solve_report",
    "draw_tuning",
    "log_ticks",
    "new_axes",
    "new_report_axes",
    "ppr_undersampled",
]

FIGSIZE = (8, 4.8)
"""Size of a figure created for a plot, inches."""


def new_axes(columns: int = 1) -> Any:
    """Return the axes of a new pyplot figure (constrained layout, :data:`FIGSIZE` per axes).

    One axes by default; ``columns`` > 1 gives that many side by side, sharing y.
    """
    import matplotlib.pyplot as plt

    if columns == 1:
        _, ax = plt.subplots(figsize=FIGSIZE, layout="constrained")
        return ax
    _, axes = plt.subplots(1, columns, figsize=(FIGSIZE[0] * columns * 0.75, FIGSIZE[1] * 1.3),
                           layout="constrained", sharey=True)
    return axes


def figure_of(ax: Any) -> Any:
    """Return the figure of ``ax`` (one axes, or an array or sequence of them).

    Every result's ``plot`` returns this: the same type whatever it drew on.
    """
    return np.ravel(np.asarray(ax, dtype=object))[0].figure


def _finish(ax: Any, xlabel: str, ylabel: str, title: str) -> Any:
    """Label, grid and legend ``ax``; every log axis it has is labelled at 1-2-5 steps."""
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    for axis in ("x", "y"):
        if (ax.get_xscale() if axis == "x" else ax.get_yscale()) == "log":
            log_ticks(ax, axis)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return ax


STEPS = (1, 2, 5)
"""The mantissas of a log axis's labelled ticks: 100, 200, 500, 1000, 2000, ..."""

_FINE_STEPS = (1, 1.5, 2, 3, 4, 5, 6, 8)
"""The mantissas used instead on an axis spanning less than two of :data:`STEPS`."""


def _ticks_125() -> Any:
    """Return a matplotlib locator of the 1-2-5 values in view (finer on a narrow axis)."""
    from matplotlib.ticker import Locator

    class Steps125(Locator):
        def __call__(self) -> Any:
            if self.axis is None:
                return []
            low, high = self.axis.get_view_interval()
            return self.tick_values(low, high)

        def tick_values(self, vmin: float, vmax: float) -> Any:
            low, high = sorted((float(vmin), float(vmax)))
            if not high > 0:
                return []
            low = max(low, high * 1e-12)
            decades = range(int(np.floor(np.log10(low))), int(np.ceil(np.log10(high))) + 1)
            ticks: list[float] = []
            for steps in (STEPS, _FINE_STEPS):
                ticks = [m * 10.0 ** e for e in decades for m in steps
                         if low * (1 - 1e-9) <= m * 10.0 ** e <= high * (1 + 1e-9)]
                if len(ticks) >= 2:
                    break
            return ticks

    return Steps125()


def log_ticks(ax: Any, axis: str = "x") -> Any:
    """Label a log axis at 1-2-5 steps, as plain numbers (0.5, 1, 2, 5, 10, ...); return ``ax``.

    ``100, 200, 500, 1000, 2000`` on a frequency axis in Hz, ``1, 2, 5, 10`` on a
    decay rate in dB/m: never ``10^2``.  An axis too narrow to hold two of those
    is labelled at 1, 1.5, 2, 3, 4, 5, 6, 8 instead.  Minor ticks stay, unlabelled,
    so that the grid still shows the decades.
    """
    from matplotlib.ticker import FuncFormatter, NullFormatter

    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(_ticks_125())
    target.set_major_formatter(FuncFormatter(_tick_label))
    target.set_minor_formatter(NullFormatter())
    return ax


def _tick_label(value: float, _pos: Any = None) -> str:
    """Return a log axis's tick label: a plain number, 0.5, 1, 200, 1000, 12500."""
    return f"{value:.6g}"


def _mark_frequencies(ax: Any, frequencies: Any, label: str, **style: Any) -> None:
    """Mark ``frequencies`` (Hz) by vertical lines spanning the axes, one legend entry."""
    frequencies = [float(f) for f in frequencies]
    if not frequencies:  # all off the axes: the legend still says where they are
        ax.plot([], [], " ", label=f"{label} (outside the grid)")
    else:  # a collection added without autolim: before matplotlib 3.11, vlines in axes
        # coordinates pulled a log axis's data limits down to ~3 Hz (fixed by its PR #31478)
        from matplotlib.collections import LineCollection

        marks = LineCollection([[(f, 0.0), (f, 1.0)] for f in frequencies],
                               transform=ax.get_xaxis_transform(), label=label,
                               **{"lw": 0.9, **style})
        ax.add_collection(marks, autolim=False)


def _response_points(result: Any) -> list[str]:
    """Return each response point's legend suffix: where it is, measured from the force.

    ``", point (at the force)"`` or ``", transfer 0.3 m from the force"``; nothing
    for a single point receptance.  Two points as far from the force on either
    side say which side (``x < x0``, ``x > x0``).
    """
    offsets = np.asarray(result.x, dtype=float) - float(result.force_x)
    distances = [f"{abs(o):.3g}" for o in offsets]
    labels = []
    for offset, distance in zip(offsets, distances, strict=True):
        if abs(offset) < 5e-4:  # within half a millimetre: the driving point
            labels.append(", point (at the force)")
            continue
        side = ""
        if distances.count(distance) > 1:
            side = " (x < x0)" if offset < 0 else " (x > x0)"
        labels.append(f", transfer {distance} m from the force{side}")
    if labels == [", point (at the force)"]:
        return [""]
    return labels


def draw_receptance(ax: Any, result: Any, *, bare: Any = None, ppr_hz: float | None = None,
                    natural_hz: Any = None, title: str = "") -> Any:
    """Draw receptance magnitude (dB re 1 m/N) against log frequency; return ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : railtune.analysis.results.ReceptanceResult
        The receptance, one curve per response point: ``20 log10 |alpha|``;
        labelled "with damper" when ``bare`` is given, and each point by its
        distance from the force (:func:`_response_points`).
    bare : ReceptanceResult, optional
        The bare track's receptance at the same points, drawn dashed.
    ppr_hz : float, optional
        Pinned-pinned resonance frequency of the bare track, Hz, marked by a
        vertical line named in the legend (not by text on the curves).
    natural_hz : sequence of float, optional
        The damper's blocked-rail natural frequencies, Hz, marked.
    title : str
        Axes title (default: the force position).
    """
    name = "with damper" if bare is not None else result.label
    for j, where in enumerate(_response_points(result)):
        line, = ax.semilogx(result.frequency, result.magnitude_db()[:, j],
                            label=f"{name}{where}")
        if bare is not None:
            ax.semilogx(bare.frequency, bare.magnitude_db()[:, j], "--", color=line.get_color(),
                        alpha=0.7, label=f"bare track{where}")
    if ppr_hz is not None:
        ax.axvline(ppr_hz, color="grey", lw=0.8, ls=":",
                   label=f"pinned-pinned resonance (bare) {ppr_hz:.0f} Hz")
    if natural_hz is not None:
        f = result.frequency
        _mark_frequencies(ax, [n for n in natural_hz if f[0] <= n <= f[-1]],
                          "damper natural frequencies "
                          + ", ".join(f"{f:.0f}" for f in natural_hz) + " Hz",
                          colors="tab:red", linestyles="-.", alpha=0.6)
    return _finish(ax, "Frequency (Hz)", "Receptance magnitude (dB re 1 m/N)",
                   title or f"Receptance, force at x0 = {result.force_x:.3f} m")


def draw_decay_rate(ax: Any, result: Any, *, bare: Any = None, title: str = "") -> Any:
    """Draw decay rate (dB/m) per one-third-octave band with the EN ISO 3095 limit.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : railtune.analysis.results.DecayRateResult
        The decay rate per band (EN 15461); labelled "with damper" when
        ``bare`` is given, else by its label.
    bare : DecayRateResult, optional
        The bare track's decay rate, drawn dashed, labelled "bare track".
    title : str
        Axes title.
    """
    name = "with damper" if bare is not None else result.label or "track"
    ax.semilogx(result.band, result.decay_rate, "o-", label=name)
    if bare is not None:
        ax.semilogx(bare.band, bare.decay_rate, "s--", alpha=0.7, label="bare track")
    has = ~np.isnan(result.iso3095_limit)
    if has.any():
        ax.step(result.band[has], result.iso3095_limit[has], where="mid", color="k", lw=1,
                label="EN ISO 3095 vertical limit (transcribed)")
    ax.set_yscale("log")
    _band_axis(ax, result.band)
    return _finish(ax, "One-third-octave band (Hz)", "Track decay rate (dB/m)",
                   title or "Track decay rate (EN 15461)")


def ppr_undersampled(frequency: Any, ppr_hz: float, width_hz: float | None) -> float | None:
    """Return the grid's line spacing at ``ppr_hz`` (Hz) if it under-samples the PPR, else None.

    The spacing counts as too coarse above half of the PPR's half-power width
    ``width_hz`` (:func:`railtune.analysis.compute.ppr_width`); an unknown width
    (None) is not judged.
    """
    f = np.asarray(frequency, dtype=float)
    if width_hz is None or f.size < 2 or not f[0] <= ppr_hz <= f[-1]:
        return None
    i = int(np.clip(np.searchsorted(f, ppr_hz), 1, f.size - 1))
    spacing = float(f[i] - f[i - 1])
    return spacing if spacing > width_hz / 2 else None


_DESIGN_STYLES = {  # label and line style of each design of a solve
    "bare": ("bare track", {"color": "grey", "ls": "--"}),
    "reference": ("reference damper", {"color": "tab:purple", "ls": "-."}),
    "start": (None, {"color": "tab:orange", "ls": ":"}),
    "tuned": ("tuned", {"color": "tab:blue", "ls": "-"}),
}


def _designs(result: Any) -> dict[str, Any]:
    """Return the receptance of each design of a solve, by design name."""
    if result.comparison is not None:
        return dict(result.comparison.receptance)
    return {"bare": result.bare, "start": result.before, "tuned": result.after}


def draw_tuning(ax: Any, result: Any, *, band: tuple[float, float] | None = None,
                title: str = "") -> Any:
    """Draw the designs of a solve (dB re 1 m/N, log frequency), band shaded; return ``ax``.

    The bare track, the reference damper (when the problem has one), the start
    and the tuned design; the bare track's pinned-pinned resonance and the tuned
    damper's natural frequencies are marked, and a note says when the grid is too
    coarse to resolve the bare PPR, giving its half-power width
    (:func:`ppr_undersampled`).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : railtune.tuning.solve.SolveResult
        A tuning result (its comparison's receptances, or ``bare``, ``before``
        and ``after``).
    band : (float, float), optional
        The objective band, Hz, shaded.
    title : str
        Axes title (default: the problem name).
    """
    designs = _designs(result)
    several = result.after.x.size > 1
    for j, where in enumerate(_response_points(result.after)):
        for name, rec in designs.items():
            label, style = _DESIGN_STYLES[name]
            ax.semilogx(rec.frequency, rec.magnitude_db()[:, j],
                        label=f"{label or result.before.label}{where}",
                        **({} if several else style))
    if band is not None:
        ax.axvspan(band[0], band[1], color="tab:green", alpha=0.06,
                   label=f"objective band {band[0]:g}-{band[1]:g} Hz")
    ppr = getattr(result.comparison, "ppr_hz", None)
    if ppr is not None:
        _mark_frequencies(ax, [ppr], f"pinned-pinned resonance (bare) {ppr:.0f} Hz",
                          colors="grey", linestyles=":")
        width = getattr(result.comparison, "ppr_width_hz", None)
        spacing = ppr_undersampled(result.after.frequency, ppr, width)
        if spacing is not None and width is not None:  # in the legend, off the curves
            wide = (f"{width:.2g} Hz wide" if width >= 0.01 else "narrower than 0.01 Hz")
            ax.plot([], [], " ", label=f"note: {spacing:.3g} Hz lines under-sample the bare "
                    f"track's\nPPR, {wide} at half power: its peak is drawn too low")
    natural = result.natural_frequencies_hz
    if natural:
        f = result.after.frequency
        _mark_frequencies(ax, [n for n in natural if f[0] <= n <= f[-1]],
                          "tuned damper natural frequencies "
                          + ", ".join(f"{n:.0f}" for n in natural) + " Hz",
                          colors="tab:red", linestyles="-.", alpha=0.6)
    return _finish(ax, "Frequency (Hz)", "Receptance magnitude (dB re 1 m/N)",
                   title or result.problem)


def band_levels(receptance: Any) -> tuple[np.ndarray, np.ndarray]:
    """Return the nominal bands (Hz) of a receptance's grid and their levels, dB re 1 m/N.

    The level is ``10 log10`` of the band energy of ``|alpha|^2`` (its mean over
    the band's lines and the response points); bands without lines are left out.
    """
    from railtune.analysis.bands import band_energy, third_octave_bands

    f = receptance.frequency
    bands = [b for b in third_octave_bands(f.min(), f.max())
             if np.any((f >= b.lower) & (f < b.upper))]
    levels = [10 * np.log10(np.mean(band_energy(f, receptance.values, b))) for b in bands]
    return np.array([b.nominal for b in bands]), np.array(levels)


def _band_axis(ax: Any, bands: Any) -> None:
    """Put one-third-octave bands on a log x axis (labelled at 1-2-5 steps by :func:`_finish`)."""
    ax.set_xscale("log")
    if len(bands):
        ax.set_xlim(bands[0] / 1.15, bands[-1] * 1.15)


def draw_band_levels(ax: Any, result: Any, *, band: tuple[float, float] | None = None,
                     title: str = "") -> Any:
    """Draw the one-third-octave band levels of every design of a solve; return ``ax``.

    Levels by :func:`band_levels`; the objective band shaded.
    """
    bands = np.array([])
    for name, rec in _designs(result).items():
        label, style = _DESIGN_STYLES[name]
        bands, levels = band_levels(rec)
        ax.plot(bands, levels, marker="o", ms=3, label=label or result.before.label, **style)
    if band is not None:
        ax.axvspan(band[0], band[1], color="tab:green", alpha=0.06,
                   label=f"objective band {band[0]:g}-{band[1]:g} Hz")
    _band_axis(ax, bands)
    return _finish(ax, "One-third-octave band (Hz)", "Band level (dB re 1 m/N)",
                   title or "Receptance per one-third-octave band")


def draw_decay_comparison(ax: Any, result: Any, *, title: str = "") -> Any:
    """Draw the EN 15461 decay rate per band of every design with the EN ISO 3095 limit.

    On a track too short for the EN 15461 positions the axes say so instead.
    """
    decay = result.comparison.decay if result.comparison is not None else {}
    if not decay:
        ax.text(0.5, 0.5, "decay rate: the track is too short for the EN 15461 positions "
                "(66 sleeper spacings beyond the force)", ha="center", va="center",
                transform=ax.transAxes, fontsize=8, wrap=True)
        ax.set_axis_off()
        return ax
    for name, rec in decay.items():
        label, style = _DESIGN_STYLES[name]
        ax.plot(rec.band, rec.decay_rate, marker="o", ms=3,
                label=label or result.before.label, **style)
    first = next(iter(decay.values()))
    has = ~np.isnan(first.iso3095_limit)
    if has.any():
        ax.step(first.band[has], first.iso3095_limit[has], where="mid", color="k", lw=1,
                label="EN ISO 3095 vertical limit (transcribed)")
    ax.set_yscale("log")
    _band_axis(ax, first.band)
    return _finish(ax, "One-third-octave band (Hz)", "Track decay rate (dB/m)",
                   title or "Track decay rate (EN 15461)")


def draw_noise_spectra(ax: Any, result: Any, *, title: str = "") -> Any:
    """Draw the A-weighted sound power per band of every design of a noise solve.

    ``L_W,i + A_i`` in dB(A) re 1 pW at the tuned design's loudest speed: the spectra
    whose energy sum the noise objective minimises (``comparison.bands``); each
    legend entry gives that sum, ``L_WA``.
    """
    bands = result.comparison.bands
    centre = np.array(bands.band_hz, dtype=float)
    for name, levels in bands.sound_power_a_db.items():
        label, style = _DESIGN_STYLES[name]
        values = np.array([np.nan if v is None else v for v in levels], dtype=float)
        total = 10 * np.log10(np.nansum(10 ** (values / 10)))
        ax.plot(centre, values, marker="o", ms=3, **style,
                label=f"{label or result.before.label}: {total:.1f} dB(A)")
    _band_axis(ax, centre)
    return _finish(ax, "One-third-octave band (Hz)", "L_W + A (dB(A) re 1 pW)",
                   title or f"A-weighted sound power at {bands.noise_speed_kmh:g} km/h")


def draw_solve_report(axes: Any, result: Any, *, band: tuple[float, float] | None = None,
                      title: str = "") -> Any:
    """Draw the report figure of a solve on three axes (four: the noise spectra first).

    Band levels of every design (:func:`draw_band_levels`), the decay rate per
    band with the EN ISO 3095 limit (:func:`draw_decay_comparison`) and the
    narrow-band receptance with the PPR and the natural frequencies marked
    (:func:`draw_tuning`).
    """
    if len(axes) == 4:
        noise, levels, decay, narrow = axes
        draw_noise_spectra(noise, result, title=title or result.problem)
        title = " "
    else:
        levels, decay, narrow = axes
    draw_band_levels(levels, result, band=band, title=title or result.problem)
    draw_decay_comparison(decay, result, title=" ")
    draw_tuning(narrow, result, band=band, title=" ")
    return axes


def new_report_axes(rows: int) -> Any:
    """Return ``rows`` stacked axes of a new pyplot figure (constrained layout)."""
    import matplotlib.pyplot as plt

    _, axes = plt.subplots(rows, 1, figsize=(FIGSIZE[0], 3.6 * rows), layout="constrained")
    return axes


def draw_bloch(ax: Any, waves: Any, *, decay: Any = None, title: str = "") -> Any:
    """Draw the decay (dB/m) of both Bloch waves against frequency, EN 15461 overlaid.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    waves : railtune.analysis.bloch.BlochWaves
        The Bloch waves, ``-20 log10 |lambda| / d`` per wave.
    decay : DecayRateResult, optional
        The track's EN 15461 decay rate per band, drawn as points at the exact
        mid-band frequencies.
    title : str
        Axes title.
    """
    ax.loglog(waves.frequency, waves.decay_db_per_m[:, 0], label="Bloch wave 1 (least decaying)")
    ax.loglog(waves.frequency, waves.decay_db_per_m[:, 1], "--", label="Bloch wave 2")
    if decay is not None:
        ax.loglog(decay.centre, decay.decay_rate, "ko", ms=4,
                  label="EN 15461 decay rate (transfer receptances)")
    return _finish(ax, "Frequency (Hz)", "Decay (dB/m)",
                   title or "Bloch waves of the periodic track")


def draw_noise(ax: Any, result: Any, *, title: str = "") -> Any:
    """Draw the A-weighted rail sound power per band, dB(A), bare and damped, per speed.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : railtune.analysis.noise.result.NoiseResult
        The rolling noise: ``L_W,i + A_i`` per band, one colour per speed, the
        track as given solid and the bare track (with a damper) dashed; each
        legend entry gives the curve's ``L_WA``.
    title : str
        Axes title.
    """
    damped = "with damper" if result.level_a_bare is not None else result.label or "track"
    for s, speed in enumerate(result.speeds):
        line, = ax.semilogx(result.band, result.sound_power_db[s] + result.a_weighting_db, "o-",
                            ms=3, label=f"{speed:g} km/h, {damped}: "
                                        f"{result.level_a[s]:.1f} dB(A)")
        if result.level_a_bare is not None and result.sound_power_bare_db is not None:
            ax.semilogx(result.band, result.sound_power_bare_db[s] + result.a_weighting_db,
                        "s--", ms=3, color=line.get_color(), alpha=0.7,
                        label=f"{speed:g} km/h, bare: {result.level_a_bare[s]:.1f} dB(A)")
    _band_axis(ax, result.band)
    return _finish(ax, "One-third-octave band (Hz)",
                   "A-weighted rail sound power level (dB(A) re 1 pW)",
                   title or f"Rolling noise of the rail: {result.label}")


SOURCE_STYLE = {"rail": "C0", "sleeper": "C2", "wheel": "C3", "total": "k"}
"""Colour of each rolling-noise source and of the total in the per-source figure."""


def draw_noise_sources(ax: Any, result: Any, speed_index: int, *, title: str = "") -> Any:
    """Draw one speed's A-weighted sound power per band and source, bare and damped.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Where to draw.
    result : railtune.analysis.noise.result.NoiseResult
        The rolling noise with more than the rail: ``L_W,i + A_i`` of each source
        and of their total, the track as given solid and the bare track (with a
        damper) dashed; each legend entry gives the curve's ``L_WA`` in dB(A).
    speed_index : int
        Which of ``result.speeds``.
    title : str
        What was computed (default ``result.label``); the speed and the total's
        change follow it in the axes title.
    """
    s = speed_index
    a = result.a_weighting_db
    bare = result.level_a_bare is not None
    curves = [(name, result.source_power_db(name), result.source_level_a(name),
               result.source_power_db(name, True) if bare and name != "wheel" else None,
               result.source_level_a(name, True) if bare and name != "wheel" else None)
              for name in result.sources]
    curves.append(("total", result.total_power_db(), result.level_a_total(),
                   result.total_power_db(True) if bare else None,
                   result.level_a_total(True) if bare else None))
    for name, level, total, level_bare, total_bare in curves:
        width = 2.0 if name == "total" else 1.2
        damped = " with damper" if bare else ""
        ax.semilogx(result.band, level[s] + a, "o-", ms=3, lw=width, color=SOURCE_STYLE[name],
                    label=f"{name}{damped}: {total[s]:.1f} dB(A)")
        if level_bare is not None and total_bare is not None:
            ax.semilogx(result.band, level_bare[s] + a, "s--", ms=3, lw=width, alpha=0.7,
                        color=SOURCE_STYLE[name], label=f"{name} bare: {total_bare[s]:.1f} dB(A)")
    _band_axis(ax, result.band)
    change = (f", total change {result.delta_a_total[s]:+.1f} dB(A)"
              if result.delta_a_total is not None else "")
    return _finish(ax, "One-third-octave band (Hz)",
                   "A-weighted sound power level (dB(A) re 1 pW)",
                   f"{title or result.label}: {result.speeds[s]:g} km/h{change}")


def draw_calibration(axes: Any, fit: Any, limit: Any) -> Any:
    """Draw a calibration's measured against fitted curves, one axes per kind measured.

    Parameters
    ----------
    axes : sequence of matplotlib.axes.Axes
        One axes per kind in ``fit.rms_db``: the decay rate first, then the receptance.
    fit : railtune.calibration.fit.Fit
        The fit (measured and fitted decay rates per band, receptances per line).
    limit : mapping of float to float
        The EN ISO 3095 vertical decay-rate limit by nominal band, dB/m.
    """
    axes = list(np.atleast_1d(axes))
    if fit.decay_band is not None:
        ax = axes.pop(0)
        ax.semilogx(fit.decay_band, fit.decay_measured, "o", label="measured")
        ax.semilogx(fit.decay_band, fit.decay_fitted, "-", label="fitted model")
        bands = [b for b in fit.decay_band if b in limit]
        if bands:
            ax.step(bands, [limit[b] for b in bands], where="mid", color="k", lw=1,
                    label="EN ISO 3095 vertical limit (transcribed)")
        _finish(ax, "One-third-octave band (Hz)", "Track decay rate (dB/m)",
                f"Decay rate: rms residual {fit.rms_db['decay_rate']:.2f} dB")
    if fit.receptance_frequency is not None:
        ax = axes.pop(0)
        measured = fit.receptance_measured
        level = 20 * np.log10(np.abs(measured)) if np.iscomplexobj(measured) else measured
        ax.semilogx(fit.receptance_frequency, level, ".", ms=3, label="measured")
        ax.semilogx(fit.receptance_frequency, 20 * np.log10(np.abs(fit.receptance_fitted)),
                    "-", label="fitted model")
        _finish(ax, "Frequency (Hz)", "Point receptance (dB re 1 m/N)",
                f"Receptance: rms residual {fit.rms_db['receptance']:.2f} dB")
