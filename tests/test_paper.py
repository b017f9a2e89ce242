"""The paper's reported numbers, reproduced from its stated parameters."""

import dataclasses

import numpy as np
import pytest
from paper_values import PAPER_DAMPER
from scipy.signal import argrelmax

import railtune
from railtune.model.dampers import (
    Mounting,
    TwoMassDamper,
    chain_stiffness,
    paper_eq37_natural_frequencies,
    paper_eq39_stiffnesses,
)


@pytest.fixture(scope="module")
def tracks(problems_dir):
    return {
        d: railtune.load_problem(problems_dir / f"paper-d{d}-damped.toml").track
        for d in (595, 544)
    }


@pytest.mark.parametrize(("spacing_mm", "ppr_hz"), [(595, 982.0), (544, 1136.0)])
def test_pinned_pinned_resonance_on_1hz_grid(tracks, spacing_mm, ppr_hz):
    """Paper sec. 3: PPR at 982 Hz (595 mm) and 1136 Hz (544 mm)."""
    assert railtune.ppr_frequency(tracks[spacing_mm]) == ppr_hz


@pytest.mark.parametrize(("spacing_mm", "expected"), [(595, (92, 355)), (544, (93, 368))])
def test_track_resonances(tracks, spacing_mm, expected):
    """The two track resonances the paper puts at "approx. 94 Hz and 379 Hz".

    With the 49E1 section values (I = 1816 cm^4, A from m / 7850) railtune gets
    92/355 Hz at 595 mm and 93/368 Hz at 544 mm at the mid-bay.  The paper does
    not state I or A, and quotes one pair for both spacings although its text says
    the peaks move down as the spacing grows, which ours do; the 3-6 % gap in the
    upper resonance is recorded here, not hidden.
    """
    bare = tracks[spacing_mm].bare()
    f = np.arange(40.0, 600.0)
    mag = np.abs(bare.receptance(f, bare.centre_mid_bay, bare.centre_mid_bay)[:, 0])
    peaks = tuple(f[argrelmax(mag)[0]])
    assert peaks == pytest.approx(expected, abs=1.0)


@pytest.mark.parametrize("spacing_mm", [595, 544])
def test_damper_lowers_receptance_at_ppr(tracks, spacing_mm):
    track = tracks[spacing_mm]
    ppr = railtune.ppr_frequency(track)
    x0 = track.centre_mid_bay
    damped = abs(track.receptance([ppr], x0, x0)[0, 0])
    bare = abs(track.bare().receptance([ppr], x0, x0)[0, 0])
    assert 20 * np.log10(bare / damped) > 20.0  # about 30 dB for the paper's damper


def test_eq37_belongs_to_the_reversed_chain():
    """Paper eq (37) gives 139/859 Hz; the eq-(6) chain has 189.8/628.3 Hz."""
    damper = TwoMassDamper(**PAPER_DAMPER)
    reversed_ = dataclasses.replace(damper, mounting=Mounting.M2_ON_RAIL)
    paper = paper_eq37_natural_frequencies(3.65, 3.514, 50.63e6, 5.617e6)
    assert paper == pytest.approx((138.9, 858.8), abs=0.1)
    assert damper.natural_frequencies() == pytest.approx((189.8, 628.3), abs=0.05)
    assert reversed_.natural_frequencies() == pytest.approx(paper, rel=1e-12)


def test_eq39_belongs_to_the_reversed_chain():
    """Eq (39) turns 500/1300 Hz into 88.49/95.44 MN/m, exact only for m2-on-rail."""
    k1, k2 = paper_eq39_stiffnesses(500.0, 1300.0, 3.65, 3.514)
    assert (k1, k2) == pytest.approx((88.49e6, 95.44e6), rel=1e-4)
    chain6 = TwoMassDamper(**{**PAPER_DAMPER, "k1": k1, "k2": k2})
    assert chain6.natural_frequencies() == pytest.approx((495.8, 1310.9), abs=0.05)
    inverse = TwoMassDamper.from_frequency_pair(
        f_low=500.0, f_high=1300.0, m1=3.65, m2=3.514, eta1=0.35, eta2=0.25,
        mounting=Mounting.M2_ON_RAIL,
    )
    assert (inverse[0].k1, inverse[0].k2) == pytest.approx((k1, k2), rel=1e-12)


