"""Range checks of the component dataclasses, and the one plausibility table."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from railtune.core.errors import RailtuneError

__all__ = [
    "QUANTITIES",
    "Quantity",
    "check_finite",
    "check_non_negative",
    "check_positive",
    "check_quantity",
]


def check_finite(owner: str, name: str, value: float, unit: str) -> float:
    """Return ``value`` as float if it is a finite real number, else raise."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise RailtuneError(
            f"{owner}.{name} must be a number in {unit}, got {value!r}"
        )
    value = float(value)
    if not math.isfinite(value):
        raise RailtuneError(
            f"{owner}.{name} must be a finite number in {unit}, got {value!r}"
        )
    return value


def check_positive(owner: str, name: str, value: float, unit: str) -> float:
    """Return ``value`` if finite and > 0, else raise :class:`RailtuneError`."""
    value = check_finite(owner, name, value, unit)
    if value <= 0.0:
        raise RailtuneError(f"{owner}.{name} must be > 0 {unit}, got {value!r}")
    return value


def check_non_negative(owner: str, name: str, value: float, unit: str) -> float:
    """Return ``value`` if finite and >= 0, else raise :class:`RailtuneError`."""
    value = check_finite(owner, name, value, unit)
    if value < 0.0:
        raise RailtuneError(f"{owner}.{name} must be >= 0 {unit}, got {value!r}")
    return value


@dataclass(frozen=True)
class Quantity:
    """One row of the plausibility table: what a physical number may be.

    Attributes
    ----------
    unit : str
        SI unit, for messages ("" for a loss factor).
    positive : bool
        True: must be > 0; False: must be >= 0.
    plausible : (float, float)
        Range, several decades wide, outside which the number cannot describe a
        rail track: it catches unit slips (``pad_stiffness = 300`` for 300 MN/m)
        and keeps every accepted value inside what double precision evaluates.
    """

    unit: str
    positive: bool
    plausible: tuple[float, float]


QUANTITIES: Mapping[str, Quantity] = MappingProxyType({
    "rail_mass_per_length": Quantity("kg/m", True, (1.0, 1e3)),
    "youngs_modulus": Quantity("Pa", True, (1e9, 1e13)),
    "shear_modulus": Quantity("Pa", True, (1e8, 1e13)),
    "shear_coefficient": Quantity("", True, (0.01, 1.0)),
    "second_moment_of_area": Quantity("m^4", True, (1e-8, 1e-2)),
    "area": Quantity("m^2", True, (1e-5, 1.0)),
    "loss_factor": Quantity("", False, (0.0, 5.0)),
    "sleeper_spacing": Quantity("m", True, (0.01, 10.0)),
    "support_stiffness": Quantity("N/m", True, (1e3, 1e12)),
    "sleeper_mass": Quantity("kg", True, (0.01, 1e5)),
    "damper_mass": Quantity("kg", True, (1e-3, 1e4)),
    "damper_stiffness": Quantity("N/m", True, (1e2, 1e12)),
    "frequency": Quantity("Hz", True, (0.01, 1e5)),
})
"""Every physical quantity railtune accepts, by name: the one plausibility table.

Components check their fields against it when they are built and the problem
file reader checks file values against the same rows, so ``Support(pad_stiffness
=300)`` and ``pad_stiffness = 300`` in a file are refused alike.
"""


def check_quantity(owner: str, name: str, value: float, quantity: str) -> float:
    """Return ``value`` as float if it is a plausible ``quantity``, else raise.

    Raises
    ------
    RailtuneError
        Naming ``owner.name``, the value, the allowed range and the unit.
    """
    q = QUANTITIES[quantity]
    value = (check_positive if q.positive else check_non_negative)(owner, name, value, q.unit)
    lo, hi = q.plausible
    if not lo <= value <= hi:
        unit = f" {q.unit}" if q.unit else ""
        raise RailtuneError(f"{owner}.{name} must lie between {lo:g} and {hi:g}{unit}, the "
                            f"plausible range for a rail track, got {value!r}; check the units")
    return value
