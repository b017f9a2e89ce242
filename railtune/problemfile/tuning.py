"""Problem-file sections of a tuning problem: objective, constraints, solver, scenarios.

Read by :func:`railtune.problemfile.builder.build_problem` after the track problem is built;
errors are :class:`~railtune.core.errors.ProblemFileError` with the same one-line form
(file, section and key, value, what is allowed).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from typing import Any

from railtune.core.errors import ProblemFileError, RailtuneError
from railtune.problemfile.reader import closest, quote_key
from railtune.tuning.objectives import KINDS, Objective
from railtune.tuning.objectives import objective as make_objective
from railtune.tuning.spec import (
    Constraints,
    DesignVariable,
    Scenario,
    SolverOptions,
    TuningSpec,
)

__all__ = ["tuning_spec"]

_SCENARIO_SECTIONS = ("rail", "support", "excitation", "frequencies")


def _table(reader, data: Mapping, name: str, allowed: tuple[str, ...]) -> dict:
    raw = data.get(name, {})
    if not isinstance(raw, dict):
        raise reader.fail(f"[{name}]", raw, "must be a table")
    for key in raw:
        if key not in allowed:
            hint = closest(key, list(allowed))
            extra = f"; did you mean {hint!r}?" if hint else ""
            raise reader.fail(f"[{name}] {quote_key(key)}", raw[key],
                              f"unknown key; allowed keys are {', '.join(allowed)}{extra}")
    return raw


def _number(reader, where: str, value: Any, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise reader.fail(where, value, "must be a finite number")
    if positive and value <= 0:
        raise reader.fail(where, value, "must be > 0")
    return float(value)


def _objective(reader, data: Mapping, problem) -> tuple[Objective, str]:
    raw = _table(reader, data, "objective", ("kind", "band", "aggregate"))
    if "kind" not in raw:
        raise ProblemFileError(f"{reader.source}: [objective] kind is missing: give one of "
                               f"{', '.join(repr(k) for k in KINDS)}")
    kind = raw["kind"]
    if kind not in KINDS:
        raise reader.fail("[objective] kind", kind,
                          f"must be one of {', '.join(repr(k) for k in KINDS)}")
    f = problem.frequency
    band = (float(f[0]), float(f[-1]))
    if "band" in raw:
        value = raw["band"]
        if (not isinstance(value, list) or len(value) != 2):
            raise reader.fail("[objective] band", value, "must be [f_low, f_high] in Hz")
        lo = _number(reader, "[objective] band[0]", value[0])
        hi = _number(reader, "[objective] band[1]", value[1])
        if not lo < hi:
            raise reader.fail("[objective] band", value, "must have f_low < f_high")
        band = (lo, hi)
    aggregate = raw.get("aggregate", "worst")
    if aggregate not in ("worst", "mean"):
        raise reader.fail("[objective] aggregate", aggregate, 'must be "worst" or "mean"')
    objective = make_objective(kind, band)
    try:
        objective.lines(f)
    except RailtuneError as exc:
        raise reader.fail("[objective] band", raw.get("band", list(band)),
                          f"is empty: {exc}") from None
    return objective, aggregate


def _bounds(reader, where: str, value: Any) -> tuple[float | None, float | None]:
    if not isinstance(value, dict) or not value or any(k not in ("min", "max") for k in value):
        raise reader.fail(where, value, "must be a table { min = ..., max = ... } in Hz")
    lo = _number(reader, f"{where}.min", value["min"]) if "min" in value else None
    hi = _number(reader, f"{where}.max", value["max"]) if "max" in value else None
    if lo is not None and hi is not None and not lo < hi:
        raise reader.fail(f"{where}.min", lo, f"must be below max = {hi!r}")
    return lo, hi


def _constraints(reader, data: Mapping, damper, variables) -> Constraints:
    raw = _table(reader, data, "constraints",
                 ("total_mass_max", "natural_frequency_low", "natural_frequency_high"))
    mass = None
    if "total_mass_max" in raw:
        mass = _number(reader, "[constraints] total_mass_max", raw["total_mass_max"])
        free = {v.name: v for v in variables}
        least = sum(free[m].lower if m in free else getattr(damper, m)
                    for m in ("m1", "m2") if hasattr(damper, m))
        if least > mass:
            raise reader.fail("[constraints] total_mass_max", mass,
                              f"is infeasible: the damper masses are at least {least:g} kg; "
                              f"raise the budget or lower the mass bounds")
    low = high = None
    if "natural_frequency_low" in raw:
        low = _bounds(reader, "[constraints] natural_frequency_low", raw["natural_frequency_low"])
    if "natural_frequency_high" in raw:
        if damper.model == "one-mass":
            raise reader.fail("[constraints] natural_frequency_high", raw["natural_frequency_high"],
                              "a one-mass damper has one natural frequency: use "
                              "natural_frequency_low")
        high = _bounds(reader, "[constraints] natural_frequency_high",
                       raw["natural_frequency_high"])
    if low and high and low[0] is not None and high[1] is not None and low[0] >= high[1]:
        raise reader.fail("[constraints] natural_frequency_low.min", low[0],
                          f"is infeasible: it must be below natural_frequency_high.max = "
                          f"{high[1]!r} Hz")
    constraints = Constraints(mass, low, high)
    _check_frequency_reach(reader, constraints, damper, variables)
    return constraints


def _check_frequency_reach(reader, constraints: Constraints, damper, variables) -> None:
    """Refuse natural-frequency bounds no damper in the box can meet (corner check)."""
    import itertools

    for which, bounds in (("low", constraints.natural_frequency_low),
                          ("high", constraints.natural_frequency_high)):
        if bounds is None:
            continue
        values = []
        for corner in itertools.product(*[(v.lower, v.upper) for v in variables]):
            params = {**damper.values(), **{v.name: c for v, c in zip(variables, corner,
                                                                       strict=True)}}
            freqs = damper.natural_frequency_expressions(params)
            values.append(float(freqs[0] if which == "low" else freqs[-1]))
        lo, hi = bounds
        # each frequency is monotone in every stiffness and mass, so the box's
        # range of it is spanned by its corners
        if lo is not None and max(values) < lo * (1 - 1e-9):
            raise reader.fail(f"[constraints] natural_frequency_{which}.min", lo,
                              f"is infeasible: within the design bounds the {which} natural "
                              f"frequency reaches at most {max(values):.1f} Hz")
        if hi is not None and min(values) > hi * (1 + 1e-9):
            raise reader.fail(f"[constraints] natural_frequency_{which}.max", hi,
                              f"is infeasible: within the design bounds the {which} natural "
                              f"frequency is at least {min(values):.1f} Hz")


def _solver(reader, data: Mapping, variables) -> SolverOptions:
    raw = _table(reader, data, "solver", ("start", "max_iter", "tol", "starts", "ipopt"))
    start = raw.get("start", "relaxation")
    if start not in ("relaxation", "given", "multistart"):
        raise reader.fail("[solver] start", start,
                          'must be "relaxation", "given" or "multistart"')
    out = {"start": start}
    for key, default in (("max_iter", 200), ("starts", 6)):
        value = raw.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 100_000:
            raise reader.fail(f"[solver] {key}", value, "must be a whole number from 1 to 100000")
        out[key] = value
    if "tol" in raw:
        out["tol"] = _number(reader, "[solver] tol", raw["tol"])
    ipopt = raw.get("ipopt", {})
    if not isinstance(ipopt, dict):
        raise reader.fail("[solver] ipopt", ipopt, "must be a table of IPOPT options")
    for key, value in ipopt.items():
        if isinstance(value, (dict, list)):
            raise reader.fail(f"[solver] ipopt.{key}", value,
                              "must be a string, number or boolean (an IPOPT option value)")
        reason = _ipopt_refuses(key, value)
        if reason:
            raise reader.fail(f"[solver] ipopt.{key}", value, f"refused by IPOPT: {reason}")
    out["ipopt"] = dict(ipopt)
    return SolverOptions(**out)


def _ipopt_refuses(key: str, value: Any) -> str:
    """Return IPOPT's objection to one option (empty if it takes it), on a toy problem."""
    import casadi as ca

    x = ca.MX.sym("x")
    try:
        ca.nlpsol("probe", "ipopt", {"x": x, "f": x * x},
                  {f"ipopt.{key}": value, "ipopt.print_level": 0, "print_time": False})
    except RuntimeError as exc:
        return str(exc).strip().splitlines()[-1].split(": ", 1)[-1]
    return ""


