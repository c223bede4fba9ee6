"""The twin experiment (TN D-5592, "Simulation"): observe the truth (Table 1 actual), fit it, compare with it.

`twin_fit` links `observe_truth`, `fit_readings` and `compare`; `record_fit` fits records read or given, after the
record checks. Record k of a joint fit is observed with seed + k; the attitude error is fitted minus true roll,
pitch, yaw over each record's data nodes (the paper's figure 3).
"""

from __future__ import annotations

import html
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ggfit.estimation.editing import DEFAULT_EDIT_SIGMA, fit_with_editing
from ggfit.estimation.fit import ANGLES, FitOptions, FitResult, Fitter, RecordFit, fitting_model
from ggfit.estimation.measurements import Readings, prediction_function, readings_from_record
from ggfit.experiment.fit_file import fit_json, satellite_label, satellite_name, satellite_record, sha256_text
from ggfit.io import checks, config
from ggfit.io.aem import aem_text
from ggfit.io.config import dumps
from ggfit.io.dates import case_at_epoch, record_epoch
from ggfit.io.ephemeris import format_epoch_utc
from ggfit.io.record import format_record, read_record
from ggfit.io.record_checks import (
    RecordLimits,
    check_record_for_fit,
    check_record_size,
    check_schedule_span,
    check_size_before_reading,
)
from ggfit.model.cases import Case
from ggfit.model.constants import MAX_OBSERVATIONS
from ggfit.model.dynamics import N_STATES, Physics, shared_model
from ggfit.model.instruments import INSTRUMENTS
from ggfit.model.satellite import ACTUAL, Satellite
from ggfit.simulation.integrators import cvodes_propagate
from ggfit.simulation.observe import read_instruments, simulate_record
from ggfit.simulation.simulate import TRUTHS, Trajectory, simulate, truth_physics
from ggfit.support.arrays import unique_sorted
from ggfit.support.errors import GGFitError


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
    """(orbits, (N, 3) fitted minus true attitude, deg) of all records end to end (the paper's figure 3), a joint
    fit's laid one after the other, each from its own first node, 0.3 orbit apart."""
    errors, spans, offset = [], [], 0.0
    for case, record, truth in zip(cases, result.records, truths):
        errors.append(record_error_deg(record, truth))
        orbits = record.t_s[record.data_start:] / case.orbit.period_s
        spans.append(orbits - orbits[0] + offset if len(result.records) > 1 else orbits)
        offset = spans[-1][-1] + 0.3
    return np.concatenate(spans), np.vstack(errors)


def truth_from(observed: Trajectory, t_s: np.ndarray, satellite: Satellite, case: Case,
               physics: Physics | None = None) -> np.ndarray:
    """The truth's states (N, 8) at t_s continued from a truth already simulated: each time by CVODES from the latest
    observed state at or before it, instead of settling the truth again (25 of about 30 orbits)."""
    t_s = np.asarray(t_s, dtype=float)
    if t_s[0] < observed.t_s[0]:
        return simulate(satellite, case, t_s, physics=physics).x
    physics = truth_physics() if physics is None else physics
    start = np.searchsorted(observed.t_s, t_s, side="right") - 1

    def continued():
        model = shared_model(satellite, case, physics)
        params = np.zeros(model.n_unknowns)
        out = np.empty((len(t_s), observed.x.shape[1]))
        for k in unique_sorted(start):
            rows = np.flatnonzero(start == k)
            t0 = float(observed.t_s[k])
            later = t_s[rows] > t0
            out[rows[~later]] = observed.x[k]
            if np.any(later):
                out[rows[later]] = cvodes_propagate(model, observed.x[k], t0, np.r_[t0, t_s[rows[later]]], params)[1:]
        return out

    key = TRUTHS.key("continued", satellite, case, physics, observed.t_s, observed.x, t_s, code=(__file__,))
    return TRUTHS.states(key, len(t_s), continued)


# --- the chain: observe -> fit -> compare ---------------------------------------------------------


