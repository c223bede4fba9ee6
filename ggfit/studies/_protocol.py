"""The prediction protocol of TN D-5592 figures 7-9, shared by fig7_prediction, fig8_9_joint_fit and rigid_body_premise.

Figure 7: fit one geometry, predict another for 24 h (II with the six (alpha, m) -> I, I with the
nine -> II). Figures 8-9: fit 50 observations of II and 50 of I jointly (record k of seed s has
seed s + k), predict the midway geometries III and IV. Each run is for one seed, or noise-free
(the truth's exact readings, the model-error floor), and for a truth whose thermal bending moves
its booms' mass or not; the fitting model is always the rigid one. `RUNS` keeps each run for the process.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ggfit import campaign
from ggfit.estimation.fit import FitOptions, FitResult, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.experiment.predict import FittedSatellite, Prediction, propagate_fitted
from ggfit.experiment.twin import attitude_error, record_error_deg
from ggfit.model.cases import CASES, Case
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import parse_unknowns
from ggfit.simulation.simulate import simulate, truth_physics
from ggfit.studies._common import ANGLES, noise_free_values, observed, seed_rows, simulated_fit
from ggfit.support.model_cache import Memo

# (fit case, unknowns, predicted case), as the paper did
FIG7_PAIRS = (("II", "alpha,m", "I"), ("I", "alpha,d,m", "II"))
JOINT_RECORDS = ("II", "I")  # figure 8: Omega = 60 then Omega = 0; record k of seed s has seed s + k
MIDWAY = ("III", "IV")  # figure 9 (a) equinox and (b) solstice
SEEDS = tuple(range(1, 9))  # the spread over records
NOISE_FREE = 0  # the "seed" of a run fitted to the truth's exact readings
INSTRUMENTS = ("sun",)
RUNS = Memo(224)  # this process's fits and runs, by function and arguments


def study_times(case: Case, hours: float) -> np.ndarray:
    """30 samples an orbit over `hours` from t = 0 (s)."""
    return np.linspace(0.0, hours * 3600.0, int(hours * 3600.0 / case.orbit.period_s * 30) + 1)


def predict_against_truth(fitted: FittedSatellite, case_name: str, hours: float, bending_moves_mass: bool,
                          bands: bool) -> Prediction:
    """The steady prediction of `hours` in the case against the truth of that physics; bands: the noise's or none."""
    case = CASES[case_name]
    return propagate_fitted(fitted, case, study_times(case, hours), bands=bands and "noise",
                            truth_physics=truth_physics(bending_moves_mass))


def single_fit(case_name: str, unknowns: str, seed: int, count: int, bending_moves_mass: bool = False) -> FitResult:
    """One geometry's fit (sun sensors), attitude error attached; seed NOISE_FREE: the exact readings of seed 1's
    record."""
    return RUNS.call(_single_fit, case_name, unknowns, seed, count, bending_moves_mass)


def _single_fit(case_name, unknowns, seed, count, bending_moves_mass) -> FitResult:
    case, physics = CASES[case_name], truth_physics(bending_moves_mass)
    record_seed = 1 if seed == NOISE_FREE else seed
    values = noise_free_values(case, INSTRUMENTS, count, record_seed, physics) if seed == NOISE_FREE else None
    options = FitOptions(unknowns=parse_unknowns(unknowns))
    return simulated_fit(case, INSTRUMENTS, options, count, record_seed, values, physics, check=seed == SEEDS[0]).result


@dataclass(frozen=True)
class Fig7Run:
    fit: FitResult
    prediction: Prediction


def fig7_run(pair: int, seed: int, count: int, hours: float, bending_moves_mass: bool = False,
             bands: bool = False) -> Fig7Run:
    """Figure 7: FIG7_PAIRS[pair] fitted from one record (or noise-free) and predicted `hours` into the other
    geometry."""
    return RUNS.call(_fig7_run, pair, seed, count, hours, bending_moves_mass, bands)


def _fig7_run(pair, seed, count, hours, bending_moves_mass, bands) -> Fig7Run:
    fit_case, unknowns, target = FIG7_PAIRS[pair]
    fit = single_fit(fit_case, unknowns, seed, count, bending_moves_mass)
    return Fig7Run(fit, predict_against_truth(FittedSatellite.from_result(fit), target, hours, bending_moves_mass,
                                              bands))


def seed_prediction(pair: int, seed: int, count: int, hours: float, seeds=SEEDS) -> Prediction:
    """Figure 7's prediction from `ggfit campaign`'s fit of one seed of FIG7_PAIRS[pair] (the group of `seeds`; the
    rigid truth, no bands): the seed spreads beside seed 1's banded run."""
    fit_case, unknowns, target = FIG7_PAIRS[pair]
    return predict_against_truth(row_satellite(seed_rows(fit_case, unknowns, seeds, count)[seed], unknowns), target,
                                 hours, False, bands=False)


