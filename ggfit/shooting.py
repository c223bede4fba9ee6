"""Direct multiple shooting: one weighted nonlinear least-squares problem handed to IPOPT.

Unknowns: the chosen physical unknowns theta (scaled by ALL_UNKNOWN_SCALES), the node states as
deviations from a reference trajectory (scaled by STATE_SCALES), and with the `free` initial
state the first node as well; with `steady` the first node is the model's own equilibrium for
the current alpha, `settle_orbits` before the data. Constraints close the gaps between
intervals; residuals are (reading - prediction) / sigma. The Gauss-Newton Hessian J'J of the
residuals goes to IPOPT as `hess_lag`; the exact Hessian is available as a check.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .compiled import kernels
from .dynamics import N_STATES, Model
from .grid import Grid
from .integrators import rk4_interval, rk4_interval_jacobian
from .measurements import Readings, prediction_function
from .settle import settle_functions
from .unknowns import ALL_UNKNOWN_SCALES, STATE_SCALES, Prior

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
    constr_viol_tol: float = 1e-7  # IPOPT's gap tolerance, inside the fit's 1e-6 test: a fit started near its solution stops after 1-2 iterations otherwise with gaps of 1e-5
    nlp_scaling: str = "none"  # unknowns are order one by construction; IPOPT's gradient-based scaling left the case I fit unchanged and cost one more Jacobian

    def __post_init__(self):
        if self.hessian not in ("gauss-newton", "exact"):
            raise ValueError(f"hessian must be 'gauss-newton' or 'exact', not {self.hessian!r}")


@dataclass(frozen=True)
class Record:
    """One record's share of a problem: its model (geometry), node grid and readings."""

    model: Model
    grid: Grid
    readings: Readings


@dataclass(frozen=True)
class ShootingProblem:
    """Built once per geometry, schedule and choice of unknowns; solved for any data on it.

    Several records (different geometries) share the unknowns theta; each has its own nodes
    and its own initial state (the paper's figure 8). One record is the ordinary fit.
    """

    records: tuple
    selection: tuple
    initial_state: str
    prior: Prior
    options: ShootingOptions
    solver: ca.Function
    jac_g: _KeepLast  # IPOPT's constraint Jacobian; keeps the interval Jacobians of its last point
    nodes: ca.Function  # (w, P) -> X (8 x N) per record
    params: ca.Function  # (w, P) -> p (the model's 9 or 10)
    residuals: ca.Function  # (w, P) -> r (readings of each record in turn, then prior)
    n_theta: int
    n_w: int
    n_g: int

    @property
    def model(self) -> Model:
        return self.records[0].model

    @property
    def grid(self) -> Grid:
        return self.records[0].grid

    @property
    def readings(self) -> Readings:
        return self.records[0].readings

    def pack(self, values, sigmas, p_base, x_ref, prior_mean=None) -> np.ndarray:
        """The parameter vector P of a one-record problem; x_ref (N, 8)."""
        return self.pack_joint([(values, sigmas, x_ref)], p_base, prior_mean)

    def pack_joint(self, data, p_base, prior_mean=None) -> np.ndarray:
        """P from [(values, sigmas, x_ref (N, 8)) per record], the base unknowns and the prior mean."""
        if len(data) != len(self.records):
            raise ValueError(f"{len(self.records)} records in the problem, {len(data)} given")
        pm = np.asarray(self.prior.mean if prior_mean is None else prior_mean, dtype=float)
        parts = [np.asarray(p_base, dtype=float), pm]
        for values, sigmas, x_ref in data:
            parts += [values, 1.0 / np.asarray(sigmas), np.asarray(x_ref, dtype=float).ravel()]
        return np.concatenate(parts)


@dataclass(frozen=True)
class _Block:
    params: tuple  # (y, inv_sigma, x_ref) symbols
    xi: ca.MX
    x_all: ca.MX
    gaps: ca.MX
    gaps_from_jacobian: ca.MX  # equal to gaps, computed by the Jacobian's own sweep
    jac_theta: ca.MX
    jac_xi: ca.MX
    residual: ca.MX
    interval_jacobians: tuple  # (S^-1 A S, S^-1 B D) of every interval, and dx0/dp of the settle (steady)


