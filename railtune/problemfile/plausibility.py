"""Warnings for a problem that is valid but probably not what was meant.

Every value of a problem file is checked against its plausible range when it
is read; what one value cannot show is caught here, on the damper as a whole:
natural frequencies that all miss the frequency grid (``k1 = 120`` written for
120 MN/m puts them near 1 Hz), or more mass per bay than a rail damper has.
The problem still runs; the command line prints each warning on one line.
"""

from __future__ import annotations

import math

import numpy as np

from railtune.model.dampers import Damper
from railtune.problem import Problem

__all__ = ["PLAUSIBLE_DAMPER_MASS_KG", "damper_warnings", "natural_frequencies"]

PLAUSIBLE_DAMPER_MASS_KG = 50.0
"""Largest plausible damper mass per bay, kg: rail dampers weigh a few to some 30 kg
per bay; more usually means a mass given in the wrong unit."""


def natural_frequencies(damper: Damper) -> tuple[float, ...]:
    """Return the damper's blocked-rail natural frequencies, Hz, ascending (numpy only).

    The same eigenvalues as :meth:`railtune.model.dampers.Damper.natural_frequencies`
    (the mass matrix is diagonal: ``M^-1/2 K M^-1/2`` is symmetric), without
    loading SciPy, so that the analysis commands can check every damper.
    """
    k, m = damper.matrices()
    scale = 1.0 / np.sqrt(np.diag(m))
    eig = np.linalg.eigvalsh(scale[:, None] * k * scale[None, :])
    return tuple(float(math.sqrt(max(lam, 0.0)) / (2 * math.pi)) for lam in np.sort(eig))


def damper_warnings(problem: Problem) -> list[str]:
    """Return one line per implausible damper of ``problem`` (its ``[damper]``, as used).

    On a tuning file the damper has its free parameters at their ``initial``
    values or midpoints, and the ``[reference_damper]`` is checked too.
    """
    dampers: list[tuple[str, object]] = [("[damper]", problem.track.damper)]
    if problem.tuning is not None and problem.tuning.reference is not None:
        dampers.append(("[reference_damper]", problem.tuning.reference))
    f = problem.frequency
    out = []
    for section, damper in dampers:
        if not isinstance(damper, Damper):  # none, or a mix built in code: no product
            continue
        where = f"{problem.source}: {section}"
        if problem.tuning is not None and section == "[damper]":
            where += " (free parameters at their initial values or midpoints)"
        natural = natural_frequencies(damper)
        if all(not f[0] <= n <= f[-1] for n in natural):
            shown = ", ".join(f"{n:.3g} Hz" for n in natural)
            out.append(f"{where}: the natural frequencies {shown} all lie outside the grid "
                       f"{f[0]:g}-{f[-1]:g} Hz, so the damper hardly acts there; check the "
                       f"units (stiffnesses in N/m: 120 MN/m is 120e6)")
        if damper.total_mass > PLAUSIBLE_DAMPER_MASS_KG:
            out.append(f"{where}: total mass {damper.total_mass:.4g} kg per bay is implausible "
                       f"for a rail damper (more than {PLAUSIBLE_DAMPER_MASS_KG:g} kg); check the "
                       f"units (masses in kg)")
    return out
