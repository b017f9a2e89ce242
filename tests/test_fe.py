"""Cross-check railtune's track receptance against an independent FE model.

The FE model (:mod:`fe_model`) meshes the rail with beam elements, models every
sleeper and damper mass as its own degree of freedom joined by complex springs,
and terminates the rail beyond the end sleepers by the exact dynamic stiffness
of a semi-infinite free beam.  It shares no formula with railtune, so agreement
checks railtune's free-rail Green's function (wavenumbers, amplitudes and the
wave branch above the Timoshenko cut-on), its support and damper dynamic
stiffnesses and its wave engine all at once.

The Timoshenko element used for the tracks is the hierarchical element of
degree 3 (error O(h^6)); the interdependent interpolation element (IIE, exact
static stiffness) converges only as O(h^2) in dynamics and is checked for that
rate separately.  The brief's acceptance tolerance is 0.5 %; the measured
agreement is about 1e-5 (at most 3e-5, at 2 kHz, where the FE discretisation
error is largest), so the track tests assert the stricter ``TIGHT = 1e-4``.
"""

from __future__ import annotations

import dataclasses
import itertools
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from fe_model import (
    FETrack,
    RailBeam,
    beam_element,
    semi_infinite_stiffness,
)
from paper_values import PAPER_DAMPER as PAPER_DAMPER_VALUES
from paper_values import PAPER_RAIL, PAPER_SUPPORT, SPACING

from railtune.model.dampers import (
    Mounting,
    OneMassDamper,
    ParallelDamper,
    ThreeMassDamper,
    TwoMassDamper,
)
from railtune.model.rail import Rail
from railtune.model.support import Support
from railtune.model.track import Track

ACCEPT = 5e-3  # the brief's tolerance, |fe - rt| / |rt|
TIGHT = 1e-4  # what the FE model actually supports at 8 elements per bay

RAIL = PAPER_RAIL
SUPPORT = Support(**PAPER_SUPPORT)
PAPER_DAMPER = TwoMassDamper(**PAPER_DAMPER_VALUES)
ONE_MASS = OneMassDamper(m1=7.164, k1=100e6, eta1=0.3)
# the paper's 7.164 kg in three masses (modes 195, 483, 1147 Hz; reversed 137, 569, 1390 Hz)
# and in three absorbers (252, 551, 1194 Hz)
THREE_MASS = ThreeMassDamper(m1=2.0, m2=2.5, m3=2.664, k1=80e6, k2=20e6, k3=6e6,
                             eta1=0.3, eta2=0.2, eta3=0.25)
PARALLEL = ParallelDamper(masses=(2.0, 2.5, 2.664), stiffnesses=(5e6, 30e6, 150e6),
                          loss_factors=(0.3, 0.2, 0.25))

# 50-2000 Hz, log-spaced, plus a dense band around the pinned-pinned resonance.
FREQ = np.union1d(np.geomspace(50.0, 2000.0, 100), np.linspace(900.0, 1060.0, 33))


def rail(**changes: object) -> Rail:
    return Rail(**{**RAIL, **changes})


def beam(**changes: object) -> RailBeam:
    return RailBeam(**{**RAIL, **changes})


def track(sleepers: int, damper: object = None, **rail_changes: object) -> Track:
    return Track(
        rail=rail(**rail_changes),
        support=SUPPORT,
        spacing=SPACING,
        sleepers=sleepers,
        damper=damper,
    )


def relative_error(fe: np.ndarray, rt: np.ndarray) -> np.ndarray:
    """Return |fe - rt| / |rt| elementwise."""
    return np.abs(fe - rt) / np.abs(rt)


def compare(
    tr: Track,
    frequency: np.ndarray,
    force_x: float,
    response_x: list[float],
    *,
    method: str = "wave",
    **fe_options: object,
) -> np.ndarray:
    """Return the relative error of railtune against FE, shape (n_freq, n_resp)."""
    rt = tr.receptance(frequency, force_x, response_x, method=method)
    fe = FETrack.from_track(tr, **fe_options).receptance(frequency, force_x, response_x)
    return relative_error(fe, rt)


def report(label: str, err: np.ndarray, frequency: np.ndarray) -> None:
    """Print the worst error and where it occurs (shown with ``pytest -s``)."""
    i, j = np.unravel_index(np.argmax(err), err.shape)
    print(f"\n{label}: max rel error {err.max():.3e} at {frequency[i]:.1f} Hz, response {j}")


# --- the element ------------------------------------------------------------


