"""Benchmark: the compiled model against CasADi's SX virtual machine, in one run.

1. Canonical solve: case I, sun sensors, 100 observations, steady, nine unknowns. Median of
   `Fitter.run` (covariance included; the problem is built outside the timing) and of IPOPT's
   own wall time, compiled and on the virtual machine, interleaved; both methods (multiple
   shooting and the paper's quasilinearization, which uses the same compiled simulation).
2. The whole `ggfit fit --case I` process: warm cache (library and truth), the same with Python's
   bytecode cached (as an installed package has it; this environment may set PYTHONDONTWRITEBYTECODE),
   warm library with the truth simulated (GGFIT_NO_TRUTH_CACHE=1), cold cache (a fresh empty folder
   each time: the process compiles the model once), a cold library cache with the truth cache warm (the
   compile's own cost), the next process after a cold one and --no-compile (truth cached), interleaved.
3. The data span: the compiled fit of 50 orbits against 5 orbits, interleaved.
4. Campaigns: fits per CPU-second over 20 case I seeds on one problem (serial, this process),
   and the wall time of 40 fits (--cluster-fits) on a local Dask cluster (one worker per core) against serial.

    PYTHONPATH=. python benchmarks/compiled_fit.py [--repeats 5] [--process-repeats 3] [--cluster-fits 40]
        [--skip 1,2,3]
"""

import argparse
import math
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

from ggfit import campaign
from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.model import compiled
from ggfit.model.cases import CASES
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import simulate_record
from ggfit.simulation.simulate import TRUTHS

TARGETS = {
    "solve_s": 0.15,
    "process_s": 1.3,
    "cold_over_warm": 1.5,
    "span_ratio": 5.0,
    "fits_per_cpu_s": 8.0,
    "cluster_over_serial": 0.65,
}  # issue 10


def readings_for(case, orbits: float | None = None):
    count = 100 if orbits is None else math.ceil(orbits * 2 * math.pi / OBSERVATION_ARC_RAD)
    record, _ = simulate_record(ACTUAL, case, ("sun",), seed=1, count=count)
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


def time_runs(fitters_by_flag, repeats, check=False):
    """Interleaved: {flag: (median run s, median solver s, median run CPU s, last result)}."""
    walls = {flag: [] for flag in fitters_by_flag}
    solves = {flag: [] for flag in fitters_by_flag}
    cpus = {flag: [] for flag in fitters_by_flag}
    last = {}
    for _ in range(repeats):
        for flag, fitter in fitters_by_flag.items():
            with compiled.settings(compile=flag):
                start, cpu = time.perf_counter(), time.process_time()
                last[flag] = fitter.run(check=check)
                walls[flag].append(time.perf_counter() - start)
                cpus[flag].append(time.process_time() - cpu)
                solves[flag].append(last[flag].wall_s)
    return {
        flag: (
            statistics.median(walls[flag]),
            statistics.median(solves[flag]),
            statistics.median(cpus[flag]),
            last[flag],
        )
        for flag in fitters_by_flag
    }


