"""The model's plug points end to end: a new damper model and a new material.

A damper model is one ``Damper`` subclass and one :data:`DAMPER_MODELS` entry; a
material is one ``Material`` subclass and one :data:`MATERIALS` entry.  Each is
registered here for the test only, used the way a user would (a problem file, a
solve, a track built in code), and checked against an independent closed form.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
import pytest

import railtune
from railtune.core.complexmath import SymComplex
from railtune.core.errors import RailtuneError
from railtune.derivatives import symbolic
from railtune.model.dampers import DAMPER_MODELS, RAIL, Damper, Spring, TwoMassDamper
from railtune.model.materials import CONSTANT_LOSS, MATERIALS, Material
from railtune.model.support import Support
from railtune.model.track import Track

FREQ = np.geomspace(50.0, 3000.0, 40)


@dataclass(frozen=True, kw_only=True)
class ForkedDamper(Damper):
    """rail - k1 - m1, and on m1 two absorbers side by side: k2 - m2 and k3 - m3."""

    m1: float
    m2: float
    m3: float
    k1: float
    k2: float
    k3: float
    eta1: float
    eta2: float
    eta3: float

    model: ClassVar[str] = "forked"

    def __post_init__(self) -> None:
        self._check()

    @classmethod
    def parameters_for(cls, keys: Collection[str] | None = None) -> tuple[str, ...]:
        """Return the three masses, stiffnesses and loss factors."""
        return ("m1", "m2", "m3", "k1", "k2", "k3", "eta1", "eta2", "eta3")

    def layout(self) -> tuple[tuple[str, ...], tuple[Spring, ...]]:
        """Rail - k1 - m1; m1 - k2 - m2; m1 - k3 - m3."""
        return (("m1", "m2", "m3"),
                (Spring(RAIL, 0, "k1", "eta1"), Spring(0, 1, "k2", "eta2"),
                 Spring(0, 2, "k3", "eta3")))

    @classmethod
    def from_natural_frequencies(cls, frequencies: tuple[float, ...], *,
                                 masses: Mapping[str, float], loss_factors: Mapping[str, float],
                                 **options: Any) -> tuple[ForkedDamper, ...]:
        """Refuse: this model has no inverse eigenproblem (not needed to tune it)."""
        raise RailtuneError("a forked damper is not built from its natural frequencies")


def forked_closed_form(d: ForkedDamper, frequency: np.ndarray) -> np.ndarray:
    """k_d of the forked damper written out by hand: each arm an absorber on m1."""
    w2 = (2 * np.pi * frequency) ** 2

    def absorber(k: complex, m: float) -> np.ndarray:
        return k * (-w2 * m) / (k - w2 * m)

    k1, k2, k3 = (d.k1 * (1 + 1j * d.eta1), d.k2 * (1 + 1j * d.eta2), d.k3 * (1 + 1j * d.eta3))
    body = -w2 * d.m1 + absorber(k2, d.m2) + absorber(k3, d.m3)
    return k1 * body / (k1 + body)


ARM = {"m": 1.8, "k": 40e6, "eta": 0.25}

PROBLEM = f"""
name = "forked-plugin"

[rail]
preset = "UIC60"

[support]
spacing = 0.6
sleepers = "infinite"
pad_stiffness = 200e6
pad_loss_factor = 0.25
sleeper_mass = 150.0
ballast_stiffness = 50e6
ballast_loss_factor = 1.0

[damper]
model = "forked"
m1 = 3.0
m2 = {ARM["m"]}
m3 = {ARM["m"]}
k1 = {{ min = 20e6, max = 400e6, initial = 60e6 }}
k2 = {ARM["k"]}
k3 = {ARM["k"]}
eta1 = 0.3
eta2 = {ARM["eta"]}
eta3 = {ARM["eta"]}

[excitation]
force_at = "mid-bay"
response_at = "force"

[frequencies]
min = 200.0
max = 2000.0
count = 46
scale = "log"

[objective]
kind = "band-level"
band = [200.0, 2000.0]

