"""Exact sensitivities of the node states and the readings to the unknowns (the paper's H, exact).

Along a trajectory on the fit's grid, dX_{k+1}/dz = A_k dX_k/dz + B_k dp/dz with A_k, B_k the
Jacobians of the interval map (fixed-step Runge-Kutta), so H is exact for the discretized model (the paper
differenced whole simulations).
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ggfit.estimation.grid import Grid
from ggfit.estimation.measurements import Readings, prediction_function
from ggfit.model.compiled import kernels
from ggfit.model.dynamics import N_STATES, Model
from ggfit.simulation.integrators import Stepping, interval_jacobian


def interval_jacobians(model: Model, grid: Grid, x_nodes: np.ndarray, params: np.ndarray, stepping: Stepping):
    """(A (K, 8, 8), B (K, 8, 9 or 10)): Jacobians of every interval's map along the node states."""
    n, kern = len(grid.t_s), kernels(model)

    def build():
        full = interval_jacobian(model, stepping, kernels=kern)
        t0, x0, p, dt, lit = (kern.sym.sym(n, full.size1_in(i)) for i, n in enumerate(("t0", "x0", "p", "dt", "lit")))
        _, a, b = full(t0, x0, p, dt, lit)
        return ca.Function("interval_jac", [t0, x0, p, dt, lit], [a, b]).map(len(grid.t_s) - 1)

    jac = model.memo.get(("interval_jacobians", stepping, n - 1, kern.key), build)
    a, b = jac(grid.t_s[:-1][None, :], x_nodes[:-1].T, np.tile(params[:, None], (1, n - 1)), np.diff(grid.t_s)[None, :],
               grid.lit[None, :])
    return (np.array(a).reshape(N_STATES, n - 1, N_STATES).transpose(1, 0, 2),
            np.array(b).reshape(N_STATES, n - 1, model.n_unknowns).transpose(1, 0, 2))


def node_sensitivities(model: Model, grid: Grid, x_nodes: np.ndarray, params: np.ndarray, dx0_dz: np.ndarray,
                       dp_dz: np.ndarray, stepping: Stepping, jacobians=None) -> np.ndarray:
    """(N, 8, nz) derivatives of the node states with respect to z; `jacobians` (A, B) if already known."""
    n = len(grid.t_s)
    a, b = interval_jacobians(model, grid, x_nodes, params, stepping) if jacobians is None else jacobians
    out = np.empty((n, N_STATES, dx0_dz.shape[1]))
    out[0] = dx0_dz
    for k in range(n - 1):
        out[k + 1] = a[k] @ out[k] + b[k] @ dp_dz
    return out


def _reading_jacobian_map(model: Model, key: tuple, count: int) -> ca.Function:
    """dh/dx of one group's prediction mapped over its count nodes, built once per (model, group, count)."""

    def build():
        h = prediction_function(model, key)
        t, x = ca.SX.sym("t"), ca.SX.sym("x", N_STATES)
        return ca.Function("dh", [t, x], [ca.jacobian(h(t, x), x)]).map(count)

    return model.memo.get(("reading_jacobian", key, count), build)


def reading_jacobian(model: Model, grid: Grid, readings: Readings, x_nodes: np.ndarray, sens: np.ndarray) -> np.ndarray:
    """(M, nz) derivatives of the predicted scalar readings (rad), in the order of Readings.stacked."""
    rows = []
    for group, idx in zip(readings.groups, grid.group_nodes):
        dh = _reading_jacobian_map(model, group.key, len(idx))
        c = np.array(dh(group.t_s[None, :], x_nodes[idx].T)).reshape(group.dim, len(idx), N_STATES).transpose(1, 0, 2)
        rows.append(np.einsum("kdi,kiz->kdz", c, sens[idx]).reshape(len(idx) * group.dim, -1))
    return np.vstack(rows)


def z_maps(selection, initial_state: str, dx0_dp: np.ndarray, n_unknowns: int):
    """(dx0/dz, dp/dz) for z = (chosen unknowns in SI[, eight initial states]); dx0_dp of the steady start."""
    k = len(selection)
    nz = k + (N_STATES if initial_state == "free" else 0)
    dp = np.zeros((n_unknowns, nz))
    for col, i in enumerate(selection):
        dp[i, col] = 1.0
    if initial_state == "free":
        dx0 = np.zeros((N_STATES, nz))
        dx0[:, k:] = np.eye(N_STATES)
    else:
        dx0 = dx0_dp @ dp
    return dx0, dp
