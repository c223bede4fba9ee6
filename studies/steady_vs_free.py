"""Steady against free initial state (ggfit's choice; the paper's premise of steady motion).

Question: does treating the state at the first reading as the model's own settled motion (steady,
nine unknowns) rather than as eight more unknowns (free, seventeen) change the attitude error and
the standard errors of the unknowns? The paper analyses "the steady-state motion ... determined
solely by environmental disturbances", which is the steady treatment.
"""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ggfit.estimation.fit import FitOptions
from ggfit.model.cases import CASES
from ggfit.model.unknowns import PAPER_FACTORS as DISPLAY_FACTOR
from ggfit.model.unknowns import PAPER_NAMES as UNKNOWN_NAMES
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, markdown_table, section, simulated_fit, write_outputs

NAME = "steady_vs_free"


def main(out_dir, reduced: bool = False) -> str:
    count = REDUCED_COUNT if reduced else FULL_COUNT
    fits = {
        mode: simulated_fit(CASES["I"], ("sun",), FitOptions(initial_state=mode), count) for mode in ("steady", "free")
    }
    fig = Figure(figsize=(8, 6), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (col, name) in zip(axes, ((1, "pitch"), (0, "roll"), (2, "yaw"))):
        for k, (mode, f) in enumerate(fits.items()):
            ax.plot(f.orbits(), f.error_deg()[:, col], ".-", ms=2.5, lw=0.7, color=f"C{k}", label=mode)
        ax.set_ylabel(f"{name} error, deg")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("orbits")
    fig.suptitle("case I, sun sensors, nine unknowns: steady vs free initial state")
    rows = []
    for mode, f in fits.items():
        e = f.result.attitude_error_deg
        rows.append([mode, f.result.status, f"{f.result.reduced_chi2:.3f}",
                     *(f"{e['rms'][n]:.3f}" for n in ("roll", "pitch", "yaw")),
                     *(f"{e['max'][n]:.3f}" for n in ("roll", "pitch", "yaw"))])
    table = markdown_table(
        [
            "initial state", "status", "reduced chi2", "rms roll", "rms pitch", "rms yaw", "max roll", "max pitch",
            "max yaw",
        ],
        rows,
    )
    sd_rows = [
        [n, *(f"{fits[m].result.stderr[i] * DISPLAY_FACTOR[i]:.3g}" for m in fits)] for i, n in enumerate(UNKNOWN_NAMES)
    ]
    table += "\n\nStandard errors (deg, m, Wb m):\n\n" + markdown_table(["unknown", "steady", "free"], sd_rows)
    png, _ = write_outputs(out_dir, NAME, fig, table)
    ratio = fits["free"].result.stderr / fits["steady"].result.stderr
    verdict = (
        f"ggfit: max yaw error steady {fits['steady'].result.attitude_error_deg['max']['yaw']:.3f} deg, free "
        f"{fits['free'].result.attitude_error_deg['max']['yaw']:.3f} deg; freeing the initial state multiplies the "
        f"standard errors by "
        f"{np.nanmin(ratio):.2g}..{np.nanmax(ratio):.2g}. (No paper number: the paper fits the steady motion.)"
    )
    print(verdict)
    return section("Steady vs free initial state", __doc__.strip().split("\n\n")[1], png, table, verdict)


if __name__ == "__main__":
    from ggfit.studies import script_main

    script_main(main)
