"""Data span (beyond the paper): attitude error and standard errors against the orbits of data, case I.

Question: with sun sensors alone and one observation every 0.3 rad, how do the attitude error of
the fit and the standard errors of the nine unknowns fall as the data span grows from a few
orbits to ten (the paper stopped at 100 observations, about 4.8 orbits)? For independent readings
of equal information the standard errors fall as 1/sqrt(N); the Cramer-Rao standard deviations
from the exact H at p = 0 are shown beside the fits' own.
"""

from __future__ import annotations

import math

import numpy as np

from ggfit import ACTUAL, CASES
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.unknowns import N_PAPER, PAPER_FACTORS, PAPER_GROUPS, PAPER_NAMES, PAPER_UNITS
from ggfit.studies import load_study, script_main
from ggfit.studies._common import ANGLES, ERROR_HEADER, error_cells, figure, fmt, markdown_table, publish, simulated_fit

fig4 = load_study('fig4_observation_count')

NAME = "data_span"
INSTRUMENTS = ("sun",)
SPANS_ORBITS = (2.5, 5.0, 10.0)
REDUCED_SPANS_ORBITS = (1.5, 3.0)
CR_POINTS = 12  # spans at which the Cramer-Rao sd is drawn (cheap: rows of one H)


def log_slope(n, sd) -> np.ndarray:
    """Least-squares slope of log sd against log n, per column of sd (C, k)."""
    x = np.log(np.asarray(n, dtype=float))
    y = np.log(np.asarray(sd, dtype=float))
    x = x - x.mean()
    return (x @ (y - y.mean(axis=0))) / (x @ x)


def cramer_rao_curve(case, counts) -> np.ndarray:
    """(C, 9) SI: Cramer-Rao sd of the nine from the first N observations of one record (exact H at p = 0)."""
    return fig4.linear_run(case, INSTRUMENTS, counts, trials=0).cr_sd


