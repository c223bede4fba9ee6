"""How long an estimate holds: a fit's prediction over days to a year as the sun-orbit geometry changes.

The paper's conclusion: prediction "deteriorates as orbital regression changes the plane of the orbit"; a remedy
is to "determine the time period for which an estimate of the unknown parameters yields satisfactory accuracy".
The fitted satellite is propagated without a break from its steady start while the sun moves and the node of a
non-polar circular orbit regresses by J2 (`moving_case`), so gamma drifts; the horizon is the first time the
pointing error, or its 2-sigma band, passes the threshold. Prediction and sensitivity run by RK4 on the variational
equations, one sweep a day; the truth by the same 60-s RK4 from its own settled start (CVODES would cost 30x more).
"""

from __future__ import annotations

import csv
import io
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from ggfit.estimation.fit import ANGLES
from ggfit.experiment.bands import carried_params, fitting_model_of, sigma_from_sensitivity
from ggfit.experiment.predict import NO_CONSIDER
from ggfit.experiment.twin import angle_error_deg
from ggfit.model import constants as c
from ggfit.model.cases import Case, orbit_normal_i, sun_direction_i
from ggfit.model.dynamics import shared_model
from ggfit.model.equilibrium import equilibrium_state, params_equilibrium
from ggfit.model.ground import ground_distance_km, pointing_sigma_deg
from ggfit.simulation.integrators import fixed_step_propagate
from ggfit.simulation.simulate import SETTLE_ORBITS, truth_physics
from ggfit.simulation.variational import propagate_sensitivity, start_jacobian
from ggfit.support.errors import GGFitError
from ggfit.support.progress import Progress

DAY_S = 86400.0
MEAN_SUN_RATE_DEG_PER_DAY = 360.0 / 365.2422  # the mean sun along the ecliptic (tropical year)
MAX_DAYS = 400.0
POLAR_RATE_DEG_PER_DAY = 1e-9  # a node rate below it (cos 90 deg = 6e-17) is the polar orbit's fixed plane
DEFAULT_THRESHOLD_DEG = 0.1  # the paper's 3 km on the ground from 1400 km is 0.12 deg
REPORTED_THRESHOLDS_DEG = (0.1, 0.15, 0.2, 0.3, 0.5)  # the JSON's horizon at each, beside the chosen threshold


def node_rate_deg_per_day(orbit) -> float:
    """J2's regression of the node of a circular orbit, -1.5 n J2 (R/a)^2 cos i (deg/day): 0 for a polar orbit."""
    rate = -1.5 * orbit.mean_motion_rad_s * c.J2_EARTH * (c.R_EARTH_M / orbit.radius_m) ** 2
    rate_deg_per_day = math.degrees(rate * math.cos(math.radians(orbit.inclination_deg))) * DAY_S
    return 0.0 if abs(rate_deg_per_day) < POLAR_RATE_DEG_PER_DAY else rate_deg_per_day


def moving_case(case: Case) -> Case:
    """The case over a long span: the sun moving along the ecliptic from t = 0 (a dated record's own rate, else the
    mean rate) and the node regressing by J2, on the closed-form circular orbit (a `j2` circular orbit becomes it:
    the same node rate; its in-plane drift, 1e-3 of n, is left out: it moves the phase, not the plane)."""
    if case.trajectory is not None or case.orbit.eccentricity != 0.0:
        raise GGFitError("the horizon takes circular orbits (the node regressing by J2 in closed form over months), "
                         "not an eccentric orbit, a TLE or an ephemeris")
    if case.orbit.node_rate_deg_per_day == 0.0:
        orbit = replace(case.orbit, j2=False, node_rate_deg_per_day=node_rate_deg_per_day(case.orbit))
        case = replace(case, orbit=orbit)
    if case.sun.longitude_rate_deg_per_day != 0.0:
        return case
    return replace(case, sun=replace(case.sun, longitude_rate_deg_per_day=MEAN_SUN_RATE_DEG_PER_DAY))


def gamma_deg(case: Case, t_s) -> np.ndarray:
    """The sun-orbit angle gamma (deg) at the times t_s of a moving sun and a turning node."""
    return np.array([math.degrees(math.acos(float(np.clip(sun_direction_i(case.sun, t) @ orbit_normal_i(case.orbit, t),
                                                          -1.0, 1.0))))
                     for t in np.atleast_1d(t_s)])