def process_wall(extra, cache_dir, env=None, drop=(), fit_extra=()):
    """(wall s, CPU s of the child and its compiler) of one `ggfit fit --case I` process.

    env: variables to set; drop: variables to remove from the child's environment; fit_extra: fit's own options.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    child = {k: v for k, v in {**os.environ, **(env or {})}.items() if k not in drop}
    subprocess.run(
        [sys.executable, "-m", "ggfit", *extra, "--cache-dir", cache_dir, "fit", "--case", "I", *fit_extra],
        check=True,
        capture_output=True,
        env=child,
    )
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--process-repeats", type=int, default=3)
    parser.add_argument("--cluster-fits", type=int, default=40, help="fits of the cluster-against-serial campaign")
    parser.add_argument("--skip", default="", help="sections to skip, e.g. 1,2")
    args = parser.parse_args()
    skip = {int(s) for s in args.skip.split(",") if s}
    for number, section in ((1, canonical), (2, process), (3, data_span), (4, campaigns)):
        if number not in skip:
            section(args)
            print()


def canonical(args):
    case = CASES["I"]
    model = fitting_model(case)
    readings = readings_for(case)
    print(
        f"1. canonical fit: case I, sun, {readings.count} scalar readings, "
        f"steady, nine unknowns; medians of {args.repeats} interleaved runs"
    )
    print(f"{'method':<20}{'path':<10}{'run_s':>8}{'solve_s':>9}{'run_cpu_s':>10}{'iter':>6}{'cost':>12}")
    for method in ("multiple-shooting", "quasilinearization"):
        timed_fitters = fitters(model, readings, method)
        timed = time_runs(timed_fitters, args.repeats)
        for flag, (wall, solve, cpu, result) in timed.items():
            print(
                f"{method:<20}{'compiled' if flag else 'vm':<10}{wall:>8.3f}{solve:>9.3f}{cpu:>10.3f}"
                f"{result.iterations:>6}{result.cost:>12.6f} "
                f" {result.status}"
            )
        if method == "multiple-shooting":
            checked = time_runs({True: timed_fitters[True]}, args.repeats, check=True)[True]
            print(
                f"{method:<20}{'checked':<10}{checked[0]:>8.3f}"
                f"{checked[1]:>9.3f}{checked[2]:>10.3f}{checked[3].iterations:>6}"
                f"{checked[3].cost:>12.6f}  compiled, with the observability test at the guess (as the CLI runs)"
            )
        (cw, cs, cc, cr), (vw, vs, vc, vr) = timed[True], timed[False]
        shift = max(abs(a - b) / s for a, b, s in zip(cr.params, vr.params, vr.stderr))
        print(
            f"{method:<20}{'ratio':<10}{cw / vw:>8.3f}{cs / vs:>9.3f}{cc / vc:>10.3f} "
            f"  compiled/vm; estimates differ by {shift:.1e} stderr"
        )
        if method == "multiple-shooting":
            ms_solve = cs
    print(
        f"   target: solve <= {TARGETS['solve_s']} s warm: "
        f"{'met' if ms_solve <= TARGETS['solve_s'] else 'not met'} ({ms_solve:.3f} s)"
    )


def process(args):
    print(f"2. the whole 'ggfit fit --case I' process: medians of {args.process_repeats} interleaved runs")
    with tempfile.TemporaryDirectory() as warm_dir, tempfile.TemporaryDirectory() as pyc_dir:
        bytecode = ({"PYTHONPYCACHEPREFIX": pyc_dir}, ("PYTHONDONTWRITEBYTECODE",))
        process_wall([], warm_dir)  # fills the warm cache
        process_wall([], warm_dir, *bytecode)  # fills the bytecode cache
        runs = {
            "warm": [],
            "warm, bytecode cached": [],
            "warm, truth simulated": [],
            "cold": [],
            "cold library, truth cached": [],
            "next after cold": [],
            "no-compile": [],
            "warm, --no-consider": [],
        }
        for _ in range(args.process_repeats):
            runs["warm"].append(process_wall([], warm_dir))
            runs["warm, bytecode cached"].append(process_wall([], warm_dir, *bytecode))
            runs["warm, truth simulated"].append(process_wall([], warm_dir, {"GGFIT_NO_TRUTH_CACHE": "1"}))
            with tempfile.TemporaryDirectory() as cold_dir:
                runs["cold"].append(process_wall([], cold_dir))
                runs["next after cold"].append(process_wall([], cold_dir))
            with tempfile.TemporaryDirectory() as cold_dir:
                shutil.copytree(os.path.join(warm_dir, "truths"), os.path.join(cold_dir, "truths"))
                runs["cold library, truth cached"].append(process_wall([], cold_dir))
            runs["no-compile"].append(process_wall(["--no-compile"], warm_dir))
            runs["warm, --no-consider"].append(process_wall([], warm_dir, fit_extra=("--no-consider",)))
    med = {k: statistics.median(w for w, _ in v) for k, v in runs.items()}
    for k, v in med.items():
        print(f"{k:<24}{v:>8.3f} s wall {statistics.median(c for _, c in runs[k]):>8.3f} s CPU")
    print(f"cold/warm {med['cold'] / med['warm']:.3f}; cold/(warm, truth simulated) "
          f"{med['cold'] / med['warm, truth simulated']:.3f}; cold library with the truth cached/warm "
          f"{med['cold library, truth cached'] / med['warm']:.3f}; "
          f"warm/no-compile {med['warm'] / med['no-compile']:.3f}")
    bytecode = med["warm, bytecode cached"]
    print(
        f"   target: process <= {TARGETS['process_s']} s: "
        f"{'met' if med['warm'] <= TARGETS['process_s'] else 'not met'} ({med['warm']:.3f} s; "
        f"with bytecode cached {'met' if bytecode <= TARGETS['process_s'] else 'not met'}, {bytecode:.3f} s); "
        f"cold <= {TARGETS['cold_over_warm']}x warm: "
        f"{'met' if med['cold'] <= TARGETS['cold_over_warm'] * med['warm'] else 'not met'} "
        f"({med['cold'] / med['warm']:.2f}x)"
    )


def data_span(args):
    case = CASES["I"]
    model = fitting_model(case)
    print(f"3. data span, compiled multiple shooting (steady): medians of {args.repeats} interleaved runs")
    fitters = {}
    for orbits in (5.0, 50.0):
        fitters[orbits] = Fitter(model, readings_for(case, orbits), FitOptions())
        _ = fitters[orbits].problem
    walls, cpus, results = {o: [] for o in fitters}, {o: [] for o in fitters}, {}
    for _ in range(args.repeats):
        for orbits, fitter in fitters.items():
            start, cpu = time.perf_counter(), time.process_time()
            results[orbits] = fitter.run(check=False)
            walls[orbits].append(time.perf_counter() - start)
            cpus[orbits].append(time.process_time() - cpu)
    span = {o: (statistics.median(walls[o]), statistics.median(cpus[o])) for o in fitters}
    for orbits, result in results.items():
        print(
            f"{orbits:>5g} orbits {result.n_readings:>5} readings {span[orbits][0]:>8.3f} s "
            f"wall {span[orbits][1]:>8.3f} s CPU {result.iterations:>3} it.  {result.status}"
        )
    ratio, ratio_cpu = span[50.0][0] / span[5.0][0], span[50.0][1] / span[5.0][1]
    print(
        f"50/5 orbits {ratio:.2f} wall, {ratio_cpu:.2f} CPU   target <= "
        f"{TARGETS['span_ratio']}: {'met' if ratio <= TARGETS['span_ratio'] else 'not met'}"
    )


def campaigns(args):
    spec = campaign.CampaignSpec(seeds=tuple(range(1, 21)), count=100)
    with tempfile.TemporaryDirectory() as folder:
        compiled.kernels(fitting_model(CASES["I"]))  # warm cache, as a campaign's workers find it
        for label, off in (("truth simulated", "1"), ("truth cached", "")):
            os.environ["GGFIT_NO_TRUTH_CACHE"] = off
            campaign.WORKSPACE.clear()
            TRUTHS.clear()
            cpu = time.process_time()
            rows = campaign.run_campaign(
                spec, os.path.join(folder, f"serial20{off}.csv"), scheduler="serial", progress=False
            )
            total_cpu = time.process_time() - cpu
            fits = [float(r["cpu_s"]) for r in rows]
            rate = len(rows) / total_cpu
            rate_reused = (len(rows) - 1) / sum(fits[1:])
            print(
                f"4. campaign of 20 case I seeds on one problem (serial, warm library, {label}): "
                f"{len(rows)} fits, {sum(r['converged'] == '1' for r in rows)} converged"
            )
            print(
                f"   {total_cpu:.2f} CPU s in all (problem built once) = {rate:.2f} fits per CPU-second; "
                "after the first "
                f"fit {rate_reused:.2f}; first fit {fits[0]:.3f}, median fit {statistics.median(fits[1:]):.3f} CPU s"
            )
            print(
                f"   target >= {TARGETS['fits_per_cpu_s']} fits per CPU-second: "
                f"{'met' if rate >= TARGETS['fits_per_cpu_s'] else 'not met'} ({rate:.2f})"
            )
        os.environ.pop("GGFIT_NO_TRUTH_CACHE")
        big = campaign.CampaignSpec(seeds=tuple(range(1, args.cluster_fits + 1)), count=100)
        campaign.WORKSPACE.clear()
        TRUTHS.clear()
        start = time.perf_counter()
        campaign.run_campaign(big, os.path.join(folder, "serial40.csv"), scheduler="serial", progress=False)
        serial = time.perf_counter() - start
        start = time.perf_counter()
        local = campaign.run_campaign(big, os.path.join(folder, "local40.csv"), scheduler="local", progress=False)
        cluster = time.perf_counter() - start
        same = sorted(r["key"] for r in local) == sorted(f.key for f in big.fits())
        ratio = cluster / serial
        print(
            f"   {args.cluster_fits} fits: serial {serial:.2f} s, local cluster of {os.cpu_count()} workers "
            f"{cluster:.2f} s (startup included); ratio {ratio:.3f}; every fit once: {same}"
        )
        print(
            f"   target ratio <= {TARGETS['cluster_over_serial']}: "
            f"{'met' if ratio <= TARGETS['cluster_over_serial'] else 'not met'} ({ratio:.2f})"
        )


if __name__ == "__main__":
    main()
