r"""Fit the track's support parameters to measurements: a least-squares NLP solved by IPOPT.

The parameters are the ``[support]`` keys given as ranges (pad and ballast stiffness and
loss factor, sleeper mass), scaled to z in [0, 1] as the damper's design variables are
(log for stiffnesses and masses).  The residuals are log quantities, in dB:

- per measured one-third-octave band, ``10 lg(Delta_model / Delta_measured)``, the model's
  EN 15461 decay rate computed as ``railtune decay-rate`` does (the grid's lines between
  the band's edges, the 29 positions from the force);
- per measured receptance line, ``20 lg |alpha_model / alpha_measured|`` at the force
  point and, where the phase was measured, ``8.686 * arg(alpha_model / alpha_measured)``
  (the imaginary part of the complex logarithm on the same dB scale).

``minimise  1/2 sum_k w_k / n_k * sum_{i in k} r_i^2`` over the kinds k (decay rate,
receptance) with the ``[measurement] weights`` and ``n_k`` residuals of each kind, so a
weight is per kind of measurement whatever its number of values.  The receptance comes
from the numpy engine inside CasADi with its exact derivative by k_t
(:func:`railtune.derivatives.callback.callback_receptance`); the support stiffness k_t
(eq 25) is CasADi's expression of the parameters.  IPOPT gets the exact gradient and
the Gauss-Newton Hessian ``J^T W J`` of the residuals (exact first derivatives only), from
each of a multistart's starting points (the given ``initial`` values or the midpoint of
the box, then Latin-hypercube points); the best fit is kept.

Uncertainty (at the optimum): with ``J`` the Jacobian of the weighted residuals by
``theta'`` (``ln theta`` for log-scaled parameters, ``theta`` for linear ones) and
``s^2 = RSS / (m - p)``, the covariance is ``s^2 (J^T J)^{-1}``; standard errors and the
correlation matrix follow.  **Identifiability** is judged from the sensitivities, not
from the fit's luck: at an assumed scatter of :data:`IDENTIFIABILITY_SCATTER_DB` per
value (or the fit's own, if larger), a parameter is *not identifiable* when its 95 %
interval would cover more than half of its box (in z), or when it is correlated with
another by more than 0.98 (then only their combination is determined).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from railtune.analysis.bands import third_octave_bands
from railtune.analysis.decay import EN15461_POSITIONS, en15461_decay_rate, position_weights
from railtune.calibration.measurement import MeasuredDecayRate, MeasuredReceptance
from railtune.core.errors import RailtuneError
from railtune.derivatives.callback import callback_receptance
from railtune.model.case import Case
from railtune.model.track import Track
from railtune.optim.ipopt import IpoptRun, run_ipopt
from railtune.optim.status import SUCCESS, Status
from railtune.optim.variables import DesignVariable, latin_hypercube
from railtune.tuning.spec import SolverOptions

__all__ = ["IDENTIFIABILITY_SCATTER_DB", "CalibrationSpec", "Fit", "fit"]

IDENTIFIABILITY_SCATTER_DB = 0.5
"""dB per value: the scatter at which identifiability is judged (a typical decay-rate
repeatability; the fit's own rms residual is used instead where it is larger)."""

_DB_PER_NEPER = 20 / math.log(10)  # 8.686: 20 lg|x| = 8.686 ln|x|
_KINDS = ("decay_rate", "receptance")


@dataclass(frozen=True)
class CalibrationSpec:
    """What a problem's ``[measurement]`` asks to fit.

    Attributes
    ----------
    parameters : tuple of DesignVariable
        The ranged ``[support]`` keys.
    decay_rate : MeasuredDecayRate or None
    receptance : MeasuredReceptance or None
    weights : mapping of str to float
        ``decay_rate`` and ``receptance``: the weight of each kind (>= 0).
    track : {"bare", "with-damper"}
        Which track was measured: the bare track (before the damper is bought,
        the default) or the track with the file's fixed ``[damper]``.
    solver : SolverOptions
        ``starts``, ``max_iter``, ``tol`` and IPOPT options of the multistart.
    source : str
        The problem file.
    """

    parameters: tuple[DesignVariable, ...]
    decay_rate: MeasuredDecayRate | None
    receptance: MeasuredReceptance | None
    weights: Mapping[str, float]
    track: str = "bare"
    solver: SolverOptions = dataclasses.field(default_factory=SolverOptions)
    source: str = "<memory>"

    TRACKS = ("bare", "with-damper")

    def __post_init__(self) -> None:
        if not self.parameters:
            raise RailtuneError(f"{self.source}: [measurement] needs something to fit: give "
                                f"[support] parameters as ranges {{ min = ..., max = ... }}")
        if self.decay_rate is None and self.receptance is None:
            raise RailtuneError(f"{self.source}: [measurement] gives no measurement: set "
                                f"decay_rate = \"tdr.csv\" and/or receptance = \"hammer.csv\"")
        if self.track not in self.TRACKS:
            raise RailtuneError(f"{self.source}: [measurement] track must be "
                                f"{' or '.join(repr(t) for t in self.TRACKS)}, got "
                                f"{self.track!r}")

    @property
    def names(self) -> tuple[str, ...]:
        """The fitted parameters' names, in order."""
        return tuple(v.name for v in self.parameters)


@dataclass(frozen=True)
class Fit:
    """The numbers of a calibration (the result object wraps them with the fitted problem).

    Attributes
    ----------
    status : Status
        The best start's IPOPT status.
    values : dict of str to float
        Fitted parameters, SI.
    standard_error : dict of str to float
        Standard errors, SI (for log-scaled parameters ``theta * sigma_ln``).
    interval : dict of str to (float, float)
        95 % intervals, SI (``theta exp(+-1.96 sigma_ln)`` for log-scaled ones).
    correlation : ndarray, (p, p)
        Correlation of the fitted parameters.
    not_identifiable : dict of str to str
        The parameters the data cannot pin down, each with the reason.
    rms_db : dict of str to float
        Unweighted rms residual per kind of measurement, dB.
    decay_band, decay_measured, decay_fitted : ndarray or None
        The measured bands (Hz) and decay rates (dB/m), measured and fitted.
    receptance_frequency, receptance_measured, receptance_fitted : ndarray or None
        The receptance lines (Hz), measured (complex m/N, or magnitude in dB when
        no phase was measured) and fitted (complex m/N).
    iterations, starts : int
        IPOPT iterations over all starts; the number of starts.
    seconds : float
        Wall time of the fit, s.
    """

    status: Status
    values: dict[str, float]
    standard_error: dict[str, float]
    interval: dict[str, tuple[float, float]]
    correlation: np.ndarray
    not_identifiable: dict[str, str]
    rms_db: dict[str, float]
    decay_band: np.ndarray | None
    decay_measured: np.ndarray | None
    decay_fitted: np.ndarray | None
    receptance_frequency: np.ndarray | None
    receptance_measured: np.ndarray | None
    receptance_fitted: np.ndarray | None
    iterations: int
    starts: int
    seconds: float


class _Residuals:
    """The weighted residual vector of the fit as CasADi functions of z, and its parts."""

    def __init__(self, spec: CalibrationSpec, case: Case) -> None:
        self.spec = spec
        track = case.track.bare() if spec.track == "bare" else case.track
        z = ca.MX.sym("z", len(spec.parameters))
        values = {v.name: v.to_physical(z[i]) for i, v in enumerate(spec.parameters)}
        self._keep: list = []
        parts, curves, scale = {}, {}, {}
        weights = {k: float(spec.weights.get(k, 1.0)) for k in _KINDS}
        if spec.decay_rate is not None:
            parts["decay_rate"], curves["decay_rate"] = self._decay(spec.decay_rate, track,
                                                                    case, values)
        if spec.receptance is not None:
            parts["receptance"], curves["receptance"] = self._receptance(spec.receptance,
                                                                         track, case, values)
        for kind, r in parts.items():
            scale[kind] = math.sqrt(weights[kind] / r.numel())
        self.kinds = tuple(parts)
        self.sizes = {k: parts[k].numel() for k in self.kinds}
        raw = ca.vertcat(*parts.values())
        weighted = ca.vertcat(*(parts[k] * scale[k] for k in self.kinds))
        self.z = z
        self.raw = ca.Function("raw", [z], [raw])
        self.weighted = ca.Function("weighted", [z], [weighted])
        jac = ca.jacobian(weighted, z)
        self.jacobian = ca.Function("jacobian", [z], [jac])
        self.f = 0.5 * ca.sumsqr(weighted)
        lam_f = ca.MX.sym("lam_f")
        self.hessian = ca.Function(  # Gauss-Newton: lam_f J^T J, upper triangle
            "nlp_hess_l", [z, ca.MX.sym("p", 0), lam_f, ca.MX.sym("lam_g", 0)],
            [ca.triu(lam_f * (jac.T @ jac))], ["x", "p", "lam_f", "lam_g"],
            ["triu_hess_gamma_x_x"])
        # the fitted curves: decay rates (dB/m), receptance rows (Re, Im) in m/N
        self._curves = {kind: ca.Function(kind, [z], [c]) for kind, c in curves.items()}

    def _decay(self, measured: MeasuredDecayRate, track: Track, case: Case,
               values: dict) -> tuple[Any, Any]:
        """Return the decay-rate residuals (dB) and the model's decay rates (dB/m)."""
        frequency = case.frequency
        bands = {b.nominal: b for b in third_octave_bands(frequency.min() * 0.5,
                                                          frequency.max() * 2)}
        groups = []
        for nominal in measured.band:
            band = bands.get(float(nominal))
            lines = (np.flatnonzero((frequency >= band.lower) & (frequency < band.upper))
                     if band is not None else np.zeros(0, dtype=int))
            if lines.size == 0:
                raise RailtuneError(
                    f"{self.spec.source}: the measured {nominal:g} Hz band holds no line of "
                    f"the frequency grid {frequency.min():g}-{frequency.max():g} Hz: widen "
                    f"[frequencies] (or add lines) to cover every measured band")
            groups.append(lines)
        distances = np.array(EN15461_POSITIONS, dtype=float) * track.spacing
        if not track.infinite and case.force_x + distances[-1] > track.length * (1 + 1e-12):
            raise RailtuneError(
                f"{self.spec.source}: [support] sleepers = {track.sleepers}: the decay rate "
                f"needs {EN15461_POSITIONS[-1]} spacings of track after the force at "
                f"{case.force_x:g} m (its EN 15461 positions); add sleepers")
        used = np.unique(np.concatenate(groups))
        where = {line: i for i, line in enumerate(used)}
        out, owner = callback_receptance(track, frequency[used], case.force_x,
                                         case.force_x + distances, values)
        if owner is not None:
            self._keep.append(owner)
        n = distances.size
        re, im = out[:n, :].T, out[n:, :].T
        power = re * re + im * im
        dx = position_weights(distances)
        rates = []
        for lines in groups:
            rows = [where[line] for line in lines]
            energy = ca.sum1(power[rows, :]) / len(rows)
            rates.append(en15461_decay_rate(energy, dx))
        rates = ca.vertcat(*rates)
        return 10 * ca.log10(rates / ca.DM(measured.decay_rate)), rates

    def _receptance(self, measured: MeasuredReceptance, track: Track, case: Case,
                    values: dict) -> tuple[Any, Any]:
        """Return the receptance residuals (dB) and the model's (Re, Im) columns (m/N)."""
        out, owner = callback_receptance(track, measured.frequency, case.force_x,
                                         [case.force_x], values)
        if owner is not None:
            self._keep.append(owner)
        re, im = out[0, :].T, out[1, :].T
        level = 10 * ca.log10(re * re + im * im)
        residual = level - ca.DM(measured.magnitude_db)
        if measured.values is not None:  # has_phase
            c = np.conj(measured.values) / np.abs(measured.values) ** 2  # 1 / alpha_measured
            ratio_re = re * ca.DM(c.real) - im * ca.DM(c.imag)
            ratio_im = re * ca.DM(c.imag) + im * ca.DM(c.real)
            residual = ca.vertcat(residual, _DB_PER_NEPER * ca.atan2(ratio_im, ratio_re))
        return residual, ca.horzcat(re, im)

    def model(self, z: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Return the fitted decay rates (dB/m) and receptance (complex m/N) at ``z``."""
        curves = {kind: np.array(f(ca.DM(z))) for kind, f in self._curves.items()}
        decay = curves["decay_rate"].ravel() if "decay_rate" in curves else None
        rows = curves.get("receptance")
        return decay, None if rows is None else rows[:, 0] + 1j * rows[:, 1]


def fit(spec: CalibrationSpec, case: Case) -> Fit:
    """Fit ``spec``'s parameters on ``case`` (module docstring); never raises on non-convergence.

    Raises
    ------
    RailtuneError
        When the measurements cannot be compared with the model (a measured band
        without grid lines, a track too short for the EN 15461 positions).
    """
    clock = time.perf_counter()
    residuals = _Residuals(spec, case)
    n = len(spec.parameters)
    nlp = {"x": residuals.z, "f": residuals.f, "g": ca.MX(0, 1)}
    first = np.array([v.to_scaled(v.initial) if v.initial is not None else 0.5
                      for v in spec.parameters])
    starts = [first, *latin_hypercube(n, max(spec.solver.starts - 1, 0), seed=1)]
    best: tuple[IpoptRun, float, np.ndarray] | None = None
    iterations = 0
    for z0 in starts:
        run = run_ipopt(nlp, z0, lbx=np.zeros(n), ubx=np.ones(n), lbg=np.zeros(0),
                        ubg=np.zeros(0), max_iter=spec.solver.max_iter, tol=spec.solver.tol,
                        options=spec.solver.ipopt, hessian=residuals.hessian)
        iterations += run.iterations
        z = np.clip(run.x, 0.0, 1.0)
        value = 0.5 * float(ca.sumsqr(residuals.weighted(ca.DM(z))))
        if best is None or (run.status in SUCCESS, -value) > (best[0].status in SUCCESS,
                                                                -best[1]):
            best = (run, value, z)
    assert best is not None  # starts holds the first guess at least
    run, _, z = best
    return _summarise(spec, residuals, run.status, z, iterations, len(starts),
                      time.perf_counter() - clock)


def _summarise(spec: CalibrationSpec, residuals: _Residuals, status: Status, z: np.ndarray,
               iterations: int, starts: int, seconds: float) -> Fit:
    """Return the fit's values, uncertainties, identifiability and residuals at ``z``."""
    params = spec.parameters
    values = {v.name: float(v.to_physical(float(zi))) for v, zi in zip(params, z, strict=True)}
    raw = np.array(residuals.raw(ca.DM(z))).ravel()
    weighted = np.array(residuals.weighted(ca.DM(z))).ravel()
    jac_z = np.array(residuals.jacobian(ca.DM(z)))
    # d z / d theta' (theta' = ln theta for log variables, theta for linear ones)
    dz = np.array([1 / math.log(v.upper / v.lower) if v.log else 1 / (v.upper - v.lower)
                   for v in params])
    jac = jac_z * dz[None, :]
    m, p = jac.shape
    rms_weighted = math.sqrt(float(weighted @ weighted) / max(m - p, 1))
    info = jac.T @ jac
    inverse = np.linalg.pinv(info, rcond=1e-12)
    # each kind's scatter from its own residuals (the weights are per kind, not inverse
    # variances): the sandwich (J^T J)^-1 J^T S J (J^T J)^-1, S = the kinds' variances
    rms, variance = {}, np.empty(m)
    k = 0
    for kind in residuals.kinds:
        size = residuals.sizes[kind]
        rms[kind] = float(np.sqrt(np.mean(raw[k:k + size] ** 2)))
        dof = max(size * (1 - p / m), 1.0)  # the kind's share of the degrees of freedom
        variance[k:k + size] = float(weighted[k:k + size] @ weighted[k:k + size]) / dof
        k += size
    covariance = inverse @ (jac.T * variance) @ jac @ inverse
    sigma = np.sqrt(np.maximum(np.diag(covariance), 0.0))
    standard_error, interval = {}, {}
    for v, s in zip(params, sigma, strict=True):
        x = values[v.name]
        if v.log:
            standard_error[v.name] = x * float(s)
            interval[v.name] = (x * math.exp(-1.96 * s), x * math.exp(1.96 * s))
        else:
            standard_error[v.name] = float(s)
            interval[v.name] = (x - 1.96 * float(s), x + 1.96 * float(s))
    basis = covariance if np.all(sigma > 0) else inverse  # exact data: the sensitivities'
    scale = np.sqrt(np.maximum(np.diag(basis), 1e-300))
    correlation = basis / np.outer(scale, scale)
    np.fill_diagonal(correlation, 1.0)
    # identifiability at an assumed scatter: a weighted residual of the scatter per value
    weights = sum(float(spec.weights.get(kind, 1.0)) for kind in residuals.kinds)
    scatter = max(IDENTIFIABILITY_SCATTER_DB * math.sqrt(weights / m), rms_weighted)
    sigma_z = np.sqrt(np.maximum(np.diag(inverse), 0.0)) * scatter * dz
    not_identifiable = {}
    for i, v in enumerate(params):
        if 1.96 * sigma_z[i] > 0.5:
            not_identifiable[v.name] = (
                f"at {IDENTIFIABILITY_SCATTER_DB:g} dB of scatter its 95 % interval would "
                f"cover {min(3.92 * sigma_z[i], 99.0):.2g} of its range")
    for row, col in zip(*np.triu_indices(p, 1), strict=True):
        if abs(correlation[row, col]) > 0.98:
            for a, b in ((row, col), (col, row)):
                not_identifiable.setdefault(
                    params[a].name, f"correlated {correlation[row, col]:+.3f} with "
                    f"{params[b].name}: only their combination is determined")
    decay, receptance = residuals.model(z)
    measured_decay = spec.decay_rate
    measured_rec = spec.receptance
    return Fit(
        status=status, values=values, standard_error=standard_error, interval=interval,
        correlation=correlation, not_identifiable=not_identifiable, rms_db=rms,
        decay_band=None if measured_decay is None else np.array(measured_decay.band),
        decay_measured=None if measured_decay is None else np.array(measured_decay.decay_rate),
        decay_fitted=decay,
        receptance_frequency=None if measured_rec is None else np.array(measured_rec.frequency),
        receptance_measured=None if measured_rec is None else (
            np.array(measured_rec.values) if measured_rec.has_phase
            else np.array(measured_rec.magnitude_db)),
        receptance_fitted=receptance, iterations=iterations, starts=starts, seconds=seconds)
