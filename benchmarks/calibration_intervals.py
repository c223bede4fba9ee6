"""90 % bootstrap intervals of the pooled calibration figures, resampling satellites (each with all its seeds).

Reads the per-run JSON of `benchmarks/calibration.py --json`: per fit kind, the RMS of error / consider 1-sigma
and the 24-h fractions inside 1 and 2 sigma, each fit weighted alike (their node counts are alike), point value
and 5-95 % interval over 2000 resamples (seeded). How far a design's pooled figure can fall from its
calibrated value by the satellites drawn alone: the considered part of the error is one draw per satellite.

    python benchmarks/calibration_intervals.py out.json [--draws 2000]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

FIGURES = ("error / 1-sigma", "inside 1-sigma", "inside 2-sigma")


def pooled(group: list) -> np.ndarray:
    """(3, 3) figures x axes of a list of satellites' runs."""
    runs = [r for satellite in group for r in satellite]
    return np.array([np.sqrt(np.mean([np.square(r["fit_rms"]) for r in runs], axis=0)),
                     np.mean([r["inside_1sigma"] for r in runs], axis=0),
                     np.mean([r["inside_2sigma"] for r in runs], axis=0)])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json", help="the per-run JSON of benchmarks/calibration.py --json")
    parser.add_argument("--draws", type=int, default=2000)
    args = parser.parse_args(argv)
    with open(args.json) as f:
        data = json.load(f)
    gen = np.random.default_rng(0)
    print("| fit | satellites scored | figure | roll | pitch | yaw |")
    print("|---|---|---|---|---|---|")
    for label in dict.fromkeys(key.split(" | ")[0] for key in data):
        satellites = [scored for key, runs in data.items() if key.split(" | ")[0] == label
                      if (scored := [r for r in runs if "fit_rms" in r])]
        point = pooled(satellites)
        boots = np.array([pooled([satellites[i] for i in gen.integers(0, len(satellites), len(satellites))])
                          for _ in range(args.draws)])
        low, high = np.percentile(boots, [5.0, 95.0], axis=0)
        for i, figure in enumerate(FIGURES):
            cells = [f"{v:.2f} [{a:.2f}, {b:.2f}]" for v, a, b in zip(point[i], low[i], high[i])]
            print(f"| {label} | {len(satellites)} | {figure} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
