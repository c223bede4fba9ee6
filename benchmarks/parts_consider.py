"""Benchmark: the consider analysis on drawn satellites whose booms move their inertia (model/parts.py), case I.

Per truth (perturbed.draw(ASSUMED, N), and Table 1 actual), seeds: the attitude error over the consider 1-sigma
(rms over the data nodes and seeds of error/sigma, per axis), the mean consider 1-sigma, and the largest consider
z of the nine against true_unknowns (alpha: the tilt of the truth's principal axes). --before fits the same truths
as the consider did before the parts: the booms' rows move only the solar geometry (parts.moved_main_body
replaced, in this process only, after the truths are drawn), the old tolerances (products 10 kg m^2, moments 3%
of I11 and 7% of I33, no tilt or tip-mass rows), and its z takes alpha's truth as 0 (zc0) beside the tilt (zc).
zt: the z against the tilt over the covariance of that error, P + (S + T) C (S + T)' (a truth off by dc moves
the estimate by -S dc, consider.py; T = d truth / d rows, perturbed.truth_sensitivity): the consider sd
P + S C S' is the estimate's spread, wider than its error against a truth that moves with the rows as the
estimate does.

    PYTHONPATH=. python benchmarks/parts_consider.py [--truths 1,2,3,actual] [--seeds 1-4] [--before]
"""

import argparse
import dataclasses

import numpy as np

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.twin import record_error_deg, twin_fit
from ggfit.io import checks
from ggfit.model import parts
from ggfit.model.cases import CASES
from ggfit.model.perturbed import draw, true_unknowns, truth_sensitivity
from ggfit.model.satellite import ACTUAL, ASSUMED, Tolerances
from ggfit.model.unknowns import CONSIDERED, NAMES, PAPER_NAMES

OLD_TOLERANCES = dataclasses.replace(Tolerances(), moments_fraction=(0.03, 0.07), products_kg_m2=10.0,
                                     boom_tilt_deg=0.0, boom_tip_mass_fraction=0.0)


def _solar_only(mass_kg, com_m, root_m, nominal, moved):
    """The booms' rows without their mass: no change of inertia, centre of mass or mass."""
    return [[0.0] * 3 for _ in range(3)], list(com_m), mass_kg


def _tilt_relative_sd(analysis, columns: dict) -> np.ndarray:
    """(9,) sd of the estimate's error against true_unknowns: sqrt diag(P + (S + T) C (S + T)'), T's columns by
    row name (a reading bias moves no truth)."""
    t = np.array([columns.get(q.name, np.zeros(9)) for q in analysis.quantities]).T
    gap = analysis.sensitivity[:9] + t
    cov = analysis.noise_covariance[:9, :9] + gap @ np.diag(analysis.sigmas**2) @ gap.T
    return np.sqrt(np.diag(cov))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--truths", default="1,2,3,actual")
    parser.add_argument("--seeds", default="1-4")
    parser.add_argument("--before", action="store_true")
    args = parser.parse_args()
    truths = {name: ACTUAL if name == "actual" else draw(ASSUMED, int(name))[0] for name in args.truths.split(",")}
    satellite = ASSUMED
    names = [NAMES[i] for i in CONSIDERED]  # T with the parts' physics, before --before replaces it
    columns = dict(zip(names, truth_sensitivity(ASSUMED, names, ASSUMED).T))
    if args.before:
        parts.moved_main_body = _solar_only
        satellite = dataclasses.replace(ASSUMED, tolerances=OLD_TOLERANCES)
    print(f"{'truth':>7} {'err/sigma roll pitch yaw':>26} {'consider mean 1-sigma (deg)':>29}   largest |zc| (nine)"
          + ("   largest |zc0| (alpha 0)" if args.before else "") + "   largest |zt|")
    for name, truth in truths.items():
        true = true_unknowns(truth, ASSUMED)
        ratios, sigmas, zc, zc0, zt = [], [], [], [], []
        for seed in checks.seeds(args.seeds):
            twin = twin_fit(CASES["I"], options=FitOptions(consider=True), seed=seed, truth=truth, satellite=satellite)
            r = twin.result
            error = record_error_deg(r.records[0], twin.truths[0])
            sigma = r.consider.attitude_sigma_deg[0]["consider"]
            ratios.append(error / sigma)
            sigmas.append(sigma)
            zc.append((r.params[:9] - true) / r.consider_stderr[:9])
            zc0.append((r.params[:9] - np.r_[0.0, 0.0, 0.0, true[3:]]) / r.consider_stderr[:9])
            zt.append((r.params[:9] - true) / _tilt_relative_sd(r.consider, columns))
        rms = np.sqrt(np.mean(np.vstack(ratios) ** 2, axis=0))
        mean_sigma = np.mean(np.vstack(sigmas), axis=0)
        line = f"{name:>7}   {rms[0]:6.2f} {rms[1]:6.2f} {rms[2]:6.2f}      {mean_sigma[0]:7.4f} {mean_sigma[1]:7.4f} " \
               f"{mean_sigma[2]:7.4f}"
        for z in (zc, zc0, zt) if args.before else (zc, zt):
            z = np.abs(np.array(z))
            k = int(np.argmax(np.max(z, axis=0)))
            line += f"      {np.max(z):5.2f} ({PAPER_NAMES[k]}; alpha {np.max(z[:, :3]):4.2f})"
        print(line, flush=True)


if __name__ == "__main__":
    main()
