"""The season study over more seeds: per seed each estimate's worst geometry (24-h max pointing and |yaw|), summarised.

Runs studies/season.py's estimates and predictions (`run`) for --seeds and prints, per estimate, the
median (range) over the seeds of the worst geometry's max pointing and max |yaw|, and how many seeds
meet the targets (k = 4 within 0.12 deg, every other k within 0.10).

    python benchmarks/season_seeds.py [--seeds 1-16] [--json out.json]
"""

from __future__ import annotations

import argparse
import importlib.util
import json
from pathlib import Path

import numpy as np

from ggfit.io import checks


def season_module():
    spec = importlib.util.spec_from_file_location("season", Path(__file__).parents[1] / "studies" / "season.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="1-16")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    season = season_module()
    errors, costs = season.run(False, seeds=checks.seeds(args.seeds))
    out = {}
    for e in errors:
        rows = {s: {"worst_pointing_deg": max(v[0] for v in errors[e][s].values()),
                    "worst_yaw_deg": max(v[1] for v in errors[e][s].values()),
                    "fit_cpu_s": costs[e][s][0], "status": costs[e][s][1]} for s in errors[e]}
        out[e] = rows
        pointing = np.array([r["worst_pointing_deg"] for r in rows.values()])
        yaw = np.array([r["worst_yaw_deg"] for r in rows.values()])
        line = (f"{e}: worst geometry's max pointing {np.median(pointing):.3f} ({pointing.min():.3f}-"
                f"{pointing.max():.3f}) deg, max |yaw| {np.median(yaw):.3f} ({yaw.min():.3f}-{yaw.max():.3f})")
        if e.startswith("k = "):
            target = season.K4_TARGET_DEG if e == "k = 4" else season.K8_TARGET_DEG
            line += f"; {int(np.sum(pointing <= target))}/{len(pointing)} seeds within {target:g}"
        statuses = sorted({r["status"] for r in rows.values()})
        print(line + f"; {', '.join(statuses)}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
