"""Rail dampers: tuned mass absorbers clamped to the rail web at mid-bay.

To the track a damper is nothing but its dynamic stiffness k_d(omega), the
force it exerts on the rail per unit rail displacement (paper eqs (22), (25)).
Any object with ``dynamic_stiffness(frequency)`` and the symbolic hook
``stiffness_expression(omega, values)`` plugs into the track; the models here
are chains of masses and complex springs hanging from the rail.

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

import enum
import math
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np
import scipy.linalg

from railtune.core.checks import check_non_negative, check_positive
from railtune.core.complexmath import complex_stiffness
from railtune.core.errors import RailtuneError

__all__ = [
    "Damper",
    "Mounting",
    "OneMassDamper",
    "TwoMassDamper",
    "chain_matrices",
    "chain_stiffness",
    "paper_eq37_natural_frequencies",
    "paper_eq39_stiffnesses",
]


@runtime_checkable
class Damper(Protocol):
    """What the track needs of a damper: its dynamic stiffness."""

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_d at ``frequency`` (Hz), complex N/m."""
        ...

    def stiffness_expression(self, omega: Any, values: dict[str, Any]) -> Any:
        """Return k_d at ``omega`` (rad/s) with parameters taken from ``values``."""
        ...


def chain_stiffness(omega: Any, springs: tuple, masses: tuple) -> Any:
    """Return the dynamic stiffness of a chain of springs and masses on the rail.

    The chain is rail - springs[0] - masses[0] - springs[1] - masses[1] - ...,
    the last mass free.  Working back from the free end, each mass adds
    ``-omega^2 m`` and each spring ``k`` in series with what hangs below it.
    For two masses this equals the paper's eqs (22) and (25),
    ``k_d = k_1 (1 - K_1 / K_2)`` (tested against them).

    Parameters
    ----------
    omega : float or ndarray or CasADi expression
        Angular frequency, rad/s.
    springs : tuple
        Complex stiffnesses k (1 + i eta), N/m, from the rail outwards.
    masses : tuple
        Masses, kg, from the rail outwards.

    Returns
    -------
    complex or ndarray or SymComplex
        The force on the rail per unit rail displacement, N/m.
    """
    below = None
    for spring, mass in zip(reversed(springs), reversed(masses), strict=True):
        node = -omega * omega * mass
        if below is not None:
            node = node + below
        below = spring * node / (spring + node)
    return below


class Mounting(enum.Enum):
    """Which mass of a two-mass damper hangs on the rail."""

    M1_ON_RAIL = "m1-on-rail"  # rail - k1 - m1 - k2 - m2, paper eq (6)
    M2_ON_RAIL = "m2-on-rail"  # rail - k2 - m2 - k1 - m1, the chain eq (37) belongs to


def chain_matrices(masses, springs) -> tuple[np.ndarray, np.ndarray]:
    """Return the stiffness and mass matrices (K, M) of a chain on a blocked rail.

    ``springs[0]`` joins the (fixed) rail to ``masses[0]``, ``springs[i]`` joins
    ``masses[i-1]`` to ``masses[i]``; real stiffnesses, N/m, and masses, kg.
    """
    n = len(masses)
    stiff = np.zeros((n, n))
    for i, k in enumerate(springs):
        stiff[i, i] += k
        if i > 0:
            stiff[i - 1, i - 1] += k
            stiff[i - 1, i] -= k
            stiff[i, i - 1] -= k
    return stiff, np.diag(np.asarray(masses, dtype=float))


def _chain_frequencies(masses: tuple, springs: tuple) -> tuple[float, ...]:
    """Blocked-rail natural frequencies (Hz) of a chain from its M and K matrices."""
    eig = scipy.linalg.eigh(*chain_matrices(masses, springs), eigvals_only=True)
    return tuple(float(math.sqrt(max(lam, 0.0)) / (2 * math.pi)) for lam in eig)


