"""Benchmark: the fit's cost with the environment tabulated along the orbit against the circular closed form.

Case I geometry, sun sensors, 100 observations, steady, nine unknowns, compiled. The circular orbit
(the paper's closed form) against the same orbit read through the B-spline table (e = 1e-12, so the
two problems are the same but for the environment's path) and an e = 0.005 orbit. Each: the problem
and its compiled library built outside the timing, then `Fitter.run` timed once (one run each, as the
machine is shared), with its CPU time and IPOPT's own wall time. Target: table / circular at most 1.5. On a
loaded machine the wall time carries the other processes' share of the cores: the CPU time is the fit's own cost.

    PYTHONPATH=. python benchmarks/orbit_environment.py [--repeats 1]
"""

import argparse
import dataclasses
import statistics
import time

from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import simulate_record

TARGET_RATIO = 1.5


def orbit_case(eccentricity: float):
    base = CASES["I"]
    if eccentricity == 0.0:
        return base
    return dataclasses.replace(base, name=f"I e={eccentricity:g}",
                               orbit=dataclasses.replace(base.orbit, eccentricity=eccentricity))


def timed_fit(case, repeats: int):
    record, _ = simulate_record(ACTUAL, case, ("sun",), seed=1)
    fitter = Fitter(fitting_model(case), readings_from_record(record, ("sun",)), FitOptions())
    _ = fitter.problem
    fitter.run()  # warm: the compiled library loaded, the first solve's allocations made
    walls, cpus, solves = [], [], []
    for _ in range(repeats):
        start, cpu = time.perf_counter(), time.process_time()
        result = fitter.run()
        walls.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
        solves.append(result.wall_s)
    return statistics.median(walls), statistics.median(cpus), statistics.median(solves), result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    print(f"{'orbit':<28}{'run_s':>8}{'cpu_s':>8}{'solve_s':>9}{'iter':>6}{'chi2':>8}")
    rows = {}
    for label, e in (("circular (closed form)", 0.0), ("circular through the table", 1e-12), ("e = 0.005 (table)", 5e-3)):
        wall, cpu, solve, result = timed_fit(orbit_case(e), args.repeats)
        rows[label] = (wall, cpu)
        print(f"{label:<28}{wall:>8.3f}{cpu:>8.3f}{solve:>9.3f}{result.iterations:>6d}{result.reduced_chi2:>8.3f}")
    for kind, index in (("wall", 0), ("CPU", 1)):
        ratio = rows["circular through the table"][index] / rows["circular (closed form)"][index]
        verdict = "met" if ratio <= TARGET_RATIO else "NOT met"
        print(f"table / closed form, {kind}: {ratio:.2f} (target at most {TARGET_RATIO}): {verdict}")


if __name__ == "__main__":
    main()