def _scenarios(reader, data: Mapping, problem, rebuild) -> tuple[Scenario, ...]:
    raw = data.get("scenarios")
    if raw is None:
        return (Scenario("base", problem.case),)
    if not isinstance(raw, list) or not raw or not all(isinstance(s, dict) for s in raw):
        raise reader.fail("[[scenarios]]", raw, "must be one or more [[scenarios]] tables")
    base = {k: v for k, v in data.items()
            if k not in ("objective", "constraints", "solver", "scenarios")}
    out, names = [], set()
    for i, entry in enumerate(raw):
        where = f"[[scenarios]][{i}]"
        name = entry.get("name")
        if not isinstance(name, str) or not name:
            raise reader.fail(f"{where} name", name, "must be a non-empty string")
        if name in names:
            raise reader.fail(f"{where} name", name, "must be unique among the scenarios")
        names.add(name)
        merged = copy.deepcopy(base)
        for section, overrides in entry.items():
            if section == "name":
                continue
            if section not in _SCENARIO_SECTIONS:
                raise reader.fail(f"{where} {section}", overrides,
                                  f"unknown key: a scenario overrides "
                                  f"{', '.join(_SCENARIO_SECTIONS)} (the damper is the design)")
            if not isinstance(overrides, dict):
                raise reader.fail(f"{where} {section}", overrides,
                                  "must be a table of keys to override")
            merged.setdefault(section, {}).update(overrides)
        try:
            variant = rebuild(merged, f"{reader.source} scenario {name!r}")
        except ProblemFileError as exc:
            raise ProblemFileError(str(exc)) from None
        out.append(Scenario(name, variant.case))
    return tuple(out)


