"""Expected optima of the shipped tuning problems (``problems/tuning/*.toml``), one row each.

``tests/test_catalogue.py`` runs the convex relaxation, the NLP (callback and symbolic
evaluators) and ``railtune.solve`` against every row; ``python -m benchmarks.catalogue``
recomputes the rows (and prints new ones with ``--rows``) and says how far today's optima
are from them.

A row holds the status ``railtune.solve`` returns, the best known objective value (in the
objective's units, as ``SolveResult.objective.value``: the decay rate is maximised, every
other kind minimised) and the tuned damper's free parameters in SI units (kg, N/m, loss
factors dimensionless).  Tolerances, per row:

- ``value_rtol``: relative on the value (for a level in dB, relative on the dB figure:
  1e-6 of -172 dB is 1.7e-4 dB);
- ``log_tol``: on ``|ln(p / p_row)|`` of each mass and stiffness;
- ``eta_atol``: absolute on each loss factor.

The defaults (1e-6, 1e-4, 1e-4) hold where nothing else is said: the IPOPT runs that reach a
row (from the relaxation, the midpoint, other starts, with either evaluator) agree with it
to about 1e-10 on the value and 1e-7 on the parameters here, so the defaults leave orders of
magnitude for other machines and library versions and still catch an optimum that moves.
A row that needs more says why in its ``notes``.

A multimodal problem's row may list ``local_optima``: other local optima, each checked
(converged, KKT) on some machine, that IPOPT is known to end in from the same start.
Which one it ends in can depend on the last bits of the BLAS (on tune-two-mass-six-free
an Intel Xeon reached the best from the relaxation start, an AMD EPYC two local optima
0.06 % and 0.07 % above it).  The tests of IPOPT from the relaxation's damper alone accept
the best or a listed local optimum, each to the row's tolerances; ``railtune.solve``, which
polishes several distinct starts (``[solver] basins``), must reach the best.

"Best known" is checked by methods that owe nothing to the relaxation start, all run by
``python -m benchmarks.catalogue`` on the numpy engine's value: ``railtune.solve`` with
``start = "multistart"`` (six IPOPT runs: the relaxation, the midpoint and four
Latin-hypercube points; it counts only when another start than the relaxation wins), IPOPT
from the midpoint, scipy's ``differential_evolution`` (defaults, seed 0, polish) and IPOPT
from DE's design.  The comment above each row gives where its value came from, the second
method (the best of those) with its value, and the other methods' gaps.  A gap is the
shortfall from the row (:func:`shortfall`): in band energy for levels, relative otherwise;
negative is better than the row.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, replace
from types import MappingProxyType

__all__ = ["OPTIMA", "LocalOptimum", "Optimum", "is_level", "shortfall"]


def is_level(units: str) -> bool:
    """Return True for a level in dB (band level, sound power), not a decay rate in dB/m."""
    return units.startswith("dB") and not units.startswith("dB/")


def shortfall(units: str, maximise: bool, value: float, best: float) -> float:
    """Return how far ``value`` falls short of ``best`` (negative: better than ``best``).

    For a level in dB the shortfall in energy, ``10^(delta/10) - 1``; otherwise relative,
    ``(value - best) / |best|``, with the sign turned for a maximised objective.
    """
    delta = best - value if maximise else value - best
    if is_level(units):
        return 10 ** (delta / 10) - 1
    return delta / abs(best)


@dataclass(frozen=True, kw_only=True)
class LocalOptimum:
    """A local optimum of a row's problem other than the best known: its value and design."""

    value: float
    damper: Mapping[str, float]

    def __post_init__(self) -> None:
        object.__setattr__(self, "damper", MappingProxyType(dict(self.damper)))


