"""An independent finite-element model of the truncated track, for cross-checks.

This module shares no formula with railtune: it reads only the raw parameters
of railtune's :class:`~railtune.model.track.Track` (masses, moduli, stiffnesses, loss
factors, positions) and builds its own model of the same structure.

The model
---------
* **Rail.**  Two-node beam elements with a transverse displacement ``w`` and a
  section rotation ``theta`` per node.  Two Timoshenko elements are provided:

  - ``"hierarchical"`` (the default): ``w`` and ``theta`` are interpolated
    independently by the nodal linear functions plus integrated-Legendre
    bubble modes up to degree p (default 3), which are element-internal DOFs
    (kept in the global system, not condensed).  Consistent mass with rotary
    inertia ``rho I``, full Gauss quadrature.  Error O(h^(2p)); for p >= 3 its
    static condensation is exactly the IIE below.
  - ``"iie"``: the 4-DOF *interdependent interpolation element*, whose shape
    functions are the exact static solution (``w`` cubic, ``theta`` quadratic,
    shear strain ``gamma = w' - theta`` constant per element), so its stiffness
    is the exact static stiffness, with the consistent mass of the same shape
    functions.  Because ``gamma`` is constant per element its *dynamic* error
    falls only as O(h^2) (measured: 2.2 % at 16, 0.54 % at 32, 0.13 % at 64
    elements per bay at 2 kHz), which is why it is not the default.

  For Euler-Bernoulli theory the IIE construction with ``EI / (kappa G A) = 0``
  is the cubic Hermite element (``theta = w'``, no shear, no rotary inertia),
  error O(h^4).  The rail loss factor multiplies the whole element stiffness by
  ``1 + i eta`` (E and G are scaled alike, so the shape functions stay real).
* **Supports and dampers.**  Every mass is an extra degree of freedom, every
  spring a complex stiffness ``k (1 + i eta)`` between two degrees of freedom (or
  one and the ground); nothing is condensed into a dynamic stiffness.
* **Infinite rail.**  Beyond each end sleeper a free overhang of rail (one bay
  long by default) is meshed and terminated by the **exact dynamic stiffness of a
  semi-infinite free beam** (option (b) of the brief): the 4x4 first-order
  state-space matrix of the free beam equations is diagonalised, the two waves
  that decay away from the truncated part -- or, if undamped, carry power away
  from it -- are kept, and their end forces per unit end displacement/rotation
  give a 2x2 frequency-dependent boundary stiffness.  The termination is
  therefore reflection-free at every frequency, above the Timoshenko cut-on too.
* **Solve.**  ``(K - omega^2 M + D_left + D_right) u = f`` is assembled in
  scipy.sparse and solved by a sparse direct solve (SuperLU) per frequency.

Sign convention: ``e^{i omega t}``; force and displacement positive in the same
(downward) direction; ``theta`` is positive with ``w'`` (``theta = w'`` for
Euler-Bernoulli).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = [
    "Chain",
    "FETrack",
    "RailBeam",
    "beam_element",
    "damper_chains",
    "semi_infinite_stiffness",
]


@dataclass(frozen=True)
class RailBeam:
    """Cross-section properties of the rail as the FE model uses them.

    Attributes
    ----------
    mass_per_length : float
        m, kg/m.
    youngs_modulus : float
        E, Pa.
    shear_modulus : float
        G, Pa.
    shear_coefficient : float
        kappa.
    second_moment_of_area : float
        I, m^4.
    area : float
        A, m^2 (rho = m / A).
    loss_factor : float
        eta: E and G become E (1 + i eta), G (1 + i eta).
    timoshenko : bool
        True for Timoshenko theory, False for Euler-Bernoulli (no shear
        deformation, no rotary inertia).
    """

    mass_per_length: float
    youngs_modulus: float
    shear_modulus: float
    shear_coefficient: float
    second_moment_of_area: float
    area: float
    loss_factor: float = 0.0
    timoshenko: bool = True

    @property
    def ei(self) -> float:
        """Real bending stiffness E I, N m^2."""
        return self.youngs_modulus * self.second_moment_of_area

    @property
    def kga(self) -> float:
        """Real shear stiffness kappa G A, N (infinite for Euler-Bernoulli)."""
        if not self.timoshenko:
            return math.inf
        return self.shear_coefficient * self.shear_modulus * self.area

    @property
    def rho_i(self) -> float:
        """Rotary inertia per length rho I = m I / A, kg m (0 for Euler-Bernoulli)."""
        if not self.timoshenko:
            return 0.0
        return self.mass_per_length * self.second_moment_of_area / self.area

    @property
    def damping(self) -> complex:
        """The factor 1 + i eta applied to E and G."""
        return 1.0 + 1j * self.loss_factor


@dataclass(frozen=True)
class Chain:
    """A chain of springs and masses hanging from one rail node.

    Attributes
    ----------
    links : tuple of (float, float, float)
        ``(stiffness, loss_factor, mass)`` from the rail outwards: the first
        spring joins the rail to the first mass, the next spring joins that mass
        to the next one, and so on.
    ground : tuple of (float, float) or None
        ``(stiffness, loss_factor)`` of a spring from the last mass to the
        ground, or None if the last mass is free.
    """

    links: tuple[tuple[float, float, float], ...]
    ground: tuple[float, float] | None = None


def damper_chains(damper: object) -> tuple[Chain, ...]:
    """Return the chains of springs and masses that model a railtune damper.

    Only the damper's raw parameters (masses, stiffnesses, loss factors and
    the mounting) are read; which end of a chain hangs on the rail is spelled
    out here, independently of railtune's own layout:

    * one-mass: rail - k1 - m1;
    * two-mass: rail - k1 - m1 - k2 - m2 (``m1-on-rail``) or rail - k2 - m2 -
      k1 - m1 (``m2-on-rail``);
    * three-mass: rail - k1 - m1 - k2 - m2 - k3 - m3 (``m1-on-rail``) or rail -
      k3 - m3 - k2 - m2 - k1 - m1 (``m3-on-rail``);
    * parallel: one chain rail - k_i - m_i per absorber, all at the same node.
    """
    from railtune.model.dampers import (
        Mounting,
        OneMassDamper,
        ParallelDamper,
        ThreeMassDamper,
        TwoMassDamper,
    )

    values = damper.values()

    def link(i: int) -> tuple[float, float, float]:
        return (values[f"k{i}"], values[f"eta{i}"], values[f"m{i}"])

    if isinstance(damper, OneMassDamper):
        return (Chain(links=(link(1),)),)
    if isinstance(damper, TwoMassDamper):
        order = {Mounting.M1_ON_RAIL: (1, 2), Mounting.M2_ON_RAIL: (2, 1)}[damper.mounting]
        return (Chain(links=tuple(link(i) for i in order)),)
    if isinstance(damper, ThreeMassDamper):
        order = {Mounting.M1_ON_RAIL: (1, 2, 3), Mounting.M3_ON_RAIL: (3, 2, 1)}[damper.mounting]
        return (Chain(links=tuple(link(i) for i in order)),)
    if isinstance(damper, ParallelDamper):
        return tuple(Chain(links=((k, eta, m),)) for m, k, eta in zip(
            damper.masses, damper.stiffnesses, damper.loss_factors, strict=True))
    raise TypeError(f"no FE model for damper {damper!r}")


def beam_element(
    length: float, beam: RailBeam, element: str = "hierarchical", degree: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """Return the real stiffness and mass matrices of one rail element.

    Parameters
    ----------
    length : float
        Element length L, m.
    beam : RailBeam
        Rail properties.
    element : {"hierarchical", "iie"}
        Timoshenko element type (ignored for Euler-Bernoulli, which always uses
        the cubic Hermite element): ``"iie"`` is the 4-DOF interdependent
        interpolation element, ``"hierarchical"`` the element of polynomial
        ``degree`` with internal bubble modes; see Notes.
    degree : int
        Polynomial degree p >= 2 of the hierarchical element.

    Returns
    -------
    stiffness, mass : ndarray of float, shape (4 + n_internal, 4 + n_internal)
        The first four degrees of freedom are the nodal ``(w_1, theta_1, w_2,
        theta_2)``; the rest (hierarchical element only) are the element's
        internal modes.  The stiffness is the undamped one: multiply it by
        ``beam.damping`` for the rail loss factor.

    Notes
    -----
    The interdependent interpolation element (IIE) has the exact static
    stiffness of a Timoshenko beam, but its shear strain is constant per
    element, so in dynamics its error falls only as O(h^2).  The hierarchical
    element interpolates ``w`` and ``theta`` independently by the nodal linear
    functions plus the integrated-Legendre bubbles of degree 2..p; its
    eigenvalue error falls as O(h^(2p)), and for p >= 3 the statically condensed
    element reproduces the IIE stiffness exactly (the static solution is in its
    space).
    """
    if not beam.timoshenko or element == "iie":
        return _interdependent_element(length, beam)
    if element != "hierarchical":
        raise ValueError(f"element must be 'hierarchical' or 'iie', got {element!r}")
    return _hierarchical_element(length, beam, degree)


def _interdependent_element(length: float, beam: RailBeam) -> tuple[np.ndarray, np.ndarray]:
    """Return K and M (4 x 4) of the IIE, or of the Hermite cubic for Euler-Bernoulli.

    With ``xi = x / L``, ``w = a0 + a1 xi + a2 xi^2 + a3 xi^3``.  Static
    equilibrium without load, ``(kGA gamma)' = 0`` and ``EI theta'' + kGA gamma =
    0`` with ``gamma = w' - theta``, gives ``gamma = -6 r a3 / L^3`` and
    ``theta = w' + 6 r a3 / L^3`` with ``r = EI / kGA`` (``r = 0``, ``theta = w'``
    for Euler-Bernoulli: the Hermite cubic).  The nodal values fix ``a``; then
    ``K = int EI theta'^2 + kGA gamma^2 dx`` and ``M = int m w^2 + rho I theta^2
    dx`` (as quadratic forms), by 4-point Gauss quadrature (exact).
    """
    ell = float(length)
    ei = beam.ei
    r = 0.0 if not beam.timoshenko else ei / beam.kga
    shear = 6.0 * r / ell**3  # theta - w' per unit a3

    def rows(xi: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        w = np.array([1.0, xi, xi**2, xi**3])
        dw = np.array([0.0, 1.0, 2 * xi, 3 * xi**2]) / ell
        theta = dw + np.array([0.0, 0.0, 0.0, shear])
        dtheta = np.array([0.0, 0.0, 2.0, 6 * xi]) / ell**2
        return w, dw, theta, dtheta

    w0, _, t0, _ = rows(0.0)
    w1, _, t1, _ = rows(1.0)
    to_coefficients = np.linalg.inv(np.stack([w0, t0, w1, t1]))
    stiffness = np.zeros((4, 4))
    mass = np.zeros((4, 4))
    xis, weights = np.polynomial.legendre.leggauss(4)
    for s, weight in zip(xis, weights, strict=True):
        w, dw, theta, dtheta = (row @ to_coefficients for row in rows(0.5 * (s + 1.0)))
        dx = 0.5 * weight * ell
        stiffness += dx * ei * np.outer(dtheta, dtheta)
        mass += dx * beam.mass_per_length * np.outer(w, w)
        if beam.timoshenko:
            gamma = dw - theta
            stiffness += dx * beam.kga * np.outer(gamma, gamma)
            mass += dx * beam.rho_i * np.outer(theta, theta)
    return stiffness, mass


def _hierarchical_element(
    length: float, beam: RailBeam, degree: int
) -> tuple[np.ndarray, np.ndarray]:
    """Return K and M of the hierarchical Timoshenko element of ``degree`` p.

    On ``s = 2 x / L - 1`` in [-1, 1], ``w`` and ``theta`` are each the nodal
    linear functions ``(1 -/+ s) / 2`` plus the bubbles ``phi_j = (P_j - P_{j-2})
    / sqrt(2 (2 j - 1))``, j = 2..p (``P_j`` Legendre; ``phi_j' = sqrt((2 j - 1)
    / 2) P_{j-1}``).  DOFs: ``(w_1, theta_1, w_2, theta_2, b_2..b_p, c_2..c_p)``
    with ``b`` the bubble amplitudes of ``w`` and ``c`` those of ``theta``.
    ``K = int EI theta'^2 + kGA (w' - theta)^2 dx``, ``M = int m w^2 + rho I
    theta^2 dx``, by (p + 2)-point Gauss quadrature (exact for degree 2p).
    """
    if int(degree) < 2:
        raise ValueError(f"degree must be >= 2, got {degree!r}")
    p = int(degree)
    ell = float(length)
    legendre = np.polynomial.legendre
    nb = p - 1
    n = 4 + 2 * nb
    stiffness = np.zeros((n, n))
    mass = np.zeros((n, n))
    points, weights = legendre.leggauss(p + 2)
    unit = np.eye(p + 1)
    for s, weight in zip(points, weights, strict=True):
        phi = [
            (legendre.legval(s, unit[j]) - legendre.legval(s, unit[j - 2]))
            / np.sqrt(2.0 * (2 * j - 1))
            for j in range(2, p + 1)
        ]
        dphi = [
            np.sqrt((2 * j - 1) / 2.0) * legendre.legval(s, unit[j - 1]) * 2.0 / ell
            for j in range(2, p + 1)
        ]
        w = np.zeros(n)
        dw = np.zeros(n)
        theta = np.zeros(n)
        dtheta = np.zeros(n)
        w[[0, 2]] = (1 - s) / 2, (1 + s) / 2
        theta[[1, 3]] = (1 - s) / 2, (1 + s) / 2
        dw[[0, 2]] = -1 / ell, 1 / ell
        dtheta[[1, 3]] = -1 / ell, 1 / ell
        w[4 : 4 + nb] = phi
        dw[4 : 4 + nb] = dphi
        theta[4 + nb :] = phi
        dtheta[4 + nb :] = dphi
        gamma = dw - theta
        dx = 0.5 * weight * ell
        stiffness += dx * (beam.ei * np.outer(dtheta, dtheta) + beam.kga * np.outer(gamma, gamma))
        mass += dx * (beam.mass_per_length * np.outer(w, w) + beam.rho_i * np.outer(theta, theta))
    return stiffness, mass


def _state_matrix(omega: np.ndarray, beam: RailBeam) -> tuple[np.ndarray, np.ndarray]:
    """Return the free beam's state matrix A (y' = A y) and end-force map G.

    The state is ``y = (w, theta, w', theta')`` for Timoshenko theory and
    ``y = (w, w', w'', w''')`` for Euler-Bernoulli.  ``G y`` (2 x 4) are the
    generalised forces, conjugate to ``(w, theta)``, that must be applied at the
    *left* end of a beam segment to hold it in the state ``y``:
    ``(-kGA (w' - theta), -EI theta')`` and ``(EI w''', -EI w'')`` respectively.
    """
    w2 = np.asarray(omega, dtype=float) ** 2
    n = w2.size
    ei = beam.ei * beam.damping
    a = np.zeros((n, 4, 4), dtype=complex)
    g = np.zeros((n, 2, 4), dtype=complex)
    if beam.timoshenko:
        kga = beam.kga * beam.damping
        a[:, 0, 2] = 1.0
        a[:, 1, 3] = 1.0
        a[:, 2, 0] = -w2 * beam.mass_per_length / kga  # w'' = theta' - w^2 m w / kGA
        a[:, 2, 3] = 1.0
        # EI theta'' = -kGA (w' - theta) - w^2 rho I theta
        a[:, 3, 1] = (kga - w2 * beam.rho_i) / ei
        a[:, 3, 2] = -kga / ei
        g[:, 0, 1] = kga
        g[:, 0, 2] = -kga
        g[:, 1, 3] = -ei
    else:
        a[:, 0, 1] = 1.0
        a[:, 1, 2] = 1.0
        a[:, 2, 3] = 1.0
        a[:, 3, 0] = w2 * beam.mass_per_length / ei  # EI w'''' = w^2 m w
        g[:, 0, 3] = ei
        g[:, 1, 2] = -ei
    return a, g


def semi_infinite_stiffness(
    omega: np.ndarray, beam: RailBeam, side: str, *, tol: float = 1e-9
) -> np.ndarray:
    """Return the exact 2x2 dynamic stiffness of a semi-infinite free beam.

    Parameters
    ----------
    omega : array_like
        Angular frequencies, rad/s (> 0), shape (n,).
    beam : RailBeam
        Rail properties.
    side : {"right", "left"}
        ``"right"``: the beam occupies ``[x_e, inf)`` beyond an end node at
        ``x_e``; ``"left"``: it occupies ``(-inf, x_e]``.
    tol : float
        Relative size of ``Re(lambda)`` below which a wave counts as undamped
        and is classified by its power flow instead.

    Returns
    -------
    ndarray of complex, shape (n, 2, 2)
        ``D`` such that the forces the semi-infinite beam needs at its end,
        conjugate to ``(w, theta)``, are ``D @ (w, theta)``; add it to the end
        node's 2x2 block of the truncated model.

    Notes
    -----
    The free waves are ``y = y_j exp(lambda_j (x - x_e))`` for the eigenpairs
    ``(lambda_j, y_j)`` of the state matrix.  For ``"right"`` the two kept waves
    have ``Re lambda < 0`` (they decay into the beam, i.e. ``Im k < 0`` for
    ``exp(-i k x)``); an undamped propagating wave is kept if its time-averaged
    power flow ``P = 1/2 Re(F . conj(i omega u))`` through the section is
    positive, i.e. out of the truncated part (the radiation condition).  With
    ``Y`` the 4 x 2 matrix of the kept eigenvectors and ``Y_u`` its top (w,
    theta) half, ``D = +/- G Y Y_u^{-1}`` (``+`` for the right side, whose end is
    a left end).
    """
    if side not in ("right", "left"):
        raise ValueError(f"side must be 'right' or 'left', got {side!r}")
    omega = np.atleast_1d(np.asarray(omega, dtype=float))
    a, g = _state_matrix(omega, beam)
    lam, vec = np.linalg.eig(a)  # (n, 4), (n, 4, 4)
    u = vec[:, 0:2, :]  # (w, theta); for Euler-Bernoulli (w, w') with theta = w'
    forces = np.einsum("nij,njk->nik", g, vec)  # (n, 2, 4): forces at a left end
    power = 0.5 * np.real(np.sum(forces * np.conj(1j * omega[:, None, None] * u), axis=1))
    scale = np.abs(lam)
    undamped = np.abs(lam.real) <= tol * scale
    if side == "right":
        keep = (lam.real < -tol * scale) | (undamped & (power > 0))
        sign = 1.0
    else:
        keep = (lam.real > tol * scale) | (undamped & (power < 0))
        sign = -1.0
    if not np.all(keep.sum(axis=1) == 2):
        bad = np.flatnonzero(keep.sum(axis=1) != 2)
        raise RuntimeError(
            f"could not classify the waves at omega = {omega[bad]} rad/s (eigenvalues {lam[bad]})"
        )
    out = np.empty((omega.size, 2, 2), dtype=complex)
    for i in range(omega.size):
        y = vec[i][:, keep[i]]
        out[i] = sign * (g[i] @ y) @ np.linalg.inv(y[0:2])
    return out


def _merge(points: Sequence[float], tol: float) -> np.ndarray:
    """Return the sorted points with near-duplicates (within ``tol``) merged."""
    pts = np.sort(np.asarray(points, dtype=float))
    keep = [pts[0]]
    for p in pts[1:]:
        if p - keep[-1] > tol:
            keep.append(p)
    return np.array(keep)


@dataclass(frozen=True)
class FETrack:
    """Finite-element model of a rail with attached chains and absorbing ends.

    Attributes
    ----------
    beam : RailBeam
        Rail properties.
    attachments : tuple of (float, Chain)
        Position (m) and chain of every support and damper.
    x_min, x_max : float
        Ends of the meshed rail, m; beyond them the rail is semi-infinite and
        free (exact dynamic stiffness).
    element_length : float
        Target element length, m; every interval between required nodes is cut
        into ``ceil(interval / element_length)`` equal elements.
    element : {"hierarchical", "iie"}
        Timoshenko element type, see :func:`beam_element` (Euler-Bernoulli rails
        always use the cubic Hermite element).
    degree : int
        Polynomial degree of the hierarchical element.
    """

    beam: RailBeam
    attachments: tuple[tuple[float, Chain], ...]
    x_min: float
    x_max: float
    element_length: float
    element: str = "hierarchical"
    degree: int = 3

    @classmethod
    def from_track(
        cls,
        track: object,
        *,
        elements_per_bay: int = 8,
        overhang: float | None = None,
        element: str = "hierarchical",
        degree: int = 3,
    ) -> FETrack:
        """Build the FE model of a railtune :class:`~railtune.model.track.Track`.

        Only raw parameters are read from ``track``: railtune's dynamic
        stiffness formulas for supports and dampers are not used.

        Parameters
        ----------
        track : railtune.model.track.Track
            The track.
        elements_per_bay : int
            Elements per sleeper bay (use an even number so the mid-bay damper
            nodes fall on the regular mesh).
        overhang : float or None
            Length of free rail meshed beyond each end sleeper before the
            absorbing end, m; default one bay.
        element, degree
            The Timoshenko element, see :func:`beam_element`.
        """
        from railtune.model.rail import BeamTheory

        rail = track.rail
        beam = RailBeam(
            mass_per_length=rail.mass_per_length,
            youngs_modulus=rail.youngs_modulus,
            shear_modulus=rail.shear_modulus,
            shear_coefficient=rail.shear_coefficient,
            second_moment_of_area=rail.second_moment_of_area,
            area=rail.area,
            loss_factor=rail.loss_factor,
            timoshenko=rail.theory is BeamTheory.TIMOSHENKO,
        )
        s = track.support
        d = float(track.spacing)
        n = int(track.sleepers)
        sleeper = Chain(
            links=((s.pad_stiffness, s.pad_loss_factor, s.sleeper_mass),),
            ground=(s.ballast_stiffness, s.ballast_loss_factor),
        )
        attachments = [(i * d, sleeper) for i in range(n)]
        if track.damper is not None:
            chains = damper_chains(track.damper)
            attachments += [((i + 0.5) * d, chain) for i in range(n - 1) for chain in chains]
        over = d if overhang is None else float(overhang)
        return cls(
            beam=beam,
            attachments=tuple(attachments),
            x_min=-over,
            x_max=(n - 1) * d + over,
            element_length=d / elements_per_bay,
            element=element,
            degree=degree,
        )

    def mesh(self, extra: Sequence[float] = ()) -> np.ndarray:
        """Return the node positions, m, with nodes at every attachment and ``extra``."""
        span = self.x_max - self.x_min
        tol = 1e-9 * span
        required = [self.x_min, self.x_max, *(x for x, _ in self.attachments), *extra]
        if min(required) < self.x_min - tol or max(required) > self.x_max + tol:
            raise ValueError("a required node lies outside the meshed rail")
        breaks = _merge(required, tol)
        nodes = [breaks[:1]]
        for a, b in itertools.pairwise(breaks):
            n = max(1, math.ceil((b - a) / self.element_length - 1e-6))
            nodes.append(np.linspace(a, b, n + 1)[1:])
        return np.concatenate(nodes)

    def _assemble(self, nodes: np.ndarray
                  ) -> tuple[sp.csc_matrix, sp.csc_matrix, int, list[int]]:
        """Return the complex stiffness K, the mass M, the number of DOFs and the masses' DOFs.

        Rail node ``j`` has DOFs ``2 j`` (w) and ``2 j + 1`` (theta); the elements'
        internal DOFs (hierarchical element) and then the chain masses follow
        after all rail node DOFs.  The last item is the DOF of each attachment's
        first mass (the one hanging on the rail: a support's sleeper), in order.
        """
        rows: list[int] = []
        cols: list[int] = []
        kval: list[complex] = []
        mval: list[float] = []

        def add(i: int, j: int, k: complex, m: float) -> None:
            rows.append(i)
            cols.append(j)
            kval.append(k)
            mval.append(m)

        damping = self.beam.damping
        lengths = np.diff(nodes)
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        n_dof = 2 * nodes.size
        for e, ell in enumerate(lengths):
            key = round(float(ell), 12)
            if key not in cache:
                cache[key] = beam_element(float(ell), self.beam, self.element, self.degree)
            ke, me = cache[key]
            n_internal = ke.shape[0] - 4
            dofs = [2 * e, 2 * e + 1, 2 * e + 2, 2 * e + 3, *range(n_dof, n_dof + n_internal)]
            n_dof += n_internal
            for a, da in enumerate(dofs):
                for b, db in enumerate(dofs):
                    add(da, db, ke[a, b] * damping, me[a, b])

        def spring(i: int, j: int | None, k: complex) -> None:
            add(i, i, k, 0.0)
            if j is not None:
                add(j, j, k, 0.0)
                add(i, j, -k, 0.0)
                add(j, i, -k, 0.0)

        tol = 1e-9 * (self.x_max - self.x_min)
        first_masses = []
        for x, chain in self.attachments:
            node = int(np.argmin(np.abs(nodes - x)))
            if abs(nodes[node] - x) > tol:
                raise RuntimeError(f"no node at attachment x = {x} m")
            upper = 2 * node
            first_masses.append(n_dof)
            for stiffness, loss, mass in chain.links:
                dof = n_dof
                n_dof += 1
                spring(upper, dof, stiffness * (1 + 1j * loss))
                add(dof, dof, 0.0, mass)
                upper = dof
            if chain.ground is not None:
                spring(upper, None, chain.ground[0] * (1 + 1j * chain.ground[1]))
        shape = (n_dof, n_dof)
        k = sp.csc_matrix((np.array(kval, dtype=complex), (rows, cols)), shape=shape)
        m = sp.csc_matrix((np.array(mval, dtype=float), (rows, cols)), shape=shape)
        return k, m, n_dof, first_masses

    def receptance(
        self,
        frequency: np.ndarray,
        force_x: float,
        response_x: np.ndarray | float,
    ) -> np.ndarray:
        """Return the receptance, m/N, shape (n_frequency, n_response).

        Parameters
        ----------
        frequency : array_like
            Frequencies, Hz (> 0).
        force_x : float
            Position of the unit force on the rail, m.
        response_x : float or array_like
            Positions of the rail displacements wanted, m.
        """
        return self._solve(frequency, force_x, response_x)[0]

    def first_mass_displacements(self, frequency: np.ndarray, force_x: float) -> np.ndarray:
        """Return each attachment's first mass's displacement per unit force, m/N.

        Shape (n_frequency, n_attachment), in the order of :attr:`attachments`: for
        a support, its sleeper mass, moved through its own pad and ballast DOFs.
        """
        return self._solve(frequency, force_x, [force_x])[1]

    def _solve(self, frequency: np.ndarray, force_x: float, response_x: np.ndarray | float
               ) -> tuple[np.ndarray, np.ndarray]:
        frequency = np.atleast_1d(np.asarray(frequency, dtype=float))
        response = np.atleast_1d(np.asarray(response_x, dtype=float))
        nodes = self.mesh([force_x, *response])
        k, m, n_dof, first_masses = self._assemble(nodes)
        force_node = int(np.argmin(np.abs(nodes - force_x)))
        resp_nodes = np.array([int(np.argmin(np.abs(nodes - x))) for x in response])
        omega = 2 * np.pi * frequency
        d_left = semi_infinite_stiffness(omega, self.beam, "left")
        d_right = semi_infinite_stiffness(omega, self.beam, "right")
        last = nodes.size - 1
        bdofs = np.array([0, 1, 2 * last, 2 * last + 1])
        brow = np.repeat(bdofs.reshape(2, 2), 2, axis=1).reshape(-1)
        bcol = np.tile(bdofs.reshape(2, 2), (1, 2)).reshape(-1)
        rhs = np.zeros(n_dof, dtype=complex)
        rhs[2 * force_node] = 1.0
        out = np.empty((frequency.size, response.size), dtype=complex)
        masses = np.empty((frequency.size, len(first_masses)), dtype=complex)
        for i, w in enumerate(omega):
            vals = np.concatenate([d_left[i].reshape(-1), d_right[i].reshape(-1)])
            boundary = sp.csc_matrix((vals, (brow, bcol)), shape=k.shape)
            system = (k - (w * w) * m + boundary).tocsc()
            u = spla.spsolve(system, rhs)
            out[i] = u[2 * resp_nodes]
            masses[i] = u[first_masses]
        return out, masses