def row_satellite(row: dict, unknowns: str) -> FittedSatellite:
    """A campaign row's estimate as a fitted satellite without a covariance (predictions without bands)."""
    estimate, _ = campaign.row_estimate(row)
    selection = parse_unknowns(unknowns)
    return FittedSatellite(estimate, selection, np.full((len(selection),) * 2, math.nan))


def row_errors(row: dict, prefix: str = "") -> dict:
    """A campaign row's attitude errors as `twin.attitude_error` gives them; prefix "record2_" for a joint fit's
    second record."""
    return {stat: {n: float(row[f"{prefix}{stat}_{n}_deg"]) for n in ANGLES} for stat in ("rms", "max")}


@dataclass(frozen=True)
class JointRun:
    joint: FitResult  # the joint fit, attitude errors attached to its records
    errors_deg: tuple  # (N, 3) fitted minus true roll, pitch, yaw at each record's data nodes
    predictions: dict  # midway case -> Prediction


def joint_run(seed: int, count_each: int, hours: float, bending_moves_mass: bool = False,
              bands: bool = False) -> JointRun:
    """Figures 8-9 for records of seeds seed, seed + 1 (or noise-free: the exact readings of seeds 1, 2)."""
    return RUNS.call(_joint_run, seed, count_each, hours, bending_moves_mass, bands)


def _joint_run(seed, count_each, hours, bending_moves_mass, bands) -> JointRun:
    physics = truth_physics(bending_moves_mass)
    first = 1 if seed == NOISE_FREE else seed
    models, readings_all, data = [], [], []
    for k, name in enumerate(JOINT_RECORDS):
        case = CASES[name]
        record, _ = observed(case, INSTRUMENTS, first + k, count_each, physics)
        readings = readings_from_record(record, INSTRUMENTS)
        models.append(fitting_model(case))
        readings_all.append(readings)
        values, sigmas = readings.stacked()
        if seed == NOISE_FREE:
            values = noise_free_values(case, INSTRUMENTS, count_each, first + k, physics)
        data.append((values, sigmas))
    result = Fitter(models, readings_all).run(data, check=seed == SEEDS[0])
    truths = [simulate(ACTUAL, CASES[name], part.t_s[part.data_start:], physics=physics).x
              for part, name in zip(result.records, JOINT_RECORDS)]
    joint = result.with_attitude_errors([attitude_error(r, t) for r, t in zip(result.records, truths)])
    k = len(joint.selection)
    fitted = FittedSatellite(joint.params, joint.selection, joint.covariance[:k, :k])
    predictions = {t: predict_against_truth(fitted, t, hours, bending_moves_mass, bands) for t in MIDWAY}
    return JointRun(joint, tuple(record_error_deg(r, t) for r, t in zip(joint.records, truths)), predictions)


def joint_singles(seed: int, count_each: int) -> tuple:
    """Each joint record's geometry fitted alone with 2 * count_each observations, same seed (figure 8's comparison)."""
    return tuple(single_fit(name, "alpha,d,m", seed if seed == NOISE_FREE else seed + k, 2 * count_each)
                 for k, name in enumerate(JOINT_RECORDS))


def seed_joint(seed: int, count_each: int, hours: float, with_singles: bool, seeds=SEEDS) -> tuple:
    """Figures 8-9 from `ggfit campaign`'s fits of one seed (the groups of `seeds`; rigid truth, no bands):
    (each joint record's errors, each record alone with 2 * count_each observations or None, predictions)."""
    unknowns = "alpha,d,m"
    row = seed_rows("+".join(JOINT_RECORDS), unknowns, seeds, count_each)[seed]
    records = [row_errors(row, f"record{k}_") for k in range(1, len(JOINT_RECORDS) + 1)]
    singles = None
    if with_singles:
        singles = [row_errors(seed_rows(name, unknowns, [s + k for s in seeds], 2 * count_each)[seed + k])
                   for k, name in enumerate(JOINT_RECORDS)]
    fitted = row_satellite(row, unknowns)
    return records, singles, {t: predict_against_truth(fitted, t, hours, False, bands=False) for t in MIDWAY}


def median_seed(values) -> float:
    """The median over seeds (the mean of the middle two for an even count)."""
    return float(np.median(values))


def spread_text(values, digits: int = 3) -> str:
    """'median (min-max)' of values over seeds."""
    v = np.asarray(values, dtype=float)
    return f"{np.median(v):.{digits}f} ({v.min():.{digits}f}-{v.max():.{digits}f})"
