"""Figure 3 of TN D-5592: errors of the estimated attitude over the data sample, case I.

Question: with Omega = 0, lambda = 0 (sunline in the orbit plane), how close does the fitted
motion come to the true motion, for solar aspect sensors alone, with a horizon scanner, and with
a damper angle indicator? Paper: "within 0.1 deg except for a few points in yaw", and no
improvement from adding either instrument. The true satellite's damper spring has a 0.5 deg
bias the assumed one lacks; the paper says that when the damper angle is fitted "the bias must be
included in the list of unknowns to be determined", so the sun+damper set is fitted twice: with
the nine unknowns (alpha, d, m) and with the ten (plus the damper spring bias theta_ds).
"""

from __future__ import annotations

import math

import numpy as np

from ggfit import ACTUAL, CASES, FitOptions, campaign, parse_unknowns
from ggfit.studies import _common as common
from ggfit.studies import script_main
from ggfit.studies._protocol import spread_text

NINE, TEN = parse_unknowns("alpha,d,m"), parse_unknowns("alpha,d,m,theta_ds")
(THETA_DS,) = parse_unknowns("theta_ds")
# (instruments, unknowns): the paper's three sets with the nine, and sun+damper with theta_ds as well.
SETS = ((("sun",), NINE), (("sun", "horizon"), NINE), (("sun", "damper"), NINE), (("sun", "damper"), TEN))
NAME = "fig3_estimation_errors"
TRUE_BIAS_DEG = ACTUAL.damper.bias_deg  # Table 1, actual (assumed: 0)
SEEDS = tuple(range(1, 9))  # the spread of the sun-alone errors over records (full size only)
TRUE_D_M = 0.0 - np.asarray(ACTUAL.com_offset_m)  # d: from the centre of mass to the geometric centre, Table 1 actual


def d_table(estimates) -> str:
    """The fitted d of each seed beside the truth implied by Table 1's offset (d runs from the centre of mass to the
    geometric centre); estimates: (seed, estimate, stderr) of the nine, per seed."""
    rows, inside = [], 0
    for seed, est, se in estimates:
        z = (est[3:6] - TRUE_D_M) / se[3:6]
        inside += int(np.all(np.abs(z) <= 2.0))
        rows.append([str(seed), *(f"{est[3 + i]:+.3f} +/- {se[3 + i]:.3f} ({z[i]:+.1f})" for i in range(3))])
    return (f"Fitted d (m) +/- standard error (in standard errors from the truth {tuple(float(v) for v in TRUE_D_M)} m "
            f"implied by Table 1's centre-of-mass offset); all three within 2 standard errors in {inside} of "
            f"{len(estimates)} seeds:\n\n" + common.markdown_table(["seed", "d_1", "d_2", "d_3"], rows))


def _label(fit) -> str:
    return "+".join(fit.instruments) + (" (ten, theta_ds)" if THETA_DS in fit.result.selection else "")


