"""Materials: how a spring's stiffness and loss factor become a complex stiffness.

Every elastic element of the model -- each spring of a damper, the rail pad and the
ballast of a support -- takes its complex stiffness from a :class:`Material`, so
that a material whose stiffness depends on frequency (or temperature) is one class
here and one :data:`MATERIALS` entry, with no change to the dampers or the support.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any

from railtune.core.complexmath import complex_stiffness
from railtune.core.registry import Registry

__all__ = ["CONSTANT_LOSS", "MATERIALS", "ConstantLoss", "Material"]


class Material(ABC):
    """The contract of a material: its complex stiffness from a spring's two parameters.

    A material is a frozen dataclass (its own parameters, if any, are its fields)
    registered by name in :data:`MATERIALS`.
    """

    @abstractmethod
    def complex_stiffness(self, stiffness: Any, loss_factor: Any, omega: Any) -> Any:
        """Return the complex stiffness (N/m) of a spring at ``omega`` (rad/s).

        Parameters
        ----------
        stiffness : float or ndarray or CasADi expression
            The spring's (static) stiffness parameter, N/m.
        loss_factor : float or ndarray or CasADi expression
            The spring's loss factor parameter.
        omega : float or ndarray or SymComplex
            Angular frequency, rad/s, broadcasting with the parameters.

        Returns
        -------
        complex or ndarray or SymComplex
            numpy complex for numbers and arrays, a
            :class:`~railtune.core.complexmath.SymComplex` for CasADi symbols.
        """


@dataclass(frozen=True)
class ConstantLoss(Material):
    """Hysteretic damping: ``k (1 + i eta)`` at every frequency (paper eq 16)."""

    def complex_stiffness(self, stiffness: Any, loss_factor: Any, omega: Any) -> Any:
        """Return ``stiffness (1 + i loss_factor)``, N/m, whatever ``omega``."""
        return complex_stiffness(stiffness, loss_factor)


CONSTANT_LOSS = ConstantLoss()
"""The material of every spring unless one is chosen."""

MATERIALS: Registry[type[Material]] = Registry("material", {"constant-loss": ConstantLoss})
"""The materials by name: a new one is one class and one entry here."""
