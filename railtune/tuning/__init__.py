"""Damper tuning: spec, objectives, statuses, the NLP and its IPOPT adapter, relaxation, solve.

Import the submodules you need (``railtune.tuning.solve``); this package does not
import them itself, so loading the model never loads CasADi or cvxpy.
"""
