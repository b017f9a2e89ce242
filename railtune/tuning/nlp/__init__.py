"""The tuning NLP (CasADi, IPOPT) and how it sees each objective (scaled, or an epigraph).

:mod:`~railtune.tuning.nlp.program` builds and solves the program;
:mod:`~railtune.tuning.nlp.forms` says per criterion kind how its value becomes the
NLP's O(1) term; :mod:`~railtune.tuning.nlp.working_set` where a peak's working set of
lines starts and grows.
"""

from railtune.tuning.nlp.forms import FORMS, Form, form_of
from railtune.tuning.nlp.program import (
    EVALUATORS,
    SMOOTH_HISTORY,
    NlpRun,
    TuningNlp,
)

__all__ = ["EVALUATORS", "FORMS", "SMOOTH_HISTORY", "Form", "NlpRun", "TuningNlp", "form_of"]