def observe_truth(cases, instruments, seed: int = 1, count: int = MAX_OBSERVATIONS, truth: Satellite = ACTUAL,
                  physics: Physics | None = None, variance: str = "b4", trajectories=None, sun_b=None,
                  biases=None) -> tuple:
    """(records, trajectories): record k the truth in case k read with seed + k on the paper's schedule.

    trajectories, sun_b: each case's truth on its schedule and its sun vectors in the body frame, when already
    simulated; biases: the truth's instruments' reading biases, the same in every record (None: none).
    """
    instruments = tuple(instruments)
    if trajectories is None:
        observed = [simulate_record(truth, case, instruments, seed + k, count, variance=variance, physics=physics,
                                    biases=biases)
                    for k, case in enumerate(cases)]
        return tuple(r for r, _ in observed), tuple(t for _, t in observed)
    sun_b = (None,) * len(cases) if sun_b is None else sun_b
    records = tuple(read_instruments(truth, case, t, instruments, seed + k, variance=variance, sun_b=s, physics=physics,
                                     biases=biases)
                    for k, (case, t, s) in enumerate(zip(cases, trajectories, sun_b)))
    return records, tuple(trajectories)


def fit_observations(cases, observations, instruments, options: FitOptions = FitOptions(), models=None,
                     satellite: Satellite | None = None) -> Fitter:
    """The Fitter of observation records, one per case, by each case's fitting model on `satellite` (default Table 1
    assumed; models: already built); instruments: one tuple for every record, or one tuple per record."""
    if models is None:
        models = [fitting_model(case, satellite, unknowns=options.unknowns) for case in cases]
    per_record = instruments if instruments and not isinstance(instruments[0], str) else [instruments] * len(cases)
    return Fitter(models, [readings_from_record(o, i) for o, i in zip(observations, per_record)], options)


def fit_readings(fitter: Fitter, data=None, edit_sigma: float | None = None, guess=None, values=None,
                 check: bool = True) -> FitResult:
    """The fitter's records fitted with sigma editing at edit_sigma (None: every reading), with residual tables.

    data: [(values, sigmas)] per record to fit instead, fitted once; check=False skips the observability check at
    the guess; either fits without editing or residual tables.
    """
    if data is None and check:
        return fit_with_editing(fitter, edit_sigma, guess=guess, values=values)
    if edit_sigma is not None:
        raise GGFitError("sigma editing refits the fitter's own records with the observability check")
    return fitter.run(data=data, guess=guess, check=check, values=values)


def truth_states(cases, satellite: Satellite = ACTUAL, physics: Physics | None = None, trajectories=None):
    """truth_at(k, t_s): the truth's states (N, 8) at t_s in case k, continued from its trajectory on the
    observation schedule when given (`truth_from`), else simulated."""
    observed = (None,) * len(cases) if trajectories is None else tuple(trajectories)

    def truth_at(k: int, t_s: np.ndarray) -> np.ndarray:
        if observed[k] is None:
            return simulate(satellite, cases[k], t_s, physics=physics).x
        return truth_from(observed[k], t_s, satellite, cases[k], physics)

    return truth_at


def compare(result: FitResult, truth_at) -> tuple[FitResult, tuple]:
    """The result with each record's attitude error against truth_at (`truth_states`), and the truths at the data
    nodes."""
    truths = tuple(truth_at(k, r.t_s[r.data_start:]) for k, r in enumerate(result.records))
    return result.with_attitude_errors([attitude_error(r, t) for r, t in zip(result.records, truths)]), truths


