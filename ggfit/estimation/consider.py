"""The consider covariance: what the fit holds fixed but does not know exactly.

The fit estimates z (the chosen unknowns [, initial states]) with the satellite's other values c held at the
file's numbers; a value off by dc moves the estimate by S dc, S = -(H'H)^-1 H' G, H and G the weighted (1/sigma)
Jacobians of the readings over z and c (orbit determination's consider analysis). With c's a priori covariance C
(the satellite's [tolerances]) the estimate's covariance is P + S C S', P = (H'H)^-1. G is exact: the considered
values are rows of the table of unknowns (unknowns.CONSIDERED) that an extended model carries, so the sweep of H
gives their columns; a reading bias b has dh/db = 1. The fitted attitude's 1-sigma over the data span is
sqrt(diag(A P A' + (A S + A_c) C (A S + A_c)')), A and A_c the node states' sensitivities.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ggfit.estimation.sensitivity import reading_jacobian
from ggfit.model.dynamics import N_STATES, build_model
from ggfit.model.instruments import INSTRUMENTS, MAGNETOMETER
from ggfit.model.perturbed import bias_sigma, row_sigma
from ggfit.model.unknowns import CONSIDERED, NAMES, UNKNOWNS

ANGLES = ("roll", "pitch", "yaw")


@dataclass(frozen=True)
class Considered:
    """One considered quantity: a row of the table of unknowns held at zero, or a reading bias."""

    name: str
    sigma: float  # a priori 1-sigma, SI
    unit: str
    factor: float  # display value = SI value * factor
    row: int | None = None  # index in the table of unknowns; None for a reading bias
    bias: tuple | None = None  # (instrument, head, component index) of a reading bias


def considered_quantities(satellite, selection, readings_list) -> tuple:
    """What the fit holds fixed with a nonzero tolerance: the table's considered rows not chosen, then one
    bias per instrument head and component read in any record (a sensor shared by the records)."""
    out = []
    for i in CONSIDERED:
        sigma = row_sigma(satellite, NAMES[i])
        if i not in selection and sigma > 0.0:
            u = UNKNOWNS[i]
            out.append(Considered(u.name, sigma, u.unit, u.factor, row=i))
    keys = dict.fromkeys(g.key for readings in readings_list for g in readings.groups)
    for name, head in keys:
        sigma = bias_sigma(satellite, name)
        for c, label in enumerate(INSTRUMENTS[name].labels):
            if sigma > 0.0:
                tag = f"bias_{name}_{head}_{label}" if len(INSTRUMENTS[name].heads) > 1 else f"bias_{name}_{label}"
                unit = "nT" if name == MAGNETOMETER else "deg"
                out.append(Considered(tag, sigma, unit, math.degrees(1.0), bias=(name, head, c)))
    return tuple(out)


@dataclass(frozen=True)
class ConsiderAnalysis:
    """The consider covariance of one fit, over the fit's z (chosen unknowns [, initial states])."""

    quantities: tuple  # Considered
    sensitivity: np.ndarray  # (nz, nc) d estimate / d c, SI per SI
    noise_covariance: np.ndarray  # (nz, nz)
    covariance: np.ndarray  # (nz, nz): noise plus S C S'
    attitude_sigma_deg: tuple  # per record: {"noise": (N, 3), "consider": (N, 3)} over its data nodes

    @property
    def sigmas(self) -> np.ndarray:
        return np.array([q.sigma for q in self.quantities])

    def stderr(self, selection, n_params: int) -> np.ndarray:
        """(n_params,) consider standard errors, NaN where not chosen."""
        out = np.full(n_params, np.nan)
        out[list(selection)] = np.sqrt(np.clip(np.diag(self.covariance)[: len(selection)], 0.0, None))
        return out

    def largest(self, k: int, count: int = 3) -> list:
        """Per chosen unknown, the `count` largest contributors as (name, the sd it alone adds, the unknown's SI)."""
        shares = np.abs(self.sensitivity[:k] * self.sigmas[None, :])
        return [[(self.quantities[j].name, float(row[j])) for j in np.argsort(-row)[:count]] for row in shares]

    def attitude_summary(self) -> list:
        """Per record, the mean and largest 1-sigma (deg) of roll, pitch, yaw over the data span, noise and consider."""
        return [{kind: angle_summary(sd) for kind, sd in bands.items()} for bands in self.attitude_sigma_deg]


def angle_summary(sd: np.ndarray) -> dict:
    """The mean and largest of (N, 3) roll, pitch, yaw values, by angle."""
    return {"mean": dict(zip(ANGLES, np.mean(sd, axis=0).tolist())),
            "max": dict(zip(ANGLES, np.max(sd, axis=0).tolist()))}


def extended_model(model):
    """The model rebuilt to carry every row of the table of unknowns (the considered ones held at zero): one
    compiled library whatever the tolerances drop."""
    return build_model(model.satellite, model.case, model.physics, n_params=len(UNKNOWNS))


