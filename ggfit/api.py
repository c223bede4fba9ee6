"""The notebook face: `ggfit.fit`, `ggfit.observe` and `ggfit.predict`, the doors the command line
opens too (the twin experiment, twin.py), returning result objects whose `summary()` (and notebook
HTML) reads like the CLI report.
"""

from __future__ import annotations

import html
import os
from dataclasses import dataclass, replace
from pathlib import Path

from ggfit.estimation.editing import DEFAULT_EDIT_SIGMA
from ggfit.estimation.fit import METHODS, FitOptions
from ggfit.experiment.fit_file import fit_truth
from ggfit.experiment.pipeline import observation_case, observed_record, prediction_case
from ggfit.experiment.predict import FittedSatellite, Prediction, load_fit, prediction_times, propagate_fitted
from ggfit.experiment.twin import TwinFit, read_records, record_fit, twin_fit
from ggfit.io import checks, config
from ggfit.io.checks import labelled
from ggfit.io.record import ObservationRecord
from ggfit.io.record_checks import RecordLimits
from ggfit.model.cases import CASES, Case
from ggfit.model.constants import MAX_OBSERVATIONS
from ggfit.model.instruments import PAPER_INSTRUMENTS
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import Prior, parse_prior
from ggfit.support.errors import GGFitError


@dataclass(frozen=True)
class Predicted:
    """A prediction of a fitted satellite (predict.Prediction) and its report."""

    prediction: Prediction

    def summary(self) -> str:
        return self.prediction.text()

    def __repr__(self) -> str:
        p = self.prediction
        return f"<ggfit.Predicted case {p.case_name}: {len(p.t_s)} points over {(p.t_s[-1] - p.t_s[0]) / 3600:.1f} h>"

    def _repr_html_(self) -> str:
        return f"<pre>{html.escape(self.summary())}</pre>"


def _instruments(instruments) -> tuple:
    return labelled("instruments", checks.instruments, instruments)


def _method(method):
    """A key of METHODS or a method value (MultipleShooting(...), Quasilinearization(...))."""
    if isinstance(method, (str, *(type(m) for m in METHODS.values()))):
        return method
    raise GGFitError(f"method: expected one of {', '.join(METHODS)} or a method value such as MultipleShooting(), "
                     f"got {checks.shown(method)}")


def _prior(prior) -> Prior:
    """A Prior, or its text as `ggfit fit --prior` takes it (display units)."""
    if isinstance(prior, Prior):
        return prior
    if not isinstance(prior, str):
        raise GGFitError(f"prior: expected a text like 'd_1=0:0.5' or a Prior, got {checks.shown(prior)}")
    return parse_prior(prior)


def _options(unknowns, method: str, initial_state: str, consider: bool, starts: int = 0, prior="") -> FitOptions:
    selection = labelled("unknowns", checks.unknowns, unknowns)
    method = _method(method)
    starts = 0 if not starts else labelled("starts", checks.positive_int, starts)
    prior = _prior(prior)
    labelled("prior", lambda given: checks.prior_fitted(given, selection), prior)  # as `ggfit fit --prior`
    return FitOptions(method=method, unknowns=selection, initial_state=initial_state, prior=prior,
                      consider=labelled("consider", checks.flag, consider), starts=starts)


def _existing(path, what: str) -> None:
    """Refuse a path that names no readable file, in one line (as the command line does)."""
    if not Path(path).is_file():
        raise GGFitError(f"{what} {str(path)!r}: {'not a file' if Path(path).exists() else 'no such file'}")


def _names_record(given) -> bool:
    """Whether fit's first argument is a record file: a path (text or Path) ending in .csv in any letter case, or
    an existing file that is not a case (a preset's name or a .toml file)."""
    if not isinstance(given, (str, os.PathLike)) or (isinstance(given, str) and given.upper() in CASES):
        return False
    suffix = Path(given).suffix.lower()
    return suffix == ".csv" or (suffix != ".toml" and Path(given).is_file())


def _record_case(record, case):
    """The case of a record: case as given, else the one its header names (a preset; a case of a TOML file must
    be given)."""
    name = case or record.metadata.get("case")
    if name is None:
        raise GGFitError("the record's header names no case: give case=")
    if isinstance(name, Case):
        return name
    if case is None and str(name).upper() not in CASES:
        raise GGFitError(f"the record's header names case {name!r}, not a preset: give case= (its case TOML file)")
    return labelled("case", config.resolve_case, name)


def observe(case="I", instruments=PAPER_INSTRUMENTS, seed: int = 1, count: int = MAX_OBSERVATIONS,
            epoch: str | None = None, satellite=ACTUAL, truth_field: str = "case",
            variance: str = "b4") -> ObservationRecord:
    """The observation record of the simulated truth (Table 1 actual), as `ggfit observe` writes it. epoch: ISO
    8601 UTC date of t = 0 (default a dated case's own); satellite: a Satellite, a Table 1 preset's name or a TOML
    file; truth_field: 'case' (the field a fit of the record flies), 'dipole' or 'igrf', as --truth-field; variance:
    the variance written for each reading, "b4" (eq. B4) or "exact", as --variance."""
    seed, count = labelled("seed", checks.seed, seed), labelled("count", checks.observed_count, count)
    when = None if epoch is None else labelled("epoch", checks.epoch, epoch)
    satellite = labelled("satellite", checks.satellite, satellite)
    geometry = case if isinstance(case, Case) else config.resolve_case(case)
    geometry, when, physics, _ = observation_case(geometry, when, truth_field)
    return observed_record(satellite, geometry, _instruments(instruments), seed, count, variance, physics=physics,
                           epoch=when)[0]


