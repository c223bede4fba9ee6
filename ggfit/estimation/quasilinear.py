"""The paper's quasilinearization (TN D-5592, eqs. 6-7 and fig. 1), on ggfit's model and record.

Single shooting: one CasADi call from (x0, params) to the node states and predicted readings;
H by finite differences with increments equal to the expected deviations (the nominal scales of
the table of unknowns); dz = (H' Q^-1 H)^-1 H' Q^-1 dy. A step that raises the cost is halved
(up to MAX_HALVINGS times); convergence is claimed only after at least one accepted step, when
the step is below STEP_STDERR standard errors in every unknown and the cost falls by less than
STOP_RELATIVE ("cost stopped falling" at iteration 0 is not convergence).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from ggfit.estimation.grid import Discretization
from ggfit.estimation.measurements import Readings, predicted_readings
from ggfit.estimation.solution import Solution
from ggfit.model.dynamics import N_STATES, Model
from ggfit.model.unknowns import SCALES, STATE_SCALES, Prior
from ggfit.simulation.integrators import Stepping, accumulate, interval

STOP_RELATIVE = 1e-4  # a converged iteration lowers the cost by less than this fraction
STEP_STDERR = 0.05  # and moves every unknown by less than this many standard errors
MAX_HALVINGS = 12  # a step of 2^-12 of the Gauss-Newton step that still raises the cost ends the iteration


def single_shooting_function(model: Model, grid, readings: Readings, stepping: Stepping) -> ca.Function:
    """sim(x0, params) -> (X (8 x N) at the nodes, predicted scalar readings (M) in Readings.stacked order)."""
    x0 = ca.MX.sym("x0", N_STATES)
    params = ca.MX.sym("params", model.n_unknowns)
    rest = accumulate(interval(model, stepping), "propagate", grid.t_s[:-1], x0, params, np.diff(grid.t_s), grid.lit)
    x_all = ca.horzcat(x0, rest)
    y = predicted_readings(model, grid, readings, x_all)
    return ca.Function("single_shooting", [x0, params], [x_all, y], ["x0", "p"], ["x", "y"])


@dataclass(frozen=True)
class QuasilinearProblem:
    record: object  # the one record (fit.RecordProblem): its settle and single-shooting functions
    selection: tuple
    initial_state: str
    prior: Prior


@dataclass(frozen=True, kw_only=True)
class Quasilinearization(Discretization):
    """The paper's iteration as a method value (one record): at most max_iter iterations, and the discretization."""

    name: ClassVar[str] = "quasilinearization"
    joint: ClassVar[bool] = False  # one record only

    max_iter: int = 20

    def build(self, records, selection, initial_state: str = "steady", prior: Prior = Prior()) -> QuasilinearProblem:
        return QuasilinearProblem(records[0], tuple(selection), initial_state, prior)

    def start_jacobians(self, problem: QuasilinearProblem, data, guess, x_refs) -> None:
        """None: the observability test at the guess sweeps afresh (the iteration keeps no Jacobians)."""

    def solve(self, problem: QuasilinearProblem, data, guess, x_refs) -> Solution:
        """Iterate the weighted normal equations from the guess (and x_refs' first node if free)."""
        (values, sigmas), = data
        record, prior = problem.record, problem.prior
        start = time.perf_counter()
        selection = list(problem.selection)
        k = len(selection)
        free = problem.initial_state == "free"
        increments = np.r_[SCALES[selection], STATE_SCALES if free else []]
        z = np.r_[guess[selection], x_refs[0][0] if free else []]

        def unpack(z):
            params = np.array(guess, dtype=float)
            params[selection] = z[:k]
            x0 = z[k:] if free else np.array(record.settled(params)).ravel()
            return params, x0

        def residual(z):
            params, x0 = unpack(z)
            x, y = record.sim(x0, params)
            r = (values - np.array(y).ravel()) / sigmas
            if prior.index:
                r = np.r_[r, (params[list(prior.index)] - np.asarray(prior.mean)) / np.asarray(prior.sigma)]
            return r, np.array(x).T

        r, x_nodes = residual(z)
        cost = 0.5 * float(r @ r)
        history = [unpack(z)[0]]
        status, iterations, accepted = "maximum iterations", 0, 0
        for iterations in range(1, self.max_iter + 1):
            h = np.empty((len(r), len(z)))
            for j, dz in enumerate(increments):
                bumped = z.copy()
                bumped[j] += dz
                h[:, j] = -(residual(bumped)[0] - r) / dz
            if not np.isfinite(h).all():  # a bumped trajectory ran off: no step to take (lstsq's SVD would raise)
                status = "sensitivities not finite"
                iterations -= 1
                break
            step = np.linalg.lstsq(h, r, rcond=None)[0]
            step_stderr = np.max(np.abs(step) / _stderr(h))
            trial = _halved_step(residual, z, step, cost)
            if trial is None:
                small = accepted > 0 and step_stderr < STEP_STDERR
                status = "converged" if small else "step halving found no lower cost"
                iterations -= 1
                break
            z, r, x_nodes, cost_new = trial
            falling = (cost - cost_new) / cost
            cost, accepted = cost_new, accepted + 1
            history.append(unpack(z)[0])
            if falling < STOP_RELATIVE and step_stderr < STEP_STDERR:
                status = "converged"
                break
        return Solution(params=unpack(z)[0], x_nodes=(x_nodes,), residuals=r, cost=cost, iterations=iterations,
                        converged=status == "converged", status=status,
                        message=f"quasilinearization: {status} after {iterations} iterations",
                        wall_s=time.perf_counter() - start, history=tuple(history))


def _stderr(h: np.ndarray) -> np.ndarray:
    """Standard errors of the step's unknowns from the weighted H (inf where H'H is singular)."""
    try:
        return np.sqrt(np.clip(np.diag(np.linalg.inv(h.T @ h)), 0.0, None))
    except np.linalg.LinAlgError:
        return np.full(h.shape[1], np.inf)


def _halved_step(residual, z, step, cost):
    """(z, r, node states, cost) after the first of step, step/2, ... that lowers the cost, or None."""
    for halving in range(MAX_HALVINGS + 1):
        z_new = z + step * 0.5**halving
        r_new, x_new = residual(z_new)
        cost_new = 0.5 * float(r_new @ r_new)
        if np.isfinite(cost_new) and cost_new < cost:
            return z_new, r_new, x_new, cost_new
    return None
