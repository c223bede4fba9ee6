"""Figures 5 and 6 of TN D-5592: nonlinearity of the first estimates and convergence of the iteration.

Question: case I (Omega = 0), sun sensors, nine unknowns, truth Table 1 "actual". Starting at
zero, how far is the linear prediction of the attitude (reference motion + A(t) dx) from the
motion integrated with the estimated unknowns, for the first and the second estimate (figure 5)?
How do the unknowns converge with the iterations, by quasilinearization and by multiple shooting
(figure 6), and how does the estimated dipole compare with the true one? Paper: "the nonlinearity
is evident in the first estimate", "the second estimate eliminated the errors from nonlinearity,
for all practical purposes", "a third estimate produced no further change in the unknowns", and
the estimated dipole differs from the true one, "the largest component being underestimated by
roughly 50 percent".
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import pairwise

import numpy as np
from matplotlib.figure import Figure

import ggfit
from ggfit import ACTUAL, CASES, Case, FitOptions, FitResult, Fitter, GGFitError, fitting_model, readings_from_record
from ggfit.estimation.fit import RecordProblem
from ggfit.estimation.sensitivity import node_sensitivities, z_maps
from ggfit.experiment.plots import SHADOW_COLOR, shadow_spans_orbits
from ggfit.model.unknowns import PAPER_FACTORS, PAPER_NAMES
from ggfit.simulation.simulate import simulate
from ggfit.studies import script_main
from ggfit.studies._common import FULL_COUNT, PANELS, REDUCED_COUNT, error_axes, figure, fmt, markdown_table, publish

NAME = "fig5_6_iterations"
SEED = 1  # the observation noise of the other case I studies
SETTLED_STDERR = 0.1  # an iterate within this many standard errors of the final estimate counts as converged
LAST_SHOWN_STDERR = 1e-3  # IPOPT iterates are recorded until one is this close to the final (the rest add no news)
M_DISPLAY = 1e6  # dipole shown in 1e-6 Wb m
PAPER_FIRST_M3 = -3.28e-6  # Wb m, the paper's table of first estimates, Omega = 0, nine unknowns
UNITS = ("deg",) * 3 + ("m",) * 3 + ("1e-6 Wb m",) * 3


@dataclass(frozen=True)
class Estimate:
    """One step of the paper's iteration, from the reference p_before to p_after (figure 5)."""

    number: int  # 1 for the first estimate
    orbits: np.ndarray  # data-span node times, orbits
    linear_error_deg: np.ndarray  # (K, 3) reference + A(t) dx minus truth, roll pitch yaw
    simulated_error_deg: np.ndarray  # (K, 3) integrated with p_after minus truth

    @property
    def gap_deg(self) -> np.ndarray:
        """(3,) max |linear - simulated| over the data span, roll pitch yaw."""
        return np.max(np.abs(self.linear_error_deg - self.simulated_error_deg), axis=0)


@dataclass(frozen=True)
class IteratePath:
    """The unknowns after each iteration of one method, the start (p = 0) first."""

    method: str
    iteration: np.ndarray  # (n + 1,) iteration number of each row, 0 first
    params: np.ndarray  # (n + 1, 9) SI
    simulated_cost: np.ndarray  # (n + 1,) 0.5 sum r^2 of the motion integrated with the iterate's unknowns
    iterate_cost: np.ndarray  # (n + 1,) the method's own objective at the iterate (multiple shooting: nodes may part)
    node_gap_deg: np.ndarray  # (n + 1,) max |iterate's nodes - integrated motion| in attitude (0: quasilinearization)
    attitude_change_deg: np.ndarray  # (n + 1,) max attitude change of the integrated motion from the previous iterate
    final: FitResult

    def steps_in_stderr(self, stderr: np.ndarray) -> np.ndarray:
        """(n + 1,) largest change from the previous row / stderr over the nine unknowns (NaN for the start)."""
        return np.r_[np.nan, np.max(np.abs(np.diff(self.params, axis=0)) / stderr, axis=1)]

    def distance_in_stderr(self, stderr: np.ndarray, target: np.ndarray) -> np.ndarray:
        """(n + 1,) largest |p_k - target| / stderr over the nine unknowns."""
        return np.max(np.abs(self.params - target) / stderr, axis=1)


