"""Direct multiple shooting: one weighted nonlinear least-squares problem handed to IPOPT.

Unknowns: the chosen unknowns (in nominal scales) and the node states as deviations from a reference trajectory
(scaled by STATE_SCALES); with `steady` the first node is tied to the model's settled state (settle.py).
Constraints close the gaps between intervals; residuals are (reading - prediction) / sigma. The Gauss-Newton
Hessian J'J goes to IPOPT as `hess_lag`; the exact Hessian is available as a check.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from ggfit.estimation.grid import Discretization
from ggfit.estimation.measurements import predicted_readings
from ggfit.estimation.settle import settle_functions
from ggfit.estimation.solution import Solution
from ggfit.model.compiled import kernels
from ggfit.model.dynamics import N_STATES, Model
from ggfit.model.unknowns import SCALES, STATE_SCALES, Prior
from ggfit.simulation.integrators import Stepping, interval, interval_jacobian
from ggfit.support.runtime import interrupt_signal, progress, solver_call

INITIAL_STATES = ("steady", "free")
MAX_GAP = 1e-6  # largest scaled gap of a converged solution
REFERENCE_READINGS = 140  # the paper's 100 observations of the sun sensors (case I): where `tol` applies as given


class _StopOnInterrupt(ca.Callback):
    """IPOPT's iteration callback: a non-zero answer (a signal arrived) stops the solve at once."""

    def __init__(self, n_x: int, n_g: int, n_p: int):
        ca.Callback.__init__(self)
        self.sizes = {"x": n_x, "lam_x": n_x, "g": n_g, "lam_g": n_g, "lam_p": n_p, "f": 1}
        self.construct("stop_on_interrupt", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ca.nlpsol_out(i)

    def get_name_out(self, i):
        return "stop"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.sizes.get(ca.nlpsol_out(i), 0), 1)

    def eval(self, arg):
        return [1.0 if interrupt_signal() is not None else 0.0]


class _KeepLast(ca.Callback):
    """IPOPT's jac_g, which also keeps the interval Jacobians of its last point (the solution: the covariance needs
    no second sweep). g there (`gaps_callback`) and its Jacobian cost one sweep; all runs on numpy buffers.
    """

    def __init__(self, inner: ca.Function):
        ca.Callback.__init__(self)
        self.inner = inner
        self.last = None
        self._gaps = None
        self._buffer, self._trigger = inner.buffer()
        self._in = [np.zeros(inner.nnz_in(i)) for i in range(inner.n_in())]
        self._out = [np.zeros(inner.nnz_out(j)) for j in range(inner.n_out())]
        for i, a in enumerate(self._in):
            self._buffer.set_arg(i, memoryview(a))
        for j, r in enumerate(self._out):
            self._buffer.set_res(j, memoryview(r))
        self._fresh = False  # whether _out holds the sweep at _in
        self.construct("nlp_jac_g", {})

    def sweep(self, w, p) -> list:
        """The inner function's outputs (nonzeros, numpy) at (w, p), from the last sweep if it was there."""
        if not (self._fresh and np.array_equal(self._in[0], w) and np.array_equal(self._in[1], p)):
            self._in[0][:], self._in[1][:] = w, p
            self._trigger()
            self._fresh = True
        return self._out

    def keep(self) -> None:
        """Remember the point of the last sweep and its kept interval Jacobians (dense, SI scaling aside)."""
        kept = [_dense(self.inner.sparsity_out(j), self._out[j]) for j in range(2, len(self._out))]
        self.last = (self._in[0].copy(), self._in[1].copy(), kept)

    def gaps_callback(self, sparsity_p: ca.Sparsity) -> ca.Callback:
        """g(w, p) from the same sweep; sparsity_p: the structure of dg/dp (else nlpsol assumes it dense)."""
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

    def has_eval_buffer(self):
        return True

    def eval_buffer(self, arg, res):
        out = self.sweep(np.frombuffer(arg[0], dtype=float), np.frombuffer(arg[1], dtype=float))
        self.keep()
        for j in (0, 1):
            if res[j] is not None:  # an output nobody asked for has no buffer
                np.frombuffer(res[j], dtype=float)[:] = out[j]
        return 0


