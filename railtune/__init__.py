"""railtune: design rail dampers.

Track model of Fologea, Mazilu and Apostol, "Rail damper parameters' effect on
the frequency response function of the rail": an infinite free Timoshenko rail
on discrete pad - sleeper - ballast supports with a two-mass damper at every
mid-bay, receptance by the frequency-domain Green's function (eqs 18-36),
solved by railtune's O(N) wave engine.

Main entry points
-----------------
load_problem(path)      -> Problem (validated TOML problem file)
receptance(problem)     -> ReceptanceResult (frequency Hz, x m, values m/N)
decay_rate(problem)     -> DecayRateResult (EN 15461, dB/m per band)
rolling_noise(problem)  -> NoiseResult (rail sound power per band, L_WA in dB(A))
solve(problem)          -> SolveResult (tuned damper, status, metrics, receptances)
tuned_problem(problem, result.damper) -> Problem (the tuned design, to analyse)
calibrate(problem)      -> CalibrationResult (support fitted to a measured track; .problem)

Components for use in code: Rail, Support, TwoMassDamper, OneMassDamper,
ThreeMassDamper, ParallelDamper, Track.

Every name is loaded on first use (PEP 562 module ``__getattr__``), so
``import railtune`` loads none of numpy, SciPy, CasADi or cvxpy: the command
line's ``--help`` starts at once, and only a solve pays for the solvers.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

_EXPORTS: dict[str, str] = {
    "ConvergenceWarning": "railtune.core.errors",
    "ProblemFileError": "railtune.problemfile.errors",
    "RailtuneError": "railtune.core.errors",
    "RailtuneWarning": "railtune.core.errors",
    "TrackTooShortError": "railtune.core.errors",
    "BeamTheory": "railtune.model.rail",
    "Rail": "railtune.model.rail",
    "Support": "railtune.model.support",
    "Mounting": "railtune.model.dampers",
    "OneMassDamper": "railtune.model.dampers",
    "ParallelDamper": "railtune.model.dampers",
    "ThreeMassDamper": "railtune.model.dampers",
    "TwoMassDamper": "railtune.model.dampers",
    "paper_eq37_natural_frequencies": "railtune.model.dampers",
    "paper_eq39_stiffnesses": "railtune.model.dampers",
    "RAIL_PRESETS": "railtune.model.presets",
    "Track": "railtune.model.track",
    "Case": "railtune.model.case",
    "DecayRateResult": "railtune.analysis.results",
    "ReceptanceResult": "railtune.analysis.results",
    "decay_rate": "railtune.analysis.compute",
    "pinned_pinned_frequency": "railtune.analysis.compute",
    "ppr_frequency": "railtune.analysis.compute",
    "ppr_width": "railtune.analysis.compute",
    "receptance": "railtune.analysis.compute",
    "NoiseResult": "railtune.analysis.noise.result",
    "NoiseSpec": "railtune.analysis.noise.model",
    "rolling_noise": "railtune.analysis.noise.model",
    "Problem": "railtune.problem",
    "tuned_problem": "railtune.problem",
    "SolveResult": "railtune.tuning.solve",
    "solve": "railtune.tuning.solve",
    "Status": "railtune.optim.status",
    "CalibrationResult": "railtune.problemfile.calibration",
    "calibrate": "railtune.problemfile.calibration",
    "build_problem": "railtune.problemfile.builder",
    "load_problem": "railtune.problemfile.builder",
}
"""Public name -> the module that defines it (and is imported when the name is first used)."""

__all__ = [
    "RAIL_PRESETS",
    "BeamTheory",
    "CalibrationResult",
    "Case",
    "ConvergenceWarning",
    "DecayRateResult",
    "Mounting",
    "NoiseResult",
    "NoiseSpec",
    "OneMassDamper",
    "ParallelDamper",
    "Problem",
    "ProblemFileError",
    "Rail",
    "RailtuneError",
    "RailtuneWarning",
    "ReceptanceResult",
    "SolveResult",
    "Status",
    "Support",
    "ThreeMassDamper",
    "Track",
    "TrackTooShortError",
    "TwoMassDamper",
    "__version__",
    "build_problem",
    "calibrate",
    "decay_rate",
    "load_problem",
    "paper_eq37_natural_frequencies",
    "paper_eq39_stiffnesses",
    "pinned_pinned_frequency",
    "ppr_frequency",
    "ppr_width",
    "receptance",
    "rolling_noise",
    "solve",
    "tuned_problem",
]


def __getattr__(name: str) -> Any:
    """Import the module defining the public ``name`` and return (and keep) the name."""
    try:
        module = _EXPORTS[name]
    except KeyError:
        raise AttributeError(f"module 'railtune' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


if TYPE_CHECKING:  # what static tools see: the same names, imported eagerly
    from railtune.analysis.compute import (
        decay_rate,
        pinned_pinned_frequency,
        ppr_frequency,
        ppr_width,
        receptance,
    )
    from railtune.analysis.noise.model import NoiseSpec, rolling_noise
    from railtune.analysis.noise.result import NoiseResult
    from railtune.analysis.results import DecayRateResult, ReceptanceResult
    from railtune.core.errors import (
        ConvergenceWarning,
        RailtuneError,
        RailtuneWarning,
        TrackTooShortError,
    )
    from railtune.model.case import Case
    from railtune.model.dampers import (
        Mounting,
        OneMassDamper,
        ParallelDamper,
        ThreeMassDamper,
        TwoMassDamper,
        paper_eq37_natural_frequencies,
        paper_eq39_stiffnesses,
    )
    from railtune.model.presets import RAIL_PRESETS
    from railtune.model.rail import BeamTheory, Rail
    from railtune.model.support import Support
    from railtune.model.track import Track
    from railtune.optim.status import Status
    from railtune.problem import Problem, tuned_problem
    from railtune.problemfile.builder import build_problem, load_problem
    from railtune.problemfile.calibration import CalibrationResult, calibrate
    from railtune.problemfile.errors import ProblemFileError
    from railtune.tuning.solve import SolveResult, solve