def fit(record_or_case=None, case=None, instruments=None, unknowns="alpha,d,m", edit_sigma=DEFAULT_EDIT_SIGMA,
        method: str = "multiple-shooting", initial_state: str = "steady", seed: int = 1,
        count: int = MAX_OBSERVATIONS, consider: bool = True, limits: RecordLimits = RecordLimits(),
        starts: int = 0, satellite="assumed", truth="actual", variance: str = "b4", prior="") -> TwinFit:
    """Fit a record (an ObservationRecord, or a path, text or Path, ending .csv or naming a file not .toml) or a
    simulated case (a Case, its name or TOML file, observed with seed and count; default case, else I), checked as
    `ggfit fit` checks them. case: the record's geometry (default its header's); instruments: the readings to fit
    (default the record's own; sun when simulated); edit_sigma: sigma editing k, None for none; consider: also the
    consider covariance; limits: the sizes a record may have (record_checks.py); starts: seeded starts (0: only when
    the fit is weak); satellite: the fitting satellite (a Satellite, a Table 1 preset's name or a TOML file); truth,
    variance: a simulated case's truth satellite and variance column ("b4", eq. B4, or "exact"); prior: Gaussian
    priors as `ggfit fit --prior` takes them ('dI11=0:100,dI33=0:100', display units) or a Prior."""
    edit_sigma = labelled("edit_sigma", checks.edit_sigma, edit_sigma)
    seed, count = labelled("seed", checks.seed, seed), labelled("count", checks.count, count)
    if not isinstance(limits, RecordLimits):
        raise GGFitError(f"limits: expected a RecordLimits, got {checks.shown(limits)}")
    options = _options(unknowns, method, initial_state, consider, starts, prior)
    labelled("satellite", checks.satellite, satellite)  # refused before a record is read; named as given
    if isinstance(record_or_case, (str, os.PathLike)) and Path(record_or_case).suffix.lower() == ".json":
        raise GGFitError(f"{str(record_or_case)!r} is a fit JSON, which ggfit.predict takes; ggfit.fit takes a record "
                         "(CSV) or a case")
    if _names_record(record_or_case):
        _existing(record_or_case, "record")
        (record,), sources = read_records([record_or_case], limits)
        names = [str(record_or_case)]
    elif isinstance(record_or_case, ObservationRecord):
        record, sources, names = record_or_case, None, ["the record"]
    else:
        if record_or_case is None:
            record_or_case, case = "I" if case is None else case, None
        if case is not None:
            raise GGFitError(f"case= is a record's geometry; a simulated case is the first argument alone: "
                             f"ggfit.fit({checks.shown(case)}) or ggfit.fit({checks.shown(record_or_case)})")
        geometry = record_or_case if isinstance(record_or_case, Case) else config.resolve_case(record_or_case)
        chosen = ("sun",) if instruments is None else _instruments(instruments)
        return twin_fit([geometry], chosen, options, count, seed, variance, edit_sigma=edit_sigma, limits=limits,
                        satellite=satellite, truth=truth)
    geometry = _record_case(record, case)
    chosen = None if instruments is None else _instruments(instruments)
    return record_fit([record], [geometry], chosen, options, edit_sigma, sources=sources, names=names, limits=limits,
                      satellite=satellite)


def predict(fitted, case=None, hours: float = 24.0, mode: str = "steady", bands: bool | str = True,
            points_per_orbit: int = 40) -> Predicted:
    """Propagate a fit (a TwinFit or a fit JSON path) over hours in case (default the fit's own, at its
    record's epoch; a case given is moved to that epoch too); bands: True (the default, as `ggfit predict`'s:
    consider when the fit has a consider analysis, else noise, as the report says), "consider", "noise" or False.
    Compared with the truth (the twin's, or the fit JSON's truth satellite) only when the fit simulated its record
    (a case fitted, not a record given); a fit of a record given, even one `observe` wrote, has none."""
    hours = labelled("hours", checks.hours, hours)
    points_per_orbit = labelled("points_per_orbit", checks.points_per_orbit, points_per_orbit)
    if not isinstance(fitted, (TwinFit, str, os.PathLike)):
        raise GGFitError(f"fitted: expected a TwinFit (from ggfit.fit) or a fit JSON path, got {type(fitted).__name__}")
    if isinstance(fitted, TwinFit):  # the twin's own truth, as its fit JSON names it for `ggfit predict`
        satellite, simulated = FittedSatellite.from_result(fitted.result).check_solved(), fitted.truths is not None
        satellite = replace(satellite, satellite_label=fitted.satellite_label)
        truth = (fitted.truth_label or "actual") if simulated else None
        truth_satellite = (fitted.truth_satellite or ACTUAL) if simulated else None
    else:
        _existing(fitted, "fit JSON")
        satellite, truth = load_fit(fitted), fit_truth(fitted)
        truth_satellite = None if truth is None else config.resolve_satellite(truth)
    geometry, epoch = prediction_case(fitted, case)
    t = prediction_times(geometry, satellite, mode, hours, points_per_orbit)
    return Predicted(propagate_fitted(satellite, geometry, t, mode, bands=bands, truth_satellite=truth_satellite,
                                    truth_label=truth, epoch=epoch))


__all__ = ["Predicted", "TwinFit", "fit", "observe", "predict"]
