"""gamma = 10 deg (node 80, sun 0), sun sensors + magnetometer, seeds 1-8, twin fits: convergence, median max
roll/pitch/yaw error and the weak-geometry warnings, with the magnetometer's noise (and variance) at NT nT.
Usage: python benchmarks/magnetometer_noise.py NT"""
import argparse

import numpy as np

from ggfit.model import instruments

parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("nt", nargs="?", type=float, default=100.0, help="the magnetometer's noise, nT (default 100)")
instruments.MAGNETOMETER_SIGMA_NT = parser.parse_args().nt
from ggfit.experiment.twin import twin_fit
from ggfit.model.cases import CASES, with_geometry

case = with_geometry(CASES["I"], node_deg=80.0, sun_longitude_deg=0.0)
rows = []
for seed in range(1, 9):
    r = twin_fit(case, instruments=("sun", "magnetometer"), seed=seed)
    err = np.abs(r.error_deg(0)).max(axis=0)
    weak = [w for w in r.result.warnings if w.startswith("weak geometry")]
    rows.append((r.result.status, err, bool(weak)))
    print(seed, r.result.status, err.round(4), "weak-geometry warning" if weak else "", flush=True)
med = np.median([e for _, e, _ in rows], axis=0)
print(f"{instruments.MAGNETOMETER_SIGMA_NT:g} nT: converged {sum(s == 'converged' for s, _, _ in rows)}/8, "
      f"median max roll/pitch/yaw {med.round(4)} deg, weak-geometry warning in {sum(w for *_, w in rows)}/8")