def _dense(sparsity: ca.Sparsity, nonzeros: np.ndarray) -> np.ndarray:
    """The dense matrix of a sparsity pattern and its nonzeros (column-major, as CasADi keeps them)."""
    if sparsity.is_dense():
        return nonzeros.reshape(sparsity.size2(), sparsity.size1()).T.copy()
    rows, cols = sparsity.get_triplet()
    out = np.zeros(sparsity.shape)
    out[rows, cols] = nonzeros
    return out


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
        """The structure of dg/dw (jac_g's) and dg/dp: without it nlpsol's set-up assumes both dense (slow)."""
        return self.keeper.inner.sparsity_out(1) if iind == 0 else self.sparsity_p

    def has_eval_buffer(self):
        return True

    def eval_buffer(self, arg, res):
        out = self.keeper.sweep(np.frombuffer(arg[0], dtype=float), np.frombuffer(arg[1], dtype=float))
        if res[0] is not None:
            np.frombuffer(res[0], dtype=float)[:] = out[0]
        return 0


@dataclass(frozen=True)
class ShootingProblem:
    """Built once per records and choice of unknowns (shared by the records, each with its own nodes and initial
    state); solved for any data on it."""

    records: tuple
    prior: Prior
    solver: ca.Function
    jac_g: _KeepLast  # IPOPT's constraint Jacobian; keeps the interval Jacobians of its last point (dense numpy)
    kept_per_record: tuple  # how many kept matrices each record's block adds to jac_g's outputs
    nodes: ca.Function  # (w, data) -> X (8 x N) per record
    params: ca.Function  # (w, data) -> the model's parameter vector
    residuals: ca.Function  # (w, data) -> r (readings of each record in turn, then prior)
    n_w: int
    stop_on_interrupt: _StopOnInterrupt  # IPOPT's iteration callback, kept alive as long as the solver

    def pack(self, data, x_refs, guess) -> np.ndarray:
        """The NLP's data vector from [(values, sigmas)] and x_ref (N, 8) per record, the guess and the prior mean."""
        parts = [np.asarray(guess, dtype=float), np.asarray(self.prior.mean, dtype=float)]
        for (values, sigmas), x_ref in zip(data, x_refs):
            parts += [values, 1.0 / np.asarray(sigmas), np.asarray(x_ref, dtype=float).ravel()]
        return np.concatenate(parts)


@dataclass(frozen=True)
class _Block:
    data: tuple  # (y, inv_sigma, x_ref) symbols
    xi: ca.MX
    x_all: ca.MX
    gaps: ca.MX
    gaps_from_jacobian: ca.MX  # equal to gaps, computed by the Jacobian's own sweep
    jac_chosen: ca.MX
    jac_xi: ca.MX
    residual: ca.MX
    interval_jacobians: tuple  # (S^-1 A S, S^-1 B D) of every interval, and dx0/dparams of the settle (steady)


def _record_block(record, params, select, initial_state: str, method: MultipleShooting, tag: str) -> _Block:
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
    kern = kernels(model, allow_compile=method.hessian == "gauss-newton")  # the exact Hessian differentiates twice: SX
    step = interval(model, method.stepping, kernels=kern)
    args = (ca.DM(grid.t_s[:-1]).T, x_all[:, :-1], ca.repmat(params, 1, count), ca.DM(np.diff(grid.t_s)).T,
            ca.DM(grid.lit).T)
    x_end = step.map(count, method.map_mode)(*args)
    gaps = ca.vec((x_end - x_all[:, 1:]) / ca.repmat(scale, 1, count))
    x_end_j, a_s, b_s = _scaled_interval_with_jacobians(model, method.stepping, kern).map(count, method.map_mode)(*args)
    gaps_j = ca.vec((x_end_j - x_all[:, 1:]) / ca.repmat(scale, 1, count))  # the same gaps, from the Jacobian sweep
    jac_chosen, jac_xi = _gap_jacobian(a_s, b_s, select, count, model.n_unknowns)
    kept = (a_s, b_s)
    if initial_state == "steady":
        settled, settled_jac = settle_functions(model, float(grid.t_s[0]), method.settle_orbits, method.stepping, kern)
        tie = (x_all[:, 0] - settled(params)) / scale
        x0_j, dx0_dp = settled_jac(params)
        kept = (a_s, b_s, dx0_dp)
        gaps = ca.vertcat(tie, gaps)
        gaps_j = ca.vertcat((x_all[:, 0] - x0_j) / scale, gaps_j)
        jac_chosen = ca.vertcat(-ca.diag(1.0 / scale) @ dx0_dp @ ca.DM(select), jac_chosen)
        jac_xi = ca.vertcat(ca.horzcat(ca.MX.eye(N_STATES), ca.MX(N_STATES, N_STATES * count)), jac_xi)
    residual = (y - predicted_readings(model, grid, readings, x_all)) * inv_sigma
    return _Block((y, inv_sigma, x_ref), xi, x_all, gaps, gaps_j, jac_chosen, jac_xi, residual, kept)


