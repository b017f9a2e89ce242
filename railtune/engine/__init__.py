"""The numerical kernel: waves on a free rail carrying point springs.

Knows springs, wave amplitudes and propagators, not tracks or dampers:
:mod:`~railtune.engine.wave` (the O(N) / O(log N) wave recursion),
:mod:`~railtune.engine.scattering` (Redheffer star products of bays) and
:mod:`~railtune.engine.dense` (the paper's dense eq (35), the reference).
"""
