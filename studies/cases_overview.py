"""The paper's cases I-IV side by side: record, observability, nine-unknown fit and prediction.

Question: for each sun-orbit geometry of TN D-5592 (I: Omega = 0, lambda = 0, sunline in the orbit
plane; II: 60, 0, sunline 30 deg from the orbit normal; III: 30, 0, 60 deg; IV: 120, 90, about
-60 deg), with sun sensors alone, 100 observations, Table 1 actual as the truth and Table 1
assumed with the nine unknowns as the fitting model: how many sun readings are there, how well
conditioned are the nine, how close is the fitted motion to the truth, and how well does each
case's fit predict the next case's geometry over 24 hours? Paper: case I fits "within 0.1 deg
except for a few points in yaw" (fig. 3); at Omega = 60 the problem is poorly conditioned and the
first estimates of alpha_3 and d_1 come out "wildly" (table of first estimates); prediction into
another geometry keeps the pointing "within nearly 0.1 deg" but the yaw is poor (fig. 7); the
paper shows no fit of its own for III and IV, only predictions at gamma ~ 60 deg from a joint fit
(fig. 9: roll and pitch errors of the size of a single-sample fit, yaw about twice).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from matplotlib.patches import Patch

import ggfit
from ggfit import ACTUAL, CASES, Case, FitOptions, FitResult, FittedSatellite, Fitter, GGFitError, Prediction
from ggfit.experiment.observability import ObservabilityReport, report_from_fitter
from ggfit.experiment.predict import propagate_fitted
from ggfit.experiment.twin import compare, record_error_deg, truth_states
from ggfit.model.environment import is_sunlit
from ggfit.model.unknowns import PAPER_FACTORS, PAPER_NAMES
from ggfit.simulation.observe import schedule
from ggfit.studies import _common as common
from ggfit.studies import load_study, script_main
from ggfit.studies._common import ANGLES
from ggfit.studies._protocol import study_times

FIRST_ESTIMATES = load_study('first_estimates_table')

NAME = "cases_overview"
ORDER = ("I", "II", "III", "IV")
INSTRUMENTS = ("sun",)
SEED = 1  # the same record seed as the other studies
FULL_HOURS = 24.0  # fig. 9's 24-hour predictions
REDUCED_HOURS = 3.0
# The paper's word on each case (TN D-5592, sections "Results", "Effect of poor observability", "Prediction").
PAPER_FIT = {"I": "fig. 3: within 0.1 deg except a few yaw points",
             "II": "poorly conditioned 30 deg from the normal; first estimates alpha_3 -5.45 deg, d_1 3.94 ('wildly')",
             "III": "no fit shown; fig. 9(a) predicts this geometry from a joint I+II fit",
             "IV": "no fit shown; fig. 9(b) (caption: Omega 90, lambda 120) predicts a gamma ~ 60 geometry"}
PAPER_PREDICTION = {("I", "II"): "fig. 7: pointing within nearly 0.1 deg, yaw poor", ("II", "III"): "-",
                    ("III", "IV"): "-", ("IV", "I"): "-"}
# Columns of the paper's table of first estimates (one iteration from zero, simulated sun data, 9 unknowns).
PAPER_FIRST_COLUMN = {"I": 3, "II": 0}
TRUE_DIPOLE_WB_M = np.asarray(ACTUAL.dipole_wb_m, dtype=float)  # Table 1 actual
# d runs from the centre of mass to the geometric centre: minus Table 1's offset
TRUE_D_M = 0.0 - np.asarray(ACTUAL.com_offset_m, dtype=float)


@dataclass(frozen=True)
class CaseRun:
    case: Case
    scheduled: int  # observations on the schedule
    sun_readings: int  # sun readings in the record
    in_shadow: int  # scheduled observations in the Earth's shadow (no sun reading)
    reading_sd_deg: float  # median standard deviation of one scalar sun reading (Appendix B weights)
    observability: ObservabilityReport  # at the reference of p = 0 (the paper's first iteration)
    result: FitResult | None  # None when the fit was refused
    refusal: str
    error_deg: np.ndarray | None  # (N, 3) fitted - true roll, pitch, yaw over the data span
    orbits: np.ndarray | None

    @property
    def not_in_view(self) -> int:
        """Sunlit observations with the sun in no sensor head's field of view."""
        return self.scheduled - self.in_shadow - self.sun_readings


