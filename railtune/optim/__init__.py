"""What tuning and calibration both stand on: statuses, design variables, solver adapters.

:mod:`~railtune.optim.status` is the one status vocabulary; :mod:`~railtune.optim.variables`
the scaled design variables and their sampling; :mod:`~railtune.optim.ipopt` and
:mod:`~railtune.optim.conic` the IPOPT and Clarabel adapters, each with its map of the
solver's return codes.  Nothing here knows a track or an objective.
"""
