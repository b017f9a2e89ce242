"""Records: frozen dataclasses to JSON-ready data and back, field by field.

Every result serialises through here, so that one set of rules says what a
record file holds: a dataclass becomes an object of its fields (in declaration
order), a tuple or list a list, a mapping an object with string keys, an enum
its value, a real array nested lists, a complex array or number an object
``{"real": ..., "imag": ...}``.  Reading walks the field annotations the same
way, so a record read back is of the declared types (tuples stay tuples,
arrays come back read-only where the class freezes them).

Field metadata (:data:`NOT_RECORDED`, :data:`OMIT_EMPTY`) leaves out what a
record file does not carry (receptances, solver objects) or an empty value.
A type the rules do not know (a damper, whose parameters depend on its model)
is written and read by a :class:`Codec` the caller passes.  Hand-written rather
than cattrs: the rules above are all railtune needs, and they fix the JSON that
files already hold.
"""

from __future__ import annotations

import dataclasses
import enum
import sys
import types
import typing
from collections.abc import Callable, Mapping, Sequence
from typing import Any, ClassVar, TypeVar

import numpy as np

from railtune.core.errors import RailtuneError

__all__ = ["NOT_RECORDED", "OMIT_EMPTY", "Codec", "Record", "from_data", "to_data"]

_KEY = "railtune.record"
NOT_RECORDED: Mapping[str, str] = types.MappingProxyType({_KEY: "skip"})
"""Field metadata: the field is not in the record (it must have a default to be read back)."""
OMIT_EMPTY: Mapping[str, str] = types.MappingProxyType({_KEY: "omit-empty"})
"""Field metadata: the field is left out of the record when empty (read back as its default)."""

T = TypeVar("T")


@dataclasses.dataclass(frozen=True)
class Codec:
    """How a type the record rules do not cover is written and read.

    Attributes
    ----------
    kind : type
        The type (instances of subclasses are written by it too).
    write : callable
        ``write(value) -> data``, JSON-ready.
    read : callable
        ``read(data) -> value``.
    """

    kind: type
    write: Callable[[Any], Any]
    read: Callable[[Any], Any]


def _codec(codecs: Sequence[Codec], kind: Any) -> Codec | None:
    for codec in codecs:
        if isinstance(kind, type) and issubclass(kind, codec.kind):
            return codec
    return None


def _complex(value: Any) -> dict[str, Any]:
    return {"real": np.real(value).tolist(), "imag": np.imag(value).tolist()}


def to_data(value: Any, codecs: Sequence[Codec] = ()) -> Any:
    """Return ``value`` as JSON-ready data (dicts, lists, str, numbers, bool, None).

    Raises
    ------
    TypeError
        For a value of a type the rules and ``codecs`` do not cover, rather than
        a silently dropped field.
    """
    codec = _codec(codecs, type(value))
    if codec is not None:
        return to_data(codec.write(value), codecs)
    if isinstance(value, enum.Enum):
        return value.value
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        out = {}
        for f in dataclasses.fields(value):
            how = f.metadata.get(_KEY)
            item = getattr(value, f.name)
            if how == "skip" or (how == "omit-empty" and not item):
                continue
            out[f.name] = to_data(item, codecs)
        return out
    if isinstance(value, Mapping):
        return {str(k): to_data(v, codecs) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _complex(value) if np.iscomplexobj(value) else value.tolist()
    if isinstance(value, (list, tuple)):
        return [to_data(v, codecs) for v in value]
    if value is None or isinstance(value, (bool, np.bool_, str)):
        return value if not isinstance(value, np.bool_) else bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value)
    if isinstance(value, (complex, np.complexfloating)):
        return _complex(value)
    raise TypeError(f"cannot write a {type(value).__name__} to a record: {value!r}")


_HINTS: dict[tuple[type, str], Any] = {}


def _annotation(cls: type, f: dataclasses.Field) -> Any:
    """Return the evaluated annotation of field ``f`` of ``cls`` (cached).

    Evaluated one field at a time, in the namespace of the class's module, so
    that a field left out of the record may name a type imported only for
    type checking.
    """
    key = (cls, f.name)
    if key not in _HINTS:
        hint = f.type
        if isinstance(hint, str):
            owner = next(c for c in cls.__mro__ if f.name in getattr(c, "__annotations__", {}))
            hint = eval(hint, dict(vars(sys.modules[owner.__module__])))
        _HINTS[key] = hint
    return _HINTS[key]


def _fail(kind: Any, data: Any, where: str) -> RailtuneError:
    name = getattr(kind, "__name__", str(kind))
    return RailtuneError(f"record{where}: cannot read {data!r} as {name}")