def _record_block(record: Record, p_full, select, initial_state: str, options: ShootingOptions, tag: str) -> _Block:
    """Nodes, gap constraints with their Jacobian, and weighted residuals of one record."""
    model, grid, readings = record.model, record.grid, record.readings
    n_nodes = len(grid.t_s)
    y = ca.MX.sym(f"y{tag}", readings.count)
    inv_sigma = ca.MX.sym(f"inv_sigma{tag}", readings.count)
    x_ref = ca.MX.sym(f"x_ref{tag}", N_STATES * n_nodes)
    xi = ca.MX.sym(f"xi{tag}", N_STATES * n_nodes)  # node 0 included; `steady` ties it to the settled state
    scale = ca.DM(STATE_SCALES)
    x_all = ca.reshape(x_ref, N_STATES, n_nodes) + ca.repmat(scale, 1, n_nodes) * ca.reshape(xi, N_STATES, n_nodes)

    count = n_nodes - 1
    kern = kernels(model, allow_compile=options.hessian == "gauss-newton")  # the exact Hessian differentiates the intervals twice: SX
    interval = rk4_interval(model, options.steps_per_interval, kernels=kern)
    args = (ca.DM(grid.t_s[:-1]).T, x_all[:, :-1], ca.repmat(p_full, 1, count), ca.DM(np.diff(grid.t_s)).T, ca.DM(grid.lit).T)
    x_end = interval.map(count, options.map_mode)(*args)
    gaps = ca.vec((x_end - x_all[:, 1:]) / ca.repmat(scale, 1, count))
    x_end_j, a_s, b_s = _scaled_interval_with_jacobians(model, options.steps_per_interval, kern).map(count, options.map_mode)(*args)
    gaps_j = ca.vec((x_end_j - x_all[:, 1:]) / ca.repmat(scale, 1, count))  # the same gaps, from the Jacobian sweep (jac_g sweeps once)
    jac_theta, jac_xi = _gap_jacobian(a_s, b_s, select, count, model.n_unknowns)
    kept = (a_s, b_s)
    if initial_state == "steady":
        settled, settled_jac = settle_functions(model, float(grid.t_s[0]), options.settle_orbits, options.steps_per_interval, kern)
        tie = (x_all[:, 0] - settled(p_full)) / scale
        x0_j, dx0_dp = settled_jac(p_full)
        kept = (a_s, b_s, dx0_dp)
        gaps = ca.vertcat(tie, gaps)
        gaps_j = ca.vertcat((x_all[:, 0] - x0_j) / scale, gaps_j)
        jac_theta = ca.vertcat(-ca.diag(1.0 / scale) @ dx0_dp @ ca.DM(select), jac_theta)
        jac_xi = ca.vertcat(ca.horzcat(ca.MX.eye(N_STATES), ca.MX(N_STATES, N_STATES * count)), jac_xi)

    preds = []
    for group, idx in zip(readings.groups, grid.group_nodes):
        h = prediction_function(model, group.key).map(len(idx))
        preds.append(ca.vec(h(ca.DM(group.t_s).T, x_all[:, list(map(int, idx))])))
    residual = (y - ca.vertcat(*preds)) * inv_sigma
    return _Block((y, inv_sigma, x_ref), xi, x_all, gaps, gaps_j, jac_theta, jac_xi, residual, kept)


def build_problem(model: Model, grid: Grid, readings: Readings, selection, initial_state: str = "steady", prior: Prior = Prior(), options: ShootingOptions = ShootingOptions()) -> ShootingProblem:
    """The one-record problem."""
    return build_joint_problem([Record(model, grid, readings)], selection, initial_state, prior, options)


