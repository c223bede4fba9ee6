"""The readings as the fit sees them, and their CasADi predictions (eqs. 4-5 of TN D-5592).

A record's rows are grouped by what predicts them: one group per sun sensor head (angles A, B
of the head the record says was read), one for the horizon scanner (roll, pitch) and one for
the damper angle indicator. Values and standard deviations are in rad.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ggfit.io.record import ObservationRecord
from ggfit.model import instruments as inst
from ggfit.model.dynamics import N_STATES, Model
from ggfit.support.arrays import unique_sorted
from ggfit.support.errors import GGFitError


@dataclass(frozen=True)
class Group:
    """Readings predicted by one function: key (instrument name, head)."""

    key: tuple
    t_s: np.ndarray  # (K,)
    value_rad: np.ndarray  # (K, dim)
    sigma_rad: np.ndarray  # (K, dim)

    @property
    def dim(self) -> int:
        return self.value_rad.shape[1]


@dataclass(frozen=True)
class Readings:
    groups: tuple

    @property
    def times(self) -> np.ndarray:
        return unique_sorted(np.concatenate([g.t_s for g in self.groups]))

    @property
    def count(self) -> int:
        """Number of scalar readings (a sun reading is two)."""
        return int(sum(g.value_rad.size for g in self.groups))

    def counts_by_instrument(self) -> dict:
        out: dict = {}
        for g in self.groups:
            out[g.key[0]] = out.get(g.key[0], 0) + len(g.t_s)
        return out

    def stacked(self):
        """(values, sigmas) of all scalar readings, in group order, row-major within a group."""
        return (np.concatenate([g.value_rad.ravel() for g in self.groups]),
                np.concatenate([g.sigma_rad.ravel() for g in self.groups]))


def readings_from_record(record: ObservationRecord, instruments=None) -> Readings:
    """Group a record's rows for the fit, keeping only the chosen instruments."""
    chosen = tuple(instruments) if instruments else tuple(sorted(set(record.instrument)))
    groups = []
    for name, spec in inst.INSTRUMENTS.items():
        if name not in chosen:
            continue
        rows, dim = record.instrument == name, spec.values
        for head in spec.heads:
            sel = rows & (record.head == head)
            if not np.any(sel):
                continue
            values = np.radians(np.c_[record.angle_1_deg[sel], record.angle_2_deg[sel]][:, :dim])
            sigmas = np.radians(np.sqrt(np.c_[record.variance_1_deg2[sel], record.variance_2_deg2[sel]][:, :dim]))
            groups.append(Group((name, int(head)), record.time_s[sel].copy(), values, sigmas))
    if not groups:
        raise GGFitError(f"no readings of the chosen instruments ({', '.join(chosen)}) in the record")
    return Readings(tuple(groups))


def prediction_function(model: Model, key: tuple) -> ca.Function:
    """h(t, x) -> predicted reading(s) of one group, in rad."""
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", N_STATES)
    name, head = key
    if name not in inst.INSTRUMENTS:
        raise GGFitError(f"unknown instrument {name!r}")
    out = inst.INSTRUMENTS[name].predict(model.sun_body(t, x), x, head, model.field_body(t, x))
    return ca.Function(f"h_{name}_{head}", [t, x], [out], ["t", "x"], ["y"])


def predicted_readings(model: Model, grid, readings: Readings, x_all):
    """The predicted scalar readings (rad, in Readings.stacked order) from node states x_all (8 x N) on grid."""
    preds = []
    for group, idx in zip(readings.groups, grid.group_nodes):
        h = prediction_function(model, group.key).map(len(idx))
        preds.append(ca.vec(h(ca.DM(group.t_s).T, x_all[:, list(map(int, idx))])))
    return ca.vertcat(*preds)
