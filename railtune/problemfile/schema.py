"""The problem-file schema: every section and key, with its kind, unit, range and default.

Each section is a :class:`Section` of :class:`Key` specifications and
:data:`SECTIONS` lists the sections a file may have; the reader
(:mod:`railtune.problemfile.reader`) validates against it.
"""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass
from typing import Any

from railtune.core.checks import QUANTITIES
from railtune.model.dampers import DAMPER_MODELS, Damper
from railtune.model.presets import RAIL_PRESETS
from railtune.model.rail import BeamTheory

__all__ = ["SECTIONS", "TOP_LEVEL_KEYS", "TUNING_SECTIONS", "Key", "Section", "damper_keys"]


@dataclass(frozen=True)
class Key:
    """Specification of one key of a problem-file section.

    Attributes
    ----------
    name : str
        The key.
    kind : {"positive", "non_negative", "integer", "string", "choice", "position",
            "positions"}
        What values are allowed.
    unit : str
        Unit for messages ("N/m", ...).
    required : bool
        Whether the key must be present (presets may supply rail keys).
    default : Any
        Value when absent and not required.
    choices : tuple of str
        Allowed strings for ``kind="choice"`` (and keywords for positions).
    minimum, maximum : int
        Allowed range for ``kind="integer"`` (the maximum guards against a typo
        that would ask for hours of computing or more memory than exists).
    plausible : (float, float), optional
        Range, several decades wide, outside which a number cannot describe a
        rail track; it catches unit slips (120 for 120e6 N/m) and keeps every
        accepted file inside what double precision evaluates.
    design : bool
        The key may be a design variable, ``{ min = ..., max = ..., initial = ... }``.
    """

    name: str
    kind: str
    unit: str = ""
    required: bool = True
    default: Any = None
    choices: tuple[str, ...] = ()
    minimum: int = 1
    maximum: int = 10**6
    plausible: tuple[float, float] | None = None
    design: bool = False


@dataclass(frozen=True)
class Section:
    """Specification of one table of a problem file."""

    name: str
    keys: tuple[Key, ...]
    required: bool = True

    def key(self, name: str) -> Key | None:
        """Return the key called ``name`` or None."""
        return next((k for k in self.keys if k.name == name), None)


_RAIL_KEYS = (
    Key("preset", "choice", required=False, choices=tuple(RAIL_PRESETS)),
    Key("mass_per_length", "positive", "kg/m", plausible=(1.0, 1e3)),
    Key("youngs_modulus", "positive", "Pa", plausible=(1e9, 1e13)),
    Key("shear_modulus", "positive", "Pa", plausible=(1e8, 1e13)),
    Key("shear_coefficient", "positive", "", plausible=(0.01, 1.0)),
    Key("second_moment_of_area", "positive", "m^4", plausible=(1e-8, 1e-2)),
    Key("area", "positive", "m^2", plausible=(1e-5, 1.0)),
    Key("loss_factor", "non_negative", "", required=False, default=0.0, plausible=(0.0, 5.0)),
    Key("theory", "choice", required=False, default="timoshenko",
        choices=tuple(t.value for t in BeamTheory)),
)
_SUPPORT_KEYS = (
    Key("spacing", "positive", "m", plausible=(0.01, 10.0)),
    Key("sleepers", "integer", minimum=2, maximum=100_000, choices=("infinite",)),
    Key("pad_stiffness", "positive", "N/m", plausible=(1e3, 1e12)),
    Key("pad_loss_factor", "non_negative", "", plausible=(0.0, 5.0)),
    Key("sleeper_mass", "positive", "kg", plausible=(0.01, 1e5)),
    Key("ballast_stiffness", "positive", "N/m", plausible=(1e3, 1e12)),
    Key("ballast_loss_factor", "non_negative", "", plausible=(0.0, 5.0)),
)
def damper_keys(model: type[Damper], present: Collection[str]) -> tuple[Key, ...]:
    """Return the keys of ``[damper]`` for ``model`` (given the keys ``present``).

    Built from the damper registry (:data:`~railtune.model.dampers.DAMPER_MODELS`):
    ``model``, the model's options and its parameters, each a design-variable
    candidate with the unit and plausible range of its quantity.
    """
    keys = [Key("model", "choice", choices=tuple(DAMPER_MODELS))]
    for name, (choices, default) in model.option_choices().items():
        keys.append(Key(name, "choice", required=False, default=default, choices=choices))
    for name in model.parameters_for(present):
        q = QUANTITIES[model.parameter_quantity(name)]
        keys.append(Key(name, "positive" if q.positive else "non_negative", q.unit,
                        design=True, plausible=q.plausible))
    return tuple(keys)


_EXCITATION_KEYS = (
    Key("force_at", "position", "m", choices=("mid-bay", "sleeper")),
    Key("response_at", "positions", "m", required=False, default="force",
        choices=("force", "mid-bay", "sleeper")),
)
_FREQUENCY_KEYS = (
    Key("min", "positive", "Hz", plausible=(0.01, 1e5)),
    Key("max", "positive", "Hz", plausible=(0.01, 1e5)),
    Key("count", "integer", minimum=2, maximum=1_000_000),
    Key("scale", "choice", required=False, default="linear", choices=("linear", "log")),
)

SECTIONS: dict[str, Section] = {
    "rail": Section("rail", _RAIL_KEYS),
    "support": Section("support", _SUPPORT_KEYS),
    "damper": Section("damper", (Key("model", "choice", choices=tuple(DAMPER_MODELS)),),
                      required=False),  # the keys follow the model: damper_keys()
    "excitation": Section("excitation", _EXCITATION_KEYS),
    "frequencies": Section("frequencies", _FREQUENCY_KEYS),
}
"""Sections a problem file may contain, by table name."""

TOP_LEVEL_KEYS = ("name", "description")
TUNING_SECTIONS = ("objective", "constraints", "solver", "scenarios")
"""Sections of a tuning problem, read by :mod:`railtune.problemfile.tuning`."""
