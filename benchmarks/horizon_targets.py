"""The horizon's targets: how many days a case I (nine unknowns) and a case II (alpha, m) estimate hold, seeds 1-8.

--estimates "I-SSO nine" (or "I-60 nine"): case I's geometry on the sun-synchronous orbit (101.4 deg) or at 60 deg,
its node regressing.

Each seed's record (100 sun readings, Table 1 actual as the truth) is fitted with its consider
analysis, then swept over --days with the sun moving from the record's geometry (ggfit horizon's
work, experiment.horizon.horizon), consider bands on. Prints per seed the horizon (days) of the
pointing error and of its 2-sigma band at each reported threshold, the day-0 and largest daily
error, the fraction inside 2-sigma over the sweep and the sweep's CPU time; then the median and
range over the seeds.

    python benchmarks/horizon_targets.py [--days 90] [--seeds 1-8] [--truth actual|drawn] [--bands consider|noise|none]
        [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import statistics

import numpy as np

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.horizon import REPORTED_THRESHOLDS_DEG, horizon
from ggfit.experiment.predict import FittedSatellite
from ggfit.experiment.twin import twin_fit
from ggfit.io import checks
from ggfit.model.cases import ALTITUDE_M, CASES, Case, Orbit, Sun
from ggfit.model.perturbed import draw, reading_biases
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.model.unknowns import parse_unknowns
from ggfit.support.errors import GGFitError

# case I's geometry (the sunline in the plane at t = 0) on the sun-synchronous 1400-km orbit: the node turns +0.983
# deg/day by J2, near the sun's 0.986; and on a 60-deg orbit, the node -2.49 deg/day
SUN_SYNCHRONOUS_I = Case("I-SSO", Orbit(ALTITUDE_M, 101.4, 0.0, 0.0), Sun(0.0))
CASE_OF = {**CASES, "I-SSO": SUN_SYNCHRONOUS_I, "I-60": Case("I-60", Orbit(ALTITUDE_M, 60.0, 0.0, 0.0), Sun(0.0))}
ESTIMATES = {"I nine": ("I", "alpha,d,m"), "II alpha,m": ("II", "alpha,m"), "I-SSO nine": ("I-SSO", "alpha,d,m"),
             "I-60 nine": ("I-60", "alpha,d,m")}
DRAWN_SEED = 100  # --truth drawn: seed k's truth is draw(ASSUMED, DRAWN_SEED + k), its considered values off
# (read with reading_biases(ASSUMED, DRAWN_SEED + k))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=90.0)
    parser.add_argument("--seeds", default="1-8")
    parser.add_argument("--json", metavar="PATH")
    parser.add_argument("--truth", default="actual", choices=("actual", "drawn"),
                        help="Table 1 actual, or per seed a satellite drawn from Table 1 assumed's tolerances")
    parser.add_argument("--bands", default="consider", choices=("consider", "noise", "none"),
                        help="the sweep's bands (none: the error against the truth alone, fast over a year)")
    parser.add_argument("--estimates", default="I nine;II alpha,m",
                        help="which, separated by ';': " + "; ".join(ESTIMATES))
    args = parser.parse_args(argv)
    seeds = checks.seeds(args.seeds)
    out = {}
    for label in args.estimates.split(";"):
        case_name, unknowns = ESTIMATES[label]
        rows = []
        for seed in seeds:
            try:
                truth = ACTUAL if args.truth == "actual" else draw(ASSUMED, DRAWN_SEED + seed)[0]
            except GGFitError as exc:  # a draw no rigid body can have: reported, not replaced
                print(f"{label} seed {seed}: draw {DRAWN_SEED + seed} refused ({exc})", flush=True)
                continue
            options = FitOptions(unknowns=parse_unknowns(unknowns), consider=args.bands == "consider")
            biases = None if args.truth == "actual" else reading_biases(ASSUMED, DRAWN_SEED + seed)
            fitted = FittedSatellite.from_result(twin_fit(CASE_OF[case_name], options=options, seed=seed,
                                                          truth=truth, biases=biases).result)
            h = horizon(fitted, CASE_OF[case_name], args.days, bands=None if args.bands == "none" else args.bands,
                        truth_satellite=truth, truth_label=args.truth)
            cover = h.coverage() or {n: float("nan") for n in ("roll", "pitch", "yaw")}
            row = {"seed": seed, "cpu_s": h.cpu_s, "day0_pointing_deg": float(h.max_pointing_deg[0]),
                   "max_pointing_deg": float(np.max(h.max_pointing_deg)),
                   "min_daily_pointing_deg": float(np.min(h.max_pointing_deg)),
                   "inside_2sigma": cover, "gamma_deg": [float(h.gamma_deg[0]), float(h.gamma_deg[-1])],
                   "horizon": {f"{k:g}": v for k, v in h.by_threshold.items()}}
            rows.append(row)
            print(f"{label} seed {seed}: day-0 {row['day0_pointing_deg']:.4f} deg, max {row['max_pointing_deg']:.4f}, "
                  f"inside 2-sigma {', '.join(f'{n} {v:.3f}' for n, v in cover.items())}, {h.cpu_s:.1f} s CPU; "
                  + "; ".join(f"{k:g}: {e if e is None else round(e, 2)} / {b if b is None else round(b, 2)}"
                              for k, (e, b) in h.by_threshold.items()), flush=True)
        out[label] = rows
        for k in REPORTED_THRESHOLDS_DEG:
            for which, col in (("error", 0), ("band", 1))[: 1 if args.bands == "none" else 2]:
                values = [r["horizon"][f"{k:g}"][col] for r in rows]
                span = [args.days if v is None else v for v in values]  # None: held over the whole sweep
                print(f"{label} horizon at {k:g} deg ({which}): median {statistics.median(span):.2f} days, "
                      f"range {min(span):.2f}-{max(span):.2f} (held the whole sweep: {values.count(None)}/{len(rows)})")
        inside = [min(r["inside_2sigma"].values()) for r in rows]
        per_angle = {n: statistics.median(r["inside_2sigma"][n] for r in rows) for n in ("roll", "pitch", "yaw")}
        print(f"{label}: fraction inside 2-sigma, median over seeds: "
              + ", ".join(f"{n} {v:.3f}" for n, v in per_angle.items()))
        print(f"{label}: worst angle's fraction inside 2-sigma: median {statistics.median(inside):.3f}, "
              f"min {min(inside):.3f}; CPU per sweep median {statistics.median(r['cpu_s'] for r in rows):.1f} s")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