@dataclass(frozen=True)
class TwinFit:
    """A fit and what it was made from, its satellites named as given (a preset, or the file)."""

    cases: tuple  # each at its record's epoch
    instruments: tuple  # those fitted
    observations: tuple  # ObservationRecord per record
    result: FitResult  # with attitude_error_deg per record when simulated
    truths: tuple | None  # (N, 8) truth at each record's data nodes; None for records not simulated here
    fitter: Fitter
    sources: tuple = ()  # per record the text of its file, or None (as ggfit writes it)
    epochs: tuple = ()  # per record its epoch (datetime) or None
    notes: tuple = ()  # what the user should know of how the records were taken (e.g. instruments narrowed)
    satellite_label: str = ""  # the fitting satellite as named (a preset, a file); "" its preset's name or "given"
    truth_label: str | None = None  # the truth satellite of a twin, likewise; None when no truth was simulated
    truth_satellite: Satellite | None = None  # the satellite simulated as the truth (a twin), else None

    @property
    def case(self) -> Case:
        """The case of a one-record fit (at its record's epoch)."""
        self.result.only  # noqa: B018 (refuses a joint fit)
        return self.cases[0]

    @property
    def record(self):
        """The record of a one-record fit."""
        self.result.only  # noqa: B018 (refuses a joint fit)
        return self.observations[0]

    @property
    def truth(self):
        """The truth at the data nodes of a one-record simulated fit, else None."""
        return None if self.truths is None else self.truths[0]

    @property
    def epoch(self):
        """The epoch of a one-record fit's record, or None."""
        return self.epochs[0] if len(self.epochs) == 1 else None

    @property
    def residuals(self):
        """The ResidualTable of a one-record fit (residuals.py)."""
        self.result.only  # noqa: B018 (refuses a joint fit)
        return self.result.residual_tables[0]

    def error_deg(self, k: int = 0) -> np.ndarray:
        """(N, 3) fitted minus true attitude of record k over its data nodes (deg)."""
        return record_error_deg(self.result.records[k], self.truths[k])

    def orbits(self, k: int = 0) -> np.ndarray:
        r = self.result.records[k]
        return r.t_s[r.data_start:] / self.cases[k].orbit.period_s

    def record_sha256(self) -> list:
        """Each record's SHA-256: of its file's text, or of the record as ggfit writes it."""
        sources = self.sources or (None,) * len(self.observations)
        return [sha256_text(format_record(o) if s is None else s) for o, s in zip(self.observations, sources)]

    @property
    def satellite(self) -> Satellite:
        """The fitting satellite, to which the unknowns are added (the fitting model's)."""
        return self.fitter.records[0].model.satellite

    def provenance(self, seed, observations, unknowns: str, initial_state: str, method: str, edit_sigma,
                   truth_satellite: str | None = None, satellite: str | None = None) -> dict:
        """What the fit JSON records of how the fit was made (seed and truth_satellite None for records read from
        files; satellite: how the fitting satellite was named, default its preset's name or "given")."""
        epochs = self.epochs or (None,) * len(self.cases)
        fitting, _ = satellite_record(self.satellite, satellite or self.satellite_label or None)
        truth_satellite = self.truth_label if truth_satellite is None else truth_satellite
        return {"cases": [c.name for c in self.cases], "instruments": list(self.instruments), **fitting,
                "seed": None if observations else seed, "observations": observations,
                "truth_satellite": None if observations else truth_satellite,
                "unknowns": unknowns, "initial_state": initial_state, "method": method,
                "edit_sigma": edit_sigma, "record_sha256": self.record_sha256(),
                "epoch_utc": [None if e is None else format_epoch_utc(e) for e in epochs]}

    def to_json(self, provenance: dict) -> dict:
        """The fit JSON (fit_file.fit_json) with this provenance and the fitting satellite's and cases' TOML texts."""
        return fit_json(self.result, self.fitter.z_names(), provenance, satellite_record(self.satellite)[1],
                        [dumps(case) for case in self.cases])

    def aem(self, **options) -> str:
        """The fitted attitude over the data span of the one record as a CCSDS AEM, at its epoch (options: aem_text's
        version, object_name, object_id)."""
        one = self.result.only
        if self.epoch is None:
            raise GGFitError("an AEM needs one record with an epoch (epoch_utc in its header; ggfit observe --epoch)")
        return aem_text(one.t_s[one.data_start:], one.x_nodes[one.data_start:, :3], self.epoch, **options)

    def figure(self, title: str):
        """Residuals, fitted attitude and (simulated) the attitude error against orbits (the paper's figure 3)."""
        from ggfit.experiment.plots import fit_figure

        errors = None if self.truths is None else error_series(self.result, self.truths, self.cases)
        periods = [case.orbit.period_s for case in self.cases]
        return fit_figure(self.result, self.result.residual_tables, periods, errors, title)

    def summary(self, min_correlation: float | None = None) -> str:
        """The fit report, as `ggfit fit` prints it (correlations from |C| = min_correlation, default the report's)."""
        from ggfit.experiment.report import MIN_CORRELATION, fit_report

        return fit_report(self.result, min_correlation=MIN_CORRELATION if min_correlation is None else min_correlation,
                          satellite=self.satellite_label or satellite_name(self.satellite),
                          truth_satellite=self.truth_label,
                          epochs=[None if e is None else format_epoch_utc(e) for e in self.epochs])

    def __repr__(self) -> str:
        r = self.result
        names = ",".join(c.name for c in self.cases)
        return f"<ggfit.TwinFit case {names}: {r.status}, reduced chi-square {r.reduced_chi2:.3f}>"

    def _repr_html_(self) -> str:
        return f"<pre>{html.escape(self.summary())}</pre>"


