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


def _ppigrf_field_t(epoch, r_m, theta, phi, max_degree):
    """ppigrf's field (T) at the points, Earth-fixed Cartesian (N, 3)."""
    br, bth, bph = (x.ravel() for x in ppigrf.igrf_gc(r_m / 1e3, theta, phi, epoch.replace(tzinfo=None),
                                                       max_degree=max_degree))
    t, p = np.radians(theta), np.radians(phi)
    r_hat = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)], axis=1)
    th_hat = np.stack([np.cos(t) * np.cos(p), np.cos(t) * np.sin(p), -np.sin(t)], axis=1)
    ph_hat = np.stack([-np.sin(p), np.cos(p), np.zeros_like(p)], axis=1)
    return r_hat, (br[:, None] * r_hat + bth[:, None] * th_hat + bph[:, None] * ph_hat) * 1e-9


def _agree(got, want):
    angle = math.degrees(math.acos(np.clip(got @ want / np.linalg.norm(got) / np.linalg.norm(want), -1, 1)))
    assert angle < DIRECTION_DEG
    assert abs(np.linalg.norm(got) / np.linalg.norm(want) - 1.0) < MAGNITUDE


@pytest.mark.parametrize("date", ["1970-01-01T00:00:00", "2000-01-01T00:00:00", "2025-07-02T12:00:00"])
def test_the_full_field_option_is_the_igrf_to_degree_13(date):
    """The truth's full field (environment.igrf_field_i of geomagnetic.igrf_coefficients) against ppigrf."""
    from ggfit.io.geomagnetic import igrf_coefficients
    from ggfit.model.environment import igrf_field_i

    epoch = parse_epoch_utc(date)
    coefficients = igrf_coefficients(epoch)
    r_m = c.R_EARTH_M + CASES["I"].orbit.altitude_m
    theta, phi = _points()
    r_hat, want = _ppigrf_field_t(epoch, r_m, theta, phi, 13)
    for k in range(len(theta)):
        _agree(np.array(igrf_field_i(0.0, r_hat[k], r_m, Field(), coefficients)).ravel(), want[k])
    # over the pole, where the colatitude form is singular (ppigrf's is NaN), the polynomial form is finite
    pole = np.array(igrf_field_i(0.0, np.array([0.0, 0.0, 1.0]), r_m, Field(), coefficients)).ravel()
    assert np.all(np.isfinite(pole)) and np.linalg.norm(pole) > 1e-5


def test_a_truth_of_the_full_field_needs_an_epoch(tmp_path, capsys):
    from ggfit.cli import main

    assert main(["observe", "--case", "I", "--truth-field", "igrf", "--out", str(tmp_path / "o.csv")]) == 2
    assert "--truth-field igrf needs --epoch" in capsys.readouterr().err


def test_the_full_field_truth_is_the_same_through_the_cli_and_the_api(tmp_path):
    """`observe --truth-field igrf` and ggfit.observe(truth_field="igrf") read the same truth; the full field
    moves the readings away from the dipole truth's (the higher degrees are about 15 % of the torque here)."""
    import ggfit
    from ggfit.cli import main
    from ggfit.io.record import read_record

    date, out = "2025-03-01T00:00:00", tmp_path / "o.csv"
    argv = ["observe", "--case", "I", "--count", "30", "--epoch", date, "--truth-field", "igrf", "--out", str(out)]
    assert main(argv) == 0
    cli, api = read_record(out), ggfit.observe("I", seed=1, count=30, epoch=date, truth_field="igrf")
    dipole = ggfit.observe("I", seed=1, count=30, epoch=date)
    assert np.array_equal(cli.time_s, api.time_s) and np.allclose(cli.angle_1_deg, api.angle_1_deg, atol=1e-9)
    assert not np.array_equal(api.count_1, dipole.count_1)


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


def test_the_truths_field_option_reaches_the_dynamics():
    """Physics.field_coefficients of degree 1 is the dated dipole itself (same torque to rounding); degree 13 is not."""
    from dataclasses import replace

    from ggfit.io.geomagnetic import igrf_coefficients
    from ggfit.model.dynamics import Physics, build_model
    from ggfit.model.satellite import ACTUAL

    epoch = parse_epoch_utc("2025-03-01T00:00:00")
    case = case_at_epoch(CASES["I"], epoch)
    x = np.array([0.01, -0.02, 0.03, 1e-5, -case.orbit.mean_motion_rad_s, 2e-5, 0.1, 0.0])
    p = np.zeros(9)
    p[6:9] = (3e-5, -2e-5, 4e-5)  # Wb m: a dipole large enough that the field's torque shows

    def rates(physics):
        model = build_model(ACTUAL, case, physics)
        return np.array([np.array(model.f(t, x, p)).ravel() for t in (0.0, 1234.5, 4000.0)])

    dipole = rates(Physics())
    degree_1 = rates(replace(Physics(), field_coefficients=igrf_coefficients(epoch, 1)))
    full = rates(replace(Physics(), field_coefficients=igrf_coefficients(epoch)))
    magnetic = dipole[:, 3:6] - rates(replace(Physics(), magnetic=False))[:, 3:6]  # rad/s^2 of the field's torque
    np.testing.assert_allclose(degree_1, dipole, rtol=1e-9, atol=1e-18)
    # at 1400 km the higher degrees move the field's torque by some 15 % (measured 0.16 of it at t = 1234.5 s)
    assert np.max(np.abs(full[:, 3:6] - dipole[:, 3:6])) > 0.05 * np.max(np.abs(magnetic))
