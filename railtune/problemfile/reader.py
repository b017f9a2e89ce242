"""Validation of problem-file values against the schema, with one-line errors.

Every error is a :class:`~railtune.core.errors.ProblemFileError` whose message
names the file, the section and key, the value, and what is allowed.
"""

from __future__ import annotations

import difflib
import json
import math
import re
from collections.abc import Mapping
from typing import Any

from railtune.core.errors import ProblemFileError
from railtune.problemfile.schema import Key, Section
from railtune.tuning.spec import DesignVariable

__all__ = ["Reader", "closest", "quote_key"]


class Reader:
    """Validates values and raises errors that name the file, section and key."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, value: Any, allowed: str) -> ProblemFileError:
        """Return the error for ``where = value``: ``allowed`` says what is allowed."""
        shown = _show(value)
        return ProblemFileError(f"{self.source}: {where} = {shown}: {allowed}")

    def number(self, where: str, value: Any, key: Key) -> float:
        """Return a validated number (sign, finiteness and plausible range of ``key``)."""
        unit = f" {key.unit}" if key.unit else ""
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.fail(where, value, f"must be a number{unit and ' in' + unit}")
        value = float(value)
        if not math.isfinite(value):
            raise self.fail(where, value, f"must be a finite number{unit and ' in' + unit}")
        if key.kind == "positive" and value <= 0:
            raise self.fail(where, value, f"must be > 0{unit}")
        if key.kind == "non_negative" and value < 0:
            raise self.fail(where, value, "must be >= 0 (a loss factor)")
        if key.plausible is not None and not key.plausible[0] <= value <= key.plausible[1]:
            lo, hi = key.plausible
            raise self.fail(where, value, f"must lie between {lo:g} and {hi:g}{unit}, the "
                            f"plausible range for a rail track; check the units")
        return value

    def design(self, where: str, value: dict, key: Key) -> DesignVariable:
        """Return the design variable ``{ min, max[, initial] }`` of ``key``."""
        allowed = ("min", "max", "initial")
        for name in value:
            if name not in allowed:
                raise self.fail(f"{where}.{quote_key(name)}", value[name],
                                "unknown key; a design variable has min, max and initial")
        for name in ("min", "max"):
            if name not in value:
                raise ProblemFileError(
                    f"{self.source}: {where}.{name} is missing: a design variable needs "
                    f"{{ min = ..., max = ... }} in {key.unit or 'its unit'}")
        lo = self.number(f"{where}.min", value["min"], key)
        hi = self.number(f"{where}.max", value["max"], key)
        if not lo < hi:
            raise self.fail(f"{where}.min", lo, f"must be below max = {hi!r}")
        initial = None
        if "initial" in value:
            initial = self.number(f"{where}.initial", value["initial"], key)
            if not lo <= initial <= hi:
                raise self.fail(f"{where}.initial", initial,
                                f"must lie within min = {lo!r} and max = {hi!r}")
        log = key.kind == "positive"
        if log and lo <= 0:
            raise self.fail(f"{where}.min", lo, "must be > 0")
        return DesignVariable(key.name, lo, hi, initial, log=log)

    def value(self, section: str, key: Key, value: Any) -> Any:
        """Return the validated value of ``key`` in ``[section]``."""
        where = f"[{section}] {key.name}"
        if key.design and isinstance(value, dict):
            return self.design(where, value, key)
        if isinstance(value, dict) and key.kind in ("positive", "non_negative"):
            raise self.fail(where, value, "only [damper] m1, m2, k1, k2, eta1, eta2 can be "
                            "design variables ({ min = ..., max = ... }); give a number here")
        if key.kind in ("positive", "non_negative"):
            return self.number(where, value, key)
        if key.kind == "integer":
            if key.choices and value in key.choices:
                return value
            if isinstance(value, bool) or not isinstance(value, int):
                extra = f" or {_alternatives(key.choices)}" if key.choices else ""
                raise self.fail(where, value, f"must be a whole number >= {key.minimum}{extra}")
            if value < key.minimum:
                raise self.fail(where, value, f"must be >= {key.minimum}")
            if value > key.maximum:
                raise self.fail(where, value, f"must be <= {key.maximum}")
            return value
        if key.kind == "string":
            if not isinstance(value, str):
                raise self.fail(where, value, "must be a string")
            return value
        if key.kind == "choice":
            if not isinstance(value, str) or value not in key.choices:
                raise self.fail(where, value, f"must be one of {_alternatives(key.choices)}")
            return value
        if key.kind == "position":
            return self.position(where, value, key)
        if key.kind == "positions":
            if isinstance(value, list):
                if not value:
                    raise self.fail(where, value, "must list at least one position")
                return [self.position(f"{where}[{i}]", v, key) for i, v in enumerate(value)]
            return self.position(where, value, key)
        raise AssertionError(f"unknown key kind {key.kind}")  # programming error

    def position(self, where: str, value: Any, key: Key) -> str | float:
        """Return a position: a keyword of ``key.choices`` or x in m."""
        if isinstance(value, str):
            if value not in key.choices:
                raise self.fail(
                    where, value,
                    f"must be {_alternatives(key.choices)} or a position x in m",
                )
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(
            value
        ):
            raise self.fail(
                where, value, f"must be {_alternatives(key.choices)} or a position x in m"
            )
        return float(value)

    def table(self, data: Mapping, section: Section, keys: tuple[Key, ...] | None = None,
              supplied: Mapping | None = None) -> dict:
        """Validate one section's table; ``supplied`` fills keys a preset gives."""
        raw = data.get(section.name)
        if not isinstance(raw, dict):
            raise self.fail(f"[{section.name}]", raw, "must be a table ([section] in TOML)")
        keys = section.keys if keys is None else keys
        names = [k.name for k in keys]
        for name in raw:
            if name not in names:
                hint = closest(name, names)
                extra = f"; did you mean {hint!r}?" if hint else ""
                raise self.fail(
                    f"[{section.name}] {quote_key(name)}", raw[name],
                    f"unknown key; allowed keys are {', '.join(names)}{extra}",
                )
        out = {}
        for key in keys:
            if key.name in raw:
                out[key.name] = self.value(section.name, key, raw[key.name])
            elif supplied is not None and key.name in supplied:
                out[key.name] = supplied[key.name]
            elif key.required:
                raise ProblemFileError(
                    f"{self.source}: [{section.name}] {key.name} is missing: give "
                    f"{_describe(key)}"
                )
            else:
                out[key.name] = key.default
        return out


def _show(value: Any) -> str:
    if isinstance(value, str):
        return repr(value)
    if isinstance(value, dict):
        return "{...}"
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def quote_key(name: str) -> str:
    """Return a key as TOML would need it written: bare if it can be, else quoted."""
    return name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else json.dumps(name)


def _alternatives(choices: tuple[str, ...]) -> str:
    quoted = [f'"{c}"' for c in choices]
    return quoted[0] if len(quoted) == 1 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def _describe(key: Key) -> str:
    if key.kind == "choice":
        return _alternatives(key.choices)
    if key.kind == "integer":
        return f"a whole number >= {key.minimum}"
    if key.kind in ("position", "positions"):
        return f"{_alternatives(key.choices)} or a position x in m"
    unit = f" in {key.unit}" if key.unit else ""
    return f"a number{unit}"


def closest(name: str, names: list[str]) -> str | None:
    """Return the entry of ``names`` closest to ``name`` (a "did you mean"), or None."""
    match = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    return match[0] if match else None
