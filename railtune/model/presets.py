"""Rail section presets.

Section values (mass per length, area, second moment of area about the
horizontal axis) are the profile data of EN 13674-1:2011 (Vignole railway rails
46 kg/m and above, profiles 49E1, 54E1, 60E1, formerly UIC 49, UIC 54, UIC 60) as
commonly tabulated by rail manufacturers.  Each preset is named by its EN
profile; the UIC name is an alias for the same section (:data:`UIC_ALIASES`).
Material constants are those of the paper (E = 210 GPa, G = 80.8 GPa) and the
shear coefficient kappa = 0.4 usual for vertical bending of rails (Thompson,
Railway Noise and Vibration, 2009, sec. 3.2).  Check them against your own copy
of the standard; any rail value given alongside a preset overrides it.

The paper itself gives only m = 49.3 kg/m, E, G and kappa for its UIC 49 rail;
its problem files take I = 1816 cm^4 from the 49E1 profile and A = m / 7850 kg/m^3
= 62.80 cm^2 so that the density is that of steel.

Perimeters
----------
The cross-section perimeter P (m), the radiating surface per unit length of the
rolling-noise sound power, is not tabulated in EN 13674-1 as railtune's other
section values are; it was computed:

- 60E1: 0.6765 m, the length of the closed 1000-point outline of the 60E1
  profile shipped by the open-source rail-track model ``rolland``
  (github.com/alex-nehls/rolland, ``rolland/database/rail/UIC60.csv``), a
  polygon whose shoelace area, 76.71 cm^2, reproduces the standard's 76.70 cm^2.
  The same project lists a surface of 0.688 m^2/m for the rail (1.7 % more).
- 54E1 and 49E1: 0.633 m and 0.586 m, estimates, for want of an outline: the
  sharp-cornered I-section perimeter ``2 H + 2 b_head + 2 b_foot - 2 t_web`` of
  the profile's main dimensions (height H, head and foot widths, web thickness:
  159 / 70 / 140 / 16 mm for 54E1, 149 / 67 / 125 / 14 mm for 49E1), times the
  ratio 0.896 of the 60E1 outline's perimeter to the same expression for 60E1
  (172 / 72 / 150 / 16.5 mm, 755 mm).  Scaling the 60E1 value by the square root
  of the area instead gives 0.645 m and 0.613 m: the estimates are good to a few
  per cent, 0.2 dB in a sound power level.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType

from railtune.core.errors import RailtuneError
from railtune.core.registry import Registry

__all__ = ["RAIL_PRESETS", "UIC_ALIASES", "UnknownPresetError"]

_STEEL = {"youngs_modulus": 210e9, "shear_modulus": 80.8e9, "shear_coefficient": 0.4}


class UnknownPresetError(RailtuneError, KeyError):
    """An unknown rail preset: it names the known ones, and is the KeyError a mapping raises.

    A :class:`~railtune.core.errors.RailtuneError` so that a script's mistake reads
    like any other railtune error; a KeyError so that ``RAIL_PRESETS.get`` and ``in``
    behave as on any mapping.
    """

    __str__ = BaseException.__str__  # the message itself, not KeyError's repr of it


class _RailPresets(Registry[Mapping[str, float]]):
    """The rail presets: ``RAIL_PRESETS["60E1"]`` fails on an unknown name as ``lookup`` does."""

    def __getitem__(self, name: str) -> Mapping[str, float]:
        try:
            return self.lookup(name)
        except RailtuneError as exc:
            raise UnknownPresetError(str(exc)) from None


_SECTIONS = {
    "49E1": MappingProxyType(
        {**_STEEL, "mass_per_length": 49.39, "area": 62.92e-4,
         "second_moment_of_area": 1816.0e-8, "perimeter": 0.586}
    ),
    "54E1": MappingProxyType(
        {**_STEEL, "mass_per_length": 54.77, "area": 69.77e-4,
         "second_moment_of_area": 2337.9e-8, "perimeter": 0.633}
    ),
    "60E1": MappingProxyType(
        {**_STEEL, "mass_per_length": 60.21, "area": 76.70e-4,
         "second_moment_of_area": 3038.3e-8, "perimeter": 0.6765}
    ),
}

UIC_ALIASES = MappingProxyType({"UIC49": "49E1", "UIC54": "54E1", "UIC60": "60E1"})
"""The UIC names of the EN 13674-1 profiles, each the same section as its EN name."""

RAIL_PRESETS = _RailPresets(
    "rail preset",
    {**_SECTIONS, **{alias: _SECTIONS[name] for alias, name in UIC_ALIASES.items()}},
)
"""Rail presets by name, the EN 13674-1 names and then their UIC aliases: keyword
arguments of :class:`railtune.model.rail.Rail`.  An unknown name raises
:class:`UnknownPresetError`, naming the known ones."""
