"""Figures 8 and 9 of TN D-5592: a joint fit of two geometries and its 24-hour predictions midway.

Question: fit 50 observations at Omega = 60 deg (case II, gamma = 30) and 50 at Omega = 0 (case I,
gamma = 90) as one data sample sharing the nine unknowns, each record with its own steady motion:
how well does it fit each record, and how well does it predict a day at the midway geometries,
Omega = 30, lambda = 0 (case III, equinox) and case IV (solstice, gamma about 60)? Paper: roll and
pitch fitted as well as from 100 observations of one geometry, yaw error "about doubled" but much
smaller than in figure 7; in the predictions, roll and pitch errors of the same size as in a fit,
yaw about twice that with a 24-hour variation (a dipole error).
"""

from __future__ import annotations

import math

from ggfit import CASES
from ggfit.studies import _common as common
from ggfit.studies import _protocol as protocol
from ggfit.studies import script_main

NAME = "fig8_9_joint_fit"
FIT_RATIO_TARGET = 1.3  # joint max roll/pitch within 1.3x the same record alone
MIDWAY_POINTING_TARGET_DEG = 0.12  # figure 9, median seed
MIDWAY_YAW_RATIO_TARGET = 2.5  # prediction RMS yaw over the joint fit's own RMS yaw


def seed_numbers(records, singles, predictions) -> dict:
    """The figure 8-9 measures of one joint fit from its records' attitude errors (`twin.attitude_error`), the
    single-geometry fits' (None: fit ratio NaN) and its predictions. fit_ratio: the largest joint max roll or pitch
    over the same record's alone (figure 8: paper 'equivalent')."""
    out = {"fit_ratio": math.nan if singles is None else
           max(p["max"][n] / s["max"][n] for p, s in zip(records, singles) for n in ("roll", "pitch"))}
    fit_rms_yaw = max(e["rms"]["yaw"] for e in records)  # the joint fit's own, the larger of its records'
    for t, p in predictions.items():
        s = p.summary()
        out[f"{t}_pointing"] = s["max_pointing_deg"]
        out[f"{t}_yaw_ratio"] = s["rms_deg"]["yaw"] / fit_rms_yaw
    return out


def run_numbers(run, singles) -> dict:
    """seed_numbers of a JointRun and its single-geometry FitResults (or None)."""
    return seed_numbers([p.attitude_error_deg for p in run.joint.records],
                        None if singles is None else [s.attitude_error_deg for s in singles], run.predictions)


def spread_rows(count_each: int, hours: float, seeds, with_singles: bool = True) -> tuple[list, dict]:
    """Rows of seed 1, median (range) over seeds and noise-free floor, and the medians by measure. Seed 1 and the
    floor are the study's own fits; the other seeds are `ggfit campaign`'s (`seed_joint`)."""
    first = protocol.joint_run(seeds[0], count_each, hours, bands=True)
    per_seed = [run_numbers(first, protocol.joint_singles(seeds[0], count_each) if with_singles else None)]
    per_seed += [seed_numbers(*protocol.seed_joint(s, count_each, hours, with_singles, seeds)) for s in seeds[1:]]
    floor = run_numbers(protocol.joint_run(protocol.NOISE_FREE, count_each, hours),
                        protocol.joint_singles(protocol.NOISE_FREE, count_each) if with_singles else None)
    keys = list(floor)
    medians = {k: protocol.median_seed([n[k] for n in per_seed]) for k in keys}
    medians.update({f"floor_{k}": floor[k] for k in keys}, **{f"seed1_{k}": per_seed[0][k] for k in keys})
    rows = [[f"seed {seeds[0]}", *(f"{per_seed[0][k]:.3f}" for k in keys)]]
    if len(seeds) > 1:
        rows.append([f"median (range), seeds {seeds[0]}-{seeds[-1]}",
                     *(protocol.spread_text([n[k] for n in per_seed]) for k in keys)])
    rows.append(["noise-free floor", *(f"{floor[k]:.3f}" for k in keys)])
    return rows, medians


