"""The table of first estimates in TN D-5592 ("Effect of poor observability").

Question: after one iteration of quasilinearization from zero, how far apart are the estimates of
the unknowns when the sunline is 30 deg from the orbit normal (Omega = 60) and when it lies in the
orbit plane (Omega = 0)? Paper: at Omega = 60 alpha_3 and d_1 come out "wildly" (-5.45 deg, 3.94),
perfect sun data brings them back (-1.24, 0.73), and dropping the three d leaves a sensible six.
Columns as read from the paper: Omega = 60 simulated 9, perfect 9, simulated 6; Omega = 0 simulated 9.
Index caution: the paper's alpha_2 is the roll offset, which is ggfit's alpha_1 (3-2-1 angles, 1 = roll);
ggfit's values are reported as is, in its own indices.
"""

from __future__ import annotations

import numpy as np

from ggfit import CASES, FitOptions, Quasilinearization, parse_unknowns
from ggfit.model.unknowns import PAPER_FACTORS, PAPER_NAMES
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, markdown_table, noise_free_values, publish, simulated_fit

NAME = "first_estimates_table"
# The paper's table (alpha in deg, d as printed, m in Wb m), columns as in COLUMNS below.
PAPER = {
    "alpha_1": (0.054, 0.072, 0.030, 0.067),
    "alpha_2": (-0.219, -0.254, -0.230, -0.210),
    "alpha_3": (-5.45, -1.24, -0.227, -0.575),
    "d_1": (3.94, 0.73, None, -0.62),
    "d_2": (0.07, 0.04, None, 0.04),
    "d_3": (0.32, 0.51, None, -0.66),
    "m_1": (-1.22e-6, -1.21e-6, -1.28e-6, -1.67e-6),
    "m_2": (0.67e-6, 0.57e-6, 0.58e-6, 0.67e-6),
    "m_3": (-2.02e-6, -3.42e-6, -3.49e-6, -3.28e-6),
}
COLUMNS = (("II", "alpha,d,m", False, "Omega=60 sim 9"), ("II", "alpha,d,m", True, "Omega=60 perfect 9"),
           ("II", "alpha,m", False, "Omega=60 sim 6"), ("I", "alpha,d,m", False, "Omega=0 sim 9"))


def sign_agreement(ours, columns, first: int, last: int) -> tuple[int, int]:
    """(agreeing, compared): entries of PAPER_NAMES[first:last] whose sign matches the paper's, over the columns
    run."""
    agree = total = 0
    for (_, est, _, _), column in zip(ours, columns):
        for i in range(first, last):
            paper = PAPER[PAPER_NAMES[i]][COLUMNS.index(column)]
            if paper is not None and np.isfinite(est[i]):
                total += 1
                agree += int(np.sign(est[i]) == np.sign(paper))
    return agree, total


def paper_value(v, i) -> str:
    """An entry as the paper prints it (alpha deg and d m to 3 digits, m in 1e-6 Wb m); '-' for none."""
    if v is None:
        return "-"
    return f"{v:.3g}" if i < 6 else f"{v * 1e6:.2f}e-6"


def main(out_dir, reduced: bool = False) -> str:
    count = FULL_COUNT  # the paper's 100 even when reduced (about 10 s): the sign test needs its twelve alpha entries
    ours = []
    for case_name, unknowns, perfect, label in COLUMNS:
        opts = FitOptions(method=Quasilinearization(max_iter=1), unknowns=parse_unknowns(unknowns))
        case = CASES[case_name]
        values = noise_free_values(case, ("sun",), count) if perfect else None
        f = simulated_fit(case, ("sun",), opts, count, values=values)
        est = np.where(np.isin(np.arange(9), f.result.selection), f.result.params * PAPER_FACTORS, np.nan)
        sd = f.result.stderr * PAPER_FACTORS
        ours.append((label, est, sd, f.result.attitude_error_deg))
    header = ["unknown", *(h for label, *_ in ours for h in (f"paper {label}", f"ggfit {label} (+/- sd)"))]
    rows = [[n, *(cell for pc, (_, est, sd, _) in enumerate(ours)
                  for cell in (paper_value(PAPER[n][pc], i), "-" if not np.isfinite(est[i])
                               else f"{paper_value(est[i], i)} +/- {paper_value(sd[i], i)}"))]
            for i, n in enumerate(PAPER_NAMES)]
    rows.append(["max yaw err deg", *(cell for _, _, _, e in ours for cell in ("", f"{e['max']['yaw']:.3f}"))])
    table = markdown_table(header, rows)
    a3 = {label: est[2] for label, est, _, _ in ours}
    alpha_agree, alpha_total = sign_agreement(ours, COLUMNS, 0, 3)
    m_agree, m_total = sign_agreement(ours, COLUMNS, 6, 9)
    table += f"\n\nSigns as the paper's: alpha {alpha_agree} of {alpha_total}, m {m_agree} of {m_total}."
    verdict = (f"Signs agree with the paper's: alpha in {alpha_agree} of {alpha_total} entries, m in {m_agree} of "
               f"{m_total}. alpha_3 after one iteration (deg): "
               + "; ".join(f"{k}: paper {PAPER['alpha_3'][COLUMNS.index(c)]:.3g}, ggfit {a3[k]:.3g}"
                           for c in COLUMNS for k in [c[3]])
               + ". Reported as is in ggfit's indices (paper alpha_2 = roll = ggfit alpha_1).")
    return publish(out_dir, NAME, "Table of first estimates", __doc__, None, table, verdict)


if __name__ == "__main__":
    script_main(main)
