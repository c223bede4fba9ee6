"""One entry point for the fit of one or more records by a method of METHODS, and its result record.

The records (a model in its sun-orbit geometry and its readings) share the chosen unknowns; each keeps its own
node grid and initial state (TN D-5592, figure 8: two records "analyzed as one data sample"). Standard errors
come from the Gauss-Newton covariance (H' Q^-1 H)^-1 of the exact H, not rescaled by the reduced chi-square.
"""

from __future__ import annotations

import copy
from dataclasses import asdict, dataclass, fields, replace
from functools import cached_property

import numpy as np

from ggfit.estimation.consider import (
    ANGLES,
    ConsiderAnalysis,
    angle_summary,
    attitude_columns,
    consider_analysis,
    considered_quantities,
    extended_model,
    sigma_from_covariance,
    z_columns,
)
from ggfit.estimation.diagnostics import (
    SOLUTION_WEAK_FACTOR,
    TUMBLING_DEG,
    TUMBLING_NOTE,
    implausible_warnings,
    undetermined_reasons,
    weak_geometry_warnings,
)
from ggfit.estimation.grid import Grid, build_grid
from ggfit.estimation.measurements import Readings
from ggfit.estimation.quasilinear import Quasilinearization, single_shooting_function
from ggfit.estimation.retries import DEFAULT_RETRIES, RETRIES, fit_with_retries
from ggfit.estimation.sensitivity import node_sensitivities, reading_jacobian, z_maps
from ggfit.estimation.settle import settle_function
from ggfit.estimation.shooting import INITIAL_STATES, MultipleShooting
from ggfit.estimation.solution import Method
from ggfit.io.residuals import ResidualTable
from ggfit.model.cases import Case
from ggfit.model.dynamics import N_STATES, Model, build_model
from ggfit.model.satellite import ASSUMED, Satellite
from ggfit.model.unknowns import NAMES, PAPER, SCALES, STATE_SCALES, THETA_DS, Prior, carried, names
from ggfit.model.unknowns import to_json as unknowns_json
from ggfit.simulation.integrators import Stepping
from ggfit.support.errors import GGFitError
from ggfit.support.runtime import one_blas_thread

METHODS = {m.name: m for m in (MultipleShooting(), Quasilinearization())}  # each method's default value
ALL_NINE = PAPER  # the default: alpha, d, m
ALL_TEN = (*PAPER, THETA_DS)  # with the damper spring bias (a model that carries it)
RANK_TOLERANCE = 1e-8  # singular value / largest, of H with columns in nominal scales
POOR_REDUCED_CHI2 = 3.0  # a converged fit above this is "converged but poor" (noise alone: 0.7-1.0)
SINGULAR = "failed: singular information at the solution"
UNDETERMINED = "converged but undetermined"
AMBIGUOUS = "ambiguous"
POORLY_DETERMINED = 1000.0  # Cramer-Rao sd in nominal scales above which the report warns (case I d_1: 41)


@dataclass(frozen=True)
class FitOptions:
    """What to fit and how.

    method: a method value with its settings, or a key of METHODS (its default value); unknowns: indices into the
    table of unknowns; initial_state: "steady" or "free"; retries: keys of retries.RETRIES run in turn after a
    failed start; consider: also the consider covariance; starts, starts_seed: seeded starts over the plausible
    box (multistart.py; 0: only when the fit is weak).
    """

    method: Method = METHODS["multiple-shooting"]
    unknowns: tuple = ALL_NINE
    initial_state: str = "steady"
    prior: Prior = Prior()
    retries: tuple = DEFAULT_RETRIES
    consider: bool = False
    starts: int = 0
    starts_seed: int = 1

    def __post_init__(self):
        if isinstance(self.method, str):
            object.__setattr__(self, "method", method_named(self.method))
        object.__setattr__(self, "retries", tuple(self.retries))
        unknown = [r for r in self.retries if r not in RETRIES]
        if unknown:
            raise GGFitError(f"retries must be among {', '.join(RETRIES)}, not {unknown[0]!r}")
        if self.initial_state not in INITIAL_STATES:
            raise GGFitError(f"initial state must be one of {', '.join(INITIAL_STATES)}, not {self.initial_state!r}")


