"""The paper's quasilinearization (TN D-5592, eqs. 6-7 and fig. 1), on ggfit's model and record.

Single shooting: one CasADi call from (x0, params) to the node states and predicted readings;
H by finite differences with increments equal to the expected deviations (the nominal scales of
the table of unknowns); dz = (H' Q^-1 H)^-1 H' Q^-1 dy; repeat until the cost stops falling.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .dynamics import N_STATES, Model
from .errors import GGFitError
from .integrators import rk4_interval
from .measurements import Readings, predicted_readings
from .solution import Solution
from .unknowns import SCALES, STATE_SCALES, Prior

STOP_RELATIVE = 1e-6  # stop when an iteration lowers the cost by less than this fraction


def single_shooting_function(model: Model, grid, readings: Readings, steps: int) -> ca.Function:
    """sim(x0, params) -> (X (8 x N) at the nodes, predicted scalar readings (M) in Readings.stacked order)."""
    n = len(grid.t_s)
    x0 = ca.MX.sym("x0", N_STATES)
    params = ca.MX.sym("params", model.n_unknowns)
    acc = rk4_interval(model, steps).mapaccum("propagate", n - 1, [1], [0])
    rest = acc(ca.DM(grid.t_s[:-1]).T, x0, ca.repmat(params, 1, n - 1), ca.DM(np.diff(grid.t_s)).T, ca.DM(grid.lit).T)
    x_all = ca.horzcat(x0, rest)
    y = predicted_readings(model, grid, readings, x_all)
    return ca.Function("single_shooting", [x0, params], [x_all, y], ["x0", "p"], ["x", "y"])


@dataclass(frozen=True)
class QuasilinearProblem:
    record: object  # the one record (fit.FitRecord): its settle and single-shooting functions
    selection: tuple
    initial_state: str
    prior: Prior


class Quasilinearization:
    """The paper's iteration as a method value; one record at a time."""

    name = "quasilinearization"

    def __init__(self, max_iter: int = 20):
        self.max_iter = max_iter

    def build(self, records, selection, initial_state: str = "steady", prior: Prior = Prior()) -> QuasilinearProblem:
        if len(records) != 1:
            raise GGFitError("a joint fit of several records is solved by multiple shooting only")
        return QuasilinearProblem(records[0], tuple(selection), initial_state, prior)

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
        status, iterations = "maximum iterations", 0
        for iterations in range(1, self.max_iter + 1):
            h = np.empty((len(r), len(z)))
            for j, dz in enumerate(increments):
                bumped = z.copy()
                bumped[j] += dz
                h[:, j] = -(residual(bumped)[0] - r) / dz
            step = np.linalg.lstsq(h, r, rcond=None)[0]
            r_new, x_new = residual(z + step)
            cost_new = 0.5 * float(r_new @ r_new)
            if not cost_new < cost:
                status = "cost stopped falling"
                iterations -= 1
                break
            z, r, x_nodes = z + step, r_new, x_new
            falling = (cost - cost_new) / cost
            cost = cost_new
            history.append(unpack(z)[0])
            if falling < STOP_RELATIVE:
                status = "cost stopped falling"
                break
        return Solution(
            params=unpack(z)[0], x_nodes=(x_nodes,), residuals=r, cost=cost, iterations=iterations,
            converged=status == "cost stopped falling", status=status,
            message=f"quasilinearization: {status} after {iterations} iterations",
            wall_s=time.perf_counter() - start, history=tuple(history),
        )