@dataclass(frozen=True, kw_only=True)
class Optimum:
    """The best known optimum of one shipped tuning problem.

    Attributes
    ----------
    problem : str
        Problem name (the file ``problems/tuning/<problem>.toml``).
    status : str
        ``SolveResult.status.value`` of ``railtune.solve``.
    value : float
        Best known objective value, in ``units``.
    units : str
        The objective's units.
    damper : mapping of str to float
        The tuned damper's free parameters, SI units.
    value_rtol : float
        Relative tolerance on ``value``.
    log_tol : float
        Tolerance on ``|ln(p / p_row)|`` for masses and stiffnesses.
    eta_atol : float
        Absolute tolerance on loss factors.
    notes : str
        Why a tolerance is looser than the default (shown when the row fails).
    local_optima : tuple of LocalOptimum
        Other local optima IPOPT is known to end in (see the module docstring).
    """

    problem: str
    status: str
    value: float
    units: str
    damper: Mapping[str, float]
    value_rtol: float = 1e-6
    log_tol: float = 1e-4
    eta_atol: float = 1e-4
    notes: str = field(default="", compare=False)
    local_optima: tuple[LocalOptimum, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "damper", MappingProxyType(dict(self.damper)))

    def basins(self) -> tuple[Optimum, ...]:
        """Return the row itself, then a row for each local optimum (same tolerances)."""
        return (self, *(replace(self, value=o.value, damper=o.damper, local_optima=())
                        for o in self.local_optima))

    def misses(self, variables, value: float, damper, *, local: bool = True) -> list[str]:
        """Return why ``value`` and ``damper`` match neither the best nor a local optimum.

        Empty when they match the best known, or (with ``local``) a listed local optimum,
        to the tolerances.
        """
        out: list[str] = []
        for i, basin in enumerate(self.basins() if local else (self,)):
            name = "best known" if i == 0 else f"local optimum {i}"
            if basin.value_error(value) > basin.value_rtol:
                out.append(f"{name}: {value!r} {self.units}, catalogued {basin.value!r} "
                           f"(relative error {basin.value_error(value):.2e} > "
                           f"{basin.value_rtol:g})")
                continue
            parameters = basin.parameter_misses(variables, damper)
            if not parameters:
                return []
            out.append(f"{name}: " + "; ".join(parameters))
        return out

    def value_error(self, value: float) -> float:
        """Return ``|value - self.value| / |self.value|``."""
        return abs(value - self.value) / abs(self.value)

    def parameter_misses(self, variables, damper) -> list[str]:
        """Return each free parameter of ``damper`` outside its tolerance (empty: all within).

        ``variables`` are the spec's design variables: a log-scaled one (mass,
        stiffness) is compared by ``|ln(p / p_row)|`` against :attr:`log_tol`, a
        linear one (loss factor) by its difference against :attr:`eta_atol`.
        """
        names = [v.name for v in variables]
        if sorted(names) != sorted(self.damper):
            return [f"free parameters {sorted(names)} != catalogued {sorted(self.damper)}"]
        out = []
        for v in variables:
            got, want = float(damper.values()[v.name]), self.damper[v.name]
            error, tol = ((abs(math.log(got / want)), self.log_tol) if v.log
                          else (abs(got - want), self.eta_atol))
            if not error <= tol:
                out.append(f"{v.name} = {got:.10g}, catalogued {want:.10g} "
                           f"({'|ln ratio|' if v.log else '|difference|'} {error:.2e} > {tol:g})")
        return out


