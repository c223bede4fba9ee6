"""The fit's discretization: exact interval Jacobians and the two-rate settle (TN D-5592 eq. 6's H, exact)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from ggfit.estimation import settle
from ggfit.estimation.fit import fitting_model
from ggfit.estimation.shooting import MultipleShooting
from ggfit.model import compiled
from ggfit.model.cases import CASES
from ggfit.model.dynamics import N_STATES, N_UNKNOWNS
from ggfit.simulation.integrators import Stepping, interval, interval_jacobian

MODEL = fitting_model(CASES["I"])
P = np.array([0.5e-3, 3e-3, 9e-3, 0.3, -0.2, 0.1, -1.6e-6, 0.7e-6, -3.3e-6])  # near the case I fit
FIT = MultipleShooting().stepping  # one Dormand-Prince 5 step per interval


@pytest.mark.parametrize("stepping", (FIT, Stepping("rk4", 3)), ids=str)
def test_variational_jacobian_is_the_derivative_of_the_discrete_map(stepping):
    # Stepping the variational equations stage by stage differentiates the discrete map exactly, so it
    # must equal CasADi's Jacobian of the unrolled interval to rounding (entries are O(1..1e3)).
    t0, x0, p, dt, lit = (
        ca.SX.sym("t0"),
        ca.SX.sym("x0", N_STATES),
        ca.SX.sym("p", N_UNKNOWNS),
        ca.SX.sym("dt"),
        ca.SX.sym("lit"),
    )
    vm = compiled.symbolic_kernels(MODEL)
    xf = interval(MODEL, stepping, kernels=vm)(t0, x0, p, dt, lit)
    reference = ca.Function("ref", [t0, x0, p, dt, lit], [xf, ca.jacobian(xf, x0), ca.jacobian(xf, p)])
    x = np.r_[np.radians([0.3, 2.0, -4.0]), 1e-5, -2e-5, 3e-5, np.radians(7.0), 1e-4]
    for lit_value in (0.0, 1.0):
        ours = interval_jacobian(MODEL, stepping, kernels=vm)(1234.0, x, P, 0.3 / CASES["I"].orbit.mean_motion_rad_s,
                                                           lit_value)
        theirs = reference(1234.0, x, P, 0.3 / CASES["I"].orbit.mean_motion_rad_s, lit_value)
        for a, b in zip(ours, theirs):
            a, b = np.array(a), np.array(b)
            assert np.max(np.abs(a - b)) <= 1e-9 * max(1.0, np.max(np.abs(b)))


def test_two_rate_settle_is_within_a_thousandth_of_a_degree_of_a_fine_settle(monkeypatch):
    # The coarse early orbits cost < 1e-3 deg at the data (their error decays with the modes); the
    # 20-orbit transient itself is 1e-3 deg, so this is the budget the settle length already spends.
    two_rate = np.array(settle.settle_functions(MODEL, 0.0, 20.0, FIT)[0](P)).ravel()
    monkeypatch.setattr(settle, "COARSE_STEPS", 8)
    monkeypatch.setattr(settle, "FINE_ORBITS", 20.0)
    fine = np.array(settle.settle_functions(MODEL, 0.0, 20.0, Stepping("rk4", 8))[0](P)).ravel()
    angles_deg = np.degrees(np.abs(two_rate - fine))[[0, 1, 2, 6]]
    assert np.max(angles_deg) < 1e-3
    assert np.max(angles_deg) > 1e-7  # the coarse part is really coarse: the test can fail


def test_settle_jacobian_matches_central_differences():
    # dx/dp carried forward through both rates equals central differences of the settled state.
    settled, settled_jac = settle.settle_functions(MODEL, 0.0, 20.0, FIT)
    _, jac = settled_jac(P)
    jac = np.array(jac)
    scales = np.r_[[1e-3] * 3, [0.1] * 3, [1e-6] * 3]
    for j in range(N_UNKNOWNS):
        h = 1e-3 * scales[j]
        up, down = P.copy(), P.copy()
        up[j] += h
        down[j] -= h
        fd = (np.array(settled(up)).ravel() - np.array(settled(down)).ravel()) / (2 * h)
        assert np.allclose(jac[:, j] * scales[j], fd * scales[j], rtol=1e-5, atol=1e-9 * math.radians(1))


def test_covariance_from_ipopts_last_jacobian_equals_a_fresh_sweep():
    # The fit reuses the interval Jacobians of IPOPT's last point (the solution) for H; a fresh sweep
    # at the solution must give the same standard errors to rounding, for both initial states.
    from ggfit.estimation.fit import FitOptions, Fitter
    from ggfit.estimation.measurements import readings_from_record
    from ggfit.estimation.shooting import MultipleShooting
    from ggfit.model.satellite import ACTUAL
    from ggfit.simulation.observe import simulate_record

    record, _ = simulate_record(ACTUAL, CASES["I"], ("sun",), seed=2, count=40)
    readings = readings_from_record(record, ("sun",))
    for initial_state in ("steady", "free"):
        fitter = Fitter(
            MODEL, readings, FitOptions(initial_state=initial_state, method=MultipleShooting(settle_orbits=12.0))
        )
        result = fitter.run(check=False)
        assert result.solved  # 40 readings leave d_1 undetermined (sd about 20 m): a minimum all the same
        assert result.h_from == "IPOPT's last Jacobian"  # the kept path was taken
        h = fitter.jacobian(result.x_nodes, result.params)
        fresh = np.sqrt(np.diag(np.linalg.inv(h.T @ h)))[: len(result.selection)]
        np.testing.assert_allclose(result.stderr[list(result.selection)], fresh, rtol=1e-8)


def test_a_models_memo_is_bounded_and_its_own():
    from ggfit.support.model_cache import Memo

    memo = Memo(size=3)
    built = []
    for k in range(5):
        assert memo.get(k, lambda k=k: built.append(k) or -k) == -k
    assert len(memo) == 3 and built == list(range(5))
    memo.get(4, lambda: built.append("again"))  # a hit builds nothing
    assert built == list(range(5))
    memo.get(0, lambda: built.append("rebuilt"))  # evicted: built again
    assert built[-1] == "rebuilt"
    assert MODEL.memo is not fitting_model(CASES["I"]).memo  # each model owns its memo


@pytest.mark.parametrize("orbits", [5.0, 20.0])
def test_the_stopping_rule_stops_equally_close_at_every_record_size(orbits):
    """IPOPT's tol scales as sqrt(readings / 140) (shooting.REFERENCE_READINGS), so a record of any size stops within
    1e-3 of a standard error of a tol = 1e-9 solve of the same record (measured: 5 orbits 1.3e-6, 20 orbits
    1.7e-5, 50 orbits 4.0e-4), where a fixed tol would stop ever closer, at more iterations, as records grow."""
    from ggfit.estimation.fit import FitOptions, Fitter
    from ggfit.estimation.measurements import readings_from_record
    from ggfit.estimation.shooting import MultipleShooting
    from ggfit.model.constants import OBSERVATION_ARC_RAD
    from ggfit.model.satellite import ACTUAL
    from ggfit.simulation.observe import simulate_record

    count = math.ceil(orbits * 2 * math.pi / OBSERVATION_ARC_RAD)
    record, _ = simulate_record(ACTUAL, CASES["I"], ("sun",), seed=1, count=count)
    readings = readings_from_record(record, ("sun",))
    scaled = Fitter(MODEL, readings, FitOptions()).run(check=False)
    tight = Fitter(MODEL, readings, FitOptions(method=MultipleShooting(tol=1e-9))).run(check=False)
    assert scaled.converged and tight.converged
    assert scaled.iterations <= tight.iterations
    assert np.max(np.abs(scaled.params - tight.params) / tight.stderr) < 1e-3