def build_joint_problem(records, selection, initial_state: str = "steady", prior: Prior = Prior(), options: ShootingOptions = ShootingOptions()) -> ShootingProblem:
    """One problem over several records sharing the unknowns (each with its own initial state)."""
    if initial_state not in INITIAL_STATES:
        raise ValueError(f"initial_state must be one of {INITIAL_STATES}, not {initial_state!r}")
    records = tuple(records)
    if not records:
        raise ValueError("at least one record is needed")
    selection = tuple(selection)
    n_theta = len(selection)
    n_p = records[0].model.n_unknowns
    if any(r.model.n_unknowns != n_p for r in records):
        raise ValueError("the records' models must take the same unknowns (all with theta_ds or none)")
    if selection and max(selection) >= n_p:
        raise ValueError(f"unknown index {max(selection)} chosen, but the model takes {n_p} unknowns")
    p_base = ca.MX.sym("p_base", n_p)
    prior_mean = ca.MX.sym("prior_mean", len(prior.index))
    theta = ca.MX.sym("theta", n_theta)
    select = np.zeros((n_p, n_theta))
    for col, i in enumerate(selection):
        select[i, col] = ALL_UNKNOWN_SCALES[i]
    p_full = p_base + ca.DM(select) @ theta

    blocks = [_record_block(r, p_full, select, initial_state, options, f"_{k}") for k, r in enumerate(records)]
    w = ca.vertcat(theta, *(b.xi for b in blocks))
    big_p = ca.vertcat(p_base, prior_mean, *(s for b in blocks for s in b.params))
    gaps = ca.vertcat(*(b.gaps for b in blocks))
    jac_gaps = ca.horzcat(ca.vertcat(*(b.jac_theta for b in blocks)), ca.diagcat(*(b.jac_xi for b in blocks)))
    residual = ca.vertcat(*(b.residual for b in blocks))
    if prior.index:
        inv_prior = ca.DM(1.0 / np.asarray(prior.sigma))
        residual = ca.vertcat(residual, (p_full[list(prior.index)] - prior_mean) * inv_prior)
    objective = 0.5 * ca.sumsqr(residual)

    kept = [m for b in blocks for m in b.interval_jacobians]
    gaps_j = ca.vertcat(*(b.gaps_from_jacobian for b in blocks))
    jac_g = _KeepLast(ca.Function("nlp_jac_g_kept", [w, big_p], [gaps_j, jac_gaps, *kept]))
    if options.hessian == "gauss-newton":
        # IPOPT asks for g at a point, then for its Jacobian there: one sweep gives both.
        gaps = jac_g.gaps_callback(_gaps_sparsity_in_p(blocks, jac_gaps, n_p, len(prior.index), n_theta))(w, big_p)
    nlp = {"x": w, "p": big_p, "f": objective, "g": gaps}
    opts = {
        "ipopt.print_level": int(os.environ.get("GGFIT_IPOPT_PRINT", "0")),
        "ipopt.sb": "yes",
        "print_time": False,
        "calc_lam_p": False,  # no multipliers are used: each would cost one more Jacobian
        "calc_lam_x": False,
        "ipopt.tol": options.tol,
        "ipopt.constr_viol_tol": options.constr_viol_tol,
        "ipopt.max_iter": options.max_iter,
        "ipopt.linear_solver": options.linear_solver,
        "ipopt.nlp_scaling_method": options.nlp_scaling,
    }
    if options.hessian == "gauss-newton":
        jac = ca.jacobian(residual, w)
        sigma_f = ca.MX.sym("sigma_f")
        lam_g = ca.MX.sym("lam_g", gaps.shape[0])
        opts["hess_lag"] = ca.Function(
            "nlp_hess_l", {"x": w, "p": big_p, "lam_f": sigma_f, "lam_g": lam_g, "hess_gamma_x_x": sigma_f * ca.triu(jac.T @ jac)},
            ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"],
        )
    opts["jac_g"] = jac_g
    solver = ca.nlpsol("ms_fit", "ipopt", nlp, opts)
    return ShootingProblem(
        records=records, selection=selection, initial_state=initial_state, prior=prior, options=options,
        solver=solver, jac_g=jac_g,
        nodes=ca.Function("nodes", [w, big_p], [b.x_all for b in blocks]),
        params=ca.Function("params", [w, big_p], [p_full]),
        residuals=ca.Function("residuals", [w, big_p], [residual]),
        n_theta=n_theta, n_w=int(w.shape[0]), n_g=int(gaps.shape[0]),
    )


