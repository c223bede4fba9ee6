"""Benchmark: a k = 8 season fit's CPU against one record's fit, in the same run.

The season (studies/season.py): 8 records of 50 sun readings over half a year of sun motion (the
polar orbit at node 90 deg, lambda = 22.5 (j + 1/2), record j of seed s read with seed s + j), the
nine unknowns shared. One record: case I, 100 sun readings, the nine unknowns (figure 7's
estimate). Per seed both are fitted as a user fits (the Fitter built, the observability check, IPOPT,
the covariance), interleaved; the records are simulated outside the timing, and a first fit of
each warms the models (compiled once). Prints per seed the CPU (process time) and wall time of each,
then the medians and the ratio of the medians (target: at most 10).

    python benchmarks/season_fit_cost.py [--seeds 1-8] [--k 8]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.twin import fit_observations, fit_readings, observe_truth
from ggfit.io import checks
from ggfit.model.cases import CASES, with_geometry

TARGET_RATIO = 10.0
NODE_DEG = 90.0  # studies/season.py: the polar orbit whose normal is at the vernal equinox, gamma = lambda
COUNT_EACH, COUNT_ONE = 50, 100


def season_cases(k: int) -> tuple:
    return tuple(replace(with_geometry(CASES["I"], node_deg=NODE_DEG, sun_longitude_deg=180.0 * (j + 0.5) / k),
                         name=f"lambda={180.0 * (j + 0.5) / k:g}") for j in range(k))


def timed_fit(cases, records):
    cpu, wall = time.process_time(), time.perf_counter()
    result = fit_readings(fit_observations(cases, records, ("sun",), FitOptions()))
    return time.process_time() - cpu, time.perf_counter() - wall, result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1-8")
    parser.add_argument("--k", type=int, default=8)
    args = parser.parse_args(argv)
    seeds = checks.seeds(args.seeds)
    season, one = season_cases(args.k), (CASES["I"],)
    data = {s: (observe_truth(season, ("sun",), seed=s, count=COUNT_EACH)[0],
                observe_truth(one, ("sun",), seed=s, count=COUNT_ONE)[0]) for s in seeds}
    first = next(iter(seeds))
    timed_fit(season, data[first][0])  # warm: the models built (and compiled) once
    timed_fit(one, data[first][1])
    rows = []
    for s in seeds:
        season_cpu, season_wall, season_result = timed_fit(season, data[s][0])
        one_cpu, one_wall, one_result = timed_fit(one, data[s][1])
        rows.append((season_cpu, one_cpu, season_wall, one_wall))
        print(f"seed {s}: k = {args.k} ({season_result.n_readings} readings, {season_result.iterations} iterations, "
              f"{season_result.status}) {season_cpu:.3f} s CPU, {season_wall:.3f} s wall; one record "
              f"({one_result.n_readings} readings, {one_result.iterations} iterations, {one_result.status}) "
              f"{one_cpu:.3f} s CPU, {one_wall:.3f} s wall; ratio {season_cpu / one_cpu:.2f}", flush=True)
    season_cpu, one_cpu = (statistics.median(r[i] for r in rows) for i in (0, 1))
    ratio = season_cpu / one_cpu
    print(f"median over {len(rows)} seeds: k = {args.k} season fit {season_cpu:.3f} s CPU "
          f"({statistics.median(r[2] for r in rows):.3f} s wall), one record's fit {one_cpu:.3f} s CPU "
          f"({statistics.median(r[3] for r in rows):.3f} s wall); ratio {ratio:.2f} (target at most "
          f"{TARGET_RATIO:g}: {'met' if ratio <= TARGET_RATIO else 'not met'})")


if __name__ == "__main__":
    main()
