"""Registries: the named plug points (damper models, objectives, measurements, materials ...).

A registry maps the name a problem file uses to the class (or factory) behind it. A new
model is one module and one :meth:`Registry.register` call; an unknown name fails loudly,
naming the registered ones and the closest match.
"""

from __future__ import annotations

import contextlib
import difflib
from collections.abc import Iterator, Mapping, Sequence
from typing import Generic, TypeVar, overload

from railtune.core.errors import RailtuneError

__all__ = ["Registry"]

_T = TypeVar("_T")


class Registry(Mapping[str, _T], Generic[_T]):
    """Named entries of one kind, in registration order.

    Parameters
    ----------
    what : str
        What an entry is, for messages ("damper model").
    entries : Mapping, optional
        The initial entries.

    Examples
    --------
    >>> models = Registry("damper model", {"one-mass": int})
    >>> models.lookup("one-mass")
    <class 'int'>
    """

    def __init__(self, what: str, entries: Mapping[str, _T] | None = None) -> None:
        self.what = what
        self._entries: dict[str, _T] = {}
        for name, entry in (entries or {}).items():
            self.register(name, entry)

    def __getitem__(self, name: str) -> _T:
        return self._entries[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self.what!r}, {list(self._entries)})"

    @property
    def names(self) -> Sequence[str]:
        """The registered names in order, a live view: a later registration shows in it."""
        return _Names(self)

    def register(self, name: str, entry: _T) -> _T:
        """Add ``entry`` as ``name`` and return it; a name is registered once."""
        if not isinstance(name, str) or not name:
            raise RailtuneError(f"a {self.what} is registered under a non-empty name, "
                                f"not {name!r}")
        if name in self._entries:
            raise RailtuneError(f"a {self.what} named {name!r} is already registered")
        self._entries[name] = entry
        return entry

    def unregister(self, name: str) -> None:
        """Remove ``name`` (for plug-ins and tests that add an entry for a while)."""
        self.lookup(name)
        del self._entries[name]

    @contextlib.contextmanager
    def registered(self, name: str, entry: _T) -> Iterator[_T]:
        """Register ``entry`` as ``name`` for the duration of a ``with`` block."""
        self.register(name, entry)
        try:
            yield entry
        finally:
            del self._entries[name]

    def lookup(self, name: str) -> _T:
        """Return the entry ``name``.

        Raises
        ------
        RailtuneError
            For an unknown name: the message names the closest registered name and
            lists them all.
        """
        try:
            return self._entries[name]
        except (KeyError, TypeError):
            pass
        names = list(self._entries)
        match = difflib.get_close_matches(str(name), names, n=1, cutoff=0.6)
        hint = f"did you mean {match[0]!r}? " if match else ""
        raise RailtuneError(f"unknown {self.what} {name!r}; {hint}the registered "
                            f"{self.what}s are {', '.join(repr(n) for n in names)}") from None


class _Names(Sequence[str]):
    """The names of a :class:`Registry`, read at each use (for choices fixed before a plug-in)."""

    def __init__(self, registry: Registry) -> None:
        self._registry = registry

    @overload
    def __getitem__(self, index: int) -> str: ...

    @overload
    def __getitem__(self, index: slice) -> Sequence[str]: ...

    def __getitem__(self, index: int | slice) -> str | Sequence[str]:
        return list(self._registry)[index]

    def __len__(self) -> int:
        return len(self._registry)

    def __contains__(self, name: object) -> bool:
        return name in self._registry

    def __repr__(self) -> str:
        return repr(tuple(self))
