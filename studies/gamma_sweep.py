"""Observability against gamma, the sunline's angle to the orbit normal (TN D-5592, "Observability").

Question: how do the condition of H and the Cramer-Rao standard deviations of the unknowns vary as
the sunline swings from the orbit normal (gamma = 0) into the orbit plane (90 deg), for nine and
for six (alpha, m) unknowns, sun sensors alone? Paper: at gamma = 0 the list is unobservable by any
instruments (d and alpha indistinguishable), and even the six are not solvable from sun sensors; the
problem is poorly conditioned "even when the orbit normal was as far as 30 deg from the sunline".
"""

from __future__ import annotations

import numpy as np

from ggfit import parse_unknowns
from ggfit.experiment.observability import gamma_sweep
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, REDUCED_COUNT, figure, fmt, markdown_table, publish

NAME = "gamma_sweep"
FULL_GAMMAS = (0, 5, 10, 20, 30, 45, 60, 75, 90)
REDUCED_GAMMAS = (0, 30, 90)


def main(out_dir, reduced: bool = False) -> str:
    gammas = REDUCED_GAMMAS if reduced else FULL_GAMMAS
    count = REDUCED_COUNT if reduced else FULL_COUNT
    nine = gamma_sweep(gammas, parse_unknowns("alpha,d,m"), count=count)
    six = gamma_sweep(gammas, parse_unknowns("alpha,m"), count=count)
    fig = figure((9, 7))
    ax1, ax2, ax3 = fig.subplots(3, 1, sharex=True)
    big = 1e16  # plotted in place of a singular condition
    for sw, lab, c in ((nine, "nine unknowns", "C0"), (six, "six (alpha, m)", "C1")):
        ax1.semilogy(sw.gammas_deg, np.minimum(sw.condition, big), "o-", color=c, label=lab)
    ax1.set_ylabel("condition of H (nominal scales)")
    ax1.legend(fontsize="small")
    for j, n in enumerate(nine.names):
        axis = ax2 if n.startswith("alpha") else ax3
        if n.startswith("m"):
            continue
        axis.semilogy(nine.gammas_deg, nine.cr_std[:, j], "o-",
                      label=n + (" (deg)" if n.startswith("alpha") else " (m)"))
    ax2.set_ylabel("CR std, alpha (deg), nine")
    ax3.set_ylabel("CR std, d (m), nine")
    ax2.legend(fontsize="small", ncol=3)
    ax3.legend(fontsize="small", ncol=3)
    ax3.set_xlabel("gamma: sunline angle to the orbit normal (deg); node = 90 - gamma, sun longitude 0")
    for ax in (ax1, ax2, ax3):
        ax.grid(alpha=0.3, which="both")
    rows = [[f"{g:g}", f"{nine.rank[k]}/9", fmt(nine.condition[k]), f"{six.rank[k]}/6", fmt(six.condition[k]),
             *(fmt(nine.cr_std[k, j]) for j in (0, 1, 2, 3, 5)), *(fmt(six.cr_std[k, j]) for j in (0, 1, 2))]
            for k, g in enumerate(gammas)]
    table = markdown_table(["gamma deg", "rank 9", "cond 9", "rank 6", "cond 6", "sd a1 (9)", "sd a2 (9)", "sd a3 (9)",
                            "sd d1 m (9)", "sd d3 m (9)", "sd a1 (6)", "sd a2 (6)", "sd a3 (6)"], rows)
    i0, i30, i90 = (list(gammas).index(g) for g in (0, 30, 90))
    verdict = ("Paper: unobservable at gamma = 0 for nine (and sun-only six); poorly conditioned out to 30 deg. "
               f"ggfit: at gamma = 0 rank {nine.rank[i0]}/9 and {six.rank[i0]}/6 (tolerance 1e-8); condition for nine "
               f"{nine.condition[i30]:.3g} at 30 deg vs {nine.condition[i90]:.3g} at 90 deg; CR std of alpha_3 with "
               f"nine {nine.cr_std[i30, 2]:.3g} deg at 30 deg vs {nine.cr_std[i90, 2]:.3g} deg at 90 deg.")
    return publish(out_dir, NAME, "Observability against gamma", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
