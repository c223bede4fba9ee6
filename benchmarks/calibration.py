"""Calibration of the consider covariance on satellites drawn from the tolerances (the consider_coverage study's part).

Three satellites draw(ASSUMED, N) (default N = 201, 202, 203, chosen before any was measured), seeds 1-8,
fitted in case I and jointly in II, I (consider on, sigma editing at 3), each predicted 24 h (I -> I,
II,I -> III). Prints, per fit kind and satellite and over the satellites: the attitude error over the
consider 1-sigma at the fit's nodes (RMS pooled, and the median of each fit's own RMS), the fractions of the
prediction inside 1 and 2 consider sigma, the largest consider |z| of the nine (alpha against the
principal tilt) and how many pass 3; then the largest |z| per unknown and the CPU time.

    python benchmarks/calibration.py [--satellites 201,202,203] [--seeds 1-8] [--hours 24] [--json out.json]
        [--shares] [--variance b4|exact] [--no-reading-biases] [--bias-free-truth]

Each drawn satellite's instruments read with its drawn reading biases (perturbed.reading_biases(ASSUMED, N));
--bias-free-truth reads without them, as before they were drawn. Satellites whose draw is not physical are
reported as refused, not replaced.
"""

from __future__ import annotations

import argparse
import json
import time
from dataclasses import replace

import numpy as np

from ggfit.io import checks
from ggfit.model.satellite import ASSUMED
from ggfit.studies import load_study


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--satellites", default="201,202,203", help="draw(ASSUMED, N) for each N: 201,202 or 401-424")
    parser.add_argument("--seeds", default="1-8")
    parser.add_argument("--hours", type=float, default=24.0)
    parser.add_argument("--fits", default="I;II,I -> III", help="which, separated by ';': I; II,I -> III")
    parser.add_argument("--json", metavar="PATH", help="every run's z-scores and figures")
    parser.add_argument("--shares", action="store_true",
                        help="also the prediction's consider variance by source (noise, each considered value)")
    parser.add_argument("--variance", default="b4", choices=("b4", "exact"),
                        help="the readings' variance model, as ggfit observe --variance (exact: the simulation's own)")
    parser.add_argument("--no-reading-biases", action="store_true",
                        help="fit on Table 1 assumed with zero reading-bias tolerances")
    parser.add_argument("--bias-free-truth", action="store_true",
                        help="the drawn satellites' instruments read without their drawn reading biases")
    args = parser.parse_args(argv)
    study = load_study("consider_coverage")
    seeds, satellites = checks.seeds(args.seeds), checks.seeds(args.satellites)
    fits = tuple(f for f in study.CALIBRATION_FITS if f[0] in args.fits.split(";"))
    start = time.process_time()
    fitting = None
    if args.no_reading_biases:
        fitting = replace(ASSUMED, tolerances=replace(ASSUMED.tolerances, sun_bias_deg=0.0, horizon_bias_deg=0.0,
                                                      damper_reading_bias_deg=0.0, magnetometer_bias_nt=0.0))
    results = study.calibration(satellites, seeds, fits, hours=args.hours, shares=args.shares, variance=args.variance,
                                fitting=fitting, truth_biases=not args.bias_free_truth)
    cpu = time.process_time() - start
    print(study.calibration_table(results))
    print()
    print(study.calibration_zmax_table(results))
    print()
    print(study.z_rms_table(results))
    print()
    if args.shares:
        print(study.shares_table(results))
        print()
        print(study.explained_table(results))
        print()
    print(study.calibration_verdict(results))
    print(f"{len(satellites)} satellites x {len(seeds)} seeds x {len(fits)} fit kinds: {cpu:.1f} s CPU")
    if args.json:
        out = {f"{label} | draw {n}": [{k: (v.tolist() if isinstance(v, np.ndarray) and v.ndim == 1 else v)
                                        for k, v in r.items()
                                        if k not in ("fit", "prediction", "shares", "linear", "error", "sigma")}
                                       | ({"fit_rms": np.sqrt(np.mean(r["fit"] ** 2, axis=0)).tolist(),
                                           "inside_1sigma": np.mean(np.abs(r["prediction"]) <= 1, axis=0).tolist(),
                                           "inside_2sigma": np.mean(np.abs(r["prediction"]) <= 2, axis=0).tolist(),
                                           "shares": {k: v.tolist() for k, v in (r["shares"] or {}).items()}}
                                          if "fit" in r else {})
                                       for r in runs]
               for (label, n), runs in results.items()}
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
