"""Eccentricity: what a user loses by fitting a slightly eccentric orbit as the paper's circular one (beyond the paper).

Question: the truth flies case I's geometry on orbits of e = 0, 0.001, 0.005, 0.01 (perigee at the node,
the semi-major axis at 1400 km); its sun-sensor record is fitted with the orbit modelled (the environment
tabulated along it) and with the circular orbit of the same semi-major axis, node and mean phase assumed.
Eccentricity forces pitch at orbit rate, about 2e/(3K - 1) = 2.26 e rad for the assumed satellite, more
than the nine unknowns explain. The attitude error is taken against the local vertical the satellite
really flies: the circular fit's attitude is relative to its own (circular) orbit frame, carried to the
true one here. Reported: the median over seeds of the max roll, pitch and yaw error and of the reduced
chi-square, and how many fits converged, for each e and each orbit model.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ggfit import ACTUAL, CASES, Case, FitOptions
from ggfit.experiment.twin import fit_observations, fit_readings, truth_from
from ggfit.model import orbit as orbits
from ggfit.model.dynamics import euler_321
from ggfit.simulation.observe import simulate_record
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, figure, fmt, markdown_table, publish

NAME = "eccentricity"
ECCENTRICITIES = (0.0, 0.001, 0.005, 0.01)
REDUCED_ECCENTRICITIES = (0.0, 0.005)
SEEDS = tuple(range(1, 9))
REDUCED_SEEDS = (1, 2)
INSTRUMENTS = ("sun",)
OPTIONS = FitOptions(consider=False)
TARGET_MAX_DEG = 0.12  # median max roll and pitch error at e = 0.005, orbit modelled


def eccentric_case(e: float) -> Case:
    base = CASES["I"]
    return dataclasses.replace(base, name=f"I e={e:g}", orbit=dataclasses.replace(base.orbit, eccentricity=e))


def circular_of(case: Case) -> Case:
    return dataclasses.replace(case, name=case.name + " as circular",
                               orbit=dataclasses.replace(case.orbit, eccentricity=0.0, perigee_deg=0.0, j2=False))


def angles_321(c_bo: np.ndarray) -> np.ndarray:
    """Roll, pitch, yaw (rad) of C = R1(phi) R2(theta) R3(psi) (dynamics.euler_321)."""
    return np.array([math.atan2(c_bo[1, 2], c_bo[2, 2]), -math.asin(float(np.clip(c_bo[0, 2], -1.0, 1.0))),
                     math.atan2(c_bo[0, 1], c_bo[0, 0])])


def attitude_in_true_frame(x_nodes: np.ndarray, t_s: np.ndarray, assumed: Case, true: Case) -> np.ndarray:
    """(N, 3) roll, pitch, yaw (rad) relative to the true orbit frame of attitudes fitted relative to `assumed`'s."""
    true_frames, _ = orbits.frame_and_rate(orbits.source_of(true), t_s)
    assumed_frames, _ = orbits.frame_and_rate(orbits.source_of(assumed), t_s)
    out = np.empty((len(t_s), 3))
    for k in range(len(t_s)):
        c_bi = np.array(euler_321(x_nodes[k, 0:3])) @ assumed_frames[k]
        out[k] = angles_321(c_bi @ true_frames[k].T)
    return out


def run(e: float, seed: int, count: int) -> dict:
    """One record on the e orbit, fitted with the orbit modelled and assumed circular: max errors (deg), chi-square."""
    true = eccentric_case(e)
    record, observed = simulate_record(ACTUAL, true, INSTRUMENTS, seed, count)
    out = {}
    for label, assumed in (("modelled", true), ("circular", circular_of(true))):
        result = fit_readings(fit_observations([assumed], [record], INSTRUMENTS, OPTIONS))
        fitted = result.records[0]
        t_nodes = fitted.t_s[fitted.data_start:]
        truth = truth_from(observed, t_nodes, ACTUAL, true)
        attitude = attitude_in_true_frame(fitted.x_nodes[fitted.data_start:], t_nodes, assumed, true)
        err = np.degrees(np.angle(np.exp(1j * (attitude - truth[:, 0:3]))))
        out[label] = {"max": np.max(np.abs(err), axis=0), "chi2": result.reduced_chi2, "converged": result.converged,
                      "status": result.status}
    return out


def main(out_dir, reduced: bool = False) -> str:
    eccentricities = REDUCED_ECCENTRICITIES if reduced else ECCENTRICITIES
    seeds = REDUCED_SEEDS if reduced else SEEDS
    count = REDUCED_COUNT if reduced else FULL_COUNT
    runs = {e: [run(e, s, count) for s in seeds] for e in eccentricities}
    rows, medians = [], {}
    for e in eccentricities:
        for label in ("modelled", "circular"):
            maxes = np.array([r[label]["max"] for r in runs[e]])
            chi2 = np.median([r[label]["chi2"] for r in runs[e]])
            converged = sum(r[label]["converged"] for r in runs[e])
            medians[e, label] = np.median(maxes, axis=0)
            rows.append([f"{e:g}", label, *(fmt(v) for v in medians[e, label]), fmt(chi2), f"{converged}/{len(seeds)}"])
    table = markdown_table(["e", "orbit in the fit", "median max roll deg", "median max pitch deg",
                            "median max yaw deg", "median reduced chi2", "converged"], rows)
    fig = figure((7, 4.5))
    ax = fig.subplots()
    for label, style in (("modelled", "o-"), ("circular", "s--")):
        for j, angle in ((0, "roll"), (1, "pitch")):
            ax.semilogy(eccentricities, [max(medians[e, label][j], 1e-4) for e in eccentricities], style,
                        label=f"{angle}, orbit {label}")
    ax.set_xlabel("eccentricity of the truth's orbit")
    ax.set_ylabel("median max attitude error (deg)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="small")
    if 0.005 in eccentricities:
        m, c = medians[0.005, "modelled"], medians[0.005, "circular"]
        verdict = (f"Beyond the paper. At e = 0.005 ({len(seeds)} seeds, sun sensors): median max roll/pitch "
                   f"{m[0]:.3f}/{m[1]:.3f} deg with the orbit modelled (target at most {TARGET_MAX_DEG}), "
                   f"{c[0]:.3f}/{c[1]:.3f} deg with the circular orbit assumed.")
    else:
        verdict = "Beyond the paper (no e = 0.005 run in this selection)."
    return publish(out_dir, NAME, "Eccentricity: the orbit modelled against the circular assumption", __doc__, fig,
                   table, verdict)


if __name__ == "__main__":
    script_main(main)
