"""Benchmark: the statuses and CPU per fit of the paper's cases as `ggfit fit` makes them (sun sensors, consider on,
sigma editing at 3), seeds 1-8, with the largest standard errors at the solution per group; run it on two trees
(PYTHONPATH) to compare. --overhead: the time of the status's own tests on one fit (residual tests, undetermined
reasons, weak-geometry test at the solution, the report).

    PYTHONPATH=. python benchmarks/paper_statuses.py [--cases I,II,III,IV] [--seeds 1-8] [--overhead]
"""

import argparse
import math
import time

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.twin import twin_fit
from ggfit.io import checks
from ggfit.model.cases import CASES


def _overhead(result) -> None:
    from ggfit.estimation.diagnostics import undetermined_reasons, weak_geometry_warnings
    from ggfit.estimation.residual_tests import head_tests
    from ggfit.experiment.report import fit_report

    for name, f in [("residual tests", lambda: head_tests(result.residual_tables, 9)),
                    ("undetermined reasons", lambda: undetermined_reasons(result.params, result.covariance,
                                                                          result.selection)),
                    ("weak test at the solution", lambda: weak_geometry_warnings(result.covariance, result.selection,
                                                                                 "at the solution", 2.5)),
                    ("report", lambda: fit_report(result))]:
        start = time.process_time()
        for _ in range(200):
            f()
        print(f"{name}: {1e3 * (time.process_time() - start) / 200:.3f} ms per fit")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default="I,II,III,IV")
    parser.add_argument("--seeds", default="1-8")
    parser.add_argument("--overhead", action="store_true")
    args = parser.parse_args()
    options = FitOptions(consider=True)
    warm = twin_fit(CASES["I"], ("sun",), options, seed=1, edit_sigma=3.0).result  # compiled and cached
    if args.overhead:
        _overhead(warm)
    total, count = 0.0, 0
    for name in args.cases.split(","):
        for seed in checks.seeds(args.seeds):
            start = time.process_time()
            result = twin_fit(CASES[name], ("sun",), options, seed=seed, edit_sigma=3.0).result
            cpu = time.process_time() - start
            total, count = total + cpu, count + 1
            sd = result.stderr
            print(f"{name} {seed} {result.status}; cpu {cpu:.2f} s; largest sd alpha "
                  f"{math.degrees(max(sd[:3])):.2f} deg, d {max(sd[3:6]):.2f} m, m {max(sd[6:9]):.2e} Wb m", flush=True)
    print(f"total cpu {total:.1f} s over {count} fits ({total / count:.3f} s per fit)")


if __name__ == "__main__":
    main()
