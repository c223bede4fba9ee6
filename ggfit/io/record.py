"""The observation record: a CSV of instrument readings with a commented header (docs/record-format.md).

One row per reading; each value in the column its unit names: angles in deg, variances in deg^2, and (format 2)
a magnetometer axis's field in nT with its variance in nT^2 (`field_nt`, `variance_nt2`; head 1-3). Format 1 files,
whose magnetometer rows hold nT in the angle and variance columns, are read unchanged. In the record's arrays a
magnetometer row's field and variance sit in `angle_1_deg` and `variance_1_deg2` (`field_nt`, `variance_nt2`
show them by name). What a row may hold is the instrument registry's (`instruments.INSTRUMENTS`).
"""

import dataclasses
import math
import os
import re
import types

import numpy as np

from ggfit.io.dates import EPOCH_KEY
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model.instruments import INSTRUMENTS
from ggfit.support.errors import GGFitError
from ggfit.support.files import write_text

FORMAT_VERSION = "2"  # what format_record writes; every version of FILE_COLUMNS is read
TITLE = "ggfit observation record"
COLUMNS = (  # the record's arrays, and the columns of a format 1 file
    "time_s", "instrument", "head", "count_1", "count_2", "angle_1_deg", "angle_2_deg", "variance_1_deg2",
    "variance_2_deg2",
)
FIELD_COLUMNS = ("field_nt", "variance_nt2")  # format 2: a magnetometer row's value and variance, not its angle's
FILE_COLUMNS = {"1": COLUMNS, "2": (*COLUMNS, *FIELD_COLUMNS)}
FILE_UNITS = {
    "1": "time_s s; counts dimensionless; angles deg; variances deg^2",
    "2": "time_s s; counts dimensionless (nT for the magnetometer); angles deg; variances deg^2; field nT; "
         "field variances nT^2",
}
UNITS = FILE_UNITS[FORMAT_VERSION]
MAGNETOMETER = "magnetometer"
REQUIRED_KEYS = ("format_version", "instruments")
_NUMBER = re.compile(r"[+-]?(\d+(\.\d*)?|\.\d+)([eE][+-]?\d+)?", re.ASCII)
_INTEGER = re.compile(r"[+-]?\d+", re.ASCII)
_KEY = re.compile(r"[^:#\s]([^:\n\r]*[^:\s])?")
_NOT_FINITE = re.compile(r"[+-]?(nan|inf|infinity)", re.IGNORECASE)
_SECOND = ("count_2", "angle_2_deg", "variance_2_deg2")


@dataclasses.dataclass(frozen=True)
class ObservationRecord:
    """Readings as read-only column arrays (counts as floats, NaN where a damper has no second value)."""

    time_s: np.ndarray
    instrument: np.ndarray
    head: np.ndarray
    count_1: np.ndarray
    count_2: np.ndarray
    angle_1_deg: np.ndarray
    angle_2_deg: np.ndarray
    variance_1_deg2: np.ndarray
    variance_2_deg2: np.ndarray
    metadata: types.MappingProxyType

    def __post_init__(self):
        for name in COLUMNS:
            dtype = {"instrument": str, "head": np.int64}.get(name, float)
            column = np.array(getattr(self, name), dtype=dtype)
            column.setflags(write=False)
            object.__setattr__(self, name, column)
        if len({len(getattr(self, name)) for name in COLUMNS}) != 1:
            raise GGFitError("record columns differ in length")
        object.__setattr__(self, "metadata", types.MappingProxyType(dict(self.metadata)))

    def __len__(self):
        return len(self.time_s)

    @property
    def field_nt(self) -> np.ndarray:
        """A magnetometer row's field component (nT; NaN on other rows): the file's field_nt."""
        return np.where(self.instrument == MAGNETOMETER, self.angle_1_deg, math.nan)

    @property
    def variance_nt2(self) -> np.ndarray:
        """A magnetometer row's variance (nT^2; NaN on other rows): the file's variance_nt2."""
        return np.where(self.instrument == MAGNETOMETER, self.variance_1_deg2, math.nan)

    @property
    def instruments(self):
        """Instrument names listed in the header."""
        return tuple(name.strip() for name in self.metadata.get("instruments", "").split(",") if name.strip())

    def select(self, instrument):
        """The rows of one instrument ("sun", "horizon" or "damper") as a new record."""
        if instrument not in INSTRUMENTS:
            raise GGFitError(f"unknown instrument {instrument!r}; expected one of {', '.join(INSTRUMENTS)}")
        rows = self.instrument == instrument
        return dataclasses.replace(self, **{name: getattr(self, name)[rows] for name in COLUMNS})

    @classmethod
    def from_readings(cls, readings, metadata):
        """Record from instrument readings in SI (fields as `ggfit.instruments.READING_DTYPE`)."""
        columns = {name: readings[name] for name in ("time_s", "instrument", "head", "count_1", "count_2")}
        for i in (1, 2):
            columns[f"angle_{i}_deg"] = np.degrees(readings[f"angle_{i}_rad"])
            columns[f"variance_{i}_deg2"] = np.degrees(np.degrees(readings[f"variance_{i}_rad2"]))
        return cls(metadata=metadata, **columns)