def twin_fit(cases, instruments=("sun",), options: FitOptions = FitOptions(), count: int = MAX_OBSERVATIONS,
             seed: int = 1, variance: str = "b4", values=None, truth: Satellite = ACTUAL,
             physics: Physics | None = None, edit_sigma: float | None = None, guess=None, check: bool = True,
             trajectories=None, truth_at=None, limits: RecordLimits | None = None,
             satellite: Satellite | str | None = None, biases=None) -> TwinFit:
    """The twin experiment: observe the truth in each case (a Case, a preset's name or a TOML file, or a list of
    them; seed + k for record k), fit the records together, compare with the truth.

    edit_sigma: sigma editing at this k (None: every reading); values: readings to fit instead of the observed ones
    (one record); guess: the unknowns to start from (SI, default zero); check: as `fit_readings`; physics: the
    truth's; trajectories, truth_at: as `observe_truth` and `compare`; limits: refuse records beyond them, as a
    record read from a file; satellite (default Table 1 assumed) and truth: a Satellite, a Table 1 preset's name or
    a TOML file, the name kept for the report; biases: the truth's reading biases (None: none).
    """
    satellite, satellite_label = named_satellite(satellite)
    truth, truth_label = named_satellite(truth, "truth")
    cases = given_cases(cases)
    instruments = checks.labelled("instruments", checks.instruments, instruments)
    for case in cases if limits is not None else ():
        check_schedule_span(case, count, limits)
    models = [fitting_model(case, satellite, unknowns=options.unknowns) for case in cases]
    records, trajectories = observe_truth(cases, instruments, seed, count, truth, physics, variance, trajectories,
                                          biases=biases)
    for record, case in zip(records, cases) if limits is not None else ():
        check_record_size(record, f"the simulated record of case {case.name}", case, limits)
    fitter = fit_observations(cases, records, instruments, options, models)
    result = fit_readings(fitter, edit_sigma=edit_sigma, guess=guess, values=values, check=check)
    result, truths = compare(result, truth_at or truth_states(cases, truth, physics, trajectories))
    return TwinFit(cases, instruments, records, result, truths, fitter, epochs=(None,) * len(cases),
                   satellite_label=satellite_label, truth_label=truth_label,
                   truth_satellite=ACTUAL if truth is None else truth)


def given_case(case, what: str = "case") -> Case:
    """A Case, or one named as `ggfit fit --case` names it (a preset's name or a TOML file); else one GGFitError
    line."""
    if isinstance(case, Case):
        return case
    if isinstance(case, (str, os.PathLike)):
        return checks.labelled(what, config.resolve_case, case)
    raise GGFitError(f"{what}: expected a Case, a preset's name (I, II, III, IV) or a case TOML file, got "
                     f"{checks.shown(case)}")


