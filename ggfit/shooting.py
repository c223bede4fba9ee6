"""Direct multiple shooting: one weighted nonlinear least-squares problem handed to IPOPT.

Unknowns: the chosen physical unknowns theta (scaled by UNKNOWN_SCALES), the node states as
deviations from a reference trajectory (scaled by STATE_SCALES), and with the `free` initial
state the first node as well; with `steady` the first node is the model's own equilibrium for
the current alpha, `settle_orbits` before the data. Constraints close the gaps between
intervals; residuals are (reading - prediction) / sigma. The Gauss-Newton Hessian J'J of the
residuals goes to IPOPT as `hess_lag`; the exact Hessian is available as a check.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .dynamics import N_STATES, N_UNKNOWNS, Model
from .grid import Grid
from .integrators import rk4_interval, rk4_interval_jacobian
from .measurements import Readings, prediction_function
from .settle import settle_functions
from .unknowns import STATE_SCALES, UNKNOWN_SCALES, Prior

INITIAL_STATES = ("steady", "free")


@dataclass(frozen=True)
class ShootingOptions:
    """Discretization and solver settings (values, not mutation)."""

    steps_per_interval: int = 3  # RK4 steps per <= 0.3 rad interval: < 2e-4 deg error (tests)
    settle_orbits: float = 20.0  # unobserved orbits before the data for `steady` (< 0.001 deg transient)
    hessian: str = "gauss-newton"  # or "exact"
    linear_solver: str = "mumps"
    max_iter: int = 100
    tol: float = 1e-3  # IPOPT scaled dual infeasibility; tighter (1e-6) moves the unknowns by < 1e-4 of their standard errors (case I)
    map_mode: str = "serial"

    def __post_init__(self):
        if self.hessian not in ("gauss-newton", "exact"):
            raise ValueError(f"hessian must be 'gauss-newton' or 'exact', not {self.hessian!r}")


@dataclass(frozen=True)
class ShootingProblem:
    """Built once per geometry, schedule and choice of unknowns; solved for any data on it."""

    model: Model
    grid: Grid
    readings: Readings
    selection: tuple
    initial_state: str
    prior: Prior
    options: ShootingOptions
    solver: ca.Function
    nodes: ca.Function  # (w, P) -> X (8 x N)
    params: ca.Function  # (w, P) -> p (9)
    residuals: ca.Function  # (w, P) -> r (readings, then prior)
    n_theta: int
    n_w: int
    n_g: int

    def pack(self, values, sigmas, p_base, x_ref, prior_mean=None) -> np.ndarray:
        """The problem's parameter vector P."""
        pm = np.asarray(self.prior.mean if prior_mean is None else prior_mean, dtype=float)
        return np.r_[values, 1.0 / np.asarray(sigmas), p_base, np.asarray(x_ref, dtype=float).ravel(), pm]  # x_ref (N, 8)


def build_problem(model: Model, grid: Grid, readings: Readings, selection, initial_state: str = "steady", prior: Prior = Prior(), options: ShootingOptions = ShootingOptions()) -> ShootingProblem:
    if initial_state not in INITIAL_STATES:
        raise ValueError(f"initial_state must be one of {INITIAL_STATES}, not {initial_state!r}")
    selection = tuple(selection)
    n_nodes = len(grid.t_s)
    n_theta = len(selection)
    n_read = readings.count
    n_prior = len(prior.index)

    y = ca.MX.sym("y", n_read)
    inv_sigma = ca.MX.sym("inv_sigma", n_read)
    p_base = ca.MX.sym("p_base", N_UNKNOWNS)
    x_ref = ca.MX.sym("x_ref", N_STATES * n_nodes)
    prior_mean = ca.MX.sym("prior_mean", n_prior)
    big_p = ca.vertcat(y, inv_sigma, p_base, x_ref, prior_mean)
    x_ref_m = ca.reshape(x_ref, N_STATES, n_nodes)

    theta = ca.MX.sym("theta", len(selection))
    xi = ca.MX.sym("xi", N_STATES * n_nodes)  # node 0 included; `steady` ties it to the settled state
    w = ca.vertcat(theta, xi)

    select = np.zeros((N_UNKNOWNS, len(selection)))
    for col, i in enumerate(selection):
        select[i, col] = UNKNOWN_SCALES[i]
    p_full = p_base + ca.DM(select) @ theta
    scale = ca.DM(STATE_SCALES)
    x_all = x_ref_m + ca.repmat(scale, 1, n_nodes) * ca.reshape(xi, N_STATES, n_nodes)
    x_rest = x_all[:, 1:]

    interval = rk4_interval(model, options.steps_per_interval)
    count = n_nodes - 1
    t_nodes = ca.DM(grid.t_s).T
    interval_args = (t_nodes[:, :-1], x_all[:, :-1], ca.repmat(p_full, 1, count), ca.DM(np.diff(grid.t_s)).T, ca.DM(grid.lit).T)
    x_end = interval.map(count, options.map_mode)(*interval_args)
    gaps = ca.vec((x_end - x_rest) / ca.repmat(scale, 1, count))
    _, a_s, b_s = _scaled_interval_with_jacobians(model, options.steps_per_interval).map(count, options.map_mode)(*interval_args)
    jac_gaps = _gap_jacobian(a_s, b_s, select, count)
    if initial_state == "steady":
        settled, settled_jac = settle_functions(model, float(grid.t_s[0]), options.settle_orbits, options.steps_per_interval)
        tie = (x_all[:, 0] - settled(p_full)) / scale
        _, dx0_dp = settled_jac(p_full)
        tie_jac = ca.horzcat(-ca.diag(1.0 / scale) @ dx0_dp @ ca.DM(select), ca.MX.eye(N_STATES), ca.MX(N_STATES, N_STATES * count))
        gaps = ca.vertcat(tie, gaps)
        jac_gaps = ca.vertcat(tie_jac, jac_gaps)

    preds = []
    for group, idx in zip(readings.groups, grid.group_nodes):
        h = prediction_function(model, group.key).map(len(idx))
        preds.append(ca.vec(h(ca.DM(group.t_s).T, x_all[:, list(map(int, idx))])))
    residual = (y - ca.vertcat(*preds)) * inv_sigma
    if n_prior:
        inv_prior = ca.DM(1.0 / np.asarray(prior.sigma))
        residual = ca.vertcat(residual, (p_full[list(prior.index)] - prior_mean) * inv_prior)
    objective = 0.5 * ca.sumsqr(residual)

    nlp = {"x": w, "p": big_p, "f": objective, "g": gaps}
    opts = {
        "ipopt.print_level": int(__import__("os").environ.get("GGFIT_IPOPT_PRINT", "0")),
        "ipopt.sb": "yes",
        "print_time": False,
        "calc_lam_p": False,  # no multipliers are used: each would cost one more Jacobian
        "calc_lam_x": False,
        "ipopt.tol": options.tol,
        "ipopt.max_iter": options.max_iter,
        "ipopt.linear_solver": options.linear_solver,
    }
    if options.hessian == "gauss-newton":
        jac = ca.jacobian(residual, w)
        sigma_f = ca.MX.sym("sigma_f")
        lam_g = ca.MX.sym("lam_g", gaps.shape[0])
        opts["hess_lag"] = ca.Function(
            "nlp_hess_l", {"x": w, "p": big_p, "lam_f": sigma_f, "lam_g": lam_g, "hess_gamma_x_x": sigma_f * ca.triu(jac.T @ jac)},
            ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"],
        )
    opts["jac_g"] = ca.Function("nlp_jac_g", [w, big_p], [gaps, jac_gaps], ["x", "p"], ["g", "jac_g_x"])
    solver = ca.nlpsol("ms_fit", "ipopt", nlp, opts)
    return ShootingProblem(
        model=model, grid=grid, readings=readings, selection=selection, initial_state=initial_state, prior=prior, options=options,
        solver=solver,
        nodes=ca.Function("nodes", [w, big_p], [x_all]),
        params=ca.Function("params", [w, big_p], [p_full]),
        residuals=ca.Function("residuals", [w, big_p], [residual]),
        n_theta=n_theta, n_w=int(w.shape[0]), n_g=int(gaps.shape[0]),
    )