def main(out_dir, reduced: bool = False) -> str:
    count = common.REDUCED_COUNT if reduced else common.FULL_COUNT
    case = CASES["I"]
    fits = [common.simulated_fit(case, s, FitOptions(unknowns=u), count=count) for s, u in SETS]
    fig = common.figure((8, 6.5))
    axes = fig.subplots(3, 1, sharex=True)
    for ax, (col, name) in zip(axes, common.PANELS):
        for k, f in enumerate(fits):
            ax.plot(f.orbits(), f.error_deg()[:, col], ".-", lw=0.7, ms=2.5, color=f"C{k}", label=_label(f))
        common.error_axes(ax, name)
    axes[0].legend(fontsize="small", ncol=2)
    axes[-1].set_xlabel("orbits")
    fig.suptitle("Figure 3 (ggfit): fitted minus true attitude, case I, nine unknowns (and ten with the damper bias)")
    rows, worst_nine = [], 0.0
    for f in fits:
        e = f.result.attitude_error_deg
        frac = float((abs(f.error_deg()) > 0.1).any(axis=1).mean())
        ten = THETA_DS in f.result.selection
        if not ten and "damper" not in f.instruments:
            worst_nine = max(worst_nine, e["max"]["roll"], e["max"]["pitch"])
        bias = (f"{math.degrees(f.result.params[THETA_DS]):.3f} +/- {math.degrees(f.result.stderr[THETA_DS]):.3f}"
                if ten else "- (0, fixed)")
        rows.append(["+".join(f.instruments), f.result.status, *common.error_cells(e), f"{100 * frac:.0f}%",
                     "ten (alpha, d, m, theta_ds)" if ten else "nine (alpha, d, m)", bias])
    table = common.markdown_table(["instruments", "status", *common.ERROR_HEADER, "points > 0.1 deg", "unknowns",
                                   f"theta_ds deg (truth {TRUE_BIAS_DEG:g})"], rows)
    noise_free = common.noise_free_values(case, ("sun",), count)
    clean = common.simulated_fit(case, ("sun",), count=count, values=noise_free).result.attitude_error_deg
    table += ("\n\nSun sensors, nine unknowns, the same record without instrument error (the model-error floor): RMS "
              + ", ".join(f"{clean['rms'][n]:.3f}" for n in common.ANGLES) + " deg, max "
              + ", ".join(f"{clean['max'][n]:.3f}" for n in common.ANGLES) + " deg (roll, pitch, yaw).")
    sun = fits[0]
    spread = ""
    if not reduced:
        seed_fits = common.seed_rows("I", "alpha,d,m", SEEDS, count)  # ggfit campaign's fits
        maxima = np.array([[float(seed_fits[s][f"max_{n}_deg"]) for n in common.ANGLES] for s in SEEDS])
        median_rp = max(np.median(maxima[:, 0]), np.median(maxima[:, 1]))
        spread = (f" Over seeds {SEEDS[0]}-{SEEDS[-1]} (sun), median (range): max roll {spread_text(maxima[:, 0])}, "
                  f"pitch {spread_text(maxima[:, 1])}, yaw {spread_text(maxima[:, 2])} deg; the median seed's max "
                  f"roll/pitch {median_rp:.3f} deg (target 0.12, paper 0.1); without instrument error "
                  f"max roll/pitch {max(clean['max']['roll'], clean['max']['pitch']):.3f} deg.")
        table += "\n\n" + spread.strip() + "\n\n" + d_table([(s, *campaign.row_estimate(seed_fits[s])) for s in SEEDS])
    _, _, damper9, damper10 = fits
    e9, e10, es = damper9.result.attitude_error_deg, damper10.result.attitude_error_deg, sun.result.attitude_error_deg
    verdict = (f"Paper: within 0.1 deg except a few yaw points, for every instrument set; with the damper angle fitted "
               f"the spring bias must be an unknown. ggfit ({count} observations): largest roll/pitch error "
               f"{worst_nine:.3f} deg for sun and sun+horizon (nine unknowns); yaw max "
               + ", ".join(f"{f.result.attitude_error_deg['max']['yaw']:.3f}" for f in fits[:2])
               + f" deg. Sun+damper with the nine: max roll/pitch {max(e9['max']['roll'], e9['max']['pitch']):.3f} "
               f"deg, yaw {e9['max']['yaw']:.3f} deg (the fit tilts the satellite to explain the {TRUE_BIAS_DEG:g} "
               f"deg bias); with the ten: theta_ds = {math.degrees(damper10.result.params[THETA_DS]):.3f} +/- "
               f"{math.degrees(damper10.result.stderr[THETA_DS]):.3f} deg, max roll/pitch "
               f"{max(e10['max']['roll'], e10['max']['pitch']):.3f} deg, yaw {e10['max']['yaw']:.3f} deg (rms roll, "
               f"pitch, yaw {e10['rms']['roll']:.3f}, {e10['rms']['pitch']:.3f}, {e10['rms']['yaw']:.3f} against sun "
               f"alone {es['rms']['roll']:.3f}, {es['rms']['pitch']:.3f}, {es['rms']['yaw']:.3f})." + spread)
    return common.publish(out_dir, NAME, "Figure 3: estimation errors, case I", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
