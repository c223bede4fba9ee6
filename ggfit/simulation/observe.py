"""The observation schedule and simulated records (TN D-5592, "Simulation").

One observation every 0.3 rad of orbital arc from t = 0, at most 100; the truth is simulated
(Table 1 actual by default), the instruments read it with the paper's errors.
"""

from __future__ import annotations

import numpy as np

from ggfit.io.record import ObservationRecord
from ggfit.model import instruments as inst
from ggfit.model.cases import Case
from ggfit.model.constants import MAX_OBSERVATIONS, OBSERVATION_ARC_RAD
from ggfit.model.dynamics import shared_model
from ggfit.model.environment import is_sunlit
from ggfit.model.satellite import Satellite
from ggfit.simulation.simulate import TRUTHS, Trajectory, simulate, truth_physics
from ggfit.support.errors import GGFitError


def schedule(case: Case, count: int = MAX_OBSERVATIONS, start_s: float = 0.0) -> np.ndarray:
    """Observation times (s): one every 0.3 rad of arc."""
    if not 1 <= count:
        raise GGFitError(f"number of observations must be at least 1, got {count}")
    return start_s + np.arange(count) * OBSERVATION_ARC_RAD / case.orbit.mean_motion_rad_s


VARIANCES = {"b4": inst.boundary_error_variance, "exact": inst.uniform_normal_variance}


def sun_in_body(satellite: Satellite, case: Case, truth: Trajectory) -> np.ndarray:
    """(N, 3) unit sun vectors in the body frame along a truth trajectory, kept with the truth (`TRUTHS`)."""

    def compute():
        model = shared_model(satellite, case, truth_physics())
        return np.array([np.array(model.sun_body(t, x)).ravel() for t, x in zip(truth.t_s, truth.x)])

    key = TRUTHS.key("sun_in_body", satellite, case, truth_physics(), truth.t_s, truth.x, code=(__file__,))
    return TRUTHS.states(key, len(truth.t_s), compute, columns=3)


def field_in_body(satellite: Satellite, case: Case, truth: Trajectory, physics=None) -> np.ndarray:
    """(N, 3) geomagnetic field (T) in the body frame along a truth trajectory (the magnetometer's reading);
    physics: the truth's (its field), default truth_physics()."""
    model = shared_model(satellite, case, truth_physics() if physics is None else physics)
    return np.array(model.field_body.map(len(truth.t_s))(truth.t_s[None, :], truth.x.T)).T


def read_instruments(satellite: Satellite, case: Case, truth: Trajectory, instruments, seed: int,
                     case_label: str | None = None, variance: str = "b4", sun_b=None, physics=None,
                     biases=None) -> ObservationRecord:
    """The record the instruments give on a truth trajectory.

    variance: "b4", the paper's eq. (B4), or "exact", p^2/12 + sigma^2 (VARIANCES); sun_b: `sun_in_body` of this
    truth if known; physics: the truth's, whose field the magnetometer reads (default truth_physics());
    biases: constant reading biases (perturbed.reading_biases; None: none, as in the paper).
    """
    if variance not in VARIANCES:
        raise GGFitError(f"variance must be one of {', '.join(VARIANCES)}, not {variance!r}")
    sun_b = sun_in_body(satellite, case, truth) if sun_b is None else sun_b
    rng = np.random.default_rng(seed)
    rows = inst.simulate_readings(
        truth.t_s, sun_b, is_sunlit(case, truth.t_s), truth.x[:, 0], truth.x[:, 1], truth.x[:, 6], tuple(instruments),
        rng, count_variance=VARIANCES[variance],
        field_b=field_in_body(satellite, case, truth, physics) if inst.MAGNETOMETER in instruments else None,
        biases=biases)
    if len(rows) == 0:
        raise GGFitError("the instruments gave no readings (all in shadow or out of view)")
    metadata = {"case": case_label or case.name, "instruments": ",".join(instruments), "seed": str(seed),
                "variance": variance, "sun_orbit_angle_deg": f"{case.sun_orbit_angle_deg():.3f}"}
    return ObservationRecord.from_readings(rows, metadata)


def simulate_record(satellite: Satellite, case: Case, instruments, seed: int, count: int = MAX_OBSERVATIONS,
                    params=None, variance: str = "b4", physics=None, biases=None):
    """Simulate the truth on the schedule and read it: (record, truth); physics and biases as `read_instruments`."""
    times = schedule(case, count)
    truth = simulate(satellite, case, times, params=params, physics=physics)
    return read_instruments(satellite, case, truth, instruments, seed, variance=variance, physics=physics,
                            biases=biases), truth


def record_summary(record: ObservationRecord, truth: Trajectory, instruments) -> str:
    """Readings per instrument; for the sun sensors, how many were lost to shadow or out of view, and their
    median standard deviation."""
    lines = [f"{name:<8} {int(np.sum(record.instrument == name)):>4} readings" for name in instruments]
    if inst.SUN in instruments:
        sun = record.instrument == inst.SUN
        lost = int(np.sum(truth.sunlit < 0.5))
        lines.append(f"sun readings lost to shadow: {lost}; sun outside every field of view: "
                     f"{len(truth.t_s) - lost - int(np.sum(sun))}")
        sd = np.sqrt(np.r_[record.variance_1_deg2[sun], record.variance_2_deg2[sun]])
        if sd.size:
            lines.append(f"median standard deviation of a sun sensor angle: {np.median(sd):.4f} deg")
    return "\n".join(lines)

