"""The rigid-body premise of TN D-5592: how much prediction error a truly bending satellite adds (beyond the paper).

Question: the paper's truth and fitting model are both the rigid two-body equations; it names a
mass distribution changing with thermal distortion as what would "invalidate the assumption of
rigid body dynamics". If the actual satellite's booms bend their tip masses with the sunlight
(Physics(bending_moves_mass=True): inertia and centre of mass change between sunlight and shadow,
by a few kg m^2 with Table 1's unequal bending radii) while the fitting model stays rigid, how much
worse are the fits and the 24-hour predictions of figures 7-9 (II -> I with the six (alpha, m),
I -> II with the nine, the joint II+I fit -> III and IV)? Both truths are run with the same
record (seed 1) and noise-free (the truth's exact readings), so the added model error is told
apart from the sensor noise. No paper number: the paper did not simulate a bending truth.
"""

from __future__ import annotations

import numpy as np

from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, figure, markdown_table, publish
from ggfit.studies._protocol import FIG7_PAIRS, MIDWAY, NOISE_FREE, SEEDS, fig7_run, joint_run

NAME = "rigid_body_premise"
TRUTHS = ((False, "rigid truth (default)"), (True, "bending truth (moves mass)"))


def _predictions(seed: int, count: int, hours: float, bending: bool) -> dict:
    """label -> Prediction for the four predictions of figures 7 and 9 from one record (or noise-free)."""
    out = {f"{fc} ({unk}) -> {tc}": fig7_run(k, seed, count, hours, bending).prediction
           for k, (fc, unk, tc) in enumerate(FIG7_PAIRS)}
    joint = joint_run(seed, count // 2, hours, bending)
    out.update({f"joint II+I -> {t}": joint.predictions[t] for t in MIDWAY})
    return out


def _fit_measures(seed: int, count: int, hours: float, bending: bool) -> dict:
    """label -> (max roll/pitch error, reduced chi-square) of the fits behind the predictions."""
    out = {}
    for k, (fc, unk, _) in enumerate(FIG7_PAIRS):
        fit = fig7_run(k, seed, count, hours, bending).fit
        out[f"fit {fc} ({unk})"] = (max(fit.attitude_error_deg["max"][n] for n in ("roll", "pitch")), fit.reduced_chi2)
    joint = joint_run(seed, count // 2, hours, bending).joint
    out["joint fit II+I"] = (max(p.attitude_error_deg["max"][n] for p in joint.records for n in ("roll", "pitch")),
                             joint.reduced_chi2)
    return out


def _pointing_yaw(prediction) -> tuple:
    s = prediction.summary()
    return s["max_pointing_deg"], s["max_deg"]["yaw"]


def main(out_dir, reduced: bool = False) -> str:
    count = REDUCED_COUNT if reduced else FULL_COUNT
    hours = 3.0 if reduced else 24.0
    # No target asks for the spread: seed 1 and the floors keep `study all` affordable; reduced: the floors only.
    runs = [NOISE_FREE] if reduced else [NOISE_FREE, SEEDS[0]]
    preds = {(r, b): _predictions(r, count, hours, b) for r in runs for b, _ in TRUTHS}
    fits = {(r, b): _fit_measures(r, count, hours, b) for r in runs for b, _ in TRUTHS}
    labels = list(preds[NOISE_FREE, False])

    fig = figure((11, 6))
    axes = fig.subplots(2, len(labels), sharex=True)
    for c, label in enumerate(labels):
        for b, name in TRUTHS:
            p = preds[NOISE_FREE, b][label]
            h, e = (p.t_s - p.t_s[0]) / 3600.0, p.error_deg
            axes[0, c].plot(h, np.hypot(e[:, 0], e[:, 1]), lw=0.8, label=name)
            axes[1, c].plot(h, e[:, 2], lw=0.8, label=name)
        axes[0, c].set_title(label, fontsize="small")
        axes[1, c].set_xlabel("hours")
        for ax in axes[:, c]:
            ax.grid(alpha=0.3)
    axes[0, 0].set_ylabel("pointing error, deg")
    axes[1, 0].set_ylabel("yaw error, deg")
    axes[0, 0].legend(fontsize="small")
    fig.suptitle("Rigid-body premise (ggfit): noise-free predictions, rigid fitting model, rigid against bending truth")

    seeded = runs[1:]
    who = [f"seed {r}" for r in seeded]
    rows, added = [], {}
    for label in labels:
        for b, name in TRUTHS:
            rows.append([label, name, *(f"{v:.3f}" for r in runs for v in _pointing_yaw(preds[r, b][label]))])
        gain = [_pointing_yaw(preds[r, True][label])[0] - _pointing_yaw(preds[r, False][label])[0] for r in runs]
        added[label] = f"{gain[0]:+.3f} noise-free" + "".join(f", {g:+.3f} {w}" for g, w in zip(gain[1:], who))
    table = f"Predictions, {hours:g} h (deg):\n\n" + markdown_table(
        ["prediction", "truth", "noise-free max pointing", "noise-free max yaw",
         *(f"{kind}, {w}" for w in who for kind in ("max pointing", "max yaw"))], rows)
    fit_rows = [[label, name, f"{fits[NOISE_FREE, b][label][0]:.3f}",
                 *(f"{fits[r, b][label][k]:.3f}" for r in seeded for k in (0, 1))]
                for label in fits[NOISE_FREE, False] for b, name in TRUTHS]
    table += ("\n\nThe fits behind them (max roll/pitch error over the data span, deg; reduced chi-square):\n\n"
              + markdown_table(["fit", "truth", "noise-free max roll/pitch",
                                *(f"{kind}, {w}" for w in who for kind in ("max roll/pitch", "reduced chi2"))],
                               fit_rows))
    verdict = ("No paper number (the paper's truth is rigid). ggfit: max pointing error added by a truth whose bending "
               "moves its booms' mass: "
               + "; ".join(f"{label} {a} deg" for label, a in added.items()) + ".")
    return publish(out_dir, NAME, "The rigid-body premise: a bending truth, a rigid fitting model", __doc__, fig,
                   table, verdict)


if __name__ == "__main__":
    script_main(main)