def _scaled_interval_with_jacobians(model: Model, steps: int, kern) -> ca.Function:
    """(t0, x0, p, dt, lit) -> (x_end, S^-1 dF/dx0 S, S^-1 dF/dp diag(ALL_UNKNOWN_SCALES)), one function."""
    sym = kern.sym
    t0, dt, lit = sym.sym("t0"), sym.sym("dt"), sym.sym("lit")
    x0, p = sym.sym("x0", N_STATES), sym.sym("p", model.n_unknowns)
    inv_s = ca.diag(ca.DM(1.0 / STATE_SCALES))
    xf, dx, dp = rk4_interval_jacobian(model, steps, kernels=kern)(t0, x0, p, dt, lit)
    a = inv_s @ dx @ ca.diag(ca.DM(STATE_SCALES))
    b = inv_s @ dp @ ca.diag(ca.DM(ALL_UNKNOWN_SCALES[: model.n_unknowns]))
    return ca.Function("interval_scaled", [t0, x0, p, dt, lit], [xf, a, b])


def _gaps_sparsity_in_p(blocks, jac_gaps, n_p: int, n_prior: int, n_theta: int) -> ca.Sparsity:
    """Structure of dg/dP, P = (p_base, prior_mean, then y, inv_sigma, x_ref per record): x_ref enters as xi does."""
    n_g = jac_gaps.shape[0]
    parts, column = [ca.Sparsity.dense(n_g, n_p), ca.Sparsity(n_g, n_prior)], n_theta
    for b in blocks:
        n_read, n_x = b.params[0].shape[0], b.xi.shape[0]
        parts += [ca.Sparsity(n_g, 2 * n_read), jac_gaps[:, column:column + n_x].sparsity()]
        column += n_x
    return ca.horzcat(*parts)


def _gap_jacobian(a_s, b_s, select, count, n_p):
    """The block-banded Jacobian of the scaled gaps, assembled from the interval Jacobians.

    Rows: gap k = F(X_k)/S - X_{k+1}/S. Returns the columns of theta and of xi_0 .. xi_{N-1}.
    CasADi's own colouring would sweep every interval once per colour; this sweeps once.
    """
    a_blocks = ca.horzsplit(a_s, N_STATES)
    jac_theta = ca.vertcat(*ca.horzsplit(b_s, n_p)) @ ca.DM((select != 0).astype(float))
    size = N_STATES * count
    jac_xi = ca.horzcat(ca.diagcat(*a_blocks), ca.MX(size, N_STATES)) - ca.horzcat(ca.MX(size, N_STATES), ca.MX.eye(size))
    return jac_theta, jac_xi


@dataclass(frozen=True)
class RawSolution:
    w: np.ndarray
    x_nodes_all: tuple  # (N, 8) per record
    params: np.ndarray  # (9,) or (10,)
    residuals: np.ndarray
    cost: float
    iterations: int
    success: bool
    status: str
    wall_s: float
    max_gap: float
    interval_jacobians: tuple | None = None  # per record (A (K, 8, 8), B (K, 8, 9 or 10)[, dx0/dp]) at the solution, SI

    @property
    def x_nodes(self) -> np.ndarray:
        """The first (or only) record's node states (N, 8)."""
        return self.x_nodes_all[0]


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
        interval_jacobians=_unscaled_jacobians(problem, w, big_p),
        w=w,
        x_nodes_all=tuple(np.array(x).T for x in _as_list(problem.nodes(w, big_p))),
        params=np.array(problem.params(w, big_p)).ravel(),
        residuals=np.array(problem.residuals(w, big_p)).ravel(),
        cost=float(sol["f"]),
        iterations=int(stats.get("iter_count", -1)),
        success=bool(stats.get("success", False)),
        status=str(stats.get("return_status", "unknown")),
        wall_s=wall,
        max_gap=float(np.max(np.abs(g))) if g.size else 0.0,
    )


