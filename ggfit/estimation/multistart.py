"""Other minima: seeded starts over the plausible box of the unknowns, clustered by their distance in
standard errors (pyPESTO's multistart: many local optimizations from a Latin hypercube of starts, the
ends grouped and compared by cost).

Where the readings hardly separate the unknowns (a weak geometry, or a fit that ends beyond what the
satellite could have), one start is not enough to know the minimum it found is the only one. Each
start is one solve of the method, with the Gauss-Newton covariance at its end; two ends whose
Mahalanobis distance (by the lower-cost end's covariance of the chosen unknowns) is below
SAME_MINIMUM_SE are the same minimum. Every distinct minimum whose chi-square is within the
DELTA_CHI2_LEVEL quantile of chi-square with k degrees of freedom (k chosen unknowns) of the best one
is one the readings cannot reject against it: more than one, and the fit is "ambiguous".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ggfit.estimation.diagnostics import SOLUTION_WEAK_FACTOR, undetermined_reasons, weakest_direction
from ggfit.estimation.fit import AMBIGUOUS, FitResult, Fitter, gauss_newton_covariance
from ggfit.model.unknowns import UNKNOWNS, names
from ggfit.support.runtime import one_blas_thread
from ggfit.support.stats import chi2_quantile

AUTO_STARTS = 8  # starts when a fit is weak and none were asked for (each one solve of about 0.1-0.3 s)
SAME_MINIMUM_SE = 1.0  # Mahalanobis distance below which two ends are one minimum (IPOPT's own spread: 1e-3)
DELTA_CHI2_LEVEL = 0.95  # a minimum within this chi-square quantile of the best is not rejected against it
# Half-widths of the box of starts, SI: the plausible alpha (10 deg) and d (2 m); for m four times Table 1's actual
# |m| (1e-5 Wb m), not the plausible 1e-4: measured at node 85, seed 1, starts with m of 3e-5 and more make the
# assumed satellite tumble and 2 of 8 failed after 10-12 s each, while those within 3e-6 all reached one minimum.
START_HALF_WIDTH = {"alpha": UNKNOWNS[0].plausible, "d": UNKNOWNS[3].plausible, "m": 1e-5}


@dataclass(frozen=True)
class Minimum:
    """One distinct minimum: its parameters (SI), cost (half the chi-square), the starts that ended there and
    its Mahalanobis distance from the best minimum (in the best one's standard errors)."""

    params: np.ndarray
    cost: float
    status: str
    starts: int
    distance_se: float
    stderr: np.ndarray

    def to_json(self, selection) -> dict:
        return {"cost": self.cost, "chi_square": 2.0 * self.cost, "status": self.status, "starts": self.starts,
                "distance_se": self.distance_se,
                "parameters": {n: float(self.params[i] * UNKNOWNS[i].factor) for n, i in zip(names(selection),
                                                                                            selection)},
                "units": {UNKNOWNS[i].name: UNKNOWNS[i].unit for i in selection}}


def is_weak(result: FitResult) -> bool:
    """The fit is weak by the fit's own test: undetermined at the solution; a weak geometry at the guess whose
    weakest direction exceeds SOLUTION_WEAK_FACTOR thresholds; any weak geometry at the guess and a fit not
    plainly converged (failed, poor); or a fit not plainly converged (not on a singular information, the readings'
    limit) whose end the same test finds undetermined (beyond the satellite's values, or a weak geometry there; a
    standard error that is not finite counts as none)."""
    warnings = result.warnings
    weakest = weakest_direction(warnings)
    weak_guess = any(w.startswith("weak geometry at the guess") for w in warnings)
    if result.undetermined or weakest > SOLUTION_WEAK_FACTOR or (weak_guess and not result.converged):
        return True
    if result.converged or result.singular:
        return False
    known = np.where(np.isfinite(result.covariance), result.covariance, 0.0)  # a failed end's H'H may not invert
    return bool(undetermined_reasons(result.params, known, result.selection))


def start_points(n: int, seed: int, selection, guess: np.ndarray) -> np.ndarray:
    """(n, len(guess)) starts: a seeded Latin hypercube over +-START_HALF_WIDTH of each chosen unknown (its
    plausible value outside the paper's nine; the guess's value where not chosen)."""
    rng = np.random.default_rng(seed)
    k = len(selection)
    cells = (np.argsort(rng.random((k, n)), axis=1).T + rng.random((n, k))) / n  # (n, k) in [0, 1)
    half = np.array([START_HALF_WIDTH.get(UNKNOWNS[i].group, UNKNOWNS[i].plausible) for i in selection])
    half = np.where(np.isfinite(half), half, [UNKNOWNS[i].scale for i in selection])
    out = np.tile(np.asarray(guess, dtype=float), (n, 1))
    out[:, list(selection)] = (2.0 * cells - 1.0) * half
    return out


@dataclass(frozen=True)
class _End:
    params: np.ndarray
    cost: float
    status: str
    covariance: np.ndarray  # (k, k) over the chosen unknowns, SI
    stderr: np.ndarray


def _end(fitter: Fitter, data, guess: np.ndarray) -> _End | None:
    """One solve of the method from guess, with the covariance of the chosen unknowns at its end; None unless the
    method converged to finite, positive standard errors."""
    x_refs, _ = fitter.starting_nodes(guess)
    solution = fitter.method.solve(fitter.problem, data, guess, x_refs)
    if not solution.converged or not np.all(np.isfinite(solution.params)):
        return None
    h = fitter.information(list(solution.x_nodes), solution.params, solution.jacobians, [s for _, s in data])
    cov, stderr, _ = gauss_newton_covariance(h, fitter.selection, fitter.n_params)
    k = len(fitter.selection)
    sd = stderr[list(fitter.selection)]
    if not np.all(np.isfinite(sd) & (sd > 0.0)):
        return None
    return _End(solution.params, solution.cost, solution.status, cov[:k, :k], stderr)


def _distance(a: _End, b_params: np.ndarray, selection) -> float:
    """Mahalanobis distance of b from a by a's covariance of the chosen unknowns."""
    delta = (b_params - a.params)[list(selection)]
    try:
        return float(math.sqrt(max(delta @ np.linalg.solve(a.covariance, delta), 0.0)))
    except np.linalg.LinAlgError:
        return math.inf


def cluster(ends, selection) -> list:
    """[(representative, count)] of the ends, lowest cost first; an end within SAME_MINIMUM_SE of a
    representative (by the representative's covariance) joins it."""
    groups: list = []
    for end in sorted(ends, key=lambda e: e.cost):
        for g in groups:
            if _distance(g[0], end.params, selection) < SAME_MINIMUM_SE:
                g[1] += 1
                break
        else:
            groups.append([end, 1])
    return [(g[0], g[1]) for g in groups]


def explore_minima(fitter: Fitter, data, result: FitResult, starts: int | None = None) -> FitResult:
    """The result after `starts` seeded starts (default FitOptions.starts, or AUTO_STARTS when the fit is weak;
    none when neither): the lowest-cost minimum refitted in full if it is not the result's own, and the distinct
    minima within the chi-square threshold of it in `minima`; more than one makes the status "ambiguous".
    data: [(values, sigmas)] per record, as Fitter.run takes them."""
    n = fitter.options.starts if starts is None else starts
    if not n and is_weak(result):
        n = AUTO_STARTS
    if not n:
        return result
    selection = fitter.selection
    with one_blas_thread():
        ends = [_end(fitter, data, p) for p in start_points(n, fitter.options.starts_seed, selection, result.params)]
    converged = [e for e in ends if e is not None]
    own = None
    if result.solved:
        k = len(selection)
        own = _End(result.params, result.cost, result.status, result.covariance[:k, :k], result.stderr)
        converged.append(own)
    if not converged:
        return _noted(result, n, 0, [], [])
    groups = cluster(converged, selection)
    best = groups[0][0]
    threshold = chi2_quantile(DELTA_CHI2_LEVEL, len(selection))
    kept = [(e, c) for e, c in groups if 2.0 * (e.cost - best.cost) <= threshold]
    if own is None or _distance(best, own.params, selection) >= SAME_MINIMUM_SE:
        refit = fitter.run(data=data, guess=best.params, check=False)
        if refit.solved and refit.cost <= best.cost * (1.0 + 1e-6) + 1e-9:
            note = (f"multistart: the lowest minimum of {n} starts has cost {best.cost:.6g} against "
                    f"{result.cost:.6g} of the fit from the guess (status '{result.status}'); kept it")
            earlier = [f"the fit from the guess (not kept): {w}" for w in result.warnings]
            result = replace(refit, warnings=(*earlier, note, *refit.warnings))
    minima = [Minimum(e.params, e.cost, e.status, c, _distance(best, e.params, selection), e.stderr) for e, c in kept]
    result = _noted(result, n, len(converged) - (own is not None), minima, groups)
    if len(minima) > 1:
        result = replace(result, status=f"{AMBIGUOUS}: {len(minima)} distinct minima within delta chi-square "
                                        f"{threshold:.3g} of the best (of {n} starts)")
    return result


def _noted(result: FitResult, n: int, n_converged: int, minima, groups) -> FitResult:
    info = {"starts": n, "converged": n_converged, "distinct": len(groups), "within_threshold": len(minima)}
    note = (f"multistart: {n} seeded starts over the plausible box, {n_converged} converged to {len(groups)} distinct "
            f"minima, {len(minima)} within the chi-square threshold of the best")
    minima_json = tuple(m.to_json(result.selection) for m in minima)
    return replace(result, warnings=(*result.warnings, note), multistart=info, minima=minima_json)


__all__ = ["AUTO_STARTS", "DELTA_CHI2_LEVEL", "SAME_MINIMUM_SE", "Minimum", "cluster", "explore_minima", "is_weak",
           "start_points"]