@dataclass(frozen=True, kw_only=True)
class MultipleShooting(Discretization):
    """Direct multiple shooting solved by IPOPT, as a method value (as rockit's MultipleShooting) with its settings.

    Besides the discretization: hessian ("gauss-newton" or "exact"), linear_solver and mumps_pivot_order, max_iter,
    tol, constr_viol_tol, nlp_scaling and print_level are IPOPT's; map_mode is CasADi's map over the intervals.
    """

    name: ClassVar[str] = "multiple-shooting"
    joint: ClassVar[bool] = True  # solves several records sharing the unknowns (figure 8)

    hessian: str = "gauss-newton"  # or "exact"
    linear_solver: str = "mumps"
    mumps_pivot_order: int = 0  # AMD: less CPU than MUMPS's own choice on long records
    max_iter: int = 100
    # IPOPT's tol at REFERENCE_READINGS, scaled by sqrt(readings / REFERENCE_READINGS): the gradient at a given
    # distance from the optimum in standard errors grows as the square root of the readings
    tol: float = 1e-3
    map_mode: str = "serial"
    # IPOPT's gap tolerance, inside MAX_GAP: a warm start otherwise stops with gaps of 1e-5
    constr_viol_tol: float = 1e-7
    nlp_scaling: str = "none"  # unknowns are order one by construction; IPOPT's own scaling cost a Jacobian
    print_level: int = 0  # IPOPT's print level (0 silent .. 12)

    def __post_init__(self):
        super().__post_init__()
        if self.hessian not in ("gauss-newton", "exact"):
            raise ValueError(f"hessian must be 'gauss-newton' or 'exact', not {self.hessian!r}")

    def build(self, records, selection, initial_state: str = "steady", prior: Prior = Prior()) -> ShootingProblem:
        """One problem over the records (each with its own initial state) sharing the chosen unknowns."""
        records = tuple(records)
        n_p = records[0].model.n_unknowns
        guess = ca.MX.sym("guess", n_p)
        prior_mean = ca.MX.sym("prior_mean", len(prior.index))
        chosen = ca.MX.sym("chosen", len(selection))  # the chosen unknowns' changes, in nominal scales
        select = np.zeros((n_p, len(selection)))
        for col, i in enumerate(selection):
            select[i, col] = SCALES[i]
        params = guess + ca.DM(select) @ chosen

        blocks = [_record_block(r, params, select, initial_state, self, f"_{k}") for k, r in enumerate(records)]
        w = ca.vertcat(chosen, *(b.xi for b in blocks))
        data = ca.vertcat(guess, prior_mean, *(s for b in blocks for s in b.data))
        gaps = ca.vertcat(*(b.gaps for b in blocks))
        jac_gaps = ca.horzcat(ca.vertcat(*(b.jac_chosen for b in blocks)), ca.diagcat(*(b.jac_xi for b in blocks)))
        residual = ca.vertcat(*(b.residual for b in blocks))
        if prior.index:
            inv_prior = ca.DM(1.0 / np.asarray(prior.sigma))
            residual = ca.vertcat(residual, (params[list(prior.index)] - prior_mean) * inv_prior)
        kept = [m for b in blocks for m in b.interval_jacobians]
        gaps_j = ca.vertcat(*(b.gaps_from_jacobian for b in blocks))
        jac_g = _KeepLast(ca.Function("nlp_jac_g_kept", [w, data], [gaps_j, jac_gaps, *kept]))
        if self.hessian == "gauss-newton":
            # IPOPT asks for g at a point, then for its Jacobian there: one sweep gives both.
            sparsity = _gaps_sparsity_in_data(blocks, jac_gaps, n_p, len(prior.index), len(selection))
            gaps = jac_g.gaps_callback(sparsity)(w, data)
        nlp = {"x": w, "p": data, "f": 0.5 * ca.sumsqr(residual), "g": gaps}
        opts = {"ipopt.print_level": self.print_level, "ipopt.sb": "yes", "print_time": False,
                "show_eval_warnings": False,  # a NaN at a trial point is IPOPT's to handle: no line per evaluation
                "calc_lam_p": False, "calc_lam_x": False,  # no multipliers are used: each would cost one more Jacobian
                "ipopt.tol": self.tol * math.sqrt(sum(r.readings.count for r in records) / REFERENCE_READINGS),
                "ipopt.constr_viol_tol": self.constr_viol_tol, "ipopt.max_iter": self.max_iter,
                "ipopt.linear_solver": self.linear_solver, "ipopt.nlp_scaling_method": self.nlp_scaling}
        if self.linear_solver == "mumps":
            opts["ipopt.mumps_pivot_order"] = self.mumps_pivot_order
        if self.hessian == "gauss-newton":
            jac = ca.jacobian(residual, w)
            sigma_f = ca.MX.sym("sigma_f")
            lam_g = ca.MX.sym("lam_g", gaps.shape[0])
            opts["hess_lag"] = ca.Function("nlp_hess_l", {"x": w, "p": data, "lam_f": sigma_f, "lam_g": lam_g,
                                                          "hess_gamma_x_x": sigma_f * ca.triu(jac.T @ jac)},
                                           ["x", "p", "lam_f", "lam_g"], ["hess_gamma_x_x"])
        opts["jac_g"] = jac_g
        stop = _StopOnInterrupt(int(w.shape[0]), int(gaps.shape[0]), int(data.shape[0]))
        opts["iteration_callback"] = stop
        return ShootingProblem(records=records, prior=prior, solver=ca.nlpsol("ms_fit", "ipopt", nlp, opts),
                               jac_g=jac_g, kept_per_record=tuple(len(b.interval_jacobians) for b in blocks),
                               nodes=ca.Function("nodes", [w, data], [b.x_all for b in blocks]),
                               params=ca.Function("params", [w, data], [params]),
                               residuals=ca.Function("residuals", [w, data], [residual]), n_w=int(w.shape[0]),
                               stop_on_interrupt=stop)

    def start_jacobians(self, problem: ShootingProblem, data, guess, x_refs):
        """The kept interval Jacobians (SI, per record, as `Solution.jacobians`) at IPOPT's starting point: one sweep
        that IPOPT's first g and Jacobian then reuse. data = [(values, sigmas)] per record."""
        packed = problem.pack(data, x_refs, guess)
        w = np.zeros(problem.n_w)
        problem.jac_g.sweep(w, packed)
        problem.jac_g.keep()
        return _unscaled_jacobians(problem, w, packed)

    def solve(self, problem: ShootingProblem, data, guess, x_refs) -> Solution:
        """Run IPOPT from the reference trajectories x_refs and the guess; data = [(values, sigmas)] per record."""
        packed = problem.pack(data, x_refs, guess)
        start = time.perf_counter()
        progress("solving")
        with solver_call():
            sol = problem.solver(x0=np.zeros(problem.n_w), p=packed, lbg=0.0, ubg=0.0)
        wall = time.perf_counter() - start
        stats = problem.solver.stats()
        w = np.array(sol["x"]).ravel()
        g = np.array(sol["g"]).ravel()
        status = str(stats.get("return_status", "unknown"))
        max_gap = float(np.max(np.abs(g))) if g.size else 0.0
        return Solution(params=np.array(problem.params(w, packed)).ravel(),
                        x_nodes=tuple(np.array(x).T for x in problem.nodes.call([w, packed])),
                        residuals=np.array(problem.residuals(w, packed)).ravel(), cost=float(sol["f"]),
                        iterations=int(stats.get("iter_count", -1)),
                        converged=bool(stats.get("success", False)) and max_gap < MAX_GAP, status=status,
                        message=f"IPOPT: {status}; largest gap {max_gap:.2e} (scaled)", wall_s=wall,
                        jacobians=_unscaled_jacobians(problem, w, packed))