@dataclass(frozen=True)
class IterationStudy:
    count: int
    case: Case
    estimates: tuple  # the first and second Estimate
    quasilinear: IteratePath
    shooting: IteratePath
    stderr: np.ndarray  # (9,) SI, of the final quasilinearization estimate
    exact_step_params: np.ndarray  # (9,) the final quasilinearization estimate after one exact Gauss-Newton step
    fitter: RecordProblem  # the quasilinearization fit's record: its readings, grid and model integrate any unknowns

    @property
    def methods_apart_stderr(self) -> float:
        """Largest |quasilinearization - multiple shooting| of the final unknowns, in standard errors."""
        return float(np.max(np.abs(self.quasilinear.params[-1] - self.shooting.params[-1]) / self.stderr))

    @property
    def exact_step_apart_stderr(self) -> float:
        """The same after one exact Gauss-Newton step from the quasilinearization estimate."""
        return float(np.max(np.abs(self.exact_step_params - self.shooting.params[-1]) / self.stderr))


def _integrated_residuals(record: RecordProblem, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    values, sigmas = record.readings.stacked()
    x_nodes, y = record.sim(np.array(record.settled(p)).ravel(), p)
    return np.array(x_nodes).T, (values - np.array(y).ravel()) / sigmas


def integrated(record: RecordProblem, p: np.ndarray) -> tuple[np.ndarray, float]:
    """Node states (N, 8) of the model settled and integrated with p, and the cost of its readings."""
    x_nodes, r = _integrated_residuals(record, p)
    return x_nodes, 0.5 * float(r @ r)


def exact_gauss_newton_step(record: RecordProblem, p: np.ndarray) -> np.ndarray:
    """p after one Gauss-Newton step with the exact H (the quasilinearization's H is a finite difference)."""
    x_nodes, r = _integrated_residuals(record, p)
    out, k = np.array(p, dtype=float), len(record.selection)
    out[list(record.selection)] += np.linalg.lstsq(record.jacobian(x_nodes, p), r, rcond=None)[0][:k]
    return out


def linear_prediction(record: RecordProblem, p_before: np.ndarray, p_after: np.ndarray) -> np.ndarray:
    """Node states (N, 8) predicted linearly: reference motion at p_before + A(t) (p_after - p_before), exact A."""
    x_ref, _ = integrated(record, p_before)
    dx0, dp = z_maps(record.selection, record.initial_state, np.array(record.settled_jac(p_before)[1]),
                     record.model.n_unknowns)
    sens = node_sensitivities(record.model, record.grid, x_ref, p_before, dx0, dp, record.stepping)
    step = (p_after - p_before)[list(record.selection)]
    return x_ref + sens @ step


def estimate(record: RecordProblem, number: int, p_before: np.ndarray, p_after: np.ndarray, truth_x: np.ndarray,
             period_s: float) -> Estimate:
    start = record.grid.data_start
    linear = linear_prediction(record, p_before, p_after)[start:, 0:3]
    simulated = integrated(record, p_after)[0][start:, 0:3]
    return Estimate(number, record.grid.t_s[start:] / period_s, np.degrees(linear - truth_x[:, 0:3]),
                    np.degrees(simulated - truth_x[:, 0:3]))


def iterate_path(record: RecordProblem, method: str, iteration, params, iterate_cost, node_states,
                 final: FitResult) -> IteratePath:
    """Integrate each iterate's unknowns: cost, attitude change, and (for multiple shooting) how far its
    nodes are from that motion."""
    start = record.grid.data_start
    sims = [integrated(record, p) for p in params]
    motion = [np.degrees(x[start:, 0:3]) for x, _ in sims]
    gaps = [0.0 if nodes is None else float(np.max(np.abs(np.degrees(nodes[start:, 0:3]) - m)))
            for nodes, m in zip(node_states, motion)]
    change = [np.nan] + [float(np.max(np.abs(b - a))) for a, b in pairwise(motion)]
    return IteratePath(method, np.asarray(iteration), np.array(params), np.array([c for _, c in sims]),
                       np.asarray(iterate_cost, dtype=float), np.array(gaps), np.array(change), final)


def shooting_iterates(fitter: Fitter) -> tuple[list[int], list[FitResult], FitResult]:
    """IPOPT's iterates: the converged run, and runs stopped after k = 0, 1, ... iterations (IPOPT is deterministic).

    A run limited by max_iter reports a failed status; that is expected here. The runs stop once
    an iterate lies within LAST_SHOWN_STDERR standard errors of the final estimate.
    """
    final = fitter.run()
    numbers, limited = [], []
    for k in range(final.iterations):
        # an iterate as IPOPT left it: no retry (FitOptions.retries)
        options = replace(fitter.options, method=replace(fitter.options.method, max_iter=k), retries=())
        run = Fitter([r.model for r in fitter.records], [r.readings for r in fitter.records], options).run(check=False)
        numbers.append(k)
        limited.append(run)
        if np.max(np.abs(run.params - final.params) / final.stderr) < LAST_SHOWN_STDERR:
            break
    return numbers + [final.iterations], limited + [final], final


def iterations_study(count: int = FULL_COUNT, seed: int = SEED) -> IterationStudy:
    """Observe the truth, iterate by both methods from p = 0, and compare linear and integrated estimates."""
    case = CASES["I"]
    instruments = ("sun",)
    record = ggfit.observe(case, instruments, seed, count)
    readings = readings_from_record(record, instruments)
    model = fitting_model(case)
    ql_fitter = Fitter(model, readings, FitOptions(method="quasilinearization"))
    ql = ql_fitter.run()
    ql_record = ql_fitter.records[0]
    history = np.array(ql.history)
    if len(history) < 3:
        raise GGFitError(f"quasilinearization stopped after {len(history) - 1} iterations; figure 5 needs two "
                         "estimates")
    truth_x = simulate(ACTUAL, case, ql_record.grid.t_s[ql_record.grid.data_start :]).x
    estimates = tuple(estimate(ql_record, k, history[k - 1], history[k], truth_x, case.orbit.period_s) for k in (1, 2))
    ql_costs = [integrated(ql_record, p)[1] for p in history]
    ql_path = iterate_path(ql_record, "quasilinearization", np.arange(len(history)), history, ql_costs,
                           [None] * len(history), ql)

    ms_fitter = Fitter(model, readings, FitOptions(method="multiple-shooting"))
    numbers, runs, ms = shooting_iterates(ms_fitter)
    ms_path = iterate_path(ql_record, "multiple shooting", numbers, [r.params for r in runs], [r.cost for r in runs],
                           [r.x_nodes for r in runs], ms)
    return IterationStudy(count, case, estimates, ql_path, ms_path, ql.stderr,
                          exact_gauss_newton_step(ql_record, ql.params), ql_record)


def _first_within(distance: np.ndarray, limit: float) -> int:
    """The first row from which every later row stays within limit (the last row is the final, at distance 0)."""
    inside = distance <= limit
    return next(k for k in range(len(inside)) if inside[k:].all())


def _figure(study: IterationStudy) -> Figure:
    fig = figure((11, 11))
    top, bottom = fig.subfigures(2, 1, height_ratios=(3.0, 1.5))
    axes = top.subplots(3, 2, sharex=True, sharey="row")
    spans = shadow_spans_orbits(study.case, study.estimates[0].orbits[0] * study.case.orbit.period_s,
                                study.estimates[0].orbits[-1] * study.case.orbit.period_s)
    for col, est in enumerate(study.estimates):
        for row, (i, name) in enumerate(PANELS):
            ax = axes[row, col]
            for a, b in spans:
                ax.axvspan(a, b, color=SHADOW_COLOR, lw=0)
            ax.plot(est.orbits, est.linear_error_deg[:, i], "--", lw=0.9, color="C3",
                    label="linear: reference + A(t) dx")
            ax.plot(est.orbits, est.simulated_error_deg[:, i], "-", lw=0.9, color="C0",
                    label="simulated with the estimate")
            error_axes(ax, None if col else name, ls=":")
        axes[0, col].set_title(
            f"({'ab'[col]}) estimate {est.number}: max |linear - simulated| {np.max(est.gap_deg):.3f} deg",
            fontsize="medium")
        axes[-1, col].set_xlabel("orbits")
    axes[0, 0].legend(fontsize="small", loc="best")
    top.suptitle("Figure 5 (ggfit): linear and simulated estimation errors, case I, sun sensors, nine unknowns, "
                 f"{study.count} observations")
    panels = bottom.subplots(1, 3)
    truth_m = np.asarray(ACTUAL.dipole_wb_m) * M_DISPLAY
    for g, (ax, label) in enumerate(zip(panels, ("alpha, deg", "d, m", "m, 1e-6 Wb m"))):
        for j in range(3):
            i = 3 * g + j
            scale = M_DISPLAY if g == 2 else PAPER_FACTORS[i]
            for path, style in ((study.quasilinear, "o-"), (study.shooting, "s--")):
                ax.plot(path.iteration, path.params[:, i] * scale, style, ms=3.5, lw=0.9, color=f"C{j}",
                        mfc="none" if style == "s--" else None,
                        label=f"{PAPER_NAMES[i]} {'QL' if path is study.quasilinear else 'MS'}")
            if g == 2:
                ax.axhline(truth_m[j], color=f"C{j}", lw=0.8, ls=":")
        ax.set_xlabel("iteration")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize="x-small", ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.22))
    panels[2].set_title("dotted: Table 1 actual dipole", fontsize="small")
    bottom.suptitle("Figure 6 (ggfit): the unknowns by iteration; o- quasilinearization (QL), s-- multiple shooting "
                    "(MS, IPOPT iterates)")
    return fig


