"""What `ggfit simulate`, `observe`, `fit`, `predict` and `observability` compute once their options are parsed,
beside the twin experiment (twin.py), shared with the API (api.py)."""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from pathlib import Path

from ggfit.estimation.fit import FitOptions, method_named
from ggfit.experiment.fit_file import fit_case, fit_epoch, satellite_label
from ggfit.experiment.twin import TwinFit
from ggfit.io import config
from ggfit.io.dates import case_at_epoch, epoch_metadata
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model.cases import Case
from ggfit.model.unknowns import parse_prior, parse_unknowns
from ggfit.simulation.observe import simulate_record
from ggfit.simulation.simulate import (
    SETTLE_ORBITS,
    Trajectory,
    case_label,
    orbit_grid,
    simulate,
    trajectory_csv,
    truth_physics,
)
from ggfit.support.errors import GGFitError


@dataclass(frozen=True)
class Simulation:
    """The truth of `ggfit simulate`: its trajectory, the CSV text and the figure of it."""

    trajectory: Trajectory
    csv_text: str
    figure: object
    satellite_label: str


def simulation(satellite, case, satellite_name: str, orbits: float, points_per_orbit: int) -> Simulation:
    """The truth over orbits from t = 0 (after SETTLE_ORBITS settle orbits), points_per_orbit samples an orbit."""
    from ggfit.experiment.plots import trajectory_figure

    trajectory = simulate(satellite, case, orbit_grid(case, orbits, points_per_orbit))
    label = satellite_label(satellite_name)
    text = trajectory_csv(trajectory, case_label(case), label, SETTLE_ORBITS)
    title = f"case {case.name}, satellite {label}: truth after {SETTLE_ORBITS} settle orbits"
    return Simulation(trajectory, text, trajectory_figure(trajectory, case, title), label)


TRUTH_FIELDS = ("case", "dipole", "igrf")  # the truth's geomagnetic field, as observation_case says


def observation_case(case: Case, epoch, truth_field: str = "case", physics=None) -> tuple:
    """(case, epoch, physics, note) of an observed record: the case at the epoch (a dated case's own epoch_utc when
    none is given, which the note says) and the truth's physics (None: simulate's default) with its field.

    truth_field 'case': the field the fit of the record flies (a dated record's full IGRF tabulated along the orbit,
    else the paper's 1970 dipole); 'dipole': the case's dipole alone; 'igrf': the full IGRF to degree 13 at the
    epoch, evaluated at every step.
    """
    if truth_field not in TRUTH_FIELDS:
        raise GGFitError(f"truth field must be one of {', '.join(TRUTH_FIELDS)}, got {truth_field!r}")
    note = None
    if epoch is None and case.epoch_utc is not None:
        epoch = parse_epoch_utc(case.epoch_utc)
        note = f"the record's epoch is the case's epoch_utc {case.epoch_utc}"
    case = case_at_epoch(case, epoch)
    if truth_field == "case":
        return case, epoch, physics, note
    if truth_field == "dipole":
        return replace(case, field=replace(case.field, coefficients=())), epoch, physics, note
    if epoch is None:
        raise GGFitError("--truth-field igrf needs --epoch (the IGRF is a field of a date)")
    from ggfit.io.geomagnetic import igrf_coefficients

    physics = replace(truth_physics() if physics is None else physics, field_coefficients=igrf_coefficients(epoch))
    return case, epoch, physics, note


def observed_record(satellite, case, instruments, seed: int, count: int, variance: str = "b4", physics=None,
                    epoch=None) -> tuple:
    """(record, truth): the truth observed in case (already at the epoch), the epoch's date in the record's header."""
    record, truth = simulate_record(satellite, case, instruments, seed, count, variance=variance, physics=physics)
    if epoch is not None:
        record = replace(record, metadata={**record.metadata, **epoch_metadata(epoch)})
    return record, truth


def fit_options(method: str, unknowns: str, initial_state: str, prior: str = "", hessian: str = "gauss-newton",
                max_iter: int | None = None, consider: bool = True, starts: int = 0) -> FitOptions:
    """The FitOptions of `ggfit fit`: unknowns and prior parsed; max_iter bounds IPOPT or the quasilinearization;
    starts: seeded starts (0: only when the fit is weak)."""
    settings = {} if max_iter is None else {"max_iter": max_iter}
    if method == "multiple-shooting":
        settings["hessian"] = hessian  # IPOPT's: the quasilinearization has none
    return FitOptions(method=method_named(method, **settings), unknowns=parse_unknowns(unknowns),
                      initial_state=initial_state, prior=parse_prior(prior), consider=consider, starts=starts)


def fit_cases(path) -> list:
    """The names of the cases a fit JSON's records were fitted in (its provenance), or [] if it names none."""
    data = json.loads(Path(path).read_text(encoding="utf-8"))
    cases = (data.get("provenance") or {}).get("cases") if isinstance(data, dict) else None
    return [str(c) for c in cases] if isinstance(cases, list) else []


def prediction_case(fitted, case=None) -> tuple:
    """(case, epoch) of a prediction of a fit (a TwinFit or a fit JSON path): the fit's own case and its
    record's epoch by default; a case given (a Case, a preset's name or a TOML file) is moved to that epoch."""
    if isinstance(fitted, TwinFit):
        epoch, own = fitted.epoch, [c.name for c in fitted.cases]
    else:
        epoch, own = fit_epoch(fitted), fit_cases(fitted)
    if case is None:
        if not own:
            raise GGFitError(f"{fitted} names no case it was fitted in: give the case to predict (--case)")
        if len(own) > 1:
            raise GGFitError(f"{fitted} is a joint fit of cases {', '.join(own)}: give the case to predict (--case)")
        if isinstance(fitted, TwinFit):
            return fitted.cases[0], epoch
        case = fit_case(fitted)
        if case is not None:
            return case_at_epoch(case, epoch), epoch
        try:
            case = config.resolve_case(own[0])
        except GGFitError:
            raise GGFitError(f"{fitted}: its case {own[0]!r} is not a preset; give the case to predict (--case)") from None
    geometry = case if isinstance(case, Case) else config.resolve_case(case)
    return case_at_epoch(geometry, epoch), epoch


def observability(case, instruments, unknowns, initial_state: str, count: int, seed: int, gammas=None,
                  satellite=None, truth="actual"):
    """The observability report of a record simulated from truth in case, or with gammas (deg) its sweep of the
    sunline angle."""
    from ggfit.experiment.observability import gamma_sweep, observability_report

    if gammas is not None:
        return gamma_sweep(gammas, unknowns, instruments, base=case, count=count, seed=seed,
                           initial_state=initial_state, satellite=satellite, truth=truth)
    return observability_report(case, instruments, unknowns, initial_state, count, seed, satellite=satellite,
                                truth=truth)


__all__ = ["Simulation", "fit_cases", "fit_options", "observability", "observed_record", "prediction_case",
           "satellite_label", "simulation"]
