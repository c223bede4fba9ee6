"""Checks of a record's content against the fit it is given to: well-formed is not enough.

`record.read_record` checks the format. These refuse, in one line with the fix, a record no observation of the
case could be: of another case, with repeated rows, sun readings in the Earth's shadow, angles that disagree
with their counts, fewer values than unknowns, or beyond the size limits (which an option lifts).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ggfit.io import checks
from ggfit.io.dates import EPOCH_KEY
from ggfit.model.along_orbit import table_span_s
from ggfit.model.cases import CASES, Case
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.environment import is_sunlit
from ggfit.model.instruments import DAMPER_QUANTUM_RAD, HORIZON_QUANTUM_RAD, INSTRUMENTS, SUN, centred_indicated_angles
from ggfit.support.errors import GGFitError

MAX_READINGS = 20_000  # rows; the paper's records hold at most 100 observation times
MAX_SPAN_ORBITS = 100.0  # data span; the fit's grid has about 21 intervals per orbit
SHADOW_EDGE_S = 1.0  # a sun reading this close to the cylindrical shadow's edge is not refused
QUANTUM_DEG = {"horizon": np.degrees(HORIZON_QUANTUM_RAD), "damper": np.degrees(DAMPER_QUANTUM_RAD),
               "magnetometer": 1.0}  # the magnetometer's value columns hold nT, one count a nT


@dataclass(frozen=True)
class RecordLimits:
    """Sizes a record may have before the fit refuses it (options --max-readings, --max-span-orbits)."""

    max_readings: int = MAX_READINGS
    max_span_orbits: float = MAX_SPAN_ORBITS

    def __post_init__(self):
        checks.labelled("max_readings", checks.positive_int, self.max_readings)
        checks.labelled("max_span_orbits", checks.positive_float, self.max_span_orbits)


def _check_readings(path, rows: int, limits: RecordLimits) -> None:
    if rows > limits.max_readings:
        raise GGFitError(f"{path}: {rows} readings, more than --max-readings {limits.max_readings}; "
                         "raise --max-readings to fit it")


def check_size_before_reading(path, limits: RecordLimits) -> None:
    """Refuse a record file of more rows than --max-readings before parsing it: lines not header comments nor
    the title (first, no newline before it) or the column line."""
    lines = comments = 0
    with open(path, "rb") as stream:
        for chunk in iter(lambda: stream.read(1 << 20), b""):
            lines += chunk.count(b"\n")
            comments += chunk.count(b"\n#")
    _check_readings(path, lines - comments - 2, limits)


def _check_case(record, path, case: Case) -> None:
    """A record whose header names a preset (I-IV) is of that geometry: the case fitted must carry its name, a
    preset or a case file (whose `name` it is); a label of the user's own is not checked."""
    named = record.metadata.get("case", "").strip()
    if named.upper() in CASES and named.upper() != case.name.upper():
        hint = "" if case.name.upper() in CASES else " (or, if the record is of your orbit, label it 'orbit:')"
        raise GGFitError(f"{path}: record is of case {named}, not --case {case.name}; give --case {named} "
                         f"or the record of that case{hint}")


def check_record_size(record, path, case: Case, limits: RecordLimits) -> None:
    """Refuse a record (read or simulated) of more readings or a longer span than the limits."""
    _check_readings(path, len(record), limits)
    span_orbits = float(record.time_s[-1] - record.time_s[0]) / case.orbit.period_s
    if span_orbits > limits.max_span_orbits:
        raise GGFitError(f"{path}: time span {span_orbits:.3g} orbits, more than --max-span-orbits "
                         f"{limits.max_span_orbits:g}; check time_s (seconds) or raise --max-span-orbits")
    _check_table(record, path, case)


def _check_table(record, path, case: Case) -> None:
    """A non-circular orbit's environment is tabulated (3 days either side of t = 0, within an ephemeris's rows): a
    reading outside the table is refused naming the record, not deep in the fit."""
    if case.circular:
        return
    t0, t1 = table_span_s(case)
    outside = (record.time_s < t0) | (record.time_s > t1)
    if np.any(outside):
        t = float(record.time_s[outside][0])
        raise GGFitError(f"{path}: {int(np.sum(outside))} reading(s) outside the orbit's environment table "
                         f"{t0:.0f}..{t1:.0f} s from t = 0 (first at time_s {t!r}, {t / 3600:.1f} h); a record on "
                         "an eccentric, TLE or ephemeris orbit must lie within 3 days of its epoch and the "
                         "ephemeris's rows: check time_s (seconds from epoch_utc) or split the record")


def check_schedule_span(case: Case, count: int, limits: RecordLimits,
                        hint: str = "give a smaller --count or raise --max-span-orbits") -> None:
    """Refuse, before the truth is simulated, a simulated record whose schedule spans more than the limit."""
    span_orbits = (count - 1) * OBSERVATION_ARC_RAD / (2.0 * np.pi)
    if span_orbits > limits.max_span_orbits:
        raise GGFitError(f"case {case.name}: {count} observation times span {span_orbits:.3g} orbits, more than "
                         f"--max-span-orbits {limits.max_span_orbits:g} of a fit; {hint}")


