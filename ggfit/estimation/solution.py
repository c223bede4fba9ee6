"""What a fit method returns: one record for multiple shooting and quasilinearization alike."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Solution:
    """A method's solution, before the fit's covariance and per-record summaries.

    params: the model's parameter vector (SI) at the solution; x_nodes: (N, 8) node states per
    record; residuals: (reading - prediction) / sigma of every record in turn, then the prior's;
    jacobians: per record, the interval Jacobians (A, B[, dx0/dparams]) at exactly this solution
    (SI) when the method kept them, else None (the fit then sweeps afresh).
    """

    params: np.ndarray
    x_nodes: tuple
    residuals: np.ndarray
    cost: float
    iterations: int
    converged: bool
    status: str  # the method's own words
    message: str
    wall_s: float
    history: tuple = ()  # params after each iteration, the start first (quasilinearization)
    jacobians: tuple | None = None
