"""Limits, reciprocity and independent references for the track receptance.

The references here are derived in this file:

* The free (or continuously supported) Timoshenko rail by Fourier transform.
  With ``d/dx -> -i k`` the rail equations
  ``kGA (W'' - Theta') + M W = -F delta``, ``EI Theta'' + kGA (W' - Theta)
  + rho I w^2 Theta = 0`` (``M = m w^2 - s`` for a foundation of stiffness s per
  unit length) give ``W~ = F (q k^2 - p) / D(k)`` with ``q = EI / kGA``,
  ``p = rho I w^2 / kGA - 1`` and ``D = EI k^4 + b k^2 + c``,
  ``b = -(M q + rho I w^2)``, ``c = M p``.  Partial fractions in ``k^2`` and
  ``(1/2 pi) int exp(-i k x) / (k^2 - k_b^2) dk = -i exp(-i k_b |x|) / (2 k_b)``
  (Im k_b < 0) give ``alpha = sum_b A_b exp(-i k_b |x|)`` with
  ``A_b = -i (q X_b - p) / (2 k_b EI (X_b - X_other))``, ``X_b = k_b^2``.  An
  undamped (real) k_b takes the sign of its group velocity,
  ``dX/dw = -(D_w) / (D_X)``.  Evaluated in mpmath at 40 digits.
* The support and damper stiffnesses from the paper's eqs (25) and (22).
* The paper's dense eq (35) assembled and solved in mpmath.
"""

from __future__ import annotations

import dataclasses

import mpmath
import numpy as np
import pytest
from paper_values import PAPER_DAMPER, PAPER_RAIL, PAPER_SUPPORT, SPACING, UIC60_RAIL

from railtune.model.dampers import Mounting, OneMassDamper, TwoMassDamper
from railtune.model.rail import Rail
from railtune.model.support import Support
from railtune.model.track import Track

DIGITS = 40


def paper_track(sleepers: int = 30, *, damper: bool = True, rail_loss: float = 0.0,
                **support) -> Track:
    """Return the paper's UIC49 track (optionally with the paper's damper)."""
    return Track(
        rail=Rail(**PAPER_RAIL, loss_factor=rail_loss),
        support=Support(**{**PAPER_SUPPORT, **support}),
        spacing=SPACING,
        sleepers=sleepers,
        damper=TwoMassDamper(**PAPER_DAMPER) if damper else None,
    )


# --------------------------------------------------------------------------
# Independent closed forms (mpmath)
# --------------------------------------------------------------------------


def closed_form_waves(omega, ei, kga, rho_i, m, s=0):
    """Return wavenumbers and amplitudes of the rail's Green's function (mpmath).

    Parameters
    ----------
    omega : mpf
        Angular frequency, rad/s.
    ei, kga : mpc
        Complex bending stiffness (N m^2) and shear stiffness kappa G A (N).
    rho_i, m : mpf
        Rotary inertia per length (kg m) and mass per length (kg/m).
    s : mpc, optional
        Foundation stiffness per unit length, N/m^2 (0: the free rail).

    Returns
    -------
    tuple of list
        ``(k, A)`` with ``alpha(x) = sum_b A_b exp(-i k_b |x|)``, m/N.
    """
    w2 = omega**2
    big_m = m * w2 - s
    q = ei / kga
    p = rho_i * w2 / kga - 1
    b = -(big_m * q + rho_i * w2)
    c = big_m * p
    root = mpmath.sqrt(b * b - 4 * ei * c)
    xs = [(-b + root) / (2 * ei), (-b - root) / (2 * ei)]
    db = -2 * omega * (m * q + rho_i)
    dc = 2 * m * omega * p + big_m * 2 * omega * rho_i / kga
    ks = []
    for x in xs:
        k = mpmath.sqrt(x)
        if mpmath.im(k) > 0:
            k = -k
        if mpmath.im(k) == 0:  # undamped and propagating: outgoing = positive group velocity
            dx_domega = -(db * x + dc) / (2 * ei * x + b)
            k = mpmath.sqrt(x) * mpmath.sign(mpmath.re(dx_domega))
        ks.append(k)
    amps = [
        -1j * (q * xs[0] - p) / (2 * ks[0] * ei * (xs[0] - xs[1])),
        -1j * (q * xs[1] - p) / (2 * ks[1] * ei * (xs[1] - xs[0])),
    ]
    return ks, amps


