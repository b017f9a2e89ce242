"""UFF dataset 58 frequency responses read as a point receptance.

A UFF file (``.uff``/``.unv``, read with ``pyuff``, the maintained reader of the format)
holds a frequency response function (function type 4) whose ordinate is displacement,
velocity or acceleration per force (specific data types 8, 11, 12; the ordinate and
denominator units as UFF gives them, SI expected).  Mobility and accelerance become
receptance by dividing by ``i omega`` and ``-omega^2`` (time convention e^{i omega t}).
Anything else is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railtune.core.errors import RailtuneError

__all__ = ["read_uff_receptance"]

_UFF_FRF = 4  # UFF 58 function type: frequency response function
_UFF_ORDINATE = {8: 0, 11: 1, 12: 2}  # displacement, velocity, acceleration: powers of i omega


def read_uff_receptance(path: Path) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    """Read the first frequency response of a UFF file (dataset 58) as a receptance.

    Returns the frequencies (Hz, > 0), the complex receptance (m/N) and notes on what
    was skipped.
    """
    if not path.exists():
        raise RailtuneError(f"receptance file {path}: not found")
    try:
        import pyuff

        sets = pyuff.UFF(str(path)).read_sets()
    except Exception as exc:  # pyuff raises bare Exceptions for malformed files
        raise RailtuneError(f"receptance file {path}: not a readable UFF file: {exc}") from None
    sets = sets if isinstance(sets, list) else [sets]
    frfs = [s for s in sets if s.get("type") == 58 and s.get("func_type") == _UFF_FRF]
    if not frfs:
        types = sorted({f"{s.get('type')}/{s.get('func_type')}" for s in sets})
        raise RailtuneError(f"receptance file {path}: no dataset 58 frequency response "
                            f"function (function type 4) in it; found dataset/function types "
                            f"{', '.join(types) or 'none'}")
    frf = frfs[0]
    ordinate = frf.get("ordinate_spec_data_type")
    if ordinate not in _UFF_ORDINATE:
        raise RailtuneError(f"receptance file {path}: the frequency response's ordinate is of "
                            f"UFF specific data type {ordinate}; railtune reads displacement "
                            f"(8), velocity (11) or acceleration (12) per force")
    f = np.asarray(frf["x"], dtype=float)
    h = np.asarray(frf["data"], dtype=complex)
    keep = f > 0
    f, h = f[keep], h[keep]
    power = _UFF_ORDINATE[ordinate]
    values = h / (2j * np.pi * f) ** power  # mobility / (i w), accelerance / (i w)^2
    notes: tuple[str, ...] = (f"{path.name}: dataset 58 {frf.get('id1', '')!s}".strip(),)
    if len(frfs) > 1:
        notes += (f"{len(frfs) - 1} further frequency response(s) ignored",)
    return f, values, notes
