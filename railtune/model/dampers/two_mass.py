"""The two-mass chain damper, the paper's eq (6): rail - k1 - m1 - k2 - m2, or reversed."""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.core.checks import check_positive
from railtune.core.errors import RailtuneError
from railtune.model.dampers.base import RAIL, MountedDamper, Mounting, Spring, check_mounting

__all__ = ["TwoMassDamper", "two_mass_min_ratio"]


@dataclass(frozen=True, kw_only=True)
class TwoMassDamper(MountedDamper):
    """Two-mass rail damper (the pair on both sides of the web counts as one).

    Attributes
    ----------
    m1, m2 : float
        Masses, kg.
    k1, k2 : float
        Spring stiffnesses, N/m.
    eta1, eta2 : float
        Loss factors of k1 and k2.
    mounting : Mounting
        ``M1_ON_RAIL``: rail - k1 - m1 - k2 - m2 (paper eq 6, the default);
        ``M2_ON_RAIL``: rail - k2 - m2 - k1 - m1.
    """

    m1: float
    m2: float
    k1: float
    k2: float
    eta1: float
    eta2: float

    model: ClassVar[str] = "two-mass"
    mountings: ClassVar[tuple[Mounting, ...]] = (Mounting.M1_ON_RAIL, Mounting.M2_ON_RAIL)

    @classmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return ``m1, m2, k1, k2, eta1, eta2``."""
        return ("m1", "m2", "k1", "k2", "eta1", "eta2")

    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Rail - k1 - m1 - k2 - m2, or for ``M2_ON_RAIL`` rail - k2 - m2 - k1 - m1."""
        if self.mounting is Mounting.M1_ON_RAIL:
            return ("m1", "m2"), (Spring(RAIL, 0, "k1", "eta1"), Spring(0, 1, "k2", "eta2"))
        return ("m2", "m1"), (Spring(RAIL, 0, "k2", "eta2"), Spring(0, 1, "k1", "eta1"))

    def natural_frequency_expressions(self, values: Mapping[str, Any]) -> tuple[Any, Any]:
        """Return (low, high), Hz: the closed-form eigenvalues of the 2x2 pencil (K, M).

        From the sum ``s`` and product ``p`` of the squared angular frequencies;
        the high one as ``sqrt(2 p / (s - root))``, which does not cancel.
        Works for floats and CasADi symbols.
        """
        v = {**self.values(), **values}
        m1, m2, k1, k2 = v["m1"], v["m2"], v["k1"], v["k2"]
        if self.mounting is Mounting.M1_ON_RAIL:  # rail - k1 - m1 - k2 - m2
            s = (k1 + k2) / m1 + k2 / m2
        else:  # rail - k2 - m2 - k1 - m1
            s = (k1 + k2) / m2 + k1 / m1
        p = k1 * k2 / (m1 * m2)
        root = bk.sqrt(s * s - 4 * p)
        return (bk.sqrt((s - root) / 2) / (2 * math.pi),
                bk.sqrt(2 * p / (s - root)) / (2 * math.pi))

    @classmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[TwoMassDamper, ...]:
        """Return the dampers with blocked natural frequencies ``frequencies`` (two, Hz).

        See :meth:`from_frequency_pair`; ``masses`` holds m1 and m2,
        ``loss_factors`` eta1 and eta2 and ``options`` the mounting.
        """
        f_low, f_high = frequencies
        return cls.from_frequency_pair(f_low=f_low, f_high=f_high, m1=masses["m1"],
                                       m2=masses["m2"], eta1=loss_factors["eta1"],
                                       eta2=loss_factors["eta2"], **options)

    @classmethod
    def from_frequency_pair(
        cls,
        *,
        f_low: float,
        f_high: float,
        m1: float,
        m2: float,
        eta1: float,
        eta2: float,
        mounting: Mounting = Mounting.M1_ON_RAIL,
    ) -> tuple[TwoMassDamper, ...]:
        """Return the dampers with blocked natural frequencies ``f_low``, ``f_high``.

        Two target frequencies and the masses fix k1 and k2 through the sum and
        product of the squared natural frequencies; that leaves a quadratic with
        up to two positive roots, so up to two dampers (different mode shapes)
        exist.  They are returned ordered by decreasing k1 (for ``M2_ON_RAIL``
        the first is the paper's eq (39) choice).

        Raises
        ------
        RailtuneError
            If no real positive stiffnesses give those frequencies.
        """
        f_low = check_positive("TwoMassDamper", "f_low", f_low, "Hz")
        f_high = check_positive("TwoMassDamper", "f_high", f_high, "Hz")
        if not f_low < f_high:
            raise RailtuneError(
                f"f_low must be below f_high, got {f_low!r} Hz and {f_high!r} Hz"
            )
        mounting = check_mounting(cls.model, cls.mountings, mounting)
        # ma hangs on the rail through kA; mb hangs on ma through kB.
        ma, mb = (m1, m2) if mounting is Mounting.M1_ON_RAIL else (m2, m1)
        wl, wh = (2 * math.pi * f_low) ** 2, (2 * math.pi * f_high) ** 2
        s, p = wl + wh, wl * wh
        qa, qb, qc = 1 / ma + 1 / mb, -s, p * mb
        disc = qb * qb - 4 * qa * qc
        if disc < 0:
            ratio = math.sqrt(s * s / (4 * p * (1 + mb / ma))) if p > 0 else 0.0
            raise RailtuneError(
                f"no {mounting.value} two-mass damper with m1 = {m1} kg, m2 = {m2} kg has "
                f"natural frequencies {f_low} Hz and {f_high} Hz; spread them further "
                f"apart (the frequency gap is {ratio:.3f} of the smallest possible)"
            )
        out = []
        for kb in sorted({(-qb + math.sqrt(disc)) / (2 * qa), (-qb - math.sqrt(disc)) / (2 * qa)}):
            ka = p * ma * mb / kb
            k1, k2 = (ka, kb) if mounting is Mounting.M1_ON_RAIL else (kb, ka)
            out.append(cls(m1=m1, m2=m2, k1=k1, k2=k2, eta1=eta1, eta2=eta2,
                           mounting=mounting))
        return tuple(sorted(out, key=lambda d: -d.k1))

    @classmethod
    def realisable_targets(cls, frequencies: tuple[float, ...], *, masses: Mapping[str, float],
                           loss_factors: Mapping[str, float], **options: Any
                           ) -> tuple[tuple[float, ...], ...]:
        """Return ``((f_low, f_high),)`` if the chain can have them, else three spread pairs.

        The chain rail - ka - ma - kb - mb has ``f_high / f_low >=``
        :func:`two_mass_min_ratio` ``(ma, mb)``; a closer pair is spread to 1.001
        times that ratio about its geometric mean, above ``f_low`` and below
        ``f_high``, in that order of preference.
        """
        f_low, f_high = frequencies
        mounting = check_mounting(cls.model, cls.mountings,
                                  options.get("mounting", Mounting.M1_ON_RAIL))
        ma, mb = ((masses["m1"], masses["m2"]) if mounting is Mounting.M1_ON_RAIL
                  else (masses["m2"], masses["m1"]))
        ratio = two_mass_min_ratio(ma, mb) * 1.001
        if f_high / f_low >= ratio:
            return ((f_low, f_high),)
        g = math.sqrt(f_low * f_high)
        return ((g / math.sqrt(ratio), g * math.sqrt(ratio)), (f_low, f_low * ratio),
                (f_high / ratio, f_high))


def two_mass_min_ratio(ma: float, mb: float) -> float:
    """Return the smallest ``f_high / f_low`` of a chain rail - ka - ma - kb - mb.

    Over all ka, kb > 0 the ratio of the blocked natural frequencies is least
    when the two roots of the stiffness quadratic of
    :meth:`TwoMassDamper.from_frequency_pair` coincide:
    ``(f_high / f_low)^2 = 2 mu - 1 + sqrt((2 mu - 1)^2 - 1)`` with
    ``mu = 1 + mb / ma``.
    """
    mu = 1 + mb / ma
    x = (2 * mu - 1) + math.sqrt((2 * mu - 1) ** 2 - 1)
    return math.sqrt(x)

