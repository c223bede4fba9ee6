"""How much CPU does a 24-h prediction's consider band take, by finite differences and by the variational equations?

A case I fit (nine unknowns, 100 sun readings, seed 1, with its consider analysis) predicted into
case II for 24 h at 40 points an orbit, steady (settled SETTLE_ORBITS orbits before the span).
The old path: central differences per unknown and one forward difference per considered model
row (2k + 27 propagations); the new: one sweep of the variational equations (bands.steady_bands).
Both warm (run once before timing). Prints the median CPU time (process time) of each, the ratio
new/old, and the largest relative difference between their bands.

    python benchmarks/prediction_bands.py [--repeats 5] [--bands consider]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.predict import FittedSatellite, attitude_sigma, prediction_times
from ggfit.experiment.twin import twin_fit
from ggfit.model.cases import CASES


def cpu_median(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        start = time.process_time()
        result = fn()
        times.append(time.process_time() - start)
    return statistics.median(times), result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each path (default 5)")
    parser.add_argument("--bands", default="consider", choices=("consider", "noise"))
    args = parser.parse_args(argv)

    fitted = FittedSatellite.from_result(twin_fit(CASES["I"], options=FitOptions(consider=True), seed=1).result)
    case = CASES["II"]
    t = prediction_times(case, fitted, "steady", 24.0, 40)
    results = {}
    for method in ("differences", "variational"):
        attitude_sigma(case, fitted, t, bands=args.bands, method=method)  # warm: build the compiled calls
        results[method] = cpu_median(lambda m=method: attitude_sigma(case, fitted, t, bands=args.bands, method=m),
                                     args.repeats)
    (old, old_sigma), (new, new_sigma) = results["differences"], results["variational"]
    print(f"24-h {args.bands} bands, case I fit -> case II, {len(t)} points, median of {args.repeats} (CPU s)")
    print(f"  finite differences   {old:8.3f}")
    print(f"  variational sweep    {new:8.3f}")
    print(f"  ratio new/old        {new / old:8.3f}")
    print(f"  largest |new/old - 1| over roll, pitch, yaw: {float(np.max(np.abs(new_sigma / old_sigma - 1))):.4f}")


if __name__ == "__main__":
    main()