@dataclass(frozen=True)
class Horizon:
    """A horizon sweep: per day (index d covers d..d+1 days from t = 0) the largest errors and bands, deg."""

    case_name: str
    days: float
    threshold_deg: float
    bands: str  # consider, noise or none
    truth: str | None  # the truth satellite's label, None without a truth
    altitude_m: float
    gamma_deg: np.ndarray  # (D,) at the middle of each day
    max_pointing_deg: np.ndarray | None  # (D,) with a truth
    max_yaw_deg: np.ndarray | None
    max_pointing_2sigma_deg: np.ndarray | None  # (D,) with bands
    max_yaw_2sigma_deg: np.ndarray | None
    inside_2sigma: np.ndarray | None  # (D, 3) fraction of samples within 2-sigma, roll, pitch, yaw (truth and bands)
    horizon_days: float | None  # first time the pointing error passes the threshold; None: not within the span
    band_horizon_days: float | None  # the same for the 2-sigma pointing band
    samples: int
    cpu_s: float
    by_threshold: dict | None = None  # {threshold_deg: (horizon_days, band_horizon_days)} at REPORTED_THRESHOLDS_DEG
    node_rate_deg_per_day: float = 0.0  # the node's regression over the sweep
    inclination_deg: float = 90.0

    def motion_text(self) -> str:
        if self.node_rate_deg_per_day == 0.0:
            return "the sun moving"
        return f"the sun moving, the node {self.node_rate_deg_per_day:+.4f} deg/day"

    @property
    def day_count(self) -> int:
        return len(self.gamma_deg)

    def coverage(self) -> dict | None:
        """Fraction of all samples inside 2-sigma over the sweep, per angle (truth and bands)."""
        if self.inside_2sigma is None:
            return None
        return {n: float(np.mean(self.inside_2sigma[:, i])) for i, n in enumerate(ANGLES)}

    def columns(self) -> dict:
        out = {"day": np.arange(self.day_count), "gamma_deg": self.gamma_deg}
        for name, values in (("max_pointing_deg", self.max_pointing_deg), ("max_yaw_deg", self.max_yaw_deg),
                             ("max_pointing_2sigma_deg", self.max_pointing_2sigma_deg),
                             ("max_yaw_2sigma_deg", self.max_yaw_2sigma_deg)):
            if values is not None:
                out[name] = values
                if "pointing" in name:
                    out[name.replace("_deg", "_km")] = ground_distance_km(values, self.altitude_m)
        if self.inside_2sigma is not None:
            out.update({f"inside_2sigma_{n}": self.inside_2sigma[:, i] for i, n in enumerate(ANGLES)})
        return out

    def to_json(self) -> dict:
        return {
            "case": self.case_name, "days": self.days, "threshold_deg": self.threshold_deg,
            "threshold_km": ground_distance_km(self.threshold_deg, self.altitude_m),
            "altitude_km": self.altitude_m / 1000.0, "inclination_deg": self.inclination_deg,
            "node_rate_deg_per_day": self.node_rate_deg_per_day, "bands": self.bands, "truth": self.truth,
            "horizon_days": self.horizon_days, "band_horizon_days": self.band_horizon_days,
            "inside_2sigma": self.coverage(), "samples": self.samples, "cpu_s": self.cpu_s,
            "horizon_days_by_threshold_deg": {f"{k:g}": {"error": v[0], "band": v[1]}
                                              for k, v in (self.by_threshold or {}).items()},
            "per_day": {k: [float(v) for v in col] for k, col in self.columns().items()},
        }

    def csv_text(self) -> str:
        columns = self.columns()
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(columns)
        for row in zip(*columns.values()):
            writer.writerow([int(v) if isinstance(v, (np.integer, int)) else repr(float(v)) for v in row])
        return buffer.getvalue()

    def text(self) -> str:
        def held(value, what):
            if value is None:
                return f"{what} stays within {self.threshold_deg:g} deg over the {self.days:g} days"
            return f"{what} passes {self.threshold_deg:g} deg after {value:.2f} days"

        lines = [(f"horizon for case {self.case_name} over {self.days:g} days, {self.motion_text()}: gamma "
                  f"{self.gamma_deg[0]:.1f} -> {self.gamma_deg[-1]:.1f} deg; {self.samples} samples, "
                  f"{self.cpu_s:.1f} s CPU")]
        if self.max_pointing_deg is not None:
            lines.append(held(self.horizon_days, f"pointing error against {self.truth}"))
        if self.max_pointing_2sigma_deg is not None:
            lines.append(held(self.band_horizon_days, f"2-sigma pointing band ({self.bands})"))
        if self.by_threshold:
            def days_text(v):
                return "-" if v is None else f"{v:.2f}"

            for k, (err, band) in self.by_threshold.items():
                lines.append(f"  at {k:g} deg: error {days_text(err) if self.truth else 'n/a'} days, "
                             f"band {days_text(band) if self.bands != 'none' else 'n/a'} days")
        cover = self.coverage()
        if cover is not None:
            lines.append("fraction inside 2-sigma over the sweep: " + ", ".join(f"{n} {v:.3f}" for n, v in cover.items()))
        head = f"{'day':>5}{'gamma_deg':>11}"
        head += f"{'pointing_deg':>14}{'yaw_deg':>10}" if self.max_pointing_deg is not None else ""
        head += f"{'2sig_point':>12}{'2sig_yaw':>10}" if self.max_pointing_2sigma_deg is not None else ""
        lines.append(head)
        step = max(1, self.day_count // 20)
        for d in range(0, self.day_count, step):
            row = f"{d:>5}{self.gamma_deg[d]:>11.2f}"
            if self.max_pointing_deg is not None:
                row += f"{self.max_pointing_deg[d]:>14.4f}{self.max_yaw_deg[d]:>10.4f}"
            if self.max_pointing_2sigma_deg is not None:
                row += f"{self.max_pointing_2sigma_deg[d]:>12.4f}{self.max_yaw_2sigma_deg[d]:>10.4f}"
            lines.append(row)
        return "\n".join(lines)


def horizon_times(case: Case, days: float, points_per_orbit: int) -> np.ndarray:
    count = math.ceil(days * DAY_S / case.orbit.period_s * points_per_orbit) + 1
    return np.linspace(0.0, days * DAY_S, count)


def propagated_truth(satellite, case: Case, t_s, physics=None, settle_orbits: float = SETTLE_ORBITS) -> np.ndarray:
    """(N, 8) the truth as `simulate` starts it (its equilibrium settle_orbits before t_s[0]) by the predictions' RK4."""
    model = shared_model(satellite, case, truth_physics() if physics is None else physics)
    zero = np.zeros(model.n_unknowns)
    t_s = np.asarray(t_s, dtype=float)
    t_start = float(t_s[0]) - settle_orbits * model.period_s
    return fixed_step_propagate(model, equilibrium_state(model, zero[0:3]), t_start, np.r_[t_start, t_s], zero)[1:]


def horizon(fitted, case: Case, days: float = 90.0, points_per_orbit: int = 20, bands: str | None = "consider",
            truth_satellite=None, truth_label: str = "actual", physics=None,
            threshold_deg: float = DEFAULT_THRESHOLD_DEG, settle_orbits: float = SETTLE_ORBITS) -> Horizon:
    """Predict `fitted` (predict.FittedSatellite) over `days` from the record's t = 0, the sun moving, the node
    regressing; bands: "consider", "noise" or None; truth_satellite: the Satellite to compare with, or None."""
    if not 0.0 < days <= MAX_DAYS:
        raise GGFitError(f"days must be in (0, {MAX_DAYS:g}], not {days!r}")
    if bands is None and truth_satellite is None:
        raise GGFitError("a horizon needs a truth or bands (or both)")
    if bands == "consider" and fitted.consider is None:
        raise GGFitError(NO_CONSIDER)
    start_cpu = time.process_time()
    moving = moving_case(case)
    t = horizon_times(moving, days, points_per_orbit)
    day_of = np.minimum((t // DAY_S).astype(int), max(math.ceil(days) - 1, 0))
    n_days = int(day_of[-1]) + 1
    t_start = float(t[0]) - settle_orbits * moving.orbit.period_s
    params = carried_params(fitted, bands)
    model = fitting_model_of(moving, len(params), fitted.satellite)
    sigma = None
    if bands:
        x, sigma = np.empty((len(t), 8)), np.empty((len(t), 3))
        x0, s0 = (np.array(v) for v in start_jacobian(model)(params))
        state, sens, t_prev = x0.ravel(), s0, t_start
        progress = Progress(f"horizon: {bands} bands", n_days)
        for d in range(n_days):
            idx = np.flatnonzero(day_of == d)
            xs, ds = propagate_sensitivity(model, state, sens, t_prev, np.r_[t_prev, t[idx]], params)
            x[idx], sigma[idx] = xs[1:], sigma_from_sensitivity(fitted, ds[1:, 0:3, :], bands)
            state, sens, t_prev = xs[-1], ds[-1], float(t[idx[-1]])
            progress.step(d + 1, f"day {d}")
        progress.finish()
    else:
        x = fixed_step_propagate(model, params_equilibrium(model, params), t_start, np.r_[t_start, t], params)[1:]
    error = None
    if truth_satellite is not None:
        error = angle_error_deg(x, propagated_truth(truth_satellite, moving, t, physics, settle_orbits))

    def per_day(values):
        return np.array([np.max(values[day_of == d]) for d in range(n_days)])

    pointing = None if error is None else np.hypot(error[:, 0], error[:, 1])
    band = None if sigma is None else 2.0 * pointing_sigma_deg(sigma)
    inside = None
    if error is not None and sigma is not None:
        within = np.abs(error) <= 2.0 * sigma
        inside = np.array([np.mean(within[day_of == d], axis=0) for d in range(n_days)])
    mid = (np.arange(n_days) + 0.5) * DAY_S

    def passing(k):  # (error, band): days to the first sample beyond k, or None
        return tuple(None if v is None or not np.any(v > k) else float(t[np.argmax(v > k)] / DAY_S)
                     for v in (pointing, band))

    return Horizon(case.name, float(days), float(threshold_deg), bands or "none",
                   None if error is None else truth_label, moving.orbit.altitude_m,
                   gamma_deg(moving, np.minimum(mid, t[-1])), None if pointing is None else per_day(pointing),
                   None if error is None else per_day(np.abs(error[:, 2])), None if band is None else per_day(band),
                   None if sigma is None else per_day(2.0 * sigma[:, 2]), inside, *passing(threshold_deg), len(t),
                   time.process_time() - start_cpu, {k: passing(k) for k in REPORTED_THRESHOLDS_DEG},
                   moving.orbit.node_rate_deg_per_day, moving.orbit.inclination_deg)


def horizon_figure(result: Horizon, title: str = ""):
    """Per day the largest pointing error and 2-sigma band (deg) against days, the threshold, gamma on a second axis."""
    from ggfit.experiment.plots import new_figure

    fig = new_figure((8, 4.5), title)
    ax = fig.subplots()
    days = np.arange(result.day_count) + 0.5
    if result.max_pointing_2sigma_deg is not None:
        ax.fill_between(days, 0.0, result.max_pointing_2sigma_deg, color="C1", alpha=0.25, lw=0,
                        label=f"2-sigma pointing band ({result.bands}), daily max")
    if result.max_pointing_deg is not None:
        ax.plot(days, result.max_pointing_deg, color="C0", lw=1.2, marker=".", ms=3,
                label=f"pointing error against {result.truth}, daily max")
    ax.axhline(result.threshold_deg, color="0.3", lw=0.8, ls="--", label=f"threshold {result.threshold_deg:g} deg")
    for value, color in ((result.horizon_days, "C0"), (result.band_horizon_days, "C1")):
        if value is not None:
            ax.axvline(value, color=color, lw=0.8, ls=":")
    ax.set_xlabel("days from the record's start")
    ax.set_ylabel("pointing (roll and pitch), deg")
    ax.set_ylim(bottom=0.0)
    ax.grid(alpha=0.3)
    right = ax.twinx()
    right.plot(days, result.gamma_deg, color="C2", lw=1.0, ls="-.", label="gamma (sunline to orbit normal)")
    right.set_ylabel("gamma, deg", color="C2")
    handles = ax.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax.legend(handles=handles, loc="upper left", fontsize="small")
    return fig


__all__ = ["DEFAULT_THRESHOLD_DEG", "MAX_DAYS", "MEAN_SUN_RATE_DEG_PER_DAY", "REPORTED_THRESHOLDS_DEG", "Horizon",
           "gamma_deg", "horizon", "horizon_figure", "horizon_times", "moving_case", "node_rate_deg_per_day",
           "propagated_truth"]