@pytest.mark.parametrize("mounting", TwoMassDamper.mountings)
def test_inverse_gives_the_target_frequencies(mounting):
    solutions = TwoMassDamper.from_frequency_pair(
        f_low=420.0, f_high=1500.0, m1=2.0, m2=5.0, eta1=0.2, eta2=0.2, mounting=mounting
    )
    assert len(solutions) == 2
    for damper in solutions:
        assert damper.natural_frequencies() == pytest.approx((420.0, 1500.0), rel=1e-10)


def test_inverse_refuses_unreachable_frequencies():
    with pytest.raises(railtune.RailtuneError, match="spread them further apart"):
        TwoMassDamper.from_frequency_pair(
            f_low=1000.0, f_high=1001.0, m1=3.0, m2=3.0, eta1=0.1, eta2=0.1
        )


def test_damper_stiffness_equals_paper_eqs_22_25():
    """The chain formula against eqs (22), (25) typed in as printed."""
    f = np.geomspace(20.0, 6000.0, 50)
    w = 2 * np.pi * f
    k1 = 50.63e6 * (1 + 0.35j)
    k2 = 5.617e6 * (1 + 0.25j)
    m1, m2 = 3.65, 3.514
    big_k1 = k1 * (-(w**2) * m2 + k2)
    big_k2 = w**4 * m1 * m2 - w**2 * (k2 * m1 + (k1 + k2) * m2) + k1 * k2
    np.testing.assert_allclose(
        TwoMassDamper(**PAPER_DAMPER).dynamic_stiffness(f), k1 * (1 - big_k1 / big_k2),
        rtol=1e-12,
    )


def test_support_stiffness_equals_paper_eq25():
    f = np.geomspace(20.0, 6000.0, 50)
    w = 2 * np.pi * f
    kr, kb = 120e6 * (1 + 0.3j), 60e6 * (1 + 0.6j)
    support = railtune.Support(pad_stiffness=120e6, pad_loss_factor=0.3, sleeper_mass=131.0,
                               ballast_stiffness=60e6, ballast_loss_factor=0.6)
    np.testing.assert_allclose(
        support.dynamic_stiffness(f), kr * (1 - kr / (-(w**2) * 131.0 + kr + kb)), rtol=1e-12
    )


def test_one_mass_damper_is_a_two_mass_damper_with_a_negligible_second_mass():
    f = np.geomspace(20.0, 6000.0, 40)
    one = railtune.OneMassDamper(m1=5.0, k1=200e6, eta1=0.3)
    # below the plausibility table's floor (1 g, 100 N/m), so on the chain formula itself
    omega = 2 * np.pi * f
    two = chain_stiffness(omega, (200e6 * (1 + 0.3j), 1e-6), (5.0, 1e-12))
    np.testing.assert_allclose(one.dynamic_stiffness(f), two, rtol=1e-9)
    assert one.natural_frequencies()[0] == pytest.approx(np.sqrt(200e6 / 5.0) / (2 * np.pi))


def test_pinned_pinned_frequency_closed_form_euler_bernoulli(tracks):
    """EB: (pi/d)^2 sqrt(EI/m) / (2 pi); the Timoshenko value is lower (shear, rotary inertia)."""
    rail = dataclasses.replace(tracks[595].rail, theory="euler-bernoulli")
    ei, m, d = 210e9 * 1.816e-5, 49.3, 0.595
    expected = (np.pi / d) ** 2 * np.sqrt(ei / m) / (2 * np.pi)
    assert railtune.pinned_pinned_frequency(rail, d) == pytest.approx(expected, rel=1e-6)
    assert railtune.pinned_pinned_frequency(tracks[595].rail, d) < 0.81 * expected
