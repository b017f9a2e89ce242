"""The three-mass chain damper: rail - k1 - m1 - k2 - m2 - k3 - m3, or reversed."""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.core.checks import check_positive
from railtune.core.errors import RailtuneError
from railtune.model.dampers.base import RAIL, MountedDamper, Mounting, Spring, check_mounting
from railtune.model.dampers.chain3 import chain3_eigenvalues, chain3_stiffnesses

__all__ = ["ThreeMassDamper"]


@dataclass(frozen=True, kw_only=True)
class ThreeMassDamper(MountedDamper):
    """Three-mass chain damper: rail - k1 - m1 - k2 - m2 - k3 - m3, or reversed.

    Attributes
    ----------
    m1, m2, m3 : float
        Masses, kg.
    k1, k2, k3 : float
        Spring stiffnesses, N/m.
    eta1, eta2, eta3 : float
        Loss factors of k1, k2 and k3.
    mounting : Mounting
        ``M1_ON_RAIL``: rail - k1 - m1 - k2 - m2 - k3 - m3 (the default);
        ``M3_ON_RAIL``: rail - k3 - m3 - k2 - m2 - k1 - m1 (as ``M2_ON_RAIL``
        reverses the two-mass chain).
    """

    m1: float
    m2: float
    m3: float
    k1: float
    k2: float
    k3: float
    eta1: float
    eta2: float
    eta3: float

    model: ClassVar[str] = "three-mass"
    mountings: ClassVar[tuple[Mounting, ...]] = (Mounting.M1_ON_RAIL, Mounting.M3_ON_RAIL)

    @classmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return ``m1, m2, m3, k1, k2, k3, eta1, eta2, eta3``."""
        return ("m1", "m2", "m3", "k1", "k2", "k3", "eta1", "eta2", "eta3")

    @staticmethod
    def _chain(mounting: Mounting) -> tuple[tuple[str, str, str], ...]:
        """(mass, stiffness, loss factor) names from the rail outwards."""
        order = (1, 2, 3) if mounting is Mounting.M1_ON_RAIL else (3, 2, 1)
        return tuple((f"m{i}", f"k{i}", f"eta{i}") for i in order)

    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Rail - k1 - m1 - k2 - m2 - k3 - m3, or for ``M3_ON_RAIL`` the reverse order."""
        chain = self._chain(self.mounting)
        return (tuple(m for m, _, _ in chain),
                tuple(Spring(i - 1 if i else RAIL, i, k, eta)
                      for i, (_, k, eta) in enumerate(chain)))

    def natural_frequency_expressions(self, values: Mapping[str, Any]) -> tuple[Any, Any, Any]:
        """Return the three natural frequencies, Hz, ascending, in closed form.

        The eigenvalues of ``M^-1/2 K M^-1/2`` by :func:`chain3_eigenvalues`
        (trigonometric cubic formula); floats or CasADi symbols.
        """
        v = {**self.values(), **values}
        chain = self._chain(self.mounting)
        lam = chain3_eigenvalues(*(v[m] for m, _, _ in chain), *(v[k] for _, k, _ in chain))
        return tuple(bk.sqrt(x) / (2 * math.pi) for x in lam)

    @classmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[ThreeMassDamper, ...]:
        """Return every damper with the blocked natural frequencies ``frequencies`` (three, Hz).

        The inverse eigenvalue problem of the chain with the given masses
        (``m1, m2, m3`` in ``masses``, ``eta1..eta3`` in ``loss_factors``, the
        mounting in ``options``): up to six stiffness triples, found by
        :func:`chain3_stiffnesses`, ordered by decreasing k1.

        Raises
        ------
        RailtuneError
            If the frequencies are not three ascending positive numbers, or no
            positive stiffnesses give them (spread them further apart).
        """
        if len(frequencies) != 3:
            raise RailtuneError(f"a three-mass damper has three natural frequencies, got "
                                f"{len(frequencies)}: {tuple(frequencies)!r} Hz")
        f = tuple(check_positive("ThreeMassDamper", "frequency", x, "Hz") for x in frequencies)
        if not f[0] < f[1] < f[2]:
            raise RailtuneError(f"the natural frequencies of a three-mass damper must be "
                                f"distinct and ascending, got {f!r} Hz")
        mounting = check_mounting(cls.model, cls.mountings,
                                  options.get("mounting", Mounting.M1_ON_RAIL))
        chain = cls._chain(mounting)
        lam1, lam2, lam3 = ((2 * math.pi * x) ** 2 for x in f)
        m_a, m_b, m_c = (masses[m] for m, _, _ in chain)
        out = []
        for ks in chain3_stiffnesses(m_a, m_b, m_c, (lam1, lam2, lam3)):
            try:
                fields: dict[str, Any] = {
                    **{m: masses[m] for m, _, _ in chain},
                    **{e: loss_factors[e] for _, _, e in chain},
                    **{k: x for (_, k, _), x in zip(chain, ks, strict=True)}}
                out.append(cls(**fields, mounting=mounting))
            except RailtuneError:  # a stiffness outside the plausible range: not a damper
                continue
        if not out:
            raise RailtuneError(
                f"no {mounting.value} three-mass damper with m1 = {masses['m1']} kg, m2 = "
                f"{masses['m2']} kg, m3 = {masses['m3']} kg has natural frequencies "
                f"{f[0]}, {f[1]} and {f[2]} Hz; spread them further apart")
        return tuple(sorted(out, key=lambda d: -d.k1))

