"""Every reading's residual and the statistics per instrument and head, as batch least-squares estimators
(GMAT, Orekit) report them: time (UTC label when dated), instrument, head, component, observed, computed,
O-C, sigma (deg; nT for the magnetometer, its columns named for the angles), normalized residual (O-C by the
reading's own sigma), edit flag, reason and the unit of the value columns; sorted by time.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from ggfit.io.ephemeris import utc_after
from ggfit.support.files import write_text

COLUMNS = ("time_s", "instrument", "head", "component", "observed_deg", "computed_deg", "o_minus_c_deg", "sigma_deg",
           "normalized", "edited", "reason", "unit")
UNITS = {"magnetometer": "nT"}  # the unit of a row's observed, computed, O-C and sigma: deg unless named here
UTC_COLUMN = "time_utc"  # after time_s when the record has an epoch


@dataclass(frozen=True)
class ResidualTable:
    """One record's residuals, one row per scalar reading in Readings.stacked order."""

    time_s: np.ndarray
    instrument: np.ndarray
    head: np.ndarray
    component: np.ndarray  # 1 or 2: angle_1 or angle_2 of the row
    o_minus_c_deg: np.ndarray
    normalized: np.ndarray
    edited: np.ndarray  # bool
    observed_deg: np.ndarray | None = None  # the reading; computed = observed - O-C
    sigma_deg: np.ndarray | None = None  # the reading's own 1-sigma
    reason: np.ndarray | None = None  # why a reading is edited ("" if kept)

    @classmethod
    def build(cls, readings, normalized, edited, reason: str) -> ResidualTable:
        """From a record's Readings, its normalized residuals (reading - prediction) / sigma, the edited mask and
        what the edited readings are told."""
        normalized = np.asarray(normalized, dtype=float)[: readings.count]
        times, names, heads, comps = [], [], [], []
        for g in readings.groups:
            k, dim = g.value_rad.shape
            times.append(np.repeat(g.t_s, dim))
            names += [g.key[0]] * (k * dim)
            heads.append(np.full(k * dim, g.key[1]))
            comps.append(np.tile(np.arange(1, dim + 1), k))
        values, sigmas = readings.stacked()
        sigma_deg = np.degrees(sigmas)
        edited = np.asarray(edited, bool)
        return cls(np.concatenate(times), np.array(names), np.concatenate(heads), np.concatenate(comps),
                   normalized * sigma_deg, normalized, edited, np.degrees(values), sigma_deg,
                   np.where(edited, reason, ""))

    def __len__(self) -> int:
        return len(self.time_s)

    @property
    def computed_deg(self) -> np.ndarray:
        return self.observed_deg - self.o_minus_c_deg

    @property
    def unit(self) -> np.ndarray:
        """Each row's unit of observed, computed, O-C and sigma: deg, or nT for a magnetometer axis."""
        return np.array([unit_of(name) for name in self.instrument.tolist()], dtype=str)

    def order(self) -> np.ndarray:
        """Row indices sorted by time (stable: instrument, head and component order kept within a time)."""
        return np.argsort(self.time_s, kind="stable")

    def statistics(self) -> list[dict]:
        """Per instrument and head, over the kept readings: count (all), mean, sigma (sample standard deviation) and
        RMS of O-C (deg, or nT: `unit`), mean and RMS of the normalized residual; and how many were edited."""
        out = []
        keys = dict.fromkeys(zip(self.instrument.tolist(), self.head.tolist()))
        for name, head in keys:
            rows = (self.instrument == name) & (self.head == head)
            kept = rows & ~self.edited
            res = self.o_minus_c_deg[kept]
            out.append({
                "instrument": name, "head": int(head), "count": int(np.sum(rows)),
                "mean_deg": _mean(res), "sigma_deg": _std(res), "rms_deg": _rms(res),
                "mean_normalized": _mean(self.normalized[kept]), "rms_normalized": _rms(self.normalized[kept]),
                "edited": int(np.sum(rows & self.edited)), "unit": unit_of(name),
            })
        return out

    def row(self, i: int) -> dict:
        return {
            "time_s": float(self.time_s[i]), "instrument": str(self.instrument[i]), "head": int(self.head[i]),
            "component": int(self.component[i]), "observed_deg": float(self.observed_deg[i]),
            "computed_deg": float(self.computed_deg[i]), "o_minus_c_deg": float(self.o_minus_c_deg[i]),
            "sigma_deg": float(self.sigma_deg[i]), "normalized": float(self.normalized[i]),
            "edited": bool(self.edited[i]), "reason": str(self.reason[i]), "unit": unit_of(str(self.instrument[i])),
        }

    def to_json(self) -> dict:
        """Columns as lists, sorted by time (compact for thousands of readings), and the statistics."""
        order = self.order()
        columns = {name: getattr(self, name)[order].tolist() for name in COLUMNS}
        return {"columns": columns, "statistics": self.statistics()}

    def csv_rows(self, epoch=None) -> list[list]:
        """The CSV's rows, sorted by time; with the record's epoch, the UTC label of each time after time_s."""
        order = self.order()
        labels = utc_after(epoch, self.time_s[order]) if epoch is not None and len(self) else None
        rows = []
        for j, i in enumerate(order):
            r = self.row(i)
            rows.append([f"{r['time_s']:.6f}", *([labels[j]] if labels else []), r["instrument"], r["head"],
                         r["component"], f"{r['observed_deg']:.6f}", f"{r['computed_deg']:.6f}",
                         f"{r['o_minus_c_deg']:.6f}", f"{r['sigma_deg']:.6f}", f"{r['normalized']:.6f}",
                         int(r["edited"]), r["reason"], r["unit"]])
        return rows


