"""Integrators for the model: CVODES for the truth, fixed-step Runge-Kutta (`Stepping`, through
`compiled.kernels`) for the fit and its predictions.

All integrate piecewise between the exact entry and exit times of the cylindrical shadow, the sunlit
fraction held at 0 or 1 on each piece: none steps across the jump in solar torque and bending.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ggfit.model import environment as env
from ggfit.model.cases import Case
from ggfit.model.compiled import Kernels
from ggfit.model.compiled import kernels as model_kernels
from ggfit.model.dynamics import N_STATES, Model
from ggfit.support.arrays import unique_sorted
from ggfit.support.errors import GGFitError
from ggfit.support.runtime import solver_call

# Adams-Moulton with fixed-point iteration: the libration is not stiff (0.6-0.7x the time of BDF, as accurate)
CVODES_OPTIONS = {"abstol": 1e-13, "reltol": 1e-11, "max_num_steps": 200000,
                  "linear_multistep_method": "adams", "nonlinear_solver_iteration": "functional"}
# RK4 steps of at most 60 s: within 2e-5 deg of CVODES over a settle and 24 h of case II (tests/test_physics.py)
PREDICTION_STEP_S = 60.0
_STEP_BLOCK = 512  # a propagation's step count is padded to a multiple of this (zero steps): few Functions built


@dataclass(frozen=True)
class Pieces:
    """A time grid split at the shadow boundaries: piece k runs t[k] -> t[k+1] with lit[k]."""

    t: np.ndarray  # (K+1,) times, s
    lit: np.ndarray  # (K,) 1.0 lit, 0.0 shadow
    output_index: np.ndarray  # indices into t of the requested output times


def pieces(case: Case, t_out, t_start: float | None = None) -> Pieces:
    """Merge the requested times (and an optional earlier start) with the shadow boundaries."""
    t_out = np.asarray(t_out, dtype=float)
    if np.any(np.diff(t_out) < 0):
        raise ValueError("output times must not decrease")
    first = t_out[0] if t_start is None else min(t_start, t_out[0])
    edges = env.shadow_boundaries(case, first, t_out[-1])
    grid = unique_sorted(np.r_[first, t_out, edges])
    mid = 0.5 * (grid[:-1] + grid[1:])
    lit = env.is_sunlit(case, mid).astype(float)
    index = np.searchsorted(grid, t_out)
    return Pieces(t=grid, lit=lit, output_index=index)


@dataclass(frozen=True)
class Tableau:
    """An explicit Runge-Kutta method: nodes c, the lower triangle of a by rows, weights b."""

    c: tuple
    a: tuple
    b: tuple


TABLEAUS = {
    "rk4": Tableau((0.0, 0.5, 0.5, 1.0), ((), (0.5,), (0.0, 0.5), (0.0, 0.0, 1.0)), (1 / 6, 1 / 3, 1 / 3, 1 / 6)),
    # Dormand and Prince (1980), the fifth-order solution (six stages; the embedded error estimate is not used)
    "dp5": Tableau(
        (0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0),
        ((), (1 / 5,), (3 / 40, 9 / 40), (44 / 45, -56 / 15, 32 / 9),
         (19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729),
         (9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656)),
        (35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84),
    ),
}


@dataclass(frozen=True)
class Stepping:
    """How an interval is integrated: `steps` equal steps of the explicit method `scheme` (a key of TABLEAUS)."""

    scheme: str = "rk4"
    steps: int = 1

    def __post_init__(self):
        if self.scheme not in TABLEAUS:
            raise ValueError(f"scheme must be one of {', '.join(TABLEAUS)}, not {self.scheme!r}")
        if self.steps < 1:
            raise ValueError(f"steps must be at least 1, not {self.steps}")

    def __str__(self) -> str:
        return f"{self.steps} {self.scheme} step{'s' if self.steps > 1 else ''}"


def _weighted(terms):
    """sum of w * k over the (w, k) with w != 0."""
    total = None
    for w, k in terms:
        if w != 0.0:
            total = w * k if total is None else total + w * k
    return total


def _steps_of(tab: Tableau, steps: int, f, t, dt, states: list, p, lit) -> list:
    """`states` (the state, then any stepped beside it) after `steps` equal steps of the tableau; f(t, x, p, lit,
    *others) gives their rates (one, or a tuple of one per state)."""
    h = dt / steps
    for _ in range(steps):
        rates = []  # per stage, the rate of each state
        for c, row in zip(tab.c, tab.a):
            shifts = [_weighted(zip(row, [r[i] for r in rates])) for i in range(len(states))]
            at = [y if w is None else y + h * w for y, w in zip(states, shifts)]
            out = f(t + c * h, at[0], p, lit, *at[1:])
            rates.append(out if isinstance(out, tuple) else (out,))
        states = [y + h * _weighted(zip(tab.b, [r[i] for r in rates])) for i, y in enumerate(states)]
        t = t + h
    return states


def _kept(builder):
    """builder(model, stepping, kernels) built once per model (kept on it), stepping and kernels (default: the
    model's, `compiled.kernels`)."""

    @functools.wraps(builder)
    def kept(model: Model, stepping: Stepping, kernels: Kernels | None = None) -> ca.Function:
        kern = model_kernels(model) if kernels is None else kernels
        return model.memo.get((builder.__name__, stepping, kern.key), lambda: builder(model, stepping, kern))

    return kept


@_kept
def interval(model: Model, stepping: Stepping, kernels: Kernels) -> ca.Function:
    """F(t0, x0, p, dt, lit) -> x(t0 + dt) by `stepping.steps` steps of its explicit Runge-Kutta method: an MX
    graph calling the compiled rhs, or (virtual machine) one SX expression."""
    sym = kernels.sym
    t0, x0, p, dt, lit = (sym.sym("t0"), sym.sym("x0", N_STATES), sym.sym("p", model.n_unknowns), sym.sym("dt"),
                          sym.sym("lit"))
    x = _steps_of(TABLEAUS[stepping.scheme], stepping.steps, kernels.rhs, t0, dt, [x0], p, lit)[0]
    return ca.Function("interval", [t0, x0, p, dt, lit], [x], ["t0", "x0", "p", "dt", "lit"], ["xf"])


@_kept
def interval_variational(model: Model, stepping: Stepping, kernels: Kernels) -> ca.Function:
    """V(t0, x0, s0, p, dt, lit) -> (x(t0 + dt), s(t0 + dt)): the method on the state and the variational equations,
    s = [dx/dx0 | dx/dp] (8 x (8 + n_p)) stepped stage by stage with rhs_var: the derivative of the discrete map."""
    sym = kernels.sym
    t0, x0, s0 = sym.sym("t0"), sym.sym("x0", N_STATES), sym.sym("s0", N_STATES, N_STATES + model.n_unknowns)
    p, dt, lit = sym.sym("p", model.n_unknowns), sym.sym("dt"), sym.sym("lit")
    xs, s = _steps_of(TABLEAUS[stepping.scheme], stepping.steps, kernels.rhs_var, t0, dt, [x0, s0], p, lit)
    return ca.Function("interval_var", [t0, x0, s0, p, dt, lit], [xs, s], ["t0", "x0", "s0", "p", "dt", "lit"],
                       ["xf", "sf"])


@_kept
def interval_jacobian(model: Model, stepping: Stepping, kernels: Kernels) -> ca.Function:
    """G(t0, x0, p, dt, lit) -> (x(t0 + dt), dx/dx0, dx/dp) of `interval`, exactly (`interval_variational` from
    [I | 0]): on the VM 109k SX instructions for three RK4 steps, against 281k differentiating the unrolled one."""
    sym, n_p = kernels.sym, model.n_unknowns
    t0, x0, p, dt, lit = sym.sym("t0"), sym.sym("x0", N_STATES), sym.sym("p", n_p), sym.sym("dt"), sym.sym("lit")
    start = ca.horzcat(sym.eye(N_STATES), sym(N_STATES, n_p))
    xs, s = interval_variational(model, stepping, kernels)(t0, x0, start, p, dt, lit)
    return ca.Function("interval_jac", [t0, x0, p, dt, lit], [xs, s[:, :N_STATES], s[:, N_STATES:]],
                       ["t0", "x0", "p", "dt", "lit"], ["xf", "dxf_dx0", "dxf_dp"])


ACCUMULATE_CHUNK = 64  # steps per mapaccum: CasADi builds one of 100 steps or more several times slower


def accumulate(step: ca.Function, name: str, t0, x0, p, dt, lit):
    """(8 x k) states after each of the k intervals: step(t0_i, x_i, p, dt_i, lit_i) -> x_(i+1) in turn, as
    step.mapaccum(name, k, [1], [0]) would give, chained in accumulations of at most ACCUMULATE_CHUNK steps."""
    t0, dt, lit = (np.asarray(a, dtype=float).ravel() for a in (t0, dt, lit))
    k = t0.size
    built = {}
    parts, x = [], x0
    for start in range(0, k, ACCUMULATE_CHUNK):
        stop = min(start + ACCUMULATE_CHUNK, k)
        n = stop - start
        if n not in built:
            built[n] = step.mapaccum(f"{name}_{n}", n, [1], [0])
        path = built[n](ca.DM(t0[start:stop]).T, x, ca.repmat(p, 1, n), ca.DM(dt[start:stop]).T,
                        ca.DM(lit[start:stop]).T)
        parts.append(path)
        x = path[:, -1]
    return ca.horzcat(*parts)


def _cvodes_piece(model: Model) -> ca.Function:
    """CVODES on one piece in normalized time tau in [0, 1]: t = t_a + tau * span (built once per model and options)."""

    def build():
        tau = ca.SX.sym("tau")
        x = ca.SX.sym("x", N_STATES)
        n_p = model.n_unknowns
        q = ca.SX.sym("q", n_p + 3)  # p, t_a, span, lit
        p, t_a, span, lit = q[:n_p], q[n_p], q[n_p + 1], q[n_p + 2]
        ode = span * model.f_lit(t_a + tau * span, x, p, lit)
        # a failure is cvodes_propagate's one line: no CVODES messages, no CasADi warning of a NaN right-hand side
        quiet = {**CVODES_OPTIONS, "disable_internal_warnings": True, "show_eval_warnings": False}
        return ca.integrator("truth_piece", "cvodes", {"t": tau, "x": x, "p": q, "ode": ode}, 0.0, 1.0, quiet)

    return model.memo.get(("cvodes", repr(sorted(CVODES_OPTIONS.items()))), build)


def cvodes_propagate(model: Model, x0, t0: float, t_out, params=None) -> np.ndarray:
    """States at the times t_out (>= t0) from x0 at t0, by CVODES. Returns (len(t_out), 8); a piece CVODES
    cannot integrate (a motion too fast for max_num_steps, a state gone non-finite) raises GGFitError naming it."""
    params = np.zeros(model.n_unknowns) if params is None else np.asarray(params, dtype=float)
    grid = pieces(model.case, t_out, t0)
    if grid.t[0] != t0:
        raise ValueError("t_out must not start before t0")
    piece = _cvodes_piece(model)
    states = [np.asarray(x0, dtype=float)]
    for k, lit in enumerate(grid.lit):
        q = np.r_[params, grid.t[k], grid.t[k + 1] - grid.t[k], lit]
        try:
            with solver_call():
                states.append(np.array(piece(x0=states[-1], p=q)["xf"]).ravel())
        except RuntimeError as exc:
            raise GGFitError(f"the truth's integration (CVODES) failed between t = {grid.t[k]:.6g} s and "
                             f"{grid.t[k + 1]:.6g} s{_cvodes_reason(str(exc))}") from None
        if not np.all(np.isfinite(states[-1])):
            raise GGFitError(f"the truth's integration (CVODES) left a non-finite state at t = {grid.t[k + 1]:.6g} s")
    return np.vstack(states)[grid.output_index]


def _cvodes_reason(message: str) -> str:
    """': CV_TOO_MUCH_WORK (...)' from CasADi's message of a CVODES failure, or '' if it names no flag."""
    flag = re.search(r"CVode returned \"?(CV_[A-Z_]+)", message)
    if flag is None:
        return ""
    meaning = {"CV_TOO_MUCH_WORK": f"more than {CVODES_OPTIONS['max_num_steps']} steps on one piece: the motion is "
                                   "far faster than a libration",
               "CV_FIRST_RHSFUNC_ERR": "the state derivative is not finite at the piece's start",
               "CV_RHSFUNC_FAIL": "the state derivative went non-finite",
               "CV_CONV_FAILURE": "the corrector did not converge",
               "CV_ERR_FAILURE": "the error test failed repeatedly",
               "CV_TOO_MUCH_ACC": "the tolerances cannot be met in double precision"}.get(flag.group(1))
    return f": {flag.group(1)}" + (f" ({meaning})" if meaning else "")


def interval_propagate(model: Model, x0, t_out, params=None, stepping: Stepping = Stepping("rk4", 4)) -> np.ndarray:
    """States at t_out by the fit's kind of fixed step: `stepping` on each piece between grid points, one call each."""
    params = np.zeros(model.n_unknowns) if params is None else np.asarray(params, dtype=float)
    grid = pieces(model.case, t_out)
    step = interval(model, stepping)
    states = [np.asarray(x0, dtype=float)]
    for k, lit in enumerate(grid.lit):
        states.append(np.array(step(grid.t[k], states[-1], params, grid.t[k + 1] - grid.t[k], lit)).ravel())
    return np.vstack(states)[grid.output_index]


def _steps(model: Model, count: int) -> ca.Function:
    """A(t0, x0, p, h, lit) -> (8, count) states after each of `count` RK4 steps (one mapaccum, built once)."""
    kern = model_kernels(model)
    return model.memo.get(("steps", count, kern.key),
                          lambda: interval(model, Stepping("rk4", 1), kernels=kern).mapaccum("steps", count, [1], [0]))


def step_schedule(model: Model, t_out, t0: float, max_step_s: float = PREDICTION_STEP_S):
    """(step start times, step lengths, lit per step, step count before each output time) of a fixed-step sweep."""
    grid = pieces(model.case, t_out, t0)
    if grid.t[0] != t0:
        raise ValueError("t_out must not start before t0")
    spans = np.diff(grid.t)
    per_piece = np.maximum(1, np.ceil(spans / max_step_s)).astype(int)
    total = int(per_piece.sum())
    h = np.repeat(spans / per_piece, per_piece)
    within = np.arange(total) - np.repeat(np.cumsum(per_piece) - per_piece, per_piece)
    starts = np.repeat(grid.t[:-1], per_piece) + within * h
    lit = np.repeat(grid.lit, per_piece)
    return starts, h, lit, np.r_[0, np.cumsum(per_piece)][grid.output_index]


def fixed_step_propagate(model: Model, x0, t0: float, t_out, params=None,
                         max_step_s: float = PREDICTION_STEP_S) -> np.ndarray:
    """(len(t_out), 8) states at the times t_out (>= t0) from x0 at t0, by RK4 in one call: equal steps of at most
    max_step_s on each piece (`step_schedule`), padded with zero-length steps."""
    params = np.zeros(model.n_unknowns) if params is None else np.asarray(params, dtype=float)
    starts_s, h_s, lit_s, out_steps = step_schedule(model, t_out, t0, max_step_s)
    total = len(h_s)
    count = -(-total // _STEP_BLOCK) * _STEP_BLOCK
    end = starts_s[-1] + h_s[-1] if total else t0  # the padding steps, of zero length, sit at the end
    h, starts, lit = np.zeros(count), np.full(count, end), np.zeros(count)
    h[:total], starts[:total], lit[:total] = h_s, starts_s, lit_s
    x0 = np.asarray(x0, dtype=float)
    after = np.array(_steps(model, count)(starts[None, :], x0, params, h[None, :], lit[None, :]))
    states = np.column_stack([x0, after[:, : total]]).T  # row j: the state after j steps
    return states[out_steps]
