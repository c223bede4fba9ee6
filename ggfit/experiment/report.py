"""Rendering of fit results: a text report in the manner of lmfit's fit_report."""

from __future__ import annotations

import math
import numbers
from itertools import combinations

import numpy as np

from ggfit.estimation.fit import ANGLES, FitResult
from ggfit.experiment.status_report import status_lines
from ggfit.io.checks import labelled, shown
from ggfit.io.residuals import statistics_report
from ggfit.model.unknowns import UNKNOWNS
from ggfit.support.errors import GGFitError

MIN_CORRELATION = 0.5  # the default |C| from which `ggfit fit --min-correlation` lists a pair


def _error_cells(e: dict, key: str) -> str:
    return ", ".join(f"{e[key][n]:.4f}" for n in ANGLES)


def degrees_of_freedom(result: FitResult) -> int:
    """Kept readings less the estimated quantities (chosen unknowns[, initial states]): the reduced chi-square's
    denominator."""
    edited = result.editing.edited if result.editing is not None else 0
    return result.n_readings - edited - int(np.shape(result.covariance)[0])


def readings_count(values: int, tables=()) -> int | None:
    """The readings as observe counts them (one per time, instrument and head; a sun or horizon reading is two of
    the `values` fitted), from the residual tables of those values; None without them."""
    if not tables or sum(len(t.component) for t in tables) != values:
        return None
    return int(sum(np.sum(np.asarray(t.component) == 1) for t in tables))


def readings_text(values: int, tables=(), unit: str = " readings") -> str:
    """'70 readings (140 values)', or '140 values' when the readings are not known (`readings_count`)."""
    readings = readings_count(values, tables)
    return f"{values} values" if readings is None else f"{readings}{unit} ({values} values)"


def _truth_vector(n: int):
    """A check: the true unknowns, n finite numbers in SI (as FitResult.params)."""

    def check(value) -> np.ndarray:
        try:
            vector = np.asarray(value, dtype=float).ravel()
        except (TypeError, ValueError):
            raise GGFitError(f"expected {n} numbers in SI, as FitResult.params, got {shown(value)}") from None
        if vector.size != n or not np.all(np.isfinite(vector)):
            raise GGFitError(f"expected {n} finite numbers in SI, as FitResult.params, got {shown(value)}")
        return vector

    return check