def _mp_rail(rail_kw: dict, loss_factor: float):
    """Return (EI, kGA, rho I, m) of a rail in mpmath (parameters taken exactly)."""
    loss = 1 + 1j * mpmath.mpf(loss_factor)
    m = mpmath.mpf(rail_kw["mass_per_length"])
    i2 = mpmath.mpf(rail_kw["second_moment_of_area"])
    area = mpmath.mpf(rail_kw["area"])
    ei = mpmath.mpf(rail_kw["youngs_modulus"]) * i2 * loss
    kga = (mpmath.mpf(rail_kw["shear_coefficient"]) * mpmath.mpf(rail_kw["shear_modulus"])
           * area * loss)
    return ei, kga, m * i2 / area, m


def _mp_support_stiffness(omega, sup: dict):
    """Paper eq (25): k_t = k_r (1 - k_r / (-w^2 M_s + k_r + k_b))."""
    kr = mpmath.mpf(sup["pad_stiffness"]) * (1 + 1j * mpmath.mpf(sup["pad_loss_factor"]))
    kb = mpmath.mpf(sup["ballast_stiffness"]) * (1 + 1j * mpmath.mpf(sup["ballast_loss_factor"]))
    return kr * (1 - kr / (-(omega**2) * mpmath.mpf(sup["sleeper_mass"]) + kr + kb))


def _mp_damper_stiffness(omega, dmp: dict):
    """Paper eqs (22), (25): k_d = k_1 (1 - K_1 / K_2) for rail - k1 - m1 - k2 - m2."""
    m1, m2 = mpmath.mpf(dmp["m1"]), mpmath.mpf(dmp["m2"])
    k1 = mpmath.mpf(dmp["k1"]) * (1 + 1j * mpmath.mpf(dmp["eta1"]))
    k2 = mpmath.mpf(dmp["k2"]) * (1 + 1j * mpmath.mpf(dmp["eta2"]))
    w2 = omega**2
    big_k1 = k1 * (-w2 * m2 + k2)
    big_k2 = w2 * w2 * m1 * m2 - w2 * (k2 * m1 + (k1 + k2) * m2) + k1 * k2
    return k1 * (1 - big_k1 / big_k2)


def mp_dense_receptance(freq, rail_kw, rail_loss, sup, dmp, spacing, sleepers, force_x,
                        response_x):
    """Return the receptance by the paper's eq (35) solved in mpmath, m/N.

    ``(I + G K) W = g(s - x0)`` at the springs s (sleepers l_i = i d, dampers
    a_i = (i + 1/2) d), ``G_ij = g(s_i - s_j)``, then eq (33)
    ``alpha(x) = g(x - x0) - sum_j g(x - s_j) kappa_j W_j`` (g = free rail).

    Returns
    -------
    ndarray of complex, shape (n_freq, n_response)
    """
    out = np.empty((len(freq), len(response_x)), dtype=complex)
    with mpmath.workdps(DIGITS):
        ei, kga, rho_i, m = _mp_rail(rail_kw, rail_loss)
        d = mpmath.mpf(spacing)
        pos = [i * d for i in range(sleepers)]
        if dmp is not None:
            pos += [(i + mpmath.mpf(1) / 2) * d for i in range(sleepers - 1)]
        x0 = mpmath.mpf(force_x)
        for n_f, f in enumerate(freq):
            omega = 2 * mpmath.pi * mpmath.mpf(f)
            ks, amps = closed_form_waves(omega, ei, kga, rho_i, m)

            def green(r, ks=ks, amps=amps):
                r = abs(r)
                return amps[0] * mpmath.exp(-1j * ks[0] * r) + amps[1] * mpmath.exp(-1j * ks[1] * r)

            kappa = [_mp_support_stiffness(omega, sup)] * sleepers
            if dmp is not None:
                kappa += [_mp_damper_stiffness(omega, dmp)] * (sleepers - 1)
            n = len(pos)
            a = mpmath.matrix(n, n)
            rhs = mpmath.matrix(n, 1)
            for i in range(n):
                rhs[i] = green(pos[i] - x0)
                for j in range(n):
                    a[i, j] = (1 if i == j else 0) + green(pos[i] - pos[j]) * kappa[j]
            wj = mpmath.lu_solve(a, rhs)
            for n_x, x in enumerate(response_x):
                x = mpmath.mpf(x)
                val = green(x - x0) - mpmath.fsum(
                    green(x - pos[j]) * kappa[j] * wj[j] for j in range(n)
                )
                out[n_f, n_x] = complex(val)
    return out


