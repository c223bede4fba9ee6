"""The `steady` initial state: the model carried from its equilibrium through unobserved orbits.

The paper analyses the steady motion set by the disturbances, so the state at the first reading is a function
of the unknowns alone: the undisturbed equilibrium for alpha `settle_orbits` before the data, integrated on
<= 0.3 rad pieces (the slowest mode's time constant is 2.4 orbits: 20 orbits leave about 0.001 deg).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ggfit.model.compiled import Kernels, kernels
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.dynamics import N_STATES, Model
from ggfit.model.equilibrium import equilibrium_expression
from ggfit.model.unknowns import THETA_DS
from ggfit.simulation.integrators import Stepping, accumulate, interval, interval_variational, pieces

FINE_ORBITS = 8.0  # the last orbits of the settle use the fit's own steps
COARSE_STEPS = 1  # RK4 steps per <= 0.3 rad interval before that (its error decays with the modes: < 0.001 deg)


def settle_functions(model: Model, t_data_s: float, settle_orbits: float, stepping: Stepping,
                     kern: Kernels | None = None):
    """(settled(p) -> x at t_data_s, settled_jac(p) -> (x, dx/dp 8 x 9 or 10)), each one CasADi call.

    The first orbits take COARSE_STEPS RK4 steps per interval, the last FINE_ORBITS the fit's `stepping`; the
    Jacobian is carried by the variational steps from [0 | dx_eq/dp] (the exact derivative of the discrete map).
    """
    return (settle_function(model, t_data_s, settle_orbits, stepping, kern, jacobian=False),
            settle_function(model, t_data_s, settle_orbits, stepping, kern, jacobian=True))


def settle_function(model: Model, t_data_s: float, settle_orbits: float, stepping: Stepping,
                    kern: Kernels | None = None, jacobian: bool = False):
    """One of `settle_functions`, built alone (kept on the model): settled_jac if jacobian, else settled."""
    kern = kernels(model) if kern is None else kern
    key = ("settle", jacobian, float(t_data_s), float(settle_orbits), stepping, FINE_ORBITS, COARSE_STEPS, kern.key)
    return model.memo.get(key, lambda: _build(model, t_data_s, settle_orbits, stepping, kern, jacobian))


def _build(model: Model, t_data_s: float, settle_orbits: float, stepping: Stepping, kern: Kernels, jacobian: bool):
    sym = kern.sym
    n_p = model.n_unknowns
    p = ca.MX.sym("p", n_p)
    ps = ca.SX.sym("p", n_p)
    eq = equilibrium_expression(model, ps[0:3], ps[THETA_DS] if n_p > THETA_DS else 0.0)
    x_eq = ca.Function("x_eq", [ps], [eq])
    x_eq_jac = ca.Function("x_eq_jac", [ps], [ca.jacobian(eq, ps)])
    if settle_orbits <= 0:
        if jacobian:
            return ca.Function("settled_jac", [p], [x_eq(p), x_eq_jac(p)])
        return ca.Function("settled", [p], [x_eq(p)])
    count = max(1, math.ceil(settle_orbits * 2 * math.pi / OBSERVATION_ARC_RAD))
    grid = pieces(model.case, np.linspace(t_data_s - settle_orbits * model.period_s, t_data_s, count + 1))
    split = int(np.searchsorted(grid.t[:-1], t_data_s - FINE_ORBITS * model.period_s))  # the fine part's first
    parts = [(slice(0, split), Stepping("rk4", COARSE_STEPS)), (slice(split, len(grid.lit)), stepping)]
    parts = [(sl, n) for sl, n in parts if sl.stop > sl.start]

    def sweep(step_of, start, tag):
        x = start
        for sl, n in parts:
            path = accumulate(step_of(n), f"{tag}_{n.scheme}{n.steps}", grid.t[sl], x, p, np.diff(grid.t)[sl],
                              grid.lit[sl])
            x = path[:, -1]
        return x

    if not jacobian:
        return ca.Function("settled", [p], [sweep(lambda n: interval(model, n, kernels=kern), x_eq(p), "settle")],
                           ["p"], ["x"])

    def augmented(n):
        t0, dt, lit, pa = sym.sym("t0"), sym.sym("dt"), sym.sym("lit"), sym.sym("p", n_p)
        aug = sym.sym("aug", N_STATES * (1 + n_p))
        x0, sens = aug[:N_STATES], ca.reshape(aug[N_STATES:], N_STATES, n_p)
        xf, sf = interval_variational(model, n, kern)(t0, x0, ca.horzcat(sym(N_STATES, N_STATES), sens), pa, dt, lit)
        return ca.Function("settle_aug", [t0, aug, pa, dt, lit], [ca.vertcat(xf, ca.vec(sf[:, N_STATES:]))])

    last = sweep(augmented, ca.vertcat(x_eq(p), ca.vec(x_eq_jac(p))), "settle_sens")
    return ca.Function("settled_jac", [p], [last[:N_STATES], ca.reshape(last[N_STATES:], N_STATES, n_p)], ["p"],
                       ["x", "dx_dp"])