def _fail(path, line, reason):
    raise GGFitError(f"{path}:{line}: {reason}")


def _shown(text):
    return repr(text if len(text) <= 24 else text[:21] + "...")


def _parse_header(path, lines):
    """Metadata from the leading '# key: value' lines, the index of the column line, the listed instruments."""
    metadata, where = {}, {}
    for index, line in enumerate(lines):
        if not line.startswith("#"):
            break
        key, colon, value = line[1:].partition(":")
        if colon and key.strip():
            if key.strip() in metadata:
                _fail(path, index + 1,
                      f"header key '{key.strip()}' given twice (also line {where[key.strip()]}): keep one")
            metadata[key.strip()] = value.strip()
            where[key.strip()] = index + 1
    else:
        _fail(path, max(len(lines), 1), "no column line after the header" if lines else "empty file")
    for key in REQUIRED_KEYS:
        if key not in metadata:
            _fail(path, index + 1, f"header has no '{key}:' line")
    if "case" not in metadata and "orbit" not in metadata:
        _fail(path, index + 1, "header has neither a 'case:' nor an 'orbit:' line")
    version = metadata["format_version"]
    if version not in FILE_COLUMNS:
        _fail(path, where["format_version"], f"format_version must be {' or '.join(FILE_COLUMNS)}, not {_shown(version)}")
    if "units" in metadata and metadata["units"] != FILE_UNITS[version]:
        _fail(path, where["units"], f"units must be '{FILE_UNITS[version]}' in format {version}")
    listed = [name.strip() for name in metadata["instruments"].split(",")]
    for name in listed:
        if name not in INSTRUMENTS or listed.count(name) > 1:
            reason = f"instruments must list distinct names from {', '.join(INSTRUMENTS)}; got {_shown(name)}"
            _fail(path, where["instruments"], reason)
    return metadata, index, listed


def _number(path, line, column, text):
    if _NUMBER.fullmatch(text):
        value = float(text)
        if math.isfinite(value):
            return value
    if _NOT_FINITE.fullmatch(text) or _NUMBER.fullmatch(text):
        _fail(path, line, f"{column} is not finite: {_shown(text)}")
    _fail(path, line, f"{column} is not a number: {_shown(text)}")


def _count(path, line, column, text, instrument):
    if not _INTEGER.fullmatch(text):
        _number(path, line, column, text)
        _fail(path, line, f"{column} is not an integer: {_shown(text)}")
    top = INSTRUMENTS[instrument].count_max
    if len(text.lstrip("+-")) > 6 or abs(int(text)) > top:
        _fail(path, line, f"{column} {_shown(text)} is outside -{top}..{top}")
    return float(int(text))


def _second_values(path, line, instrument, fields):
    """count_2, angle_2_deg, variance_2_deg2: required on sun and horizon rows, empty on damper rows."""
    if INSTRUMENTS[instrument].values < 2:
        for name, text in zip(_SECOND, fields):
            if text:
                _fail(path, line, f"{name} must be empty on a {instrument} row")
        return math.nan, math.nan, math.nan
    for name, text in zip(_SECOND, fields):
        if not text:
            _fail(path, line, f"{name} is missing on a {instrument} row")
    return (_count(path, line, _SECOND[0], fields[0], instrument), _number(path, line, _SECOND[1], fields[1]),
            _number(path, line, _SECOND[2], fields[2]))


def _field_cells(path, line, fields):
    """A format 2 row's cells in COLUMNS order: a magnetometer's field_nt and variance_nt2 moved into the
    angle_1_deg and variance_1_deg2 slots, which it leaves empty; other rows leave the field columns empty."""
    field, variance = fields[9:]
    if fields[1] != MAGNETOMETER:
        for name, text in zip(FIELD_COLUMNS, (field, variance)):
            if text:
                _fail(path, line, f"{name} must be empty on a {_shown(fields[1])} row (only the magnetometer's)")
        return fields[:9]
    for name, text in (("angle_1_deg", fields[5]), ("variance_1_deg2", fields[7])):
        if text:
            _fail(path, line, f"{name} must be empty on a magnetometer row (its nT go in field_nt, variance_nt2)")
    for name, text in zip(FIELD_COLUMNS, (field, variance)):
        if not text:
            _fail(path, line, f"{name} is missing on a magnetometer row")
    return [*fields[:5], field, fields[6], variance, fields[8]]