def continuous_receptance(freq, rail_kw, stiffness_per_length, distance=0.0):
    """Return the continuously supported Timoshenko rail's receptance, m/N.

    Parameters
    ----------
    freq : array_like
        Frequencies, Hz.
    rail_kw : dict
        Rail parameters (undamped rail).
    stiffness_per_length : array_like of complex
        Foundation stiffness s per unit length at each frequency, N/m^2.
    distance : float
        Distance from the force, m.

    Returns
    -------
    ndarray of complex, shape (n_freq,)
    """
    out = []
    with mpmath.workdps(DIGITS):
        ei, kga, rho_i, m = _mp_rail(rail_kw, 0.0)
        for f, s in zip(freq, stiffness_per_length, strict=True):
            omega = 2 * mpmath.pi * mpmath.mpf(f)
            ks, amps = closed_form_waves(omega, ei, kga, rho_i, m, mpmath.mpc(s))
            r = mpmath.mpf(distance)
            out.append(complex(sum(a * mpmath.exp(-1j * k * r) for k, a in zip(ks, amps,
                                                                                 strict=True))))
    return np.array(out)


def _rel(a: np.ndarray, b: np.ndarray) -> float:
    """Return the largest elementwise relative error of ``a`` against ``b``."""
    return float(np.max(np.abs(a - b) / np.abs(b)))


# --------------------------------------------------------------------------
# Reciprocity, vanishing damper, static limit, passivity
# --------------------------------------------------------------------------


@pytest.mark.parametrize("rail_loss", [0.0, 0.02])
def test_reciprocity(rail_loss):
    track = paper_track(30, rail_loss=rail_loss)
    d = track.spacing
    points = [12 * d, 15.5 * d, 7.3 * d + 0.0123, 0.11, 20 * d + 0.4, track.length - 0.05]
    freq = np.geomspace(20.0, 8000.0, 40)
    table = np.stack([track.receptance(freq, x0, points) for x0 in points], axis=1)
    # table[f, i, j] = alpha(x_j, x_i): force at x_i, response at x_j.
    err = np.abs(table - np.swapaxes(table, 1, 2)) / np.abs(table)
    assert err.max() < 1e-10  # measured 2.4e-14


class _Vanishing:
    """A damper whose dynamic stiffness is ``scale`` times a real one's (k_d -> 0).

    Real dampers refuse stiffnesses below the plausibility table's 100 N/m, so the
    limit is taken on k_d itself: 1e-11 times the paper's damper is ~1e-3 N/m.
    """

    def __init__(self, damper, scale):
        self.damper, self.scale = damper, scale

    def dynamic_stiffness(self, frequency):
        return self.scale * self.damper.dynamic_stiffness(frequency)

    def stiffness_expression(self, omega, values):
        return self.scale * self.damper.stiffness_expression(omega, values)


@pytest.mark.parametrize(
    "vanishing",
    [
        _Vanishing(TwoMassDamper(m1=3.65, m2=3.514, k1=50.63e6, k2=5.617e6, eta1=0.35,
                                 eta2=0.25), 1e-11),
        _Vanishing(OneMassDamper(m1=3.65, k1=50e6, eta1=0.3), 1e-11),
    ],
    ids=["two-mass", "one-mass"],
)
def test_vanishing_damper_gives_bare_track(vanishing):
    track = dataclasses.replace(paper_track(30), damper=vanishing)
    freq = np.geomspace(20.0, 8000.0, 50)
    d = track.spacing
    response = [15 * d, 15.5 * d, 18.2 * d, 25 * d]
    for x0 in (15 * d, 15.5 * d):
        got = track.receptance(freq, x0, response)
        bare = track.bare().receptance(freq, x0, response)
        assert _rel(got, bare) < 1e-9  # measured 1.3e-10, the physical O(k_d alpha) effect


@pytest.mark.parametrize("damper", [False, True])
def test_static_limit(damper):
    track = paper_track(40, damper=damper)
    d = track.spacing
    alpha = {}
    for where, x in (("sleeper", 20 * d), ("mid-bay", 20.5 * d)):
        a = track.receptance([1.0], x, [x])[0, 0]
        assert a.real > 0
        assert a.imag < 0
        assert abs(a.imag) < 0.5 * a.real  # stiffness-controlled; measured 0.32-0.35
        alpha[where] = a
    # The continuous support with s = k_t / d lies between the stiffer point over
    # a sleeper and the softer mid-bay, a few per cent from each at d = 0.595 m.
    s = track.support.dynamic_stiffness(np.array([1.0])) / d
    cont = continuous_receptance([1.0], PAPER_RAIL, s)[0]
    assert abs(alpha["sleeper"]) < abs(cont) < abs(alpha["mid-bay"])
    for a in alpha.values():
        assert abs(a / cont - 1) < 0.05  # measured 2.1e-2 (sleeper), 3.1e-2 (mid-bay)


