"""From relaxed weights to a physical damper: candidates, projection, repair."""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np
import scipy.linalg
import scipy.optimize

from railtune.core.errors import RailtuneError
from railtune.model.dampers import (
    OneMassDamper,
    TwoMassDamper,
)
from railtune.tuning.relaxation.grid import fixed_or_bounds, mass_names
from railtune.tuning.relaxation.linearise import Linearisation
from railtune.tuning.spec import TuningSpec


def weight_clusters(grid_hz: np.ndarray, w: np.ndarray) -> list[tuple[float, float]]:
    """Group the weights around their local maxima: (frequency Hz, mass kg), heaviest first.

    Every grid point with weight goes to the nearest local maximum of its run of
    non-zero weights; neighbouring maxima (plateaus) merge.  A cluster's
    frequency is the weight-averaged log frequency.
    """
    if w.max() <= 0:
        return []
    active = w > 1e-3 * w.max()
    n = w.size
    peaks = [j for j in range(n) if active[j] and (j == 0 or w[j] >= w[j - 1])
             and (j == n - 1 or w[j] >= w[j + 1])]
    peaks = [j for i, j in enumerate(peaks) if i == 0 or j - peaks[i - 1] > 1]
    run = np.cumsum(np.r_[0, np.diff(active.astype(int)) != 0])  # run label of each point
    members: dict[int, list[int]] = {p: [] for p in peaks}
    for j in np.flatnonzero(active):
        near = [p for p in peaks if run[p] == run[j]]
        members[min(near, key=lambda p: (abs(p - j), -w[p]))].append(int(j))
    out = []
    for idx in members.values():
        m = float(w[idx].sum())
        out.append((float(np.exp(np.sum(w[idx] * np.log(grid_hz[idx])) / m)), m))
    return sorted(out, key=lambda c: -c[1])


def clip_into(value: float, bounds: tuple[float | None, float | None] | None) -> float:
    """Return ``value`` moved just inside ``(lower, upper)`` (either may be None)."""
    if bounds is None:
        return value
    lo, hi = bounds
    if lo is not None:
        value = max(value, lo * (1 + 1e-9))
    if hi is not None:
        value = min(value, hi * (1 - 1e-9))
    return value


def fit_masses(spec: TuningSpec, masses: dict[str, float]) -> dict[str, float]:
    """Clip masses into their bounds (fixed ones stay) and scale them into the budget."""
    bounds = {m: fixed_or_bounds(spec, m) for m in masses}
    out = {m: float(np.clip(v, *bounds[m])) for m, v in masses.items()}
    budget = spec.constraints.total_mass_max
    if budget is not None and sum(out.values()) > budget:
        floor = sum(bounds[m][0] for m in out)
        share = (budget * (1 - 1e-9) - floor) / (sum(out.values()) - floor)
        out = {m: bounds[m][0] + (v - bounds[m][0]) * share for m, v in out.items()}
    return out


def min_ratio(ma: float, mb: float) -> float:
    """Smallest f_high / f_low of a chain rail - ka - ma - kb - mb (equal roots)."""
    mu = 1 + mb / ma
    x = (2 * mu - 1) + math.sqrt((2 * mu - 1) ** 2 - 1)
    return math.sqrt(x)


def target_pairs(spec: TuningSpec, f_low: float, f_high: float, ma: float, mb: float
                  ) -> list[tuple[float, float]]:
    """Realisable (f_low, f_high) near the targets and inside the frequency bounds."""
    c = spec.constraints
    lo_b, hi_b = c.natural_frequency_low, c.natural_frequency_high
    f_low, f_high = clip_into(f_low, lo_b), clip_into(f_high, hi_b)
    ratio = min_ratio(ma, mb) * 1.001
    if f_high / f_low >= ratio:
        return [(f_low, f_high)]
    g = math.sqrt(f_low * f_high)
    options = [(g / math.sqrt(ratio), g * math.sqrt(ratio)), (f_low, f_low * ratio),
               (f_high / ratio, f_high)]
    return [(a, b) for a, b in options
            if clip_into(a, lo_b) == a and clip_into(b, hi_b) == b][:1]


