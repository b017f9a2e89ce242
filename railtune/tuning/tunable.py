"""What a solve reads of a problem, so that tuning does not import the problem layer above it."""

from __future__ import annotations

from typing import Protocol

from railtune.analysis.noise.model import NoiseSpec
from railtune.model.case import Case
from railtune.tuning.spec import TuningSpec

__all__ = ["TuningProblem"]


class TuningProblem(Protocol):
    """A problem as :func:`railtune.tuning.solve.solve` reads it (:class:`railtune.Problem`)."""

    @property
    def name(self) -> str:
        """Problem name, for the result and warnings."""

    @property
    def source(self) -> str:
        """Where the problem came from, for messages."""

    @property
    def case(self) -> Case:
        """The load case."""

    @property
    def tuning(self) -> TuningSpec | None:
        """The tuning spec (None: nothing to tune)."""

    @property
    def noise(self) -> NoiseSpec | None:
        """The rolling-noise spec, if any."""