def run_case(case: Case, count: int) -> CaseRun:
    """Record, observability at p = 0, and the steady nine-unknown multiple-shooting fit of one case."""
    record = ggfit.observe(case, INSTRUMENTS, SEED, count)
    readings = ggfit.readings_from_record(record, INSTRUMENTS)
    times = schedule(case, count)
    in_shadow = int(np.sum(~is_sunlit(case, times)))
    fitter = Fitter(ggfit.fitting_model(case), readings, FitOptions())
    obs = report_from_fitter(fitter, case, INSTRUMENTS)
    sun = readings.counts_by_instrument().get("sun", 0)
    reading_sd = float(np.degrees(np.median(readings.stacked()[1])))
    try:
        result = fitter.run()
    except GGFitError as exc:  # refused as unobservable: report, do not fit
        return CaseRun(case, count, sun, in_shadow, reading_sd, obs, None, str(exc), None, None)
    result, (truth_x,) = compare(result, truth_states([case]))
    err = record_error_deg(result.only, truth_x)
    return CaseRun(case, count, sun, in_shadow, reading_sd, obs, result, "", err,
                   result.t_s[result.data_start :] / case.orbit.period_s)


def chain(runs: dict, hours: float) -> list[tuple[str, str, Prediction]]:
    """Each case's fitted satellite propagated (steady) into the next case's geometry: I->II->III->IV->I."""
    out = []
    for k, name in enumerate(ORDER):
        target = ORDER[(k + 1) % len(ORDER)]
        run = runs[name]
        if run.result is None or not run.result.converged:
            continue
        out.append((name, target, propagate_fitted(FittedSatellite.from_result(run.result), CASES[target],
                                                   study_times(CASES[target], hours), bands=False)))
    return out


def _est(result: FitResult | None, i: int) -> str:
    if result is None:
        return "-"
    f = PAPER_FACTORS[i]
    if i < 6:
        return f"{result.params[i] * f:.3g} +/- {result.stderr[i] * f:.2g}"
    return f"{result.params[i] * 1e6:.2f}e-6 +/- {result.stderr[i] * 1e6:.2f}e-6"


def _summary_table(runs: dict) -> str:
    rows = []
    for name in ORDER:
        r = runs[name]
        c, o, res = r.case, r.observability, r.result
        e = res.attitude_error_deg if res is not None else None
        rows.append([name, f"{c.orbit.node_deg:g}", f"{c.sun.ecliptic_longitude_deg:g}",
                     f"{c.sun_orbit_angle_deg():.1f}", f"{r.sun_readings}/{r.scheduled}", str(r.in_shadow),
                     str(r.not_in_view), f"{r.reading_sd_deg:.3f}", f"{o.rank}/{len(o.names)}",
                     common.fmt(o.condition), res.status if res is not None else "refused",
                     str(res.iterations) if res is not None else "-", f"{res.reduced_chi2:.3f}" if res is not None
                     else "-", *(common.error_cells(e) if e else ["-"] * len(common.ERROR_HEADER)), PAPER_FIT[name]])
    return common.markdown_table(["case", "Omega", "lambda", "gamma deg", "sun readings", "in shadow", "not in view",
                                  "reading sd deg", "rank", "cond (p = 0)", "fit", "iter", "red. chi2",
                                  *common.ERROR_HEADER, "paper"], rows)


def _estimates_table(runs: dict) -> str:
    header = ["unknown", "Table 1 actual"]
    for name in ORDER:
        header.append(f"ggfit {name}")
        if name in PAPER_FIRST_COLUMN:
            header.append(f"paper {name} first est.")
    rows = []
    for i, n in enumerate(PAPER_NAMES):
        truth = f"{TRUE_DIPOLE_WB_M[i - 6] * 1e6:.2f}e-6" if i >= 6 else (f"{TRUE_D_M[i - 3]:+.2f}" if i >= 3 else "-")
        row = [n, truth]
        for name in ORDER:
            row.append(_est(runs[name].result, i))
            if name in PAPER_FIRST_COLUMN:
                row.append(FIRST_ESTIMATES.paper_value(FIRST_ESTIMATES.PAPER[n][PAPER_FIRST_COLUMN[name]], i))
        rows.append(row)
    return common.markdown_table(header, rows)


