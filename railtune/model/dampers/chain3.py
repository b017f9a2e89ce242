"""The three-mass chain's eigenproblem, forward (closed form) and inverse (stiffnesses).

Forward: the natural frequencies of rail - ka - a - kb - b - kc - c in closed form,
for floats and CasADi symbols (the NLP's frequency constraints).  Inverse: every
set of positive stiffnesses giving three natural frequencies, for
:meth:`~railtune.model.dampers.three_mass.ThreeMassDamper.from_natural_frequencies`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from railtune.core import backend as bk

__all__ = ["chain3_eigenvalues", "chain3_stiffnesses"]


def chain3_eigenvalues(a: Any, b: Any, c: Any, ka: Any, kb: Any, kc: Any) -> tuple[Any, Any, Any]:
    """Return the squared angular frequencies (rad^2/s^2, ascending) of a three-mass chain.

    The chain is rail - ka - a - kb - b - kc - c (masses kg, stiffnesses N/m).
    Its eigenvalues are those of the symmetric tridiagonal ``J = M^-1/2 K M^-1/2``
    with diagonal ``d = ((ka + kb) / a, (kb + kc) / b, kc / c)`` and squared
    off-diagonals ``e = (kb^2 / (a b), kc^2 / (b c))``.  The largest comes from
    the trigonometric solution of the characteristic cubic (Smith, Commun. ACM
    4 (1961) 168): with ``q = tr J / 3``, ``p^2 = (|J - q I|_F^2) / 6`` and
    ``r = det((J - q I) / p) / 2``, ``lambda_3 = q + 2 p cos(acos(r) / 3)``,
    well conditioned unless the two largest nearly coincide.  The other two are
    the roots of ``x^2 - (tr J - lambda_3) x + det J / lambda_3`` with
    ``det J = ka kb kc / (a b c)`` (a chain's stiffness determinant is the
    product of its springs), the smaller one as a quotient so that it does not
    cancel.  Plain arithmetic and :mod:`railtune.core.backend` functions: floats and CasADi
    symbols alike.
    """
    d1, d2, d3 = (ka + kb) / a, (kb + kc) / b, kc / c
    e1, e2 = kb * kb / (a * b), kc * kc / (b * c)
    trace = d1 + d2 + d3
    det = ka * kb * kc / (a * b * c)
    q = trace / 3
    x1, x2, x3 = d1 - q, d2 - q, d3 - q
    p = bk.sqrt((x1 * x1 + x2 * x2 + x3 * x3 + 2 * (e1 + e2)) / 6)
    r = (x1 * x2 * x3 - x1 * e2 - x3 * e1) / (2 * p * p * p)
    top = q + 2 * p * bk.cos(bk.acos(bk.fmin(bk.fmax(r, -1.0), 1.0)) / 3)
    s, prod = trace - top, det / top
    root = bk.sqrt(bk.fmax(s * s - 4 * prod, 0.0))
    return 2 * prod / (s + root), (s + root) / 2, top


def chain3_stiffnesses(a: float, b: float, c: float, lam: tuple[float, float, float]
                        ) -> list[tuple[float, float, float]]:
    """Return every (ka, kb, kc) > 0 (N/m) giving the chain of :func:`chain3_eigenvalues` ``lam``.

    The characteristic polynomial of ``M^-1 K`` has the coefficients
    ``c1 = (ka + kb) / a + (kb + kc) / b + kc / c``,
    ``c2 = (ka kb + ka kc + kb kc) / (a b) + (ka + kb) kc / (a c) + kb kc / (b c)``
    and ``c3 = ka kb kc / (a b c)``, which must equal the elementary symmetric
    functions of ``lam``.  ``c1`` gives kc linearly in ka and kb; ``c2`` and
    ``c3`` are then quadratics in kb whose resultant is a polynomial in ka of
    degree at most six: its real roots, with kb from the common root and kc from
    ``c1``, are polished by Newton's method on the three equations and kept if
    all three stiffnesses are positive and the equations hold to 1e-10.  Solved
    in units of the total mass and the mean eigenvalue, so that every number
    is of order one.
    """
    mass, scale = a + b + c, sum(lam) / 3
    a, b, c = a / mass, b / mass, c / mass
    l1, l2, l3 = (x / scale for x in lam)
    s1, s2, s3 = l1 + l2 + l3, l1 * l2 + l1 * l3 + l2 * l3, l1 * l2 * l3

    def coefficients(k: np.ndarray) -> np.ndarray:
        u, v, w = k
        return np.array([(u + v) / a + (v + w) / b + w / c,
                         (u * v + u * w + v * w) / (a * b) + (u + v) * w / (a * c)
                         + v * w / (b * c),
                         u * v * w / (a * b * c)])

    def jacobian(k: np.ndarray) -> np.ndarray:
        u, v, w = k
        return np.array([
            [1 / a, 1 / a + 1 / b, 1 / b + 1 / c],
            [(v + w) / (a * b) + w / (a * c), (u + w) / (a * b) + w / (a * c) + w / (b * c),
             (u + v) / (a * b) + (u + v) / (a * c) + v / (b * c)],
            [v * w / (a * b * c), u * w / (a * b * c), u * v / (a * b * c)]])

    def add(*terms: np.ndarray) -> np.ndarray:  # polynomials as ascending coefficients
        out = np.zeros(max(t.size for t in terms))
        for t in terms:
            out[:t.size] += t
        return out

    mul, value = np.convolve, np.polynomial.polynomial.polyval
    target = np.array([s1, s2, s3])
    # kc = w0(ka) - beta kb from c1; then c2 = s2 and c3 = s3 are quadratics in kb with
    # coefficients polynomial in ka: A2 kb^2 + A1 kb + A0 and B2 kb^2 + B1 kb + B0
    g = 1 / b + 1 / c
    beta = (1 / a + 1 / b) / g
    w0 = np.array([s1 / g, -1 / (a * g)])
    u = np.array([0.0, 1.0])
    gamma = 1 / (a * b) + 1 / (a * c)
    delta = gamma + 1 / (b * c)
    a2 = np.array([-beta * delta])
    a1 = add(u / (a * b), w0 * delta, -beta * gamma * u)
    a0 = add(mul(w0, u) * gamma, np.array([-s2]))
    b2, b1, b0 = -beta * u, mul(u, w0), np.array([-s3 * a * b * c])
    # B2 (A-quadratic) - A2 (B-quadratic) = lin1 kb - lin0 = 0 at a common root, and the
    # resultant of two quadratics is lin0^2 + lin1 (A1 B0 - A0 B1)
    lin0 = add(mul(a2, b0), -mul(a0, b2))
    lin1 = add(mul(b2, a1), -mul(a2, b1))
    resultant = add(mul(lin0, lin0), mul(lin1, add(mul(a1, b0), -mul(a0, b1))))
    found: list[np.ndarray] = []
    for root in np.polynomial.polynomial.polyroots(np.trim_zeros(resultant, "b")):
        if abs(root.imag) > 1e-6 * max(abs(root), 1e-12) or not 0 < root.real < a * s1:
            continue
        ka = root.real
        den = value(ka, lin1)
        if abs(den) > 1e-12:
            candidates = [value(ka, lin0) / den]
        else:  # kb is a double root of both: take the roots of the c2 quadratic
            candidates = [x.real for x in np.polynomial.polynomial.polyroots(
                [value(ka, a0), value(ka, a1), a2[0]])]
        for kb in candidates:
            k = np.array([ka, kb, value(ka, w0) - beta * kb])
            for _ in range(8):  # quadratic convergence from a root already close
                try:
                    step = np.linalg.solve(jacobian(k), target - coefficients(k))
                except np.linalg.LinAlgError:  # a singular Jacobian: a double root, keep k
                    break
                k = k + step
                if np.all(np.abs(step) <= 1e-13 * np.abs(k)):
                    break
            residual = np.abs(coefficients(k) - target) / target
            if (np.all(k > 0) and np.all(residual < 1e-10)
                    and not any(np.allclose(k, f, rtol=1e-8, atol=0) for f in found)):
                found.append(k)
    out: list[tuple[float, float, float]] = []
    for k in found:
        ka, kb, kc = (float(x) * mass * scale for x in k)
        out.append((ka, kb, kc))
    return out

