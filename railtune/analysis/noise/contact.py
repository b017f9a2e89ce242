r"""Contact filters: how much of the roughness the finite contact patch passes on.

The wheel and the rail touch over a patch some 10-15 mm long, so roughness of
wavelengths shorter than the patch is averaged out before it excites the wheel
and the rail.  A contact filter gives, per one-third-octave band, the fraction
``|H_i|^2`` of the roughness's mean square that acts as a point excitation.

Models are classes registered in :data:`CONTACT_FILTERS` under the name the noise
spec's contact filter is chosen by; each declares the input keys of its parameters
in :attr:`ContactFilter.keys`.

The averaging models
--------------------
Both patch models average the roughness over an elliptical contact patch of
semi-axis ``a`` along the rail (``half_length``) with uniform weight.  Uniform
weight is what a bed of independent contact springs (a point-reacting, Winkler
contact) gives: a small roughness ``r(x, y)`` changes the contact force by the
spring stiffness times its integral over the patch.  The averaging over the
contact patch is Remington's (P. J. Remington, "Wheel/rail noise, Part IV: rolling
noise", J. Sound Vib. 46(3), 1976, 419-436; D. J. Thompson, *Railway Noise and
Vibration*, Elsevier 2009, chapter 5, compares it with 3-D contact models).  The
two models are its two limits across the width of the patch:

- :class:`CoherentPatch`, roughness the same across the patch's width (a "line"
  roughness): each ``x`` is weighted by the patch's chord there, so

  .. math:: H(k) = \frac{1}{\pi a b}\iint_{\text{patch}} e^{ikx}\,dx\,dy
            = \frac{2 J_1(ka)}{ka},

  with zeros at ``ka`` = 3.83, 7.02, ... and ``|H|^2 ~ (ka)^-3`` far above.
- :class:`IncoherentPatch` (the default), roughness independent from one line
  along the rail to the next across the patch: each line's average over its
  chord, ``sin(k c)/(k c)`` for the half-chord ``c(y)``, adds in power, weighted by
  the square of its chord, so

  .. math:: |H(k)|^2 = \frac{\int c^2\,\mathrm{sinc}^2(kc)\,dy}{\int c^2\,dy}
            = \frac{3\pi}{8 (ka)^2}\,\mathbf{H}_1(2ka)

  (Struve function; ``(3/4)(ka)^-2`` far above), without zeros.

Neither depends on the other semi-axis ``b``.  A band holds many wavenumbers, so
railtune averages ``|H|^2`` over each band's wavenumbers, uniformly in ``ln k`` (a
spectrum flat within the band), by 64-point Gauss-Legendre quadrature.

For comparison (numbers, not a test): CNOSSOS-EU's contact filter for a 920 mm
wheel carrying 50 kN (Directive (EU) 2015/996 Appendix G Table G-2 as amended by
(EU) 2021/1226, as transcribed in the ``phonometry`` project), computed with a
3-D contact model, is -1.3, -8.0, -16.8, -17.7, -21.8 and -24.0 dB at 40, 20,
12.5, 10, 5 and 3.15 mm.  With ``a`` = 6 mm the incoherent model gives -1.1, -4.4,
-11.9, -14.6, -18.7 and -22.6 dB, the coherent one -1.0, -4.2, -12.8, -24.9,
-27.4 and -30.4 dB: the incoherent limit follows the 3-D result within 4.9 dB in
every band from 160 mm to 3.15 mm, the coherent one within 7.2 dB.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from railtune.core.checks import check_fields, quantity_field

__all__ = [
    "BAND_HALF_WIDTH",
    "CONTACT_FILTERS",
    "CoherentPatch",
    "ContactFilter",
    "IncoherentPatch",
    "NoContactFilter",
    "PatchFilter",
    "coherent_patch_filter",
    "incoherent_patch_filter",
]

BAND_HALF_WIDTH = 10.0 ** (1 / 20)
"""Ratio of a one-third-octave band's upper edge to its centre (base ten, IEC 61260-1)."""

_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(64)


