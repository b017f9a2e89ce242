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

import dataclasses
import enum
import math
from abc import ABC, abstractmethod
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, ClassVar, Protocol, runtime_checkable

import numpy as np
import scipy.linalg

from railtune.core.checks import check_positive, check_quantity
from railtune.core.complexmath import complex_stiffness
from railtune.core.errors import RailtuneError

__all__ = [
    "DAMPER_MODELS",
    "RAIL",
    "Damper",
    "Mounting",
    "OneMassDamper",
    "Spring",
    "TrackDamper",
    "TwoMassDamper",
    "chain_stiffness",
    "damper_model",
    "paper_eq37_natural_frequencies",
    "paper_eq39_stiffnesses",
]


@runtime_checkable
class TrackDamper(Protocol):
    """What the track needs of a damper: its dynamic stiffness, numeric and symbolic.

    Physical dampers are :class:`Damper` subclasses; the convex relaxation's
    mix of absorbers satisfies this protocol without being one.
    """

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_d at ``frequency`` (Hz), complex N/m."""
        ...

    def stiffness_expression(self, omega: Any, values: dict[str, Any]) -> Any:
        """Return k_d at ``omega`` (rad/s) with parameters taken from ``values``."""
        ...


RAIL = -1
"""The parent index of a spring attached to the rail."""


@dataclass(frozen=True)
class Spring:
    """A complex spring of a damper: joins ``parent`` (a mass index or :data:`RAIL`) to ``child``.

    ``stiffness`` and ``loss_factor`` name the damper parameters that set
    ``k (1 + i eta)`` (paper eq 16).
    """

    parent: int
    child: int
    stiffness: str
    loss_factor: str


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



class Damper(ABC):
    """A rail damper: masses and complex springs hanging from the rail at one point.

    The written contract
    --------------------
    A model is a frozen, keyword-only dataclass subclass that defines

    * ``model`` (class variable): its problem-file name, the key of
      :data:`DAMPER_MODELS`;
    * :meth:`parameters_for` (class method): its parameter names, given the keys a
      problem file or a call supplies (models with a variable number of masses
      count them there);
    * :meth:`layout`: its mass parameter names (rail outwards) and its
      :class:`Spring` s, a tree hanging from the rail;
    * :meth:`from_natural_frequencies` (class method): the dampers with given
      blocked-rail natural frequencies;

    and, if its fields are not named after its parameters, :meth:`values` and
    :meth:`with_values`.  Everything else -- the dynamic stiffness numerically
    and symbolically (one code path), the mass and stiffness matrices on a
    blocked rail, the natural frequencies (``eigh``) and their closed forms
    (CasADi-ready), the modes, the total mass, the range checks and
    :meth:`to_dict` -- follows from the layout here, so a new model is one class
    and one :data:`DAMPER_MODELS` entry.
    """

    model: ClassVar[str]

    # -- what a model defines ---------------------------------------------------------

    @classmethod
    @abstractmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return the model's parameter names; ``keys`` are those supplied, if known."""

    @abstractmethod
    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Return the mass parameter names (mass index order) and the springs."""

    @classmethod
    @abstractmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[Damper, ...]:
        """Return the dampers (possibly several, possibly none) with these frequencies, Hz."""

    # -- parameters ---------------------------------------------------------------------

    @classmethod
    def parameter_quantity(cls, name: str) -> str:
        """Return the plausibility-table quantity of parameter ``name``, from the class alone.

        The models here name their parameters ``m<i>`` (kg), ``k<i>`` (N/m) and
        ``eta<i>`` (loss factor); a model named otherwise overrides this.
        """
        for prefix, quantity in (("eta", "loss_factor"), ("m", "damper_mass"),
                                 ("k", "damper_stiffness")):
            if name.startswith(prefix) and name[len(prefix):].isdigit():
                return quantity
        raise RailtuneError(f"{cls.__name__} has no parameter {name!r}")

    @classmethod
    def option_choices(cls) -> dict[str, tuple[tuple[str, ...], str]]:
        """Return the model's options: name -> (allowed values, default)."""
        return {}

    @classmethod
    def from_values(cls, values: Mapping[str, float], **options: str) -> Damper:
        """Return the damper with parameters ``values`` (SI) and ``options`` (e.g. mounting)."""
        return cls(**values, **options)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """The parameter names of this damper, in order."""
        return self.parameters_for(None)

    def values(self) -> dict[str, float]:
        """Return the parameters by name (SI units)."""
        return {name: getattr(self, name) for name in self.parameter_names}

    def with_values(self, **values: float) -> Damper:
        """Return a copy with the named parameters replaced (checked like any new damper)."""
        unknown = set(values) - set(self.parameter_names)
        if unknown:
            raise RailtuneError(f"a {self.model} damper has no parameter(s) {sorted(unknown)}; "
                                f"its parameters are {', '.join(self.parameter_names)}")
        return dataclasses.replace(self, **values)

    def options(self) -> dict[str, str]:
        """Return the model's non-numeric settings by name (e.g. the mounting)."""
        return {}

    def quantity(self, name: str) -> str:
        """Return the plausibility-table quantity of parameter ``name``."""
        masses, springs = self.layout()
        if name in masses:
            return "damper_mass"
        if any(s.stiffness == name for s in springs):
            return "damper_stiffness"
        if any(s.loss_factor == name for s in springs):
            return "loss_factor"
        raise RailtuneError(f"a {self.model} damper has no parameter {name!r}; its parameters "
                            f"are {', '.join(self.parameter_names)}")

    @property
    def mass_names(self) -> tuple[str, ...]:
        """Names of the mass parameters."""
        return self.layout()[0]

    def _check(self) -> None:
        for name, value in self.values().items():
            check_quantity(type(self).__name__, name, value, self.quantity(name))

    @property
    def total_mass(self) -> float:
        """Mass per bay, kg."""
        return self.total_mass_expression(self.values())

    def total_mass_expression(self, values: Mapping[str, Any]) -> Any:
        """Return the sum of the masses taken from ``values`` (numbers or CasADi symbols)."""
        v = {**self.values(), **values}
        return sum(v[m] for m in self.mass_names)

    def to_dict(self) -> dict[str, Any]:
        """Return ``model``, the options and every parameter, JSON-ready (SI units)."""
        return {"model": self.model, **self.options(), **self.values()}

    # -- the dynamic stiffness, numeric and symbolic from one code path ---------------

    def stiffness_expression(self, omega: Any, values: Mapping[str, Any]) -> Any:
        """Return k_d (N/m) at ``omega`` (rad/s); ``values`` override parameters.

        ``values`` may hold CasADi symbols (the result is then a
        :class:`~railtune.core.complexmath.SymComplex`) or dual numbers; missing
        names take this damper's values.  Working out from the free ends, each
        mass adds ``-omega^2 m`` and each spring joins what hangs below it in
        series; for the two-mass chain this is the paper's eqs (22), (25).
        """
        v = {**self.values(), **values}
        masses, springs = self.layout()
        complex_k = [complex_stiffness(v[s.stiffness], v[s.loss_factor]) for s in springs]

        def node(index: int) -> Any:
            z = -omega * omega * v[masses[index]]
            for s, k in zip(springs, complex_k, strict=True):
                if s.parent == index:
                    below = node(s.child)
                    z = z + k * below / (k + below)
            return z

        total = None
        for s, k in zip(springs, complex_k, strict=True):
            if s.parent == RAIL:
                below = node(s.child)
                term = k * below / (k + below)
                total = term if total is None else total + term
        return total

    def dynamic_stiffness(self, frequency: np.ndarray) -> np.ndarray:
        """Return k_d at ``frequency`` (Hz), complex N/m."""
        omega = 2 * np.pi * np.asarray(frequency, dtype=float)
        return self.stiffness_expression(omega, {})

    # -- the blocked rail: matrices, natural frequencies, modes --------------------------

    def matrices(self, values: Mapping[str, Any] | None = None) -> tuple[Any, Any]:
        """Return the stiffness and mass matrices (K, M) on a blocked rail.

        Real stiffnesses (N/m) and masses (kg) from ``values`` (default this
        damper's); nested lists of numbers or CasADi expressions when ``values``
        hold symbols, numpy arrays otherwise.
        """
        v = {**self.values(), **(values or {})}
        masses, springs = self.layout()
        n = len(masses)
        k = [[0.0] * n for _ in range(n)]
        for s in springs:
            ks = v[s.stiffness]
            k[s.child][s.child] = k[s.child][s.child] + ks
            if s.parent != RAIL:
                k[s.parent][s.parent] = k[s.parent][s.parent] + ks
                k[s.parent][s.child] = k[s.parent][s.child] - ks
                k[s.child][s.parent] = k[s.child][s.parent] - ks
        m = [[v[masses[i]] if i == j else 0.0 for j in range(n)] for i in range(n)]
        if values is None or all(isinstance(x, (int, float)) for x in v.values()):
            return np.array(k, dtype=float), np.array(m, dtype=float)
        return k, m

    def natural_frequencies(self) -> tuple[float, ...]:
        """Return the blocked-rail natural frequencies, Hz, ascending.

        From the eigenvalues of the model's own mass and stiffness matrices (real
        parts of the stiffnesses), so they belong to the mounting in use, unlike
        the paper's eq (37).
        """
        eig = scipy.linalg.eigh(*self.matrices(), eigvals_only=True)
        return tuple(float(math.sqrt(max(lam, 0.0)) / (2 * math.pi)) for lam in eig)

    def natural_frequency_expressions(self, values: Mapping[str, Any]) -> tuple[Any, ...]:
        """Return the natural frequencies (Hz, ascending) as closed-form expressions.

        Smooth in the parameters named in ``values`` (numbers or CasADi symbols),
        for the NLP's constraints; tested against :meth:`natural_frequencies`.
        """
        raise NotImplementedError(f"{type(self).__name__} has no closed-form natural frequencies")

    def modes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return the blocked-rail modes: frequencies (Hz), effective masses (kg), loss factors.

        With M-normalised mode shapes phi_r and the rigid influence vector iota =
        (1, ..., 1), the effective mass of mode r is ``(phi_r^T M iota)^2`` (they
        sum to the total mass) and, undamped,
        ``k_d(omega) = -omega^2 sum_r m_r omega_r^2 / (omega_r^2 - omega^2)``.  The
        modal loss factor is the strain-energy weighted mean of the springs'.
        """
        stiff, mass = self.matrices()
        lam, phi = scipy.linalg.eigh(stiff, mass)
        modal_mass = (phi.T @ mass @ np.ones(mass.shape[0])) ** 2
        v = self.values()
        _, springs = self.layout()
        energy = np.array([
            v[s.stiffness] * (phi[s.child] - (phi[s.parent] if s.parent != RAIL else 0.0)) ** 2
            for s in springs])
        etas = np.array([v[s.loss_factor] for s in springs])
        return (np.sqrt(np.maximum(lam, 0.0)) / (2 * np.pi), modal_mass,
                (etas @ energy) / energy.sum(axis=0))


@dataclass(frozen=True, kw_only=True)
class TwoMassDamper(Damper):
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

    model: ClassVar[str] = "two-mass"

    def __post_init__(self) -> None:
        object.__setattr__(self, "mounting", Mounting(self.mounting))
        self._check()

    @classmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return ``m1, m2, k1, k2, eta1, eta2``."""
        return ("m1", "m2", "k1", "k2", "eta1", "eta2")

    def options(self) -> dict[str, str]:
        """Return the mounting."""
        return {"mounting": self.mounting.value}

    @classmethod
    def option_choices(cls) -> dict[str, tuple[tuple[str, ...], str]]:
        """Return the mounting's values and default."""
        return {"mounting": (tuple(m.value for m in Mounting), Mounting.M1_ON_RAIL.value)}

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
        import casadi as ca

        v = {**self.values(), **values}
        m1, m2, k1, k2 = v["m1"], v["m2"], v["k1"], v["k2"]
        if self.mounting is Mounting.M1_ON_RAIL:  # rail - k1 - m1 - k2 - m2
            s = (k1 + k2) / m1 + k2 / m2
        else:  # rail - k2 - m2 - k1 - m1
            s = (k1 + k2) / m2 + k1 / m1
        p = k1 * k2 / (m1 * m2)
        root = ca.sqrt(s * s - 4 * p)
        return (ca.sqrt((s - root) / 2) / (2 * math.pi),
                ca.sqrt(2 * p / (s - root)) / (2 * math.pi))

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
class OneMassDamper(Damper):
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

    model: ClassVar[str] = "one-mass"

    def __post_init__(self) -> None:
        self._check()

    @classmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return ``m1, k1, eta1``."""
        return ("m1", "k1", "eta1")

    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Rail - k1 - m1."""
        return ("m1",), (Spring(RAIL, 0, "k1", "eta1"),)

    def natural_frequency_expressions(self, values: Mapping[str, Any]) -> tuple[Any]:
        """Return ``(sqrt(k1 / m1) / (2 pi),)``, Hz, for floats or CasADi symbols."""
        import casadi as ca

        v = {**self.values(), **values}
        return (ca.sqrt(v["k1"] / v["m1"]) / (2 * math.pi),)

    @classmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[OneMassDamper, ...]:
        """Return the damper with ``k1 = m1 (2 pi f)^2`` for the one frequency ``f``, Hz."""
        (f,) = frequencies
        f = check_positive("OneMassDamper", "frequency", f, "Hz")
        return (cls(m1=masses["m1"], k1=masses["m1"] * (2 * math.pi * f) ** 2,
                    eta1=loss_factors["eta1"]),)


DAMPER_MODELS: Mapping[str, type[Damper]] = MappingProxyType({
    cls.model: cls for cls in (TwoMassDamper, OneMassDamper)
})
"""The damper models by problem-file name: a new model is one class and one entry here."""


def damper_model(name: str) -> type[Damper]:
    """Return the damper class registered as ``name``.

    Raises
    ------
    RailtuneError
        For an unknown name, listing the registered models.
    """
    try:
        return DAMPER_MODELS[name]
    except (KeyError, TypeError):
        raise RailtuneError(f"unknown damper model {name!r}; the registered models are "
                            f"{', '.join(repr(m) for m in DAMPER_MODELS)}") from None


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
