"""Warnings in physical units after a fit: weak geometry and implausible values.

Thresholds are columns of the table of unknowns (`Unknown.weak_sd`, `Unknown.plausible`, SI). The weak geometry
is read from the Cramer-Rao covariance at the guess and again at the solution (near the paper's unobservable
sunline along the orbit normal the fit wanders to d of tens of metres, where the covariance can look small).
A converged fit with either at the solution is "converged but undetermined" (`undetermined_reasons`).
"""

from __future__ import annotations

import re

import numpy as np

from ggfit.model.unknowns import UNKNOWNS

WEAK_DIRECTION_TERMS = 3  # the largest components named per weak direction
TUMBLING_DEG = 30.0  # a guess whose own motion exceeds this attitude angle tumbles (Table 1 actual: 3.6 deg)
TUMBLING_NOTE = "the guess's own motion tumbles"  # how the fit's warning of a tumbling guess begins
# An estimate is beyond the satellite when it exceeds the plausible value by more than this many of its standard
# errors (a noisy estimate of a weakly seen unknown may pass the plausible value by chance).
IMPLAUSIBLE_SE = 3.0
# At the solution an unknown is undetermined when its Cramer-Rao sd exceeds this many times its weak_sd, and a weak
# direction at the guess beyond it calls for a search of other minima (multistart.py).
SOLUTION_WEAK_FACTOR = 2.5


def _shown(index: int, value_si: float) -> str:
    u = UNKNOWNS[index]
    return f"{value_si * u.factor:.3g} {u.unit}"


def weak_unknowns(covariance: np.ndarray, selection, factor: float = 1.0) -> list[int]:
    """Positions (in selection) of the chosen unknowns whose Cramer-Rao sd exceeds factor times their weak_sd."""
    k = len(selection)
    cov = np.asarray(covariance, dtype=float)[:k, :k]
    thresholds = factor * np.array([UNKNOWNS[i].weak_sd for i in selection])
    if not np.all(np.isfinite(cov)):
        return []
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    return [j for j in range(k) if np.isfinite(thresholds[j]) and sd[j] > thresholds[j]]


def weak_geometry_warnings(covariance: np.ndarray, selection, where: str = "at the guess",
                           factor: float = 1.0) -> list[str]:
    """One warning naming each chosen unknown whose Cramer-Rao sd exceeds factor times its weak_sd, and the weak
    directions: eigenvectors of the covariance in units of those thresholds with sd above 1."""
    weak = weak_unknowns(covariance, selection, factor)
    if not weak:
        return []
    cov = np.asarray(covariance, dtype=float)[:len(selection), :len(selection)]
    thresholds = factor * np.array([UNKNOWNS[i].weak_sd for i in selection])
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    idx = np.flatnonzero(np.isfinite(thresholds))
    scaled = cov[np.ix_(idx, idx)] / np.outer(thresholds[idx], thresholds[idx])
    values, vectors = np.linalg.eigh(scaled)
    directions = []
    for value, vector in sorted(zip(values, vectors.T), key=lambda p: -p[0]):
        if value <= 1.0:
            break
        order = np.argsort(-np.abs(vector))[:WEAK_DIRECTION_TERMS]
        terms = " ".join(f"{vector[o]:+.2f} {UNKNOWNS[selection[idx[o]]].name}" for o in order if abs(vector[o]) > 0.1)
        directions.append(f"{terms} (sd {np.sqrt(value):.3g} thresholds)")
    listed = ", ".join(f"{UNKNOWNS[selection[j]].name} {_shown(selection[j], sd[j])} "
                       f"(> {_shown(selection[j], thresholds[j])})" for j in weak)
    return [f"weak geometry {where}: Cramer-Rao sd {listed}; weak directions: " + "; ".join(directions)]


def weakest_direction(warnings) -> float:
    """The largest sd, in thresholds, of the weak directions a weak-geometry warning at the guess names (else 0)."""
    for w in warnings:
        if w.startswith("weak geometry at the guess"):
            found = re.findall(r"\(sd ([0-9.eE+-]+) thresholds\)", w)
            return max((float(v) for v in found), default=0.0)
    return 0.0


def undetermined_reasons(params: np.ndarray, covariance: np.ndarray, selection) -> list[str]:
    """Why a converged fit is not determined, a phrase each: a chosen unknown beyond Unknown.plausible by more than
    IMPLAUSIBLE_SE standard errors, or with a Cramer-Rao sd above SOLUTION_WEAK_FACTOR times its weak_sd."""
    cov = np.asarray(covariance, dtype=float)
    sd = np.sqrt(np.clip(np.diag(cov)[: len(selection)], 0.0, None))
    out = [f"{UNKNOWNS[i].name} {_shown(i, params[i])} beyond {_shown(i, UNKNOWNS[i].plausible)}"
           for j, i in enumerate(selection) if abs(params[i]) > UNKNOWNS[i].plausible + IMPLAUSIBLE_SE * sd[j]]
    for j in weak_unknowns(cov, selection, SOLUTION_WEAK_FACTOR):
        i = selection[j]
        limit = SOLUTION_WEAK_FACTOR * UNKNOWNS[i].weak_sd
        out.append(f"{UNKNOWNS[i].name} sd {_shown(i, np.sqrt(cov[j, j]))} > {_shown(i, limit)}")
    return out


def implausible_warnings(params: np.ndarray, stderr: np.ndarray, selection) -> list[str]:
    """A warning per chosen unknown fitted beyond what the satellite could have (Unknown.plausible)."""
    return [f"{UNKNOWNS[i].name} = {_shown(i, params[i])} is beyond what the satellite could have (|{UNKNOWNS[i].name}|"
            f" <= {_shown(i, UNKNOWNS[i].plausible)}); its standard error is {_shown(i, stderr[i])}"
            for i in selection if abs(params[i]) > UNKNOWNS[i].plausible]


__all__ = ["TUMBLING_DEG", "TUMBLING_NOTE", "implausible_warnings", "undetermined_reasons", "weak_geometry_warnings",
           "weak_unknowns", "weakest_direction"]
