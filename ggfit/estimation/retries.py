"""What a fit does when a start fails: retry policies around the estimator (`Fitter.start`), on by default.

A policy is a function (fitter, result, data, guess, check) -> FitResult or None: None when it does not apply,
else the fit to keep (the retry's, or the given one when the retry did no better). `fit_with_retries` makes
the first start, runs each policy in turn on what is kept so far, and names in the result those that ran.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ggfit.estimation.diagnostics import TUMBLING_NOTE, implausible_warnings
from ggfit.estimation.quasilinear import Quasilinearization

RESTART_FROM_ZERO = "restart-from-zero"
RESCUE_BY_BASELINE = "rescue-by-baseline"


def restart_from_zero(fitter, result, data, guess, check: bool):
    """A second start ("a few starts keeping the best cost"): a fit from a nonzero guess that is not
    plainly converged is repeated from zero (the assumed satellite); the lower-cost converged fit is kept, with
    a warning saying which."""
    if result.converged or not np.any(guess):
        return None
    retry = fitter.start(data, np.zeros(fitter.n_params), check)
    if not retry.converged or ((result.poor or result.undetermined) and result.cost < retry.cost):
        return result
    note = f"the fit from the guess ended '{result.status}' (cost {result.cost:.6g}); kept the fit from zero"
    earlier = [w if w.startswith(TUMBLING_NOTE) else f"the fit from the guess: {w}" for w in result.warnings]
    return replace(retry, warnings=(*earlier, note, *retry.warnings))


def rescue_by_baseline(fitter, result, data, guess, check: bool):
    """A third start ("the paper's ... estimate as a starting point"): when multiple shooting fails
    outright, the quasilinearization of the first record runs from the same guess, and multiple shooting is
    repeated from its estimate. Measured: a hidden satellite with 12 deg of yaw (perturbed.draw seed 102, case
    II) failed from zero in 8 of 8 seeds, IPOPT running off to alpha_3 = -52 deg, while the baseline converged in
    13 iterations to the optimum that multiple shooting reaches from the truth. Its last estimate is taken whether
    its own test passed or not (with one Dormand-Prince step per interval it stops 0.7 above that optimum's cost,
    72.8 against 72.1, halving its step): it is only a start, and only the retry is judged. A singular
    information is the readings' limit, not the start's: it stays a failure."""
    solver_failed = result.status.startswith("failed: ") and not result.singular
    if not solver_failed or isinstance(fitter.method, Quasilinearization):
        return None  # the baseline does not rescue itself
    baseline = Quasilinearization()  # iterates on the fit's own first record, in its discretization
    options = fitter.options
    problem = baseline.build(fitter.records[:1], fitter.selection, options.initial_state, options.prior)
    start = baseline.solve(problem, data[:1], guess, fitter.starting_nodes(guess)[0][:1])
    if not np.all(np.isfinite(start.params)):
        return result
    retry = fitter.start(data, start.params, check)
    if not retry.converged or implausible_warnings(retry.params, retry.stderr, fitter.selection):
        return result  # kept only if plainly converged to values the satellite could have
    ended = "" if start.converged else f", ended '{start.status}'"
    note = (f"multiple shooting from the guess ended '{result.status}'; restarted from the quasilinearization's "
            f"estimate ({start.iterations} iterations of the first record{ended})")
    earlier = [f"multiple shooting from the guess: {w}" for w in result.warnings]
    return replace(retry, warnings=(*earlier, note, *retry.warnings))


RETRIES = {RESTART_FROM_ZERO: restart_from_zero, RESCUE_BY_BASELINE: rescue_by_baseline}
DEFAULT_RETRIES = (RESTART_FROM_ZERO, RESCUE_BY_BASELINE)


def fit_with_retries(fitter, data, guess, check: bool = True, retries=DEFAULT_RETRIES):
    """The fitter's start from the guess, then each named retry policy (keys of RETRIES) in turn; the result
    names the policies that ran (`FitResult.retries`), whether or not their fit was kept."""
    result = fitter.start(data, guess, check)
    ran = []
    for name in retries:
        kept = RETRIES[name](fitter, result, data, guess, check)
        if kept is not None:
            result = kept
            ran.append(name)
    return replace(result, retries=tuple(ran))


__all__ = ["DEFAULT_RETRIES", "RESCUE_BY_BASELINE", "RESTART_FROM_ZERO", "RETRIES", "fit_with_retries"]