def test_euler_bernoulli_element_is_the_hermite_cubic() -> None:
    ell = 0.07
    b = beam(timoshenko=False)
    k, m = beam_element(ell, b)
    ei, mass = b.ei, b.mass_per_length
    k_ref = (
        ei
        / ell**3
        * np.array(
            [
                [12, 6 * ell, -12, 6 * ell],
                [6 * ell, 4 * ell**2, -6 * ell, 2 * ell**2],
                [-12, -6 * ell, 12, -6 * ell],
                [6 * ell, 2 * ell**2, -6 * ell, 4 * ell**2],
            ]
        )
    )
    m_ref = (
        mass
        * ell
        / 420
        * np.array(
            [
                [156, 22 * ell, 54, -13 * ell],
                [22 * ell, 4 * ell**2, 13 * ell, -3 * ell**2],
                [54, 13 * ell, 156, -22 * ell],
                [-13 * ell, -3 * ell**2, -22 * ell, 4 * ell**2],
            ]
        )
    )
    np.testing.assert_allclose(k, k_ref, rtol=1e-12, atol=1e-12 * np.abs(k_ref).max())
    np.testing.assert_allclose(m, m_ref, rtol=1e-12, atol=1e-12 * np.abs(m_ref).max())


def test_iie_matches_closed_form() -> None:
    """The IIE stiffness and a mass entry against Friedman & Kosmatka (1993)."""
    ell = 0.1
    b = beam()
    k, m = beam_element(ell, b, element="iie")
    phi = 12 * b.ei / (b.kga * ell**2)
    k_ref = (
        b.ei
        / ((1 + phi) * ell**3)
        * np.array(
            [
                [12, 6 * ell, -12, 6 * ell],
                [6 * ell, (4 + phi) * ell**2, -6 * ell, (2 - phi) * ell**2],
                [-12, -6 * ell, 12, -6 * ell],
                [6 * ell, (2 - phi) * ell**2, -6 * ell, (4 + phi) * ell**2],
            ]
        )
    )
    np.testing.assert_allclose(k, k_ref, rtol=1e-12, atol=1e-12 * np.abs(k_ref).max())
    m11 = b.mass_per_length * ell * (70 * phi**2 + 147 * phi + 78) / (210 * (1 + phi) ** 2)
    m11 += b.rho_i * 36 / (30 * (1 + phi) ** 2 * ell)
    assert m[0, 0] == pytest.approx(m11, rel=1e-12)


@pytest.mark.parametrize("degree", [3, 4])
def test_hierarchical_element_condenses_to_the_exact_static_stiffness(degree: int) -> None:
    ell = 0.08
    b = beam()
    k, m = beam_element(ell, b, degree=degree)
    condensed = k[:4, :4] - k[:4, 4:] @ np.linalg.solve(k[4:, 4:], k[4:, :4])
    k_iie, _ = beam_element(ell, b, element="iie")
    np.testing.assert_allclose(condensed, k_iie, rtol=1e-10, atol=1e-10 * np.abs(k_iie).max())
    translation = np.zeros(k.shape[0])
    translation[[0, 2]] = 1.0
    rotation = np.zeros(k.shape[0])
    rotation[:4] = [-ell / 2, 1.0, ell / 2, 1.0]
    assert np.abs(k @ translation).max() < 1e-9 * np.abs(k).max()
    assert np.abs(k @ rotation).max() < 1e-9 * np.abs(k).max()
    assert translation @ m @ translation == pytest.approx(b.mass_per_length * ell, rel=1e-12)


# --- the absorbing end ------------------------------------------------------


@pytest.mark.parametrize("timoshenko", [True, False])
def test_semi_infinite_ends_are_mirror_images(timoshenko: bool) -> None:
    omega = 2 * np.pi * np.array([50.0, 980.0, 2000.0, 6300.0])
    b = beam(timoshenko=timoshenko)
    right = semi_infinite_stiffness(omega, b, "right")
    left = semi_infinite_stiffness(omega, b, "left")
    mirror = np.diag([1.0, -1.0])
    np.testing.assert_allclose(left, mirror @ right @ mirror, rtol=1e-10, atol=0)


def test_power_flow_rule_is_the_limit_of_small_damping() -> None:
    """Undamped waves chosen by power flow = the eta -> 0+ limit (radiation condition)."""
    omega = 2 * np.pi * np.array([100.0, 2000.0, 5900.0, 6200.0, 6500.0, 9000.0])
    undamped = semi_infinite_stiffness(omega, beam(), "right")
    damped = semi_infinite_stiffness(omega, beam(loss_factor=1e-7), "right")
    assert np.abs(damped - undamped).max() < 1e-5 * np.abs(undamped).max()