def main(out_dir, reduced: bool = False) -> str:
    case = CASES["I"]
    spans = REDUCED_SPANS_ORBITS if reduced else SPANS_ORBITS
    counts = [round(o * 2.0 * math.pi / OBSERVATION_ARC_RAD) for o in spans]  # observations 0.3 rad apart
    fits = [simulated_fit(case, INSTRUMENTS, count=n) for n in counts]
    cr_counts = sorted(set(np.linspace(counts[0], counts[-1], CR_POINTS).round().astype(int)))
    cr = cramer_rao_curve(case, cr_counts)
    stderr = np.array([f.result.stderr for f in fits])
    converged = [f.result.converged for f in fits]
    slope = log_slope(counts, stderr) if all(converged) else np.full(N_PAPER, np.nan)
    cr_slope = log_slope(cr_counts, cr)

    fig = figure((10, 7.5))
    axes = fig.subplots(2, 2)
    ax = axes[0, 0]
    orbits = np.array(spans)
    for c, name in enumerate(ANGLES):
        ax.plot(orbits, [f.result.attitude_error_deg["rms"][name] for f in fits], "o-", color=f"C{c}",
                label=f"rms {name}")
        ax.plot(orbits, [f.result.attitude_error_deg["max"][name] for f in fits], "s--", ms=4, color=f"C{c}",
                label=f"max {name}")
    ax.axhline(0.1, color="0.6", lw=0.6, ls=":")
    ax.set_xlabel("data span, orbits")
    ax.set_ylabel("fitted minus true attitude, deg")
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize="x-small", ncol=2)
    n_fit = np.array(counts, dtype=float)
    for ax, (group, idx) in zip((axes[0, 1], axes[1, 0], axes[1, 1]), PAPER_GROUPS.items()):
        for c, i in enumerate(idx):
            f = PAPER_FACTORS[i]
            ax.plot(n_fit, stderr[:, i] * f, "o-", color=f"C{c}", label=f"{PAPER_NAMES[i]} fit stderr")
            ax.plot(cr_counts, np.where(np.isfinite(cr[:, i]), cr[:, i], np.nan) * f, "--", lw=1.0, color=f"C{c}",
                    label=f"{PAPER_NAMES[i]} CR sd at p = 0")
        anchor = np.exp(np.mean(np.log(stderr[0, list(idx)] * PAPER_FACTORS[list(idx)])))
        ax.plot(n_fit, anchor * np.sqrt(n_fit[0] / n_fit), ":", color="0.3", lw=1.5, label="1/sqrt(N)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("observations")
        ax.set_ylabel(f"standard error of {group}, {PAPER_UNITS[idx[0]]}")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize="x-small", ncol=2)
    fig.suptitle("case I, sun sensors, nine unknowns: errors against the length of the data span")

    rows = [[f"{o:g}", n, f.result.n_readings, f.result.status, f.result.iterations, f"{f.result.reduced_chi2:.3f}",
             *error_cells(f.result.attitude_error_deg)] for o, n, f in zip(spans, counts, fits)]
    table = markdown_table(["orbits", "observations", "scalar readings", "status", "iterations", "reduced chi2",
                            *(f"{h} deg" for h in ERROR_HEADER)], rows)
    sd_rows = [[PAPER_NAMES[i], PAPER_UNITS[i], *(fmt(v * PAPER_FACTORS[i]) for v in stderr[:, i]), fmt(slope[i]),
                fmt(cr_slope[i])] for i in range(N_PAPER)]
    table += ("\n\nStandard errors of the fits, and the slope d log(sd) / d log(N) (1/sqrt(N): -0.5) of the fits' "
              f"stderr and of the Cramer-Rao sd at p = 0 over {len(cr_counts)} spans from {cr_counts[0]} to "
              f"{cr_counts[-1]} observations:\n\n")
    table += markdown_table(["unknown", "unit", *(f"{o:g} orbits" for o in spans), "slope (fits)", "slope (CR)"],
                            sd_rows)
    m_rows = [[PAPER_NAMES[i], f"{ACTUAL.dipole_wb_m[k]:.3g}",
               *(f"{(f.result.params[i] - ACTUAL.dipole_wb_m[k]) / sd:+.2f}" for f, sd in zip(fits, stderr[:, i]))]
              for k, i in enumerate(PAPER_GROUPS["m"])]
    table += "\n\nDipole estimate minus the Table 1 actual dipole, in standard errors of the fit:\n\n"
    table += markdown_table(["unknown", "actual, Wb m", *(f"{o:g} orbits" for o in spans)], m_rows)
    ratio = stderr[-1] / stderr[0]
    worst_rms = [max(f.result.attitude_error_deg["rms"].values()) for f in fits]
    worst_max = [max(f.result.attitude_error_deg["max"].values()) for f in fits]
    verdict = (f"Expected for independent readings: stderr proportional to 1/sqrt(N) (slope -0.5; from {counts[0]} "
               f"to {counts[-1]} observations a ratio of {math.sqrt(counts[0] / counts[-1]):.2f}). ggfit: the fits' "
               f"stderr slopes over the nine range {np.nanmin(slope):.2f}..{np.nanmax(slope):.2f} (median "
               f"{np.nanmedian(slope):.2f}), ratios {np.nanmin(ratio):.2f}..{np.nanmax(ratio):.2f}; Cramer-Rao at "
               f"p = 0 slopes {np.nanmin(cr_slope):.2f}..{np.nanmax(cr_slope):.2f} (median "
               f"{np.nanmedian(cr_slope):.2f}). Worst-axis attitude error over " + ", ".join(f"{o:g}" for o in spans)
               + " orbits: RMS " + ", ".join(f"{v:.3f}" for v in worst_rms) + " deg, max "
               + ", ".join(f"{v:.3f}" for v in worst_max) + " deg. (No paper number: the paper stopped at 100 "
               "observations.)")
    return publish(out_dir, NAME, "Data span", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
