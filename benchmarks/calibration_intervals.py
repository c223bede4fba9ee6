"""90 % bootstrap intervals of the pooled calibration figures, resampling satellites (each with all its seeds).

Reads the per-run JSON of `benchmarks/calibration.py --json`: per fit kind, the RMS of error / consider 1-sigma
and the 24-h fractions inside 1 and 2 sigma, each fit weighted alike (their node counts are alike), and the largest
consider |z| of the nine (alpha against the principal tilt): point value and 5-95 % interval over 2000 resamples
(seeded). How far a design's pooled figure can fall from its calibrated value by the satellites drawn alone: the
considered part of the error is one draw per satellite. Beside each, the spread over the satellites: the median of
their own figures, the satellite farthest from calibrated (ratio farthest from 1, inside 1 sigma farthest from
0.683, the lowest inside 2 sigma, the largest |z|) and how many satellites meet the target on their own.

    python benchmarks/calibration_intervals.py out.json [--draws 2000]
"""

from __future__ import annotations

import argparse
import json

import numpy as np

FIGURES = ("error / 1-sigma", "inside 1-sigma", "inside 2-sigma")
TARGETS = {"error / 1-sigma": (0.8, 1.2), "inside 1-sigma": (0.6, 0.8), "inside 2-sigma": (0.93, 1.0),
           "largest |z|": (0.0, 3.0)}
NINE = ("alpha_1", "alpha_2", "alpha_3", "d_1", "d_2", "d_3", "m_1", "m_2", "m_3")


def pooled(group: list) -> np.ndarray:
    """(3, 3) figures x axes of a list of satellites' runs."""
    runs = [r for satellite in group for r in satellite]
    return np.array([np.sqrt(np.mean([np.square(r["fit_rms"]) for r in runs], axis=0)),
                     np.mean([r["inside_1sigma"] for r in runs], axis=0),
                     np.mean([r["inside_2sigma"] for r in runs], axis=0)])


def largest_z(group: list) -> float:
    """The largest consider |z| of the nine over a list of satellites' runs."""
    return float(max(np.max(np.abs(r["z"])) for satellite in group for r in satellite))


def farthest(figure: str, values: np.ndarray) -> int:
    """The index of the satellite farthest from calibrated on this figure."""
    off = {"error / 1-sigma": np.abs(np.log(values)), "inside 1-sigma": np.abs(values - 0.683),
           "inside 2-sigma": -values, "largest |z|": values}[figure]
    return int(np.argmax(off))


def met(figure: str, value: float) -> bool:
    low, high = TARGETS[figure]
    return bool(low <= round(value, 3) <= high)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("json", help="the per-run JSON of benchmarks/calibration.py --json")
    parser.add_argument("--draws", type=int, default=2000)
    args = parser.parse_args(argv)
    with open(args.json) as f:
        data = json.load(f)
    gen = np.random.default_rng(0)
    print("| fit | satellites scored | figure | axis | target | pooled [5 %, 95 %] | met? | median of satellites | "
          "farthest satellite | satellites meeting it |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for label in dict.fromkeys(key.split(" | ")[0] for key in data):
        named = [(key.split(" | ")[1], scored) for key, runs in data.items() if key.split(" | ")[0] == label
                 if (scored := [r for r in runs if "fit_rms" in r])]
        satellites = [runs for _, runs in named]
        point = pooled(satellites)
        own = np.array([pooled([s]) for s in satellites])  # (satellites, 3, 3)
        picks = [gen.integers(0, len(satellites), len(satellites)) for _ in range(args.draws)]
        boots = np.array([pooled([satellites[i] for i in pick]) for pick in picks])
        low, high = np.percentile(boots, [5.0, 95.0], axis=0)
        rows = []
        for i, figure in enumerate(FIGURES):
            for a, axis in enumerate(("roll", "pitch", "yaw")):
                rows.append((figure, axis, point[i, a], low[i, a], high[i, a], own[:, i, a]))
        z_own = np.array([largest_z([s]) for s in satellites])
        z_boots = [largest_z([satellites[i] for i in pick]) for pick in picks]
        z_low, z_high = np.percentile(z_boots, [5.0, 95.0])
        rows.append(("largest |z|", "nine", largest_z(satellites), z_low, z_high, z_own))
        for figure, axis, value, a, b, values in rows:
            worst = farthest(figure, values)
            count = sum(met(figure, v) for v in values)
            print(f"| {label} | {len(satellites)} | {figure} | {axis} | {TARGETS[figure][0]:g}-{TARGETS[figure][1]:g} "
                  f"| {value:.3f} [{a:.3f}, {b:.3f}] | {'yes' if met(figure, value) else '**no**'} | "
                  f"{np.median(values):.3f} | {named[worst][0]}: {values[worst]:.3f} | {count}/{len(values)} |")
        zs = np.array([np.abs(r["z"]) for s in satellites for r in s])
        over = int(np.sum(zs > 3.0))
        where = np.unravel_index(np.argmax(zs), zs.shape)[1]
        print(f"| {label} | {len(satellites)} | \\|z\\| > 3 | {NINE[where]} largest | 0 | {over} of {zs.size} | | | | |")


if __name__ == "__main__":
    main()