class _KeepLast(ca.Callback):
    """IPOPT's jac_g, which also keeps the interval Jacobians it computed at its last point.

    IPOPT's last Jacobian is at the solution, so the covariance needs no second sweep. The
    sweep of the last point is remembered, so g there (`gaps_callback`) and then its Jacobian
    cost one sweep.
    """

    def __init__(self, inner: ca.Function):
        ca.Callback.__init__(self)
        self.inner = inner
        self.last = None
        self._swept = None  # (w, p, outputs) of the last sweep
        self._gaps = None
        self.construct("nlp_jac_g", {})

    def sweep(self, arg):
        """The inner function's outputs at arg = (w, p), from the last sweep if it was there."""
        w, p = np.array(arg[0]).ravel(), np.array(arg[1]).ravel()
        if self._swept is None or not (np.array_equal(self._swept[0], w) and np.array_equal(self._swept[1], p)):
            self._swept = (w, p, self.inner.call(arg))
        return self._swept

    def gaps_callback(self, sparsity_p: ca.Sparsity) -> ca.Callback:
        """g(w, p) from the same sweep (a Callback; its derivatives, never used, by finite differences).

        sparsity_p: the structure of dg/dp, so that nlpsol's set-up need not assume it dense.
        """
        if self._gaps is None:
            self._gaps = _Gaps(self, sparsity_p)
        return self._gaps

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 2

    def get_name_in(self, i):
        return ("x", "p")[i]

    def get_name_out(self, i):
        return ("g", "jac_g_x")[i]

    def get_sparsity_in(self, i):
        return self.inner.sparsity_in(i)

    def get_sparsity_out(self, i):
        return self.inner.sparsity_out(i)

    def eval(self, arg):
        w, p, out = self.sweep(arg)
        self.last = (w, p, out[2:])  # CasADi matrices; converted only if the covariance reads them
        return out[:2]


class _Gaps(ca.Callback):
    """The gaps g(w, p) as the first output of the Jacobian sweep of a `_KeepLast`."""

    def __init__(self, keeper: _KeepLast, sparsity_p: ca.Sparsity):
        ca.Callback.__init__(self)
        self.keeper, self.sparsity_p = keeper, sparsity_p
        self.construct("nlp_gaps", {"enable_fd": True})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        return self.keeper.inner.sparsity_in(i)

    def get_sparsity_out(self, i):
        return self.keeper.inner.sparsity_out(0)

    def has_jac_sparsity(self, oind, iind):
        return True

    def get_jac_sparsity(self, oind, iind, symmetric):
        """The structure of dg/dw (jac_g's) and dg/dp: without it nlpsol's set-up assumes both dense and takes 20 s."""
        return self.keeper.inner.sparsity_out(1) if iind == 0 else self.sparsity_p

    def eval(self, arg):
        return [self.keeper.sweep(arg)[2][0]]


def _unscaled_jacobians(problem: ShootingProblem, w: np.ndarray, big_p: np.ndarray):
    """The kept interval Jacobians in SI, if IPOPT's last Jacobian was at w; else None."""
    last = problem.jac_g.last
    if last is None or not (np.array_equal(last[0], w) and np.array_equal(last[1], big_p)):
        return None
    n_p = problem.model.n_unknowns
    s, d = STATE_SCALES, ALL_UNKNOWN_SCALES[:n_p]
    per_record = 3 if problem.initial_state == "steady" else 2
    out = []
    for k in range(len(problem.records)):
        kept = [np.array(m) for m in last[2][per_record * k: per_record * (k + 1)]]
        a = kept[0].reshape(N_STATES, -1, N_STATES).transpose(1, 0, 2) * s[None, :, None] / s[None, None, :]
        b = kept[1].reshape(N_STATES, -1, n_p).transpose(1, 0, 2) * s[None, :, None] / d[None, None, :]
        out.append((a, b, *kept[2:]))
    return tuple(out)


def _as_list(out):
    return list(out) if isinstance(out, (list, tuple)) else [out]
