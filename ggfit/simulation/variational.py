"""A prediction's state and its sensitivity to the unknowns in one sweep (the variational equations, compiled).

The state x and S = dx/dp are stepped by RK4 on the schedule of `integrators.fixed_step_propagate`,
S from dx0/dp of the start and by the derivative of the discrete map (`interval_variational`): the
exact derivative of the propagated state, in place of 2 n_p propagations of central differences. The
steps run in compiled chunks of `CHUNK_STEPS`, so a sweep of months keeps only its output times.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ggfit.model.dynamics import N_STATES, Model
from ggfit.model.equilibrium import equilibrium_expression
from ggfit.model.unknowns import THETA_DS
from ggfit.simulation.integrators import PREDICTION_STEP_S, Stepping, interval_variational, step_schedule

CHUNK_STEPS = 1024  # RK4 steps per compiled call: 17 h of 60-s steps; the last chunk padded with zero-length steps


def start_jacobian(model: Model) -> ca.Function:
    """p -> (x0, dx0/dp): the equilibrium of p (`equilibrium.params_equilibrium`) and its Jacobian (built once)."""

    def build():
        p = ca.SX.sym("p", model.n_unknowns)
        theta = p[THETA_DS] if model.n_unknowns > THETA_DS else 0.0
        x0 = equilibrium_expression(model, p[0:3], theta)
        return ca.Function("steady_start", [p], [x0, ca.jacobian(x0, p)])

    return model.memo.get(("steady_start",), build)


def _chunk(model: Model) -> ca.Function:
    """(t0, x0, s0, p, h, lit) over CHUNK_STEPS steps -> (states, sensitivities) after each step (built once)."""
    step = interval_variational(model, Stepping("rk4", 1))
    return model.memo.get(("variational_chunk", CHUNK_STEPS), lambda: step.mapaccum("sweep", CHUNK_STEPS, [1, 2], [0, 1]))


def propagate_sensitivity(model: Model, x0, s0, t0: float, t_out, params,
                          max_step_s: float = PREDICTION_STEP_S) -> tuple[np.ndarray, np.ndarray]:
    """(x (N, 8), dx/dp (N, 8, n_p)) at t_out from x0 and dx0/dp = s0 at t0, by RK4 on the variational equations."""
    n_p = model.n_unknowns
    params = np.asarray(params, dtype=float)
    starts, h, lit, out_steps = step_schedule(model, t_out, t0, max_step_s)
    chunk = _chunk(model)
    x = np.asarray(x0, dtype=float)
    s = np.hstack([np.zeros((N_STATES, N_STATES)), np.asarray(s0, dtype=float).reshape(N_STATES, n_p)])
    xs, ss = np.empty((len(out_steps), N_STATES)), np.empty((len(out_steps), N_STATES, n_p))
    at_start = out_steps == 0
    xs[at_start], ss[at_start] = x, s[:, N_STATES:]
    total = len(h)
    for first in range(0, total, CHUNK_STEPS):
        n = min(CHUNK_STEPS, total - first)
        t_c, h_c, lit_c = np.full(CHUNK_STEPS, starts[-1]), np.zeros(CHUNK_STEPS), np.zeros(CHUNK_STEPS)
        t_c[:n], h_c[:n], lit_c[:n] = starts[first:first + n], h[first:first + n], lit[first:first + n]
        after_x, after_s = chunk(t_c[None, :], x, s, params, h_c[None, :], lit_c[None, :])
        after_x = np.array(after_x)
        after_s = np.array(after_s).reshape(N_STATES, CHUNK_STEPS, N_STATES + n_p)
        wanted = np.flatnonzero((out_steps > first) & (out_steps <= first + n))
        j = out_steps[wanted] - first - 1  # column of the state after that many steps
        xs[wanted] = after_x[:, j].T
        ss[wanted] = after_s[:, j, N_STATES:].transpose(1, 0, 2)
        x, s = after_x[:, n - 1], after_s[:, n - 1, :]
    return xs, ss


def steady_sensitivity(model: Model, params, t_s, settle_orbits: float) -> tuple[np.ndarray, np.ndarray]:
    """(x (N, 8), dx/dp (N, 8, n_p)) of the steady prediction: from the equilibrium of params settle_orbits before
    t_s[0], like the truth, with the start's own dependence on alpha and theta_ds."""
    params = np.asarray(params, dtype=float)
    t_s = np.asarray(t_s, dtype=float)
    x0, dx0 = (np.array(v) for v in start_jacobian(model)(params))
    t_start = float(t_s[0]) - settle_orbits * model.period_s
    x, d = propagate_sensitivity(model, x0.ravel(), dx0, t_start, np.r_[t_start, t_s], params)
    return x[1:], d[1:]


__all__ = ["CHUNK_STEPS", "propagate_sensitivity", "start_jacobian", "steady_sensitivity"]
