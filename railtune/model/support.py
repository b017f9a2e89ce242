"""The discrete support under each sleeper: pad - half-sleeper mass - ballast."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.core.checks import check_non_negative, check_positive
from railtune.core.complexmath import complex_stiffness

__all__ = ["Support", "support_stiffness"]


def support_stiffness(omega: Any, pad: Any, sleeper_mass: Any, ballast: Any) -> Any:
    """Return the dynamic stiffness k_t of one support, N/m, paper eq (25).

    ``k_t = k_r (1 - k_r / (-w^2 M_s + k_r + k_b))``, written as the equivalent
    series form ``k_r (k_b - w^2 M_s) / (k_r + k_b - w^2 M_s)``.

    Parameters
    ----------
    omega : float or ndarray or CasADi expression
        Angular frequency, rad/s.
    pad, ballast : complex or ndarray or SymComplex
        Complex pad and ballast stiffnesses k (1 + i eta), N/m (eq 16).
    sleeper_mass : float or CasADi expression
        Half-sleeper mass M_s, kg.

    Notes
    -----
    Written with plain arithmetic so the same function serves numpy arrays and
    :class:`~railtune.core.complexmath.SymComplex` (the CasADi twin).
    """
    base = ballast - omega * omega * sleeper_mass
    return pad * base / (pad + base)


@dataclass(frozen=True, kw_only=True)
class Support:
    """Pad - sleeper - ballast support of one rail at one sleeper.

    Attributes
    ----------
    pad_stiffness : float
        Rail pad stiffness k_r, N/m.
    pad_loss_factor : float
        Rail pad loss factor eta_r.
    sleeper_mass : float
        Half-sleeper mass M_s (one rail's share), kg.
    ballast_stiffness : float
        Ballast stiffness under the half sleeper k_b, N/m.
    ballast_loss_factor : float
        Ballast loss factor eta_b.
    """

    pad_stiffness: float
    pad_loss_factor: float
    sleeper_mass: float
    ballast_stiffness: float
    ballast_loss_factor: float

    def __post_init__(self) -> None:
        for name, unit, check in (
            ("pad_stiffness", "N/m", check_positive),
            ("pad_loss_factor", "", check_non_negative),
            ("sleeper_mass", "kg", check_positive),
            ("ballast_stiffness", "N/m", check_positive),
            ("ballast_loss_factor", "", check_non_negative),
        ):
            object.__setattr__(self, name, check("Support", name, getattr(self, name), unit))

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_t at ``frequency`` (Hz) as a complex array, N/m (eq 25)."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float)
        return support_stiffness(
            omega,
            complex_stiffness(self.pad_stiffness, self.pad_loss_factor),
            self.sleeper_mass,
            complex_stiffness(self.ballast_stiffness, self.ballast_loss_factor),
        )