def tuning_spec(reader, data: Mapping, problem, variables: tuple[DesignVariable, ...],
                sections: tuple[str, ...], rebuild) -> TuningSpec | None:
    """Return the tuning part of a problem, or None when it has none.

    A tuning problem needs a [damper] with at least one design variable and an
    [objective]; either without the other is an error.
    """
    present = [s for s in sections if s in data]
    if not variables and not present:
        return None
    damper = problem.track.damper
    if not variables:
        raise ProblemFileError(
            f"{reader.source}: [{present[0]}] needs something to tune: give at least one "
            f"[damper] parameter as a range, e.g. k1 = {{ min = 1e6, max = 300e6 }}")
    if "objective" not in data:
        raise ProblemFileError(
            f"{reader.source}: [objective] is missing: a problem with design variables "
            f"needs kind = {' | '.join(repr(k) for k in KINDS)}")
    objective, aggregate = _objective(reader, data, problem)
    constraints = _constraints(reader, data, damper, variables)
    solver = _solver(reader, data, variables)
    scenarios = _scenarios(reader, data, problem, rebuild)
    spec = TuningSpec(variables, objective, aggregate, scenarios, constraints, solver)
    for scenario in scenarios:
        try:
            objective.lines(scenario.case.frequency)
        except RailtuneError as exc:
            raise ProblemFileError(
                f"{reader.source}: [objective] band in scenario {scenario.name!r}: {exc}"
            ) from None
        if objective.needs_decay_positions:
            track, x0 = scenario.case.track, scenario.case.force_x
            if not track.infinite and x0 + 66 * track.spacing > track.length * (1 + 1e-12):
                raise ProblemFileError(
                    f"{reader.source}: [support] sleepers = {track.sleepers} in scenario "
                    f"{scenario.name!r}: the decay-rate objective needs 66 spacings of track "
                    f"after the force at {x0:g} m")
    return spec
