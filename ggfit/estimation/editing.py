"""Sigma editing of outliers, as batch least-squares estimators do it (GMAT's OLSE, Orekit's outlier filter).

After a warm-up fit of every reading (searched for other minima when weak, multistart.py), a reading whose
normalized residual exceeds k times the RMS of the kept ones is edited out (its sigma times EDITED_SIGMA_FACTOR)
and the fit repeated, every reading judged again, until the edited set settles. An undetermined or ambiguous
fit, or one that reached no minimum where the fit is weak, is not edited: editing cannot tell outliers from a
wrong minimum there.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ggfit.estimation.fit import Editing, FitResult, Fitter
from ggfit.estimation.multistart import explore_minima, is_weak
from ggfit.estimation.residual_tests import head_tests
from ggfit.io import checks
from ggfit.io.residuals import ResidualTable
from ggfit.support.progress import Progress

DEFAULT_EDIT_SIGMA = 3.0  # k: GMAT's OLSEMultiplicativeConstant default
EDITED_SIGMA_FACTOR = 1e6  # an edited reading's weight falls by 1e12: out of the fit, still predicted
MAX_EDIT_PASSES = 10  # refits after the warm-up before giving up on a settled set
MIN_KEPT_FRACTION = 0.5  # editing that would keep fewer of the readings' values fails: the k is too small


def kept_floor(n_values: int, n_z: int) -> int:
    """The fewest values sigma editing may keep: half the record's, and never fewer than the fit's unknowns."""
    return max(math.ceil(MIN_KEPT_FRACTION * n_values), n_z)


def not_editable(result: FitResult) -> bool:
    """Editing cannot tell outliers from a wrong model on an undetermined or ambiguous fit, nor on one that reached
    no minimum where the fit is weak (multistart.is_weak: e.g. an end beyond the satellite's values)."""
    return result.undetermined or result.ambiguous or (not result.solved and is_weak(result))


def _tables(fitter: Fitter, result: FitResult, used_sigmas, edited, reason: str = "edited") -> tuple:
    tables = []
    for record, fit, sig_used, mask in zip(fitter.records, result.records, used_sigmas, edited):
        normalized = np.asarray(fit.residuals[:record.readings.count]) * sig_used / record.readings.stacked()[1]
        tables.append(ResidualTable.build(record.readings, normalized, mask, reason))
    return tuple(tables)


def _with_tables(result: FitResult, fitter: Fitter, tables, passes: int, k) -> FitResult:
    """The result with its residual tables, and chi-square over the kept readings."""
    kept = np.concatenate([t.normalized[~t.edited] for t in tables])
    n_edited = int(sum(np.sum(t.edited) for t in tables))
    nz = result.covariance.shape[0]
    warnings = list(result.warnings)
    if n_edited:
        warnings.append(f"{n_edited} reading(s) edited out as outliers (normalized residual above {k:g} x RMS): "
                        "see [[Edited readings]]")
    if n_edited and passes > MAX_EDIT_PASSES:
        warnings.append(f"the edited set still changed after {MAX_EDIT_PASSES} refits")
    tests = tuple(head_tests(tables, nz))
    warnings += [f"residuals of record {t.record} {t.instrument} head {t.head} show structure the noise does not "
                 f"explain: {', '.join(t.flagged)} (a model error?)" for t in tests if t.flagged]
    return replace(result, reduced_chi2=float(kept @ kept) / max(len(kept) - nz, 1), warnings=tuple(warnings),
                   residual_tables=tables, editing=Editing(k, passes, n_edited), residual_tests=tests)


def fit_with_editing(fitter: Fitter, edit_sigma: float | None = DEFAULT_EDIT_SIGMA, guess=None,
                     values=None) -> FitResult:
    """Fit every reading, then edit at edit_sigma x RMS (None: off) and refit until the edited set settles;
    values: readings (rad) to fit instead of the record's own (one record). Editing that would keep fewer values
    than `kept_floor` stops there, with status "failed: sigma editing ..."."""
    edit_sigma = checks.labelled("edit_sigma", checks.edit_sigma, edit_sigma)
    own = [r.readings.stacked() for r in fitter.records]
    if values is not None:
        own[0] = (np.asarray(values, dtype=float), own[0][1])
    edited = [np.zeros(len(v), bool) for v, _ in own]
    used = [s for _, s in own]
    progress = Progress("fit: sigma-editing refits", MAX_EDIT_PASSES)
    result = explore_minima(fitter, own, fitter.run(data=own, guess=guess))
    searched = result  # the search of other minima is made on every reading, before any editing
    passes, reason = 0, "edited"
    earlier: list = []
    while edit_sigma is not None and passes <= MAX_EDIT_PASSES and not not_editable(result):
        tables = _tables(fitter, result, used, edited)
        kept = np.concatenate([t.normalized[~t.edited] for t in tables])
        limit = edit_sigma * float(np.sqrt(np.mean(kept**2)))
        reason = f"|normalized| > {edit_sigma:g} x RMS = {limit:.3g}"
        new = [np.abs(t.normalized) > limit for t in tables]
        if all(np.array_equal(a, b) for a, b in zip(new, edited)):
            break
        n_values, n_kept = sum(len(m) for m in new), sum(int(np.sum(~m)) for m in new)
        floor = kept_floor(n_values, result.covariance.shape[0])
        if n_kept < floor:
            progress.finish()
            failed = replace(result, status=f"failed: sigma editing at {edit_sigma:g} x RMS would keep {n_kept} of "
                             f"{n_values} values, fewer than {floor} (half the record, at least one per unknown); "
                             "raise --edit-sigma (default 3) or turn it off",
                             message=f"stopped before that refit; the last fit: {result.message}")
            return _with_tables(failed, fitter, _tables(fitter, result, used, edited), passes, edit_sigma)
        edited = new
        used = [np.where(mask, s * EDITED_SIGMA_FACTOR, s) for mask, (_, s) in zip(edited, own)]
        label = "the warm-up fit of every reading" if passes == 0 else f"editing refit {passes}"
        earlier += [f"{w} [{label}]" for w in result.warnings]
        passes += 1
        progress.step(passes, f"{int(sum(np.sum(e) for e in edited))} edited")
        result = fitter.run(data=[(v, s) for (v, _), s in zip(own, used)], guess=result.params, check=False)
    progress.finish()
    if edit_sigma is not None and not_editable(result) and not passes:
        earlier.append(f"sigma editing not run: the fit is {result.status.split(':')[0]}")
    result = replace(result, warnings=(*earlier, *result.warnings), multistart=searched.multistart,
                     minima=searched.minima)
    return _with_tables(result, fitter, _tables(fitter, result, used, edited, reason), passes, edit_sigma)


__all__ = ["DEFAULT_EDIT_SIGMA", "EDITED_SIGMA_FACTOR", "MIN_KEPT_FRACTION", "fit_with_editing", "kept_floor"]