def loss_factors(spec: TuningSpec, damper) -> dict[str, float]:
    """Return the damper's loss factors, free ones at their midpoint."""
    free = {v.name: v for v in spec.variables}
    names = ("eta1",) if isinstance(damper, OneMassDamper) else ("eta1", "eta2")
    return {n: free[n].midpoint if n in free else getattr(damper, n) for n in names}


def project_into_box(spec: TuningSpec, damper):
    """Return the spec's damper with the free parameters of ``damper`` clipped."""
    return spec.damper({v.name: float(np.clip(getattr(damper, v.name), v.lower, v.upper))
                        for v in spec.variables})


def mass_options(spec: TuningSpec, total: float, midpoint, splits: tuple[float, ...]
                  ) -> list[dict[str, float]]:
    """Damper masses to try: fixed ones, or ``total`` split as ``splits`` (m1 share)."""
    base = spec.scenarios[0].case.track.damper
    names = mass_names(base)
    if not any(v.name in names for v in spec.variables):
        return [{n: getattr(base, n) for n in names}]
    if len(names) == 1:
        options = [{"m1": total}, {"m1": midpoint.m1}]
    else:
        options = [{"m1": total * r, "m2": total * (1 - r)} for r in splits]
        options.append({"m1": midpoint.m1, "m2": midpoint.m2})
    return [fit_masses(spec, m) for m in options]


def eta_options(spec: TuningSpec) -> list[dict[str, float]]:
    """Loss factors to try: the spec's, free ones at their midpoint and at their maximum."""
    base = spec.scenarios[0].case.track.damper
    mid = loss_factors(spec, base)
    free = [v for v in spec.variables if v.name in mid]
    if not free:
        return [mid]
    return [mid, {**mid, **{v.name: v.upper for v in free}}]


def build_dampers(spec: TuningSpec, targets: tuple[float, ...], masses: dict[str, float],
           etas: dict[str, float]) -> list:
    """Dampers with blocked-rail natural frequencies ``targets`` (Hz), projected on the box.

    The targets are first moved into the natural-frequency bounds (and, for a
    two-mass damper, spread until the chain can have them); the stiffnesses
    then follow from the masses.
    """
    base = spec.scenarios[0].case.track.damper
    if isinstance(base, OneMassDamper):
        f = clip_into(targets[0], spec.constraints.natural_frequency_low)
        return [project_into_box(spec, OneMassDamper(k1=masses["m1"] * (2 * math.pi * f) ** 2,
                                             **masses, **etas))]
    placed = dataclasses.replace(base, **masses)
    ma, mb = (placed.values()[m] for m in placed.mass_names)
    out = []
    for f_low, f_high in target_pairs(spec, targets[0], targets[-1], ma, mb):
        try:
            dampers = TwoMassDamper.from_frequency_pair(
                f_low=f_low, f_high=f_high, **masses, **etas, mounting=base.mounting)
        except RailtuneError:
            continue
        out += [project_into_box(spec, d) for d in dampers]
    return out


def cluster_candidates(spec: TuningSpec, clusters, total: float, midpoint) -> list:
    """Dampers whose modes sit at the dominant clusters of the relaxed weights.

    A two-mass damper takes each pair of the three heaviest clusters as
    (f_low, f_high); with free masses the splits whose modal masses best match
    the clusters' are kept.  A single cluster is paired with the midpoint's
    other mode, or split in two around it.
    """
    base = spec.scenarios[0].case.track.damper
    etas = loss_factors(spec, base)
    if isinstance(base, OneMassDamper):
        return [d for f, _ in clusters[:3]
                for masses in mass_options(spec, total, midpoint, ())
                for d in build_dampers(spec, (f,), masses, etas)]
    pairs = []
    for a, b in itertools.combinations(clusters[:3], 2):
        (f_low, m_low), (f_high, m_high) = sorted([a, b])
        pairs.append((f_low, f_high, m_low / (m_low + m_high)))
    if len(clusters) == 1:
        f = clusters[0][0]
        low, high = midpoint.natural_frequencies()
        pairs += [(f / 1.5, f * 1.5, 0.5), (min(f, low), max(f, high), 0.5)]
    free_mass = any(v.name in ("m1", "m2") for v in spec.variables)
    out = []
    for f_low, f_high, low_share in pairs:
        scored = []
        for masses in mass_options(spec, total, midpoint, (0.2, 0.35, 0.5, 0.65, 0.8)):
            for d in build_dampers(spec, (f_low, f_high), masses, etas):
                modal = d.modes()[1]
                scored.append((abs(modal[0] / modal.sum() - low_share), d))
        scored.sort(key=lambda s: s[0])
        out += [d for _, d in (scored[:2] if free_mass else scored)]
    return out


