"""The optimisation layer on its own: the solver adapters' statuses and the sampling."""

import casadi as ca
import cvxpy as cp
import numpy as np
import pytest

from railtune.optim.conic import run_clarabel
from railtune.optim.ipopt import run_ipopt
from railtune.optim.status import SUCCESS, Status
from railtune.optim.variables import DesignVariable, latin_hypercube


def test_conic_adapter_maps_optimal_infeasible_and_non_dcp():
    x = cp.Variable()
    optimal = run_clarabel(cp.Problem(cp.Minimize(cp.square(x - 2))))
    assert optimal.status in SUCCESS and optimal.ran and optimal.is_dcp
    assert optimal.value == pytest.approx(0.0, abs=1e-7) and x.value == pytest.approx(2.0)
    infeasible = run_clarabel(cp.Problem(cp.Minimize(x), [x >= 1, x <= 0]))
    assert infeasible.status is Status.INFEASIBLE and infeasible.ran
    assert infeasible.value is None
    concave = run_clarabel(cp.Problem(cp.Minimize(cp.sqrt(x))))
    assert concave.status is Status.FAILED and not concave.is_dcp and not concave.ran


def test_ipopt_adapter_maps_success_and_the_iteration_limit():
    z = ca.MX.sym("z", 2)
    nlp = {"x": z, "f": ca.sumsqr(z - ca.DM([0.3, 0.7])) ** 2 + ca.sumsqr(z), "g": ca.MX(0, 1)}
    bounds = {"lbx": np.zeros(2), "ubx": np.ones(2), "lbg": np.zeros(0), "ubg": np.zeros(0)}
    done = run_ipopt(nlp, np.array([0.9, 0.1]), max_iter=100, tol=1e-10, **bounds)
    assert done.status is Status.OPTIMAL and done.ipopt_status == "Solve_Succeeded"
    stopped = run_ipopt(nlp, np.array([0.9, 0.1]), max_iter=1, tol=1e-12, **bounds)
    assert stopped.status is Status.ITERATION_LIMIT and stopped.status not in SUCCESS


def test_latin_hypercube_puts_one_point_in_each_stratum_of_each_axis():
    points = latin_hypercube(3, 8, seed=4)
    assert points.shape == (8, 3)
    for column in points.T:
        assert sorted(np.floor(column * 8).astype(int)) == list(range(8))
    np.testing.assert_array_equal(points, latin_hypercube(3, 8, seed=4))


@pytest.mark.parametrize("log", [True, False])
def test_design_variable_maps_the_box_onto_the_unit_interval(log):
    v = DesignVariable("k", 1e6, 1e8, log=log)
    assert v.to_physical(0.0) == pytest.approx(1e6) and v.to_physical(1.0) == pytest.approx(1e8)
    assert v.to_scaled(v.midpoint) == pytest.approx(0.5)
    assert v.midpoint == pytest.approx(1e7 if log else 5.05e7)
