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
solve(problem)          -> SolveResult (tuned damper, status, metrics, receptances)

Components for use in code: Rail, Support, TwoMassDamper, OneMassDamper,
ThreeMassDamper, ParallelDamper, Track.
"""

__version__ = "0.1.0"

from railtune.analysis.compute import decay_rate, pinned_pinned_frequency, ppr_frequency, receptance
from railtune.analysis.results import DecayRateResult, ReceptanceResult
from railtune.core.errors import (
    ConvergenceWarning,
    ProblemFileError,
    RailtuneError,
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
from railtune.problemfile.builder import build_problem, load_problem
from railtune.tuning.problem import Problem
from railtune.tuning.solve import SolveResult, solve
from railtune.tuning.status import Status

__all__ = [
    "RAIL_PRESETS",
    "BeamTheory",
    "Case",
    "ConvergenceWarning",
    "DecayRateResult",
    "Mounting",
    "OneMassDamper",
    "ParallelDamper",
    "Problem",
    "ProblemFileError",
    "Rail",
    "RailtuneError",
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
    "decay_rate",
    "load_problem",
    "paper_eq37_natural_frequencies",
    "paper_eq39_stiffnesses",
    "pinned_pinned_frequency",
    "ppr_frequency",
    "receptance",
    "solve",
]
