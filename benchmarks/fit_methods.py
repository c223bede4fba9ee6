"""Benchmark: multiple shooting (IPOPT) against the paper's quasilinearization, same run.

Case I, sun sensors alone, Table 1 actual versus assumed, nine unknowns, for each initial-state
treatment: median wall time of the solve (the problem is built once, outside the timing, as a
user who refits would), the ratio, iterations and final cost. Then the multiple-shooting time
against the data span (5, 10, 20, 50 orbits) to show how the cost grows.

    python benchmarks/fit_methods.py [--repeats 3] [--spans 5,10,20,50]
"""

import argparse
import math
import statistics
import time

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.twin import fit_observations
from ggfit.model.cases import CASES
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import simulate_record


def timed(fitter, repeats):
    if fitter.options.method.name == "multiple-shooting":
        _ = fitter.problem  # built once, outside the timing
    walls, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fitter.run(check=False)
        walls.append(time.perf_counter() - start)
    return statistics.median(walls), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--spans", default="5,10,20,50", help="data spans in orbits")
    args = parser.parse_args()
    case = CASES["I"]
    record, _ = simulate_record(ACTUAL, case, ("sun",), seed=1)
    count = fit_observations([case], [record], ("sun",)).records[0].readings.count
    print(f"case I, sun sensors, {count} scalar readings, nine unknowns, {args.repeats} repeats")
    print(f"{'initial':<8}{'method':<20}{'median_s':>10}{'iter':>6}{'cost':>12}")
    for initial in ("steady", "free"):
        rows = {}
        for method in ("multiple-shooting", "quasilinearization"):
            fitter = fit_observations([case], [record], ("sun",), FitOptions(method=method, initial_state=initial))
            wall, result = timed(fitter, args.repeats)
            rows[method] = wall
            print(f"{initial:<8}{method:<20}{wall:>10.3f}{result.iterations:>6}{result.cost:>12.4f}  {result.status}")
        print(f"{initial:<8}{'ratio ms/ql':<20}{rows['multiple-shooting'] / rows['quasilinearization']:>10.3f}")
    print("\nmultiple shooting (steady) against the data span")
    print(f"{'orbits':>7}{'readings':>10}{'median_s':>10}{'s_per_orbit':>12}{'iter':>6}")
    for orbits in (float(s) for s in args.spans.split(",")):
        count = math.ceil(orbits * 2 * math.pi / OBSERVATION_ARC_RAD)
        rec, _ = simulate_record(ACTUAL, case, ("sun",), seed=1, count=count)
        fitter = fit_observations([case], [rec], ("sun",))
        wall, result = timed(fitter, args.repeats if orbits <= 20 else 1)
        print(
            f"{orbits:>7g}{result.n_readings:>10}{wall:>10.3f}{wall / orbits:>12.3f}{result.iterations:>6}  "
            f"{result.status}"
        )


if __name__ == "__main__":
    main()
