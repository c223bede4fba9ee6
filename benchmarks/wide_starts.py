"""Benchmark (sections 3-4): fits from wide random starts, and false convergence.

Case I, sun sensors, seed 1, Table 1 actual versus assumed, nine unknowns. Each start draws
alpha uniform within +-5 deg, d within +-1 m and each dipole component within +-3e-5 Wb m (ten
times Table 1's) from a seeded generator. A start "reaches" the optimum when every unknown lies
within 0.1 standard error of the same method's fit from zero; a "false converged" is a plain
"converged" status that does not reach it (within 1 standard error). Refused starts (not
observable at the guess) and failures are counted apart.

With --reported, each start is fitted twice: raw (one start, no retries) and as a fit reports it (the
retries, then the search of other minima when the fit is weak: multistart.explore_minima); the reported
result "is the optimum" when it lies within 0.1 standard error of the fit from zero.

    PYTHONPATH=. python benchmarks/wide_starts.py [--starts 30] [--seed 14]
        [--methods multiple-shooting,quasilinearization] [--no-check] [--no-restart] [--reported]
"""

import argparse
import collections

import numpy as np

from ggfit.estimation.fit import FitOptions
from ggfit.estimation.multistart import explore_minima
from ggfit.estimation.retries import DEFAULT_RETRIES
from ggfit.experiment.twin import fit_observations
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import simulate_record
from ggfit.support.errors import GGFitError

ALPHA_DEG, D_M, M_WBM = 5.0, 1.0, 3e-5  # issue 14's wide box, per component
REACHED_STDERR = 0.1
FALSE_STDERR = 1.0


def wide_starts(count: int, seed: int) -> np.ndarray:
    """(count, 9) SI guesses drawn uniformly in the wide box."""
    rng = np.random.default_rng(seed)
    half = np.repeat([np.radians(ALPHA_DEG), D_M, M_WBM], 3)
    return rng.uniform(-half, half, size=(count, 9))


def outcome(fitter, guess, reference, check: bool = True, reported: bool = False) -> tuple[str, float]:
    """(kind, largest distance from the reference in its standard errors) of one fit from guess; reported: with
    the search of other minima after it."""
    try:
        result = fitter.run(guess=guess, check=check)
        if reported:
            result = explore_minima(fitter, [r.readings.stacked() for r in fitter.records], result)
    except GGFitError as exc:
        return "refused: " + str(exc).split(";")[0][:60], np.nan
    distance = float(np.max(np.abs(result.params[:9] - reference.params[:9]) / reference.stderr[:9]))
    if result.converged:
        if distance <= REACHED_STDERR:
            return "reached", distance
        return ("converged near" if distance <= FALSE_STDERR else "FALSE converged"), distance
    return result.status[:60], distance


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=30)
    parser.add_argument("--seed", type=int, default=14, help="seed of the starts")
    parser.add_argument("--methods", default="multiple-shooting,quasilinearization")
    parser.add_argument("--no-check", action="store_true", help="skip the observability test at the guess")
    parser.add_argument("--no-restart", action="store_true",
                        help="no retry after a failed start (FitOptions(retries=()))")
    parser.add_argument("--reported", action="store_true",
                        help="each start raw (no retries) beside the fit as reported (retries and multistart)")
    args = parser.parse_args()
    case = CASES["I"]
    record, _ = simulate_record(ACTUAL, case, ("sun",), seed=1)
    starts = wide_starts(args.starts, args.seed)
    for method in args.methods.split(","):
        if args.reported:
            raw = fit_observations([case], [record], ("sun",), FitOptions(method=method, retries=()))
            full = fit_observations([case], [record], ("sun",), FitOptions(method=method))
            reference = full.run()
            kinds = collections.Counter()
            for guess in starts:
                kind_raw, d_raw = outcome(raw, guess, reference, not args.no_check)
                kind, distance = outcome(full, guess, reference, not args.no_check, reported=True)
                kinds["raw " + kind_raw] += 1
                kinds[kind] += 1
                print(f"{method:<20}raw: {kind_raw[:40]:<42}{d_raw:10.3g}   reported: {kind[:40]:<42}{distance:10.3g}",
                      flush=True)
            print(f"{method}: reported result is the optimum in {kinds['reached']}/{args.starts}; the raw basin "
                  f"(no retries) in {kinds['raw reached']}/{args.starts}; {dict(kinds)}", flush=True)
            continue
        options = FitOptions(method=method, retries=() if args.no_restart else DEFAULT_RETRIES)
        fitter = fit_observations([case], [record], ("sun",), options)
        reference = fitter.run()
        kinds = collections.Counter()
        for guess in starts:
            kind, distance = outcome(fitter, guess, reference, not args.no_check)
            kinds[kind] += 1
            print(f"{method:<20}{kind:<64}{distance:10.3g}", flush=True)
        print(f"{method}: from zero {reference.status}; {kinds['reached']}/{args.starts} reached within "
              f"{REACHED_STDERR} stderr; {kinds['FALSE converged']} false converged; {dict(kinds)}", flush=True)


if __name__ == "__main__":
    main()