def _value(v: float, i: int) -> str:
    return fmt(v * (M_DISPLAY if i >= 6 else PAPER_FACTORS[i]), 4)


def _tables(study: IterationStudy) -> str:
    rows5 = []
    for est in study.estimates:
        lin = np.max(np.abs(est.linear_error_deg), axis=0)
        sim = np.max(np.abs(est.simulated_error_deg), axis=0)
        rows5.append([est.number, *(f"{est.gap_deg[i]:.4f}" for i, _ in PANELS), *(f"{lin[i]:.3f}" for i, _ in PANELS),
                      *(f"{sim[i]:.3f}" for i, _ in PANELS)])
    head5 = ["estimate", *(f"max lin-sim {n}" for _, n in PANELS), *(f"max err lin {n}" for _, n in PANELS),
             *(f"max err sim {n}" for _, n in PANELS)]
    table = "Figure 5: linear against simulated attitude (deg, over the data span)\n\n" + markdown_table(head5, rows5)

    sd = study.stderr
    head6 = ["method", "iteration", *(f"{n} ({u})" for n, u in zip(PAPER_NAMES, UNITS)), "cost (simulated)",
             "cost (iterate)", "step / sd", "to final / sd", "attitude change deg", "nodes - sim deg"]
    rows6 = []
    for path in (study.quasilinear, study.shooting):
        steps = path.steps_in_stderr(sd)
        dist = path.distance_in_stderr(sd, path.params[-1])
        for k, p in enumerate(path.params):
            rows6.append([path.method, path.iteration[k], *(_value(p[i], i) for i in range(9)),
                          f"{path.simulated_cost[k]:.3f}", f"{path.iterate_cost[k]:.3f}", fmt(steps[k], 2),
                          fmt(dist[k], 2), fmt(path.attitude_change_deg[k], 2), fmt(path.node_gap_deg[k], 2)])
    final, blank, unset = study.quasilinear.params[-1][6:9], [""] * 6, ["-"] * 6
    rows6.append(["QL final + one exact Gauss-Newton step", "",
                  *(_value(study.exact_step_params[i], i) for i in range(9)), *blank])
    rows6.append(["standard error (QL final)", "", *(_value(sd[i], i) for i in range(9)), *blank])
    rows6.append(["Table 1 actual", "", *unset, *(_value(m, 6) for m in ACTUAL.dipole_wb_m), *blank])
    rows6.append(["QL final / actual", "", *unset, *(f"{e / m:.2f}" for e, m in zip(final, ACTUAL.dipole_wb_m)),
                  *blank])
    table += ("\n\nFigure 6: the unknowns after each iteration from p = 0. 'step / sd' and 'to final / sd': largest "
              "change over the nine unknowns from the previous iterate and to the method's own final estimate, in "
              "standard errors of the final estimate. 'cost (simulated)': the cost of the motion integrated with the "
              "iterate's unknowns; 'cost (iterate)': the method's objective (multiple shooting: its nodes need not "
              "join yet, 'nodes - sim'). Multiple shooting: IPOPT runs stopped after k iterations, listed until one "
              f"lies within {LAST_SHOWN_STDERR} sd of the converged run (the last row). alpha and d have no single "
              "true value: they stand in for the inertia, boom and reflectivity errors of the actual satellite.\n\n"
              ) + markdown_table(head6, rows6)
    return table


