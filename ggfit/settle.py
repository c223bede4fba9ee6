"""The `steady` initial state: the model carried from its equilibrium through unobserved orbits.

The paper's premise is that the motion analysed is the steady motion set by the disturbances.
The state at the first reading is therefore a function of the unknowns alone: start at the
undisturbed equilibrium for alpha, `settle_orbits` before the data, and integrate (RK4 on the
same <= 0.3 rad pieces as the fit). The slowest mode's time constant is 2.4 orbits; 20 orbits
leave about 0.001 deg of the start-up transient (simulate.py, tests/test_physics.py).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from .constants import OBSERVATION_ARC_RAD
from .dynamics import N_STATES, N_UNKNOWNS, Model, equilibrium_expression
from .integrators import pieces, rk4_interval


def _settle_grid(model: Model, t_data_s: float, settle_orbits: float):
    t_start = t_data_s - settle_orbits * model.period_s
    count = max(1, int(math.ceil(settle_orbits * 2 * math.pi / OBSERVATION_ARC_RAD)))
    return pieces(model.case, np.linspace(t_start, t_data_s, count + 1))


def settle_functions(model: Model, t_data_s: float, settle_orbits: float, steps: int):
    """(settled(p) -> x at t_data_s, settled_jac(p) -> (x, dx/dp 8 x 9)), both one CasADi call.

    The Jacobian is carried forward with the state (S' = A S + B by forward directional
    derivatives inside each SX interval), not by differentiating the MX loop afterwards.
    """
    p = ca.MX.sym("p", N_UNKNOWNS)
    ps = ca.SX.sym("p", N_UNKNOWNS)
    x_eq = ca.Function("x_eq", [ps], [equilibrium_expression(model, ps[0:3])])
    x_eq_jac = ca.Function("x_eq_jac", [ps], [ca.jacobian(equilibrium_expression(model, ps[0:3]), ps)])
    if settle_orbits <= 0:
        return ca.Function("settled", [p], [x_eq(p)]), ca.Function("settled_jac", [p], [x_eq(p), x_eq_jac(p)])
    grid = _settle_grid(model, t_data_s, settle_orbits)
    k = len(grid.lit)
    interval = rk4_interval(model, steps)
    args = (ca.DM(grid.t[:-1]).T, None, ca.repmat(p, 1, k), ca.DM(np.diff(grid.t)).T, ca.DM(grid.lit).T)

    acc = interval.mapaccum("settle", k, [1], [0])
    x_path = acc(args[0], x_eq(p), args[2], args[3], args[4])
    settled = ca.Function("settled", [p], [x_path[:, -1]], ["p"], ["x"])

    t0, dt, lit = ca.SX.sym("t0"), ca.SX.sym("dt"), ca.SX.sym("lit")
    aug = ca.SX.sym("aug", N_STATES * (1 + N_UNKNOWNS))
    x0, sens = aug[:N_STATES], ca.reshape(aug[N_STATES:], N_STATES, N_UNKNOWNS)
    xf = interval(t0, x0, ps, dt, lit)
    seeds = ca.vertcat(sens, ca.SX.eye(N_UNKNOWNS))
    sens_f = ca.jtimes(xf, ca.vertcat(x0, ps), seeds)
    step = ca.Function("settle_aug", [t0, aug, ps, dt, lit], [ca.vertcat(xf, ca.vec(sens_f))])
    aug0 = ca.vertcat(x_eq(p), ca.vec(x_eq_jac(p)))
    aug_path = step.mapaccum("settle_sens", k, [1], [0])(args[0], aug0, args[2], args[3], args[4])
    last = aug_path[:, -1]
    settled_jac = ca.Function("settled_jac", [p], [last[:N_STATES], ca.reshape(last[N_STATES:], N_STATES, N_UNKNOWNS)], ["p"], ["x", "dx_dp"])
    return settled, settled_jac
