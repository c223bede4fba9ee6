"""What a fit method returns (one record for multiple shooting and quasilinearization alike), and what it is asked."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Protocol

import numpy as np

from ggfit.model.unknowns import Prior
from ggfit.simulation.integrators import Stepping


@dataclass(frozen=True)
class Solution:
    """A method's solution, before the fit's covariance and per-record summaries.

    params: the model's parameter vector (SI); x_nodes: (N, 8) node states per record; residuals: (reading -
    prediction) / sigma of every record in turn, then the prior's; jacobians: per record, the interval Jacobians
    (A, B[, dx0/dparams]) at exactly this solution (SI) if the method kept them, else None.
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


class Method(Protocol):
    """What the Fitter asks of a method value (shooting.MultipleShooting, quasilinear.Quasilinearization).

    name: the method's key in fit.METHODS; joint: whether it solves several records sharing the unknowns;
    stepping and settle_orbits: the discretization the fit's records are built with (grid.Discretization).
    """

    name: ClassVar[str]
    joint: ClassVar[bool]
    settle_orbits: float

    @property
    def stepping(self) -> Stepping: ...

    def build(self, records, selection, initial_state: str, prior: Prior):
        """The method's problem over the records (fit.RecordProblem), built once per Fitter."""

    def start_jacobians(self, problem, data, guess, x_refs):
        """The interval Jacobians at the starting point if the method sweeps there anyway, else None."""

    def solve(self, problem, data, guess, x_refs) -> Solution:
        """Solve from the guess and the reference node states x_refs; data = [(values, sigmas)] per record."""
