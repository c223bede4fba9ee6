"""A 2025-dated case I record whose truth flies the full IGRF (degree 13, exact at every step), fitted with the
dipole fitting model (the IGRF dipole of the epoch) and with the full-field one (tabulated); seeds 1-8.
Usage: python benchmarks/fitting_field.py [instruments ...]   e.g. sun   sun,magnetometer"""
import argparse
import time
from dataclasses import replace

import numpy as np

from ggfit.estimation.fit import fitting_model
from ggfit.experiment.pipeline import observation_case
from ggfit.experiment.twin import compare, fit_observations, fit_readings, observe_truth, truth_states
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model.cases import CASES

EPOCH = parse_epoch_utc("2025-03-01T00:00:00")
SEEDS = range(1, 9)
truth_case, _, physics, _ = observation_case(CASES["I"], EPOCH, "igrf")  # the dated case (full field) + exact truth
fits = {"dipole": replace(truth_case, field=replace(truth_case.field, coefficients=())), "igrf": truth_case}
parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("instruments", nargs="*", default=["sun", "sun,magnetometer"],
                    help="instrument sets, each comma-separated (default: sun and sun,magnetometer)")
for spec in parser.parse_args().instruments:
    instruments = tuple(spec.split(","))
    models = {k: fitting_model(c) for k, c in fits.items()}
    rows = {k: [] for k in fits}
    for k, case in fits.items():  # warm-up (compile, first calls), not timed
        recs, trajs = observe_truth((case,), instruments, 1, physics=physics)
        fit_readings(fit_observations((case,), recs, instruments, models=[models[k]]))
    for seed in SEEDS:
        recs, trajs = observe_truth((truth_case,), instruments, seed, physics=physics)
        for k, case in fits.items():
            fitter = fit_observations((case,), recs, instruments, models=[models[k]])
            c0 = time.process_time()
            result = fit_readings(fitter)
            cpu = time.process_time() - c0
            result, _ = compare(result, truth_states((case,), physics=physics, trajectories=trajs))
            err = result.records[0].attitude_error_deg["max"]
            rows[k].append((result.status, [err["roll"], err["pitch"], err["yaw"]], result.reduced_chi2, cpu))
            print(spec, seed, k, result.status, np.round(rows[k][-1][1], 4), round(result.reduced_chi2, 3),
                  f"{cpu:.3f} s", flush=True)
    for k in fits:
        conv = sum(r[0] == "converged" for r in rows[k])
        med = np.median([r[1] for r in rows[k]], axis=0)
        cpu = np.median([r[3] for r in rows[k]])
        print(f"{spec}: fit {k}: converged {conv}/8, median max roll/pitch/yaw {np.round(med, 4)} deg, "
              f"median chi2 {np.median([r[2] for r in rows[k]]):.3f}, median fit CPU {cpu:.3f} s")
    ratio = np.median([b[3] / a[3] for a, b in zip(rows["dipole"], rows["igrf"])])
    print(f"{spec}: fit CPU full field / dipole, median over seeds: {ratio:.2f}")
