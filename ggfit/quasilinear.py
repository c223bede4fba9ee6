"""The paper's quasilinearization (TN D-5592, eqs. 6-7 and fig. 1), on ggfit's model and record.

Single shooting; H by finite differences with increments equal to the expected deviations;
dx = (H' Q^-1 H)^-1 H' Q^-1 dy; repeat until the cost stops falling.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .unknowns import ALL_UNKNOWN_SCALES, STATE_SCALES

STOP_RELATIVE = 1e-6  # stop when an iteration lowers the cost by less than this fraction


@dataclass(frozen=True)
class QuasilinearSolution:
    z: np.ndarray  # chosen unknowns in SI [, initial state]
    params: np.ndarray
    x_nodes: np.ndarray
    residuals: np.ndarray
    h_weighted: np.ndarray  # last finite-difference H / sigma
    cost: float
    iterations: int
    success: bool
    status: str
    wall_s: float
    history: tuple  # parameter vector (9 or 10) after each iteration, the start first


def quasilinear(settled, sim, values, sigmas, selection, initial_state, p_base, x0_guess, prior=None, max_iter: int = 20) -> QuasilinearSolution:
    """Iterate the weighted normal equations from p_base (and x0_guess for a free initial state)."""
    start = time.perf_counter()
    selection = list(selection)
    k = len(selection)
    free = initial_state == "free"
    increments = np.r_[ALL_UNKNOWN_SCALES[selection], STATE_SCALES if free else []]
    z = np.r_[p_base[selection], x0_guess if free else []]

    def unpack(z):
        p = np.array(p_base, dtype=float)
        p[selection] = z[:k]
        x0 = z[k:] if free else np.array(settled(p)).ravel()
        return p, x0

    def residual(z):
        p, x0 = unpack(z)
        x, y = sim(x0, p)
        r = (values - np.array(y).ravel()) / sigmas
        if prior is not None and prior.index:
            r = np.r_[r, (p[list(prior.index)] - np.asarray(prior.mean)) / np.asarray(prior.sigma)]
        return r, np.array(x).T

    r, x_nodes = residual(z)
    cost = 0.5 * float(r @ r)
    history = [unpack(z)[0]]
    status, iterations, h = "maximum iterations", 0, None
    for iterations in range(1, max_iter + 1):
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
    p, _ = unpack(z)
    return QuasilinearSolution(
        z=z, params=p, x_nodes=x_nodes, residuals=r, h_weighted=h, cost=cost, iterations=iterations,
        success=status == "cost stopped falling", status=status, wall_s=time.perf_counter() - start, history=tuple(history),
    )