def _bias_columns(readings, sigmas, quantities) -> np.ndarray:
    """(M, nc) weighted dh/db of the reading biases (1/sigma on the rows of its instrument head and component)."""
    out = np.zeros((len(sigmas), len(quantities)))
    row = 0
    for group in readings.groups:
        n = group.value_rad.size
        component = np.arange(n) % group.dim
        for j, q in enumerate(quantities):
            if q.bias is not None and q.bias[:2] == group.key:
                hit = row + np.flatnonzero(component == q.bias[2])
                out[hit, j] = 1.0 / sigmas[hit]
        row += n
    return out


def consider_analysis(fitter, x_nodes, params, h: np.ndarray, noise_cov: np.ndarray, sigmas=None,
                      quantities=None, built=None) -> ConsiderAnalysis:
    """The consider covariance of a fit at its solution; h: the fit's weighted information (readings, then any prior
    rows) over z, noise_cov its (H'H)^-1; sigmas: per record, the fit's; quantities, built: the fitter's
    `consider_built` unless given."""
    if quantities is None or built is None:
        quantities, built = fitter.consider_built
    sigmas = [r.readings.stacked()[1] for r in fitter.records] if sigmas is None else list(sigmas)
    selection, n_ext, records = built
    p_ext = np.zeros(n_ext)
    p_ext[: len(params)] = params
    free = fitter.options.initial_state == "free"
    nz, nc = noise_cov.shape[0], len(quantities)
    g = np.zeros((h.shape[0], nc))
    row = 0
    node_parts = []
    to_c = [selection.index(q.row) if q.row is not None else None for q in quantities]
    for i, (record, x, s) in enumerate(zip(records, x_nodes, sigmas)):
        sens = record.sensitivities(x, p_ext)  # (N, 8, len(selection) [+ 8])
        jac = reading_jacobian(record.model, record.grid, record.readings, x, sens) / np.asarray(s)[:, None]
        rows_i = slice(row, row + jac.shape[0])
        a_c = np.zeros((sens.shape[0], 3, nc))
        for j, col in enumerate(to_c):
            if col is not None:
                g[rows_i, j] = jac[:, col]
                a_c[:, :, j] = sens[:, 0:3, col]
        g[rows_i] += _bias_columns(record.readings, np.asarray(s), quantities)
        a_z = attitude_columns(sens, z_columns(selection, fitter.selection, i if free else None), nz)
        start = fitter.records[i].grid.data_start
        node_parts.append((a_z[start:], a_c[start:]))
        row += jac.shape[0]
    sensitivity = -noise_cov @ (h.T @ g)
    c_prior = np.diag([q.sigma**2 for q in quantities])
    covariance = noise_cov + sensitivity @ c_prior @ sensitivity.T
    bands = []
    for a_z, a_c in node_parts:
        total = np.einsum("naj,jc->nac", a_z, sensitivity) + a_c
        bands.append({"noise": sigma_from_covariance(a_z, noise_cov),
                      "consider": sigma_from_covariance(a_z, noise_cov, total, np.diag(c_prior))})
    return ConsiderAnalysis(tuple(quantities), sensitivity, noise_cov, covariance, tuple(bands))


def attitude_columns(sens: np.ndarray, pairs, nz: int) -> np.ndarray:
    """(N, 3, nz): the roll, pitch, yaw rows of a record's node sensitivities placed in the fit's z columns
    (pairs from `z_columns`)."""
    out = np.zeros((sens.shape[0], 3, nz))
    for own, col in pairs:
        out[:, :, col] = sens[:, 0:3, own]
    return out


def sigma_from_covariance(a_z: np.ndarray, cov: np.ndarray, total=None, c_var=None) -> np.ndarray:
    """(N, 3) 1-sigma (deg) of roll, pitch, yaw: diag(A P A') [+ sum_c (A S + A_c)^2 C_cc], A (N, 3, nz)."""
    var = np.einsum("naj,jk,nak->na", a_z, cov, a_z)
    if total is not None:
        var = var + np.einsum("nac,c->na", total**2, c_var)
    return np.degrees(np.sqrt(np.clip(var, 0.0, None)))


def z_columns(ext_selection, selection, record: int | None) -> list:
    """(column in the extended record's z, column in the fit's z) for the fit's own unknowns [and this record's
    initial state, when free: record is its position]."""
    pairs = [(ext_selection.index(i), c) for c, i in enumerate(selection)]
    if record is not None:
        base, k = len(ext_selection), len(selection)
        pairs += [(base + s, k + N_STATES * record + s) for s in range(N_STATES)]
    return pairs


__all__ = ["ConsiderAnalysis", "Considered", "attitude_columns", "consider_analysis", "considered_quantities",
           "extended_model", "sigma_from_covariance", "z_columns"]
