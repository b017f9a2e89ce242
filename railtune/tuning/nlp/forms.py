"""How the NLP sees each criterion: its value scaled to an O(1) term, or an epigraph.

Per scenario the NLP minimises a term built from a criterion's value at a design and its
value at the reference (start) damper.  A :class:`Form` says which value is taken
(:meth:`Form.value`), which reference every scenario shares (:meth:`Form.references`) and
how the two make the term (:meth:`Form.term`).  An epigraph form gives a vector of terms,
one or more per line, whose largest entry an epigraph variable bounds (no max()).

Forms are registered by criterion kind in :data:`FORMS`; a kind without one is seen
through :data:`SCALED`, its merit divided by the reference's magnitude, so a new
objective needs no form.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from railtune.core import backend as bk
from railtune.core.registry import Registry
from railtune.objectives import BandAverage, BandPower, Criterion, Objective

__all__ = ["FORMS", "SCALED", "Epigraph", "Form", "Level", "MeanSquare", "ReferenceMerit",
           "form_of"]


class Form:
    """The default form: ``merit / |reference|``, the reference the worst scenario's value.

    Attributes
    ----------
    epigraph : bool
        True if :meth:`term` is a vector bounded by an epigraph variable.
    """

    epigraph: ClassVar[bool] = False

    def value(self, criterion: Criterion, samples: Mapping[Objective, BandPower]) -> Any:
        """Return the smooth expression the NLP normalises (default: the value itself)."""
        return criterion.measure(samples)

    def references(self, criterion: Criterion, values: list) -> list[float]:
        """Return the reference every scenario's term is normalised by.

        ``values`` holds, per scenario, :meth:`value` at the reference damper.
        All scenarios share one reference, the worst scenario's value:
        normalising each by its own start value would make the worst case bound
        the largest *relative* term and the mean a weighted mean, neither of
        which is the objective.
        """
        refs = [float(v) for v in values]
        shared = refs[max(range(len(refs)), key=lambda i: criterion.merit(refs[i]))]
        return [shared] * len(refs)

    def term(self, criterion: Criterion, value: Any, reference: float) -> Any:
        """Return the O(1) term the NLP minimises: ``merit / |reference|``."""
        return criterion.merit(value) / abs(reference)


class Level(Form):
    """A level in dB: ``(L - L_ref) / 10 dB`` (a level has no natural scale to divide by)."""

    def term(self, criterion: Criterion, value: Any, reference: float) -> Any:
        """Return ``(L - L_ref) / 10 dB``."""
        return (value - reference) / 10


class MeanSquare(Form):
    """The band average through its mean square, ``mean |alpha|^2 / mean |alpha_ref|^2``."""

    def value(self, criterion: Criterion, samples: Mapping[Objective, BandPower]) -> Any:
        """Return ``mean |alpha|^2``, (m/N)^2 (smooth, no sqrt)."""
        if not isinstance(criterion, BandAverage):
            return super().value(criterion, samples)
        return criterion.mean_power(samples[criterion])


class Epigraph(Form):
    """The peak as an epigraph: ``|alpha_i|^2 / p_ref <= tau`` for every line and point.

    Smooth, no max(); ``p_ref`` is the largest reference ``|alpha|^2`` over all
    scenarios, so that one ``tau`` bounds them all (and the mean of the
    scenarios' epigraph variables is the mean of their squared peaks).  The NLP
    may bound a working set of the lines instead of all
    (:mod:`railtune.tuning.nlp.working_set`).
    """

    epigraph: ClassVar[bool] = True

    def value(self, criterion: Criterion, samples: Mapping[Objective, BandPower]) -> Any:
        """Return every line's and point's ``|alpha|^2`` as one column, (m/N)^2."""
        (leaf,) = criterion.leaves
        s = samples[leaf]
        return bk.entries(bk.rows(s.power, leaf.lines(s.frequency)))

    def references(self, criterion: Criterion, values: list) -> list[float]:
        """Return the largest reference ``|alpha|^2`` over all scenarios, for every scenario."""
        return [max(float(np.max(v)) for v in values)] * len(values)

    def term(self, criterion: Criterion, value: Any, reference: float) -> Any:
        """Return ``|alpha_i|^2 / p_ref``, one entry per line and point."""
        return value / reference


class ReferenceMerit(Form):
    """A weighted sum: its merit over the first scenario's merit at the reference (1 if 0)."""

    def references(self, criterion: Criterion, values: list) -> list[float]:
        """Return the magnitude of the first scenario's merit (1 if zero) for every scenario."""
        return [abs(float(values[0])) or 1.0] * len(values)


SCALED = Form()
"""The form of a criterion kind without a registered one."""

FORMS: Registry[Form] = Registry("NLP form", {
    "peak": Epigraph(),
    "band-average": MeanSquare(),
    "band-level": Level(),
    "noise": Level(),
    "weighted-sum": ReferenceMerit(),
})
"""The NLP forms by criterion kind; a kind not here is seen through :data:`SCALED`."""


def form_of(criterion: Criterion) -> Form:
    """Return how the NLP sees ``criterion``: its kind's registered form, or :data:`SCALED`."""
    return FORMS.get(criterion.kind, SCALED)