def test_point_receptance_is_passive():
    # Power input -omega Im(alpha) |F|^2 / 2 >= 0 for e^{i omega t}.
    track = paper_track(30, rail_loss=0.0)
    freq = np.geomspace(1.0, 20000.0, 300)
    d = track.spacing
    for x in (15 * d, 15.5 * d, 9.37 * d):
        assert np.all(track.receptance(freq, x, [x])[:, 0].imag < 0)


# --------------------------------------------------------------------------
# Closely spaced supports -> continuously supported beam
# --------------------------------------------------------------------------


def _scaled_track(spacing: float, half_length: float) -> Track:
    """Paper track with supports scaled so that k/d and M_s/d are the paper's."""
    ratio = spacing / SPACING
    support = Support(
        pad_stiffness=PAPER_SUPPORT["pad_stiffness"] * ratio,
        pad_loss_factor=PAPER_SUPPORT["pad_loss_factor"],
        sleeper_mass=PAPER_SUPPORT["sleeper_mass"] * ratio,
        ballast_stiffness=PAPER_SUPPORT["ballast_stiffness"] * ratio,
        ballast_loss_factor=PAPER_SUPPORT["ballast_loss_factor"],
    )
    sleepers = 2 * round(half_length / spacing) + 1
    return Track(rail=Rail(**PAPER_RAIL), support=support, spacing=spacing, sleepers=sleepers)


def test_closely_spaced_supports_approach_continuous_support():
    """Discrete supports -> continuous foundation s = k_t / d as d -> 0.

    The discrete track samples the foundation force at spacing d: the error of
    the point receptance is O((k d)^2) (midpoint-rule-like), k the rail's
    wavenumber.  Below 400 Hz the bending wavelength is > 1.8 m, so at d = 0.05 m
    the error should be well below 1e-3, fall 4 times per halving of d, and a
    Richardson extrapolation of two spacings should remove it to O(d^4).  The
    ends are 15 m from the force; the weakest decay below 400 Hz is 0.5 Np/m, so
    end reflections are below exp(-15) ~ 3e-7.
    """
    freq = np.array([10.0, 20.0, 50.0, 100.0, 150.0, 200.0, 300.0, 400.0])
    s = Support(**PAPER_SUPPORT).dynamic_stiffness(freq) / SPACING
    ref = continuous_receptance(freq, PAPER_RAIL, s)
    with mpmath.workdps(DIGITS):
        ei, kga, rho_i, m = _mp_rail(PAPER_RAIL, 0.0)
        decay = min(
            float(-mpmath.im(k))
            for f, sf in zip(freq, s, strict=True)
            for k in closed_form_waves(2 * mpmath.pi * mpmath.mpf(float(f)), ei, kga, rho_i, m,
                                       mpmath.mpc(sf))[0]
        )
    half_length = 15.0
    assert decay * half_length > 7.0

    results = {}
    for spacing in (0.1, 0.05, 0.025):
        track = _scaled_track(spacing, half_length)
        x0 = track.centre_sleeper
        at_sleeper = track.receptance(freq, x0, [x0])[:, 0]
        mid = x0 + spacing / 2
        at_mid_bay = track.receptance(freq, mid, [mid])[:, 0]
        results[spacing] = (at_sleeper, at_mid_bay)
    err = {d: [_rel(v, ref) for v in pair] for d, pair in results.items()}
    assert max(err[0.05]) < 1e-3  # measured 7.7e-4 (sleeper), 7.3e-4 (mid-bay)
    for coarse, fine in ((0.1, 0.05), (0.05, 0.025)):
        for which in range(2):
            assert 3.5 < err[coarse][which] / err[fine][which] < 4.5  # measured 4.0
    for which in range(2):
        extrapolated = (4 * results[0.025][which] - results[0.05][which]) / 3
        assert _rel(extrapolated, ref) < 2e-6  # measured 4.6e-7, 7.9e-7


# --------------------------------------------------------------------------
# Wave engine vs railtune's dense eq (35) solver
# --------------------------------------------------------------------------