def _scaled_interval_with_jacobians(model: Model, stepping: Stepping, kern) -> ca.Function:
    """(t0, x0, p, dt, lit) -> (x_end, S^-1 dF/dx0 S, S^-1 dF/dp diag(SCALES)), one function."""
    sym = kern.sym
    t0, dt, lit = sym.sym("t0"), sym.sym("dt"), sym.sym("lit")
    x0, p = sym.sym("x0", N_STATES), sym.sym("p", model.n_unknowns)
    inv_s = ca.diag(ca.DM(1.0 / STATE_SCALES))
    xf, dx, dp = interval_jacobian(model, stepping, kernels=kern)(t0, x0, p, dt, lit)
    a = inv_s @ dx @ ca.diag(ca.DM(STATE_SCALES))
    b = inv_s @ dp @ ca.diag(ca.DM(SCALES[: model.n_unknowns]))
    return ca.Function("interval_scaled", [t0, x0, p, dt, lit], [xf, a, b])


def _gaps_sparsity_in_data(blocks, jac_gaps, n_p: int, n_prior: int, n_chosen: int) -> ca.Sparsity:
    """Structure of dg/d(data), data = (guess, prior_mean, then y, inv_sigma, x_ref per record): x_ref enters as xi."""
    n_g = jac_gaps.shape[0]
    parts, column = [ca.Sparsity.dense(n_g, n_p), ca.Sparsity(n_g, n_prior)], n_chosen
    for b in blocks:
        n_read, n_x = b.data[0].shape[0], b.xi.shape[0]
        parts += [ca.Sparsity(n_g, 2 * n_read), jac_gaps[:, column:column + n_x].sparsity()]
        column += n_x
    return ca.horzcat(*parts)


