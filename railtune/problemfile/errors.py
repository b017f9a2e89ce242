"""Domain errors told in a problem file's words.

Code below this layer raises :class:`~railtune.core.errors.RailtuneError` with the
dotted ``field`` path of the input it refuses (``"support.sleepers"``) and the value; it
never names TOML syntax.  Here that path becomes ``file: [support] sleepers = 60: ...``.
"""

from __future__ import annotations

import contextlib
import json
import re
from collections.abc import Iterator
from typing import Any

from railtune.core.errors import RailtuneError

__all__ = ["ProblemFileError", "in_file", "in_section", "located", "quote_key", "show_value",
           "where"]


class ProblemFileError(RailtuneError):
    """An invalid problem file: the message names the file, the section and key."""


def show_value(value: Any) -> str:
    """Return a value as an error message shows it: strings quoted, long ones cut."""
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "{...}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def quote_key(name: str) -> str:
    """Return a key as TOML would need it written: bare if it can be, else quoted."""
    return name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else json.dumps(name)


def where(field: str) -> str:
    """Return a dotted field path as a problem file writes it: ``[support] sleepers``.

    The last part is the key; what comes before it is the section (``[noise.contact]``);
    a path without a dot is a top-level key.
    """
    section, _, key = field.rpartition(".")
    return f"[{section}] {quote_key(key)}" if section else quote_key(key)


def located(error: RailtuneError, source: str) -> RailtuneError:
    """Return ``error`` naming ``source`` and its field, or ``error`` itself without a field.

    A :class:`ProblemFileError` already names its file and is returned unchanged.  A
    field without a value (None, which TOML cannot write) is a missing key:
    ``file: [rail] perimeter is missing: message``.
    """
    if error.field is None or isinstance(error, ProblemFileError):
        return error
    given = "is missing" if error.value is None else f"= {show_value(error.value)}"
    located_error = ProblemFileError(f"{source}: {where(error.field)} {given}: {error}")
    located_error.field, located_error.value = error.field, error.value
    return located_error


@contextlib.contextmanager
def in_file(source: str) -> Iterator[None]:
    """Re-raise a domain error with a field as a :class:`ProblemFileError` naming ``source``."""
    try:
        yield
    except RailtuneError as error:
        moved = located(error, source)
        if moved is error:
            raise
        raise moved from None


@contextlib.contextmanager
def in_section(source: str, section: str | None = None) -> Iterator[None]:
    """Re-raise every domain error as a :class:`ProblemFileError` naming ``source``.

    An error with a field names its key (:func:`located`); one without names
    ``section`` (``file: [noise]: message``), or only the file when no section is given.
    """
    try:
        yield
    except ProblemFileError:
        raise
    except RailtuneError as error:
        moved = located(error, source)
        if moved is error:
            where = f" [{section}]:" if section else ""
            moved = ProblemFileError(f"{source}:{where} {error}")
        raise moved from None