def _check_duplicates(record, path) -> None:
    keys = np.rec.fromarrays([record.time_s, record.instrument, record.head])
    unique, counts = np.unique(keys, return_counts=True)
    if np.any(counts > 1):
        first = unique[np.argmax(counts > 1)]
        raise GGFitError(f"{path}: duplicate readings: {int(np.sum(counts - 1))} row(s) repeat a time, instrument "
                         f"and head (first at time_s {float(first[0])!r}, {first[1]} head {int(first[2])}); "
                         "remove the repeats")


def _check_shadow(record, path, case: Case) -> None:
    sun = record.instrument == SUN
    t = record.time_s[sun]
    dark = ~(is_sunlit(case, t) | is_sunlit(case, t - SHADOW_EDGE_S) | is_sunlit(case, t + SHADOW_EDGE_S))
    if np.any(dark):
        undated = "" if EPOCH_KEY in record.metadata or case.epoch_utc is not None else (
            f"; the record has no {EPOCH_KEY}, so the case's fixed sunline is used: give its epoch if it has one")
        raise GGFitError(f"{path}: {int(np.sum(dark))} sun reading(s) at times case {case.name} puts in the Earth's "
                         f"shadow (first at time_s {float(t[dark][0])!r}); check --case and the record's "
                         f"times{undated}")


def _sun_bin_deg(c1, c2, a1, a2):
    """One count bin in angle: how far the indicated angles move when either count moves by one."""
    next_1 = np.degrees(centred_indicated_angles(c1 + 1, c2)[0])
    next_2 = np.degrees(centred_indicated_angles(c1, c2 + 1)[1])
    return np.maximum(np.abs(next_1 - a1), np.abs(next_2 - a2))


def _expected_angles_deg(record):
    """(angle_1, angle_2, tolerance) in deg that the counts stand for; a real reading is within one bin."""
    c1, c2 = record.count_1, np.nan_to_num(record.count_2)
    sun = record.instrument == SUN
    a1, a2 = np.degrees(centred_indicated_angles(c1, c2))
    quantum = np.array([QUANTUM_DEG.get(name, 0.0) for name in record.instrument])
    tolerance = np.where(sun, _sun_bin_deg(c1, c2, a1, a2), quantum) + 1e-6
    return np.where(sun, a1, quantum * c1), np.where(sun, a2, quantum * c2), tolerance


def _check_counts(record, path) -> None:
    expected_1, expected_2, tolerance = _expected_angles_deg(record)
    off_1 = np.abs(record.angle_1_deg - expected_1) > tolerance
    off_2 = np.abs(np.nan_to_num(record.angle_2_deg) - np.nan_to_num(expected_2)) > tolerance
    off_2 &= record.instrument != "damper"
    bad = off_1 | off_2
    if np.any(bad):
        k = int(np.argmax(bad))
        which = "1" if off_1[k] else "2"
        column = "field_nt" if record.instrument[k] == "magnetometer" else f"angle_{which}_deg"  # the file's name
        raise GGFitError(f"{path}: {int(np.sum(bad))} reading(s) whose angle disagrees with its count (first at "
                         f"time_s {float(record.time_s[k])!r}: "
                         f"{column} {getattr(record, f'angle_{which}_deg')[k]:.4f}"
                         f", count_{which} {getattr(record, f'count_{which}')[k]:.0f} means "
                         f"{(expected_1 if which == '1' else expected_2)[k]:.4f}); fix the count or the angle")


def _check_enough(record, path, n_unknowns: int, instruments) -> None:
    used = np.isin(record.instrument, list(instruments))
    values = sum(INSTRUMENTS[name].values * int(np.sum(record.instrument == name)) for name in instruments)
    if values < n_unknowns:
        raise GGFitError(f"{path}: {int(np.sum(used))} reading(s) of {','.join(instruments)} ({values} values) for "
                         f"{n_unknowns} unknowns; a fit needs at least as many values as unknowns (give more readings "
                         "or fewer --unknowns)")


def check_record_for_fit(record, path, case: Case, n_unknowns: int, instruments, limits: RecordLimits) -> None:
    """Refuse a record that cannot be an observation of `case` fit for n_unknowns (GGFitError naming path)."""
    _check_case(record, path, case)
    check_record_size(record, path, case, limits)
    _check_duplicates(record, path)
    _check_counts(record, path)
    _check_shadow(record, path, case)
    _check_enough(record, path, n_unknowns, instruments)


__all__ = [
    "MAX_READINGS", "MAX_SPAN_ORBITS", "RecordLimits", "check_record_for_fit", "check_record_size", "check_schedule_span",
    "check_size_before_reading",
]
