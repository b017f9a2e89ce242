"""The free infinite rail against references derived here, not in railtune.

Euler-Bernoulli: ``EI w'''' - m w^2 w = F delta(x)`` (w and F downwards,
e^{i omega t}) has the closed form

    alpha(x) = -(i exp(-i k |x|) + exp(-k |x|)) / (4 EI k^3),  k = (m w^2 / EI)^(1/4)

with the principal fourth root (Re k > 0, Im k <= 0 for EI (1 + i eta)): the
first term is outgoing, the second decays, w'(0) = 0 and the jump
[EI w'''] = F fixes the factor.  Its point mobility i w alpha(0) =
(1 - i) / (4 m c_B) is Cremer's infinite-beam result.

Timoshenko: ``kGA (w'' - theta') + m w^2 w = -F delta`` and
``EI theta'' + kGA (w' - theta) + rho I w^2 theta = 0`` are written as the
first-order system y' = A y in y = (w, theta, Q, M), shear force
Q = kGA (w' - theta), moment M = EI theta'.  The four eigenvalues lambda of A
(numpy.linalg.eig) split into two waves belonging to x > 0 (decaying,
Re lambda < 0, or, when undamped, carrying energy to +x: d(i lambda)/d omega > 0,
positive group velocity, found by tracking the eigenvalue to a nearby
frequency) and two belonging to x < 0.  At the force w, theta, M are continuous
and Q jumps by -F, four equations for the four amplitudes.  Nothing here uses
the fourth-order equation, its factorisation or railtune's branch rules.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from paper_values import PAPER_RAIL, UIC60_RAIL

from railtune.model.rail import BeamTheory, Rail

DISTANCES = np.array([0.0, 0.05, 0.2975, 0.595, 1.5, 4.0])
RTOL = 1e-9


def euler_bernoulli_receptance(omega: float, ei: complex, m: float, x: np.ndarray) -> np.ndarray:
    """Return the closed-form Euler-Bernoulli free-rail receptance, m/N.

    Parameters
    ----------
    omega : float
        Angular frequency, rad/s.
    ei : complex
        Complex bending stiffness EI (1 + i eta), N m^2.
    m : float
        Mass per unit length, kg/m.
    x : ndarray
        Distances from the force, m.

    Returns
    -------
    ndarray of complex
        ``-(i exp(-i k |x|) + exp(-k |x|)) / (4 EI k^3)``.
    """
    k = (m * omega**2 / ei) ** 0.25  # principal root: Re k > 0, Im k <= 0
    ax = np.abs(x)
    return -(1j * np.exp(-1j * k * ax) + np.exp(-k * ax)) / (4 * ei * k**3)


def _state_matrix_modes(omega, ei, kga, rho_i, mass_term):
    """Return eigenvalues (1/m), scaled eigenvectors and scaling of y' = A y.

    ``y = (w, theta, Q, M)``; ``mass_term`` is ``m w^2`` (minus a foundation
    stiffness per unit length if any).  The state is scaled by
    ``S = diag(1, k0, |EI| k0^3, |EI| k0^2)`` and x by ``1 / k0`` so that the
    eigenproblem sees O(1) entries.
    """
    a = np.array(
        [
            [0.0, 1.0, 1.0 / kga, 0.0],
            [0.0, 0.0, 0.0, 1.0 / ei],
            [-mass_term, 0.0, 0.0, 0.0],
            [0.0, -rho_i * omega**2, -1.0, 0.0],
        ],
        dtype=complex,
    )
    k0 = abs(mass_term / ei) ** 0.25
    scale = np.diag([1.0, k0, abs(ei) * k0**3, abs(ei) * k0**2])
    a_bar = np.linalg.solve(scale, a @ scale) / k0
    lam, vec = np.linalg.eig(a_bar)
    return k0 * lam, vec, scale


def timoshenko_receptance(
    omega: float,
    ei: complex,
    kga: complex,
    rho_i: float,
    m: float,
    x: np.ndarray,
    *,
    use_group_velocity: bool = True,
) -> np.ndarray:
    """Return the free Timoshenko rail's receptance by the state-space method, m/N.

    Parameters
    ----------
    omega : float
        Angular frequency, rad/s.
    ei, kga : complex
        Complex bending stiffness (N m^2) and shear stiffness kappa G A (N).
    rho_i : float
        Rotary inertia per unit length, kg m.
    m : float
        Mass per unit length, kg/m.
    x : ndarray
        Response positions relative to the force, m (either sign).
    use_group_velocity : bool
        Assign undamped (|Re lambda| tiny) waves by the sign of their group
        velocity; if False, every wave is assigned by the sign of Re lambda
        alone, which is only meaningful with some damping.

    Returns
    -------
    ndarray of complex
        Receptance at ``x``.
    """
    lam, vec, scale = _state_matrix_modes(omega, ei, kga, rho_i, m * omega**2)
    h = 1e-7
    lam_h, _, _ = _state_matrix_modes(omega * (1 + h), ei, kga, rho_i, m * (omega * (1 + h)) ** 2)
    right = np.empty(4, dtype=bool)
    for j, lj in enumerate(lam):
        if not use_group_velocity or abs(lj.real) > 1e-12 * abs(lj):
            right[j] = lj.real < 0
        else:
            # k = i lambda is real; the wave e^{-ikx} goes to +x if dk/domega > 0.
            nearest = lam_h[np.argmin(np.abs(lam_h - lj))]
            right[j] = (1j * (nearest - lj)).real > 0
    assert right.sum() == 2, f"bad wave split {lam} -> {right}"
    # y(0+) - y(0-) = (0, 0, -F, 0) with y(0+) = V_R c_R, y(0-) = V_L c_L.
    jump = np.linalg.solve(scale, np.array([0.0, 0.0, -1.0, 0.0]))
    coef = np.linalg.solve(np.concatenate([vec[:, right], -vec[:, ~right]], axis=1), jump)
    x = np.asarray(x, dtype=float)
    out = np.empty(x.shape, dtype=complex)
    for side, sel, c in ((right, x >= 0, coef[:2]), (~right, x < 0, coef[2:])):
        out[sel] = (c * vec[0, side] * np.exp(np.outer(x[sel], lam[side]))).sum(axis=-1)
    return out


def _timoshenko_reference(rail: Rail, freq: np.ndarray, x: np.ndarray, **kw) -> np.ndarray:
    """Return the state-space receptance of ``rail``, shape (n_freq, n_x)."""
    return np.array(
        [
            timoshenko_receptance(2 * np.pi * f, rail.bending_stiffness, rail.shear_stiffness,
                                  rail.rotary_inertia, rail.mass_per_length, x, **kw)
            for f in freq
        ]
    )


def _max_rel(a: np.ndarray, b: np.ndarray) -> float:
    """Return the largest elementwise relative error of ``a`` against ``b``."""
    return float(np.max(np.abs(a - b) / np.abs(b)))


@pytest.mark.parametrize("loss_factor", [0.0, 0.05])
def test_euler_bernoulli_closed_form(loss_factor):
    rail = Rail(**PAPER_RAIL, loss_factor=loss_factor, theory=BeamTheory.EULER_BERNOULLI)
    freq = np.array([1.0, 20.0, 100.0, 982.0, 6000.0, 20000.0])
    ref = np.array(
        [euler_bernoulli_receptance(2 * np.pi * f, rail.bending_stiffness,
                                    rail.mass_per_length, DISTANCES) for f in freq]
    )
    got = rail.free_waves(freq).receptance(DISTANCES)
    assert _max_rel(got, ref) < RTOL  # measured 1.4e-14


def test_euler_bernoulli_sign_convention():
    # Mass-like free beam: point mobility (1 - i) / (4 m c_B), c_B = omega / k.
    rail = Rail(**PAPER_RAIL, theory=BeamTheory.EULER_BERNOULLI)
    f = 300.0
    omega = 2 * np.pi * f
    k = (rail.mass_per_length * omega**2 / rail.bending_stiffness.real) ** 0.25
    mobility = 1j * omega * rail.free_waves([f]).receptance(0.0)[0]
    np.testing.assert_allclose(mobility, (1 - 1j) / (4 * rail.mass_per_length * omega / k),
                               rtol=1e-12)


def test_state_space_reference_is_sound():
    # Symmetric in x, and Euler-Bernoulli when shear is stiff and rotary inertia is nil.
    rail = Rail(**PAPER_RAIL, loss_factor=0.02)
    x = np.concatenate([DISTANCES, -DISTANCES])
    for f in (50.0, 2000.0, 9000.0):
        alpha = timoshenko_receptance(2 * np.pi * f, rail.bending_stiffness,
                                      rail.shear_stiffness, rail.rotary_inertia,
                                      rail.mass_per_length, x)
        np.testing.assert_allclose(alpha[: DISTANCES.size], alpha[DISTANCES.size :], rtol=1e-12)
        eb = timoshenko_receptance(2 * np.pi * f, rail.bending_stiffness,
                                   rail.shear_stiffness * 1e8, 1e-8 * rail.rotary_inertia,
                                   rail.mass_per_length, DISTANCES)
        closed = euler_bernoulli_receptance(2 * np.pi * f, rail.bending_stiffness,
                                            rail.mass_per_length, DISTANCES)
        assert _max_rel(eb, closed) < 1e-6


@pytest.mark.parametrize("rail_kw", [PAPER_RAIL, UIC60_RAIL], ids=["UIC49", "UIC60"])
@pytest.mark.parametrize("loss_factor", [0.0, 0.02, 0.1])
def test_timoshenko_state_space(rail_kw, loss_factor):
    rail = Rail(**rail_kw, loss_factor=loss_factor)
    fc = rail.cut_on_frequency
    # Below and above the cut-on (about 6 kHz), not on it (where k_2 = 0).
    freq = np.array([2.0, 20.0, 100.0, 500.0, 2000.0, 0.9 * fc, 0.99 * fc, 1.01 * fc,
                     1.2 * fc, 2 * fc, 4 * fc])
    ref = _timoshenko_reference(rail, freq, DISTANCES)
    got = rail.free_waves(freq).receptance(DISTANCES)
    assert _max_rel(got, ref) < RTOL  # measured <= 1.7e-13


def test_cut_on_frequency():
    # At the cut-on one pair of state-space eigenvalues passes through zero.
    rail = Rail(**PAPER_RAIL)
    fc = rail.cut_on_frequency
    assert 5500.0 < fc < 6500.0

    def smallest(f):
        omega = 2 * np.pi * f
        lam, _, _ = _state_matrix_modes(omega, rail.bending_stiffness, rail.shear_stiffness,
                                        rail.rotary_inertia, rail.mass_per_length * omega**2)
        return np.sort(np.abs(lam))

    lam = smallest(fc)
    assert lam[0] < 1e-6 * lam[-1]
    assert smallest(0.98 * fc)[0] > 1e-2 * lam[-1]
    # Below cut-on the second pair is evanescent, above it propagates.
    waves = rail.free_waves([0.98 * fc, 1.02 * fc])
    assert abs(waves.k[0, 1].real) < 1e-12 * abs(waves.k[0, 1])
    assert abs(waves.k[1, 1].imag) < 1e-12 * abs(waves.k[1, 1])


def test_undamped_above_cut_on_is_the_damped_limit():
    # With eta = 0 above the cut-on both waves propagate; which root of k^2 is
    # outgoing must agree with the limit eta -> 0+ (decay decides there).
    eps = 1e-12
    undamped = Rail(**PAPER_RAIL)
    damped = Rail(**PAPER_RAIL, loss_factor=eps)
    freq = undamped.cut_on_frequency * np.array([1.015, 1.1, 1.5, 2.5, 5.0])
    got = undamped.free_waves(freq)
    assert np.all(np.abs(got.k.imag) < 1e-12 * np.abs(got.k))  # all four propagate
    alpha0 = got.receptance(DISTANCES)
    limit = damped.free_waves(freq).receptance(DISTANCES)
    assert _max_rel(alpha0, limit) < RTOL  # measured 1.9e-10 (difference is O(eps))
    by_decay = _timoshenko_reference(damped, freq, DISTANCES, use_group_velocity=False)
    assert _max_rel(alpha0, by_decay) < RTOL  # measured 1.9e-10
    by_group_velocity = _timoshenko_reference(undamped, freq, DISTANCES)
    assert _max_rel(alpha0, by_group_velocity) < RTOL  # measured 6.9e-13
    # The wrong root for k_2 (an incoming second wave) is 4.5 % off: the test is sharp.
    flipped = dataclasses.replace(got, k=got.k * np.array([1, -1]), a=got.a * np.array([1, -1]))
    assert _max_rel(flipped.receptance(DISTANCES), limit) > 1e-2
