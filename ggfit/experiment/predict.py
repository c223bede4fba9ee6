"""Prediction with a fitted satellite (TN D-5592, "Prediction", figures 7-9).

The fitted satellite is the fitting model (the fit's satellite, Table 1 assumed unless the fit names another)
with the fitted unknowns, propagated by compiled RK4 (integrators.fixed_step_propagate) either "steady" (default,
the paper's premise: from its equilibrium `SETTLE_ORBITS` before the span, as the truth is settled; any geometry)
or "continue" (from the fit's final node state and time, same geometry). The truth is `simulate`'s, by CVODES.

The 1-sigma bands on roll, pitch and yaw propagate the fit's covariance through the steady attitude's sensitivity
to the unknowns (bands.py, one sweep of the variational equations; `method="differences"` by central finite
differences). In "continue" mode the bands are still the steady motion's: its state is a function of the unknowns.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ggfit.estimation.fit import AMBIGUOUS, ANGLES, fitting_model_for
from ggfit.experiment.bands import carried_params, steady_bands
from ggfit.experiment.fit_file import check_schema, fit_satellite, satellite_name
from ggfit.experiment.twin import angle_error_deg, error_stats
from ggfit.io.ephemeris import format_epoch_utc, utc_after
from ggfit.model.along_orbit import covering
from ggfit.model.cases import ALTITUDE_M, Case
from ggfit.model.dynamics import N_STATES
from ggfit.model.equilibrium import params_equilibrium
from ggfit.model.ground import ground_distance_km, pointing_sigma_deg
from ggfit.model.satellite import ACTUAL, ASSUMED, Satellite
from ggfit.model.unknowns import NAMES, SCALES, from_json
from ggfit.simulation.integrators import fixed_step_propagate
from ggfit.simulation.simulate import SETTLE_ORBITS, simulate
from ggfit.support.errors import GGFitError
from ggfit.support.progress import Progress

MODES = ("steady", "continue")
BANDS = ("noise", "consider")  # the 1-sigma bands: the fit's noise covariance, or with the considered values
BAND_METHODS = {
    "noise": "variational equations of the steady attitude (one sweep), A P A' with the fit's noise covariance",
    "consider": "noise bands plus, per considered value at its 1-sigma, the attitude's change (A S + dx/dc) sigma_c "
                "with the estimate moved by the consider sensitivity S",
    "none": "no bands",
}
BAND_PATHS = ("variational", "differences")  # how attitude_sigma finds the attitude's sensitivity A


@dataclass(frozen=True)
class Consider:
    """What the consider bands need of a fit's consider analysis (consider.py), SI."""

    rows: tuple  # per considered quantity, its index in the table of unknowns, or None for a reading bias
    names: tuple
    sigma: np.ndarray  # (nc,) a priori 1-sigma
    sensitivity: np.ndarray  # (k, nc) d estimate / d c of the chosen unknowns

    @classmethod
    def from_analysis(cls, analysis, k: int) -> Consider:
        q = analysis.quantities
        return cls(tuple(x.row for x in q), tuple(x.name for x in q), analysis.sigmas, analysis.sensitivity[:k])

    @classmethod
    def from_json(cls, block: dict, k: int) -> Consider:
        names = tuple(str(q["name"]) for q in block["quantities"])
        sigma = np.array(block["sigma_si"], dtype=float)
        sens = np.array(block["sensitivity_si"], dtype=float).reshape(k, len(names))
        if sigma.shape != (len(names),) or not (np.all(np.isfinite(sigma)) and np.all(np.isfinite(sens))):
            raise GGFitError("consider block: expected finite sigma_si per quantity and a k x nc sensitivity_si")
        return cls(tuple(NAMES.index(n) if n in NAMES else None for n in names), names, sigma, sens)


