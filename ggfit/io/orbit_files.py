"""Ephemeris files: a CSV of time, position, velocity, or a CCSDS Orbit Ephemeris Message (OEM, KVN).

CSV: ``#`` comments, the header CSV_HEADER, one row per time: t_s from the case's epoch_utc, r and v in the
inertial frame i. OEM (CCSDS 502.0-B, read by ccsds-ndm; km, km/s): CENTER_NAME EARTH, TIME_SYSTEM UTC and
REF_FRAME TEME, EME2000 or GCRF, taken as i (they differ by precession, 0.3 deg in 2020, left to the file's maker);
any other (an Earth-fixed ITRF, GPS time) is refused, not taken as i. `oem_text` writes one.
"""

from __future__ import annotations

from datetime import datetime
from pathlib import Path

import numpy as np

from ggfit.io.ephemeris import seconds_after, utc_after
from ggfit.model.constants import R_EARTH_M
from ggfit.model.orbit import Ephemeris
from ggfit.support.errors import GGFitError
from ggfit.support.files import write_text

CSV_HEADER = "t_s,x_m,y_m,z_m,vx_m_s,vy_m_s,vz_m_s"
NUMBER_FORMAT = "{:.6f}"  # 1 micrometre, 1 micrometre/s: far below the interpolation's error
OEM_METADATA = {  # what an OEM segment may say (i is geocentric and quasi-inertial, its times UTC), and the fix
    "center_name": (("EARTH",), "a geocentric ephemeris"),
    "time_system": (("UTC",), "convert its epochs to UTC first"),
    "ref_frame": (("TEME", "EME2000", "GCRF"), "rotate an Earth-fixed (ITRF) ephemeris into an inertial frame first"),
}


POLAR_RADIUS_M = 6356752.0  # WGS 84: no orbit comes closer to the centre
FAR_RADIUS_M = 1.0e9  # beyond the Moon: an orbit's positions in other units, not a gravity-gradient satellite's


def _checked(ephemeris: Ephemeris, path, units: str) -> Ephemeris:
    """Refuse positions inside the Earth or beyond the Moon: a file in other units than it says (km for m)."""
    radius = np.linalg.norm(ephemeris.r_m, axis=1)
    k = int(np.argmax((radius < POLAR_RADIUS_M) | (radius > FAR_RADIUS_M)))
    if not POLAR_RADIUS_M <= radius[k] <= FAR_RADIUS_M:
        where = "inside the Earth" if radius[k] < POLAR_RADIUS_M else "beyond the Moon"
        raise GGFitError(f"{path}: the position at t_s {ephemeris.t_s[k]:.6g} is {radius[k]:.6g} m from the centre, "
                         f"{where} (R_E = {R_EARTH_M:.0f} m): positions and velocities must be in {units}")
    return ephemeris


def csv_text(ephemeris: Ephemeris, title: str = "") -> str:
    lines = [f"# ggfit ephemeris{': ' + title if title else ''}", CSV_HEADER]
    for t, r, v in zip(ephemeris.t_s, ephemeris.r_m, ephemeris.v_m_s):
        lines.append(",".join(NUMBER_FORMAT.format(x) for x in (t, *r, *v)))
    return "\n".join(lines) + "\n"


def write_csv(path, ephemeris: Ephemeris, title: str = "") -> None:
    write_text(path, csv_text(ephemeris, title))