def _parse_row(path, line, text, listed, version=FORMAT_VERSION):
    """One reading as a tuple in COLUMNS order."""
    if text.lstrip().startswith("#"):
        _fail(path, line, "a comment line after the column line (header '#' lines go before it)")
    fields = [field.strip() for field in text.split(",")]
    names = FILE_COLUMNS[version]
    if len(fields) != len(names):
        _fail(path, line, f"expected {len(names)} values, found {len(fields)}")
    value_1, variance_1 = ("angle_1_deg", "variance_1_deg2")
    if version != "1":
        fields = _field_cells(path, line, fields)
        if fields[1] == MAGNETOMETER:
            value_1, variance_1 = FIELD_COLUMNS
    time_s, instrument, head = fields[:3]
    if instrument not in INSTRUMENTS:
        _fail(path, line, f"unknown instrument {_shown(instrument)}")
    if instrument not in listed:
        _fail(path, line, f"instrument {instrument} is not listed in the header's instruments")
    heads = INSTRUMENTS[instrument].heads
    if not _INTEGER.fullmatch(head) or len(head) > 6 or int(head) not in heads:
        allowed = f"{heads[0]}..{heads[-1]}" if len(heads) > 1 else str(heads[0])
        _fail(path, line, f"head of a {instrument} row must be {allowed}, not {_shown(head)}")
    count_2, angle_2, variance_2 = _second_values(path, line, instrument, fields[4:9:2])
    row = (_number(path, line, "time_s", time_s), instrument, int(head), _count(path, line, "count_1", fields[3], instrument),
           count_2, _number(path, line, value_1, fields[5]), angle_2, _number(path, line, variance_1, fields[7]), variance_2)
    for name, value in ((variance_1, row[7]), ("variance_2_deg2", row[8])):
        if value <= 0.0:
            _fail(path, line, f"{name} must be positive, not {value!r}")
    return row


def _fast_cells(body, version=FORMAT_VERSION):
    """The non-blank rows' cells as columns (lists of str) in COLUMNS order (a format 2 magnetometer's field in its
    angle_1 and variance_1 slots), or None if the count of cells is off or a field cell is misplaced. One count
    over the whole body suffices: a row a cell short or long shifts later instrument cells onto numbers."""
    body = [line for line in body if line.strip()]
    text = "\n".join(body)
    names = FILE_COLUMNS[version]
    if not body or not text.isascii() or "_" in text:
        return None  # float() and int() accept what the row parser refuses: digits of other scripts, 1_000
    cells = text.replace("\n", ",").split(",")
    if len(cells) != len(names) * len(body):
        return None
    columns = {name: cells[k::len(names)] for k, name in enumerate(names)}
    if version == "1":
        return columns
    field = [c.strip() == MAGNETOMETER for c in columns["instrument"]]
    slots = (columns["angle_1_deg"], columns["variance_1_deg2"], columns.pop("field_nt"), columns.pop("variance_nt2"))
    if not all((not a and not v and f and w) if m else not (f or w) for m, a, v, f, w in zip(field, *slots)):
        return None  # a cell empty or filled where it should not be: the row parser says which row and why
    columns["angle_1_deg"] = [f if m else a for m, a, f in zip(field, slots[0], slots[2])]
    columns["variance_1_deg2"] = [w if m else v for m, v, w in zip(field, slots[1], slots[3])]
    return columns


def _fast_column(name, cells):
    """One column as an array: counts and heads as integers, the rest as floats; empty cells NaN."""
    if name == "instrument":
        return np.array([c.strip() for c in cells])
    if name == "head":
        return np.array(list(map(int, cells)), dtype=np.int64)
    convert = int if name.startswith("count") else float
    if "" not in cells:  # map without a test per cell: about twice as fast
        return np.fromiter(map(convert, cells), dtype=float, count=len(cells))
    return np.array([convert(c) if c else math.nan for c in cells], dtype=float)


def _fast_columns(body, listed, version=FORMAT_VERSION):
    """Columns of well-formed rows, vectorized; None if any row needs the row-by-row parser, which then says
    which line is wrong and why."""
    cells = _fast_cells(body, version)
    if cells is None:
        return None
    try:
        columns = {name: _fast_column(name, cells[name]) for name in COLUMNS}
    except ValueError:
        return None
    empty = {name: np.array([not c for c in cells[name]], dtype=bool) for name in _SECOND}  # not a "nan" cell
    return columns if _fast_columns_valid(columns, empty, listed) else None


