"""Calibration: fit the track's support parameters to measurements of it.

The measurement kinds (a decay rate, a point receptance, ...) are registered in
:data:`railtune.calibration.measurements.MEASUREMENTS`; :func:`railtune.calibration.fit.fit`
fits any of them, with the statuses, variables and IPOPT adapter of :mod:`railtune.optim`.
The names below load :mod:`railtune.calibration.fit` (and CasADi) on first use only, so
that reading a problem's measurements does not.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["CalibrationSpec", "Fit", "FitOptions", "fit"]


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module("railtune.calibration.fit"), name)
    raise AttributeError(f"module 'railtune.calibration' has no attribute {name!r}")