def _configurations():
    base = paper_track(40)
    d = base.spacing
    uic60 = Track(rail=Rail(**UIC60_RAIL), support=Support(**PAPER_SUPPORT), spacing=0.6,
                  sleepers=36, damper=TwoMassDamper(**PAPER_DAMPER))
    reversed_mount = dataclasses.replace(
        base, damper=TwoMassDamper(**PAPER_DAMPER, mounting=Mounting.M2_ON_RAIL))
    one_mass = dataclasses.replace(base, damper=OneMassDamper(m1=4.0, k1=40e6, eta1=0.3))
    lossy = dataclasses.replace(base, rail=Rail(**PAPER_RAIL, loss_factor=0.02))
    return {
        "paper-sleeper": (base, base.centre_sleeper),
        "paper-off-centre": (base, 13.37 * d + 0.0042),
        "paper-bare": (base.bare(), 20.5 * d),
        "uic60-mid-bay": (uic60, uic60.centre_mid_bay),
        "reversed-mounting": (reversed_mount, 17.61 * d),
        "one-mass": (one_mass, base.centre_sleeper),
        "rail-loss": (lossy, 21.2 * d),
        "near-end": (base, 0.3),
    }


CONFIGS = _configurations()


@pytest.mark.parametrize("name", list(CONFIGS))
def test_wave_engine_matches_dense(name):
    track, x0 = CONFIGS[name]
    d = track.spacing
    response = np.unique(np.concatenate([
        [x0], track.sleeper_positions[::3], (np.arange(track.sleepers - 1) + 0.5)[::4] * d,
        [0.0, 1.234, 3.3 * d + 0.01, track.length - 0.2, track.length],
    ]))
    freq = np.geomspace(20.0, 6000.0, 60)
    wave = track.receptance(freq, x0, response, method="wave")
    dense = track.receptance(freq, x0, response, method="dense")
    scale = np.abs(dense).max(axis=1, keepdims=True)
    bound = 1e-9 * np.abs(dense) + 1e-13 * scale
    excess = np.abs(wave - dense) / bound
    assert excess.max() < 1.0  # measured <= 0.57; relative 2.2e-11 where |alpha| > 1e-3 max


# --------------------------------------------------------------------------
# Wave engine vs an mpmath eq (35) from the independent Green's function
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("sleepers", "rail_loss", "support", "freq", "force"),
    [
        (10, 0.0, {}, [20.0, 94.0, 139.0, 982.0, 2500.0, 5500.0, 7000.0], 0.0),
        (10, 0.02, {}, [50.0, 400.0, 1300.0, 6500.0], 2.1337),
        # Stiff supports: the response decays by 1e-8 along the track, and
        # plain double dense keeps only about 5 digits at the far end.
        (12, 0.0, {"pad_stiffness": 1e9, "ballast_stiffness": 1e9}, [5.0, 20.0, 94.0, 400.0],
         0.0),
    ],
    ids=["paper", "paper-rail-loss", "stiff-support"],
)
def test_wave_engine_matches_mpmath_dense(sleepers, rail_loss, support, freq, force):
    track = paper_track(sleepers, rail_loss=rail_loss, **support)
    response = np.concatenate([track.sleeper_positions, track.damper_positions,
                               [1.234, track.length - 0.321]])
    ref = mp_dense_receptance(freq, PAPER_RAIL, rail_loss, {**PAPER_SUPPORT, **support},
                              PAPER_DAMPER, SPACING, sleepers, force, response)
    wave = track.receptance(freq, force, response)
    assert _rel(wave, ref) < 1e-10  # measured 2.0e-13, 8.4e-14, 3.0e-13 (dense: 1.3e-5)


def test_mpmath_green_function_is_railtune_free_rail():
    # The two free-rail derivations (closed form here, FreeWaves in railtune) agree.
    freq = np.array([20.0, 500.0, 5000.0, 7000.0, 15000.0])
    x = np.array([0.0, 0.3, 2.0])
    for loss in (0.0, 0.03):
        rail = Rail(**PAPER_RAIL, loss_factor=loss)
        got = rail.free_waves(freq).receptance(x)
        with mpmath.workdps(DIGITS):
            ei, kga, rho_i, m = _mp_rail(PAPER_RAIL, loss)
            ref = np.empty_like(got)
            for i, f in enumerate(freq):
                ks, amps = closed_form_waves(2 * mpmath.pi * f, ei, kga, rho_i, m)
                for j, r in enumerate(x):
                    ref[i, j] = complex(sum(a * mpmath.exp(-1j * k * mpmath.mpf(r))
                                            for k, a in zip(ks, amps, strict=True)))
        assert _rel(got, ref) < 1e-12  # measured 4.2e-15
