"""``railtune calibrate``: fit a problem's track to its ``[measurement]`` and write the fitted file.

:func:`calibrate` runs the fit (:func:`railtune.calibration.fit.fit`) and rebuilds
the problem with the fitted values in place of the ``[support]`` ranges and without
the ``[measurement]``, so that ``CalibrationResult.problem`` (and the file
:meth:`CalibrationResult.fitted_toml` writes) is the measured track, ready for
``railtune solve`` when its ``[damper]`` has design variables.
"""

from __future__ import annotations

import copy
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from railtune.calibration.fit import Fit, fit
from railtune.core.display import field_units
from railtune.core.errors import ProblemFileError, RailtuneError
from railtune.core.files import write_text_atomic
from railtune.model.support import Support
from railtune.optim.status import SUCCESS
from railtune.problemfile.builder import build_problem
from railtune.problemfile.errors import located
from railtune.tuning.problem import Problem

__all__ = ["CalibrationResult", "calibrate", "fitted_data"]

UNITS = field_units(Support)
"""SI unit of each [support] parameter a calibration can fit, from the plausibility table."""


def fitted_data(problem: Problem, values: Mapping[str, float]) -> dict:
    """Return the problem file's tables with ``values`` in place of the ``[support]`` ranges.

    The ``[measurement]`` is dropped (the file now describes the fitted track);
    every other section is kept as given.
    """
    data = copy.deepcopy(dict(problem.data))
    data.pop("measurement", None)
    data["support"] = {**data["support"], **{k: float(v) for k, v in values.items()}}
    return data


@dataclass(frozen=True, eq=False)
class CalibrationResult:
    """The fit of a problem's support parameters to its measurements.

    Attributes
    ----------
    fit : Fit
        Values, standard errors, 95 % intervals, correlation, identifiability,
        rms residuals, measured and fitted curves, status and effort.
    problem : Problem
        The fitted problem: the input with the fitted values in place of the
        ranges and no ``[measurement]``.
    source : str
        The calibrated problem file.
    """

    fit: Fit
    problem: Problem
    source: str

    @property
    def converged(self) -> bool:
        """True if the best start converged (status optimal or optimal-inaccurate)."""
        return self.fit.status in SUCCESS

    def to_dict(self) -> dict:
        """Return the JSON-ready record (SI units; residuals in dB)."""
        f = self.fit
        band, measured, fitted = f.decay_band, f.decay_measured, f.decay_fitted  # all or none
        return {
            "problem": self.problem.name, "source": self.source, "status": f.status.value,
            "converged": self.converged,
            "parameters": {name: {"value": value, "units": UNITS[name],
                                  "standard_error": f.standard_error[name],
                                  "interval_95": list(f.interval[name]),
                                  "identifiable": name not in f.not_identifiable,
                                  "note": f.not_identifiable.get(name, "")}
                           for name, value in f.values.items()},
            "correlation": {"parameters": list(f.values),
                            "matrix": np.round(f.correlation, 6).tolist()},
            "rms_residual_db": dict(f.rms_db),
            "decay_rate": None if band is None or measured is None or fitted is None else {
                "band_hz": band.tolist(), "measured_db_per_m": measured.tolist(),
                "fitted_db_per_m": fitted.tolist()},
            "solver": {"iterations": f.iterations, "starts": f.starts, "seconds": f.seconds},
        }

    def to_json(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write atomically to ``path``) :meth:`to_dict` as JSON."""
        text = json.dumps(self.to_dict(), indent=2) + "\n"
        if path is not None:
            write_text_atomic(path, text)
        return text

    def fitted_toml(self, path: str | os.PathLike | None = None) -> str:
        """Return (and write atomically to ``path``) the fitted problem file.

        A valid problem file: the input's sections with the fitted values in
        ``[support]`` and without ``[measurement]``, preceded by comments giving
        each value's standard error.  A relative file name in it (``[noise]
        roughness``) is rewritten relative to ``path``'s folder, so it still
        names the same file.
        """
        import tomli_w

        data = copy.deepcopy(dict(self.problem.data))
        here = Path(self.source).parent
        there = Path(path).parent if path is not None else here
        noise = data.get("noise", {})
        roughness = noise.get("roughness")
        if isinstance(roughness, str) and roughness.endswith(".csv") and \
                not Path(roughness).is_absolute():
            noise["roughness"] = os.path.relpath(here / roughness, there)
        f = self.fit
        head = [f"# Fitted by railtune calibrate from {self.source} "
                f"(status {f.status.value}; rms residual "
                + ", ".join(f"{k.replace('_', ' ')} {v:.2f} dB" for k, v in f.rms_db.items())
                + ")"]
        for name, value in f.values.items():
            lo, hi = f.interval[name]
            unit = f" {UNITS[name]}" if UNITS[name] else ""
            note = " (NOT IDENTIFIABLE from these data)" if name in f.not_identifiable else ""
            head.append(f"#   {name} = {value:.6g}{unit}, 95 % interval {lo:.4g} ... {hi:.4g}"
                        f"{unit}{note}")
        text = "\n".join(head) + "\n\n" + tomli_w.dumps(data)
        if path is not None:
            write_text_atomic(path, text)
        return text

    def plot(self, ax: Any = None) -> Any:
        """Plot measured against fitted: decay rate per band (with ISO 3095) and receptance.

        ``ax``: one axes per kind measured (the decay rate first); new stacked ones
        when omitted.  Returns the axes drawn on (an array of two for both kinds).
        """
        from railtune.analysis.decay import ISO3095_VERTICAL_LIMIT
        from railtune.analysis.plotting import draw_calibration, new_axes, new_report_axes

        if ax is None:
            ax = new_axes() if len(self.fit.rms_db) == 1 else new_report_axes(2)
        draw_calibration(ax, self.fit, ISO3095_VERTICAL_LIMIT)
        return ax


def calibrate(problem: Problem) -> CalibrationResult:
    """Fit ``problem``'s ranged ``[support]`` parameters to its ``[measurement]``.

    Returns
    -------
    CalibrationResult
        ``.problem`` is the fitted problem (rebuilt from the fitted file's
        tables, so every check of a problem file applies to it).

    Raises
    ------
    ProblemFileError
        If the problem has no ``[measurement]`` with ranged parameters, or the
        measurements cannot be compared with its model.
    """
    spec = problem.calibration
    if spec is None:
        raise ProblemFileError(
            f"{problem.source}: nothing to calibrate: give [support] parameters as ranges "
            f"{{ min = ..., max = ... }} and a [measurement] section (decay_rate = "
            f"\"tdr.csv\" and/or receptance = \"hammer.csv\")")
    try:
        result = fit(spec, problem.case)
    except RailtuneError as exc:  # a measurement the model cannot be compared with
        moved = located(exc, problem.source)
        if moved is exc and not isinstance(exc, ProblemFileError):
            moved = ProblemFileError(f"{problem.source}: {exc}")
        raise moved from None
    fitted = build_problem(fitted_data(problem, result.values), problem.source)
    return CalibrationResult(fit=result, problem=fitted, source=problem.source)