def _cramer_rao_table(runs: dict) -> str:
    rows = [[f"{n} ({('deg', 'm', 'Wb m')[i // 3]})", *(common.fmt(runs[name].observability.cr_std[i])
                                                         for name in ORDER)] for i, n in enumerate(PAPER_NAMES)]
    return common.markdown_table(["unknown", *ORDER], rows)


def _prediction_table(preds, hours: float) -> str:
    rows = [[f"{src} -> {dst}", f"{hours:g}", *common.error_cells(p.summary(), ("rms_deg", "max_deg")),
             f"{p.summary()['max_pointing_deg']:.3f}", PAPER_PREDICTION[(src, dst)]] for src, dst, p in preds]
    return common.markdown_table(["fit -> predict", "hours", *common.ERROR_HEADER, "max pointing", "paper"], rows)


def _figure(runs: dict, preds):
    fig = common.figure((11, 7.5))
    axes = fig.subplot_mosaic([["roll", "cond"], ["pitch", "cr"], ["yaw", "pred"]], width_ratios=[2.2, 1])
    for col, n in enumerate(ANGLES):
        ax = axes[n]
        for k, name in enumerate(ORDER):
            r = runs[name]
            if r.error_deg is not None:
                ax.plot(r.orbits, r.error_deg[:, col], ".-", lw=0.7, ms=2.5, color=f"C{k}",
                        label=f"case {name} (gamma {r.case.sun_orbit_angle_deg():.0f})")
        common.error_axes(ax, n)
    axes["roll"].legend(fontsize="x-small", ncol=2)
    axes["yaw"].set_xlabel("orbits from the first observation")
    x = np.arange(len(ORDER))
    colors = [f"C{k}" for k in range(len(ORDER))]
    axes["cond"].bar(x, [runs[n].observability.condition for n in ORDER], color=colors)
    axes["cond"].set_yscale("log")
    axes["cond"].set_ylabel("condition of H (p = 0)")
    a3, d1 = PAPER_NAMES.index("alpha_3"), PAPER_NAMES.index("d_1")
    w = 0.38
    axes["cr"].bar(x - w / 2, [runs[n].observability.cr_std[a3] for n in ORDER], w, color=colors)
    axes["cr"].bar(x + w / 2, [runs[n].observability.cr_std[d1] for n in ORDER], w, color=colors, alpha=0.45,
                   hatch="//")
    axes["cr"].set_yscale("log")
    axes["cr"].set_ylabel("Cramer-Rao sd")
    axes["cr"].legend(
        handles=[Patch(facecolor="0.4", label="alpha_3 (deg)"), Patch(facecolor="0.4", alpha=0.45, hatch="//")],
        fontsize="x-small")
    if preds:
        xp = np.arange(len(preds))
        axes["pred"].bar(xp - w / 2, [p.summary()["max_pointing_deg"] for _, _, p in preds], w, label="max pointing")
        axes["pred"].bar(xp + w / 2, [p.summary()["max_deg"]["yaw"] for _, _, p in preds], w, label="max yaw")
        axes["pred"].set_xticks(xp, [f"{a}->{b}" for a, b, _ in preds])
        axes["pred"].set_yscale("log")
        axes["pred"].set_ylabel("prediction error, deg")
        axes["pred"].axhline(0.1, color="0.6", lw=0.6, ls="--")
        axes["pred"].legend(fontsize="x-small")
    for key in ("cond", "cr"):
        axes[key].set_xticks(x, ORDER)
    for key in ("cond", "cr", "pred"):
        axes[key].grid(alpha=0.3, which="both", axis="y")
    fig.suptitle("Cases I-IV (ggfit): fitted minus true attitude, sun sensors, nine unknowns; conditioning; prediction")
    return fig