def read_csv(path) -> Ephemeris:
    rows, header = [], None
    try:
        text = Path(path).read_text(encoding="utf-8-sig")  # a spreadsheet's byte-order mark is no error
    except UnicodeDecodeError:
        raise GGFitError(f"{path}: not a UTF-8 text file") from None
    except OSError as exc:
        raise GGFitError(f"{path}: cannot read ({exc.strerror or exc})") from None
    for number, line in enumerate(text.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        if header is None:
            header = line.replace(" ", "")
            if header != CSV_HEADER:
                raise GGFitError(f"{path}: line {number}: expected the header {CSV_HEADER}")
            continue
        try:
            rows.append([float(x) for x in line.split(",")])
        except ValueError:
            raise GGFitError(f"{path}: line {number}: not 7 numbers") from None
        if len(rows[-1]) != 7:
            raise GGFitError(f"{path}: line {number}: expected 7 numbers, got {len(rows[-1])}")
    if not rows:
        raise GGFitError(f"{path}: no ephemeris rows")
    data = np.array(rows)
    return _checked(Ephemeris(data[:, 0], data[:, 1:4], data[:, 4:7], source=str(path)), path, "m and m/s")


def oem_text(ephemeris: Ephemeris, epoch: datetime, object_name: str = "GGSAT", frame: str = "TEME") -> str:
    """A one-segment KVN OEM (CCSDS 502.0-B-2) of the table: UTC dates from the epoch (leap seconds counted), km
    and km/s."""
    dates = utc_after(epoch, ephemeris.t_s)
    lines = ["CCSDS_OEM_VERS = 2.0", f"CREATION_DATE = {utc_after(epoch, 0.0)[0]}", "ORIGINATOR = ggfit", "",
             "META_START", f"OBJECT_NAME = {object_name}", "OBJECT_ID = UNKNOWN", "CENTER_NAME = EARTH",
             f"REF_FRAME = {frame}", "TIME_SYSTEM = UTC", f"START_TIME = {dates[0]}", f"STOP_TIME = {dates[-1]}",
             "META_STOP", ""]
    for date, r, v in zip(dates, ephemeris.r_m / 1e3, ephemeris.v_m_s / 1e3):
        lines.append(date + " " + " ".join(f"{x:.9f}" for x in (*r, *v)))
    return "\n".join(lines) + "\n"


def read_oem(path, epoch: datetime) -> Ephemeris:
    """The first segment of an OEM file, times in s from the epoch (ccsds-ndm reads the file)."""
    try:
        from ccsds_ndm.ndm_io import NdmIo
    except ImportError:
        raise GGFitError(f"{path}: reading an OEM needs the ccsds-ndm package (pip install ccsds-ndm)") from None
    try:
        segment = NdmIo().from_path(str(path)).body.segment[0]
    except (OSError, ValueError, KeyError, AttributeError, IndexError, TypeError) as exc:  # the reader's own
        raise GGFitError(f"{path}: not a readable OEM ({type(exc).__name__}: {exc})") from None
    for key, (allowed, fix) in OEM_METADATA.items():
        value = str(getattr(segment.metadata, key, "") or "").strip().upper()
        if value not in allowed:
            raise GGFitError(f"{path}: {key.upper()} = {value or '(none)'}, not {' or '.join(allowed)}: {fix}")
    lines = segment.data.state_vector
    try:
        t = seconds_after(epoch, [line.epoch for line in lines])
    except GGFitError as exc:
        raise GGFitError(f"{path}: {exc}") from None
    data = np.array([[float(getattr(line, k).value) * 1e3 for k in ("x", "y", "z", "x_dot", "y_dot", "z_dot")]
                     for line in lines]).reshape(-1, 6)
    return _checked(Ephemeris(t, data[:, 0:3], data[:, 3:6], source=str(path)), path, "km and km/s")


def read_ephemeris(path, epoch: datetime | None) -> Ephemeris:
    """A CSV (.csv) or an OEM (.oem, .txt, anything else) ephemeris file."""
    if str(path).lower().endswith(".csv"):
        return read_csv(path)
    if epoch is None:
        raise GGFitError(f"{path}: an OEM's dates need the case's epoch_utc")
    return read_oem(path, epoch)


__all__ = ["CSV_HEADER", "OEM_METADATA", "csv_text", "oem_text", "read_csv", "read_ephemeris", "read_oem", "write_csv"]
