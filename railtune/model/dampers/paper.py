"""The paper's own closed forms for the two-mass damper, eqs (37) and (39).

Paper inconsistency (documented, with numbers)
----------------------------------------------
The paper's chain, eq (6), is rail - k1 - m1 - k2 - m2 ("m1-on-rail").  Its
natural-frequency formula, eq (37), is *not* that chain's: it is exact for the
reversed chain rail - k2 - m2 - k1 - m1 ("m2-on-rail").  For the paper's damper
(m1 3.65 kg, m2 3.514 kg, k1 50.63 MN/m, k2 5.617 MN/m) eq (37) gives the quoted
139 Hz and 859 Hz, while the eq-(6) chain has 189.8 Hz and 628.3 Hz.  Likewise
eq (39) turns 500/1300 Hz into k1 88.49, k2 95.44 MN/m only for the reversed
chain; the eq-(6) chain with those stiffnesses has 495.8/1310.9 Hz.  railtune
keeps the paper's formulas under their own names
(:func:`paper_eq37_natural_frequencies`, :func:`paper_eq39_stiffnesses`);
everything else computes natural frequencies from the model's own mass and
stiffness matrices.
"""

from __future__ import annotations

import math

__all__ = ["paper_eq37_natural_frequencies", "paper_eq39_stiffnesses"]


def paper_eq37_natural_frequencies(
    m1: float, m2: float, k1: float, k2: float
) -> tuple[float, float]:
    """Return the paper's eq (37) "natural frequencies" (low, high), Hz.

    ``nu_{l,h}^2 = (mu nu_1^2 + nu_2^2 -/+ sqrt((mu nu_1^2 + nu_2^2)^2
    - 4 nu_1^2 nu_2^2)) / 2`` with ``nu_i = sqrt(k_i / M_i) / (2 pi)`` and
    ``mu = 1 + M_1 / M_2`` (eq 38).

    Warnings
    --------
    Exact only for the reversed chain rail - k2 - m2 - k1 - m1
    (``Mounting.M2_ON_RAIL``), not for the paper's own eq-(6) chain: for the
    paper's damper this gives 139/859 Hz where the eq-(6) chain has
    189.8/628.3 Hz.  Use :meth:`TwoMassDamper.natural_frequencies`.
    """
    mu = 1 + m1 / m2
    n1 = k1 / m1 / (2 * math.pi) ** 2
    n2 = k2 / m2 / (2 * math.pi) ** 2
    s = mu * n1 + n2
    root = math.sqrt(s * s - 4 * n1 * n2)
    return math.sqrt((s - root) / 2), math.sqrt((s + root) / 2)


def paper_eq39_stiffnesses(
    f_low: float, f_high: float, m1: float, m2: float
) -> tuple[float, float]:
    """Return the paper's eq (39) stiffnesses (k1, k2), N/m, for two frequencies.

    Warnings
    --------
    Like eq (37) this belongs to the reversed chain (``Mounting.M2_ON_RAIL``):
    500/1300 Hz gives k1 88.49, k2 95.44 MN/m, and the paper's eq-(6) chain with
    those stiffnesses has 495.8/1310.9 Hz.  Use
    :meth:`TwoMassDamper.from_natural_frequencies`.
    """
    mu = 1 + m1 / m2
    s = f_low**2 + f_high**2
    root = math.sqrt(s * s - 4 * mu * f_low**2 * f_high**2)
    n1_sq = (s + root) / (2 * mu)
    n2_sq = (s - root) / 2
    return (2 * math.pi) ** 2 * n1_sq * m1, (2 * math.pi) ** 2 * n2_sq * m2