def method_named(name: str, **settings) -> Method:
    """The method value named by a key of METHODS, with settings replacing its defaults (e.g. max_iter=50)."""
    if name not in METHODS:
        raise GGFitError(f"method must be one of {', '.join(METHODS)}, not {name!r}")
    known = [f.name for f in fields(METHODS[name])]
    unknown = [key for key in settings if key not in known]
    if unknown:
        raise GGFitError(f"{name} has no setting {unknown[0]!r}; its settings: {', '.join(known)}")
    return replace(METHODS[name], **settings)


@dataclass(frozen=True)
class RecordFit:
    """One record's share of a fit's result: its fitted motion and residuals."""

    case_name: str
    n_readings: int
    cost: float
    reduced_chi2: float
    residuals: np.ndarray  # normalized: (reading - prediction) / sigma
    t_s: np.ndarray  # node times
    x_nodes: np.ndarray  # (N, 8) fitted states at the nodes
    data_start: int  # index of the first node at or after the first reading
    attitude_error_deg: dict | None = None  # against a known truth (twin.attitude_error)

    def to_json(self) -> dict:
        return {"case": self.case_name, "n_readings": self.n_readings, "reduced_chi2": self.reduced_chi2,
                "attitude_error_deg": self.attitude_error_deg, "final_state": self.x_nodes[-1].tolist(),
                "final_time_s": float(self.t_s[-1])}


