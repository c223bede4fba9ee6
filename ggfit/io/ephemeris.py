"""Dates to geometry: the sun's ecliptic longitude and the Greenwich angle from a UTC epoch.

Low precision is enough for 0.1 deg sensors: the sun from the Astronomical Almanac's low-precision
formulae (section C: 0.01 deg in 1950-2050), apparent longitude of date, TT - UTC neglected (0.0007 deg);
the Greenwich mean sidereal angle from IAU 1982 (Aoki et al.), UT1 taken as UTC (< 0.004 deg).
Time from an epoch is elapsed SI seconds; UTC labels go through TAI with ERFA's leap-second table, so a
span across a leap second (2016-12-31T23:59:60) is labelled right (`utc_after`, `seconds_between`).
"""

from __future__ import annotations

import math
import re
import warnings
from datetime import UTC, datetime, timedelta

import numpy as np

from ggfit.support.errors import GGFitError

J2000_JD = 2451545.0  # 2000 January 1, 12h
UNIX_EPOCH_JD = 2440587.5  # 1970 January 1, 0h UTC
SECONDS_PER_DAY = 86400.0
VALID_YEARS = (1950, 2050)  # the Almanac's stated span for the low-precision sun


def parse_epoch_utc(text: str) -> datetime:
    """An ISO 8601 UTC instant ('1970-03-21T00:00:00', optionally with 'Z' (or RFC 3339's 'z') or '+00:00')."""
    value = text.strip() if isinstance(text, str) else ""  # not a text: refused as the empty text is
    try:
        epoch = datetime.fromisoformat(value[:-1] + "+00:00" if value.endswith(("Z", "z")) else value)
    except ValueError:
        raise GGFitError(f"epoch {text!r}: expected an ISO 8601 UTC time such as 1970-03-21T00:00:00") from None
    if epoch.tzinfo is None:
        epoch = epoch.replace(tzinfo=UTC)
    elif epoch.utcoffset().total_seconds() != 0.0:
        raise GGFitError(f"epoch {text!r}: give it in UTC (offset +00:00 or 'Z')")
    if not VALID_YEARS[0] <= epoch.year <= VALID_YEARS[1]:
        raise GGFitError(f"epoch {text!r}: the solar ephemeris holds 0.01 deg only in {VALID_YEARS[0]}-{VALID_YEARS[1]}")
    return epoch


def format_epoch_utc(epoch: datetime) -> str:
    """The ISO 8601 form written into records and AEM files (microseconds kept, 'Z' for UTC)."""
    return epoch.astimezone(UTC).strftime("%Y-%m-%dT%H:%M:%S.%fZ")


def julian_date(epoch: datetime) -> float:
    """Julian date of a UTC instant (days)."""
    return UNIX_EPOCH_JD + epoch.astimezone(UTC).timestamp() / SECONDS_PER_DAY


def _tai_jd(epoch: datetime) -> tuple[float, float]:
    """The two-part TAI Julian date of a UTC instant (ERFA dtf2d then utctai)."""
    import erfa

    e = epoch.astimezone(UTC)
    with warnings.catch_warnings():  # ERFA's "dubious year": outside its table, the last offset is kept
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        u1, u2 = erfa.dtf2d("UTC", e.year, e.month, e.day, e.hour, e.minute, e.second + e.microsecond * 1e-6)
        return erfa.utctai(u1, u2)