def _gap_jacobian(a_s, b_s, select, count, n_p):
    """The block-banded Jacobian of the scaled gaps F(X_k)/S - X_{k+1}/S from the interval Jacobians (one sweep,
    where CasADi's colouring would sweep once per colour): the columns of the chosen unknowns and of xi_0 .. xi_N-1."""
    a_blocks = ca.horzsplit(a_s, N_STATES)
    jac_chosen = ca.vertcat(*ca.horzsplit(b_s, n_p)) @ ca.DM((select != 0).astype(float))
    size = N_STATES * count
    jac_xi = ca.horzcat(ca.diagcat(*a_blocks), ca.MX(size, N_STATES)) - ca.horzcat(
        ca.MX(size, N_STATES), ca.MX.eye(size))
    return jac_chosen, jac_xi


def _unscaled_jacobians(problem: ShootingProblem, w: np.ndarray, packed: np.ndarray):
    """The kept interval Jacobians in SI, if IPOPT's last Jacobian was at w; else None."""
    last = problem.jac_g.last
    if last is None or not (np.array_equal(last[0], w) and np.array_equal(last[1], packed)):
        return None
    n_p = problem.records[0].model.n_unknowns
    s, d = STATE_SCALES, SCALES[:n_p]
    out, start = [], 0
    for count in problem.kept_per_record:
        kept = last[2][start:start + count]
        start += count
        a = kept[0].reshape(N_STATES, -1, N_STATES).transpose(1, 0, 2) * s[None, :, None] / s[None, None, :]
        b = kept[1].reshape(N_STATES, -1, n_p).transpose(1, 0, 2) * s[None, :, None] / d[None, None, :]
        out.append((a, b, *kept[2:]))
    return tuple(out)
