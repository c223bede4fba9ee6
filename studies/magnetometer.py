"""Magnetometer: what a three-axis magnetometer adds to the sun sensors (beyond the paper).

Question: in case I and in a weak geometry (gamma = 10 deg: node 80, sun longitude 0, the sunline
near the orbit normal), fitting the nine unknowns with the sun sensors alone, the magnetometer alone
(B_b = C_bi B_i, 100 nT white noise per axis, a 300 nT bias per axis considered) and both: the
standard deviations of the nine (noise only, from the fit's covariance), the RMS and max attitude
error against the truth, how many fits converge and whether the weak-geometry warning still fires.
Medians over seeds.
"""

from __future__ import annotations

import numpy as np

from ggfit import CASES, UNKNOWNS, FitOptions, twin_fit
from ggfit.model.cases import with_geometry
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, figure, fmt, markdown_table, publish

NAME = "magnetometer"
GEOMETRIES = {"I": CASES["I"], "gamma 10": with_geometry(CASES["I"], node_deg=80.0, sun_longitude_deg=0.0)}
INSTRUMENT_SETS = (("sun",), ("magnetometer",), ("sun", "magnetometer"))
SEEDS = tuple(range(1, 9))
REDUCED_SEEDS = (1,)
OPTIONS = FitOptions(consider=False)
TARGET_MAX_DEG = 0.15  # gamma = 10 deg, sun sensors and magnetometer: median max roll and pitch


def run(case, instruments, seed: int, count: int) -> dict:
    twin = twin_fit(case, instruments, OPTIONS, count=count, seed=seed)
    r = twin.result
    err = np.abs(twin.error_deg(0))
    return {"converged": r.converged, "max": err.max(axis=0), "rms": np.sqrt(np.mean(err**2, axis=0)),
            "sd": np.asarray(r.stderr[:9]) * np.array([u.factor for u in UNKNOWNS[:9]]),
            "weak": any(w.startswith("weak geometry") for w in r.warnings), "chi2": r.reduced_chi2}


def main(out_dir, reduced: bool = False) -> str:
    seeds = REDUCED_SEEDS if reduced else SEEDS
    count = REDUCED_COUNT if reduced else FULL_COUNT
    rows, medians = [], {}
    for label, case in GEOMETRIES.items():
        for instruments in INSTRUMENT_SETS:
            runs = [run(case, instruments, s, count) for s in seeds]
            key = (label, "+".join(instruments))
            med = {k: np.median([r[k] for r in runs], axis=0) for k in ("max", "rms", "sd", "chi2")}
            medians[key] = med
            rows.append([label, key[1], f"{sum(r['converged'] for r in runs)}/{len(seeds)}",
                         f"{sum(r['weak'] for r in runs)}/{len(seeds)}", *(fmt(v) for v in med["rms"]),
                         *(fmt(v) for v in med["max"]), fmt(med["chi2"]), *(fmt(v) for v in med["sd"])])
    table = markdown_table(["geometry", "instruments", "converged", "weak warning", "rms roll", "rms pitch",
                            "rms yaw", "max roll", "max pitch", "max yaw", "red. chi2",
                            *(f"sd {u.name} ({u.unit})" for u in UNKNOWNS[:9])], rows)
    fig = figure((8, 4.5))
    ax = fig.subplots()
    labels = list(medians)
    x = np.arange(len(labels))
    for j, angle in enumerate(("roll", "pitch", "yaw")):
        ax.bar(x + (j - 1) * 0.25, [medians[k]["max"][j] for k in labels], 0.25, label=f"max {angle}")
    ax.set_xticks(x, [f"{g}\n{i}" for g, i in labels], fontsize="small")
    ax.set_yscale("log")
    ax.set_ylabel("median max attitude error (deg)")
    ax.legend(fontsize="small")
    ax.grid(alpha=0.3, which="both", axis="y")
    both = medians["gamma 10", "sun+magnetometer"]["max"]
    sun = medians["gamma 10", "sun"]["max"]
    verdict = (f"Beyond the paper. gamma = 10 deg ({len(seeds)} seeds): median max roll/pitch {both[0]:.3f}/"
               f"{both[1]:.3f} deg with sun sensors and magnetometer (target at most {TARGET_MAX_DEG}), "
               f"{sun[0]:.3f}/{sun[1]:.3f} deg with sun sensors alone.")
    return publish(out_dir, NAME, "Magnetometer: sun sensors, magnetometer, both", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