def _verdict(runs: dict, preds, count: int, hours: float) -> str:
    parts = [f"ggfit ({count} observations, sun sensors, nine unknowns, steady multiple shooting)."]
    for name in ORDER:
        r = runs[name]
        o = r.observability
        head = (f"case {name} (gamma {r.case.sun_orbit_angle_deg():.0f} deg): {r.sun_readings} sun readings, "
                f"{r.in_shadow} in shadow, rank {o.rank}, cond {o.condition:.3g}")
        if r.result is None:
            parts.append(head + f"; fit refused ({r.refusal}).")
            continue
        e = r.result.attitude_error_deg
        parts.append(head + f"; {r.result.status} in {r.result.iterations} iterations; max error roll/pitch/yaw "
                     + "/".join(f"{e['max'][n]:.3f}" for n in ANGLES) + " deg; CR sd alpha_3 "
                     + f"{o.cr_std[2]:.3g} deg, d_1 {o.cr_std[3]:.3g} m.")
    worst = max(ORDER, key=lambda n: runs[n].observability.condition)
    parts.append(
        f"Paper: poorly conditioned 30 deg from the orbit normal (case II); ggfit's worst-conditioned case is {worst}.")
    r1 = runs["I"].result
    if r1 is not None:
        e = r1.attitude_error_deg["max"]
        ratio = r1.params[8] / TRUE_DIPOLE_WB_M[2]
        parts.append(f"Paper (fig. 3, case I): within 0.1 deg except a few yaw points; ggfit case I max roll "
                     f"{e['roll']:.3f}, pitch {e['pitch']:.3f}, yaw {e['yaw']:.3f} deg. Paper (fig. 6): the fitted "
                     "dipole differs from the true one, its largest component underestimated by roughly 50 percent; "
                     f"ggfit case I m_3 = {r1.params[8] * 1e6:.2f}e-6 Wb m against the true "
                     f"{TRUE_DIPOLE_WB_M[2] * 1e6:.2f}e-6 ({ratio:.2f} of it).")
    r2 = runs["II"].result
    if r2 is not None:
        parts.append(f"Paper (first estimates, Omega = 60, one iteration): alpha_3 -5.45 deg, d_1 3.94; ggfit case II "
                     f"converged alpha_3 {math.degrees(r2.params[2]):.3g} +/- {math.degrees(r2.stderr[2]):.2g} deg, "
                     f"d_1 {r2.params[3]:.3g} +/- {r2.stderr[3]:.2g} m.")
    if preds:
        parts.append(f"Prediction ({hours:g} h, steady, from each case's fit into the next geometry; paper fig. 7: "
                     "pointing within nearly 0.1 deg, yaw poor): "
                     + "; ".join(f"{a}->{b} max pointing {p.summary()['max_pointing_deg']:.3f}, max yaw "
                                 f"{p.summary()['max_deg']['yaw']:.3f} deg" for a, b, p in preds) + ".")
    return " ".join(parts)


def main(out_dir, reduced: bool = False) -> str:
    count = common.REDUCED_COUNT if reduced else common.FULL_COUNT
    hours = REDUCED_HOURS if reduced else FULL_HOURS
    runs = {name: run_case(CASES[name], count) for name in ORDER}
    preds = chain(runs, hours)
    table = (_summary_table(runs)
             + "\n\nEstimates +/- standard error (alpha deg, d m, m Wb m) beside Table 1 actual's dipole, the d "
             "implied by its centre-of-mass offset, and the paper's first estimates (one iteration from zero, so not "
             "the paper's converged values; paper alpha and d as printed, its alpha_2 being roll = ggfit alpha_1):\n\n"
             + _estimates_table(runs)
             + "\n\nCramer-Rao standard deviations at the reference of p = 0:\n\n" + _cramer_rao_table(runs)
             + f"\n\nPrediction, {hours:g} h, steady, no bands:\n\n" + _prediction_table(preds, hours))
    return common.publish(out_dir, NAME, "Cases I-IV overview", __doc__, _figure(runs, preds), table,
                          _verdict(runs, preds, count, hours))


if __name__ == "__main__":
    script_main(main)