def unit_of(instrument: str) -> str:
    """The unit of an instrument's values in the residual tables: deg, or nT for the magnetometer."""
    return UNITS.get(instrument, "deg")


def header(dated: bool) -> list:
    """The CSV's columns: time_s, time_utc when dated, then the rest of COLUMNS."""
    return [COLUMNS[0], *([UTC_COLUMN] if dated else []), *COLUMNS[1:]]


def _csv(rows) -> str:
    out = io.StringIO()
    csv.writer(out, lineterminator="\n").writerows(rows)
    return out.getvalue()


def _mean(values) -> float:
    return float(np.mean(values)) if len(values) else float("nan")


def _std(values) -> float:
    return float(np.std(values, ddof=1)) if len(values) > 1 else float("nan")


def _rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else float("nan")


def write_residuals_csv(path, tables, epochs=None) -> None:
    """One CSV of every record's residuals, sorted by time (a `record` column first when there are several);
    epochs: each record's epoch or None; time_utc appears when every record is dated."""
    tables = list(tables)
    epochs = list(epochs) if epochs is not None else [None] * len(tables)
    dated = bool(epochs) and all(e is not None for e in epochs)
    several = len(tables) > 1
    rows = [[*(["record"] if several else []), *header(dated)]]
    for k, (table, epoch) in enumerate(zip(tables, epochs)):
        rows += [[*([k + 1] if several else []), *row] for row in table.csv_rows(epoch if dated else None)]
    write_text(path, _csv(rows))


def statistics_report(tables) -> str:
    """The report's residual section: per record (several), instrument and head; the edited readings."""
    tables = list(tables)
    lines = ["[[Residuals]] (kept readings; O-C = observed minus computed, in the row's unit)",
             "    record instrument     head  count    mean O-C   sigma O-C     rms O-C  unit  rms normalized  edited"]
    for k, table in enumerate(tables):
        for s in table.statistics():
            lines.append(f"    {k + 1:<6} {s['instrument']:<14} {s['head']:>4}  {s['count']:>5}"
                         f"  {s['mean_deg']:>+10.4f}  {s['sigma_deg']:>10.4f}  {s['rms_deg']:>10.4f}  {s['unit']:<4}"
                         f"  {s['rms_normalized']:>14.3f}"
                         f"  {s['edited']:>6}")
    edited = [(k, table.row(i)) for k, table in enumerate(tables) for i in table.order() if table.edited[i]]
    if edited:
        lines.append(f"[[Edited readings]] ({len(edited)})")
        for k, r in edited:
            value = "field" if r["unit"] == "nT" else f"angle {r['component']}"
            lines.append(f"    record {k + 1} t = {r['time_s']:.1f} s {r['instrument']} head {r['head']} "
                         f"{value}: O-C {r['o_minus_c_deg']:+.3f} {r['unit']} ({r['normalized']:+.1f} sigma; "
                         f"{r['reason']})")
    return "\n".join(lines)


__all__ = ["COLUMNS", "UNITS", "ResidualTable", "statistics_report", "unit_of", "write_residuals_csv"]
