"""The date-to-geometry formulae against published worked examples (Meeus, Astronomical Algorithms, 2nd ed.)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggfit.io.ephemeris import greenwich_angle_deg, julian_date, parse_epoch_utc, sun_radec_deg
from ggfit.support.errors import GGFitError


def _unit(ra_deg, dec_deg):
    ra, dec = math.radians(ra_deg), math.radians(dec_deg)
    return np.array([math.cos(dec) * math.cos(ra), math.cos(dec) * math.sin(ra), math.sin(dec)])


def test_julian_date_of_known_instants():
    assert julian_date(parse_epoch_utc("2000-01-01T12:00:00Z")) == 2451545.0
    assert julian_date(parse_epoch_utc("1987-04-10T00:00:00")) == 2446895.5  # Meeus example 12.a


def test_sun_direction_within_a_hundredth_of_a_degree_of_meeus_example_25a():
    # 1992 October 13, 0h TD: apparent RA 13h13m31.4s, declination -7 deg 47' 06" (Meeus example 25.a,
    # from the full VSOP87 theory). TD - UT (about a minute) moves the sun by 0.0007 deg: neglected.
    ra, dec = sun_radec_deg(julian_date(parse_epoch_utc("1992-10-13T00:00:00")))
    want = _unit(15.0 * (13 + 13 / 60 + 31.4 / 3600), -(7 + 47 / 60 + 6 / 3600))
    angle_deg = math.degrees(math.acos(min(1.0, float(_unit(ra, dec) @ want))))
    assert angle_deg < 0.01


@pytest.mark.parametrize(("iso", "want_deg"), [
    ("1987-04-10T00:00:00", 15.0 * (13 + 10 / 60 + 46.3668 / 3600)),  # Meeus example 12.a
    ("1987-04-10T19:21:00", 15.0 * (8 + 34 / 60 + 57.0896 / 3600)),  # Meeus example 12.b
])
def test_greenwich_mean_sidereal_angle(iso, want_deg):
    # Both examples are the IAU 1982 expression itself: agreement to 1e-6 deg (0.0002 s of time).
    assert greenwich_angle_deg(julian_date(parse_epoch_utc(iso))) == pytest.approx(want_deg, abs=1e-6)


@pytest.mark.parametrize(("text", "message"), [
    ("1970-13-01T00:00:00", "expected an ISO 8601 UTC time"),
    ("yesterday", "expected an ISO 8601 UTC time"),
    ("1970-03-21T00:00:00+02:00", "give it in UTC"),
    ("1900-01-01T00:00:00", "only in 1950-2050"),
])
def test_bad_epochs_are_refused_in_one_line(text, message):
    with pytest.raises(GGFitError, match=message):
        parse_epoch_utc(text)
