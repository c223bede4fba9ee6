"""Every reading's residual and the statistics per instrument and head (GMAT's and Orekit's batch
least-squares residual tables): time, instrument, head, component, observed minus computed (deg),
normalized residual (by the reading's own sigma) and the edit flag.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from ggfit.support.files import write_text

COLUMNS = ("time_s", "instrument", "head", "component", "o_minus_c_deg", "normalized", "edited")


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

    @classmethod
    def build(cls, readings, normalized, edited=None) -> ResidualTable:
        """From a record's Readings and its normalized residuals (reading - prediction) / sigma."""
        normalized = np.asarray(normalized, dtype=float)[: readings.count]
        times, names, heads, comps = [], [], [], []
        for g in readings.groups:
            k, dim = g.value_rad.shape
            times.append(np.repeat(g.t_s, dim))
            names += [g.key[0]] * (k * dim)
            heads.append(np.full(k * dim, g.key[1]))
            comps.append(np.tile(np.arange(1, dim + 1), k))
        sigma_deg = np.degrees(readings.stacked()[1])
        edited = np.zeros(len(normalized), bool) if edited is None else np.asarray(edited, bool)
        return cls(np.concatenate(times), np.array(names), np.concatenate(heads), np.concatenate(comps),
                   normalized * sigma_deg, normalized, edited)

    def __len__(self) -> int:
        return len(self.time_s)

    def statistics(self) -> list[dict]:
        """Per instrument and head: count, RMS residual (deg) and RMS normalized residual of the kept
        readings, edited count."""
        out = []
        keys = dict.fromkeys(zip(self.instrument.tolist(), self.head.tolist()))
        for name, head in keys:
            rows = (self.instrument == name) & (self.head == head)
            kept = rows & ~self.edited
            out.append({
                "instrument": name, "head": int(head), "count": int(np.sum(rows)),
                "rms_deg": _rms(self.o_minus_c_deg[kept]), "rms_normalized": _rms(self.normalized[kept]),
                "edited": int(np.sum(rows & self.edited)),
            })
        return out

    def edited_rows(self) -> list[dict]:
        return [self.row(i) for i in np.flatnonzero(self.edited)]

    def row(self, i: int) -> dict:
        return {
            "time_s": float(self.time_s[i]), "instrument": str(self.instrument[i]), "head": int(self.head[i]),
            "component": int(self.component[i]), "o_minus_c_deg": float(self.o_minus_c_deg[i]),
            "normalized": float(self.normalized[i]), "edited": bool(self.edited[i]),
        }

    def to_json(self) -> dict:
        """Columns as lists (compact for thousands of readings) and the statistics."""
        return {
            "columns": {name: getattr(self, name).tolist() for name in COLUMNS},
            "statistics": self.statistics(),
        }

    def csv_text(self) -> str:
        out = io.StringIO()
        writer = csv.writer(out, lineterminator="\n")
        writer.writerow(COLUMNS)
        for i in range(len(self)):
            r = self.row(i)
            writer.writerow([f"{r['time_s']:.6f}", r["instrument"], r["head"], r["component"],
                             f"{r['o_minus_c_deg']:.6f}", f"{r['normalized']:.6f}", int(r["edited"])])
        return out.getvalue()


def _rms(values) -> float:
    return float(np.sqrt(np.mean(np.square(values)))) if len(values) else float("nan")


def write_residuals_csv(path, tables) -> None:
    """One CSV of every record's residuals (a `record` column first when there are several)."""
    tables = list(tables)
    if len(tables) == 1:
        write_text(path, tables[0].csv_text())
        return
    lines = ["record," + ",".join(COLUMNS)]
    for k, table in enumerate(tables):
        lines += [f"{k + 1},{line}" for line in table.csv_text().splitlines()[1:]]
    write_text(path, "\n".join(lines) + "\n")


def statistics_report(tables) -> str:
    """The report's residual section: per record (several), instrument and head; the edited readings."""
    tables = list(tables)
    lines = ["[[Residuals]] (kept readings; O-C = observed minus computed)",
             "    record instrument head  count   rms O-C deg   rms normalized  edited"]
    for k, table in enumerate(tables):
        for s in table.statistics():
            lines.append(f"    {k + 1:<6} {s['instrument']:<10} {s['head']:>4}  {s['count']:>5}   {s['rms_deg']:>11.4f}"
                         f"   {s['rms_normalized']:>14.3f}  {s['edited']:>6}")
    edited = [(k, r) for k, table in enumerate(tables) for r in table.edited_rows()]
    if edited:
        lines.append(f"[[Edited readings]] ({len(edited)})")
        for k, r in edited:
            lines.append(f"    record {k + 1} t = {r['time_s']:.1f} s {r['instrument']} head {r['head']} "
                         f"angle {r['component']}: O-C {r['o_minus_c_deg']:+.3f} deg ({r['normalized']:+.1f} sigma)")
    return "\n".join(lines)


__all__ = ["COLUMNS", "ResidualTable", "statistics_report", "write_residuals_csv"]
