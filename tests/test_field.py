"""The field at a record's epoch: the IGRF dipole, checked against ppigrf's own degree-1 field."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggfit.io.dates import case_at_epoch
from ggfit.io.ephemeris import parse_epoch_utc
from ggfit.model import constants as c
from ggfit.model.cases import CASES, Field
from ggfit.model.environment import dipole_axis_i, dipole_field_i

ppigrf = pytest.importorskip("ppigrf")

DIRECTION_DEG = 0.01  # the tolerance on direction
MAGNITUDE = 1e-3  # and on magnitude (0.1 %)


def _points():
    """Directions over the sphere (colatitude, east longitude, deg) at the 1400 km orbit's radius."""
    rng = np.random.default_rng(7)
    theta = np.degrees(np.arccos(rng.uniform(-1.0, 1.0, 12)))
    phi = rng.uniform(-180.0, 180.0, 12)
    return theta, phi


@pytest.mark.parametrize("date", ["1970-01-01T00:00:00", "2000-01-01T00:00:00", "2025-07-02T12:00:00"])
def test_the_dated_dipole_is_the_igrfs_degree_1_field(date):
    epoch = parse_epoch_utc(date)
    case = case_at_epoch(CASES["I"], epoch)
    field = Field(case.field.equatorial_field_t, case.field.pole_latitude_deg, case.field.pole_longitude_deg, 0.0)
    r_m = c.R_EARTH_M + CASES["I"].orbit.altitude_m
    theta, phi = _points()
    br, bth, bph = (x.ravel() for x in ppigrf.igrf_gc(r_m / 1e3, theta, phi, epoch.replace(tzinfo=None),
                                                       max_degree=1))
    for k in range(len(theta)):
        t, p = math.radians(theta[k]), math.radians(phi[k])
        r_hat = np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])
        th_hat = np.array([math.cos(t) * math.cos(p), math.cos(t) * math.sin(p), -math.sin(t)])
        ph_hat = np.array([-math.sin(p), math.cos(p), 0.0])
        want = (br[k] * r_hat + bth[k] * th_hat + bph[k] * ph_hat) * 1e-9  # T, Earth-fixed
        got = np.array(dipole_field_i(0.0, r_hat, r_m, field)).ravel()  # i = Earth-fixed at Greenwich angle 0
        angle = math.degrees(math.acos(np.clip(got @ want / np.linalg.norm(got) / np.linalg.norm(want), -1, 1)))
        assert angle < DIRECTION_DEG
        assert abs(np.linalg.norm(got) / np.linalg.norm(want) - 1.0) < MAGNITUDE


def test_a_2025_record_uses_the_2025_field_and_undated_cases_keep_dgrf_1970():
    undated = CASES["I"]
    assert undated.field == Field()  # DGRF 1970, the paper's
    dated = case_at_epoch(undated, parse_epoch_utc("2025-01-01T00:00:00"))
    axis_1970 = np.array(dipole_axis_i(0.0, undated.field)).ravel()
    axis_2025 = np.array(dipole_axis_i(0.0, Field(dated.field.equatorial_field_t, dated.field.pole_latitude_deg,
                                                  dated.field.pole_longitude_deg, 0.0))).ravel()
    # the measurement: 2.24 deg between the axes, the field 3.6 % weaker
    assert math.degrees(math.acos(axis_1970 @ axis_2025)) == pytest.approx(2.24, abs=0.01)
    weaker = 1.0 - dated.field.equatorial_field_t / undated.field.equatorial_field_t
    assert weaker == pytest.approx(0.0387, abs=0.001)


def test_a_case_file_dipole_is_kept_at_an_epoch():
    own = Field(3.0e-5, 80.0, -72.0)
    case = case_at_epoch(CASES["I"].__class__("mine", CASES["I"].orbit, CASES["I"].sun, own),
                         parse_epoch_utc("2025-01-01T00:00:00"))
    assert (case.field.equatorial_field_t, case.field.pole_latitude_deg) == (3.0e-5, 80.0)
    assert case.field.greenwich_angle_deg != 0.0


def test_an_epoch_outside_the_igrf_is_refused():
    from ggfit.support.errors import GGFitError

    with pytest.raises(GGFitError, match="IGRF-14 field covers 1900-2030"):
        case_at_epoch(CASES["I"], parse_epoch_utc("2031-01-01T00:00:00"))