[solver]
start = "given"
"""


@pytest.fixture
def forked():
    with DAMPER_MODELS.registered("forked", ForkedDamper):
        yield ForkedDamper


def test_a_registered_damper_model_loads_computes_and_tunes_from_a_problem_file(
        forked, tmp_path):
    path = tmp_path / "forked.toml"
    path.write_text(PROBLEM)
    problem = railtune.load_problem(path)
    damper = problem.track.damper
    assert isinstance(damper, ForkedDamper) and damper.k1 == 60e6  # the given start
    assert problem.tuning.names == ("k1",)

    # the generic tree code against the hand-written dynamic stiffness
    np.testing.assert_allclose(damper.dynamic_stiffness(FREQ), forked_closed_form(damper, FREQ),
                               rtol=1e-12)
    # two equal arms are one absorber of twice the mass and stiffness: the receptance of
    # the file's track is that of the two-mass chain
    chain = TwoMassDamper(m1=damper.m1, m2=2 * ARM["m"], k1=damper.k1, k2=2 * ARM["k"],
                          eta1=damper.eta1, eta2=ARM["eta"])
    got = railtune.receptance(problem)
    want = railtune.receptance(problem.track.__class__(
        rail=problem.track.rail, support=problem.track.support, spacing=problem.track.spacing,
        sleepers=problem.track.sleepers, damper=chain),
        frequency=got.frequency, force_x=problem.case.force_x, response_x=got.x)
    np.testing.assert_allclose(got.values, want.values, rtol=1e-10)

    result = railtune.solve(problem)
    assert result.status is railtune.Status.OPTIMAL, result.status
    tuned = result.damper
    assert isinstance(tuned, ForkedDamper)
    assert (tuned.k2, tuned.k3, tuned.m1) == (damper.k2, damper.k3, damper.m1)  # fixed
    # IPOPT's k1 is no worse than the best of a scan over its range
    spec = problem.tuning
    scan = [spec.merit(tuned.with_values(k1=k)) for k in np.geomspace(20e6, 400e6, 25)]
    assert spec.merit(tuned) <= min(scan) + 1e-6
    assert spec.merit(tuned) < spec.merit(damper)


def test_an_unregistered_model_is_refused_naming_the_registered_ones(tmp_path):
    path = tmp_path / "forked.toml"
    path.write_text(PROBLEM)
    refusal = r'\[damper\] model = .forked.: must be one of "two-mass"'
    with pytest.raises(railtune.ProblemFileError, match=refusal):
        railtune.load_problem(path)


@dataclass(frozen=True)
class ScaledLoss(Material):
    """Constant loss with its stiffness multiplied by ``scale``: ``scale k (1 + i eta)``."""

    scale: float

    def complex_stiffness(self, stiffness: Any, loss_factor: Any, omega: Any) -> Any:
        """Return ``scale k (1 + i eta)``, N/m."""
        return self.scale * CONSTANT_LOSS.complex_stiffness(stiffness, loss_factor, omega)


PAPER_DAMPER = {"m1": 3.65, "m2": 3.514, "k1": 50.63e6, "k2": 5.617e6, "eta1": 0.35,
                "eta2": 0.25}
PAPER_SUPPORT = {"pad_stiffness": 120e6, "pad_loss_factor": 0.3, "sleeper_mass": 131.0,
                 "ballast_stiffness": 60e6, "ballast_loss_factor": 0.6}


def test_a_registered_material_reaches_every_spring_of_damper_and_support():
    with MATERIALS.registered("scaled-constant-loss", ScaledLoss):
        material = MATERIALS.lookup("scaled-constant-loss")(scale=1.5)
        scaled = TwoMassDamper(**PAPER_DAMPER, material=material)
        stiffer = TwoMassDamper(**{**PAPER_DAMPER, "k1": 1.5 * PAPER_DAMPER["k1"],
                                   "k2": 1.5 * PAPER_DAMPER["k2"]})
        np.testing.assert_allclose(scaled.dynamic_stiffness(FREQ),
                                   stiffer.dynamic_stiffness(FREQ), rtol=1e-13)
        assert scaled.with_values(k1=60e6).material == material  # variants keep it

        support = Support(**PAPER_SUPPORT, pad_material=material, ballast_material=material)
        stiff_support = Support(**{**PAPER_SUPPORT, "pad_stiffness": 180e6,
                                   "ballast_stiffness": 90e6})
        np.testing.assert_allclose(support.dynamic_stiffness(FREQ),
                                   stiff_support.dynamic_stiffness(FREQ), rtol=1e-13)
        np.testing.assert_allclose(support.sleeper_transmissibility(FREQ),
                                   stiff_support.sleeper_transmissibility(FREQ), rtol=1e-13)

        # through the track, numerically and through the CasADi twin
        rail = railtune.Rail(**railtune.RAIL_PRESETS["UIC60"])
        track = Track(rail=rail, support=support, spacing=0.6, sleepers="infinite",
                      damper=scaled)
        reference = dataclasses.replace(track, support=stiff_support, damper=stiffer)
        np.testing.assert_allclose(track.receptance(FREQ, 0.3, [0.3, 0.0]),
                                   reference.receptance(FREQ, 0.3, [0.3, 0.0]), rtol=1e-10)
        fn = symbolic.damper_stiffness_function(scaled, FREQ, ("k1", "k2"))
        out = fn(p=[PAPER_DAMPER["k1"], PAPER_DAMPER["k2"]])
        got = np.asarray(out["re"]).ravel() + 1j * np.asarray(out["im"]).ravel()
        np.testing.assert_allclose(got, stiffer.dynamic_stiffness(FREQ), rtol=1e-12)
    assert "scaled-constant-loss" not in MATERIALS


def test_constant_loss_is_k_one_plus_i_eta_for_numbers_arrays_and_symbols():
    import casadi as ca

    assert CONSTANT_LOSS.complex_stiffness(2e6, 0.25, 10.0) == 2e6 * (1 + 0.25j)
    k = np.array([1e6, 2e6])
    np.testing.assert_array_equal(CONSTANT_LOSS.complex_stiffness(k, 0.1, FREQ[:2]),
                                  k * (1 + 0.1j))
    k_sym = ca.SX.sym("k")
    sym = CONSTANT_LOSS.complex_stiffness(k_sym, 0.5, 1.0)
    assert isinstance(sym, SymComplex)
    parts = ca.Function("parts", [k_sym], [sym.re, sym.im])(4.0)
    assert (float(parts[0]), float(parts[1])) == (4.0, 2.0)