@pytest.mark.parametrize("overhang", [0.05, 0.6, 2.0])
def test_free_euler_bernoulli_rail_matches_the_analytic_receptance(overhang: float) -> None:
    frequency = np.array([50.0, 500.0, 2000.0])
    b = beam(timoshenko=False)
    fe = FETrack(b, (), -overhang, overhang, 0.02).receptance(frequency, 0.0, 0.0)[:, 0]
    k = ((2 * np.pi * frequency) ** 2 * b.mass_per_length / b.ei) ** 0.25
    exact = -(1 + 1j) / (4 * b.ei * k**3)
    assert relative_error(fe, exact).max() < 1e-6


def test_free_timoshenko_rail_matches_railtune_free_waves() -> None:
    """Check railtune's Green's function, including the branch choice above cut-on."""
    r = rail()
    assert 5900.0 < r.cut_on_frequency < 6100.0
    frequency = np.array([50.0, 500.0, 2000.0, 5000.0, 6200.0, 6350.0, 6500.0])
    distance = np.array([0.0, 0.3, 2.0])
    fe = FETrack(beam(), (), -1.0, 3.0, 0.0375, degree=4).receptance(frequency, 0.0, distance)
    rt = r.free_waves(frequency).receptance(distance)
    err = relative_error(fe, rt)
    report("free Timoshenko rail", err, frequency)
    assert err.max() < 1e-6


# --- the track ----------------------------------------------------------------


@pytest.mark.parametrize("method", ["wave", "dense"])
@pytest.mark.parametrize("damped", [False, True], ids=["bare", "paper-damper"])
def test_paper_track(damped: bool, method: str) -> None:
    """Point receptance at the centre mid-bay and two transfer receptances."""
    tr = track(20, PAPER_DAMPER if damped else None)
    x0 = tr.centre_mid_bay
    response = [x0, x0 + 3 * SPACING, x0 + 2.5 * SPACING]  # mid-bay, 3 bays on, sleeper
    err = compare(tr, FREQ, x0, response, method=method, elements_per_bay=8)
    report(f"paper track, {'damped' if damped else 'bare'}, {method}", err, FREQ)
    assert err.max() < TIGHT < ACCEPT


def test_pinned_pinned_peak_is_resolved() -> None:
    """The bare track's mid-bay peak near 980 Hz is in the band and agrees there.

    The peak of the truncated track sits a little below the infinite track's
    (959.5 Hz for 20 sleepers, 978 Hz for 60; the Timoshenko pinned-pinned
    frequency of a 0.595 m span is 982.5 Hz); both models agree on it.
    """
    tr = track(20)
    x0 = tr.centre_mid_bay
    band = np.linspace(900.0, 1060.0, 161)
    rt = tr.receptance(band, x0, [x0])[:, 0]
    peak = band[np.argmax(np.abs(rt))]
    assert 950.0 < peak < 1010.0
    fe = FETrack.from_track(tr, elements_per_bay=8).receptance(band, x0, [x0])[:, 0]
    err = relative_error(fe, rt)
    near = np.abs(band - peak) <= 0.03 * peak
    print(f"\npinned-pinned peak {peak:.1f} Hz: max rel error within 3 % {err[near].max():.3e}")
    assert err[near].max() < TIGHT


def test_mesh_refinement_hierarchical() -> None:
    """Error falls monotonically, at about the O(h^6) rate, with elements per bay."""
    tr = track(16, PAPER_DAMPER)
    x0 = tr.centre_mid_bay
    response = [x0, x0 + 3 * SPACING]
    errors = [compare(tr, FREQ, x0, response, elements_per_bay=n).max() for n in (4, 8, 16)]
    print("\nrefinement 4/8/16 elements per bay:", ", ".join(f"{e:.3e}" for e in errors))
    assert errors[0] > errors[1] > errors[2]
    assert errors[0] / errors[1] > 16 and errors[1] / errors[2] > 16
    assert errors[2] < TIGHT


def test_mesh_refinement_interdependent_element() -> None:
    """The 4-DOF IIE converges too, but only as O(h^2) (constant shear strain)."""
    tr = track(12, PAPER_DAMPER)
    x0 = tr.centre_mid_bay
    response = [x0, x0 + 3 * SPACING]
    frequency = FREQ[::3]
    errors = [
        compare(tr, frequency, x0, response, elements_per_bay=n, element="iie").max()
        for n in (16, 32, 64)
    ]
    print("\nIIE refinement 16/32/64 elements per bay:", ", ".join(f"{e:.3e}" for e in errors))
    assert errors[0] > errors[1] > errors[2]
    for coarse, fine in itertools.pairwise(errors):
        assert 3.5 < coarse / fine < 4.5
    assert errors[2] < ACCEPT