@dataclass(frozen=True)
class FittedSatellite:
    """What prediction needs from a fit, SI: params (nine, or more with optional unknowns), the chosen unknowns,
    their covariance and the fitting model's satellite."""

    params: np.ndarray
    selection: tuple
    covariance: np.ndarray  # (k, k) over the chosen unknowns, SI
    final_state: np.ndarray | None = None
    final_time_s: float | None = None
    consider: Consider | None = None  # the fit's consider analysis, what the consider bands need
    data_span_s: tuple | None = None  # (first, last) reading time of a one-record fit, s
    satellite: Satellite = ASSUMED  # the fitting model's satellite, to which the unknowns are added
    status: str = "converged"  # the fit's status (FitResult.status)
    cases: tuple = ()  # the names of the fitted records' cases, () if not known
    satellite_label: str = ""  # the fitting satellite as the fit named it (a preset, a file); "" not known

    @property
    def solved(self) -> bool:
        """The fit reached a minimum (FitResult.solved): converged, poor, undetermined or ambiguous."""
        return self.status.startswith(("converged", AMBIGUOUS))

    def check_solved(self, name: str = "the fit") -> FittedSatellite:
        """Itself, or GGFitError in one line if the fit reached no minimum: it has no estimate to predict from."""
        if not self.solved:
            raise GGFitError(f"{name} did not converge, so it has no estimate to predict from (its status: "
                             f"{self.status}); fit again (more readings, a prior or a guess)")
        return self

    @classmethod
    def from_result(cls, result) -> FittedSatellite:
        k = len(result.selection)
        one = len(result.records) == 1
        return cls(np.asarray(result.params, float), tuple(result.selection), np.asarray(result.covariance)[:k, :k],
                   result.x_nodes[-1].copy() if one else None,  # a joint fit has no one final state (its JSON neither)
                   float(result.t_s[-1]) if one else None,
                   None if result.consider is None else Consider.from_analysis(result.consider, k),
                   _span(result.residual_tables[0].time_s) if one and result.residual_tables else None,
                   ASSUMED if result.satellite is None else result.satellite, str(result.status),
                   tuple(r.case_name for r in result.records))

    @classmethod
    def from_json(cls, data: dict) -> FittedSatellite:
        """From the dict written by `ggfit fit --json` (fit_file.fit_json)."""
        check_schema(data)
        try:
            params = from_json(data["parameters"])
            sd = from_json(data["stderr"])
            selection = tuple(NAMES.index(n) for n in data["unknowns"])
            corr = np.array(data["correlation"], dtype=float)
            block = data.get("consider")
            consider = None if block is None else Consider.from_json(block, len(selection))
            satellite = fit_satellite(data)
            status = str(data.get("status", "converged"))
            named = (data.get("provenance") or {}).get("cases")
            cases = tuple(str(c) for c in named) if isinstance(named, list) else ()
            label = (data.get("provenance") or {}).get("satellite")
        except (KeyError, TypeError, ValueError, IndexError, GGFitError) as exc:
            raise GGFitError(f"not a ggfit fit JSON: {exc}") from None
        if sd.shape != params.shape or corr.shape != (len(selection), len(selection)):
            raise GGFitError("fit JSON: expected stderr like the parameters and a k x k correlation of the chosen unknowns")
        if selection and max(selection) >= len(params):
            missing = ", ".join(NAMES[i] for i in selection if i >= len(params))
            raise GGFitError(f"fit JSON: {missing} among the unknowns but not among the parameters")
        s = sd[list(selection)]
        final = data.get("final_state")
        residuals = data.get("residuals") or []
        span = None
        if len(residuals) == 1:
            try:
                span = _span(residuals[0]["columns"]["time_s"])
            except (KeyError, TypeError, ValueError):
                span = None
        with np.errstate(invalid="ignore", over="ignore"):  # a failed fit's infinite terms (check_solved refuses it)
            covariance = corr * np.outer(s, s)
        return cls(params, selection, covariance, None if final is None else np.array(final, float).ravel(),
                   data.get("final_time_s"), consider, span, satellite, status, cases,
                   label if isinstance(label, str) else "")


def _span(times) -> tuple | None:
    t = np.asarray(times, dtype=float)
    t = t[np.isfinite(t)]
    return (float(t.min()), float(t.max())) if t.size else None