def _scaled_interval_with_jacobians(model: Model, steps: int) -> ca.Function:
    """(t0, x0, p, dt, lit) -> (x_end / S, S^-1 dF/dx0 S, S^-1 dF/dp diag(UNKNOWN_SCALES)), one SX function."""
    t0, dt, lit = ca.SX.sym("t0"), ca.SX.sym("dt"), ca.SX.sym("lit")
    x0, p = ca.SX.sym("x0", N_STATES), ca.SX.sym("p", N_UNKNOWNS)
    inv_s = ca.diag(ca.DM(1.0 / STATE_SCALES))
    xf, dx, dp = rk4_interval_jacobian(model, steps)(t0, x0, p, dt, lit)
    a = inv_s @ dx @ ca.diag(ca.DM(STATE_SCALES))
    b = inv_s @ dp @ ca.diag(ca.DM(UNKNOWN_SCALES))
    return ca.Function("interval_scaled", [t0, x0, p, dt, lit], [inv_s @ xf, a, b])


def _gap_jacobian(a_s, b_s, select, count):
    """The block-banded Jacobian of the scaled gaps, assembled from the interval Jacobians.

    Rows: gap k = F(X_k)/S - X_{k+1}/S. Columns: theta, xi_0 .. xi_{N-1}.
    CasADi's own colouring would sweep every interval once per colour; this sweeps once.
    """
    a_blocks = ca.horzsplit(a_s, N_STATES)
    jac_theta = ca.vertcat(*ca.horzsplit(b_s, N_UNKNOWNS)) @ ca.DM((select != 0).astype(float))
    size = N_STATES * count
    jac_xi = ca.horzcat(ca.diagcat(*a_blocks), ca.MX(size, N_STATES)) - ca.horzcat(ca.MX(size, N_STATES), ca.MX.eye(size))
    return ca.horzcat(jac_theta, jac_xi)


@dataclass(frozen=True)
class RawSolution:
    w: np.ndarray
    x_nodes: np.ndarray  # (N, 8)
    params: np.ndarray  # (9,)
    residuals: np.ndarray
    cost: float
    iterations: int
    success: bool
    status: str
    wall_s: float
    max_gap: float


def solve(problem: ShootingProblem, big_p: np.ndarray, w0: np.ndarray | None = None) -> RawSolution:
    """Run IPOPT from w0 (zeros: the reference trajectory and the base parameters)."""
    w0 = np.zeros(problem.n_w) if w0 is None else w0
    start = time.perf_counter()
    sol = problem.solver(x0=w0, p=big_p, lbg=0.0, ubg=0.0)
    wall = time.perf_counter() - start
    stats = problem.solver.stats()
    w = np.array(sol["x"]).ravel()
    g = np.array(sol["g"]).ravel()
    return RawSolution(
        w=w,
        x_nodes=np.array(problem.nodes(w, big_p)).T,
        params=np.array(problem.params(w, big_p)).ravel(),
        residuals=np.array(problem.residuals(w, big_p)).ravel(),
        cost=float(sol["f"]),
        iterations=int(stats.get("iter_count", -1)),
        success=bool(stats.get("success", False)),
        status=str(stats.get("return_status", "unknown")),
        wall_s=wall,
        max_gap=float(np.max(np.abs(g))) if g.size else 0.0,
    )