def given_cases(cases) -> tuple:
    """The cases of a fit's records: one case (as `given_case`) or a list of them."""
    if isinstance(cases, (list, tuple)):
        if not cases:
            raise GGFitError("cases: give at least one case")
        return tuple(given_case(c, "cases") for c in cases)
    return (given_case(cases, "cases"),)


def named_satellite(satellite, what: str = "satellite") -> tuple:
    """(Satellite or None, its name): a preset's name or a file as given, else the preset's or "given"."""
    if satellite is None:
        return None, "assumed"
    given = checks.labelled(what, checks.satellite, satellite)
    if isinstance(satellite, Satellite):
        return given, satellite_name(given)
    return given, satellite_label(str(satellite))


# --- the same fit of records read or given ---------------------------------------------------------


def read_records(paths, limits: RecordLimits = RecordLimits()) -> tuple:
    """(records, texts): each record file, its size checked before it is parsed."""
    for path in paths:
        check_size_before_reading(path, limits)
    return tuple(read_record(p) for p in paths), tuple(Path(p).read_text(encoding="utf-8") for p in paths)


def record_instruments(record, asked, name: str) -> tuple[tuple, str | None]:
    """(instruments, note): the record's own (its header), or those asked for among them, noted when narrowed."""
    own = record.instruments or tuple(dict.fromkeys(record.instrument.tolist()))
    if not asked:
        return tuple(own), None
    missing = [i for i in asked if i not in own]
    if missing:
        raise GGFitError(f"{name}: no {','.join(missing)} readings (its header lists {','.join(own)}); "
                         "fit instruments it holds")
    chosen = tuple(i for i in own if i in asked)
    if chosen == tuple(own):
        return chosen, None
    return chosen, f"fitting the {','.join(chosen)} readings of {name} only (it holds {','.join(own)})"


def record_fit(records, cases, instruments=None, options: FitOptions = FitOptions(),
               edit_sigma: float | None = DEFAULT_EDIT_SIGMA, guess=None, sources=None, names=None,
               limits: RecordLimits = RecordLimits(), satellite: Satellite | str | None = None) -> TwinFit:
    """Fit records read or given (one per case), each case at its record's epoch, after the record checks.

    instruments: the readings to fit among each record's own (default all); sources: each record's file text (its
    SHA-256 in the provenance); names: how messages name each record; satellite: as twin_fit's.
    """
    satellite, satellite_label = named_satellite(satellite)
    records, cases = tuple(records), tuple(cases)
    if len(records) != len(cases):
        raise GGFitError(f"{len(records)} record(s) for {len(cases)} case(s); give one per case")
    names = tuple(names) if names else tuple(f"record {k + 1}" for k in range(len(records)))
    asked = tuple(instruments) if instruments else ()
    picked = [record_instruments(record, asked, name) for record, name in zip(records, names)]
    chosen, notes = [own for own, _ in picked], [note for _, note in picked if note]
    epochs = tuple(record_epoch(r) for r in records)
    cases = tuple(case_at_epoch(case, epoch) for case, epoch in zip(cases, epochs))
    n_unknowns = len(options.unknowns) + (N_STATES if options.initial_state == "free" else 0)
    for record, name, case, own in zip(records, names, cases, chosen):
        check_record_for_fit(record, name, case, n_unknowns, own, limits)
    fitter = fit_observations(cases, records, chosen, options, satellite=satellite)
    result = fit_readings(fitter, edit_sigma=edit_sigma, guess=guess)
    fitted = tuple(i for i in INSTRUMENTS if any(i in own for own in chosen))
    return TwinFit(cases, fitted, records, result, None, fitter, tuple(sources or (None,) * len(records)), epochs,
                   tuple(notes), satellite_label)


__all__ = [
    "TwinFit", "angle_error_deg", "attitude_error", "compare", "error_series", "error_stats", "exact_readings",
    "fit_observations", "fit_readings", "given_case", "given_cases", "named_satellite", "observe_truth", "read_records",
    "record_error_deg",
    "record_fit", "record_instruments", "truth_from", "truth_states", "twin_fit",
]
