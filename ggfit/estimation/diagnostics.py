"""Warnings in physical units after a fit (issue 14, section 2): weak geometry and implausible values.

Thresholds are columns of the table of unknowns (`Unknown.weak_sd`, `Unknown.plausible`, SI). The
weak geometry is read from the Cramer-Rao covariance at the guess (the fit's observability test),
not at the solution: near gamma = 0 the fit wanders to d of tens of metres, where the covariance
no longer describes the readings. The paper's unobservable limit is the sunline along the orbit
normal (gamma = 0); near it (gamma = 5, 10 deg) alpha_3 and d separate only weakly. Implausible
values are read at the solution.
"""

from __future__ import annotations

import numpy as np

from ggfit.model.unknowns import UNKNOWNS

WEAK_DIRECTION_TERMS = 3  # the largest components named per weak direction
TUMBLING_DEG = 30.0  # a guess whose own motion exceeds this attitude angle tumbles (Table 1 actual: 3.6 deg)
TUMBLING_NOTE = "the guess's own motion tumbles"  # how the fit's warning of a tumbling guess begins


def _shown(index: int, value_si: float) -> str:
    u = UNKNOWNS[index]
    return f"{value_si * u.factor:.3g} {u.unit}"


def weak_geometry_warnings(covariance: np.ndarray, selection) -> list[str]:
    """One warning naming each chosen unknown whose Cramer-Rao sd exceeds its weak_sd, and the weak
    directions: eigenvectors of the covariance in units of the thresholds with sd above 1."""
    k = len(selection)
    cov = np.asarray(covariance, dtype=float)[:k, :k]
    thresholds = np.array([UNKNOWNS[i].weak_sd for i in selection])
    finite = np.isfinite(thresholds)
    if not np.all(np.isfinite(cov)) or not np.any(finite):
        return []
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    weak = [j for j in range(k) if finite[j] and sd[j] > thresholds[j]]
    if not weak:
        return []
    idx = np.flatnonzero(finite)
    scaled = cov[np.ix_(idx, idx)] / np.outer(thresholds[idx], thresholds[idx])
    values, vectors = np.linalg.eigh(scaled)
    directions = []
    for value, vector in sorted(zip(values, vectors.T), key=lambda p: -p[0]):
        if value <= 1.0:
            break
        order = np.argsort(-np.abs(vector))[:WEAK_DIRECTION_TERMS]
        terms = " ".join(f"{vector[o]:+.2f} {UNKNOWNS[selection[idx[o]]].name}" for o in order if abs(vector[o]) > 0.1)
        directions.append(f"{terms} (sd {np.sqrt(value):.3g} thresholds)")
    listed = ", ".join(
        f"{UNKNOWNS[selection[j]].name} {_shown(selection[j], sd[j])} (> {_shown(selection[j], thresholds[j])})"
        for j in weak
    )
    return [f"weak geometry: Cramer-Rao sd {listed}; weak directions: " + "; ".join(directions)]


def implausible_warnings(params: np.ndarray, stderr: np.ndarray, selection) -> list[str]:
    """A warning per chosen unknown fitted beyond what the satellite could have (Unknown.plausible)."""
    out = []
    for i in selection:
        u = UNKNOWNS[i]
        if abs(params[i]) > u.plausible:
            out.append(
                f"{u.name} = {_shown(i, params[i])} is beyond what the satellite could have (|{u.name}| <= "
                f"{_shown(i, u.plausible)}); its standard error is {_shown(i, stderr[i])}"
            )
    return out


__all__ = ["TUMBLING_DEG", "TUMBLING_NOTE", "implausible_warnings", "weak_geometry_warnings"]
