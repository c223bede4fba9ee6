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

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..cases import CASES
from ..predict import FittedSatellite, predict
from ..twin import record_error_deg, twin_fit
from ._common import FULL_COUNT, markdown_table, section, simulated_fit, write_outputs

NAME = "fig8_9_joint_fit"
RECORDS = (("II", 1), ("I", 2))  # (case, seed): Omega = 60 then Omega = 0, as in the paper (twin: seed + k)
TARGETS = ("III", "IV")  # figure 9 (a) equinox and (b) solstice
ANGLES = ("roll", "pitch", "yaw")


def joint_fit(count_each: int, instruments=("sun",)):
    """The joint fit of RECORDS with count_each observations each, attitude errors attached, and the truths."""
    twin = twin_fit([CASES[name] for name, _ in RECORDS], instruments, count=count_each, seed=RECORDS[0][1])
    return twin.result, twin.truths


def main(out_dir, reduced: bool = False) -> str:
    count_each = 20 if reduced else FULL_COUNT // 2
    hours = 3.0 if reduced else 24.0
    joint, truths = joint_fit(count_each)
    singles = {name: simulated_fit(CASES[name], ("sun",), count=2 * count_each) for name, _ in RECORDS}
    fitted = FittedSatellite(
        joint.params, joint.selection, joint.covariance[: len(joint.selection), : len(joint.selection)]
    )
    preds = {}
    for target in TARGETS:
        case = CASES[target]
        t = np.linspace(0.0, hours * 3600.0, int(hours * 3600.0 / case.orbit.period_s * 30) + 1)
        preds[target] = predict(fitted, case, t, bands=not reduced)

    fig = Figure(figsize=(11, 7), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 3, sharex="col")
    for c, ((name, _), part, truth) in enumerate(zip(RECORDS, joint.records, truths)):
        orbits = part.t_s[part.data_start:] / CASES[name].orbit.period_s
        err = record_error_deg(part, truth)
        for r, col in enumerate((1, 0, 2)):
            axes[r, 0].plot(
                orbits + (0 if c == 0 else orbits[-1] + 0.2),
                err[:, col],
                ".-",
                ms=2.5,
                lw=0.7,
                color=f"C{c}",
                label=f"case {name}",
            )
    for c, target in enumerate(TARGETS, start=1):
        p = preds[target]
        h = (p.t_s - p.t_s[0]) / 3600.0
        for r, col in enumerate((1, 0, 2)):
            ax = axes[r, c]
            if np.all(np.isfinite(p.sigma_deg[:, col])):
                ax.fill_between(h, -p.sigma_deg[:, col], p.sigma_deg[:, col], color="C1", alpha=0.25, lw=0)
            ax.plot(h, p.error_deg[:, col], lw=0.8)
        axes[0, c].set_title(f"fig. 9{'ab'[c - 1]}: predict case {target}", fontsize="medium")
        axes[-1, c].set_xlabel("hours")
    axes[0, 0].set_title("fig. 8: joint fit, II then I", fontsize="medium")
    axes[0, 0].legend(fontsize="small")
    axes[-1, 0].set_xlabel("orbits of data (records side by side)")
    for r, name in enumerate(("pitch", "roll", "yaw")):
        axes[r, 0].set_ylabel(f"{name} error, deg")
        for ax in axes[r]:
            for y in (-0.1, 0.1):
                ax.axhline(y, color="0.6", lw=0.6, ls="--")
            ax.grid(alpha=0.3)
    fig.suptitle(f"Figures 8-9 (ggfit): joint fit of {count_each}+{count_each} sun observations, nine unknowns")

    rows = []
    for (name, _), part in zip(RECORDS, joint.records):
        e, s = part.attitude_error_deg, singles[name].result.attitude_error_deg
        rows.append(
            [
                f"{name} ({count_each} obs, joint)", joint.status, *(f"{e['rms'][n]:.3f}" for n in ANGLES),
                *(f"{e['max'][n]:.3f}" for n in ANGLES),
            ]
        )
        rows.append(
            [
                f"{name} ({2 * count_each} obs, alone)",
                singles[name].result.status,
                *(f"{s['rms'][n]:.3f}" for n in ANGLES),
                *(f"{s['max'][n]:.3f}" for n in ANGLES),
            ]
        )
    table = markdown_table(
        ["record", "status", "rms roll", "rms pitch", "rms yaw", "max roll", "max pitch", "max yaw"], rows
    )
    pred_rows = []
    for target, p in preds.items():
        s = p.summary()
        sd = s["mean_sigma_deg"]
        pred_rows.append(
            [
                target, f"{hours:g}", *(f"{s['rms_deg'][n]:.3f}" for n in ANGLES),
                *(f"{s['max_deg'][n]:.3f}" for n in ANGLES), f"{s['max_pointing_deg']:.3f}",
                *("-" if sd[n] is None else f"{sd[n]:.3f}" for n in ANGLES),
            ]
        )
    table += "\n\nPredictions from the joint estimate (deg):\n\n" + markdown_table(
        [
            "predict", "hours", "rms roll", "rms pitch", "rms yaw", "max roll", "max pitch", "max yaw", "max pointing",
            "sd roll", "sd pitch", "sd yaw",
        ],
        pred_rows,
    )
    table += (f"\n\nJoint fit: {joint.status}, {joint.iterations} IPOPT iterations, {joint.wall_s:.2f} s, "
              f"reduced chi-square {joint.reduced_chi2:.3f}.")
    png, _ = write_outputs(out_dir, NAME, fig, table)

    yaw_ratio = [
        p.attitude_error_deg["rms"]["yaw"] / singles[n].result.attitude_error_deg["rms"]["yaw"]
        for (n, _), p in zip(RECORDS, joint.records)
    ]
    fit_yaw = max(p.attitude_error_deg["rms"]["yaw"] for p in joint.records)
    verdict = (
        "Paper (fig. 8): roll and pitch as from 100 observations of one geometry, yaw error about doubled. ggfit: "
        "joint/alone RMS yaw "
        + ", ".join(f"{r:.2f}" for r in yaw_ratio)
        + " (II, I); largest joint max roll/pitch "
        + f"{max(max(p.attitude_error_deg['max'][n] for n in ('roll', 'pitch')) for p in joint.records):.3f} deg. "
        + f"Paper (fig. 9): roll, pitch as in a fit, yaw about twice a short fit's. ggfit ({hours:g} h): "
        + "; ".join(
            f"{t}: max pointing {p.summary()['max_pointing_deg']:.3f} deg, RMS yaw {p.summary()['rms_deg']['yaw']:.3f} "
            f"deg "
            f"({p.summary()['rms_deg']['yaw'] / fit_yaw:.1f}x the joint fit's RMS yaw)"
            for t, p in preds.items()
        )
        + "."
    )
    print(verdict)
    return section("Figures 8 and 9: joint fit of two geometries, predictions midway",
                   __doc__.strip().split("\n\n")[1], png, table, verdict)
