"""Components check themselves against the one plausibility table; k_t has one builder.

Rail, Support and Track refuse what a problem file refuses, with the same reason;
the support's complex stiffness is one function, evaluated numerically and by CasADi.
"""

import dataclasses

import numpy as np
import pytest
from paper_values import PAPER_RAIL, PAPER_SUPPORT

import railtune
from railtune.core.checks import QUANTITIES, field_quantity
from railtune.derivatives import symbolic
from railtune.model.rail import Rail
from railtune.model.support import Support
from railtune.model.track import Track
from railtune.tuning.spec import SolverOptions

SPACING = 0.595


def _build(cls, **changes):
    if cls is Rail:
        return Rail(**{**PAPER_RAIL, **changes})
    if cls is Support:
        return Support(**{**PAPER_SUPPORT, **changes})
    return Track(rail=Rail(**PAPER_RAIL), support=Support(**PAPER_SUPPORT),
                 **{"spacing": SPACING, "sleepers": 20, **changes})


CHECKED = [(cls, f.name) for cls in (Rail, Support, Track) for f in dataclasses.fields(cls)
           if field_quantity(cls, f.name) is not None]


def test_every_number_of_the_components_has_a_quantity():
    names = {(cls.__name__, name) for cls, name in CHECKED}
    assert {("Rail", f) for f in PAPER_RAIL} <= names
    assert {("Support", f) for f in PAPER_SUPPORT} <= names
    assert ("Track", "spacing") in names and ("Rail", "loss_factor") in names


@pytest.mark.parametrize(("cls", "name"), CHECKED, ids=[f"{c.__name__}.{n}" for c, n in CHECKED])
def test_components_refuse_what_the_table_refuses(cls, name):
    q = QUANTITIES[field_quantity(cls, name)]
    lo, hi = q.plausible
    for limit in (lo, hi):  # the limits themselves are plausible
        assert getattr(_build(cls, **{name: limit}), name) == limit
    for bad in (hi * 10, -1.0, float("nan"), "1e6", True):
        with pytest.raises(railtune.RailtuneError) as info:
            _build(cls, **{name: bad})
        assert info.value.args[0] == f"{cls.__name__}.{name} = {bad!r}: {q.refusal(bad)}"


def test_support_with_a_unit_slip_is_refused_in_python_as_in_a_file():
    with pytest.raises(railtune.RailtuneError, match=r"Support\.pad_stiffness = 300: must lie "
                       r"between 1000 and 1e\+12 N/m, the plausible range for a rail track; "
                       r"check the units"):
        Support(**{**PAPER_SUPPORT, "pad_stiffness": 300})


def test_unknown_beam_theory_is_a_railtune_error():
    with pytest.raises(railtune.RailtuneError, match="'timoshenko', 'euler-bernoulli'"):
        Rail(**PAPER_RAIL, theory="bernoulli")


def test_solver_options_check_themselves():
    assert SolverOptions() == SolverOptions("relaxation", 200, 1e-8, 6, {})
    for bad, words in (({"start": "random"}, "'relaxation', 'given', 'multistart'"),
                       ({"max_iter": 0}, "max_iter must be a whole number >= 1"),
                       ({"starts": 2.5}, "starts must be a whole number >= 1"),
                       ({"tol": -1e-8}, "tol = -1e-08: must be > 0"),
                       ({"ipopt": [("a", 1)]}, "ipopt must be a dict")):
        with pytest.raises(railtune.RailtuneError, match=words):
            SolverOptions(**bad)


FREQ = np.geomspace(20.0, 6500.0, 17)


@pytest.mark.parametrize("free", [("pad_stiffness",), ("pad_loss_factor", "sleeper_mass"),
                                  ("ballast_stiffness", "ballast_loss_factor", "pad_stiffness"),
                                  tuple(PAPER_SUPPORT)])
def test_support_stiffness_numeric_and_symbolic_agree(free):
    """k_t from the one builder: numpy and CasADi (some parameters symbols) to 1e-12."""
    support = Support(**PAPER_SUPPORT)
    fn = symbolic.support_stiffness_function(support, FREQ, free)
    re, im = fn([getattr(support, n) for n in free])
    got = (np.array(re) + 1j * np.array(im))[:, 0]
    np.testing.assert_allclose(got, support.dynamic_stiffness(FREQ), rtol=1e-12, atol=0)
    # the symbols are live: other values give the numpy k_t of that support
    other = {n: getattr(support, n) * 1.7 for n in free}
    re, im = fn([other[n] for n in free])
    np.testing.assert_allclose((np.array(re) + 1j * np.array(im))[:, 0],
                               dataclasses.replace(support, **other).dynamic_stiffness(FREQ),
                               rtol=1e-12, atol=0)


def test_support_stiffness_expression_is_eq25_and_refuses_unknown_names():
    support = Support(**PAPER_SUPPORT)
    omega = 2 * np.pi * FREQ
    kr = support.pad_stiffness * (1 + 1j * support.pad_loss_factor)
    kb = support.ballast_stiffness * (1 + 1j * support.ballast_loss_factor)
    eq25 = kr * (1 - kr / (-omega**2 * support.sleeper_mass + kr + kb))
    np.testing.assert_allclose(support.stiffness_expression(omega, {}), eq25, rtol=1e-12)
    with pytest.raises(railtune.RailtuneError, match=r"no parameter\(s\) \['k1'\]"):
        support.stiffness_expression(omega, {"k1": 1.0})
