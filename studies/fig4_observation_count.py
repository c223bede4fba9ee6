"""Figure 4 of TN D-5592: error of the nine unknowns against the number of observations, case I.

Question: how many observations, 0.3 rad apart, are enough for the estimate of the unknowns to
stop changing? As the paper did, the readings of a perfect linear model (h(0) + H x, H the
fitting model's own, quantized like the instruments) are fitted in one iteration, for sun sensors
and for sun sensors with the horizon scanner; beside it, the Cramer-Rao standard deviations from
the exact H and the full nonlinear fit of the Table 1 actual satellite. Paper: "When the horizon
scanner was used, little change in the estimate of the unknowns occurred after about 50
observations"; with sun sensors alone 100 "appeared to be marginal"; the horizon scanner did not
improve alpha_2 and alpha_3.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ggfit import ACTUAL, CASES, Case, FitOptions, Fitter, GGFitError, fitting_model, observe, readings_from_record
from ggfit.estimation.measurements import Readings
from ggfit.experiment.observability import cramer_rao, row_labels
from ggfit.model import instruments as inst
from ggfit.model.unknowns import N_PAPER, PAPER_FACTORS, PAPER_GROUPS, PAPER_NAMES, PAPER_SCALES, PAPER_UNITS
from ggfit.simulation.observe import schedule
from ggfit.studies import script_main
from ggfit.studies._common import ANGLES, figure, markdown_table, publish, simulated_fit

NAME = "fig4_observation_count"
SETS = (("sun",), ("sun", "horizon"))
COUNTS = (10, 20, 30, 50, 70, 100)  # observations; 100 is the paper's limit
REDUCED_COUNTS = (10, 20, 30, 40)
# The full nonlinear fit starts at 20: 10 observations give 16 sun readings for nine unknowns, too few to converge.
FIT_COUNTS = (20, 30, 50, 70, 100)
REDUCED_FIT_COUNTS = (20, 40)
TRIALS, REDUCED_TRIALS = 200, 50  # seeded noise draws of the linear model's readings
RECORD_SEED = 1  # the record that fixes the schedule, shadow and sun heads (as simulated_fit)
NOISE_SEED = 4  # the linear model's reading errors
PAPER_KNEE = 50  # "little change ... after about 50 observations"
LITTLE_CHANGE_SD = 1.0  # ggfit's reading of "little change": within one standard deviation of the final estimate
# The paper's "arbitrary set of values for unknowns": a few nominal scales from zero (as
# tests/test_fit.py) with the Table 1 actual dipole.
P_TRUE = np.r_[np.radians([0.05, 0.2, 0.3]), 0.1, -0.05, 0.08, np.array(ACTUAL.dipole_wb_m)]
QUANTUM_RAD = {inst.HORIZON: inst.HORIZON_QUANTUM_RAD, inst.DAMPER: inst.DAMPER_QUANTUM_RAD}


@dataclass(frozen=True)
class LinearRun:
    """One-iteration estimates of the perfect linear model, for the first N observations."""

    instruments: tuple
    counts: tuple
    rows: np.ndarray  # (C,) scalar readings among the first N observations
    cr_sd: np.ndarray  # (C, 9) SI, Cramer-Rao sd from the exact H; inf where H'H is singular
    errors: np.ndarray  # (T, C, 9) SI, estimate minus P_TRUE for each noise draw

    @property
    def rms_error(self) -> np.ndarray:
        return np.sqrt(np.mean(self.errors**2, axis=0))

    def change_in_sd(self) -> np.ndarray:
        """(T, C, 9): estimate at N minus estimate at the largest N, in Cramer-Rao sd at the largest N."""
        return (self.errors - self.errors[:, -1, None, :]) / self.cr_sd[-1]

    def change_rms(self) -> np.ndarray:
        """(C,): RMS over the draws of `change_in_sd`, the largest over the nine unknowns."""
        return np.max(np.sqrt(np.mean(self.change_in_sd() ** 2, axis=0)), axis=1)

    def expected_change(self) -> np.ndarray:
        """(C,): the same for Gaussian errors of the Cramer-Rao covariance, sqrt(CR(N)^2 / CR(N_max)^2 - 1).

        The larger set's least-squares estimate is efficient, so its difference from the smaller
        set's is uncorrelated with it: var(change) = CR(N)^2 - CR(N_max)^2.
        """
        ratio = self.cr_sd / self.cr_sd[-1]
        return np.max(np.sqrt(np.maximum(ratio**2 - 1.0, 0.0)), axis=1)


@dataclass(frozen=True)
class FullRun:
    """The full nonlinear fits of the Table 1 actual truth, sun sensors, for each N."""

    counts: tuple
    status: tuple
    params: np.ndarray  # (C, 9) SI, NaN where refused
    stderr: np.ndarray  # (C, 9) SI
    iterations: tuple
    reduced_chi2: tuple
    rms_deg: tuple  # ({roll, pitch, yaw} or None)

    @property
    def change(self) -> np.ndarray:
        """(C,) largest |estimate - the last| over the nine in the last fit's stderr; NaN where that fit failed."""
        if not np.all(np.isfinite(self.stderr[-1])):
            return np.full(len(self.counts), np.nan)
        return np.nanmax(np.abs(self.params - self.params[-1]) / self.stderr[-1], axis=1)


