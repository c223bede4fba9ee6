"""Figure 7 of TN D-5592: predicting another sun-orbit geometry from a short-term estimate.

Question: fit at Omega = 60 (sunline 30 deg from the orbit normal; six unknowns, as the paper did
there) and predict Omega = 0, and fit at Omega = 0 (nine unknowns) and predict Omega = 60: how
large are the errors? Paper: "the pointing error was predicted to within nearly 0.1 deg, but the
prediction of the yaw motion was poor", and yaw from the Omega = 60 estimate was somewhat the better.
"""

from __future__ import annotations

import ggfit
from ggfit.studies import _common as common
from ggfit.studies import script_main
from ggfit.studies._protocol import FIG7_PAIRS, NOISE_FREE, SEEDS, fig7_run, median_seed, seed_prediction, spread_text

NAME = "fig7_prediction"
POINTING_TARGET_DEG = {"II": 0.12, "I": 0.2}  # by fit case: II -> I and I -> II, median seed


def spread_rows(count: int, hours: float, seeds) -> tuple[list, dict]:
    """Rows (seed 1, median over seeds with range, noise-free floor) per pair and the medians of pointing and yaw.

    The first seed's prediction is the banded run of the figure, the others predict from `ggfit campaign`'s fits.
    """
    rows, medians = [], {}
    for pair, (fc, unk, tc) in enumerate(FIG7_PAIRS):
        first = fig7_run(pair, seeds[0], count, hours, bands=True).prediction
        sums = [p.summary() for p in (first, *(seed_prediction(pair, s, count, hours, seeds) for s in seeds[1:]))]
        floor = fig7_run(pair, NOISE_FREE, count, hours).prediction.summary()
        pointing = [s["max_pointing_deg"] for s in sums]
        max_yaw = [s["max_deg"]["yaw"] for s in sums]
        rms_yaw = [s["rms_deg"]["yaw"] for s in sums]
        medians[fc] = {"pointing": median_seed(pointing), "max_yaw": median_seed(max_yaw),
                       "rms_yaw": median_seed(rms_yaw), "floor_pointing": floor["max_pointing_deg"],
                       "seed1_pointing": pointing[0]}
        label = f"{fc} ({unk}) -> {tc}"
        rows.append([label, f"seed {seeds[0]}", f"{pointing[0]:.3f}", f"{max_yaw[0]:.3f}", f"{rms_yaw[0]:.3f}"])
        if len(seeds) > 1:
            rows.append([label, f"median (range), seeds {seeds[0]}-{seeds[-1]}", spread_text(pointing),
                         spread_text(max_yaw), spread_text(rms_yaw)])
        rows.append([label, "noise-free floor", f"{floor['max_pointing_deg']:.3f}", f"{floor['max_deg']['yaw']:.3f}",
                     f"{floor['rms_deg']['yaw']:.3f}"])
    return rows, medians


def main(out_dir, reduced: bool = False) -> str:
    count = common.REDUCED_COUNT if reduced else common.FULL_COUNT
    hours = 3.0 if reduced else 24.0
    seeds = SEEDS[:1] if reduced else SEEDS
    runs = [fig7_run(pair, seeds[0], count, hours, bands=not reduced) for pair in range(len(FIG7_PAIRS))]
    fig = common.figure((10, 6.5))
    axes = fig.subplots(3, 2, sharex=True)
    for c, ((fc, unk, tc), run) in enumerate(zip(FIG7_PAIRS, runs)):
        for r, (col, name) in enumerate(common.PANELS):
            common.plot_prediction(axes[r, c], run.prediction, col)
            common.error_axes(axes[r, c], name)
        axes[0, c].set_title(f"fit case {fc} ({unk}) -> predict case {tc}, seed {seeds[0]}", fontsize="medium")
        axes[-1, c].set_xlabel("hours")
    rows = [[f"{fc} ({unk})", tc, f"{run.fit.attitude_error_deg['max']['yaw']:.3f}",
             *common.prediction_cells(run.prediction.summary())] for (fc, unk, tc), run in zip(FIG7_PAIRS, runs)]
    table = (f"Seed {seeds[0]}, {hours:g} h (deg):\n\n"
             + common.markdown_table(["fit on", "predict", "fit max yaw", *common.PREDICTION_HEADER], rows))
    spread, medians = spread_rows(count, hours, seeds)
    table += ("\n\nSeed, spread over seeds and the noise-free floor (the fit of the truth's exact readings: model "
              "error alone), deg:\n\n"
              + common.markdown_table(["fit -> predict", "record", "max pointing", "max yaw", "rms yaw"], spread))
    who = "median" if len(seeds) > 1 else f"seed {seeds[0]}"
    better = min(medians, key=lambda fc: medians[fc]["max_yaw"])
    verdict = ("Paper: pointing within nearly 0.1 deg, yaw poor, the Omega = 60 estimate the better for yaw. ggfit ("
               + f"{hours:g} h, {who} over seeds {seeds[0]}-{seeds[-1]}): "
               + "; ".join(f"{fc}->{tc}: max pointing {m['pointing']:.3f} deg (target {POINTING_TARGET_DEG[fc]:g}; "
                           f"seed {seeds[0]} {m['seed1_pointing']:.3f}, noise-free {m['floor_pointing']:.3f}), "
                           f"max yaw {m['max_yaw']:.3f} deg, RMS yaw {m['rms_yaw']:.3f} deg"
                           for (fc, _, tc), m in zip(FIG7_PAIRS, medians.values()))
               + f". The better yaw comes from the case {better} estimate (Omega = "
               f"{ggfit.CASES[better].orbit.node_deg:g}).")
    return common.publish(out_dir, NAME, "Figure 7: prediction for another geometry", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
