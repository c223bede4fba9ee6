"""A case at a date: the sun and the Greenwich angle from a UTC epoch (ephemeris.py), the orbit kept.

The paper holds the sun fixed; a dated case's sun longitude moves about 0.986 deg a day, linear in time
from the epoch (the rate changes by less than 0.0006 deg/day per day), which over a few orbits is more than
a sensor count (`fixed_sun_error_deg`). The Earth turns from the epoch's Greenwich angle; the field is the
IGRF's there (geomagnetic.py) unless the case's [field] gives its own dipole; an undated case keeps the
paper's DGRF 1970 dipole.
"""

from __future__ import annotations

import math
from dataclasses import replace
from datetime import datetime

import numpy as np

from ggfit.io.ephemeris import (
    SECONDS_PER_DAY,
    format_epoch_utc,
    greenwich_angle_deg,
    julian_date,
    obliquity_deg,
    parse_epoch_utc,
    sun_longitude_deg,
    sun_longitude_rate_deg_per_day,
)
from ggfit.io.geomagnetic import igrf_coefficients, igrf_dipole
from ggfit.model.cases import Case, Field, Sun, sun_direction_i
from ggfit.support.errors import GGFitError

EPOCH_KEY = "epoch_utc"  # the record header key: row times are seconds from it


def sun_at(jd: float, moving: bool = True) -> Sun:
    """The sun of the date: longitude, obliquity and (moving) the longitude's rate."""
    return Sun(sun_longitude_deg(jd), obliquity_deg(jd), sun_longitude_rate_deg_per_day(jd) if moving else 0.0)


def _dipole(field: Field) -> dict:
    return {"equatorial_field_t": field.equatorial_field_t, "pole_latitude_deg": field.pole_latitude_deg,
            "pole_longitude_deg": field.pole_longitude_deg}


def field_at(field: Field, epoch: datetime) -> Field:
    """The field of the epoch: its Greenwich angle and, unless a case file gave its own dipole, the IGRF there (its
    dipole and its full field to degree 13, `Field.coefficients`). A field that is already an IGRF (it has
    coefficients, which only the IGRF gives) is the IGRF of this epoch, not of the one it was made for."""
    angle = greenwich_angle_deg(julian_date(epoch))
    if _dipole(field) != _dipole(Field()) and not field.coefficients:  # a file's own, or an IGRF dipole ggfit wrote
        try:
            igrf = igrf_dipole(epoch)
        except GGFitError:  # outside the IGRF's years
            igrf = None
        if _dipole(field) != igrf:
            return replace(field, greenwich_angle_deg=angle)
    return replace(field, greenwich_angle_deg=angle, **igrf_dipole(epoch), coefficients=igrf_coefficients(epoch))


def case_at_epoch(case: Case, epoch: datetime | None) -> Case:
    """The case with the sun, the Greenwich angle and the IGRF of the epoch (None: the case as it is); a case flying
    a TLE or an ephemeris is tied to its own epoch_utc (its t = 0) and refuses another."""
    if epoch is None or (case.epoch_utc is not None and parse_epoch_utc(case.epoch_utc) == epoch):
        return case
    if case.trajectory is not None:
        raise GGFitError(f"the record's epoch {format_epoch_utc(epoch)} differs from the case's epoch_utc "
                         f"{case.epoch_utc}, the t = 0 of its orbit")
    return replace(case, sun=sun_at(julian_date(epoch)), field=field_at(case.field, epoch))


def record_epoch(record) -> datetime | None:
    """The epoch in a record's header, or None (the paper's fixed sunline and Greenwich angle 0)."""
    text = record.metadata.get(EPOCH_KEY)
    return None if text is None else parse_epoch_utc(text)


def epoch_metadata(epoch: datetime) -> dict:
    return {EPOCH_KEY: format_epoch_utc(epoch)}


def fixed_sun_error_deg(epoch: datetime, span_s: float) -> float:
    """The angle between the sunline held at the epoch and the sunline span_s later (deg)."""
    jd = julian_date(epoch)
    a, b = sun_direction_i(sun_at(jd, False)), sun_direction_i(sun_at(jd + span_s / SECONDS_PER_DAY, False))
    return math.degrees(math.acos(float(np.clip(a @ b, -1.0, 1.0))))


__all__ = ["EPOCH_KEY", "case_at_epoch", "epoch_metadata", "field_at", "fixed_sun_error_deg", "record_epoch", "sun_at"]
