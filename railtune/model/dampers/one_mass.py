"""The single-mass damper: rail - k1 - m1."""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.core.checks import check_positive
from railtune.model.dampers.base import RAIL, Damper, Spring

__all__ = ["OneMassDamper"]


@dataclass(frozen=True, kw_only=True)
class OneMassDamper(Damper):
    """Single-mass rail damper: rail - k1 - m1.

    Attributes
    ----------
    m1 : float
        Mass, kg.
    k1 : float
        Stiffness, N/m.
    eta1 : float
        Loss factor of k1.
    """

    m1: float
    k1: float
    eta1: float

    model: ClassVar[str] = "one-mass"

    def __post_init__(self) -> None:
        self._check()

    @classmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return ``m1, k1, eta1``."""
        return ("m1", "k1", "eta1")

    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Rail - k1 - m1."""
        return ("m1",), (Spring(RAIL, 0, "k1", "eta1"),)

    def natural_frequency_expressions(self, values: Mapping[str, Any]) -> tuple[Any]:
        """Return ``(sqrt(k1 / m1) / (2 pi),)``, Hz, for floats or CasADi symbols."""
        v = {**self.values(), **values}
        return (bk.sqrt(v["k1"] / v["m1"]) / (2 * math.pi),)

    @classmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[OneMassDamper, ...]:
        """Return the damper with ``k1 = m1 (2 pi f)^2`` for the one frequency ``f``, Hz."""
        (f,) = frequencies
        f = check_positive("OneMassDamper", "frequency", f, "Hz")
        return (cls(m1=masses["m1"], k1=masses["m1"] * (2 * math.pi * f) ** 2,
                    eta1=loss_factors["eta1"]),)

