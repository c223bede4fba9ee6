"""One entry point for the fit, by either method, and its result record.

Methods: "multiple-shooting" (ggfit: IPOPT on the multiple-shooting problem, exact Jacobians)
and "quasilinearization" (the paper's iteration, finite-difference H). Both use the same model,
grid, readings, unknowns and initial-state treatment. Standard errors come from the
Gauss-Newton covariance (H' Q^-1 H)^-1 with the readings' own variances (not rescaled by the
reduced chi-square, which the result reports beside them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from .cases import Case
from .dynamics import ALL_UNKNOWN_NAMES, N_STATES, N_UNKNOWNS, THETA_DS, Model, build_model
from .errors import GGFitError
from .grid import Grid, build_grid
from .measurements import Readings
from .quasilinear import quasilinear
from .satellite import Satellite
from .sensitivity import node_sensitivities, reading_jacobian, z_maps
from .settle import settle_functions
from .shooting import INITIAL_STATES, ShootingOptions, build_problem, solve
from .single_shooting import single_shooting_function
from .unknowns import ALL_UNKNOWN_SCALES, DISPLAY_FACTOR, STATE_SCALES, Prior, needs_damper_bias

METHODS = ("multiple-shooting", "quasilinearization")
ALL_NINE = tuple(range(N_UNKNOWNS))  # the default: alpha, d, m
ALL_TEN = (*ALL_NINE, THETA_DS)  # with the damper spring bias (needs fitting_model(..., damper_bias=True))
RANK_TOLERANCE = 1e-8  # singular value / largest, of H with columns in nominal scales
POORLY_DETERMINED = 1000.0  # Cramer-Rao sd in nominal scales above which the report warns (case I d_1: 41)


@dataclass(frozen=True)
class FitOptions:
    method: str = "multiple-shooting"
    unknowns: tuple = ALL_NINE
    initial_state: str = "steady"  # measured default: see README "Initial state"
    prior: Prior = Prior()
    shooting: ShootingOptions = ShootingOptions()
    max_iter_quasilinear: int = 20

    def __post_init__(self):
        if self.method not in METHODS:
            raise GGFitError(f"method must be one of {', '.join(METHODS)}, not {self.method!r}")
        if self.initial_state not in INITIAL_STATES:
            raise GGFitError(f"initial state must be one of {', '.join(INITIAL_STATES)}, not {self.initial_state!r}")


@dataclass(frozen=True)
class FitResult:
    """An immutable fit record. Parameters in SI (rad, m, Wb m; theta_ds rad), one per unknown of the model."""

    status: str  # "converged" or the failure
    message: str
    method: str
    initial_state: str
    iterations: int
    wall_s: float
    cost: float
    reduced_chi2: float
    n_readings: int
    selection: tuple
    params: np.ndarray  # (9,) SI, or (10,) when the model carries theta_ds
    stderr: np.ndarray  # same shape, SI, NaN where not estimated
    covariance: np.ndarray  # (nz, nz) over z = chosen unknowns [, initial state]
    correlation: np.ndarray  # (k, k) over the chosen unknowns
    residuals: np.ndarray  # normalized: (reading - prediction) / sigma
    t_s: np.ndarray  # node times
    x_nodes: np.ndarray  # (N, 8) fitted states at the nodes
    data_start: int
    history: tuple = ()
    attitude_error_deg: dict | None = None
    extra: dict = field(default_factory=dict)

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    def to_json(self) -> dict:
        """The record as JSON. `parameters` and `stderr` hold alpha_deg, d_m, m_Wbm; a model carrying
        theta_ds adds `damper_bias_deg` (a one-element list, stderr null unless it was estimated)."""
        def triple(v, scale):
            return [None if not math.isfinite(x) else float(x * scale) for x in v]

        est = self.params
        out = {
            "status": self.status,
            "message": self.message,
            "method": self.method,
            "initial_state": self.initial_state,
            "iterations": self.iterations,
            "wall_s": self.wall_s,
            "cost": self.cost,
            "reduced_chi2": self.reduced_chi2,
            "n_readings": self.n_readings,
            "unknowns": [ALL_UNKNOWN_NAMES[i] for i in self.selection],
            "parameters": {"alpha_deg": triple(est[0:3], math.degrees(1)), "d_m": triple(est[3:6], 1.0), "m_Wbm": triple(est[6:9], 1.0)},
            "stderr": {"alpha_deg": triple(self.stderr[0:3], math.degrees(1)), "d_m": triple(self.stderr[3:6], 1.0), "m_Wbm": triple(self.stderr[6:9], 1.0)},
            "correlation": self.correlation.tolist(),
            "final_state": self.x_nodes[-1].tolist(),
            "final_time_s": float(self.t_s[-1]),
            "attitude_error_deg": self.attitude_error_deg,
            "warnings": list(self.extra.get("warnings", [])),
        }
        if len(est) > THETA_DS:
            out["parameters"]["damper_bias_deg"] = triple(est[THETA_DS:THETA_DS + 1], math.degrees(1))
            out["stderr"]["damper_bias_deg"] = triple(self.stderr[THETA_DS:THETA_DS + 1], math.degrees(1))
        return out


class Fitter:
    """A fit built once for one model, schedule, unknowns and method; call `run` for each data set."""

    def __init__(self, model: Model, readings: Readings, options: FitOptions = FitOptions()):
        self.model, self.readings, self.options = model, readings, options
        opts = options.shooting
        t_first = float(readings.times[0])
        self.grid = build_grid(model.case, readings, t_first)
        self.settled, self.settled_jac = settle_functions(model, t_first, opts.settle_orbits, opts.steps_per_interval)
        self.selection = tuple(options.unknowns)
        if self.selection and max(self.selection) >= model.n_unknowns:
            missing = [ALL_UNKNOWN_NAMES[i] for i in self.selection if i >= model.n_unknowns]
            raise GGFitError(f"unknowns {', '.join(missing)} chosen, but the model does not carry them: build it with fitting_model(case, damper_bias=True)")
        self.sim = single_shooting_function(model, self.grid, readings, opts.steps_per_interval)

    @cached_property
    def problem(self):
        """The multiple-shooting problem, built on first use (the joint fit builds its own)."""
        opts = self.options
        return build_problem(self.model, self.grid, self.readings, self.selection, opts.initial_state, opts.prior, opts.shooting)

    def reference(self, p_guess: np.ndarray) -> np.ndarray:
        """Node states (N, 8) of the model with p_guess, settled from its equilibrium."""
        x0 = np.array(self.settled(p_guess)).ravel()
        return np.array(self.sim(x0, p_guess)[0]).T

    def jacobian(self, x_nodes: np.ndarray, params: np.ndarray, kept=None, sigmas=None) -> np.ndarray:
        """Weighted exact H (M x nz) over z = chosen unknowns (SI) [, initial state].

        kept: (A, B[, dx0/dp]) at exactly these nodes and params, as IPOPT's last Jacobian left them.
        sigmas: the readings' sigmas (default those the Fitter was built with).
        """
        steady = self.options.initial_state == "steady"
        if kept is None:
            dx0_dp = np.array(self.settled_jac(params)[1]) if steady else None
            jacobians = None
        else:
            dx0_dp = np.array(kept[2]) if steady else None
            jacobians = kept[:2]
        dx0, dp = z_maps(self.selection, self.options.initial_state, dx0_dp, self.model.n_unknowns)
        sens = node_sensitivities(self.model, self.grid, x_nodes, params, dx0, dp, self.options.shooting.steps_per_interval, jacobians)
        sigmas = self.readings.stacked()[1] if sigmas is None else np.asarray(sigmas)
        return reading_jacobian(self.model, self.grid, self.readings, x_nodes, sens) / sigmas[:, None]

    def check_observable(self, x_nodes: np.ndarray, params: np.ndarray) -> list[str]:
        """Refuse a fit whose unknowns the readings cannot separate; name the weak directions.

        Returns warnings for unknowns that are observable but barely: a Cramer-Rao sd at the
        guess above POORLY_DETERMINED nominal scales (e.g. theta_ds beside alpha without damper
        readings: 372 deg).
        """
        h = self.jacobian(x_nodes, params) * self.nominal_scales()[None, :]
        prior_rows = self._prior_information_rows()
        if prior_rows is not None:
            h = np.vstack([h, prior_rows])
        _, s, vt = np.linalg.svd(h, full_matrices=False)
        weak = s < RANK_TOLERANCE * s[0]
        if np.any(weak):
            labels = self.z_names()
            directions = []
            for row in vt[weak]:
                order = np.argsort(-np.abs(row))[:3]
                directions.append(" ".join(f"{row[i]:+.2f} {labels[i]}" for i in order if abs(row[i]) > 0.05))
            raise GGFitError(f"unknowns not observable from these readings (rank {int(np.sum(~weak))} of {len(s)}); unobservable directions: " + "; ".join(directions))
        sd_nominal = np.sqrt(np.diag(vt.T @ np.diag(1.0 / s**2) @ vt))
        labels = self.z_names()
        return [f"{labels[i]} is barely determined by these readings: Cramer-Rao sd {sd_nominal[i]:.3g} nominal scales at the guess"
                for i in range(len(self.selection)) if sd_nominal[i] > POORLY_DETERMINED]

    def _prior_information_rows(self):
        prior = self.options.prior
        if not prior.index:
            return None
        rows = np.zeros((len(prior.index), len(self.nominal_scales())))
        for r, (i, sd) in enumerate(zip(prior.index, prior.sigma)):
            if i in self.selection:
                col = self.selection.index(i)
                rows[r, col] = ALL_UNKNOWN_SCALES[i] / sd
        return rows

    def nominal_scales(self) -> np.ndarray:
        return np.r_[ALL_UNKNOWN_SCALES[list(self.selection)], STATE_SCALES if self.options.initial_state == "free" else []]

    def z_names(self) -> list[str]:
        names = [ALL_UNKNOWN_NAMES[i] for i in self.selection]
        if self.options.initial_state == "free":
            names += [f"x0_{i}" for i in range(N_STATES)]
        return names

    def run(self, values: np.ndarray | None = None, sigmas: np.ndarray | None = None, p_guess=None, check: bool = True) -> FitResult:
        default_values, default_sigmas = self.readings.stacked()
        values = default_values if values is None else values
        sigmas = default_sigmas if sigmas is None else sigmas
        p_guess = np.zeros(self.model.n_unknowns) if p_guess is None else np.asarray(p_guess, dtype=float)
        x_ref = self.reference(p_guess)
        warnings = self.check_observable(x_ref, p_guess) if check else []
        if self.options.method == "multiple-shooting":
            big_p = self.problem.pack(values, sigmas, p_guess, x_ref)
            raw = solve(self.problem, big_p)
            ok = raw.success and raw.max_gap < 1e-6
            status = "converged" if ok else f"failed: {raw.status}"
            message = f"IPOPT: {raw.status}; largest gap {raw.max_gap:.2e} (scaled)"
            params, x_nodes, residuals, cost, iterations, wall, history = raw.params, raw.x_nodes, raw.residuals, raw.cost, raw.iterations, raw.wall_s, ()
            kept = None if raw.interval_jacobians is None else raw.interval_jacobians[0]
        else:
            x0_guess = x_ref[0]
            ql = quasilinear(self.settled, self.sim, values, sigmas, self.selection, self.options.initial_state, p_guess, x0_guess, self.options.prior, self.options.max_iter_quasilinear)
            status = "converged" if ql.success else f"failed: {ql.status}"
            message = f"quasilinearization: {ql.status} after {ql.iterations} iterations"
            params, x_nodes, residuals, cost, iterations, wall, history = ql.params, ql.x_nodes, ql.residuals, ql.cost, ql.iterations, ql.wall_s, ql.history
            kept = None
        h = self.jacobian(x_nodes, params, kept, sigmas)
        prior_rows = self._prior_information_rows()
        if prior_rows is not None:
            h = np.vstack([h, prior_rows / self.nominal_scales()[None, :]])
        cov, stderr, corr = gauss_newton_covariance(h, self.selection, self.model.n_unknowns)
        n_read = self.readings.count
        dof = max(n_read - h.shape[1], 1)
        chi2 = float(np.sum(residuals[:n_read] ** 2))
        return FitResult(
            status=status, message=message, method=self.options.method, initial_state=self.options.initial_state,
            iterations=iterations, wall_s=wall, cost=cost, reduced_chi2=chi2 / dof, n_readings=n_read,
            selection=self.selection, params=params, stderr=stderr, covariance=cov, correlation=corr,
            residuals=residuals, t_s=self.grid.t_s, x_nodes=x_nodes, data_start=self.grid.data_start, history=history,
            extra={"h_from": "a fresh sweep" if kept is None else "IPOPT's last Jacobian", "warnings": warnings},
        )


def gauss_newton_covariance(h: np.ndarray, selection, n_unknowns: int):
    """(H'H)^-1 of the weighted H over z = (chosen unknowns, ...); stderr (n_unknowns, NaN where not
    chosen) and the correlation of the chosen unknowns. A singular H'H gives NaN, not an error."""
    try:
        cov = np.linalg.inv(h.T @ h)
    except np.linalg.LinAlgError:
        cov = np.full((h.shape[1], h.shape[1]), np.nan)
    k = len(selection)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    stderr = np.full(n_unknowns, np.nan)
    stderr[list(selection)] = sd[:k]
    return cov, stderr, cov[:k, :k] / np.outer(sd[:k], sd[:k])


