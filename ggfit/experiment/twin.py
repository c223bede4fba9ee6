"""Twin experiments: simulate the truth, observe it, fit it, and measure the attitude error.

The chain the command line, the studies, the observability report and the benchmarks share,
written once. The truth is Table 1 actual (TN D-5592, "Simulation"); record k of a joint fit is
observed with seed + k; the attitude error is fitted minus true roll, pitch, yaw over each
record's data nodes (the paper's figure 3).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ggfit.estimation.consider import extended_model
from ggfit.estimation.editing import fit_with_editing
from ggfit.estimation.fit import FitOptions, FitResult, Fitter, RecordFit, fitting_model
from ggfit.estimation.measurements import Readings, prediction_function, readings_from_record
from ggfit.io.record_checks import RecordLimits, check_record_size, check_schedule_span
from ggfit.model import compiled
from ggfit.model.cases import Case
from ggfit.model.constants import MAX_OBSERVATIONS
from ggfit.model.dynamics import Physics, shared_model
from ggfit.model.satellite import ACTUAL, Satellite
from ggfit.simulation.integrators import cvodes_propagate
from ggfit.simulation.observe import observe
from ggfit.simulation.simulate import Trajectory, cached_states, simulate, states_key, truth_physics
from ggfit.support.arrays import unique_sorted

ANGLES = ("roll", "pitch", "yaw")


def angle_error_deg(x: np.ndarray, truth_x: np.ndarray) -> np.ndarray:
    """(N, 3) roll, pitch, yaw of x minus those of truth_x (both (N, 8), rad), in deg."""
    return np.degrees(x[:, 0:3] - truth_x[:, 0:3])


def record_error_deg(record: RecordFit, truth_x: np.ndarray) -> np.ndarray:
    """(N, 3) fitted minus true attitude over the record's data nodes (truth at t_s[data_start:]), deg."""
    return angle_error_deg(record.x_nodes[record.data_start:], truth_x)


def attitude_error(record: RecordFit, truth_x: np.ndarray) -> dict:
    """RMS and max |fitted - truth| of roll, pitch, yaw over the data span (deg)."""
    return error_stats(record_error_deg(record, truth_x))


def error_stats(err: np.ndarray) -> dict:
    """RMS and max |.| of each column of err (N, 3): roll, pitch, yaw (deg)."""
    return {
        "rms": {n: float(np.sqrt(np.mean(err[:, i] ** 2))) for i, n in enumerate(ANGLES)},
        "max": {n: float(np.max(np.abs(err[:, i]))) for i, n in enumerate(ANGLES)},
    }


def exact_readings(readings: Readings, case: Case, truth: Satellite = ACTUAL,
                   physics: Physics | None = None) -> np.ndarray:
    """The readings without instrument error: the truth's own predictions (rad) in Readings.stacked order."""
    physics = truth_physics() if physics is None else physics
    model = shared_model(truth, case, physics)
    values = []
    for group in readings.groups:
        x = simulate(truth, case, group.t_s, physics=physics).x
        h = prediction_function(model, group.key).map(len(group.t_s))
        values.append(np.array(h(group.t_s[None, :], x.T)).T.ravel())
    return np.concatenate(values)


def error_series(result: FitResult, truths, cases) -> tuple[np.ndarray, np.ndarray]:
    """(orbits, (N, 3) fitted minus true attitude, deg) of all records end to end (the paper's figure 3).

    A joint fit's records are laid one after the other, each from its own first node, 0.3 orbit apart.
    """
    errors, spans, offset = [], [], 0.0
    for case, record, truth in zip(cases, result.records, truths):
        errors.append(record_error_deg(record, truth))
        orbits = record.t_s[record.data_start:] / case.orbit.period_s
        spans.append(orbits - orbits[0] + offset if len(result.records) > 1 else orbits)
        offset = spans[-1][-1] + 0.3
    return np.concatenate(spans), np.vstack(errors)


def truth_at_nodes(record: RecordFit, case: Case, satellite: Satellite = ACTUAL, physics: Physics | None = None,
                   observed: Trajectory | None = None) -> np.ndarray:
    """The truth's states (N, 8) at the record's data nodes (physics: the truth's, default truth_physics()).

    observed: the truth already simulated on the observation schedule (observe's); see `truth_from`.
    """
    t_nodes = record.t_s[record.data_start:]
    if observed is None:
        return simulate(satellite, case, t_nodes, physics=physics).x
    return truth_from(observed, t_nodes, satellite, case, physics)


