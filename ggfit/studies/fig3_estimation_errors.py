"""Figure 3 of TN D-5592: errors of the estimated attitude over the data sample, case I.

Question: with Omega = 0, lambda = 0 (sunline in the orbit plane), how close does the fitted
motion come to the true motion, for solar aspect sensors alone, with a horizon scanner, and with
a damper angle indicator? Paper: "within 0.1 deg except for a few points in yaw", and no
improvement from adding either instrument.
"""

from __future__ import annotations

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..cases import CASES
from ._common import (
    FULL_COUNT,
    REDUCED_COUNT,
    markdown_table,
    section,
    simulated_fit,
    write_outputs,
)

SETS = (("sun",), ("sun", "horizon"), ("sun", "damper"))
NAME = "fig3_estimation_errors"


def main(out_dir, reduced: bool = False) -> str:
    count = REDUCED_COUNT if reduced else FULL_COUNT
    case = CASES["I"]
    fits = [simulated_fit(case, s, count=count) for s in SETS]
    fig = Figure(figsize=(8, 6.5), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (col, name) in zip(axes, ((1, "pitch"), (0, "roll"), (2, "yaw"))):
        for k, f in enumerate(fits):
            ax.plot(f.orbits, f.error_deg[:, col], ".-", lw=0.7, ms=2.5, color=f"C{k}", label="+".join(f.instruments))
        for y in (-0.1, 0.1):
            ax.axhline(y, color="0.6", lw=0.6, ls="--")
        ax.set_ylabel(f"{name} error, deg")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="small", ncol=3)
    axes[-1].set_xlabel("orbits")
    fig.suptitle("Figure 3 (ggfit): fitted minus true attitude, case I, nine unknowns")
    rows, worst = [], 0.0
    for f in fits:
        e = f.result.attitude_error_deg
        frac = float((abs(f.error_deg) > 0.1).any(axis=1).mean())
        worst = max(worst, max(e["max"]["roll"], e["max"]["pitch"]))
        rows.append(["+".join(f.instruments), f.result.status, *(f"{e['rms'][n]:.3f}" for n in ("roll", "pitch", "yaw")), *(f"{e['max'][n]:.3f}" for n in ("roll", "pitch", "yaw")), f"{100 * frac:.0f}%"])
    table = markdown_table(["instruments", "status", "rms roll", "rms pitch", "rms yaw", "max roll", "max pitch", "max yaw", "points > 0.1 deg"], rows)
    png, _ = write_outputs(out_dir, NAME, fig, table)
    verdict = (f"Paper: within 0.1 deg except a few yaw points, for every instrument set. ggfit ({count} observations): "
               f"largest roll/pitch error {worst:.3f} deg; yaw max " + ", ".join(f"{f.result.attitude_error_deg['max']['yaw']:.3f}" for f in fits) + " deg (sun, +horizon, +damper).")
    print(verdict)
    return section("Figure 3: estimation errors, case I", __doc__.strip().split("\n\n")[1], png, table, verdict)
