"""Steady against free initial state (ggfit's choice; the paper's premise of steady motion).

Question: does treating the state at the first reading as the model's own settled motion (steady,
nine unknowns) rather than as eight more unknowns (free, seventeen) change the attitude error and
the standard errors of the unknowns? The paper analyses "the steady-state motion ... determined
solely by environmental disturbances", which is the steady treatment.
"""

from __future__ import annotations

import numpy as np

import ggfit
from ggfit.studies import _common as common
from ggfit.studies import script_main


def main(out_dir, reduced: bool = False) -> str:
    count = common.REDUCED_COUNT if reduced else common.FULL_COUNT
    fits = {mode: common.simulated_fit(ggfit.CASES["I"], ("sun",), ggfit.FitOptions(initial_state=mode), count)
            for mode in ("steady", "free")}
    fig = common.figure((8, 6))
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (col, name) in zip(axes, common.PANELS):
        for k, (mode, f) in enumerate(fits.items()):
            ax.plot(f.orbits(), f.error_deg()[:, col], ".-", ms=2.5, lw=0.7, color=f"C{k}", label=mode)
        ax.set_ylabel(f"{name} error, deg")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize="small")
    axes[-1].set_xlabel("orbits")
    fig.suptitle("case I, sun sensors, nine unknowns: steady vs free initial state")
    rows = [[mode, f.result.status, f"{f.result.reduced_chi2:.3f}", *common.error_cells(f.result.attitude_error_deg)]
            for mode, f in fits.items()]
    table = common.markdown_table(["initial state", "status", "reduced chi2", *common.ERROR_HEADER], rows)
    sd_rows = [[u.name, *(f"{fits[m].result.stderr[i] * u.factor:.3g}" for m in fits)]
               for i, u in enumerate(ggfit.UNKNOWNS[:9])]
    table += "\n\nStandard errors (deg, m, Wb m):\n\n" + common.markdown_table(["unknown", "steady", "free"], sd_rows)
    ratio = fits["free"].result.stderr / fits["steady"].result.stderr
    verdict = (f"ggfit: max yaw error steady {fits['steady'].result.attitude_error_deg['max']['yaw']:.3f} deg, free "
               f"{fits['free'].result.attitude_error_deg['max']['yaw']:.3f} deg; freeing the initial state multiplies "
               f"the standard errors by {np.nanmin(ratio):.2g}..{np.nanmax(ratio):.2g}. (No paper number: the paper "
               "fits the steady motion.)")
    return common.publish(out_dir, "steady_vs_free", "Steady vs free initial state", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