def quantized_readings(readings: Readings, exact: np.ndarray,
                       rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(values, sigmas) of exact readings (stacked order, rad) read as the instruments read them.

    The paper's "readings were quantized as outlined in the section on simulation": a normal error
    sigma_e is added and the result quantized, sun angles through the counts of eqs. (A1)-(A2) of
    the head the record says was read; the variances are those the record would carry (B4).
    """
    values, sigmas, k = [], [], 0
    for g in readings.groups:
        block = exact[k:k + g.value_rad.size].reshape(-1, g.dim)
        k += g.value_rad.size
        noise = rng.normal(0.0, inst.SIGMA_E_RAD, size=block.shape)
        if g.key[0] == inst.SUN:
            counts = inst.sun_counts(block[:, 0], block[:, 1], noise)
            v = np.stack(inst.centred_indicated_angles(*counts), axis=-1)
            var = np.stack(inst.sun_variances(*counts), axis=-1)
        else:
            q = QUANTUM_RAD[g.key[0]]
            v = q * inst.quantized_counts(block, q, noise)
            var = np.full(block.shape, inst.boundary_error_variance(q, inst.SIGMA_E_RAD))
        values.append(v.ravel())
        sigmas.append(np.sqrt(var).ravel())
    return np.concatenate(values), np.concatenate(sigmas)


def first_n_masks(case: Case, readings: Readings, counts) -> list[np.ndarray]:
    """Row masks (stacked order) of the readings taken at the first N scheduled observations."""
    t_rows, _ = row_labels(readings)
    t_obs = schedule(case, max(counts))
    half_step_s = 0.5 * (t_obs[1] - t_obs[0])
    return [t_rows < t_obs[n - 1] + half_step_s for n in counts]


def linear_run(case: Case, instruments, counts, trials: int, seed: int = NOISE_SEED) -> LinearRun:
    """The perfect linear model y = h(0) + H P_TRUE on the record's schedule, fitted in one step.

    One Fitter on the longest record gives h(0) and the exact H of the fitting model at the
    reference of p = 0; the rows of the first N observations are those of a record of N (the
    steady state at the first reading does not depend on later readings). Each draw quantizes the
    exact readings afresh and solves the weighted normal equations on each prefix: the
    Gauss-Newton step from p = 0, which is exact for a linear model.
    """
    instruments = tuple(instruments)
    record = observe(case, instruments, RECORD_SEED, max(counts))
    readings = readings_from_record(record, instruments)
    fitter = Fitter(fitting_model(case), readings, FitOptions(method="quasilinearization"))
    p0 = np.zeros(N_PAPER)
    record = fitter.records[0]
    x0 = np.array(record.settled(p0)).ravel()
    x_ref, y0 = (np.array(a) for a in record.sim(x0, p0))
    y0 = y0.ravel()
    _, sigma_record = readings.stacked()
    h = fitter.jacobian(x_ref.T, p0) * sigma_record[:, None]  # rad per SI unit, unweighted
    exact = y0 + h @ P_TRUE
    masks = first_n_masks(case, readings, counts)
    cr = np.array([cramer_rao(h[m] / sigma_record[m, None] * PAPER_SCALES) * PAPER_SCALES for m in masks])
    rng = np.random.default_rng(seed)
    errors = np.empty((trials, len(counts), N_PAPER))
    for k in range(trials):
        values, sigmas = quantized_readings(readings, exact, rng)
        for j, m in enumerate(masks):
            a = h[m] * PAPER_SCALES / sigmas[m, None]
            step = np.linalg.lstsq(a, (values[m] - y0[m]) / sigmas[m], rcond=None)[0] * PAPER_SCALES
            errors[k, j] = step - P_TRUE
    return LinearRun(instruments, tuple(counts), np.array([int(m.sum()) for m in masks]), cr, errors)


def full_run(case: Case, counts) -> FullRun:
    rows, nan = [], np.full(N_PAPER, np.nan)
    for n in counts:
        try:
            r = simulated_fit(case, ("sun",), count=n).result
        except GGFitError as exc:  # refused as unobservable
            rows.append((f"refused ({type(exc).__name__})", nan, nan, 0, np.nan, None))
            continue
        rows.append((r.status, r.params if r.solved else nan, r.stderr if r.solved else nan,  # solved: a minimum
                     r.iterations, r.reduced_chi2, r.attitude_error_deg["rms"]))
    status, params, stderr, iters, chi2, rms = zip(*rows)
    return FullRun(tuple(counts), status, np.array(params), np.array(stderr), iters, chi2, rms)


def _finite(v):
    return np.where(np.isfinite(v), v, np.nan)


def _figure(runs: dict, full: FullRun):
    fig = figure((12, 9))
    axes = fig.subplots(3, 3, sharex=True)
    for row in range(3):
        axes[row, 1].sharey(axes[row, 0])
    for row, (group, idx) in enumerate(PAPER_GROUPS.items()):
        for col, run in enumerate(runs.values()):
            ax = axes[row, col]
            n = np.array(run.counts)
            for c, i in enumerate(idx):
                f = PAPER_FACTORS[i]
                ax.plot(n, run.rms_error[:, i] * f, "o-", ms=3, lw=1.0, color=f"C{c}",
                        label=f"{PAPER_NAMES[i]} RMS error")
                ax.plot(n, _finite(run.cr_sd[:, i]) * f, "--", lw=1.0, color=f"C{c}",
                        label=f"{PAPER_NAMES[i]} Cramer-Rao sd")
                ax.plot(n, np.abs(run.errors[0, :, i]) * f, "x", ms=4, color=f"C{c}")
            ax.set_yscale("log")
            ax.grid(alpha=0.3, which="both")
            if row == 0:
                ax.set_title(f"perfect linear model, {'+'.join(run.instruments)}\n(x: one draw; o-: RMS of "
                             f"{run.errors.shape[0]}; --: CR sd)", fontsize="small")
            if col == 0:
                ax.set_ylabel(f"|error| of {group}, {PAPER_UNITS[idx[0]]}")
        ax = axes[row, 2]
        n = np.array(full.counts)
        for c, i in enumerate(idx):
            f = PAPER_FACTORS[i]
            ax.errorbar(n + 1.2 * (c - 1), full.params[:, i] * f, yerr=full.stderr[:, i] * f, fmt="o-", ms=3, lw=1.0,
                        capsize=2, color=f"C{c}", label=PAPER_NAMES[i])
            if group == "m":
                ax.axhline(ACTUAL.dipole_wb_m[c], color=f"C{c}", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small", ncol=3)
        ax.set_ylabel(f"estimate of {group}, {PAPER_UNITS[idx[0]]}")
        if row == 0:
            ax.set_title("full model: Table 1 actual, sun, converged fit\n(+/- stderr; dotted: actual dipole)",
                         fontsize="small")
    axes[0, 0].legend(fontsize="x-small", ncol=2)
    for ax in axes[-1]:
        ax.set_xlabel("number of observations")
    fig.suptitle("Figure 4 (ggfit): the unknowns against the number of observations, case I")
    return fig


def _cell(e, sd, i) -> str:
    f = PAPER_FACTORS[i]
    sd_text = f"{sd * f:.2g}" if np.isfinite(sd) else "inf"
    return f"{e * f:+.2g} ({sd_text})"


def _tables(runs: dict, full: FullRun) -> str:
    parts, sets = [], list(runs.values())
    for run in sets:
        rows = [[PAPER_NAMES[i], PAPER_UNITS[i], *(_cell(run.errors[0, j, i], run.cr_sd[j, i], i)
                                                   for j in range(len(run.counts)))] for i in range(N_PAPER)]
        rows.append(["scalar readings", "", *(str(r) for r in run.rows)])
        parts.append(f"Perfect linear model, {'+'.join(run.instruments)}: error after one iteration, one noise draw "
                     "(Cramer-Rao sd):\n\n"
                     + markdown_table(["unknown", "unit", *(f"N={n}" for n in run.counts)], rows))
    header = ["unknown", "unit", *(f"{'+'.join(run.instruments)} {kind}" for run in sets
                                   for kind in ("CR sd", "RMS error"))]
    rows = [[PAPER_NAMES[i], PAPER_UNITS[i], *(f"{v * PAPER_FACTORS[i]:.3g}" for run in sets
                                               for v in (run.cr_sd[-1, i], run.rms_error[-1, i]))]
            for i in range(N_PAPER)]
    parts.append(f"At N = {sets[0].counts[-1]}: Cramer-Rao sd and RMS error over {sets[0].errors.shape[0]} draws of "
                 "the linear model:\n\n" + markdown_table(header, rows))
    rows = []
    for run in sets:
        label = "+".join(run.instruments)
        rows.append([f"{label}: one draw", *(f"{v:.2f}" for v in np.max(np.abs(run.change_in_sd()[0]), axis=1))])
        rows.append([f"{label}: RMS over draws", *(f"{v:.2f}" for v in run.change_rms())])
        rows.append([f"{label}: Gaussian expectation", *(f"{v:.2f}" for v in run.expected_change())])
    parts.append(f"Largest change of the estimate from N to N = {sets[0].counts[-1]}, over the nine unknowns, in "
                 f"Cramer-Rao sd at N = {sets[0].counts[-1]} (Gaussian expectation: sqrt(CR(N)^2 / CR(N_max)^2 - 1), "
                 "the largest over the nine):\n\n" + markdown_table(["", *(f"N={n}" for n in sets[0].counts)], rows))
    rows = [[PAPER_NAMES[i], PAPER_UNITS[i],
             *(f"{full.params[j, i] * PAPER_FACTORS[i]:+.3g} +/- {full.stderr[j, i] * PAPER_FACTORS[i]:.2g}"
               for j in range(len(full.counts)))] for i in range(N_PAPER)]
    rows.append([f"largest change to N={full.counts[-1]}", f"stderr at N={full.counts[-1]}",
                 *(f"{v:.2f}" for v in full.change)])
    rows.append(["status", "", *full.status])
    rows.append(["iterations", "", *(str(k) for k in full.iterations)])
    rows.append(["reduced chi2", "", *(f"{v:.3f}" for v in full.reduced_chi2)])
    for axis in ANGLES:
        rows.append([f"rms {axis} error", "deg", *("-" if r is None else f"{r[axis]:.3f}" for r in full.rms_deg)])
    parts.append("Full model (Table 1 actual observed by the sun sensors, converged nonlinear fit; actual dipole "
                 + ", ".join(f"{v:.3g}" for v in ACTUAL.dipole_wb_m) + " Wb m):\n\n"
                 + markdown_table(["unknown", "unit", *(f"N={n}" for n in full.counts)], rows))
    return "\n\n".join(parts)


def settle_count(counts, change) -> int | None:
    """Smallest N from which every later change (C, max over the nine) is within LITTLE_CHANGE_SD; None if never."""
    within = np.asarray(change) <= LITTLE_CHANGE_SD
    for j in range(len(counts) - 1):
        if np.all(within[j:]):
            return counts[j]
    return None


def verdict_numbers(runs: dict, full: FullRun) -> dict:
    """The verdict's numbers: where the estimate stops changing, and N_max ratios between the sets."""
    counts = runs[SETS[0]].counts
    j_ref = counts.index(PAPER_KNEE) if PAPER_KNEE in counts else len(counts) - 2
    out = {"n_ref": counts[j_ref], "n_max": counts[-1]}
    for s, run in runs.items():
        key = "+".join(s)
        rms = run.change_rms()
        out[f"{key} change"] = rms
        out[f"{key} expected"] = run.expected_change()
        out[f"{key} settle"] = settle_count(counts, rms)
    sun, both = runs[SETS[0]], runs[SETS[1]]
    out["cr ratio"] = both.cr_sd[-1] / sun.cr_sd[-1]
    out["rms ratio"] = both.rms_error[-1] / sun.rms_error[-1]
    if np.all(np.isfinite(full.stderr[-1])):
        out["full change"] = full.change
        out["full settle"] = settle_count(full.counts, np.where(np.isfinite(full.change), full.change, np.inf))
    return out


def _n_text(n, n_max) -> str:
    return f"none below {n_max}" if n is None else f"N = {n}"


def main(out_dir, reduced: bool = False) -> str:
    case = CASES["I"]
    counts = REDUCED_COUNTS if reduced else COUNTS
    trials = REDUCED_TRIALS if reduced else TRIALS
    runs = {s: linear_run(case, s, counts, trials) for s in SETS}
    full = full_run(case, REDUCED_FIT_COUNTS if reduced else FIT_COUNTS)
    fig = _figure(runs, full)
    table = _tables(runs, full)
    s = verdict_numbers(runs, full)
    a2, a3 = PAPER_NAMES.index("alpha_2"), PAPER_NAMES.index("alpha_3")
    j_ref = counts.index(s["n_ref"])
    if "full change" in s:
        k_ref = full.counts.index(s["n_ref"]) if s["n_ref"] in full.counts else len(full.counts) - 2
        full_text = (f" Full model (sun, converged nonlinear fits): first N within {LITTLE_CHANGE_SD:g} stderr of the "
                     f"N = {full.counts[-1]} estimate {_n_text(s['full settle'], full.counts[-1])}; at N = "
                     f"{full.counts[k_ref]} the change is {s['full change'][k_ref]:.2f} stderr.")
    else:
        full_text = f" Full model: the fit at N = {full.counts[-1]} did not converge."
    verdict = ("Paper: with the horizon scanner little change in the estimate after about 50 observations; with sun "
               "sensors alone 100 marginal; errors at 100 nearly the same for both systems; the horizon scanner did "
               f"not improve alpha_2, alpha_3. ggfit, perfect linear model, {trials} draws: first N from which the "
               f"estimate stays within {LITTLE_CHANGE_SD:g} CR sd (RMS over draws, worst of the nine) of the N = "
               f"{s['n_max']} estimate: {_n_text(s['sun+horizon settle'], s['n_max'])} with the horizon scanner, "
               f"{_n_text(s['sun settle'], s['n_max'])} with sun sensors alone; at N = {s['n_ref']} the change is "
               f"{s['sun+horizon change'][j_ref]:.2f} and {s['sun change'][j_ref]:.2f} CR sd (Gaussian expectation "
               f"{s['sun+horizon expected'][j_ref]:.2f}, {s['sun expected'][j_ref]:.2f}).{full_text} At N = "
               f"{s['n_max']}, sun+horizon over sun: CR sd ratio {np.min(s['cr ratio']):.2f}.."
               f"{np.max(s['cr ratio']):.2f} over the nine (alpha_2 {s['cr ratio'][a2]:.2f}, alpha_3 "
               f"{s['cr ratio'][a3]:.2f}); RMS error ratio {np.min(s['rms ratio']):.2f}..{np.max(s['rms ratio']):.2f} "
               f"(alpha_2 {s['rms ratio'][a2]:.2f}, alpha_3 {s['rms ratio'][a3]:.2f}).")
    return publish(out_dir, NAME, "Figure 4: the number of observations", __doc__, fig, table, verdict)


if __name__ == "__main__":
    script_main(main)
