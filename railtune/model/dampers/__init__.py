"""Rail dampers: tuned mass absorbers clamped to the rail web at mid-bay.

To the track a damper is nothing but its dynamic stiffness k_d(omega), the
force it exerts on the rail per unit rail displacement (paper eqs (22), (25)).
The models are trees of masses and complex springs hanging from the rail, each
a :class:`~railtune.model.dampers.base.Damper` in a module of its own, registered
by name in :data:`DAMPER_MODELS`:

``one-mass``
    rail - k1 - m1 (:mod:`~railtune.model.dampers.one_mass`);
``two-mass``
    rail - k1 - m1 - k2 - m2, the paper's eq (6), or reversed
    (:mod:`~railtune.model.dampers.two_mass`);
``three-mass``
    rail - k1 - m1 - k2 - m2 - k3 - m3, or reversed
    (:mod:`~railtune.model.dampers.three_mass`; its inverse eigenproblem in
    :mod:`~railtune.model.dampers.chain3`);
``parallel``
    1 to 6 absorbers rail - k_i - m_i side by side (:mod:`~railtune.model.dampers.parallel`).

The paper's own closed forms, eqs (37) and (39), belong to a different chain than
its eq (6): they are kept under their own names in :mod:`~railtune.model.dampers.paper`.
A new model is one module with a ``Damper`` subclass and one :data:`DAMPER_MODELS` entry.
"""

from __future__ import annotations

from railtune.core.registry import Registry
from railtune.model.dampers.base import (
    RAIL,
    Damper,
    MountedDamper,
    Mounting,
    Spring,
    chain_stiffness,
)
from railtune.model.dampers.one_mass import OneMassDamper
from railtune.model.dampers.paper import paper_eq37_natural_frequencies, paper_eq39_stiffnesses
from railtune.model.dampers.parallel import ParallelDamper
from railtune.model.dampers.three_mass import ThreeMassDamper
from railtune.model.dampers.two_mass import TwoMassDamper, two_mass_min_ratio

__all__ = [
    "DAMPER_MODELS",
    "RAIL",
    "Damper",
    "MountedDamper",
    "Mounting",
    "OneMassDamper",
    "ParallelDamper",
    "Spring",
    "ThreeMassDamper",
    "TwoMassDamper",
    "chain_stiffness",
    "paper_eq37_natural_frequencies",
    "paper_eq39_stiffnesses",
    "two_mass_min_ratio",
]

DAMPER_MODELS: Registry[type[Damper]] = Registry("damper model", {
    cls.model: cls for cls in (TwoMassDamper, OneMassDamper, ThreeMassDamper, ParallelDamper)
})
"""The damper models by problem-file name: a new model is one class and one entry here."""
