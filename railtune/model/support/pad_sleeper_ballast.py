"""The support ``pad-sleeper-ballast``: rail pad - half-sleeper mass - ballast (paper eq 25)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from railtune.core.checks import check_fields, quantity_field
from railtune.core.errors import RailtuneError
from railtune.model.materials import CONSTANT_LOSS, Material

__all__ = ["Support", "sleeper_transmissibility", "support_stiffness"]


def support_stiffness(omega: Any, pad: Any, sleeper_mass: Any, ballast: Any) -> Any:
    """Return the dynamic stiffness k_t of one support, N/m, paper eq (25).

    ``k_t = k_r (1 - k_r / (-w^2 M_s + k_r + k_b))``, written as the equivalent
    series form ``k_r (k_b - w^2 M_s) / (k_r + k_b - w^2 M_s)``.

    Parameters
    ----------
    omega : float or ndarray or SymComplex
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


def sleeper_transmissibility(omega: Any, pad: Any, sleeper_mass: Any, ballast: Any) -> Any:
    """Return the sleeper's displacement per unit rail displacement, ``u_s / u_r``.

    ``u_s / u_r = k_r / (k_r + k_b - w^2 M_s)``: the pad force ``k_r (u_r - u_s)``
    drives the sleeper mass on the ballast, ``(k_b - w^2 M_s) u_s``; the same
    balance gives eq (25), ``k_t = k_r (1 - u_s / u_r)``.

    Parameters
    ----------
    omega : float or ndarray or SymComplex
        Angular frequency, rad/s.
    pad, ballast : complex or ndarray or SymComplex
        Complex pad and ballast stiffnesses k (1 + i eta), N/m (eq 16).
    sleeper_mass : float or CasADi expression
        Half-sleeper mass M_s, kg.
    """
    return pad / (pad + ballast - omega * omega * sleeper_mass)


@dataclass(frozen=True, kw_only=True)
class Support:
    """Pad - sleeper - ballast support of one rail at one sleeper.

    Every number is checked against its row of the plausibility table
    (:data:`railtune.core.checks.QUANTITIES`) when the support is built, so
    ``Support(pad_stiffness=300, ...)`` (300 N/m for 300 MN/m) is refused.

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
    pad_material, ballast_material : Material
        What makes the pad's and the ballast's stiffness and loss factor a complex
        stiffness (constant loss: ``k (1 + i eta)``, eq 16).
    """

    pad_stiffness: float = quantity_field("support_stiffness")
    pad_loss_factor: float = quantity_field("loss_factor")
    sleeper_mass: float = quantity_field("sleeper_mass")
    ballast_stiffness: float = quantity_field("support_stiffness")
    ballast_loss_factor: float = quantity_field("loss_factor")
    pad_material: Material = CONSTANT_LOSS
    ballast_material: Material = CONSTANT_LOSS

    model: ClassVar[str] = "pad-sleeper-ballast"
    parameters: ClassVar[tuple[str, ...]] = ("pad_stiffness", "pad_loss_factor", "sleeper_mass",
                                             "ballast_stiffness", "ballast_loss_factor")
    """The numeric parameters (the fields but the materials), in order."""

    def __post_init__(self) -> None:
        check_fields(self)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The support's parameter names, in order: :attr:`parameters`."""
        return self.parameters

    def values(self) -> dict[str, float]:
        """Return the parameters by name (SI units)."""
        return {name: getattr(self, name) for name in self.parameter_names}

    def stiffness_expression(self, omega: Any, values: Mapping[str, Any]) -> Any:
        """Return k_t (N/m) at ``omega`` (rad/s); ``values`` override parameters (eq 25).

        The one builder of the support's complex stiffness: the numeric
        :meth:`dynamic_stiffness` passes no overrides and a numpy ``omega``; the
        CasADi twin (:mod:`railtune.derivatives.symbolic`) passes symbols (the
        result is then a :class:`~railtune.core.complexmath.SymComplex`).  Missing
        names take this support's values.

        Raises
        ------
        RailtuneError
            If ``values`` names something that is not a support parameter.
        """
        unknown = set(values) - set(self.parameter_names)
        if unknown:
            raise RailtuneError(f"a Support has no parameter(s) {sorted(unknown)}; its "
                                f"parameters are {', '.join(self.parameter_names)}")
        v = {**self.values(), **values}
        pad, ballast = self._complex_stiffnesses(omega, v)
        return support_stiffness(omega, pad, v["sleeper_mass"], ballast)

    def _complex_stiffnesses(self, omega: Any, v: Mapping[str, Any]) -> tuple[Any, Any]:
        """Return the pad's and the ballast's complex stiffness (N/m) from their materials."""
        return (self.pad_material.complex_stiffness(v["pad_stiffness"], v["pad_loss_factor"],
                                                    omega),
                self.ballast_material.complex_stiffness(v["ballast_stiffness"],
                                                        v["ballast_loss_factor"], omega))

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_t at ``frequency`` (Hz) as a complex array, N/m (eq 25)."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float)
        return self.stiffness_expression(omega, {})

    def sleeper_transmissibility(self, frequency: np.ndarray) -> np.ndarray:
        """Return ``u_s / u_r`` at ``frequency`` (Hz), complex: :func:`sleeper_transmissibility`."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float)
        pad, ballast = self._complex_stiffnesses(omega, self.values())
        return sleeper_transmissibility(omega, pad, self.sleeper_mass, ballast)
