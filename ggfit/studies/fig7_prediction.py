"""Figure 7 of TN D-5592: predicting another sun-orbit geometry from a short-term estimate.

Question: fit at Omega = 60 (sunline 30 deg from the orbit normal; six unknowns, as the paper did
there) and predict Omega = 0, and fit at Omega = 0 (nine unknowns) and predict Omega = 60: how
large are the errors? Paper: "the pointing error was predicted to within nearly 0.1 deg, but the
prediction of the yaw motion was poor", and yaw from the Omega = 60 estimate was somewhat the better.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..cases import CASES
from ..fit import FitOptions
from ..predict import FittedSatellite, predict
from ..unknowns import parse_unknowns
from ._common import FULL_COUNT, REDUCED_COUNT, markdown_table, section, simulated_fit, write_outputs

NAME = "fig7_prediction"
PAIRS = (("II", "alpha,m", "I"), ("I", "alpha,d,m", "II"))


def main(out_dir, reduced: bool = False) -> str:
    count = REDUCED_COUNT if reduced else FULL_COUNT
    hours = 3.0 if reduced else 24.0
    preds = []
    for fit_case, unknowns, target in PAIRS:
        f = simulated_fit(CASES[fit_case], ("sun",), FitOptions(unknowns=parse_unknowns(unknowns)), count)
        case = CASES[target]
        t = np.linspace(0.0, hours * 3600.0, int(hours * 3600.0 / case.orbit.period_s * 30) + 1)
        preds.append(
            (fit_case, unknowns, target, f, predict(FittedSatellite.from_result(f.result), case, t, bands=not reduced))
        )
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 2, sharex=True)
    for c, (fc, unk, tc, _, p) in enumerate(preds):
        h = (p.t_s - p.t_s[0]) / 3600.0
        for r, (col, name) in enumerate(((1, "pitch"), (0, "roll"), (2, "yaw"))):
            ax = axes[r, c]
            if np.all(np.isfinite(p.sigma_deg[:, col])):
                ax.fill_between(h, -p.sigma_deg[:, col], p.sigma_deg[:, col], color="C1", alpha=0.25, lw=0)
            ax.plot(h, p.error_deg[:, col], lw=0.8)
            for y in (-0.1, 0.1):
                ax.axhline(y, color="0.6", lw=0.6, ls="--")
            ax.set_ylabel(f"{name} error, deg")
            ax.grid(alpha=0.3)
        axes[0, c].set_title(f"fit case {fc} ({unk}) -> predict case {tc}", fontsize="medium")
        axes[-1, c].set_xlabel("hours")
    rows = []
    for fc, unk, tc, f, p in preds:
        s = p.summary()
        rows.append(
            [
                f"{fc} ({unk})", tc, f"{f.result.attitude_error_deg['max']['yaw']:.3f}",
                *(f"{s['rms_deg'][n]:.3f}" for n in ("roll", "pitch", "yaw")),
                *(f"{s['max_deg'][n]:.3f}" for n in ("roll", "pitch", "yaw")), f"{s['max_pointing_deg']:.3f}",
                *(
                    ("-" if s["mean_sigma_deg"][n] is None else f"{s['mean_sigma_deg'][n]:.3f}")
                    for n in ("roll", "pitch", "yaw")
                ),
            ]
        )
    table = markdown_table(
        [
            "fit on", "predict", "fit max yaw", "rms roll", "rms pitch", "rms yaw", "max roll", "max pitch", "max yaw",
            "max pointing", "sd roll", "sd pitch", "sd yaw",
        ],
        rows,
    )
    png, _ = write_outputs(out_dir, NAME, fig, table)
    verdict = (
        "Paper: pointing within nearly 0.1 deg, yaw poor, the Omega = 60 estimate the better for yaw. ggfit ("
        + f"{hours:g} h): "
        + "; ".join(
            f"{fc}->{tc}: max pointing {p.summary()['max_pointing_deg']:.3f} deg, max yaw "
            f"{p.summary()['max_deg']['yaw']:.3f} deg"
            for fc, _, tc, _, p in preds
        )
        + "."
    )
    print(verdict)
    return section("Figure 7: prediction for another geometry", __doc__.strip().split("\n\n")[1], png, table, verdict)
