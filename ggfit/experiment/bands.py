"""A prediction's 1-sigma bands from its sensitivity to the unknowns, in one sweep (TN D-5592, "Prediction").

The steady attitude and A = d(roll, pitch, yaw)/dp come from one propagation of the variational equations. The
noise bands are diag(A_s P A_s') over the chosen unknowns s with their covariance P; the consider bands add, per
considered value c with a priori sigma_c, the square of t_c = (A_s S_c + A_c) sigma_c: the attitude's change when c
is off by its 1-sigma and the estimate follows it by the consider sensitivity S (A_c = 0 for a reading bias).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ggfit.estimation.fit import fitting_model_for
from ggfit.model.cases import Case
from ggfit.simulation.simulate import SETTLE_ORBITS
from ggfit.simulation.variational import steady_sensitivity
from ggfit.support.errors import GGFitError
from ggfit.support.model_cache import Memo

BAND_KINDS = ("noise", "consider")
MODELS = 8  # fitting models kept per process, by geometry and length of params: the compiled sweep is built once each

_MODELS = Memo(MODELS)


def fitting_model_of(case: Case, n_params: int, satellite=None):
    """`fitting_model_for` a params vector of this length on `satellite` (default Table 1 assumed), built once per
    process for each (case, length, satellite)."""
    return _MODELS.get((case, n_params, satellite), lambda: fitting_model_for(case, np.zeros(n_params), satellite))


@dataclass(frozen=True)
class SteadyBands:
    """The steady prediction of a fit, SI: states (N, 8), the attitude's sensitivity (N, 3, n_p) to every parameter
    the model carries, and the 1-sigma bands (N, 3) in deg (NaN where the fit has no covariance)."""

    x: np.ndarray
    attitude_sensitivity: np.ndarray
    sigma_deg: np.ndarray


def carried_params(fitted, bands) -> np.ndarray:
    """The fit's params padded with zeros to every considered row for consider bands: what the model must carry."""
    considered = fitted.consider if bands == "consider" else None
    rows = [] if considered is None else [r for r in considered.rows if r is not None]
    params = np.zeros(max([len(fitted.params), *(r + 1 for r in rows)]))
    params[: len(fitted.params)] = fitted.params
    return params


def sigma_from_sensitivity(fitted, a: np.ndarray, bands: str) -> np.ndarray:
    """(N, 3) 1-sigma (deg) of roll, pitch, yaw from their sensitivity a (N, 3, n_p) to the carried parameters."""
    if bands not in BAND_KINDS:
        raise GGFitError(f"bands must be one of {', '.join(BAND_KINDS)}, not {bands!r}")
    k = len(fitted.selection)
    if k == 0 or not np.all(np.isfinite(fitted.covariance)):
        return np.full((a.shape[0], 3), math.nan)
    chosen = a[:, :, list(fitted.selection)]
    var = np.einsum("naj,jk,nak->na", chosen, fitted.covariance, chosen)
    considered = fitted.consider if bands == "consider" else None
    if considered is not None:
        shifts = considered.sensitivity * considered.sigma[None, :]  # (k, nc): the estimate per 1-sigma of c
        moved = np.einsum("naj,jc->nac", chosen, shifts)
        for j, row in enumerate(considered.rows):
            if row is not None:
                moved[:, :, j] += a[:, :, row] * considered.sigma[j]
        var = var + np.sum(moved**2, axis=2)
    return np.degrees(np.sqrt(np.clip(var, 0, None)))


def steady_bands(case: Case, fitted, t_s, bands: str = "noise", settle_orbits: float = SETTLE_ORBITS) -> SteadyBands:
    """The steady prediction of `fitted` on t_s and its bands, one sweep (the consider bands of a fit without a
    consider analysis are its noise bands)."""
    params = carried_params(fitted, bands)
    model = fitting_model_of(case, len(params), fitted.satellite)
    x, d = steady_sensitivity(model, params, np.asarray(t_s, dtype=float), settle_orbits)
    a = d[:, 0:3, :]
    return SteadyBands(x, a, sigma_from_sensitivity(fitted, a, bands))


__all__ = ["BAND_KINDS", "SteadyBands", "carried_params", "fitting_model_of", "sigma_from_sensitivity", "steady_bands"]
