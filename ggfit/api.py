"""The notebook face: `ggfit.fit`, `ggfit.observe` and `ggfit.predict`, the pipeline the command line
runs, returning result objects whose `summary()` (and notebook HTML) reads like the CLI report.
"""

from __future__ import annotations

import html
from dataclasses import dataclass
from pathlib import Path

from ggfit.estimation.editing import DEFAULT_EDIT_SIGMA, fit_with_editing
from ggfit.estimation.fit import FitOptions, FitResult
from ggfit.experiment.pipeline import observed_record
from ggfit.experiment.predict import FittedSatellite, Prediction, load_fit, prediction_times
from ggfit.experiment.predict import predict as predict_fitted
from ggfit.experiment.twin import fit_observations, twin_fit
from ggfit.io import config
from ggfit.io.dates import case_at_epoch, record_epoch
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.io.record import ObservationRecord, read_record
from ggfit.model.cases import Case
from ggfit.model.constants import MAX_OBSERVATIONS
from ggfit.model.instruments import INSTRUMENTS, parse_instruments
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import parse_unknowns
from ggfit.support.errors import GGFitError


def _pre(text: str) -> str:
    return f"<pre>{html.escape(text)}</pre>"


@dataclass(frozen=True)
class Fit:
    """A fit and what it was made from: the result record, the case (at the record's epoch), the
    record, and the truth at the data nodes when the record was simulated (else None)."""

    result: FitResult
    case: Case
    record: ObservationRecord
    truth: object = None

    @property
    def residuals(self):
        """The ResidualTable of the record (residuals.py)."""
        return self.result.extra["residual_tables"][0]

    def summary(self) -> str:
        from ggfit.experiment.report import fit_report

        return fit_report(self.result)

    def __repr__(self) -> str:
        r = self.result
        return f"<ggfit.Fit case {self.case.name}: {r.status}, reduced chi-square {r.reduced_chi2:.3f}>"

    def _repr_html_(self) -> str:
        return _pre(self.summary())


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
        return _pre(self.summary())


def _instruments(instruments) -> tuple:
    if instruments is None:
        return ("sun",)
    return parse_instruments(instruments) if isinstance(instruments, str) else tuple(instruments)


def _options(unknowns, method: str, initial_state: str, consider: bool, starts: int = 0) -> FitOptions:
    selection = parse_unknowns(unknowns) if isinstance(unknowns, str) else tuple(unknowns)
    return FitOptions(method=method, unknowns=selection, initial_state=initial_state, consider=consider,
                      starts=starts)


def observe(case="I", instruments=tuple(INSTRUMENTS), seed: int = 1, count: int = MAX_OBSERVATIONS,
            epoch: str | None = None, satellite=ACTUAL) -> ObservationRecord:
    """The observation record of the simulated truth (Table 1 actual), as `ggfit observe` writes it;
    epoch: ISO 8601 UTC date of t = 0 (the sun and Greenwich angle from the date)."""
    when = parse_epoch_utc(epoch) if epoch else None
    geometry = case_at_epoch(case if isinstance(case, Case) else config.resolve_case(case), when)
    return observed_record(satellite, geometry, _instruments(instruments), seed, count, epoch=when)[0]


def fit(record_or_case="I", case=None, instruments=None, unknowns="alpha,d,m", edit_sigma=DEFAULT_EDIT_SIGMA,
        method: str = "multiple-shooting", initial_state: str = "steady", seed: int = 1,
        count: int = MAX_OBSERVATIONS, consider: bool = True, starts: int = 0) -> Fit:
    """Fit a record (an ObservationRecord or a CSV path) or a simulated case (a Case or its name, observed
    with seed and count). case: the record's geometry (default the case its header names);
    edit_sigma: sigma editing k, None for none; consider: also the consider covariance (consider.py); starts:
    seeded starts over the plausible values (multistart.py; 0: only when the fit is weak)."""
    options = _options(unknowns, method, initial_state, consider, starts)
    if isinstance(record_or_case, Path) or (isinstance(record_or_case, str) and record_or_case.endswith(".csv")):
        record_or_case = read_record(record_or_case)
    if isinstance(record_or_case, ObservationRecord):
        record = record_or_case
        name = case or record.metadata.get("case")
        if name is None:
            raise GGFitError("the record's header names no case: give case=")
        geometry = case_at_epoch(name if isinstance(name, Case) else config.resolve_case(name), record_epoch(record))
        chosen = _instruments(instruments) if instruments else record.instruments or _instruments(None)
        result = fit_with_editing(fit_observations([geometry], [record], chosen, options), edit_sigma)
        return Fit(result, geometry, record)
    geometry = record_or_case if isinstance(record_or_case, Case) else config.resolve_case(record_or_case)
    twin = twin_fit([geometry], _instruments(instruments), options, count, seed, edit_sigma=edit_sigma)
    return Fit(twin.result, geometry, twin.observations[0], twin.truths[0])


def predict(fitted, case=None, hours: float = 24.0, mode: str = "steady", bands: bool | str = True,
            points_per_orbit: int = 40) -> Predicted:
    """Propagate a Fit (or a fit JSON path) over hours in case (default the fit's own geometry); bands: True
    (consider when the fit has it, else noise), "consider", "noise" or False."""
    if isinstance(fitted, Fit):
        satellite, geometry = FittedSatellite.from_result(fitted.result), fitted.case
    else:
        satellite, geometry = load_fit(fitted), None
    if case is not None:
        geometry = case if isinstance(case, Case) else config.resolve_case(case)
    if geometry is None:
        raise GGFitError("predict a fit JSON in a given case: case=")
    t = prediction_times(geometry, satellite, mode, hours, points_per_orbit)
    return Predicted(predict_fitted(satellite, geometry, t, mode, bands=bands))


__all__ = ["Fit", "Predicted", "fit", "observe", "predict"]