def utc_after(epoch: datetime, t_s) -> list[str]:
    """ISO 8601 UTC labels (microseconds, no zone letter) of the instants t_s elapsed SI seconds after the epoch;
    a label inside a leap second reads 23:59:60."""
    import erfa

    t_s = np.atleast_1d(np.asarray(t_s, dtype=float))
    tai1, tai2 = _tai_jd(epoch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        u1, u2 = erfa.taiutc(np.full(t_s.shape, tai1), tai2 + t_s / SECONDS_PER_DAY)
        year, month, day, hmsf = erfa.d2dtf("UTC", 6, u1, u2)
    return [f"{y:04d}-{m:02d}-{d:02d}T{h[0]:02d}:{h[1]:02d}:{h[2]:02d}.{h[3]:06d}"
            for y, m, d, h in zip(year, month, day, hmsf)]


_LABEL = re.compile(r"(\d{4})-(?:(\d{2})-(\d{2})|(\d{3}))T(\d{2}):(\d{2}):(\d{2}(?:\.\d*)?)Z?", re.ASCII)


def seconds_after(epoch: datetime, labels) -> np.ndarray:
    """Elapsed SI seconds from the epoch to each UTC label (YYYY-MM-DDThh:mm:ss[.f] or the day of year YYYY-DDDT...,
    as CCSDS writes them; 23:59:60 inside a leap second), leap seconds counted: the inverse of `utc_after`."""
    import erfa

    fields = []
    for label in labels:
        match = _LABEL.fullmatch(str(label).strip())
        if match is None:
            raise GGFitError(f"UTC date {str(label)!r}: expected YYYY-MM-DDThh:mm:ss or YYYY-DDDThh:mm:ss")
        year, month, day, doy, hour, minute, second = match.groups()
        if doy is not None:
            first = datetime(int(year), 1, 1) + timedelta(days=int(doy) - 1)
            month, day = first.month, first.day
        fields.append((int(year), int(month), int(day), int(hour), int(minute), float(second)))
    columns = np.array(fields, dtype=float).reshape(-1, 6).T
    tai1, tai2 = _tai_jd(epoch)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        try:
            u1, u2 = erfa.dtf2d("UTC", *columns[:5].astype(int), columns[5])
        except erfa.ErfaError as exc:
            raise GGFitError(f"UTC dates: {exc}") from None
        a1, a2 = erfa.utctai(u1, u2)
    return ((a1 - tai1) + (a2 - tai2)) * SECONDS_PER_DAY


def seconds_between(start: datetime, stop: datetime) -> float:
    """Elapsed SI seconds from one UTC instant to another, leap seconds counted."""
    a, b = _tai_jd(start), _tai_jd(stop)
    return ((b[0] - a[0]) + (b[1] - a[1])) * SECONDS_PER_DAY


def sun_longitude_deg(jd: float) -> float:
    """Apparent ecliptic longitude of the sun (deg, 0..360), Astronomical Almanac low precision."""
    n = jd - J2000_JD
    mean_longitude = 280.460 + 0.9856474 * n
    anomaly = math.radians(357.528 + 0.9856003 * n)
    return (mean_longitude + 1.915 * math.sin(anomaly) + 0.020 * math.sin(2.0 * anomaly)) % 360.0


def sun_longitude_rate_deg_per_day(jd: float) -> float:
    """d/dt of `sun_longitude_deg` (deg/day): 0.953 in early July to 1.019 in early January."""
    anomaly = math.radians(357.528 + 0.9856003 * (jd - J2000_JD))
    return 0.9856474 + math.radians(0.9856003) * (1.915 * math.cos(anomaly) + 0.040 * math.cos(2.0 * anomaly))


def obliquity_deg(jd: float) -> float:
    """Obliquity of the ecliptic (deg), Astronomical Almanac low precision."""
    return 23.439 - 0.0000004 * (jd - J2000_JD)


def greenwich_angle_deg(jd: float) -> float:
    """Greenwich mean sidereal angle (deg, 0..360), IAU 1982, UT1 = UTC."""
    d = jd - J2000_JD
    t = d / 36525.0
    return (280.46061837 + 360.98564736629 * d + 0.000387933 * t**2 - t**3 / 38710000.0) % 360.0


def sun_radec_deg(jd: float) -> tuple[float, float]:
    """Right ascension (0..360) and declination of the sun (deg), from its longitude and the obliquity."""
    lam, eps = math.radians(sun_longitude_deg(jd)), math.radians(obliquity_deg(jd))
    ra = math.degrees(math.atan2(math.cos(eps) * math.sin(lam), math.cos(lam))) % 360.0
    return ra, math.degrees(math.asin(math.sin(eps) * math.sin(lam)))


__all__ = ["format_epoch_utc", "greenwich_angle_deg", "julian_date", "obliquity_deg", "parse_epoch_utc",
           "seconds_after", "seconds_between", "sun_longitude_deg", "sun_longitude_rate_deg_per_day", "sun_radec_deg",
           "utc_after"]