def _fast_columns_valid(columns, empty, listed) -> bool:
    """The row parser's rules on whole columns: listed instruments, heads, counts, values present or empty."""
    instrument, ok = columns["instrument"], np.ones(len(columns["time_s"]), dtype=bool)
    absent = np.all([empty[k] for k in _SECOND], axis=0)
    present = ~np.any([empty[k] for k in _SECOND], axis=0)
    for name, spec in INSTRUMENTS.items():
        rows = instrument == name
        ok[rows] &= (name in listed) & np.isin(columns["head"][rows], spec.heads)
        ok[rows] &= (present if spec.values == 2 else absent)[rows]
        ok[rows] &= ((np.abs(columns["count_1"][rows]) <= spec.count_max)
                     & ~(np.abs(columns["count_2"][rows]) > spec.count_max))
    ok &= np.isin(instrument, list(INSTRUMENTS))
    numeric = [k for k in COLUMNS if k not in ("instrument", "head")]
    finite = np.all([np.isfinite(columns[k]) | empty.get(k, False) for k in numeric], axis=0)
    positive = (columns["variance_1_deg2"] > 0) & ~(columns["variance_2_deg2"] <= 0)
    return bool(ok.all() and finite.all() and positive.all() and np.all(np.diff(columns["time_s"]) >= 0))


def _parse(path, text):
    lines = text.split("\n")
    if lines and lines[-1] == "":
        lines.pop()
    metadata, column_index, listed = _parse_header(path, lines)
    version = metadata["format_version"]
    columns = [name.strip() for name in lines[column_index].split(",")]
    if tuple(columns) != FILE_COLUMNS[version]:
        _fail(path, column_index + 1, f"columns must be {','.join(FILE_COLUMNS[version])} in format {version}")
    columns = _fast_columns(lines[column_index + 1:], listed, version)
    if columns is not None:
        return ObservationRecord(metadata=metadata, **columns)
    rows = []
    for index in range(column_index + 1, len(lines)):
        if not lines[index].strip():
            continue
        row = _parse_row(path, index + 1, lines[index], listed, version)
        if rows and row[0] < rows[-1][0]:
            _fail(path, index + 1, f"time_s goes backwards ({row[0]!r} after {rows[-1][0]!r})")
        rows.append(row)
    if not rows:
        _fail(path, len(lines), "no readings")
    return ObservationRecord(metadata=metadata, **dict(zip(COLUMNS, zip(*rows))))


def read_record(path):
    """Read an observation record; a malformed file raises GGFitError('path:LINE: reason')."""
    try:
        with open(path, encoding="utf-8-sig", newline=None) as stream:  # a spreadsheet's byte-order mark is no error
            text = stream.read()
    except (OSError, UnicodeDecodeError) as exc:
        raise GGFitError(f"{path}: cannot read: {exc}") from exc
    record = _parse(path, text)
    if EPOCH_KEY in record.metadata:
        try:
            parse_epoch_utc(record.metadata[EPOCH_KEY])
        except GGFitError as exc:
            raise GGFitError(f"{path}: header {EPOCH_KEY}: {exc}") from None
    return record


def _value(value, integer=False):
    if math.isnan(value):
        return ""
    return str(int(value)) if integer else repr(float(value))


def format_record(record):
    """The file text of a record in format FORMAT_VERSION (header keys from its metadata, standard title and
    units; a magnetometer row's values in field_nt and variance_nt2)."""
    own = {key: value for key, value in record.metadata.items() if key not in ("format_version", "units")}
    metadata = {"format_version": FORMAT_VERSION, **own, "units": UNITS}
    for key, value in metadata.items():
        if not _KEY.fullmatch(key) or "\n" in str(value) or "\r" in str(value):
            raise GGFitError(f"header key {_shown(key)} or its value cannot be written on one line")
    lines = [f"# {TITLE}"] + [f"# {key}: {value}" for key, value in metadata.items()]
    lines.append(",".join(FILE_COLUMNS[FORMAT_VERSION]))
    for i in range(len(record)):
        field = str(record.instrument[i]) == MAGNETOMETER
        value, variance = _value(record.angle_1_deg[i]), _value(record.variance_1_deg2[i])
        lines.append(",".join([_value(record.time_s[i]), str(record.instrument[i]), str(int(record.head[i])),
                               _value(record.count_1[i], integer=True), _value(record.count_2[i], integer=True),
                               "" if field else value, _value(record.angle_2_deg[i]), "" if field else variance,
                               _value(record.variance_2_deg2[i]), value if field else "", variance if field else ""]))
    return "\n".join(lines) + "\n"


def write_record(record, path):
    """Write a record atomically (files.write_text), checked first by the reader's rules."""
    path = os.fspath(path)
    text = format_record(record)
    _parse(path, text)
    try:
        write_text(path, text)
    except OSError as exc:
        raise GGFitError(f"{path}: cannot write: {exc}") from exc