CASES = {
    "m2-on-rail": dict(damper=dataclasses.replace(PAPER_DAMPER, mounting=Mounting.M2_ON_RAIL)),
    "one-mass": dict(damper=ONE_MASS),
    "three-mass-m1-on-rail": dict(damper=THREE_MASS),
    "three-mass-m3-on-rail": dict(damper=dataclasses.replace(THREE_MASS,
                                                             mounting=Mounting.M3_ON_RAIL)),
    "parallel-3": dict(damper=PARALLEL),
    "force-over-sleeper": dict(damper=PAPER_DAMPER, force="sleeper"),
    "force-off-centre": dict(damper=PAPER_DAMPER, force="off-centre"),
    "rail-loss-0.02": dict(damper=PAPER_DAMPER, loss_factor=0.02),
    "euler-bernoulli": dict(damper=PAPER_DAMPER, theory="euler-bernoulli"),
    "euler-bernoulli-bare": dict(damper=None, theory="euler-bernoulli"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_track_variants(case: str) -> None:
    """Mountings, damper models, force positions, rail damping, beam theory.

    The Euler-Bernoulli rail uses the cubic Hermite element, whose error falls
    as O(h^4) (not O(h^6)); 16 elements per bay keep it below ``TIGHT`` too.
    """
    spec = dict(CASES[case])
    damper = spec.pop("damper")
    force = spec.pop("force", "mid-bay")
    tr = track(16, damper, **spec)
    if force == "sleeper":
        x0 = tr.centre_sleeper
        response = [x0, x0 + 0.5 * SPACING, x0 - 4 * SPACING]
    elif force == "off-centre":
        x0 = 2.3 * SPACING
        response = [x0, 0.0, tr.centre_mid_bay, tr.length]
    else:
        x0 = tr.centre_mid_bay
        response = [x0, x0 + 3 * SPACING, x0 - 2.5 * SPACING]
    per_bay = 16 if spec.get("theory") == "euler-bernoulli" else 8
    err = compare(tr, FREQ, x0, response, elements_per_bay=per_bay)
    report(case, err, FREQ)
    assert err.max() < TIGHT
    if isinstance(damper, (ThreeMassDamper, ParallelDamper)):
        assert err.max() < 1e-5  # measured 6.3e-6 at 2 kHz, as for the two-mass damper


@pytest.mark.parametrize("damped", [False, True], ids=["bare", "paper-damper"])
def test_above_cut_on(damped: bool) -> None:
    """6.2-6.5 kHz, above the Timoshenko cut-on (~6.0 kHz), undamped rail.

    Both wave pairs propagate here; a wrong branch for the second wave in
    railtune would send it in from infinity and fail by O(1).  The FE model
    chooses its outgoing waves by power flow.  A fine mesh (16 elements per bay
    of degree 4) keeps the FE error far below the tolerance.
    """
    tr = track(6, PAPER_DAMPER if damped else None)
    assert tr.rail.cut_on_frequency < 6200.0
    frequency = np.linspace(6200.0, 6500.0, 31)
    x0 = tr.centre_mid_bay
    response = [x0, x0 + SPACING, 0.0, tr.length]
    err = compare(tr, frequency, x0, response, elements_per_bay=16, degree=4)
    report(f"above cut-on, {'damped' if damped else 'bare'}", err, frequency)
    assert err.max() < TIGHT


MULTI_MASS = {name: CASES[name]["damper"]
              for name in ("three-mass-m1-on-rail", "three-mass-m3-on-rail", "parallel-3")}


@pytest.mark.parametrize("name", list(MULTI_MASS))
def test_multi_mass_dampers_wave_engine_equals_the_dense_solve(name: str) -> None:
    """The wave engine against the dense eq-(35) solve, three-mass and parallel dampers."""
    tr = track(16, MULTI_MASS[name])
    x0 = tr.centre_mid_bay
    response = [x0, x0 + 3 * SPACING, x0 - 2.5 * SPACING]
    wave = tr.receptance(FREQ, x0, response)
    dense = tr.receptance(FREQ, x0, response, method="dense")
    err = relative_error(dense, wave)
    report(f"{name}: wave vs dense", err, FREQ)
    assert err.max() < 1e-9