OPTIMA: tuple[Optimum, ...] = (
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): 1.126696907e-08 (gap -5.9e-16). Other gaps: IPOPT from the midpoint -2.9e-16; DE +
    # polish (seed 0) +6.8e-05; IPOPT from DE's design +0.0e+00.
    Optimum(problem="tune-d544-peak", status="optimal",
            value=1.12669690657e-08, units="m/N",
            damper={"k1": 3.227078452e+06, "k2": 4.290028764e+06}),
    # Value: railtune.solve (relaxation start). Second method, IPOPT from DE's design:
    # 2.990966806e-09 (gap +1.4e-16). Other gaps: multistart (6 starts, won by relaxation) +0.0e+00;
    # IPOPT from the midpoint +1.0e-03; DE + polish (seed 0) +2.8e-05.
    Optimum(problem="tune-d595-band-average", status="optimal",
            value=2.99096680579e-09, units="m/N",
            damper={"k1": 4.436059771e+07, "k2": 3e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # midpoint): -171.9717374 (gap -6.6e-15). Other gaps: IPOPT from the midpoint -6.6e-15; DE +
    # polish (seed 0) +6.4e-15; IPOPT from DE's design -6.6e-15.
    Optimum(problem="tune-d595-band-level", status="optimal",
            value=-171.97173737, units="dB re 1 m/N",
            damper={"k1": 3e+08, "k2": 1.231168188e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): 3.999285192 (gap -2.2e-16). Other gaps: IPOPT from the midpoint +1.1e-16; DE +
    # polish (seed 0) +4.6e-15; IPOPT from DE's design +0.0e+00.
    Optimum(problem="tune-d595-decay-rate", status="optimal",
            value=3.99928519197, units="dB/m",
            damper={"k1": 3e+08, "k2": 7.299831099e+07}),
    # Value: railtune.solve (relaxation start). Second method, IPOPT from the midpoint: -171.9717374
    # (gap +6.4e-15). Other gaps: multistart (6 starts, won by relaxation) +0.0e+00; DE + polish
    # (seed 0) +6.4e-15; IPOPT from DE's design +6.4e-15.
    Optimum(problem="tune-d595-infinite-band-level", status="optimal",
            value=-171.97173737, units="dB re 1 m/N",
            damper={"k1": 3e+08, "k2": 1.23116819e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): 107.6147679 (gap -3.2e-15). Other gaps: IPOPT from the midpoint +4.4e-01; DE +
    # polish (seed 0) +0.0e+00; IPOPT from DE's design +0.0e+00.
    Optimum(problem="tune-d595-noise", status="optimal",
            value=107.61476792, units="dB(A) re 1 pW",
            damper={"k1": 3e+08, "k2": 2.121163313e+08}),
    # Value: railtune.solve (relaxation start). Second method, IPOPT from DE's design:
    # 109.7575794 (gap -1.7e-11). Other gaps: multistart -1.7e-11 (6 starts, won by relaxation);
    # IPOPT from the midpoint +2.7e-01; DE + polish (seed 0) -1.7e-11.
    Optimum(problem="tune-d595-noise-total", status="optimal",
            value=109.757579415, units="dB(A) re 1 pW",
            damper={"k1": 3e+08, "k2": 2.119014494e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): 1.204832279e-08 (gap -4.1e-16). Other gaps: IPOPT from the midpoint -1.4e-16; DE +
    # polish (seed 0) +1.9e-04; IPOPT from DE's design +0.0e+00.
    Optimum(problem="tune-d595-peak", status="optimal",
            value=1.20483227875e-08, units="m/N",
            damper={"k1": 3.242416551e+06, "k2": 4.29002898e+06}),
    # Value: railtune.solve (relaxation start). Second method, IPOPT from DE's design: -171.9717374
    # (gap -2.0e-14). Other gaps: multistart (6 starts, won by midpoint) -6.6e-15; IPOPT from the
    # midpoint -6.6e-15; DE + polish (seed 0) +6.6e-14.
    Optimum(problem="tune-fig5-above-ppr", status="optimal",
            value=-171.97173737, units="dB re 1 m/N",
            damper={"k1": 3e+08, "k2": 1.231168188e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-4): 2.962807365e-09 (gap -1.4e-16). Other gaps: IPOPT from the midpoint +0.0e+00; DE +
    # polish (seed 0) +5.9e-04; IPOPT from DE's design +1.4e-16.
    Optimum(problem="tune-loss-factors", status="optimal",
            value=2.96280736511e-09, units="m/N",
            damper={"k1": 5.682110334e+07, "k2": 2.241010082e+07, "eta1": 0.05,
                    "eta2": 0.9774591093}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): -171.875086 (gap -6.6e-15). Other gaps: IPOPT from the midpoint +1.0e-02; DE +
    # polish (seed 0) +4.1e-02; IPOPT from DE's design +8.9e-04.
    Optimum(problem="tune-mass-budget", status="optimal",
            value=-171.875086023, units="dB re 1 m/N",
            damper={"m1": 3.837317504, "m2": 2.162682556, "k1": 3e+08, "k2": 7.189874107e+07}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-1): -172.4325453 (gap -6.6e-15). Other gaps: IPOPT from the midpoint +0.0e+00; DE +
    # polish (seed 0) +1.4e-11; IPOPT from DE's design -6.6e-15.
    Optimum(problem="tune-parallel", status="optimal",
            value=-172.432545347, units="dB re 1 m/N",
            damper={"k1": 2.988623988e+08, "k2": 2.988623978e+08, "k3": 2.988623989e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): -172.4325454 (gap -1.5e-10). Other gaps: IPOPT from the midpoint -9.1e-11; DE +
    # polish (seed 0) +8.0e-02; IPOPT from DE's design -9.1e-11.
    Optimum(problem="tune-parallel-mass-budget", status="optimal",
            value=-172.43254536, units="dB re 1 m/N",
            damper={"m1": 2.388000523, "m2": 2.388003354, "m3": 2.387996194, "k1": 2.988624652e+08,
                    "k2": 2.988628176e+08, "k3": 2.988619215e+08},
            log_tol=0.01,
            notes=("Flat: three absorbers at one frequency act as one of their total mass, so "
                   "mass moved between them (k_i / m_i kept) leaves the value unchanged until a "
                   "k_i reaches its 300 MN/m bound: the optimal set spans ln m_i from -0.0076 to"
                   " +0.0038 about the equal split, at whose centre IPOPT's barrier ends. "
                   "log_tol covers that set.")),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-2): -171.9717374 (gap -2.0e-14). Other gaps: IPOPT from the midpoint -6.6e-15; DE +
    # polish (seed 0) +6.4e-15; IPOPT from DE's design +0.0e+00.
    Optimum(problem="tune-robust-spacing", status="optimal",
            value=-171.97173737, units="dB re 1 m/N",
            damper={"k1": 3e+08, "k2": 1.231168188e+08}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # sample-3): -171.915214 (gap -6.6e-15). Other gaps: IPOPT from the midpoint +2.9e-02; DE +
    # polish (seed 0) +3.1e-13; IPOPT from DE's design +0.0e+00.
    Optimum(problem="tune-three-mass", status="optimal",
            value=-171.915214009, units="dB re 1 m/N",
            damper={"k1": 3e+08, "k2": 3e+08, "k3": 1.507327154e+08}),
    # Value: railtune.solve (relaxation start). Second method, IPOPT from the midpoint: -172.0478634
    # (gap +6.4e-15). Other gaps: multistart (6 starts, won by relaxation) +0.0e+00; DE + polish
    # (seed 0) +4.0e-02; IPOPT from DE's design +6.4e-05.
    Optimum(problem="tune-three-mass-nine-free", status="optimal",
            value=-172.047863352, units="dB re 1 m/N",
            damper={"m1": 4.497282935, "m2": 1.789351276, "m3": 0.8773658587, "k1": 3e+08,
                    "k2": 1.408743584e+08, "k3": 3.847785194e+07, "eta1": 0.05,
                    "eta2": 0.05000000297, "eta3": 0.5}),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # midpoint): 1.045103363e-08 (gap -2.1e-11). Other gaps: IPOPT from the midpoint +4.5e-01
    # (infeasible); DE + polish (seed 0) +9.1e-03; IPOPT from DE's design +7.0e-04.
    # On an AMD EPYC (2026-12-24, numpy 2.4.6, casadi 3.8.2) IPOPT from the same relaxation
    # start ends in one of two other local optima: railtune.solve at +6.3e-04, m2 on its
    # bound and the mass budget spent (1.164 + 6.0 kg); the bare NLP (1000 iterations) and
    # the full-epigraph solve at +7.0e-04 (DE's basin above).
    Optimum(problem="tune-two-mass-six-free", status="optimal",
            value=1.0451033628e-08, units="m/N",
            damper={"m1": 3.86825152, "m2": 3.295748552, "k1": 3.109088289e+06,
                    "k2": 6.767252392e+07, "eta1": 0.11480257, "eta2": 0.05000000938},
            local_optima=(
                LocalOptimum(value=1.0457639332e-08,
                             damper={"m1": 1.163999927, "m2": 6.0, "k1": 3.767255857e+06,
                                     "k2": 1.106794387e+07, "eta1": 0.05,
                                     "eta2": 0.4065118758}),
                LocalOptimum(value=1.0458370775e-08,
                             damper={"m1": 1.163999923, "m2": 6.0, "k1": 3.544319899e+06,
                                     "k2": 1.67652507e+07, "eta1": 0.1244230669,
                                     "eta2": 0.05000000739}))),
    # Value: railtune.solve (relaxation start). Second method, multistart (6 starts, won by
    # midpoint): -174.7808378 (gap -6.6e-15). Other gaps: IPOPT from the midpoint -6.6e-15; DE +
    # polish (seed 0) +2.2e-12; IPOPT from DE's design -6.6e-15.
    Optimum(problem="tune-uic60", status="optimal",
            value=-174.78083785, units="dB re 1 m/N",
            damper={"k1": 3e+08, "k2": 1.508765203e+08}),
)
