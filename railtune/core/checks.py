"""Range checks used by the component dataclasses when they are built."""

from __future__ import annotations

import math

from railtune.core.errors import RailtuneError

__all__ = ["check_finite", "check_non_negative", "check_positive"]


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
