"""Joint fits: several records in different sun-orbit geometries sharing the nine unknowns.

TN D-5592, figure 8: 50 observations at Omega = 60 deg and 50 at Omega = 0 "analyzed as one
data sample". Each record keeps its own geometry, node grid and initial state (steady: its own
settled motion; free: its own eight states); the unknowns alpha, d, m are shared. The problem is
one multiple-shooting NLP (`shooting.build_joint_problem`); the covariance is that of the stacked
exact H of the records.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .dynamics import ALL_UNKNOWN_NAMES, N_STATES
from .errors import GGFitError
from .fit import FitOptions, FitResult, Fitter, gauss_newton_covariance
from .shooting import Record, build_joint_problem, solve


@dataclass(frozen=True)
class JointResult:
    """The shared estimate and, per record, a FitResult with that record's own fitted motion."""

    status: str
    message: str
    iterations: int
    wall_s: float
    cost: float
    reduced_chi2: float
    n_readings: int
    selection: tuple
    params: np.ndarray  # (9,) SI, or (10,) with theta_ds
    stderr: np.ndarray  # same shape, SI, NaN where not estimated
    covariance: np.ndarray  # over z = chosen unknowns [, each record's eight initial states]
    correlation: np.ndarray
    parts: tuple  # FitResult per record, sharing params, stderr and covariance of the unknowns

    @property
    def converged(self) -> bool:
        return self.status == "converged"


class JointFitter:
    """Build once for a list of (model, readings) pairs; `run` fits them together."""

    def __init__(self, pairs, options: FitOptions = FitOptions()):
        if len(pairs) < 1:
            raise GGFitError("a joint fit needs at least one record")
        if options.method != "multiple-shooting":
            raise GGFitError("joint fits are solved by multiple shooting only")
        self.options = options
        self.fitters = [Fitter(model, readings, options) for model, readings in pairs]
        self.selection = tuple(options.unknowns)
        records = [Record(f.model, f.grid, f.readings) for f in self.fitters]
        self.problem = build_joint_problem(records, self.selection, options.initial_state, options.prior, options.shooting)

    def jacobian(self, x_nodes_all, params, kept=None) -> np.ndarray:
        """Weighted exact H of all readings over z = (chosen unknowns[, x0 of each record])."""
        k = len(self.selection)
        kept = [None] * len(self.fitters) if kept is None else kept
        blocks = [f.jacobian(x, params, kj) for f, x, kj in zip(self.fitters, x_nodes_all, kept)]
        if self.options.initial_state == "steady":
            return np.vstack(blocks)
        n = len(blocks)
        out = np.zeros((sum(b.shape[0] for b in blocks), k + N_STATES * n))
        row = 0
        for i, b in enumerate(blocks):
            rows = slice(row, row + b.shape[0])
            out[rows, :k] = b[:, :k]
            out[rows, k + N_STATES * i: k + N_STATES * (i + 1)] = b[:, k:]
            row += b.shape[0]
        return out

    def run(self, data=None, p_guess=None, check: bool = True) -> JointResult:
        """Fit all records; data = [(values, sigmas)] per record (default: the records' own)."""
        p_guess = np.zeros(self.fitters[0].model.n_unknowns) if p_guess is None else np.asarray(p_guess, dtype=float)
        data = [f.readings.stacked() for f in self.fitters] if data is None else data
        x_refs = [f.reference(p_guess) for f in self.fitters]
        if check:
            self._check_observable(x_refs, p_guess)
        big_p = self.problem.pack_joint([(v, s, x) for (v, s), x in zip(data, x_refs)], p_guess)
        raw = solve(self.problem, big_p)
        ok = raw.success and raw.max_gap < 1e-6
        status = "converged" if ok else f"failed: {raw.status}"
        h = self.jacobian(raw.x_nodes_all, raw.params, raw.interval_jacobians)
        prior_rows = self.fitters[0]._prior_information_rows()
        if prior_rows is not None:
            pad = np.zeros((prior_rows.shape[0], h.shape[1]))
            pad[:, : len(self.selection)] = prior_rows[:, : len(self.selection)] / self.fitters[0].nominal_scales()[None, : len(self.selection)]
            h = np.vstack([h, pad])
        cov, stderr, corr = gauss_newton_covariance(h, self.selection, self.fitters[0].model.n_unknowns)
        k = len(self.selection)
        n_read = sum(f.readings.count for f in self.fitters)
        chi2 = float(np.sum(raw.residuals[:n_read] ** 2))
        parts, start = [], 0
        for i, (f, x) in enumerate(zip(self.fitters, raw.x_nodes_all)):
            m = f.readings.count
            own = np.arange(k) if self.options.initial_state == "steady" else np.r_[np.arange(k), k + N_STATES * i + np.arange(N_STATES)]
            r = raw.residuals[start:start + m]
            parts.append(FitResult(
                status=status, message=f"part {i + 1} of a joint fit", method="multiple-shooting (joint)", initial_state=self.options.initial_state,
                iterations=raw.iterations, wall_s=raw.wall_s, cost=0.5 * float(r @ r), reduced_chi2=float(r @ r) / max(m - len(own), 1), n_readings=m,
                selection=self.selection, params=raw.params, stderr=stderr, covariance=cov[np.ix_(own, own)], correlation=corr,
                residuals=r, t_s=f.grid.t_s, x_nodes=x, data_start=f.grid.data_start,
            ))
            start += m
        return JointResult(
            status=status, message=f"IPOPT: {raw.status}; largest gap {raw.max_gap:.2e} (scaled)", iterations=raw.iterations, wall_s=raw.wall_s,
            cost=raw.cost, reduced_chi2=chi2 / max(n_read - h.shape[1], 1), n_readings=n_read, selection=self.selection,
            params=raw.params, stderr=stderr, covariance=cov, correlation=corr, parts=tuple(parts),
        )

    def _check_observable(self, x_refs, p_guess) -> None:
        h = self.jacobian(x_refs, p_guess)
        scales = np.r_[self.fitters[0].nominal_scales()[: len(self.selection)], np.tile(self.fitters[0].nominal_scales()[len(self.selection):], len(self.fitters))]
        _, s, _ = np.linalg.svd(h * scales[None, :], full_matrices=False)
        if s[-1] < 1e-8 * s[0]:
            names = [ALL_UNKNOWN_NAMES[i] for i in self.selection]
            raise GGFitError(f"unknowns not observable from these records together (rank {int(np.sum(s >= 1e-8 * s[0]))} of {len(s)}; unknowns {', '.join(names)})")


def with_truth_error(result: JointResult, truths) -> JointResult:
    """Attach each part's attitude error against its truth (states at its data nodes)."""
    from .fit import attitude_error

    parts = tuple(replace(p, attitude_error_deg=attitude_error(p, t)) for p, t in zip(result.parts, truths))
    return replace(result, parts=parts)
