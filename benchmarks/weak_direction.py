"""The weak direction at small gamma: Cramer-Rao sd at the guess (the fit's observability test, fit.check_observable)
of case I-like geometries with the sun sensors, sun + magnetometer, and sun + magnetometer + the full true attitude
(roll, pitch, yaw) at every sample with noise SIGMA_ATT_DEG. Thresholds: unknowns.weak_sd (alpha 3 deg, d 5 m).
Usage: python benchmarks/weak_direction.py [gamma_deg ...]"""
import argparse
import math

import casadi
import numpy as np

from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import Group, Readings, readings_from_record
from ggfit.experiment.twin import observe_truth
from ggfit.model import instruments as inst
from ggfit.model.cases import CASES, with_geometry
from ggfit.model.unknowns import UNKNOWNS

SIGMAS_ATT_DEG = (0.1, 0.01)
MAGNETOMETER_NT = (30.0, 10.0)
inst.INSTRUMENTS["attitude"] = inst.Instrument("attitude", (0,), 3, 0, None,
                                               lambda sun_b, x, head, field_b: casadi.vertcat(x[0], x[1], x[2]))


def report(label, fitter, x_refs):
    h = fitter.information(x_refs, np.zeros(fitter.n_params))
    scales = fitter.nominal_scales()
    cov = np.linalg.pinv((h * scales).T @ (h * scales)) * np.outer(scales, scales)
    sel = list(fitter.selection)
    thr = np.array([UNKNOWNS[i].weak_sd for i in sel])
    k = len(sel)
    scaled = cov[:k, :k] / np.outer(thr, thr)
    vals, vecs = np.linalg.eigh(scaled)
    v = vecs[:, -1] * np.sign(vecs[2, -1] or 1.0)
    terms = " ".join(f"{v[j]:+.2f} {UNKNOWNS[sel[j]].name}" for j in np.argsort(-np.abs(v))[:3])
    sd = np.sqrt(np.diag(cov))
    warned = any(w.startswith("weak geometry") for w in fitter.check_observable(x_refs, np.zeros(fitter.n_params)))
    print(f"  {label:34s} sd alpha_3 {math.degrees(sd[2]):6.3f} deg, d_1 {sd[3]:6.3f} m; weakest direction "
          f"{terms}: sd {math.sqrt(vals[-1]):.3f} thresholds; warning at the guess: {warned}", flush=True)


parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
parser.add_argument("gamma_deg", nargs="*", type=float, default=[10.0], help="sun-orbit angles, deg (default 10)")
for gamma in parser.parse_args().gamma_deg:
    case = with_geometry(CASES["I"], node_deg=90.0 - gamma, sun_longitude_deg=0.0)
    print(f"gamma {case.sun_orbit_angle_deg():.1f} deg (node {90 - gamma:g}, sun 0)")
    model = fitting_model(case)
    (record,), (truth,) = observe_truth((case,), ("sun", "magnetometer"), 1)
    sun = readings_from_record(record, ("sun",))
    both = readings_from_record(record, ("sun", "magnetometer"))
    t = record.time_s[record.instrument == "sun"]
    t = np.unique(record.time_s)
    x_true = np.array([truth.x[np.argmin(np.abs(truth.t_s - tk))] for tk in t])
    for label, readings in (("sun sensors", sun), ("sun + magnetometer", both)):
        fitter = Fitter(model, readings, FitOptions())
        report(label, fitter, fitter.reference(np.zeros(fitter.n_params)))
    for nt in MAGNETOMETER_NT:  # the magnetometer's noise scaled from its 100 nT (sigmas only: values unused here)
        groups = tuple(Group(g.key, g.t_s, g.value_rad, g.sigma_rad * (nt / 100.0 if g.key[0] == "magnetometer" else 1))
                       for g in both.groups)
        fitter = Fitter(model, Readings(groups), FitOptions())
        report(f"sun + magnetometer at {nt:g} nT", fitter, fitter.reference(np.zeros(fitter.n_params)))
    for s_deg in SIGMAS_ATT_DEG:
        att = Group(("attitude", 0), t, x_true[:, 0:3], np.full((len(t), 3), math.radians(s_deg)))
        fitter = Fitter(model, Readings(both.groups + (att,)), FitOptions())
        report(f"sun + magnetometer + attitude {s_deg:g} deg", fitter, fitter.reference(np.zeros(fitter.n_params)))
        fitter = Fitter(model, Readings((att,)), FitOptions())
        report(f"attitude {s_deg:g} deg alone", fitter, fitter.reference(np.zeros(fitter.n_params)))
