"""Benchmark: honest statuses near the orbit normal (sunline gamma = 90 - node deg from it, sun longitude 0).

For each case file and seed, the fit `ggfit fit --case FILE --seed S` makes (sun sensors, consider on, sigma
editing at 3): its status, exit status (0 only for "converged"), the largest attitude error per axis over the
data span and its ratio to the reported consider 1-sigma (the mean over the span, the report's "consider
mean"). A fit "lies" when it exits 0 with a ratio above 3 on some axis.

    PYTHONPATH=. python benchmarks/weak_geometry.py CASE.toml[,CASE.toml] [--seeds 1-8]
"""

import argparse
import time

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.twin import twin_fit
from ggfit.io import checks, config

ANGLES = ("roll", "pitch", "yaw")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("cases")
    parser.add_argument("--seeds", default="1-8")
    args = parser.parse_args()
    seeds = checks.seeds(args.seeds)
    lies = 0
    for path in args.cases.split(","):
        case = config.resolve_case(path)
        for seed in seeds:
            cpu = time.process_time()
            result = twin_fit(case, ("sun",), FitOptions(consider=True), seed=seed, edit_sigma=3.0).result
            cpu = time.process_time() - cpu
            err = result.attitude_error_deg["max"]
            summary = result.attitude_sigma_summary()[0]
            sigma = summary.get("consider", summary["noise"])["mean"] if result.solved else None
            ratio = max(err[a] / sigma[a] for a in ANGLES) if sigma else float("nan")
            code = 0 if result.converged else 1
            lie = code == 0 and ratio > 3.0
            lies += lie
            print(f"{case.name} seed {seed}: exit {code}, max error " + "/".join(f"{err[a]:.3f}" for a in ANGLES)
                  + f" deg, max error / consider 1-sigma {ratio:.2f}, cpu {cpu:.1f} s, {result.status}"
                  + ("  <-- exit 0 beyond 3 sigma" if lie else ""), flush=True)
    print(f"fits exiting 0 with a max attitude error above 3 x its consider 1-sigma: {lies}")


if __name__ == "__main__":
    main()
