"""Independent absorbers side by side, each mass on its own spring to the rail."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re
import types
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from railtune.core import backend as bk
from railtune.core.checks import check_positive
from railtune.core.errors import RailtuneError
from railtune.model.dampers.base import RAIL, Damper, Spring

__all__ = ["ParallelDamper"]


_INDEXED = re.compile(r"(m|k|eta)([1-9][0-9]*)")


class _class_or_instance_method:  # lower case: used like classmethod
    """Like ``classmethod``, but called on an instance it receives the instance."""

    def __init__(self, function: Any) -> None:
        self.function = function
        self.__doc__ = function.__doc__

    def __get__(self, instance: Any, owner: type) -> Any:
        return types.MethodType(self.function, owner if instance is None else instance)


@dataclass(frozen=True, kw_only=True)
class ParallelDamper(Damper):
    """Independent absorbers side by side: each mass on its own spring to the rail.

    ``k_d = sum_i k_i (1 + i eta_i) (-omega^2 m_i) / (k_i (1 + i eta_i) - omega^2 m_i)``.
    Its parameters are ``m1..mn``, ``k1..kn`` and ``eta1..etan`` (1 <= n <= 6),
    read by name through :meth:`values` (``damper.values()["k2"]``).

    Attributes
    ----------
    masses : tuple of float
        Absorber masses m_i, kg.
    stiffnesses : tuple of float
        Their springs' stiffnesses k_i, N/m.
    loss_factors : tuple of float
        Their springs' loss factors eta_i.
    """

    masses: tuple[float, ...]
    stiffnesses: tuple[float, ...]
    loss_factors: tuple[float, ...]

    model: ClassVar[str] = "parallel"
    max_absorbers: ClassVar[int] = 6

    def __post_init__(self) -> None:
        for name in ("masses", "stiffnesses", "loss_factors"):
            object.__setattr__(self, name, tuple(float(x) for x in getattr(self, name)))
        n = len(self.masses)
        if not 1 <= n <= self.max_absorbers or len(self.stiffnesses) != n or len(
                self.loss_factors) != n:
            raise RailtuneError(
                f"a parallel damper has 1 to {self.max_absorbers} absorbers, each with a mass, "
                f"a stiffness and a loss factor; got {len(self.masses)} masses, "
                f"{len(self.stiffnesses)} stiffnesses and {len(self.loss_factors)} loss factors")
        self._check()

    @_class_or_instance_method
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return ``m1..mn, k1..kn, eta1..etan`` for the n the ``keys`` give.

        Keys other than ``m<i>``, ``k<i>`` and ``eta<i>`` (the model, say) are
        ignored.  Called on a damper with ``keys`` None, returns its own names;
        on the class, ``keys`` are needed.

        Raises
        ------
        RailtuneError
            Unless the indices of each letter are exactly 1..n, the same n for
            all three, with 1 <= n <= 6; naming what is missing.
        """
        if keys is None:
            if isinstance(cls, ParallelDamper):
                return cls.parameter_names
            raise RailtuneError("a parallel damper's parameters follow from its keys (m1..mn, "
                                "k1..kn, eta1..etan): pass them, or ask a damper for its "
                                "parameter_names")
        found: dict[str, set[int]] = {"m": set(), "k": set(), "eta": set()}
        for key in keys:
            match = _INDEXED.fullmatch(key)
            if match:
                found[match[1]].add(int(match[2]))
        n = max(max(s, default=0) for s in found.values())
        if n == 0:
            raise RailtuneError("a parallel damper needs its absorbers' m1..mn (kg), k1..kn "
                                "(N/m) and eta1..etan for some n from 1 to "
                                f"{cls.max_absorbers}; none given")
        if n > cls.max_absorbers:
            raise RailtuneError(f"a parallel damper has at most {cls.max_absorbers} absorbers, "
                                f"got indices up to {n}")
        missing = [f"{letter}{i}" for letter in found for i in range(1, n + 1)
                   if i not in found[letter]]
        if missing:
            need = "m1, k1 and eta1" if n == 1 else f"m1..m{n}, k1..k{n} and eta1..eta{n}"
            raise RailtuneError(f"a parallel damper with {n} absorber{'s' * (n > 1)} needs "
                                f"{need}; missing {', '.join(missing)}")
        return cls._names(n)

    @staticmethod
    def _names(n: int) -> tuple[str, ...]:
        return tuple(f"{letter}{i}" for letter in ("m", "k", "eta") for i in range(1, n + 1))

    @property
    def parameter_names(self) -> tuple[str, ...]:
        """``m1..mn, k1..kn, eta1..etan`` for this damper's n absorbers."""
        return self._names(len(self.masses))

    def values(self) -> dict[str, float]:
        """Return the parameters by name: ``m<i>``, ``k<i>``, ``eta<i>`` (SI units)."""
        n = len(self.masses)
        return dict(zip(self._names(n), (*self.masses, *self.stiffnesses, *self.loss_factors),
                        strict=True))

    def with_values(self, **values: float) -> ParallelDamper:
        """Return a copy with the named parameters replaced (checked like any new damper)."""
        unknown = set(values) - set(self.parameter_names)
        if unknown:
            raise RailtuneError(f"a parallel damper with {len(self.masses)} absorbers has no "
                                f"parameter(s) {sorted(unknown)}; its parameters are "
                                f"{', '.join(self.parameter_names)}")
        return dataclasses.replace(self, **self._absorbers({**self.values(), **values},
                                                            len(self.masses)))

    @classmethod
    def from_values(cls, values: Mapping[str, float], **options: str) -> ParallelDamper:
        """Return the damper with parameters ``m1..mn``, ``k1..kn``, ``eta1..etan`` (SI)."""
        if options:
            raise RailtuneError(f"a parallel damper has no options, got {sorted(options)}")
        names = cls.parameters_for(values)
        unknown = set(values) - set(names)
        if unknown:
            raise RailtuneError(f"a parallel damper has no parameter(s) {sorted(unknown)}; its "
                                f"parameters are {', '.join(names)}")
        return cls(**cls._absorbers(values, len(names) // 3))

    @staticmethod
    def _absorbers(values: Mapping[str, float], n: int) -> dict[str, Any]:
        """Return the fields ``masses``, ``stiffnesses``, ``loss_factors`` from ``values``."""
        return {"masses": tuple(values[f"m{i}"] for i in range(1, n + 1)),
                "stiffnesses": tuple(values[f"k{i}"] for i in range(1, n + 1)),
                "loss_factors": tuple(values[f"eta{i}"] for i in range(1, n + 1))}

    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Absorber i: rail - k<i> - m<i>."""
        n = len(self.masses)
        return (tuple(f"m{i}" for i in range(1, n + 1)),
                tuple(Spring(RAIL, i - 1, f"k{i}", f"eta{i}") for i in range(1, n + 1)))

    def natural_frequency_expressions(self, values: Mapping[str, Any]) -> tuple[Any, ...]:
        """Return ``sqrt(k_i / m_i) / (2 pi)``, Hz, ascending, for floats or CasADi symbols.

        Sorted by an odd-even transposition network of ``fmin``/``fmax``
        comparators (n rounds sort n values): continuous, and differentiable
        wherever no two absorbers share a frequency.
        """
        v = {**self.values(), **values}
        n = len(self.masses)
        f = [bk.sqrt(v[f"k{i}"] / v[f"m{i}"]) / (2 * math.pi) for i in range(1, n + 1)]
        for sweep in range(n):
            for i in range(sweep % 2, n - 1, 2):
                f[i], f[i + 1] = bk.fmin(f[i], f[i + 1]), bk.fmax(f[i], f[i + 1])
        return tuple(f)

    @classmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[ParallelDamper, ...]:
        """Return the dampers with absorbers at ``frequencies`` (Hz): ``k_i = m_i (2 pi f_i)^2``.

        Absorber i has mass ``m<i>`` and loss factor ``eta<i>``; every distinct
        assignment of the frequencies to the absorbers is one damper (absorbers
        with equal mass and loss factor are interchangeable), the one giving
        ``frequencies[i - 1]`` to absorber i first.
        """
        if options:
            raise RailtuneError(f"a parallel damper has no options, got {sorted(options)}")
        n = len(frequencies)
        f = [check_positive("ParallelDamper", "frequency", x, "Hz") for x in frequencies]
        try:
            m = [masses[f"m{i}"] for i in range(1, n + 1)]
            eta = [loss_factors[f"eta{i}"] for i in range(1, n + 1)]
        except KeyError as exc:
            raise RailtuneError(f"a parallel damper with {n} frequencies needs m1..m{n} and "
                                f"eta1..eta{n}; missing {exc.args[0]}") from None
        out, seen = [], set()
        for order in itertools.permutations(range(n)):
            key = tuple(sorted((m[i], eta[i], f[j]) for i, j in enumerate(order)))
            if key not in seen:
                seen.add(key)
                out.append(cls(masses=tuple(m), loss_factors=tuple(eta),
                               stiffnesses=tuple(m[i] * (2 * math.pi * f[j]) ** 2
                                                 for i, j in enumerate(order))))
        return tuple(out)

    @classmethod
    def realisable_targets(cls, frequencies: tuple[float, ...], *, masses: Mapping[str, float],
                           loss_factors: Mapping[str, float], **options: Any
                           ) -> tuple[tuple[float, ...], ...]:
        """Return ``(frequencies,)``: independent absorbers can have any frequencies."""
        return (tuple(float(f) for f in frequencies),)