def truth_from(observed: Trajectory, t_s: np.ndarray, satellite: Satellite, case: Case,
               physics: Physics | None = None) -> np.ndarray:
    """The truth's states (N, 8) at t_s (>= observed.t_s[0]) continued from a truth already simulated.

    Each time is reached by CVODES from the latest observed state at or before it (the times of
    one gap in turn), instead of settling the truth a second time (the settle is 25 of about 30
    orbits); a time in observed.t_s is its state. Measured 3.5e-12 deg from a second settle.
    """
    t_s = np.asarray(t_s, dtype=float)
    if t_s[0] < observed.t_s[0]:
        return simulate(satellite, case, t_s, physics=physics).x
    physics = truth_physics() if physics is None else physics
    model = shared_model(satellite, case, physics)
    params = np.zeros(model.n_unknowns)
    start = np.searchsorted(observed.t_s, t_s, side="right") - 1

    def continued():
        out = np.empty((len(t_s), observed.x.shape[1]))
        for k in unique_sorted(start):
            rows = np.flatnonzero(start == k)
            t0 = float(observed.t_s[k])
            later = t_s[rows] > t0
            out[rows[~later]] = observed.x[k]
            if np.any(later):
                out[rows[later]] = cvodes_propagate(model, observed.x[k], t0, np.r_[t0, t_s[rows[later]]], params)[1:]
        return out

    # kept on disk beside the observed truth (0.1 s of CVODES per warm `ggfit fit`)
    return cached_states(states_key(model, case, observed.t_s, observed.x, t_s, params), len(t_s), continued)


def with_truth(result: FitResult, cases, satellite: Satellite = ACTUAL, physics: Physics | None = None,
               observed=None) -> tuple[FitResult, tuple]:
    """The result with each record's attitude error against the truth, and the truths at the data nodes.

    observed: each record's truth on its observation schedule (see `truth_at_nodes`), if known.
    """
    observed = (None,) * len(result.records) if observed is None else tuple(observed)
    truths = tuple(truth_at_nodes(r, case, satellite, physics, o)
                   for r, case, o in zip(result.records, cases, observed))
    return result.with_attitude_errors([attitude_error(r, t) for r, t in zip(result.records, truths)]), truths


@dataclass(frozen=True)
class TwinFit:
    """A fit of simulated records with the truth beside it."""

    cases: tuple
    instruments: tuple
    observations: tuple  # ObservationRecord per record
    result: FitResult  # with attitude_error_deg per record
    truths: tuple  # (N, 8) truth at each record's data nodes
    fitter: Fitter

    def error_deg(self, k: int = 0) -> np.ndarray:
        """(N, 3) fitted minus true attitude of record k over its data nodes (deg)."""
        return record_error_deg(self.result.records[k], self.truths[k])

    def orbits(self, k: int = 0) -> np.ndarray:
        r = self.result.records[k]
        return r.t_s[r.data_start:] / self.cases[k].orbit.period_s


def fit_observations(cases, observations, instruments, options: FitOptions = FitOptions(), models=None) -> Fitter:
    """The Fitter of observation records, one per case, by the fitting model of each case (models: already built)."""
    if models is None:
        models = [fitting_model(case, unknowns=options.unknowns) for case in cases]
    return Fitter(models, [readings_from_record(o, instruments) for o in observations], options)


def twin_fit(cases, instruments=("sun",), options: FitOptions = FitOptions(), count: int = MAX_OBSERVATIONS,
             seed: int = 1, variance: str = "b4", values=None, truth: Satellite = ACTUAL,
             physics: Physics | None = None, edit_sigma: float | None = None, guess=None,
             limits: RecordLimits | None = None) -> TwinFit:
    """Observe the truth in each case (seed + k for record k), fit the records together, attach the error.

    edit_sigma: sigma editing of outliers at this k (editing.fit_with_editing); None fits every reading.

    values: readings to fit instead of the observed ones (one record), e.g. noise-free predictions.
    guess: the unknowns to start from (SI, default zero).
    physics: the truth's (default truth_physics(); e.g. bending that moves the booms' mass).
    limits: refuse records beyond them, as a record read from a file (the span before the truth is simulated).
    """
    cases = (cases,) if isinstance(cases, Case) else tuple(cases)
    instruments = tuple(instruments)
    for case in cases if limits is not None else ():
        check_schedule_span(case, count, limits)
    models = [fitting_model(case, unknowns=options.unknowns) for case in cases]
    for model in models:  # a cold cache: gcc compiles the fitting model while the truth is simulated
        compiled.prepare(model)
        if options.consider:  # and the model that carries the considered rows (consider.py)
            compiled.prepare(extended_model(model))
    observed = tuple(observe(truth, case, instruments, seed + k, count, variance=variance, physics=physics)
                     for k, case in enumerate(cases))
    observations = tuple(record for record, _ in observed)
    for record, case in zip(observations, cases) if limits is not None else ():
        check_record_size(record, f"the simulated record of case {case.name}", case, limits)
    fitter = fit_observations(cases, observations, instruments, options, models)
    result, truths = with_truth(fit_with_editing(fitter, edit_sigma, guess=guess, values=values), cases, truth,
                                physics, [t for _, t in observed])
    return TwinFit(cases, instruments, observations, result, truths, fitter)


__all__ = [
    "TwinFit", "angle_error_deg", "attitude_error", "error_stats", "exact_readings", "fit_observations",
    "record_error_deg", "truth_at_nodes", "truth_from", "twin_fit", "with_truth",
]
