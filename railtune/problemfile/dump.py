"""Writing a :class:`~railtune.problem.Problem` back as a problem file (TOML).

The tables are built from the typed objects, not from the file a problem came from, so a
problem built in Python can be written too: :func:`problem_tables` returns them,
:func:`dump_problem` writes them.  Loading the result gives the same problem: the same
receptance byte for byte and the same specs (numbers are written exactly, a frequency
grid by its ``min``, ``max``, ``count`` and ``scale``, positions in m).  A roughness or a
wheel transfer function read from a file is written as that file's name, relative to the
folder written to; one built in code is written beside the problem as a CSV file.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from railtune.analysis.noise.contact import ContactFilter
from railtune.analysis.noise.model import NoiseSpec
from railtune.analysis.noise.radiation import ConstantRadiation, RadiationRatio
from railtune.analysis.noise.roughness import CSV_HEADER as ROUGHNESS_HEADER
from railtune.analysis.noise.roughness import ROUGHNESS_PRESETS, RoughnessSpectrum
from railtune.analysis.noise.wheel import CSV_HEADER as WHEEL_HEADER
from railtune.analysis.noise.wheel import WHEEL_PRESETS, WheelTransfer
from railtune.core.errors import RailtuneError
from railtune.core.files import csv_table, write_text_atomic
from railtune.model.case import Case
from railtune.model.dampers import Damper
from railtune.model.materials import CONSTANT_LOSS, Material
from railtune.model.rail import Rail
from railtune.model.track import DynamicStiffness
from railtune.optim.variables import DesignVariable
from railtune.problem import Problem
from railtune.problemfile.schema import SCHEMA
from railtune.tuning.spec import Constraints, TuningSpec

if TYPE_CHECKING:  # the fit loads CasADi, which writing an analysis problem does not need
    from railtune.calibration.fit import CalibrationSpec

__all__ = ["dump_problem", "problem_tables"]

_OVERRIDABLE = tuple(name for name, section in SCHEMA.items() if section.overridable)

_GRIDS: dict[str, Callable[[float, float, int], np.ndarray]] = {"linear": np.linspace,
                                                               "log": np.geomspace}


class _Files:
    """Where a dump names files: relative to ``folder``; data built in code goes beside it.

    ``stem`` is the problem file's name without suffix (None: a dump to tables only,
    which cannot hold data that no file has).
    """

    def __init__(self, folder: Path | None, stem: str | None) -> None:
        self.folder, self.stem = folder, stem
        self.written: dict[Path, str] = {}

    def name(self, path: str) -> str:
        """Return ``path`` (as the object holds it) relative to the folder written to."""
        return path if self.folder is None else os.path.relpath(path, self.folder)

    def data(self, field: str, what: str, suffix: str, text: str) -> str:
        """Return the name of a new CSV file holding ``text`` (written by :func:`dump_problem`)."""
        if self.folder is None or self.stem is None:
            raise RailtuneError(f"the {what} was built in code, not read from a file: write the "
                                f"problem to a file (dump_problem) so it goes beside it as CSV",
                                field=field)
        path = self.folder / f"{self.stem}.{suffix}.csv"
        self.written[path] = text
        return path.name


def problem_tables(problem: Problem, *, tuning: bool = True,
                   folder: str | os.PathLike | None = None) -> dict[str, Any]:
    """Return the problem file's tables (as :func:`tomllib.load` would read them).

    Parameters
    ----------
    problem : Problem
        The problem to write.
    tuning : bool
        Write the tuning sections (objective, constraints, solver, scenarios,
        reference damper) and the design variables as ranges; False writes the
        damper at its current values, a problem to analyse.
    folder : path-like, optional
        The folder the tables are read from: file names are written relative to it
        (default: as the objects hold them).

    Raises
    ------
    RailtuneError
        For what a problem file cannot say (a damper that is not a registered model,
        a weighted sum of objectives, a grid neither linear nor geometric, data built
        in code without a file to write it to).
    """
    return _tables(problem, tuning, _Files(None if folder is None else Path(folder), None))


def dump_problem(problem: Problem, path: str | os.PathLike, *, tuning: bool = True,
                 header: str = "") -> str:
    """Write ``problem`` as a problem file at ``path`` (atomically) and return its text.

    ``header`` is written first (comment lines, ``#`` included).  A roughness or wheel
    transfer function built in code is written beside it as ``<stem>.roughness.csv``
    or ``<stem>.wheel.csv``.  The other parameters are those of :func:`problem_tables`.
    """
    import tomli_w

    path = Path(path)
    files = _Files(path.parent, path.stem)
    text = header + tomli_w.dumps(_tables(problem, tuning, files))
    for extra, content in files.written.items():
        write_text_atomic(extra, content)
    write_text_atomic(path, text)
    return text


def _tables(problem: Problem, tuning: bool, files: _Files) -> dict[str, Any]:
    spec = problem.tuning if tuning else None
    variables = spec.variables if spec is not None else ()
    tables: dict[str, Any] = {"name": problem.name}
    if problem.description:
        tables["description"] = problem.description
    tables.update(_case_tables(problem.case, problem.calibration))
    if problem.case.track.damper is not None:
        tables["damper"] = _damper(problem.case.track.damper, variables, "damper")
    if problem.calibration is not None:
        tables["measurement"] = _measurement(problem.calibration, files)
    if problem.noise is not None:
        tables["noise"] = _noise(problem.noise, files)
    if spec is not None:
        tables.update(_tuning(spec, problem.case))
    solver = _solver(spec, problem.calibration)
    if solver:
        tables["solver"] = solver
    return _plain(tables)


def _plain(value: Any) -> Any:
    """Return ``value`` with numpy scalars as Python numbers, which TOML writers take."""
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value.item() if isinstance(value, np.generic) else value


# -- the track, the load case and the grid ---------------------------------------------------


def _case_tables(case: Case, calibration: CalibrationSpec | None = None) -> dict[str, Any]:
    """Return ``[rail]``, ``[support]``, ``[excitation]`` and ``[frequencies]`` of ``case``."""
    track = case.track
    ranges = {v.name: v for v in calibration.parameters} if calibration is not None else {}
    sup = track.support
    _constant_loss(sup.pad_material, "support.pad_loss_factor", "the rail pad")
    _constant_loss(sup.ballast_material, "support.ballast_loss_factor", "the ballast")
    support: dict[str, Any] = {"spacing": track.spacing, "sleepers": track.sleepers}
    for name, value in sup.values().items():
        support[name] = _range(ranges[name]) if name in ranges else value
    return {"rail": _rail(track.rail), "support": support,
            "excitation": _excitation(case), "frequencies": _grid(case.frequency)}


def _rail(rail: Rail) -> dict[str, Any]:
    """Return every ``[rail]`` key (no preset: the values themselves)."""
    table = {}
    for f in dataclasses.fields(Rail):
        value = getattr(rail, f.name)
        if value is not None:
            table[f.name] = getattr(value, "value", value)  # BeamTheory -> its name
    return table


def _excitation(case: Case) -> dict[str, Any]:
    """Return the force point (its keyword if it had one) and the response points in m."""
    table: dict[str, Any] = {"force_at": case.force_at or case.force_x}
    if case.response_x != (case.force_x,):
        response = list(case.response_x)
        table["response_at"] = response[0] if len(response) == 1 else response
    return table


def _grid(frequency: np.ndarray) -> dict[str, Any]:
    """Return the ``min``, ``max``, ``count`` and ``scale`` that give exactly ``frequency``."""
    lo, hi, count = float(frequency[0]), float(frequency[-1]), int(frequency.size)
    for scale, grid in _GRIDS.items():
        if count >= 2 and np.array_equal(grid(lo, hi, count), frequency):
            return {"min": lo, "max": hi, "count": count, "scale": scale}
    raise RailtuneError("the frequency grid is neither linear nor geometric from its first "
                        "to its last line, which a problem file cannot say: build it with "
                        "numpy.linspace or numpy.geomspace", field="frequencies.scale")


def _range(variable: DesignVariable) -> dict[str, float]:
    """Return a design variable as the range table ``{ min, max[, initial] }``."""
    table = {"min": variable.lower, "max": variable.upper}
    if variable.initial is not None:
        table["initial"] = variable.initial
    return table


def _constant_loss(material: Material, field: str, what: str) -> None:
    """Refuse a material a problem file cannot name yet: only constant loss is read."""
    if material != CONSTANT_LOSS:
        raise RailtuneError(f"{what} is of a {type(material).__name__} material, which a "
                            f"problem file cannot give yet (its springs are constant-loss)",
                            field=field)


def _damper(damper: DynamicStiffness, variables: tuple[DesignVariable, ...], name: str
            ) -> dict[str, Any]:
    """Return ``[damper]`` (or ``[reference_damper]``): model, options, values or ranges."""
    if not isinstance(damper, Damper):
        raise RailtuneError(f"a {type(damper).__name__} is not a damper model a problem file "
                            f"can name: use one of the damper registry", field=f"{name}.model")
    _constant_loss(damper.material, f"{name}.model", "the damper")
    ranges = {v.name: v for v in variables}
    values = {k: _range(ranges[k]) if k in ranges else v for k, v in damper.values().items()}
    return {"model": damper.model, **damper.options(), **values}


# -- the analysis sections -------------------------------------------------------------------


def _measurement(spec: CalibrationSpec, files: _Files) -> dict[str, Any]:
    """Return the measurement files, the weights and the track measured."""
    table: dict[str, Any] = {}
    for kind, measured in spec.measurements.items():
        if measured is not None:
            if not Path(measured.source).is_file():
                raise RailtuneError(f"the measured {kind.replace('_', ' ')} was not read from a "
                                    f"file, which a problem file must name: write it to one "
                                    f"and read it back", field=f"measurement.{kind}",
                                    value=measured.source)
            table[kind] = files.name(measured.source)
    if spec.weights:
        table["weights"] = dict(spec.weights)
    table["track"] = spec.track
    return table


def _noise(noise: NoiseSpec, files: _Files) -> dict[str, Any]:
    """Return the rolling-noise keys of ``noise``, models by name, data files by path."""
    table: dict[str, Any] = {"speed": list(noise.speeds),
                             "roughness": _roughness(noise.roughness, files)}
    table.update(_contact_filter(noise.contact_filter))
    table["wheel_mass"] = noise.wheel_mass
    table["contact_stiffness"] = noise.contact_stiffness
    table["radiation_ratio"] = _radiation(noise.radiation_ratio)
    if noise.rail_share is not None:
        table["rail_share"] = noise.rail_share
    table["band"] = list(noise.band)
    if noise.sleeper_area is not None:
        table["sleeper_area"] = noise.sleeper_area
    table["sleeper_width"] = noise.sleeper_width
    if noise.sleeper_radiation_ratio is not None:
        table["sleeper_radiation_ratio"] = _radiation(noise.sleeper_radiation_ratio)
    if noise.wheel is not None:
        table["wheel"] = _wheel(noise.wheel, files)
    if noise.sources is not None:
        table["sources"] = list(noise.sources)
    return table


def _roughness(roughness: RoughnessSpectrum, files: _Files) -> str:
    """Return the preset's name or the file holding the spectrum."""
    preset = ROUGHNESS_PRESETS.get(roughness.name)
    if preset is not None and _same(preset(), roughness, ("wavelength", "level")):
        return roughness.name
    if roughness.name and Path(roughness.name).is_file():
        return files.name(roughness.name)
    rows = zip(roughness.wavelength.tolist(), roughness.level.tolist(), strict=True)
    return files.data("noise.roughness", "roughness spectrum", "roughness",
                      csv_table(ROUGHNESS_HEADER, rows))


def _wheel(wheel: WheelTransfer, files: _Files) -> str:
    """Return the preset's name or the file holding the transfer function."""
    preset = WHEEL_PRESETS.get(wheel.name)
    if preset is not None and _same(preset(), wheel, ("band_hz", "transfer_db")):
        return wheel.name
    if Path(wheel.name).is_file():
        return files.name(wheel.name)
    rows = zip(wheel.band_hz.tolist(), wheel.transfer_db.tolist(), strict=True)
    return files.data("noise.wheel", "wheel transfer function", "wheel",
                      csv_table(WHEEL_HEADER, rows))


def _same(a: object, b: object, arrays: tuple[str, ...]) -> bool:
    return all(np.array_equal(getattr(a, name), getattr(b, name)) for name in arrays)


def _contact_filter(contact: ContactFilter) -> dict[str, Any]:
    """Return ``contact_filter`` and the model's parameters under their file keys."""
    return {"contact_filter": contact.name,
            **{key: getattr(contact, field) for key, field in type(contact).keys.items()}}


def _radiation(ratio: RadiationRatio) -> float | str:
    """Return a constant radiation ratio's value, or the model's name."""
    return ratio.value if isinstance(ratio, ConstantRadiation) else ratio.name


# -- the tuning sections ---------------------------------------------------------------------


def _tuning(spec: TuningSpec, case: Case) -> dict[str, Any]:
    """Return ``[objective]``, ``[constraints]``, ``[solver]``, scenarios, reference damper."""
    tables: dict[str, Any] = {"objective": _objective(spec)}
    constraints = _constraints(spec.constraints)
    if constraints:
        tables["constraints"] = constraints
    scenarios = _scenarios(spec, case)
    if scenarios:
        tables["scenarios"] = scenarios
    if spec.reference is not None:
        tables["reference_damper"] = _damper(spec.reference, (), "reference_damper")
    return tables


def _objective(spec: TuningSpec) -> dict[str, Any]:
    """Return the objective's kind, band, aggregate and the kind's own options.

    The noise objective's band is the noise spec's, so it is not written here.
    """
    objective = spec.objective
    if objective.kind == "weighted-sum":
        raise RailtuneError("a weighted sum of objectives is not a problem-file objective: "
                            "give one kind, and the sum to solve() in Python",
                            field="objective.kind", value=objective.kind)
    table: dict[str, Any] = {"kind": objective.kind}
    if objective.kind != "noise":
        table["band"] = list(objective.band)
    table["aggregate"] = spec.aggregate
    band_mean = getattr(objective, "band_mean", None)  # the decay rate's own option
    if band_mean is not None:
        table["band_mean"] = band_mean
    return table


def _constraints(constraints: Constraints) -> dict[str, Any]:
    """Return the constraints given, intervals as ``{ min, max }`` with either bound optional."""
    table: dict[str, Any] = {}
    for f in dataclasses.fields(Constraints):
        value = getattr(constraints, f.name)
        if value is None:
            continue
        if isinstance(value, tuple):
            value = {k: b for k, b in zip(("min", "max"), value, strict=True) if b is not None}
        table[f.name] = value
    return table


def _solver(tuning: TuningSpec | None, calibration: CalibrationSpec | None) -> dict[str, Any]:
    """Return ``[solver]``: the options of the tuning and of the fit that are not defaults.

    Both read the keys written (the fit has defaults of its own, a looser tolerance
    among them), so only what differs from the defaults is written, and once: options
    that one file cannot give to both are refused.
    """
    readers = [o for o in (tuning.solver if tuning is not None else None,
                           calibration.solver if calibration is not None else None)
               if o is not None]
    table: dict[str, Any] = {}
    for options in readers:
        default = type(options)()
        table.update({f.name: getattr(options, f.name) for f in dataclasses.fields(options)
                      if getattr(options, f.name) != getattr(default, f.name)})
    for name, value in table.items():
        if tuning is None:
            raise RailtuneError("the fit's solver options differ from its defaults, which a "
                                "problem file gives only with a tuning: use the defaults",
                                field=f"solver.{name}", value=value)
        if any(getattr(o, name, value) != value for o in readers):
            raise RailtuneError("the tuning and the fit have different solver options, "
                                "which one problem file cannot give: make them equal or "
                                "leave one at its default", field=f"solver.{name}", value=value)
    return table


def _scenarios(spec: TuningSpec, case: Case) -> list[dict[str, Any]]:
    """Return the ``[[scenarios]]``: each one's name and the keys its case changes.

    The noise objective runs each scenario once per speed ("<name> at 120 km/h", or
    "120 km/h" alone without scenarios); those runs are one scenario of the file.
    """
    scenarios = [(s.name, s.case) for s in spec.scenarios]
    single = "base"
    if spec.objective.kind == "noise" and spec.noise is not None:
        speeds = len(spec.noise.speeds)
        first = f"{spec.noise.speeds[0]:g} km/h"
        scenarios = [(name.removesuffix(f" at {first}"), c) for name, c in scenarios[::speeds]]
        single = first
    base = _case_tables(case)
    entries = []
    for name, variant in scenarios:
        tables = _case_tables(variant)
        entry: dict[str, Any] = {"name": name}
        for section in _OVERRIDABLE:
            changed = {k: v for k, v in tables[section].items() if base[section].get(k) != v}
            if changed:
                entry[section] = changed
        entries.append(entry)
    if len(entries) == 1 and entries[0] == {"name": single}:
        return []
    return entries

