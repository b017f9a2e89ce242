r"""The rail's radiation ratio: sound power per unit of ``rho c P <v^2>``.

The rail radiates ``W = rho_0 c_0 sigma P <v^2>`` per unit length, with ``P`` its
perimeter and ``<v^2>`` its vertical mean-square velocity; the radiation ratio
``sigma`` rises from a dipole's small value at low frequency to about 1 once the
rail is large against the wavelength of sound (D. J. Thompson, *Railway Noise
and Vibration*, Elsevier 2009, chapter 6, where it is computed for rail sections
by a 2-D boundary element method).

Models are classes registered in :data:`RADIATION_MODELS` under the name the noise
spec's radiation ratio is chosen by (``"cylinder"``); a number given instead is a
:class:`ConstantRadiation`.

The cylinder model
------------------
:class:`CylinderRadiation` takes the rail as a circular cylinder of the same
perimeter, radius ``a = P / (2 pi)``, vibrating as a rigid body across its axis
(a line dipole).  Its exact 2-D solution (P. M. Morse and K. U. Ingard,
*Theoretical Acoustics*, 1968, chapter 7; the outgoing wave ``p ~ H_1(kr) cos
theta`` matched to the normal velocity ``U cos theta`` on ``r = a``) radiates
``W = rho c U^2 / (k |H_1'(ka)|^2)`` per unit length, so, referred to the
surface-averaged mean-square normal velocity ``U^2 / 4`` over the perimeter
``2 pi a``,

.. math:: \sigma = \frac{2}{\pi\, ka\, |H_1'(ka)|^2},
          \qquad |H_1'|^2 = J_1'^2 + Y_1'^2,

which tends to ``(pi / 2) (ka)^3`` (30 dB per decade, a dipole) at low frequency
and to 1 at high frequency.  railtune uses it with ``<v^2>`` the rail's vertical
mean-square velocity, as the rail's own radiation ratio, which also tends to 1;
strictly the cylinder's surface average is half its body's mean square, but a
rail moving vertically is mostly faces normal to the motion (head, foot), whose
normal velocity is the rail's.  No ground reflection is included.  For a 49E1
rail (P = 0.586 m, a = 93 mm) ``sigma`` is 0.008 at 100 Hz, 0.61 at 500 Hz and
0.97 at 1 kHz.

The sleeper: a baffled rigid rectangular plate
----------------------------------------------
:class:`BaffledPlateRadiation` is the sleeper's radiation ratio, as in TWINS-type
rolling-noise models (Thompson 2009, section 6.6): the sleeper's top face, ``a``
by ``b``, moves as a rigid piston with velocity ``v`` in an infinite rigid baffle
(the ballast).  The Rayleigh integral gives the radiated power ``W = (rho_0 c_0
k / (2 pi)) |v|^2 iint sin(k r) / r dS dS'`` (``r`` the distance between two points
of the face), and in the difference coordinates ``(u, w)`` of the two points

.. math:: \sigma = \frac{W}{\rho_0 c_0 S \langle v^2 \rangle}
          = \frac{2 k}{\pi S} \int_0^a\!\int_0^b (a - u)(b - w)
            \frac{\sin k\sqrt{u^2 + w^2}}{\sqrt{u^2 + w^2}}\,dw\,du,

which tends to ``k^2 S / (2 pi)`` (a baffled monopole of volume velocity ``v S``)
at low frequency and to 1 when the face is large against the wavelength.  It is
evaluated by Gauss-Legendre quadrature, enough points per wavelength to
converge to 1e-9 (:func:`baffled_plate_radiation_ratio`).  A half mono-block
sleeper face, 1.25 m by 0.25 m, gives 0.14 at 100 Hz, 0.49 at 250 Hz, 0.89 at
500 Hz and 1.06 at 1 kHz (a rigid piston's ratio overshoots 1 before settling).
The half sleeper under one rail is the radiating face by default: the two rails'
contacts are excited by independent roughness, so the two halves of a sleeper
radiate incoherently.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import ClassVar

import numpy as np

from railtune.core.checks import check_fields, quantity_field

__all__ = [
    "RADIATION_MODELS",
    "SLEEPER_RADIATION_MODELS",
    "SPEED_OF_SOUND",
    "BaffledPlateRadiation",
    "ConstantRadiation",
    "CylinderRadiation",
    "RadiationRatio",
    "baffled_plate_radiation_ratio",
    "cylinder_radiation_ratio",
]

SPEED_OF_SOUND = 343.0
"""Speed of sound in air c_0, m/s (dry air at 20 degC, ISO 9613-1's 343.2 rounded)."""


class RadiationRatio(ABC):
    """A radiation-ratio model: ``sigma`` of the rail per frequency."""

    name: ClassVar[str]

    @abstractmethod
    def ratio(self, frequency: np.ndarray, perimeter: float) -> np.ndarray:
        """Return ``sigma`` at ``frequency`` (Hz) for a rail of perimeter ``perimeter`` (m)."""


@dataclass(frozen=True, kw_only=True)
class ConstantRadiation(RadiationRatio):
    """A radiation ratio the same at every frequency.

    Attributes
    ----------
    value : float
        ``sigma`` (dimensionless).
    """

    name: ClassVar[str] = "constant"

    value: float = quantity_field("radiation_ratio", default=1.0)

    def __post_init__(self) -> None:
        check_fields(self)

    def ratio(self, frequency: np.ndarray, perimeter: float) -> np.ndarray:
        """Return :attr:`value` at every frequency."""
        return np.full(np.shape(frequency), self.value)


def cylinder_radiation_ratio(ka: np.ndarray) -> np.ndarray:
    """Return ``2 / (pi ka |H_1'(ka)|^2)``, the line dipole's radiation ratio (module doc).

    Parameters
    ----------
    ka : ndarray
        Acoustic wavenumber times the cylinder's radius (> 0).
    """
    from scipy.special import jvp, yvp  # here: SciPy is loaded by the noise calculation only

    ka = np.asarray(ka, dtype=float)
    return 2 / (math.pi * ka * (jvp(1, ka) ** 2 + yvp(1, ka) ** 2))


@dataclass(frozen=True)
class CylinderRadiation(RadiationRatio):
    """The radiation ratio of a circular cylinder of the rail's perimeter (module docstring)."""

    name: ClassVar[str] = "cylinder"

    def ratio(self, frequency: np.ndarray, perimeter: float) -> np.ndarray:
        """Return the cylinder's ``sigma`` at ``frequency`` (Hz), radius ``perimeter / (2 pi)``."""
        ka = 2 * np.pi * np.asarray(frequency, dtype=float) / SPEED_OF_SOUND * (
            perimeter / (2 * np.pi))
        return cylinder_radiation_ratio(ka)


RADIATION_MODELS: Mapping[str, type[RadiationRatio]] = MappingProxyType({
    CylinderRadiation.name: CylinderRadiation,
})
"""The rail's radiation-ratio models by the name the noise spec chooses one by (a number
given instead is a :class:`ConstantRadiation`)."""


def baffled_plate_radiation_ratio(k: np.ndarray, length: float, width: float) -> np.ndarray:
    """Return the radiation ratio of a baffled rigid ``length`` x ``width`` plate (module doc).

    Parameters
    ----------
    k : array_like
        Acoustic wavenumbers, rad/m (> 0).
    length, width : float
        The plate's sides, m.
    """
    k = np.atleast_1d(np.asarray(k, dtype=float))
    a, b = float(length), float(width)

    def rule(side: float) -> tuple[np.ndarray, np.ndarray]:
        # 12 points per acoustic wavelength across the side, at least 32: converged to 1e-9
        n = max(32, int(np.ceil(12 * k.max() * side / (2 * np.pi))) + 16)
        x, w = np.polynomial.legendre.leggauss(n)
        return 0.5 * side * (x + 1), 0.5 * side * w

    u, wu = rule(a)
    v, wv = rule(b)
    r = np.hypot(u[:, None], v[None, :])
    weight = ((a - u) * wu)[:, None] * ((b - v) * wv)[None, :]
    integral = np.array([np.sum(weight * np.sin(kk * r) / r) for kk in k])
    return 2 * k * integral / (np.pi * a * b)


@dataclass(frozen=True, kw_only=True)
class BaffledPlateRadiation(RadiationRatio):
    """The radiation ratio of a rigid rectangular plate in a rigid baffle: the sleeper.

    Attributes
    ----------
    length, width : float
        The radiating face's sides, m (default: half a mono-block sleeper's top
        face, 1.25 m by 0.25 m).
    """

    name: ClassVar[str] = "baffled-plate"

    length: float = quantity_field("sleeper_dimension", default=1.25)
    width: float = quantity_field("sleeper_dimension", default=0.25)

    def __post_init__(self) -> None:
        check_fields(self)

    def ratio(self, frequency: np.ndarray, perimeter: float | None = None) -> np.ndarray:
        """Return ``sigma`` at ``frequency`` (Hz); ``perimeter`` is not used (the plate's own)."""
        k = 2 * np.pi * np.asarray(frequency, dtype=float) / SPEED_OF_SOUND
        return baffled_plate_radiation_ratio(k, self.length, self.width).reshape(np.shape(k))


SLEEPER_RADIATION_MODELS: Mapping[str, type[RadiationRatio]] = MappingProxyType({
    BaffledPlateRadiation.name: BaffledPlateRadiation,
})
"""The sleepers' radiation-ratio models by the name the noise spec chooses one by (a
number given instead is a :class:`ConstantRadiation`)."""
