"""Benchmark: a fit that fails far from the satellite searches other minima (hidden satellite 102 in case II).

For each seed, the twin fit `ggfit campaign --truth hidden:N` makes of draw(ASSUMED, N) read with its drawn
reading biases (sun sensors, consider off, sigma editing at 3): its status, the retries that ran, what the search of
other minima did, the largest attitude error per axis over the data span, the estimate's alpha against the
principal tilt (deg) and the CPU time.

    PYTHONPATH=. python benchmarks/failed_weak.py [--satellite 102] [--case II] [--seeds 1-8]
"""

import argparse
import time

import numpy as np

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.twin import twin_fit
from ggfit.io import checks
from ggfit.model.cases import CASES
from ggfit.model.perturbed import draw, reading_biases, true_unknowns
from ggfit.model.satellite import ASSUMED


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--satellite", type=int, default=102)
    parser.add_argument("--case", default="II")
    parser.add_argument("--seeds", default="1-8")
    args = parser.parse_args(argv)
    truth, _ = draw(ASSUMED, args.satellite)
    biases = reading_biases(ASSUMED, args.satellite)
    tilt_deg = np.degrees(true_unknowns(truth)[:3])
    print(f"draw(ASSUMED, {args.satellite}), case {args.case}: principal tilt "
          + " / ".join(f"{v:.2f}" for v in tilt_deg) + " deg")
    print("| seed | status | retries | starts (converged, distinct) | max error r/p/y deg | alpha - tilt deg | CPU s |")
    print("|---|---|---|---|---|---|---|")
    total, solved = 0.0, 0
    for seed in checks.seeds(args.seeds):
        cpu = time.process_time()
        r = twin_fit((CASES[args.case],), options=FitOptions(consider=False), seed=seed, truth=truth, biases=biases,
                     edit_sigma=3.0).result
        cpu = time.process_time() - cpu
        total += cpu
        solved += r.converged
        ms = r.multistart
        starts = "-" if ms is None else f"{ms['starts']} ({ms['converged']}, {ms['distinct']})"
        error = r.attitude_error_deg["max"] if r.attitude_error_deg else {}
        print(f"| {seed} | {r.status[:60]} | {', '.join(r.retries) or '-'} | {starts} | "
              + " / ".join(f"{error[a]:.2f}" for a in ("roll", "pitch", "yaw")) + " | "
              + " / ".join(f"{v:.2f}" for v in np.degrees(r.params[:3]) - tilt_deg) + f" | {cpu:.1f} |")
    print(f"{solved} converged; {total:.1f} s CPU")


if __name__ == "__main__":
    main()
