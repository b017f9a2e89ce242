r"""The rail: a uniform Timoshenko (or Euler-Bernoulli) beam and its free waves.

The free, infinite rail's point-force receptance is the Green's function the
whole track model is built on (paper eqs (26)-(32)).  railtune writes it as a
sum of two outgoing waves,

.. math:: \\alpha_f(x) = \\sum_{b=1,2} a_b\\, e^{-i k_b |x|},

which is what makes the O(N) wave engine possible.  The derivation follows the
paper's fourth-order equation (27) and sources (28)/(32) but is carried out
independently: the paper's printed eq (30) for :math:`\\beta_{1,2}` has lost its
:math:`\\mp` signs (it reads "... m ..."), so it is not used as printed.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

import numpy as np

from railtune.core.checks import check_fields, quantity_field, rail_loss_slip, warn
from railtune.core.errors import RailtuneError
from railtune.engine.freewaves import FreeWaves

__all__ = ["BeamTheory", "Rail"]


class BeamTheory(enum.Enum):
    """Beam theory used for the rail."""

    TIMOSHENKO = "timoshenko"
    EULER_BERNOULLI = "euler-bernoulli"


@dataclass(frozen=True, kw_only=True)
class Rail:
    """A uniform rail in vertical bending.

    Every number is checked against its row of the plausibility table
    (:data:`railtune.core.checks.QUANTITIES`) when the rail is built.

    Attributes
    ----------
    mass_per_length : float
        Mass per unit length m, kg/m.
    youngs_modulus : float
        Young's modulus E, Pa.
    shear_modulus : float
        Shear modulus G, Pa.
    shear_coefficient : float
        Timoshenko shear coefficient kappa (dimensionless, about 0.4 for rails).
    second_moment_of_area : float
        Second moment of area I about the horizontal axis, m^4.
    area : float
        Cross-section area A, m^2; with m it gives the density rho = m / A used
        for the rotary inertia rho I.
    loss_factor : float
        Rail loss factor eta: E and G become E (1 + i eta), G (1 + i eta).
    theory : BeamTheory
        Timoshenko (shear and rotary inertia) or Euler-Bernoulli.
    perimeter : float or None
        Perimeter P of the rail's cross-section, m: the radiating surface per
        unit length in the rolling-noise sound power ``W = rho c sigma P <v^2>``
        (:mod:`railtune.analysis.noise`).  None (the default) for a rail of
        unknown section; the presets give it.  It plays no part in the receptance.
    """

    mass_per_length: float = quantity_field("rail_mass_per_length")
    youngs_modulus: float = quantity_field("youngs_modulus")
    shear_modulus: float = quantity_field("shear_modulus")
    shear_coefficient: float = quantity_field("shear_coefficient")
    second_moment_of_area: float = quantity_field("second_moment_of_area")
    area: float = quantity_field("area")
    loss_factor: float = quantity_field("loss_factor", default=0.0)
    theory: BeamTheory = BeamTheory.TIMOSHENKO
    perimeter: float | None = quantity_field("rail_perimeter", default=None)

    def __post_init__(self) -> None:
        check_fields(self)  # each number against its row of core.checks.QUANTITIES
        warn([rail_loss_slip(self.loss_factor)])  # 2 for 2 %
        try:
            object.__setattr__(self, "theory", BeamTheory(self.theory))
        except ValueError:
            raise RailtuneError(f"Rail.theory must be one of "
                                f"{', '.join(repr(t.value) for t in BeamTheory)}, got "
                                f"{self.theory!r}") from None

    @property
    def bending_stiffness(self) -> complex:
        """Complex bending stiffness E I (1 + i eta), N m^2."""
        return self.youngs_modulus * self.second_moment_of_area * (1 + 1j * self.loss_factor)

    @property
    def shear_stiffness(self) -> complex:
        """Complex shear stiffness kappa G A (1 + i eta), N."""
        return (
            self.shear_coefficient
            * self.shear_modulus
            * self.area
            * (1 + 1j * self.loss_factor)
        )

    @property
    def rotary_inertia(self) -> float:
        """Rotary inertia per unit length rho I = m I / A, kg m."""
        return self.mass_per_length * self.second_moment_of_area / self.area

    @property
    def cut_on_frequency(self) -> float:
        """Timoshenko cut-on frequency sqrt(kappa G A / rho I) / (2 pi), Hz.

        Above it the second wave pair propagates instead of decaying.  Infinite
        for Euler-Bernoulli theory.
        """
        if self.theory is BeamTheory.EULER_BERNOULLI:
            return float("inf")
        return float(np.sqrt(self.shear_stiffness.real / self.rotary_inertia) / (2 * np.pi))

    def free_waves(self, frequency: np.ndarray) -> FreeWaves:
        """Return the free rail's wavenumbers and point-force wave amplitudes.

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz (> 0).

        Returns
        -------
        FreeWaves
            ``k`` and ``a`` of shape (n_frequency, 2) such that the receptance
            of the free infinite rail is ``sum_b a_b exp(-1j k_b |x|)`` (m/N).
        """
        return _free_waves(self, np.asarray(frequency, dtype=float))


def _free_waves(rail: Rail, frequency: np.ndarray) -> FreeWaves:
    """Compute the waves of ``rail`` at ``frequency`` (Hz).

    Notes
    -----
    The displacement obeys paper eq (27),
    ``EI W'''' + w^2 rho I s W'' + w^2 m p W = p f + q f''`` with
    ``p = w^2 rho I / (kappa G A) - 1``, ``q = EI / (kappa G A)`` and
    ``rho I s = rho I + m EI / (kappa G A)`` (eq 19).  Its symbol
    ``EI (k^2 - k_1^2)(k^2 - k_2^2)`` factorises; the inverse Fourier
    transform of ``1 / (k^2 - k_b^2)`` is ``-i exp(-i k_b |x|) / (2 k_b)``,
    and the force term ``-(p g + q g'')`` (eqs (31)-(33), with g_T = -alpha)
    gives

    ``a_1 = i k_1 (EI k_2^2 / (w^2 m) - q) / (2 EI (k_1^2 - k_2^2))``

    and ``a_2`` with 1 and 2 swapped.  Vieta's ``k_1^2 k_2^2 = w^2 m p / EI``
    removed the ``1 / k_b`` that would be 0/0 at the cut-on frequency, where
    ``k_2 = 0``.  Euler-Bernoulli theory is the limit ``rho I -> 0``,
    ``kappa G A -> inf`` (``p = -1``, ``q = 0``).
    """
    omega = 2 * np.pi * np.asarray(frequency, dtype=float).reshape(-1)
    w2 = omega**2
    ei = rail.bending_stiffness
    m = rail.mass_per_length
    if rail.theory is BeamTheory.TIMOSHENKO:
        kga = rail.shear_stiffness
        rho_i = rail.rotary_inertia
        q = ei / kga
        p = w2 * rho_i / kga - 1.0
        b = -w2 * (rho_i + m * q)
    else:
        q = 0.0
        p = -np.ones_like(w2)
        b = np.zeros_like(w2, dtype=complex)
    c = w2 * m * p
    # Roots of EI X^2 + b X + c = 0 in X = k^2, the stable way round.
    sq = np.sqrt(b * b - 4 * ei * c + 0j)
    sq = np.where((np.conj(b) * sq).real >= 0, sq, -sq)
    big = -(b + sq) / 2
    x1 = big / ei
    x2 = c / big
    k = np.sqrt(np.stack([x1, x2], axis=-1) + 0j)
    k = np.where(k.imag > 0, -k, k)
    k = np.where((k.imag == 0) & (k.real < 0), -k, k)
    k1, k2 = k[:, 0], k[:, 1]
    den = 2 * ei * (x1 - x2)
    a1 = 1j * k1 * (ei * x2 / (w2 * m) - q) / den
    a2 = -1j * k2 * (ei * x1 / (w2 * m) - q) / den
    return FreeWaves(k=k, a=np.stack([a1, a2], axis=-1))