class ContactFilter(ABC):
    """A contact filter: ``|H_i|^2`` per one-third-octave wavenumber band.

    Subclasses are frozen dataclasses registered in :data:`CONTACT_FILTERS`.

    Attributes
    ----------
    keys : Mapping[str, str]
        The noise spec's input key -> constructor parameter, for the model's
        parameters (empty for a model without any).
    """

    name: ClassVar[str]
    keys: ClassVar[Mapping[str, str]] = MappingProxyType({})

    @abstractmethod
    def band_power(self, wavenumber: np.ndarray) -> np.ndarray:
        """Return ``|H_i|^2`` for bands of centre wavenumbers ``wavenumber``, rad/m.

        Each band spans ``k / BAND_HALF_WIDTH`` to ``k * BAND_HALF_WIDTH``.
        """


@dataclass(frozen=True)
class NoContactFilter(ContactFilter):
    """No contact filter: ``|H_i|^2 = 1``, a point contact."""

    name: ClassVar[str] = "none"

    def band_power(self, wavenumber: np.ndarray) -> np.ndarray:
        """Return ones, shape of ``wavenumber``."""
        return np.ones_like(np.asarray(wavenumber, dtype=float))


def coherent_patch_filter(ka: np.ndarray) -> np.ndarray:
    """Return ``|2 J_1(ka) / (ka)|^2``: one wavenumber, roughness coherent across the patch.

    Parameters
    ----------
    ka : ndarray
        Wavenumber times the patch's semi-axis along the rail (> 0).
    """
    from scipy.special import j1  # here: SciPy is loaded by the noise calculation only

    ka = np.asarray(ka, dtype=float)
    return (2 * j1(ka) / ka) ** 2


def incoherent_patch_filter(ka: np.ndarray) -> np.ndarray:
    """Return ``3 pi H_1(2 ka) / (8 (ka)^2)``: one wavenumber, roughness incoherent across.

    Parameters
    ----------
    ka : ndarray
        Wavenumber times the patch's semi-axis along the rail (> 0).
    """
    from scipy.special import struve

    ka = np.asarray(ka, dtype=float)
    return 3 * np.pi * struve(1, 2 * ka) / (8 * ka * ka)


@dataclass(frozen=True, kw_only=True)
class PatchFilter(ContactFilter):
    """The roughness averaged over an elliptical contact patch (module docstring).

    Attributes
    ----------
    half_length : float
        Semi-axis ``a`` of the contact ellipse along the rail, m.  The default,
        6 mm, is the Hertz contact of a 920 mm wheel carrying 60 kN on a rail head
        of 300 mm crown radius (steel, E = 210 GPa, nu = 0.3: semi-axes 6.0 and
        4.5 mm; its linearised stiffness, 1.2e9 N/m, is the default
        ``contact_stiffness`` of :class:`~railtune.analysis.noise.model.NoiseSpec`).
    """

    keys: ClassVar[Mapping[str, str]] = MappingProxyType({"contact_half_length": "half_length"})

    half_length: float = quantity_field("contact_patch_length", default=6e-3)

    def __post_init__(self) -> None:
        check_fields(self)

    @staticmethod
    @abstractmethod
    def point(ka: np.ndarray) -> np.ndarray:
        """Return ``|H|^2`` at single wavenumbers, as a function of ``ka``."""

    def band_power(self, wavenumber: np.ndarray) -> np.ndarray:
        """Return the average of :meth:`point` over each band's ``ln k``."""
        k = np.asarray(wavenumber, dtype=float)
        ln_k = np.log(k)[..., None] + np.log(BAND_HALF_WIDTH) * _NODES  # nodes across a band
        return self.point(np.exp(ln_k) * self.half_length) @ _WEIGHTS / 2


@dataclass(frozen=True, kw_only=True)
class CoherentPatch(PatchFilter):
    """Patch average of a roughness the same across the patch: ``|2 J_1(ka)/(ka)|^2``."""

    name: ClassVar[str] = "coherent-patch"
    point = staticmethod(coherent_patch_filter)


@dataclass(frozen=True, kw_only=True)
class IncoherentPatch(PatchFilter):
    """Patch average of a roughness incoherent across the patch: ``3 pi H_1(2ka)/(8 (ka)^2)``."""

    name: ClassVar[str] = "incoherent-patch"
    point = staticmethod(incoherent_patch_filter)


CONTACT_FILTERS: Mapping[str, type[ContactFilter]] = MappingProxyType({
    cls.name: cls for cls in (IncoherentPatch, CoherentPatch, NoContactFilter)
})
"""Contact-filter models by the name the noise spec's contact filter is chosen by; the
first is the default."""