@dataclass(frozen=True, kw_only=True)
class TwoMassDamper:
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
    mounting: Mounting = Mounting.M1_ON_RAIL

    parameter_names = ("m1", "m2", "k1", "k2", "eta1", "eta2")

    def __post_init__(self) -> None:
        for name, unit in (("m1", "kg"), ("m2", "kg"), ("k1", "N/m"), ("k2", "N/m")):
            object.__setattr__(
                self, name, check_positive("TwoMassDamper", name, getattr(self, name), unit)
            )
        for name in ("eta1", "eta2"):
            object.__setattr__(
                self, name, check_non_negative("TwoMassDamper", name, getattr(self, name), "")
            )
        object.__setattr__(self, "mounting", Mounting(self.mounting))

    @property
    def model(self) -> str:
        """The problem-file name of this damper model."""
        return "two-mass"

    @property
    def total_mass(self) -> float:
        """Mass per bay, kg."""
        return self.m1 + self.m2

    def values(self) -> dict[str, float]:
        """Return the parameters by name."""
        return {name: getattr(self, name) for name in self.parameter_names}

    def _chain(self, v: dict[str, Any]) -> tuple[tuple, tuple]:
        k1 = complex_stiffness(v["k1"], v["eta1"])
        k2 = complex_stiffness(v["k2"], v["eta2"])
        if self.mounting is Mounting.M1_ON_RAIL:
            return (k1, k2), (v["m1"], v["m2"])
        return (k2, k1), (v["m2"], v["m1"])

    def stiffness_expression(self, omega: Any, values: dict[str, Any]) -> Any:
        """Return k_d (N/m) at ``omega`` (rad/s); ``values`` override parameters.

        ``values`` may hold CasADi symbols; missing names take this damper's
        values.  Paper eqs (22), (25) for ``M1_ON_RAIL``.
        """
        v = {**self.values(), **values}
        springs, masses = self._chain(v)
        return chain_stiffness(omega, springs, masses)

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_d at ``frequency`` (Hz), complex N/m."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float)
        return self.stiffness_expression(omega, {})

    def natural_frequencies(self) -> tuple[float, float]:
        """Return the (low, high) natural frequencies on a blocked rail, Hz.

        Computed from the chain's own mass and stiffness matrices (real parts of
        the stiffnesses), so they belong to the mounting in use, unlike the
        paper's eq (37).
        """
        springs, masses = self._chain({"k1": self.k1, "k2": self.k2, "eta1": 0.0,
                                       "eta2": 0.0, "m1": self.m1, "m2": self.m2})
        low, high = _chain_frequencies(masses, tuple(float(np.real(k)) for k in springs))
        return low, high

    @classmethod
    def from_natural_frequencies(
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
        mounting = Mounting(mounting)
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


@dataclass(frozen=True, kw_only=True)
class OneMassDamper:
    """Single-mass rail damper: rail - k1 - m1.

    Attributes
    ----------
    m1 : float
        Mass, kg.
    k1 : float
        Stiffness, N/m.
    eta1 : float
        Loss factor of k1.
    """

    m1: float
    k1: float
    eta1: float

    parameter_names = ("m1", "k1", "eta1")

    def __post_init__(self) -> None:
        object.__setattr__(self, "m1", check_positive("OneMassDamper", "m1", self.m1, "kg"))
        object.__setattr__(self, "k1", check_positive("OneMassDamper", "k1", self.k1, "N/m"))
        object.__setattr__(
            self, "eta1", check_non_negative("OneMassDamper", "eta1", self.eta1, "")
        )

    @property
    def model(self) -> str:
        """The problem-file name of this damper model."""
        return "one-mass"

    @property
    def total_mass(self) -> float:
        """Mass per bay, kg."""
        return self.m1

    def values(self) -> dict[str, float]:
        """Return the parameters by name."""
        return {name: getattr(self, name) for name in self.parameter_names}

    def stiffness_expression(self, omega: Any, values: dict[str, Any]) -> Any:
        """Return k_d (N/m) at ``omega`` (rad/s); ``values`` override parameters."""
        v = {**self.values(), **values}
        return chain_stiffness(omega, (complex_stiffness(v["k1"], v["eta1"]),), (v["m1"],))

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_d at ``frequency`` (Hz), complex N/m."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float)
        return self.stiffness_expression(omega, {})

    def natural_frequencies(self) -> tuple[float]:
        """Return the blocked-rail natural frequency sqrt(k1/m1)/(2 pi), Hz."""
        return (math.sqrt(self.k1 / self.m1) / (2 * math.pi),)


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