def fit_report(result: FitResult, truth=None, min_correlation: float = MIN_CORRELATION, satellite: str | None = None,
               truth_satellite: str | None = None, epochs=()) -> str:
    """The fit's text report: estimates +- stderr (and consider sd) in display units, correlations with |C| >=
    min_correlation, chi-square, the attitude's 1-sigma and, with a truth, its error; per record for a joint fit.
    satellite, truth_satellite: how the fitting satellite and the simulated truth are named, when known; epochs:
    each record's UTC epoch text, or None where undated."""
    if not isinstance(result, FitResult):
        raise GGFitError(f"fit_report: expected a FitResult (a TwinFit's .result; a TwinFit's own report is its "
                         f"summary()), got {type(result).__name__}")
    if isinstance(min_correlation, bool) or not (isinstance(min_correlation, numbers.Real)
                                                 and 0.0 <= min_correlation <= 1.0):
        raise GGFitError(f"min_correlation: expected a number in 0..1, got {shown(min_correlation)}")
    if truth is not None:
        truth = labelled("truth", _truth_vector(len(result.params)), truth)
    named = [f"    case              = {', '.join(r.case_name for r in result.records)}"]
    named += [f"    epoch             = {', '.join(e or 'none' for e in epochs)}"] if any(epochs) else []
    named += [f"    satellite         = {satellite}"] if satellite else []
    named += [f"    truth satellite   = {truth_satellite}"] if truth_satellite else []
    lines = [
        "[[Fit]]", *named, f"    method            = {result.method} (initial state: {result.initial_state})",
        f"    status            = {result.status}", f"    message           = {result.message}",
        f"    iterations        = {result.iterations}", f"    wall time         = {result.wall_s:.3f} s",
        f"    readings          = {readings_text(result.n_readings, result.residual_tables, '')}",
        f"    degrees of freedom= {degrees_of_freedom(result)} (kept values less estimated quantities)",
        f"    chi-square        = {2 * result.cost:.4f}",
        f"    reduced chi-square= {result.reduced_chi2:.4f}", "[[Unknowns]]",
    ]
    consider_sd = result.consider_stderr
    for u in UNKNOWNS[: len(result.params)]:
        value = result.params[u.index] * u.factor
        if u.index in result.selection and result.solved:
            text = f"    {u.name:<8} = {value: .5g} +/- {result.stderr[u.index] * u.factor:.3g} {u.unit}"
            if math.isfinite(consider_sd[u.index]):
                text += f" (consider +/- {consider_sd[u.index] * u.factor:.3g})"
        elif u.index in result.selection:
            text = f"    {u.name:<8} = {value: .5g} {u.unit} (where the solver stopped)"
        else:
            text = f"    {u.name:<8} = {value: .5g} {u.unit} (fixed)"
        if truth is not None:
            text += f"  (truth {truth[u.index] * u.factor: .5g})"
        lines.append(text)
    names = [UNKNOWNS[i].name for i in result.selection]
    pairs = [(abs(c), names[a], names[b], c) for a, b in combinations(range(len(names)), 2)
             if result.solved and math.isfinite(c := result.correlation[a, b]) and abs(c) >= min_correlation]
    lines.append(f"[[Correlations]] (|C| >= {min_correlation:g})")
    for _, na, nb, c in sorted(pairs, reverse=True):
        lines.append(f"    C({na}, {nb}) = {c:+.4f}")
    if not pairs:
        lines.append("    none" if result.solved else "    not computed: the fit did not converge")
    if result.solved and result.consider is not None:
        lines += _consider_lines(result)
    if result.solved:
        lines += _attitude_sigma_lines(result)
    for warning in result.warnings:
        lines.append(f"[[Warning]] {warning}")
    if len(result.records) > 1:
        lines.append("[[Records]]")
        for k, r in enumerate(result.records):
            own = result.residual_tables[k:k + 1] if len(result.residual_tables) == len(result.records) else ()
            line = (f"    case {r.case_name}: {readings_text(r.n_readings, own)}, "
                    f"reduced chi-square {r.reduced_chi2:.4f}")
            if r.attitude_error_deg:
                e = r.attitude_error_deg
                rms, top = _error_cells(e, "rms"), _error_cells(e, "max")
                line += f", attitude error rms (roll, pitch, yaw) {rms} deg, max {top} deg"
            lines.append(line)
    elif result.attitude_error_deg:
        e = result.attitude_error_deg
        lines.append("[[Attitude error against the truth over the data span]] (deg)")
        lines.append("              roll     pitch    yaw")
        for key in ("rms", "max"):
            lines.append(f"    {key:<6}  " + "  ".join(f"{e[key][n]:.4f}" for n in ANGLES))
    if result.residual_tables:
        lines.append(statistics_report(result.residual_tables))
    lines += status_lines(result)
    return "\n".join(lines)


def _consider_lines(result: FitResult) -> list:
    """The three largest considered contributors to each unknown's consider sd (its own display unit)."""
    c = result.consider
    lines = [(f"[[Consider]] {len(c.quantities)} quantities held fixed at their a priori 1-sigma (the satellite's "
             "[tolerances]); largest shares of each sd")]
    for i, top in zip(result.selection, c.largest(len(result.selection))):
        u = UNKNOWNS[i]
        lines.append(f"    {u.name:<8}: " + ", ".join(f"{name} {v * u.factor:.3g}" for name, v in top) + f" {u.unit}")
    return lines


def _attitude_sigma_lines(result: FitResult) -> list:
    """Mean and largest 1-sigma of the fitted roll, pitch, yaw over each record's data span (deg)."""
    lines = []
    for k, bands in enumerate(result.attitude_sigma_summary()):
        label = f" (case {result.records[k].case_name})" if len(result.records) > 1 else ""
        lines.append(f"[[Fitted attitude 1-sigma over the data span]]{label} (deg)")
        lines.append("                       roll     pitch    yaw")
        for kind, stats in bands.items():
            for key in ("mean", "max"):
                lines.append(f"    {kind + ' ' + key:<17}  " + "  ".join(f"{stats[key][n]:.4f}" for n in ANGLES))
    return lines