def screen_candidates(spec: TuningSpec, grid_hz: np.ndarray, total: float, midpoint
                       ) -> list:
    """Dampers with modes on a coarse frequency grid: every pair, masses and loss factors."""
    base = spec.scenarios[0].case.track.damper
    free_mass = any(v.name in ("m1", "m2") for v in spec.variables)
    freqs = np.geomspace(grid_hz[0], grid_hz[-1], 16 if free_mass else 24)
    if isinstance(base, OneMassDamper):
        targets = [(f,) for f in np.geomspace(grid_hz[0], grid_hz[-1], grid_hz.size)]
    else:
        targets = list(itertools.combinations(freqs, 2))
    return [d for masses in mass_options(spec, total, midpoint, (0.25, 0.5, 0.75))
            for etas in eta_options(spec) for t in targets
            for d in build_dampers(spec, t, masses, etas)]


def aggregate_merit(spec: TuningSpec, values: list[float]) -> float:
    """Return the merit from per-scenario values, as :meth:`TuningSpec.merit` does."""
    if spec.aggregate == "mean":
        value = float(np.mean(values))
    else:
        value = float(min(values) if spec.objective.maximise else max(values))
    return -value if spec.objective.maximise else value


def linear_merit(spec: TuningSpec, lins: list[Linearisation], damper) -> float:
    """Return the merit of ``damper`` on the linearised receptances (a cheap estimate)."""
    values = [spec.objective.evaluate(lin.frequency,
                                      lin.receptance(damper.dynamic_stiffness(lin.frequency)),
                                      lin.spacing) for lin in lins]
    return aggregate_merit(spec, values)


def candidate_key(spec: TuningSpec, damper) -> tuple[float, ...]:
    """Key telling candidates apart: their rounded (log) free parameters."""
    return tuple(round(math.log(getattr(damper, v.name)) if v.log else getattr(damper, v.name),
                       7) for v in spec.variables)


def distinct_feasible(spec: TuningSpec, dampers: list) -> list:
    """Return the feasible ``dampers``, each distinct one once, in order."""
    seen, out = set(), []
    for d in dampers:
        key = candidate_key(spec, d)
        if key not in seen and spec.feasible(d):
            seen.add(key)
            out.append(d)
    return out


def repair_into_constraints(spec: TuningSpec, damper):
    """Return the feasible damper nearest ``damper`` in the scaled variables, or None.

    A small SLSQP problem on the constraint margins only (natural frequencies
    and mass: no receptance is evaluated).
    """
    if spec.feasible(damper):
        return damper
    z0 = spec.scaled(damper)
    if spec.constraints.margins(damper).size == 0:
        return None
    result = scipy.optimize.minimize(
        lambda z: float(np.sum((z - z0) ** 2)), z0, jac=lambda z: 2 * (z - z0),
        method="SLSQP", bounds=[(0.0, 1.0)] * z0.size,
        constraints=[{"type": "ineq",
                      "fun": lambda z: spec.constraints.margins(
                          spec.damper_from_scaled(z)) - 1e-7}],
        options={"maxiter": 200, "ftol": 1e-12})
    repaired = spec.damper_from_scaled(result.x)
    return repaired if spec.feasible(repaired) else None


def box_points(spec: TuningSpec, levels: int) -> list:
    """Dampers on a grid of ``levels`` per scaled variable (at most ~100 points)."""
    n = len(spec.variables)
    while levels > 2 and levels**n > 100:
        levels -= 1
    z = (np.arange(levels) + 0.5) / levels
    return [spec.damper_from_scaled(np.array(p)) for p in itertools.product(z, repeat=n)]
