"""Benchmark (issue 10): the compiled model against CasADi's SX virtual machine, in one run.

1. Canonical solve: case I, sun sensors, 100 observations, steady, nine unknowns. Median of
   `Fitter.run` (covariance included; the problem is built outside the timing) and of IPOPT's
   own wall time, compiled and on the virtual machine, interleaved; both methods (multiple
   shooting and the paper's quasilinearization, which uses the same compiled simulation).
2. The whole `ggfit fit --case I` process: warm cache, cold cache (a fresh empty folder each
   time) and --no-compile, interleaved.
3. The data span: the compiled fit of 50 orbits against 5 orbits.

    PYTHONPATH=. python benchmarks/compiled_fit.py [--repeats 5] [--process-repeats 3]
"""

import argparse
import math
import statistics
import subprocess
import sys
import tempfile
import time

from ggfit import compiled
from ggfit.cases import CASES
from ggfit.constants import OBSERVATION_ARC_RAD
from ggfit.fit import FitOptions, Fitter, fitting_model
from ggfit.measurements import readings_from_record
from ggfit.observe import observe
from ggfit.satellite import ACTUAL

TARGETS = {"solve_s": 0.15, "process_s": 1.3, "cold_over_warm": 1.5, "span_ratio": 5.0}  # issue 10


def readings_for(case, orbits: float | None = None):
    count = 100 if orbits is None else math.ceil(orbits * 2 * math.pi / OBSERVATION_ARC_RAD)
    record, _ = observe(ACTUAL, case, ("sun",), seed=1, count=count)
    return readings_from_record(record, ("sun",))


def fitters(model, readings, method):
    out = {}
    for flag in (True, False):
        with compiled.settings(compile=flag):
            fitter = Fitter(model, readings, FitOptions(method=method))
            if method == "multiple-shooting":
                _ = fitter.problem
            out[flag] = fitter
    return out


def time_runs(fitters_by_flag, repeats):
    """Interleaved: {flag: (median run s, median solver s, last result)}."""
    walls = {flag: [] for flag in fitters_by_flag}
    solves = {flag: [] for flag in fitters_by_flag}
    last = {}
    for _ in range(repeats):
        for flag, fitter in fitters_by_flag.items():
            with compiled.settings(compile=flag):
                start = time.perf_counter()
                last[flag] = fitter.run(check=False)
                walls[flag].append(time.perf_counter() - start)
                solves[flag].append(last[flag].wall_s)
    return {flag: (statistics.median(walls[flag]), statistics.median(solves[flag]), last[flag]) for flag in fitters_by_flag}


def process_wall(extra, cache_dir):
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "ggfit", *extra, "--cache-dir", cache_dir, "fit", "--case", "I"], check=True, capture_output=True)
    return time.perf_counter() - start


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--process-repeats", type=int, default=3)
    args = parser.parse_args()
    case = CASES["I"]
    model = fitting_model(case)
    readings = readings_for(case)
    print(f"1. canonical fit: case I, sun, {readings.count} scalar readings, steady, nine unknowns; medians of {args.repeats} interleaved runs")
    print(f"{'method':<20}{'path':<10}{'run_s':>8}{'solve_s':>9}{'iter':>6}{'cost':>12}")
    for method in ("multiple-shooting", "quasilinearization"):
        timed = time_runs(fitters(model, readings, method), args.repeats)
        for flag, (wall, solve, result) in timed.items():
            print(f"{method:<20}{'compiled' if flag else 'vm':<10}{wall:>8.3f}{solve:>9.3f}{result.iterations:>6}{result.cost:>12.6f}  {result.status}")
        (cw, cs, cr), (vw, vs, vr) = timed[True], timed[False]
        shift = max(abs(a - b) / s for a, b, s in zip(cr.params, vr.params, vr.stderr))
        print(f"{method:<20}{'ratio':<10}{cw / vw:>8.3f}{cs / vs:>9.3f}   compiled/vm; estimates differ by {shift:.1e} stderr")
        if method == "multiple-shooting":
            ms_solve = cs
    print(f"   target: solve <= {TARGETS['solve_s']} s warm: {'met' if ms_solve <= TARGETS['solve_s'] else 'not met'} ({ms_solve:.3f} s)")

    print(f"\n2. the whole 'ggfit fit --case I' process: medians of {args.process_repeats} interleaved runs")
    with tempfile.TemporaryDirectory() as warm_dir:
        process_wall([], warm_dir)  # fills the warm cache
        runs = {"warm": [], "cold": [], "no-compile": []}
        for _ in range(args.process_repeats):
            runs["warm"].append(process_wall([], warm_dir))
            with tempfile.TemporaryDirectory() as cold_dir:
                runs["cold"].append(process_wall([], cold_dir))
            runs["no-compile"].append(process_wall(["--no-compile"], warm_dir))
    med = {k: statistics.median(v) for k, v in runs.items()}
    for k, v in med.items():
        print(f"{k:<12}{v:>8.3f} s")
    print(f"cold/warm {med['cold'] / med['warm']:.3f}; warm/no-compile {med['warm'] / med['no-compile']:.3f}")
    print(f"   target: process <= {TARGETS['process_s']} s: {'met' if med['warm'] <= TARGETS['process_s'] else 'not met'} ({med['warm']:.3f} s); "
          f"cold <= {TARGETS['cold_over_warm']}x warm: {'met' if med['cold'] <= TARGETS['cold_over_warm'] * med['warm'] else 'not met'} ({med['cold'] / med['warm']:.2f}x)")

    print(f"\n3. data span, compiled multiple shooting (steady): medians of {args.repeats} runs")
    span = {}
    for orbits in (5.0, 50.0):
        fitter = Fitter(model, readings_for(case, orbits), FitOptions())
        _ = fitter.problem
        walls = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            result = fitter.run(check=False)
            walls.append(time.perf_counter() - start)
        span[orbits] = statistics.median(walls)
        print(f"{orbits:>5g} orbits {result.n_readings:>5} readings {span[orbits]:>8.3f} s {result.iterations:>3} it.  {result.status}")
    ratio = span[50.0] / span[5.0]
    print(f"50/5 orbits {ratio:.2f}   target <= {TARGETS['span_ratio']}: {'met' if ratio <= TARGETS['span_ratio'] else 'not met'}")


if __name__ == "__main__":
    main()
