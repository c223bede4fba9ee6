"""Benchmark: the fit's cost with the environment tabulated along the orbit against the circular closed form.

Case I geometry, sun sensors, 100 observations, steady, nine unknowns, compiled. The circular orbit
(the paper's closed form) against the same orbit read through the B-spline table (e = 1e-12, so the
two problems are the same but for the environment's path) and an e = 0.005 orbit; then a 2025 record of case I
whose truth flies the full IGRF, fitted with the dipole of the epoch and with the full field tabulated along the orbit. Each: the problem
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
DATED_EPOCH = "2025-03-01T00:00:00"


def orbit_case(eccentricity: float):
    base = CASES["I"]
    if eccentricity == 0.0:
        return base
    return dataclasses.replace(base, name=f"I e={eccentricity:g}",
                               orbit=dataclasses.replace(base.orbit, eccentricity=eccentricity))


def dated_cases():
    """(truth's case, physics) of a 2025 case I record flying the full IGRF, and its two fitting cases: the IGRF
    dipole of the epoch and the full field tabulated along the orbit."""
    from ggfit.experiment.pipeline import observation_case
    from ggfit.io.ephemeris import parse_epoch_utc

    case, _, physics, _ = observation_case(CASES["I"], parse_epoch_utc(DATED_EPOCH), "igrf")
    dipole = dataclasses.replace(case, field=dataclasses.replace(case.field, coefficients=()))
    return physics, {"2025, IGRF dipole": dipole, "2025, full IGRF (table)": case}


def timed_fit(case, repeats: int, record=None):
    record = simulate_record(ACTUAL, case, ("sun",), seed=1)[0] if record is None else record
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
    physics, fits = dated_cases()  # one record of the full-IGRF truth, fitted with each field
    record, _ = simulate_record(ACTUAL, fits["2025, full IGRF (table)"], ("sun",), seed=1, physics=physics)
    for label, case in fits.items():
        wall, cpu, solve, result = timed_fit(case, args.repeats, record)
        rows[label] = (wall, cpu, result.iterations)
        print(f"{label:<28}{wall:>8.3f}{cpu:>8.3f}{solve:>9.3f}{result.iterations:>6d}{result.reduced_chi2:>8.3f}")
    full, dipole = rows["2025, full IGRF (table)"], rows["2025, IGRF dipole"]
    print(f"full IGRF / dipole, CPU: {full[1] / dipole[1]:.2f}; per iteration: "
          f"{(full[1] / full[2]) / (dipole[1] / dipole[2]):.2f}")


if __name__ == "__main__":
    main()