def main(out_dir, reduced: bool = False) -> str:
    count_each = 20 if reduced else common.FULL_COUNT // 2
    hours = 3.0 if reduced else 24.0
    seeds = protocol.SEEDS[:1] if reduced else protocol.SEEDS
    # Reduced: no single-geometry fits, since case II alone with nine unknowns and 40 observations does not converge.
    singles = None if reduced else protocol.joint_singles(seeds[0], count_each)
    run = protocol.joint_run(seeds[0], count_each, hours, bands=not reduced)
    joint, preds = run.joint, run.predictions
    fig = common.figure((11, 7))
    axes = fig.subplots(3, 3, sharex="col")
    for c, (name, part, err) in enumerate(zip(protocol.JOINT_RECORDS, joint.records, run.errors_deg)):
        orbits = part.t_s[part.data_start:] / CASES[name].orbit.period_s
        for r, col in enumerate((1, 0, 2)):
            axes[r, 0].plot(orbits + (0 if c == 0 else orbits[-1] + 0.2), err[:, col], ".-", ms=2.5, lw=0.7,
                            color=f"C{c}", label=f"case {name}")
    for c, target in enumerate(protocol.MIDWAY, start=1):
        for r, col in enumerate((1, 0, 2)):
            common.plot_prediction(axes[r, c], preds[target], col)
        axes[0, c].set_title(f"fig. 9{'ab'[c - 1]}: predict case {target}", fontsize="medium")
        axes[-1, c].set_xlabel("hours")
    axes[0, 0].set_title("fig. 8: joint fit, II then I", fontsize="medium")
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("orbits of data (records side by side)")
    for r, (_, name) in enumerate(common.PANELS):
        for c, ax in enumerate(axes[r]):
            common.error_axes(ax, None if c else name)
    fig.suptitle(f"Figures 8-9 (ggfit): joint fit of {count_each}+{count_each} sun observations, nine unknowns, "
                 f"seeds {seeds[0]}, {seeds[0] + 1}")

    rows = []
    for k, (name, part) in enumerate(zip(protocol.JOINT_RECORDS, joint.records)):
        rows.append([f"{name} ({count_each} obs, joint, seed {seeds[0] + k})", joint.status,
                     *common.error_cells(part.attitude_error_deg)])
        if singles is not None:
            rows.append([f"{name} ({2 * count_each} obs, alone, seed {seeds[0] + k})", singles[k].status,
                         *common.error_cells(singles[k].attitude_error_deg)])
    table = common.markdown_table(["record", "status", *common.ERROR_HEADER], rows)
    pred_rows = [[target, f"{hours:g}", *common.prediction_cells(p.summary())] for target, p in preds.items()]
    table += (f"\n\nPredictions from the joint estimate, seed {seeds[0]} (deg):\n\n"
              + common.markdown_table(["predict", "hours", *common.PREDICTION_HEADER], pred_rows))
    table += (f"\n\nJoint fit: {joint.status}, {joint.iterations} IPOPT iterations, {joint.wall_s:.2f} s, "
              f"reduced chi-square {joint.reduced_chi2:.3f}.")
    spread, med = spread_rows(count_each, hours, seeds, with_singles=singles is not None)
    table += ("\n\nSeed, spread over seeds (joint records of seeds s, s + 1; alone: the same records with twice the "
              "observations) and the noise-free floor (the truth's exact readings: model error alone):\n\n"
              + common.markdown_table(["record", "joint / alone max roll, pitch",
                                       *(f"{t}: {m}" for t in protocol.MIDWAY
                                         for m in ("max pointing", "rms yaw / fit rms yaw"))], spread))

    who = "median" if len(seeds) > 1 else f"seed {seeds[0]}"
    yaw_ratio = ([math.nan] * len(joint.records) if singles is None else
                 [p.attitude_error_deg["rms"]["yaw"] / s.attitude_error_deg["rms"]["yaw"]
                  for p, s in zip(joint.records, singles)])
    verdict = (f"Paper (fig. 8): roll and pitch as from 100 observations of one geometry, yaw error about doubled. "
               f"ggfit ({who} over seeds {seeds[0]}-{seeds[-1]}): "
               f"joint max roll/pitch over the same record alone {med['fit_ratio']:.2f}x at worst "
               f"(target {FIT_RATIO_TARGET:g}; seed {seeds[0]} {med['seed1_fit_ratio']:.2f}, "
               f"noise-free {med['floor_fit_ratio']:.2f}); seed {seeds[0]} joint/alone RMS yaw "
               + ", ".join(f"{r:.2f}" for r in yaw_ratio) + " (II, I). "
               f"Paper (fig. 9): roll, pitch as in a fit, yaw about twice a short fit's. ggfit ({hours:g} h, {who}): "
               + "; ".join(f"{t}: max pointing {med[t + '_pointing']:.3f} deg (target {MIDWAY_POINTING_TARGET_DEG:g}; "
                           f"seed {seeds[0]} {med['seed1_' + t + '_pointing']:.3f}, "
                           f"noise-free {med['floor_' + t + '_pointing']:.3f}), RMS yaw {med[t + '_yaw_ratio']:.2f}x "
                           f"the joint fit's RMS yaw (target {MIDWAY_YAW_RATIO_TARGET:g}; "
                           f"noise-free {med['floor_' + t + '_yaw_ratio']:.2f}x)" for t in protocol.MIDWAY) + ".")
    return common.publish(out_dir, NAME, "Figures 8 and 9: joint fit of two geometries, predictions midway", __doc__,
                          fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