def attitude_error(result: FitResult, truth_x: np.ndarray) -> dict:
    """RMS and max |fitted - truth| of roll, pitch, yaw over the data span (deg); truth at result.t_s[data_start:]."""
    err = np.degrees(result.x_nodes[result.data_start:, 0:3] - truth_x[:, 0:3])
    names = ("roll", "pitch", "yaw")
    return {
        "rms": {n: float(np.sqrt(np.mean(err[:, i] ** 2))) for i, n in enumerate(names)},
        "max": {n: float(np.max(np.abs(err[:, i]))) for i, n in enumerate(names)},
    }


def fitting_model(case: Case, satellite: Satellite | None = None, damper_bias: bool = False, unknowns=None) -> Model:
    """The fitting model: Table 1 assumed (or the given satellite) with the nine unknowns.

    With damper_bias (or a selection `unknowns` that includes theta_ds) it carries the tenth,
    the damper spring bias theta_ds.
    """
    from .satellite import ASSUMED

    with_bias = damper_bias or (unknowns is not None and needs_damper_bias(unknowns))
    return build_model(ASSUMED if satellite is None else satellite, case, damper_bias_unknown=with_bias)


__all__ = ["ALL_NINE", "ALL_TEN", "DISPLAY_FACTOR", "FitOptions", "FitResult", "Fitter", "Grid", "attitude_error", "fitting_model", "gauss_newton_covariance"]