@dataclass(frozen=True)
class Editing:
    """The sigma editing of a fit (editing.py)."""

    edit_sigma: float | None  # k: readings beyond k x the kept RMS normalized residual are edited out; None: off
    passes: int  # refits after the warm-up fit of every reading
    edited: int  # readings edited out

    def to_json(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class FitResult:
    """An immutable fit record; change it with `dataclasses.replace`.

    Attributes (SI: rad, m, Wb m, s; z: the chosen unknowns[, each record's initial state]):
        status: "converged", or starting "converged but poor" (reduced chi-square above POOR_REDUCED_CHI2),
            "converged but undetermined", "ambiguous" (several minima) or "failed" (the method's words or SINGULAR).
        message: the method's own summary. method: a key of METHODS, with " (joint)" for several records.
        initial_state: "steady" or "free". iterations, wall_s: the method's (wall time without the covariance).
        cost: half the sum of squared normalized residuals (prior rows included).
        reduced_chi2: chi-square of the (kept) readings over (readings - len(z)). n_readings: of all records.
        selection: indices of the chosen unknowns (the table of unknowns).
        params: (n_params,) the model's parameter vector at the solution; unchosen ones at the guess.
        stderr: (n_params,) standard errors, NaN where not chosen. covariance: (nz, nz) (H' Q^-1 H)^-1 over z.
        correlation: (k, k) of the chosen unknowns.
        residuals: (reading - prediction) / sigma of all records in turn, then the prior's.
        records: a RecordFit per record. history: params after each iteration, the start first (quasilinearization).
        consider: the consider analysis (FitOptions(consider=True), a converged or poor fit), else None.
        attitude_sigma_deg: per record, (N, 3) noise-only 1-sigma (deg) of roll, pitch, yaw over its data nodes.
        warnings: what the report prints under [[Warning]], in order. retries: the retry policies that ran.
        h_from: "IPOPT's last Jacobian" (at exactly the solution) or "a fresh sweep".
        residual_tables, editing, residual_tests: sigma editing's (editing.py), else () or None.
        multistart, minima: the search of other minima (multistart.py) and the distinct minima, else None or ().
        satellite: the fitting model's satellite (None: Table 1 assumed).
    """

    status: str
    message: str
    method: str
    initial_state: str
    iterations: int
    wall_s: float
    cost: float
    reduced_chi2: float
    n_readings: int
    selection: tuple
    params: np.ndarray
    stderr: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    residuals: np.ndarray
    records: tuple
    history: tuple = ()
    consider: ConsiderAnalysis | None = None
    attitude_sigma_deg: tuple = ()
    warnings: tuple[str, ...] = ()
    retries: tuple[str, ...] = ()
    h_from: str = ""
    residual_tables: tuple[ResidualTable, ...] = ()
    editing: Editing | None = None
    multistart: dict | None = None
    minima: tuple = ()
    residual_tests: tuple = ()
    satellite: Satellite | None = None

    @property
    def converged(self) -> bool:
        return self.status == "converged"

    @property
    def poor(self) -> bool:
        """The method converged, but the cost is far above what the readings' variances predict."""
        return self.status.startswith("converged but poor")

    @property
    def undetermined(self) -> bool:
        """The method converged, but to values beyond the satellite's or with a weak geometry at the solution."""
        return self.status.startswith(UNDETERMINED)

    @property
    def ambiguous(self) -> bool:
        """Several distinct minima of nearly the same cost (multistart.py)."""
        return self.status.startswith(AMBIGUOUS)

    @property
    def solved(self) -> bool:
        """The method reached a minimum (plainly converged, poor, undetermined or ambiguous): estimates and their
        covariance describe that minimum."""
        return self.status.startswith("converged") or self.ambiguous

    @property
    def singular(self) -> bool:
        """The information at the solution is singular: the readings' limit, not the start's."""
        return self.status.startswith(SINGULAR)

    @property
    def consider_stderr(self) -> np.ndarray:
        """(n_params,) standard errors with the considered quantities (NaN without a consider analysis)."""
        if self.consider is None:
            return np.full(len(self.params), np.nan)
        return self.consider.stderr(self.selection, len(self.params))

    def attitude_sigma_summary(self) -> list:
        """Per record, mean and largest 1-sigma (deg) of roll, pitch, yaw over the data span: noise[, consider]."""
        if self.consider is not None:
            return self.consider.attitude_summary()
        return [{"noise": angle_summary(sd)} for sd in self.attitude_sigma_deg]

    @property
    def only(self) -> RecordFit:
        """The record of a one-record fit."""
        if len(self.records) != 1:
            raise GGFitError(f"a fit of {len(self.records)} records: use result.records[i]")
        return self.records[0]

    @property
    def t_s(self) -> np.ndarray:
        return self.only.t_s

    @property
    def x_nodes(self) -> np.ndarray:
        return self.only.x_nodes

    @property
    def data_start(self) -> int:
        return self.only.data_start

    @property
    def attitude_error_deg(self) -> dict | None:
        return self.only.attitude_error_deg if len(self.records) == 1 else None

    def with_attitude_errors(self, errors) -> FitResult:
        """The result with each record's attitude error against its truth (a dict per record)."""
        return replace(self, records=tuple(replace(r, attitude_error_deg=e) for r, e in zip(self.records, errors)))

    def to_json(self) -> dict:
        """The record as JSON; `parameters` and `stderr` come from the table of unknowns (unknowns.to_json)."""
        one = self.records[0] if len(self.records) == 1 else None
        return {"status": self.status, "message": self.message, "method": self.method,
                "initial_state": self.initial_state, "iterations": self.iterations, "wall_s": self.wall_s,
                "cost": self.cost, "reduced_chi2": self.reduced_chi2, "n_readings": self.n_readings,
                "unknowns": names(self.selection), "parameters": unknowns_json(self.params, len(self.params)),
                "stderr": unknowns_json(self.stderr, len(self.params)), "correlation": self.correlation.tolist(),
                "final_state": None if one is None else one.x_nodes[-1].tolist(),
                "final_time_s": None if one is None else float(one.t_s[-1]),
                "attitude_error_deg": None if one is None else one.attitude_error_deg,
                "warnings": list(self.warnings), "attitude_sigma_deg": self.attitude_sigma_summary(),
                "consider": None if self.consider is None else self._consider_json(),
                "records": [r.to_json() for r in self.records]}

    def _consider_json(self) -> dict:
        """The consider block: quantities and their 1-sigma (display units), stderr, d estimate / d c (SI)."""
        c, k = self.consider, len(self.selection)
        return {"quantities": [{"name": q.name, "sigma": q.sigma * q.factor, "unit": q.unit} for q in c.quantities],
                "stderr": unknowns_json(self.consider_stderr, len(self.params)),
                "sensitivity_si": c.sensitivity[:k].tolist(), "sigma_si": c.sigmas.tolist(),
                "largest": {NAMES[i]: [[n, v] for n, v in top] for i, top in zip(self.selection, c.largest(k))}}


def _check_finite_reference(nodes) -> None:
    """Refuse a reference motion gone non-finite: the fit's fixed steps cannot follow it from the equilibrium."""
    if not all(np.all(np.isfinite(x)) for x in nodes):
        raise GGFitError("the fitting model's motion from its equilibrium is not finite: its fixed Runge-Kutta steps "
                         "cannot follow it, so far from a gravity-gradient libration are this orbit and satellite")


@dataclass(frozen=True)
class RecordProblem:
    """One record's problem as the fit builds it: model, readings, node grid, and its CasADi functions (built on
    first use)."""

    model: Model
    readings: Readings
    grid: Grid
    settle_orbits: float
    selection: tuple
    initial_state: str
    stepping: Stepping

    @classmethod
    def build(cls, model: Model, readings: Readings, options: FitOptions) -> RecordProblem:
        opts = options.method
        return cls(model, readings, build_grid(model.case, readings), opts.settle_orbits, tuple(options.unknowns),
                   options.initial_state, opts.stepping)

    def on(self, readings: Readings) -> RecordProblem:
        """This problem on other readings of the same times and instruments: the functions it has built are kept,
        since they depend on that layout alone."""
        def layout(of: Readings) -> list:
            return [(g.key, g.t_s.tobytes()) for g in of.groups]

        if layout(readings) != layout(self.readings):
            raise GGFitError("other readings for a built fit must have its times and instruments")
        problem = copy.copy(self)  # the cached functions come along in its __dict__
        object.__setattr__(problem, "readings", readings)
        return problem

    @cached_property
    def settled(self):
        """settled(params) -> x at the first reading (casadi Function)."""
        return settle_function(self.model, float(self.readings.times[0]), self.settle_orbits, self.stepping)

    @cached_property
    def settled_jac(self):
        """settled_jac(params) -> (x, dx/dparams)."""
        return settle_function(self.model, float(self.readings.times[0]), self.settle_orbits, self.stepping,
                               jacobian=True)

    @cached_property
    def sim(self):
        """sim(x0, params) -> (node states 8 x N, predicted readings)."""
        return single_shooting_function(self.model, self.grid, self.readings, self.stepping)

    def reference(self, params: np.ndarray) -> np.ndarray:
        """Node states (N, 8) of the model with params, settled from its equilibrium."""
        x0 = np.array(self.settled(params)).ravel()
        return np.array(self.sim(x0, params)[0]).T

    def predicted(self, params: np.ndarray) -> np.ndarray:
        """The predicted scalar readings (rad) of the model with params, settled from its equilibrium."""
        x0 = np.array(self.settled(params)).ravel()
        return np.array(self.sim(x0, params)[1]).ravel()

    def jacobian(self, x_nodes: np.ndarray, params: np.ndarray, kept=None, sigmas=None) -> np.ndarray:
        """Weighted exact H (M x nz) over z = chosen unknowns (SI) [, this record's initial state]; kept: (A, B[,
        dx0/dparams]) at exactly these nodes and params; sigmas: the fit's weights (default the record's own)."""
        sens = self.sensitivities(x_nodes, params, kept)
        sigmas = self.readings.stacked()[1] if sigmas is None else np.asarray(sigmas)
        return reading_jacobian(self.model, self.grid, self.readings, x_nodes, sens) / sigmas[:, None]

    def sensitivities(self, x_nodes: np.ndarray, params: np.ndarray, kept=None) -> np.ndarray:
        """(N, 8, nz) exact derivatives of the node states over z = chosen unknowns [, initial state]; kept as in
        `jacobian`."""
        dx0_dp = None
        if self.initial_state == "steady":
            dx0_dp = np.array(self.settled_jac(params)[1] if kept is None else kept[2])
        jacobians = None if kept is None else kept[:2]
        dx0, dp = z_maps(self.selection, self.initial_state, dx0_dp, self.model.n_unknowns)
        return node_sensitivities(self.model, self.grid, x_nodes, params, dx0, dp, self.stepping, jacobians)


class Fitter:
    """A fit built once for one or more records (models and readings: one of each, or equal-length sequences),
    unknowns and method; call `run` for each data set."""

    def __init__(self, models, readings, options: FitOptions = FitOptions()):
        models = [models] if isinstance(models, Model) else list(models)
        readings = [readings] if isinstance(readings, Readings) else list(readings)
        if not models or len(models) != len(readings):
            raise GGFitError(
                f"a fit needs one readings per model and at least one record, got {len(models)} and {len(readings)}")
        n_params = models[0].n_unknowns
        if any(m.n_unknowns != n_params for m in models):
            raise GGFitError("the records' models must carry the same unknowns")
        self.options = options
        self.selection = tuple(options.unknowns)
        if self.selection and max(self.selection) >= n_params:
            missing = [NAMES[i] for i in self.selection if i >= n_params]
            raise GGFitError(f"unknowns {', '.join(missing)} chosen, but the model does not carry them: "
                             "build it with fitting_model(case, unknowns=...)")
        self.method = options.method
        if len(models) > 1 and not self.method.joint:
            raise GGFitError("a joint fit of several records is solved by multiple shooting only")
        self.records = tuple(RecordProblem.build(m, r, options) for m, r in zip(models, readings))
        self.n_params = n_params

    @classmethod
    def from_pairs(cls, pairs, options: FitOptions = FitOptions()) -> Fitter:
        """From [(model, readings), ...]."""
        pairs = list(pairs)
        return cls([m for m, _ in pairs], [r for _, r in pairs], options)

    def with_readings(self, readings) -> Fitter:
        """The same fit on other readings (one per record) of the same times and instruments, its problem and the
        functions built so far shared: a campaign's next seed."""
        fitter = copy.copy(self)
        fitter.records = tuple(r.on(own) for r, own in zip(self.records, readings, strict=True))
        return fitter

    @cached_property
    def problem(self):
        """The method's problem, built on first use."""
        return self.method.build(self.records, self.selection, self.options.initial_state, self.options.prior)

    def reference(self, params) -> list:
        """Node states (N, 8) per record of the models with params, settled from their equilibrium."""
        return [r.reference(np.asarray(params, dtype=float)) for r in self.records]

    def jacobian(self, x_nodes, params, kept=None, sigmas=None) -> np.ndarray:
        """Weighted exact H of all readings over z = (chosen unknowns[, x0 of each record]); x_nodes: (N, 8) per
        record (one array for a one-record fit); kept and sigmas: per record, as in RecordProblem.jacobian."""
        x_nodes = [x_nodes] if isinstance(x_nodes, np.ndarray) else list(x_nodes)
        kept = [None] * len(self.records) if kept is None else kept
        sigmas = [None] * len(self.records) if sigmas is None else sigmas
        blocks = [r.jacobian(x, params, kj, sj) for r, x, kj, sj in zip(self.records, x_nodes, kept, sigmas)]
        if self.options.initial_state == "steady" or len(blocks) == 1:
            return np.vstack(blocks)
        k, n = len(self.selection), len(blocks)
        return np.vstack([np.hstack([b[:, :k], np.zeros((len(b), N_STATES * i)), b[:, k:],
                                     np.zeros((len(b), N_STATES * (n - 1 - i)))]) for i, b in enumerate(blocks)])

    def nominal_scales(self) -> np.ndarray:
        free = self.options.initial_state == "free"
        return np.r_[SCALES[list(self.selection)], np.tile(STATE_SCALES, len(self.records)) if free else []]

    def z_names(self) -> list[str]:
        labels = names(self.selection)
        if self.options.initial_state == "free":
            several = len(self.records) > 1
            for k in range(len(self.records)):
                labels += [f"x0_{i}" + (f"_{k + 1}" if several else "") for i in range(N_STATES)]
        return labels

    def prior_rows(self) -> np.ndarray | None:
        """The prior's information rows over z in SI columns (1/sigma at its unknown), or None."""
        prior = self.options.prior
        if not prior.index:
            return None
        rows = np.zeros((len(prior.index), len(self.nominal_scales())))
        for r, (i, sd) in enumerate(zip(prior.index, prior.sigma)):
            if i in self.selection:
                rows[r, self.selection.index(i)] = 1.0 / sd
        return rows

    def information(self, x_nodes, params, kept=None, sigmas=None) -> np.ndarray:
        """H with the prior's rows below it, SI columns."""
        h = self.jacobian(x_nodes, params, kept, sigmas)
        prior = self.prior_rows()
        return h if prior is None else np.vstack([h, prior])

    def check_observable(self, x_nodes, params, kept=None, sigmas=None) -> list[str]:
        """Refuse a fit whose unknowns the readings cannot separate, naming the unobservable directions.

        Returns warnings for unknowns barely observable (a Cramer-Rao sd at the guess above POORLY_DETERMINED
        nominal scales) and for the weak geometry in physical units (diagnostics.py).
        """
        h = self.information(x_nodes, params, kept, sigmas) * self.nominal_scales()[None, :]
        if not np.all(np.isfinite(h)):
            bad = sorted({self.z_names()[j] for j in np.nonzero(~np.all(np.isfinite(h), axis=0))[0]})
            raise GGFitError(f"the readings' sensitivities to {', '.join(bad[:4])}{' ...' if len(bad) > 4 else ''} "
                             "are not finite at the guess")
        _, s, vt = np.linalg.svd(h, full_matrices=False)
        weak = s < RANK_TOLERANCE * s[0]
        labels = self.z_names()
        if np.any(weak):
            directions = [" ".join(f"{row[i]:+.2f} {labels[i]}" for i in np.argsort(-np.abs(row))[:3]
                                   if abs(row[i]) > 0.05) for row in vt[weak]]
            raise GGFitError(f"unknowns not observable from these readings (rank {int(np.sum(~weak))} of {len(s)}); "
                             "unobservable directions: " + "; ".join(directions))
        cov_nominal = vt.T @ np.diag(1.0 / s**2) @ vt
        sd_nominal = np.sqrt(np.diag(cov_nominal))
        scales = self.nominal_scales()
        return [f"{labels[i]} is barely determined by these readings: Cramer-Rao sd {sd_nominal[i]:.3g} nominal scales "
                f"at the guess" for i in range(len(self.selection)) if sd_nominal[i] > POORLY_DETERMINED
                ] + weak_geometry_warnings(cov_nominal * np.outer(scales, scales), self.selection)

    def starting_nodes(self, guess) -> tuple[list, str | None]:
        """Node states to start from, and a note when they are not the guess's own motion.

        A wide guess can make the assumed satellite tumble and its sensitivities explode (the guess's fault, not
        the readings'): beyond TUMBLING_DEG the nodes and the observability test start from the zero-guess reference.
        """
        own = self.reference(guess)
        peak_deg = max(float(np.degrees(np.max(np.abs(x[:, :3])))) for x in own)
        if not np.any(guess):
            _check_finite_reference(own)
        if peak_deg <= TUMBLING_DEG or not np.any(guess):
            return own, None
        zero = self.reference(np.zeros(self.n_params))
        _check_finite_reference(zero)
        return zero, (
            f"{TUMBLING_NOTE} (largest attitude angle {peak_deg:.0f} deg > {TUMBLING_DEG:g} deg): "
            "the nodes start from the zero-guess reference and the observability test is made there")

    def run(self, data=None, guess=None, check: bool = True, values=None, sigmas=None) -> FitResult:
        """Fit from the guess, then by the retry policies of FitOptions.retries; data = [(values, sigmas)] per
        record (default: the records' own; values, sigmas for one record)."""
        if data is None:
            data = [r.readings.stacked() for r in self.records]
            if values is not None or sigmas is not None:
                own_values, own_sigmas = data[0]
                data = [(own_values if values is None else values, own_sigmas if sigmas is None else sigmas)]
        guess = np.zeros(self.n_params) if guess is None else np.asarray(guess, dtype=float)
        with one_blas_thread():
            return fit_with_retries(self, data, guess, check, self.options.retries)

    def start(self, data, guess: np.ndarray, check: bool = True) -> FitResult:
        """One start of the method from the guess, with its covariance and warnings (no retry)."""
        x_refs, start_note = self.starting_nodes(guess)
        at = guess if start_note is None else np.zeros(self.n_params)
        kept = None  # multiple shooting: the test at the guess reads IPOPT's first sweep
        if check and start_note is None:
            kept = self.method.start_jacobians(self.problem, data, guess, x_refs)
        warnings = [] if start_note is None else [start_note]
        sigmas = [s for _, s in data]
        warnings += self.check_observable(x_refs, at, kept, sigmas) if check else []
        solution = self.method.solve(self.problem, data, guess, x_refs)
        h = self.information(list(solution.x_nodes), solution.params, solution.jacobians, sigmas)
        cov, stderr, corr = gauss_newton_covariance(h, self.selection, self.n_params)
        n_read = sum(r.readings.count for r in self.records)
        chi2 = float(np.sum(solution.residuals[:n_read] ** 2))
        reduced_chi2 = chi2 / max(n_read - h.shape[1], 1)
        singular = information_singular(h, self.nominal_scales())
        reasons = undetermined_reasons(solution.params, cov, self.selection)
        status = fit_status(solution, reduced_chi2, stderr[list(self.selection)], singular, reasons)
        if status.startswith("converged but poor"):
            warnings = [*warnings, f"{status}: a local minimum or a model that cannot explain the readings"]
        warnings = [*warnings, *implausible_warnings(solution.params, stderr, self.selection)]
        if solution.converged:
            warnings += weak_geometry_warnings(cov, self.selection, "at the solution", SOLUTION_WEAK_FACTOR)
        result = FitResult(status=status, message=solution.message,
                           method=self.method.name + (" (joint)" if len(self.records) > 1 else ""),
                           initial_state=self.options.initial_state, iterations=solution.iterations,
                           wall_s=solution.wall_s, cost=solution.cost, reduced_chi2=reduced_chi2, n_readings=n_read,
                           selection=self.selection, params=solution.params, stderr=stderr, covariance=cov,
                           correlation=corr, residuals=solution.residuals, records=self._record_fits(solution),
                           history=solution.history, warnings=tuple(warnings),
                           h_from="a fresh sweep" if solution.jacobians is None else "IPOPT's last Jacobian",
                           satellite=self.records[0].model.satellite)
        if status.startswith("converged"):
            result = self._with_uncertainty(result, solution, h, sigmas)
        return result

    @cached_property
    def consider_built(self):
        """The considered quantities, and (selection, carried length, records) of the records rebuilt by models that
        also carry the considered rows (held at zero); once per Fitter."""
        quantities = considered_quantities(self.records[0].model.satellite, self.selection,
                                           [r.readings for r in self.records])
        selection = tuple(sorted(set(self.selection) | {q.row for q in quantities if q.row is not None}))
        options = replace(self.options, unknowns=selection)
        records = tuple(RecordProblem.build(extended_model(r.model), r.readings, options) for r in self.records)
        return quantities, (selection, records[0].model.n_unknowns, records)

    def _with_uncertainty(self, result: FitResult, solution, h: np.ndarray, sigmas) -> FitResult:
        """The result with the fitted attitude's 1-sigma over the data span, and the consider analysis if asked."""
        if self.options.consider:
            quantities, built = self.consider_built
            analysis = consider_analysis(self, list(solution.x_nodes), solution.params, h, result.covariance,
                                         sigmas, quantities, built)
            return replace(result, consider=analysis,
                           attitude_sigma_deg=tuple(b["noise"] for b in analysis.attitude_sigma_deg))
        kept = [None] * len(self.records) if solution.jacobians is None else solution.jacobians
        bands, cov = [], result.covariance
        for i, (record, x, kj) in enumerate(zip(self.records, solution.x_nodes, kept)):
            sens = record.sensitivities(x, solution.params, kj)[record.grid.data_start:]
            pairs = z_columns(self.selection, self.selection, i if self.options.initial_state == "free" else None)
            bands.append(sigma_from_covariance(attitude_columns(sens, pairs, cov.shape[0]), cov))
        return replace(result, attitude_sigma_deg=tuple(bands))

    def _record_fits(self, solution) -> tuple:
        k = len(self.selection)
        own = k + (N_STATES if self.options.initial_state == "free" else 0)
        out, start = [], 0
        for record, x in zip(self.records, solution.x_nodes):
            m = record.readings.count
            r = solution.residuals[start:start + m]
            out.append(RecordFit(record.model.case.name, m, 0.5 * float(r @ r), float(r @ r) / max(m - own, 1), r,
                                 record.grid.t_s, x, record.grid.data_start))
            start += m
        if len(out) == 1:  # the one record's residuals include the prior's rows, as the fit's
            out[0] = replace(out[0], residuals=solution.residuals)
        return tuple(out)


def fit_status(solution, reduced_chi2: float, chosen_stderr, singular: bool, undetermined) -> str:
    """"converged" only if the method converged, the information at the solution is not singular (`singular`, or a
    chosen standard error not positive and finite), the reduced chi-square is at most POOR_REDUCED_CHI2 and
    `undetermined` (diagnostics.undetermined_reasons) is empty."""
    if not solution.converged:
        return f"failed: {solution.status}"
    sd = np.asarray(chosen_stderr, dtype=float)
    if singular or not np.all(np.isfinite(sd) & (sd > 0.0)):
        return f"{SINGULAR} (unknowns run off; give a prior or a guess)"
    if not reduced_chi2 <= POOR_REDUCED_CHI2:
        return f"converged but poor: reduced chi-square {reduced_chi2:.3g} > {POOR_REDUCED_CHI2:g}"
    if undetermined:
        return f"{UNDETERMINED}: " + "; ".join(undetermined)
    return "converged"


def information_singular(h: np.ndarray, scales: np.ndarray) -> bool:
    """The weighted H in nominal scales has a singular value below RANK_TOLERANCE of its largest: unknowns that ran
    off to where the readings no longer see them (a finite stderr does not show it)."""
    s = np.linalg.svd(h * scales[None, :], compute_uv=False)
    return not (np.all(np.isfinite(s)) and s[-1] >= RANK_TOLERANCE * s[0])


def gauss_newton_covariance(h: np.ndarray, selection, n_params: int):
    """(H'H)^-1 of the weighted H over z, stderr (n_params, NaN where not chosen) and the correlation of the chosen
    unknowns. A singular H'H gives NaN, not an error."""
    try:
        cov = np.linalg.inv(h.T @ h)
    except np.linalg.LinAlgError:
        cov = np.full((h.shape[1], h.shape[1]), np.nan)
    k = len(selection)
    sd = np.sqrt(np.clip(np.diag(cov), 0, None))
    stderr = np.full(n_params, np.nan)
    stderr[list(selection)] = sd[:k]
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero sd (a tumbling failed fit): NaN correlation
        return cov, stderr, cov[:k, :k] / np.outer(sd[:k], sd[:k])


def fitting_model(case: Case, satellite: Satellite | None = None, damper_bias: bool = False, unknowns=None) -> Model:
    """Table 1 assumed (or the given satellite) carrying the nine unknowns and the optional ones `unknowns` chooses
    (or theta_ds with damper_bias)."""
    n_params = max(carried(() if unknowns is None else unknowns), THETA_DS + 1 if damper_bias else 0)
    return build_model(ASSUMED if satellite is None else satellite, case, n_params=n_params)


def fitting_model_for(case: Case, params, satellite: Satellite | None = None) -> Model:
    """The fitting model of `satellite` (default Table 1 assumed) that takes this parameter vector (its length
    names the optional unknowns)."""
    return fitting_model(case, satellite, unknowns=tuple(range(len(params))))


__all__ = ["ALL_NINE", "ALL_TEN", "ANGLES", "METHODS", "Editing", "FitOptions", "FitResult", "Fitter", "RecordFit",
           "RecordProblem", "fitting_model", "fitting_model_for", "gauss_newton_covariance", "method_named"]
