"""Convex relaxation of damper tuning (cvxpy/Clarabel): the NLP's initial guess."""

from railtune.tuning.relaxation.relax import RelaxationResult, relax

__all__ = ["RelaxationResult", "relax"]
