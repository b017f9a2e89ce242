"""The discrete supports under the sleepers, registered by name in :data:`SUPPORT_MODELS`.

``pad-sleeper-ballast``
    rail pad - half-sleeper mass - ballast, the paper's eq (25)
    (:mod:`~railtune.model.support.pad_sleeper_ballast`).

A support gives the track its dynamic stiffness k_t(omega), numerically and
symbolically (``dynamic_stiffness``, ``stiffness_expression``), and the rolling-noise
model its sleeper transmissibility; a new model is one module and one entry here.
"""

from __future__ import annotations

from railtune.core.registry import Registry
from railtune.model.support.pad_sleeper_ballast import (
    Support,
    sleeper_transmissibility,
    support_stiffness,
)

__all__ = ["SUPPORT_MODELS", "Support", "sleeper_transmissibility", "support_stiffness"]

SUPPORT_MODELS: Registry[type[Support]] = Registry("support model", {Support.model: Support})
"""The support models by name: a new model is one class and one entry here."""
