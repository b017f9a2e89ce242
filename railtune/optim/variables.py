"""Design variables scaled to [0, 1] for the solver, and the samples multistarts begin from.

A user writes a parameter's bounds in its SI unit; IPOPT sees ``z`` in [0, 1], logarithmic
for stiffnesses and masses (which span decades) and linear for loss factors, so that every
variable is O(1) whatever its unit.  Tuning fits the damper's and calibration the support's
parameters through the same map.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from railtune.core import backend as bk

__all__ = ["AT_BOUND_RTOL", "DesignVariable", "at_bound", "latin_hypercube"]

AT_BOUND_RTOL = 1e-3
"""How close to a bound a solved variable counts as on it: 0.1 % of the bound for a
log-scaled variable, 0.1 % of the range for a linear one (tuned designs and fitted tracks)."""


@dataclass(frozen=True)
class DesignVariable:
    """A free model parameter with bounds and a scaling for the NLP.

    Attributes
    ----------
    name : str
        The parameter (a damper's ``parameter_names`` entry, or a support field).
    lower, upper : float
        Bounds in the parameter's SI unit.
    initial : float or None
        Starting value for ``start = "given"``.
    log : bool
        Scale logarithmically (masses and stiffnesses) or linearly (loss factors).
        IPOPT sees ``z`` in [0, 1] either way.
    """

    name: str
    lower: float
    upper: float
    initial: float | None = None
    log: bool = True

    def to_physical(self, z: Any) -> Any:
        """Map the scaled variable z in [0, 1] to the parameter (numeric or CasADi)."""
        if self.log:
            return self.lower * bk.exp(math.log(self.upper / self.lower) * z)
        return self.lower + (self.upper - self.lower) * z

    def to_scaled(self, value: float) -> float:
        """Map a parameter value to z in [0, 1]."""
        if self.log:
            return math.log(value / self.lower) / math.log(self.upper / self.lower)
        return (value - self.lower) / (self.upper - self.lower)

    @property
    def midpoint(self) -> float:
        """Middle of the bounds in the scaled variable (geometric mean for log)."""
        return float(self.to_physical(0.5))


def latin_hypercube(n: int, count: int, seed: int = 0) -> np.ndarray:
    """Return ``count`` Latin-hypercube points in [0, 1]^n (deterministic for a ``seed``)."""
    rng = np.random.default_rng(seed)
    cut = (np.arange(count)[:, None] + rng.random((count, n))) / count
    for j in range(n):
        cut[:, j] = cut[rng.permutation(count), j]
    return cut


def at_bound(variables: Iterable[DesignVariable], values: Mapping[str, float]) -> dict[str, str]:
    """Return the variables whose value lies within :data:`AT_BOUND_RTOL` of a bound.

    Maps each such variable's name to ``"lower"`` or ``"upper"``; empty when none is.
    """
    out = {}
    for v in variables:
        for side, bound in (("lower", v.lower), ("upper", v.upper)):
            scale = abs(bound) if v.log else v.upper - v.lower
            if abs(values[v.name] - bound) <= AT_BOUND_RTOL * scale:
                out[v.name] = side
                break
    return out