def load_fit(path) -> FittedSatellite:
    """The fitted satellite of a `ggfit fit --json` file, checked finite before it reaches the integrator; any fault,
    a missing file or a fit that did not converge (`FittedSatellite.check_solved`) raises GGFitError naming the
    file."""
    try:
        data = json.loads(Path(path).read_bytes().decode("utf-8"))
        if not isinstance(data, dict):
            raise GGFitError(f"expected a JSON object, found {type(data).__name__}")
        fitted = FittedSatellite.from_json(data)
        if not np.all(np.isfinite(fitted.params)):
            raise GGFitError("parameters must be finite numbers")
        final, final_t = fitted.final_state, fitted.final_time_s
        if final is not None and (final.shape != (N_STATES,) or not np.all(np.isfinite(final))):
            raise GGFitError(f"final_state must be {N_STATES} finite numbers")
        if final_t is not None and not (isinstance(final_t, (int, float)) and math.isfinite(final_t)):
            raise GGFitError("final_time_s must be a finite number")
        return fitted.check_solved()
    except FileNotFoundError:
        raise GGFitError(f"fit JSON {str(path)!r}: no such file") from None
    except IsADirectoryError:
        raise GGFitError(f"fit JSON {str(path)!r}: not a file") from None
    except OSError as exc:
        raise GGFitError(f"fit JSON {str(path)!r}: cannot be read ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise GGFitError(f"{path}: not a ggfit fit JSON: not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        raise GGFitError(f"{path}: not a ggfit fit JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except (GGFitError, ValueError, TypeError) as exc:
        raise GGFitError(f"{path}: {exc}") from None


def steady_attitude(case: Case, params, t_s, settle_orbits: float = SETTLE_ORBITS,
                    satellite: Satellite | None = None) -> np.ndarray:
    """(N, 8) states of the fitting model of `satellite` (default Table 1 assumed) with params, settled from its
    equilibrium like the truth."""
    model = fitting_model_for(case, params, satellite)
    t_s = np.asarray(t_s, dtype=float)
    t_start = float(t_s[0]) - settle_orbits * model.period_s
    x = fixed_step_propagate(model, params_equilibrium(model, params), t_start, np.r_[t_start, t_s], params)
    return x[1:]


@dataclass(frozen=True)
class Prediction:
    case_name: str
    gamma_deg: float
    mode: str
    t_s: np.ndarray
    period_s: float
    predicted: np.ndarray  # (N, 8)
    truth: np.ndarray | None  # (N, 8), or None: a user's record, no truth to compare with
    sigma_deg: np.ndarray  # (N, 3) 1-sigma of roll, pitch, yaw from the fit's covariance
    bands: str = "noise"  # which covariance: noise, consider, or none
    truth_label: str | None = None  # the satellite simulated as the truth, when there is one
    data_span_s: tuple | None = None  # (first, last) reading time of the fitted record, s
    altitude_m: float = ALTITUDE_M  # the orbit's, for the pointing error on the ground
    fit_status: str = "converged"  # the fit's; another (poor, undetermined, ambiguous) is noted in the report
    satellite: str = "given"  # the fitted satellite as the fit report names it (a preset, or the file)
    epoch: object = None  # the fit's record's epoch (datetime, UTC) of t = 0, None when undated

    def _status_lines(self) -> list:
        return [] if self.fit_status == "converged" else [f"note: the fit predicted from is {self.fit_status}"]

    @property
    def error_deg(self) -> np.ndarray | None:
        return None if self.truth is None else angle_error_deg(self.predicted, self.truth)

    def summary(self) -> dict:
        """Against a truth: the errors and how often they fall inside the bands; without one: the predicted attitude
        and its bands (mean and largest 1-sigma)."""
        if self.truth is None:
            return {**self._attitude_summary(), **self.ground_summary()}
        e, sd = self.error_deg, self.sigma_deg
        stats = error_stats(e)
        return {"rms_deg": stats["rms"], "max_deg": stats["max"],
                "max_pointing_deg": float(np.max(np.hypot(e[:, 0], e[:, 1]))), **self.ground_summary(),
                "mean_sigma_deg": self._banded(lambda i: np.mean(sd[:, i])),
                "inside_1sigma": self._banded(lambda i: np.mean(np.abs(e[:, i]) <= sd[:, i])),
                "inside_2sigma": self._banded(lambda i: np.mean(np.abs(e[:, i]) <= 2.0 * sd[:, i]))}

    def _banded(self, stat) -> dict:
        """{angle: stat(its index)} for roll, pitch, yaw, each None when the bands were skipped."""
        banded = bool(np.all(np.isfinite(self.sigma_deg)))
        return {n: float(stat(i)) if banded else None for i, n in enumerate(ANGLES)}

    def ground_summary(self) -> dict:
        """The pointing error (with a truth) and its 1-sigma band as distances on the ground from the orbit's
        altitude (km)."""
        band = pointing_sigma_deg(self.sigma_deg)
        banded = bool(np.all(np.isfinite(band)))
        out = {"altitude_km": self.altitude_m / 1000.0}
        if self.truth is not None:
            e = self.error_deg
            out["max_pointing_km"] = float(ground_distance_km(np.max(np.hypot(e[:, 0], e[:, 1])), self.altitude_m))
        out["max_pointing_sigma_deg"] = float(np.max(band)) if banded else None
        out["max_pointing_sigma_km"] = float(ground_distance_km(np.max(band), self.altitude_m)) if banded else None
        return out

    def _ground_band_line(self, s: dict) -> list:
        if s["max_pointing_sigma_deg"] is None:
            return []
        return [(f"largest 1-sigma pointing band: {s['max_pointing_sigma_deg']:.4f} deg, "
                 f"{s['max_pointing_sigma_km']:.2f} km on the ground")]

    def _attitude_summary(self) -> dict:
        a, sd = np.degrees(self.predicted[:, :3]), self.sigma_deg
        out = {f"{k}_deg": {n: float(f(a[:, i])) for i, n in enumerate(ANGLES)}
               for k, f in (("mean", np.mean), ("min", np.min), ("max", np.max))}
        return {**out, "mean_sigma_deg": self._banded(lambda i: np.mean(sd[:, i])),
                "max_sigma_deg": self._banded(lambda i: np.max(sd[:, i]))}

    def attitude_columns(self) -> dict:
        """The predicted attitude over time: time_s, roll/pitch/yaw (deg) and their 1-sigma (deg, NaN without bands)."""
        out = {"time_s": self.t_s}
        out.update({f"{n}_deg": np.degrees(self.predicted[:, i]) for i, n in enumerate(ANGLES)})
        out.update({f"{n}_sigma_deg": self.sigma_deg[:, i] for i, n in enumerate(ANGLES)})
        return out

    def time_utc(self, epoch=None) -> list | None:
        """Each time's UTC label (leap seconds counted) from epoch (default the prediction's own), None undated."""
        epoch = self.epoch if epoch is None else epoch
        return None if epoch is None else utc_after(epoch, self.t_s)

    def attitude_csv(self, epoch=None) -> str:
        """The attitude columns as CSV; dated (epoch, default the fit's), each time's UTC label after time_s."""
        columns = self.attitude_columns()
        labels = self.time_utc(epoch)
        names = list(columns)
        lines = [",".join(names[:1] + (["time_utc"] if labels else []) + names[1:])]
        for k, row in enumerate(zip(*columns.values())):
            cells = ["" if not math.isfinite(v) else repr(float(v)) for v in row]
            lines.append(",".join(cells[:1] + ([labels[k]] if labels else []) + cells[1:]))
        return "\n".join(lines) + "\n"

    def to_json(self) -> dict:
        """The summary and the attitude over time, its columns the CSV's (time_utc after time_s when dated)."""
        columns = {k: [float(x) if math.isfinite(x) else None for x in v] for k, v in self.attitude_columns().items()}
        labels = self.time_utc()
        if labels is not None:
            columns = {"time_s": columns.pop("time_s"), "time_utc": labels, **columns}
        return {"case": self.case_name, "gamma_deg": self.gamma_deg, "mode": self.mode,
                "hours": float((self.t_s[-1] - self.t_s[0]) / 3600.0), "points": len(self.t_s), "bands": self.bands,
                "band_method": BAND_METHODS[self.bands], "truth": self.truth_label, "fit_status": self.fit_status,
                "satellite": self.satellite,
                "epoch_utc": None if self.epoch is None else format_epoch_utc(self.epoch),
                **self.summary(), "attitude": columns}

    def text(self) -> str:
        s = self.summary()
        head = (f"prediction for case {self.case_name} (sunline {self.gamma_deg:.1f} deg from the orbit normal), "
                f"{self.mode}, {(self.t_s[-1] - self.t_s[0]) / 3600.0:.1f} h, {len(self.t_s)} points, "
                f"satellite {self.satellite}")
        if self.truth is None:
            return self._attitude_text(head, s)
        lines = [head + f"; against the truth {self.truth_label or 'simulated'}",
                 f"{'angle':<8}{'rms_err_deg':>12}{'max_err_deg':>12}{'mean_1sigma':>12}{'in_1sigma':>10}"]
        for n in ANGLES:
            sd, inside = s["mean_sigma_deg"][n], s["inside_1sigma"][n]
            lines.append(f"{n:<8}{s['rms_deg'][n]:>12.4f}{s['max_deg'][n]:>12.4f}"
                         + (f"{sd:>12.4f}{inside:>10.2f}" if sd is not None else f"{'-':>12}{'-':>10}"))
        lines.append(f"largest pointing error (roll and pitch together): {s['max_pointing_deg']:.4f} deg, "
                     f"{s['max_pointing_km']:.2f} km on the ground from {s['altitude_km']:.0f} km")
        lines += self._ground_band_line(s)
        if self.bands != "none":
            inside = ", ".join(f"{n} {s['inside_2sigma'][n]:.2f}" for n in ANGLES if s["inside_2sigma"][n] is not None)
            lines.append(f"bands: {self.bands}; fraction inside 2-sigma: {inside}")
        return "\n".join(lines + self._status_lines())

    def _attitude_text(self, head: str, s: dict) -> str:
        lines = [head + "; no truth given: the predicted attitude (deg)",
                 f"{'angle':<8}{'mean_deg':>10}{'min_deg':>10}{'max_deg':>10}{'mean_1sigma':>12}{'max_1sigma':>12}"]
        for n in ANGLES:
            sd, top = s["mean_sigma_deg"][n], s["max_sigma_deg"][n]
            lines.append(f"{n:<8}{s['mean_deg'][n]:>10.4f}{s['min_deg'][n]:>10.4f}{s['max_deg'][n]:>10.4f}"
                         + (f"{sd:>12.4f}{top:>12.4f}" if sd is not None else f"{'-':>12}{'-':>12}"))
        lines += self._ground_band_line(s)
        lines.append(f"bands: {self.bands}" + ("" if self.bands == "none" else f" ({BAND_METHODS[self.bands]})"))
        return "\n".join(lines + self._status_lines())


def attitude_sigma(case: Case, fitted: FittedSatellite, t_s, settle_orbits: float = SETTLE_ORBITS,
                   bands: str = "noise", method: str = "variational") -> np.ndarray:
    """(N, 3) 1-sigma of roll, pitch, yaw (deg), the noise or consider bands of bands.py.

    method "variational" (default): one sweep of the variational equations (bands.steady_bands); "differences":
    A by central differences (step: each unknown's nominal scale) and, per considered model value, the forward
    difference x(p + S_c sigma_c, c = sigma_c) - x(p) (a reading bias: A S_c sigma_c), 2k + nc + 1 propagations.
    """
    if bands not in BANDS:
        raise GGFitError(f"bands must be one of {', '.join(BANDS)}, not {bands!r}")
    if method not in BAND_PATHS:
        raise GGFitError(f"method must be one of {', '.join(BAND_PATHS)}, not {method!r}")
    t_s = np.asarray(t_s, dtype=float)
    if method == "variational":
        return steady_bands(case, fitted, t_s, bands, settle_orbits).sigma_deg
    k = len(fitted.selection)
    if k == 0 or not np.all(np.isfinite(fitted.covariance)):
        return np.full((len(t_s), 3), math.nan)
    considered = fitted.consider if bands == "consider" else None
    rows = [] if considered is None else [j for j, r in enumerate(considered.rows) if r is not None]
    sens = np.zeros((len(t_s), 3, k))
    progress = Progress(f"predict: {bands} bands, unknowns and considered values", k + len(rows))
    for j, i in enumerate(fitted.selection):
        step = np.zeros(len(fitted.params))
        step[i] = SCALES[i]
        up = steady_attitude(case, fitted.params + step, t_s, settle_orbits, fitted.satellite)[:, 0:3]
        down = steady_attitude(case, fitted.params - step, t_s, settle_orbits, fitted.satellite)[:, 0:3]
        sens[:, :, j] = (up - down) / (2 * SCALES[i])
        progress.step(j + 1, NAMES[i])
    var = np.einsum("naj,jk,nak->na", sens, fitted.covariance, sens)
    if considered is not None:
        shifts = considered.sensitivity * considered.sigma[None, :]  # (k, nc): the estimate per 1-sigma of c
        moved = np.einsum("naj,jc->nac", sens, shifts)
        if rows:
            base = carried_params(fitted, bands)
            x0 = steady_attitude(case, base, t_s, settle_orbits, fitted.satellite)[:, 0:3]
            for count, j in enumerate(rows, start=k + 1):
                p = base.copy()
                p[list(fitted.selection)] += shifts[:, j]
                p[considered.rows[j]] += considered.sigma[j]
                moved[:, :, j] = steady_attitude(case, p, t_s, settle_orbits, fitted.satellite)[:, 0:3] - x0
                progress.step(count, considered.names[j])
        var = var + np.sum(moved**2, axis=2)
    progress.finish()
    return np.degrees(np.sqrt(np.clip(var, 0, None)))


NO_CONSIDER = ("consider bands need a fit with a consider analysis, and this fit has none (made with "
               "--no-consider or consider=False): ask for noise bands (--bands noise, bands='noise') or none "
               "(--no-bands, bands=False)")


def check_bands(fitted: FittedSatellite, bands):
    """The bands to draw: True (both doors' default) is the widest the fit has, consider, else noise (the report names
    which); "consider" of a fit without a consider analysis is refused in one line."""
    if bands is True:
        bands = "consider" if fitted.consider is not None else "noise"
    if bands == "consider" and fitted.consider is None:
        raise GGFitError(NO_CONSIDER)
    return bands


def propagate_fitted(fitted: FittedSatellite, case: Case, t_s, mode: str = "steady", bands: bool | str = True,
            truth_physics=None, truth_satellite=ACTUAL, truth_label: str | None = None,
            epoch=None) -> Prediction:
    """Propagate the fitted satellite on t_s in `case` and compare with truth_satellite there (None: no truth);
    bands: "consider", "noise", True (the widest the fit has) or False (`check_bands`); epoch: the fit's record's
    (datetime, UTC) of t = 0, which dates the prediction's times, or None."""
    if mode not in MODES:
        raise GGFitError(f"mode must be one of {', '.join(MODES)}, not {mode!r}")
    bands = check_bands(fitted, bands)
    t_s = np.asarray(t_s, dtype=float)
    # a non-circular orbit's environment tabulated over the span asked, the steady start and the truth's settle too
    case = covering(case, float(t_s[0]) - (SETTLE_ORBITS + 1) * case.orbit.period_s, float(t_s[-1]) + 3600.0)
    if mode == "steady":
        x = steady_attitude(case, fitted.params, t_s, satellite=fitted.satellite)
    else:
        if fitted.final_state is None or fitted.final_time_s is None:
            raise GGFitError("continue mode needs the fit's final state and time")
        if len(fitted.cases) == 1 and case.name != fitted.cases[0]:  # the final state is of the fit's geometry
            raise GGFitError(f"continue mode carries the fit's final state on in its own geometry, case "
                             f"{fitted.cases[0]}, not case {case.name}: predict another case in steady mode "
                             "(--mode steady, mode='steady')")
        if t_s[0] < fitted.final_time_s:
            raise GGFitError(
                f"continue mode: the span must start after the fit's last node (t = {fitted.final_time_s:.1f} s)")
        x = fixed_step_propagate(fitting_model_for(case, fitted.params, fitted.satellite), fitted.final_state,
                                 fitted.final_time_s, np.r_[fitted.final_time_s, t_s], fitted.params)[1:]
    truth = None if truth_satellite is None else simulate(truth_satellite, case, t_s, physics=truth_physics).x
    if truth is not None and truth_label is None:
        truth_label = "actual" if truth_satellite is ACTUAL else "given"
    sigma = attitude_sigma(case, fitted, t_s, bands=bands) if bands else np.full((len(t_s), 3), math.nan)
    return Prediction(case.name, float(case.sun_orbit_angle_deg()), mode, t_s, case.orbit.period_s, x, truth, sigma,
                      bands or "none", truth_label if truth is not None else None, fitted.data_span_s,
                      case.orbit.altitude_m, fitted.status,
                      fitted.satellite_label or satellite_name(fitted.satellite), epoch)


def prediction_times(case: Case, fitted: FittedSatellite, mode: str, hours: float, points_per_orbit: int,
                     start_hours: float | None = None) -> np.ndarray:
    """The span of `ggfit predict`: from start_hours (default 0, or the fit's end when continuing)."""
    start = float(fitted.final_time_s or 0.0) if mode == "continue" else 0.0
    start = start if start_hours is None else start_hours * 3600.0
    count = math.ceil(hours * 3600.0 / case.orbit.period_s * points_per_orbit) + 1
    return np.linspace(start, start + hours * 3600.0, count)


THRESHOLD_DEG = 0.1  # the paper's accuracy goal, drawn on the error panels (figure 7)


def prediction_figure(pred: Prediction, title: str = ""):
    """Roll, pitch, yaw against hours from the start of the prediction, the fitted record's span shaded. With a
    truth, the paper's figure 7: predicted minus true with the 1-sigma band and the +-0.1 deg goal; without one, the
    predicted attitude with its 1- and 2-sigma bands."""
    from ggfit.experiment.plots import new_figure

    fig = new_figure((8, 6.5), title)
    axes = fig.subplots(3, 1, sharex=True)
    hours = (pred.t_s - pred.t_s[0]) / 3600.0
    e = pred.error_deg
    for col, (ax, name) in enumerate(zip(axes, ANGLES)):
        _shade_data_span(ax, pred, hours)
        sd = pred.sigma_deg[:, col]
        banded = bool(np.all(np.isfinite(sd)))
        if e is not None:
            if banded:
                ax.fill_between(hours, -sd, sd, color="C1", alpha=0.3, lw=0, label="1-sigma from the fit")
            ax.plot(hours, e[:, col], lw=0.8, color="C0", label="predicted - true")
            for sign in (1.0, -1.0):
                ax.axhline(sign * THRESHOLD_DEG, color="0.4", lw=0.7, ls="--",
                           label=f"+-{THRESHOLD_DEG:g} deg goal" if sign > 0 else None)
            ax.set_ylabel(f"{name} error (deg)")
        else:
            a = np.degrees(pred.predicted[:, col])
            if banded:
                ax.fill_between(hours, a - 2 * sd, a + 2 * sd, color="C0", alpha=0.15, lw=0, label="2-sigma")
                ax.fill_between(hours, a - sd, a + sd, color="C0", alpha=0.35, lw=0, label="1-sigma")
            ax.plot(hours, a, lw=0.9, color="C0", label="predicted")
            ax.set_ylabel(f"{name} (deg)")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", fontsize="small", ncol=len(labels), frameon=False)
    axes[-1].set_xlabel("hours from the start of the prediction")
    axes[-1].set_xlim(hours[0], hours[-1])
    return fig


def _shade_data_span(ax, pred: Prediction, hours) -> None:
    """The fitted record's span, where it falls inside the prediction."""
    if pred.data_span_s is None:
        return
    a, b = ((np.asarray(pred.data_span_s) - pred.t_s[0]) / 3600.0).tolist()
    a, b = max(a, hours[0]), min(b, hours[-1])
    if b > a:
        ax.axvspan(a, b, color="0.88", lw=0, label="fitted record", zorder=0)


__all__ = ["BANDS", "MODES", "NO_CONSIDER", "Consider", "FittedSatellite", "Prediction", "attitude_sigma",
           "check_bands", "load_fit", "prediction_figure", "prediction_times", "propagate_fitted", "steady_attitude"]