def _verdict(study: IterationStudy) -> str:
    first, second = (float(np.max(e.gap_deg)) for e in study.estimates)
    ql, ms, sd = study.quasilinear, study.shooting, study.stderr
    steps = ql.steps_in_stderr(sd)
    third = (f"{steps[3]:.2g} sd and {ql.attitude_change_deg[3]:.2g} deg of attitude" if len(steps) > 3
             else "not taken (converged after two)")
    ql_in = ql.iteration[_first_within(ql.distance_in_stderr(sd, ql.params[-1]), SETTLED_STDERR)]
    ms_in = ms.iteration[_first_within(ms.distance_in_stderr(sd, ms.params[-1]), SETTLED_STDERR)]
    truth = np.asarray(ACTUAL.dipole_wb_m)
    big = int(np.argmax(np.abs(truth)))
    m_est = ql.params[-1][6 + big]
    return (f"Paper: nonlinearity evident in the first estimate, eliminated by the second. ggfit ({study.count} "
            f"observations): max |linear - simulated| {first:.3f} deg for the first estimate, {second:.4f} deg for "
            f"the second ({second / first:.1%} of the first). Paper: a third estimate produced no further change. "
            f"ggfit: the third quasilinearization estimate moves the unknowns by at most {third}; within "
            f"{SETTLED_STDERR} sd of the final from iteration {ql_in} (QL, {ql.final.iterations} iterations, "
            f"{ql.final.status}) and {ms_in} (multiple shooting, {ms.final.iterations} IPOPT iterations, "
            f"{ms.final.status}); the two final estimates differ by {study.methods_apart_stderr:.2g} sd at most, "
            f"{study.exact_step_apart_stderr:.2g} sd after one Gauss-Newton step with the exact H from the QL "
            "estimate (its finite-difference H moves its fixed point off the minimum). Paper: the estimated dipole "
            "differs from the true one, the largest component underestimated by roughly 50%. ggfit: the largest "
            f"true component {PAPER_NAMES[6 + big]} = {truth[big] * M_DISPLAY:.2f}e-6 Wb m is estimated as "
            f"{m_est * M_DISPLAY:.2f}e-6 +/- {sd[6 + big] * M_DISPLAY:.2f}e-6 (estimate / actual "
            f"{m_est / truth[big]:.2f}, {abs(m_est - truth[big]) / sd[6 + big]:.1f} sd off, its magnitude "
            f"{'over' if abs(m_est) > abs(truth[big]) else 'under'}estimated; the paper's own first estimate at "
            f"Omega = 0 is {PAPER_FIRST_M3 * M_DISPLAY:.2f}e-6, estimate / actual {PAPER_FIRST_M3 / truth[big]:.2f}); "
            "the others: "
            + ", ".join(f"{PAPER_NAMES[6 + j]} {ql.params[-1][6 + j] / truth[j]:.2f}" for j in range(3) if j != big)
            + ".")


def render(study: IterationStudy, out_dir) -> str:
    """Write the figure and the tables, print the verdict, return the report section."""
    return publish(out_dir, NAME, "Figures 5 and 6: nonlinearity and convergence of the iteration, case I", __doc__,
                   _figure(study), _tables(study), _verdict(study))


def main(out_dir, reduced: bool = False) -> str:
    return render(iterations_study(REDUCED_COUNT if reduced else FULL_COUNT), out_dir)


if __name__ == "__main__":
    script_main(main)
