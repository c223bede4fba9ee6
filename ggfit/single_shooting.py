"""Single shooting on the fit's grid: one CasADi call from (x0, p) to the states and predicted readings."""

from __future__ import annotations

import casadi as ca
import numpy as np

from .dynamics import N_STATES, Model
from .grid import Grid
from .integrators import rk4_interval
from .measurements import Readings, prediction_function


def single_shooting_function(model: Model, grid: Grid, readings: Readings, steps: int) -> ca.Function:
    """sim(x0, p) -> (X (8 x N) at the nodes, predicted scalar readings (M) in Readings.stacked order)."""
    n = len(grid.t_s)
    x0 = ca.MX.sym("x0", N_STATES)
    p = ca.MX.sym("p", model.n_unknowns)
    acc = rk4_interval(model, steps).mapaccum("propagate", n - 1, [1], [0])
    rest = acc(ca.DM(grid.t_s[:-1]).T, x0, ca.repmat(p, 1, n - 1), ca.DM(np.diff(grid.t_s)).T, ca.DM(grid.lit).T)
    x_all = ca.horzcat(x0, rest)
    preds = []
    for group, idx in zip(readings.groups, grid.group_nodes):
        h = prediction_function(model, group.key).map(len(idx))
        preds.append(ca.vec(h(ca.DM(group.t_s).T, x_all[:, list(map(int, idx))])))
    return ca.Function("single_shooting", [x0, p], [x_all, ca.vertcat(*preds)], ["x0", "p"], ["x", "y"])