def from_data(kind: Any, data: Any, codecs: Sequence[Codec] = (), where: str = "") -> Any:
    """Return ``data`` (as :func:`to_data` writes it) read as the type ``kind``.

    Parameters
    ----------
    kind : type or annotation
        A dataclass, ``tuple[float, ...]``, ``dict[str, X]``, ``X | None``,
        an enum, ``np.ndarray``, or a scalar type.
    data : JSON-ready data
    codecs : sequence of Codec
        Readers of the types the rules do not cover.
    where : str
        The path read so far, for messages (``.objective.band_hz``).

    Raises
    ------
    RailtuneError
        For data that does not fit ``kind``, or a dataclass record with an
        unknown or a missing field, naming the path.
    """
    codec = _codec(codecs, kind)
    if codec is not None:
        return codec.read(data)
    if kind is Any or kind is object:
        return data
    origin, args = typing.get_origin(kind), typing.get_args(kind)
    if origin in (typing.Union, types.UnionType):
        if data is None and type(None) in args:
            return None
        arms = [a for a in args if a is not type(None)]
        for arm in arms[:-1]:
            try:
                return from_data(arm, data, codecs, where)
            except (RailtuneError, TypeError, ValueError):
                continue
        return from_data(arms[-1], data, codecs, where)
    if origin is tuple:
        if not isinstance(data, list):
            raise _fail(kind, data, where)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(from_data(args[0], d, codecs, f"{where}[{i}]")
                         for i, d in enumerate(data))
        if len(args) != len(data):
            raise _fail(kind, data, where)
        return tuple(from_data(a, d, codecs, f"{where}[{i}]")
                     for i, (a, d) in enumerate(zip(args, data, strict=True)))
    if origin is list:
        if not isinstance(data, list):
            raise _fail(kind, data, where)
        return [from_data(args[0], d, codecs, f"{where}[{i}]") for i, d in enumerate(data)]
    if origin in (dict, Mapping) or kind is dict:
        if not isinstance(data, dict):
            raise _fail(kind, data, where)
        key_kind, value_kind = args or (Any, Any)
        return {from_data(key_kind, k, codecs, where) if key_kind is not str else k:
                from_data(value_kind, v, codecs, f"{where}.{k}") for k, v in data.items()}
    if kind is np.ndarray:
        if isinstance(data, dict) and set(data) == {"real", "imag"}:
            return np.asarray(data["real"]) + 1j * np.asarray(data["imag"])
        if not isinstance(data, list):
            raise _fail(kind, data, where)
        return np.asarray(data)
    if isinstance(kind, type) and dataclasses.is_dataclass(kind):
        return _read_dataclass(kind, data, codecs, where)
    if isinstance(kind, type) and issubclass(kind, enum.Enum):
        try:
            return kind(data)
        except ValueError:
            raise _fail(kind, data, where) from None
    if kind is complex and isinstance(data, dict) and set(data) == {"real", "imag"}:
        return complex(data["real"], data["imag"])
    if kind is float and isinstance(data, (int, float)) and not isinstance(data, bool):
        return float(data)
    if kind in (int, str, bool) and type(data) is kind:
        return data
    raise _fail(kind, data, where)


def _read_dataclass(kind: type, data: Any, codecs: Sequence[Codec], where: str) -> Any:
    if not isinstance(data, dict):
        raise _fail(kind, data, where)
    fields = {f.name: f for f in dataclasses.fields(kind) if f.init}
    unknown = [k for k in data if k not in fields]
    if unknown:
        raise RailtuneError(f"record{where}: unknown field(s) {', '.join(unknown)} for "
                            f"{kind.__name__}; the fields are {', '.join(fields)}")
    values = {}
    for name, f in fields.items():
        if name in data:
            values[name] = from_data(_annotation(kind, f), data[name], codecs, f"{where}.{name}")
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise RailtuneError(f"record{where}: {kind.__name__} needs the field {name!r}")
    return kind(**values)


class Record:
    """Mixin of a frozen result dataclass: ``to_dict`` and ``from_dict`` by the rules above.

    A subclass whose fields hold a type the rules do not cover lists its
    :class:`Codec` in ``record_codecs``.
    """

    record_codecs: ClassVar[tuple[Codec, ...]] = ()

    def to_dict(self) -> dict[str, Any]:
        """Return the result as JSON-ready data, field by field (SI units)."""
        data: dict[str, Any] = to_data(self, self.record_codecs)
        return data

    @classmethod
    def from_dict(cls: type[T], data: Mapping[str, Any]) -> T:
        """Return the result that :meth:`to_dict` wrote as ``data``.

        Raises
        ------
        RailtuneError
            For data that is not such a record (an unknown or missing field, a
            value of the wrong type), naming where.
        """
        codecs: tuple[Codec, ...] = getattr(cls, "record_codecs", ())
        result: T = from_data(cls, dict(data), codecs)
        return result
