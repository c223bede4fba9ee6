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
    dipole = ggfit.observe("I", seed=1, count=30, epoch=date, truth_field="dipole")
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
    dated = case_at_epoch(CASES["I"], epoch)
    case = replace(dated, field=replace(dated.field, coefficients=()))  # the dipole of the epoch alone
    x = np.array([0.01, -0.02, 0.03, 1e-5, -case.orbit.mean_motion_rad_s, 2e-5, 0.1, 0.0])
    p = np.zeros(9)
    p[6:9] = (3e-5, -2e-5, 4e-5)  # Wb m: a dipole large enough that the field's torque shows

    def rates(physics, flown=case):
        model = build_model(ACTUAL, flown, physics)
        return np.array([np.array(model.f(t, x, p)).ravel() for t in (0.0, 1234.5, 4000.0)])

    dipole = rates(Physics())
    degree_1 = rates(replace(Physics(), field_coefficients=igrf_coefficients(epoch, 1)))
    full = rates(replace(Physics(), field_coefficients=igrf_coefficients(epoch)))
    magnetic = dipole[:, 3:6] - rates(replace(Physics(), magnetic=False))[:, 3:6]  # rad/s^2 of the field's torque
    np.testing.assert_allclose(degree_1, dipole, rtol=1e-9, atol=1e-18)
    # at 1400 km the higher degrees move the field's torque by some 15 % (measured 0.16 of it at t = 1234.5 s)
    assert np.max(np.abs(full[:, 3:6] - dipole[:, 3:6])) > 0.05 * np.max(np.abs(magnetic))
    # the dated case's own model (its fitting model's field, tabulated) is the full field: to 1e-5 of its torque
    # (the table's 0.01 nT of some 20000 nT)
    tabulated = rates(Physics(), dated)
    assert np.max(np.abs(tabulated[:, 3:6] - full[:, 3:6])) < 1e-5 * np.max(np.abs(magnetic))


# --- the fitting model's field: a dated case flies the full IGRF at the actual position ---------------------------

TABLE_NT = 1.0  # the tolerance: the field along the orbit matches the IGRF package to 1 nT
DATED = "2025-03-01T00:00:00"


def _ppigrf_along(case, t_s, r_i, epoch):
    """ppigrf's field (T, inertial) at positions r_i (N, 3; m) at times t_s from the case's Greenwich angle; the
    coefficients of the epoch, as the model holds them over its span."""
    angle = np.radians(case.field.greenwich_angle_deg) + c.EARTH_RATE_RAD_S * np.asarray(t_s)
    ca_, sa = np.cos(angle), np.sin(angle)
    r_e = np.stack([ca_ * r_i[:, 0] + sa * r_i[:, 1], -sa * r_i[:, 0] + ca_ * r_i[:, 1], r_i[:, 2]], axis=1)
    radius = np.linalg.norm(r_e, axis=1)
    theta = np.degrees(np.arccos(r_e[:, 2] / radius))
    phi = np.degrees(np.arctan2(r_e[:, 1], r_e[:, 0]))
    b_e = np.array([_ppigrf_field_t(epoch, radius[k], theta[k:k + 1], phi[k:k + 1], 13)[1][0]
                    for k in range(len(radius))])
    return np.stack([ca_ * b_e[:, 0] - sa * b_e[:, 1], sa * b_e[:, 0] + ca_ * b_e[:, 1], b_e[:, 2]], axis=1)


def test_the_field_along_the_orbit_is_ppigrfs():
    """The fitting model's field of a dated case, on the paper's circular orbit (along_orbit.field_table, a map of the
    Earth-fixed field) and on a TLE orbit (the 18-column table), against ppigrf at the same points: 1 nT; and the
    model's own reading |B_b|."""
    from ggfit.estimation.fit import fitting_model
    from ggfit.io import config
    from ggfit.model import orbit as orbits
    from ggfit.model.along_orbit import along_orbit, field_table

    rng = np.random.default_rng(3)
    t_s = np.sort(rng.uniform(-86400.0, 86400.0, 12))
    t_map = np.r_[t_s, 10 * 86400.0, 41.5 * 86400.0]  # the circular orbit's map of the field holds at any time
    circular = case_at_epoch(CASES["I"], parse_epoch_utc(DATED))
    tle = config.load_case("docs/examples/sso-1400km.toml")
    assert circular.field.coefficients and tle.field.coefficients  # dated: the full IGRF
    for case, epoch, table, times in (
        (circular, parse_epoch_utc(DATED), lambda t: np.array(field_table(circular)(t)).ravel(), t_map),
        (tle, parse_epoch_utc(tle.epoch_utc), lambda t: np.array(along_orbit(tle).at(t)[4]).ravel(), t_s),
    ):
        r_i, _ = orbits.source_of(case).state(times)
        want = _ppigrf_along(case, times, r_i, epoch)
        got = np.array([table(t) for t in times])
        assert np.max(np.abs(got - want)) * 1e9 < TABLE_NT
        model = fitting_model(case)
        x = np.array([0.02, -0.01, 0.05, 0.0, -case.orbit.mean_motion_rad_s, 0.0, 0.0, 0.0])
        reading = np.array([np.linalg.norm(np.array(model.field_body(t, x)).ravel()) for t in times])
        assert np.max(np.abs(reading - np.linalg.norm(want, axis=1))) * 1e9 < TABLE_NT


def test_the_paper_cases_keep_the_1970_dipole_and_case_i_fits_as_before():
    """Undated cases carry no full field, and the case I twin fit (seed 1) is the one measured before the full field
    existed, to 1e-9 of each unknown."""
    from ggfit.experiment.twin import twin_fit

    assert all(not case.field.coefficients for case in CASES.values())
    before = [-0.0019430214058323524, -0.0015306803159261164, -0.007368609991487741, 1.048800752441871,
              -0.0811431771057845, 0.5801213779036657, -1.3340938050083214e-06, 6.79308689485764e-07,
              -2.5932154378064325e-06]  # rad, m, Wb m: main at 7b9f924
    fitted = twin_fit(CASES["I"], instruments=("sun",), seed=1).result
    np.testing.assert_allclose(fitted.params, before, rtol=1e-9, atol=0.0)
    assert fitted.cost == pytest.approx(47.86758924947828, rel=1e-9)


def test_observe_takes_a_dated_cases_own_epoch(tmp_path, capsys):
    """`ggfit observe` of a TLE case without --epoch dates the record at the case's epoch_utc (and says so), as
    ggfit.observe does."""
    import ggfit
    from ggfit.cli import main
    from ggfit.io.record import read_record

    path, out = "docs/examples/sso-1400km.toml", tmp_path / "o.csv"
    assert main(["observe", "--case", path, "--instruments", "sun", "--count", "10", "--out", str(out)]) == 0
    assert "the record's epoch is the case's epoch_utc 2026-03-01T06:00:00Z" in capsys.readouterr().out
    cli, api = read_record(out), ggfit.observe(path, instruments=("sun",), count=10)
    assert parse_epoch_utc(cli.metadata["epoch_utc"]) == parse_epoch_utc("2026-03-01T06:00:00Z")
    assert cli.metadata["epoch_utc"] == api.metadata["epoch_utc"]
    assert np.array_equal(cli.count_1, api.count_1)


def test_the_kernels_read_the_table_after_differentiating_and_agree_with_the_direct_jacobian():
    """A dated case's kernels (compiled.symbolic_kernels: the table's values an input while differentiating) give the
    rhs_var of the plain Jacobian of f_lit, on the paper's orbit (the field's map) and on a TLE orbit (18 columns)."""
    import casadi as ca

    from ggfit.estimation.fit import fitting_model
    from ggfit.io import config
    from ggfit.model.compiled import symbolic_kernels
    from ggfit.model.dynamics import N_STATES

    x = np.array([0.02, -0.01, 0.05, 1e-5, -9.2e-4, 2e-5, 0.1, 0.001])
    params = np.array([0.01, -0.02, 0.03, 0.5, -0.2, 0.1, 3e-6, -2e-6, 1e-6])
    seed = np.random.default_rng(2).normal(size=(N_STATES, N_STATES + 9))
    for case in (case_at_epoch(CASES["I"], parse_epoch_utc(DATED)), config.load_case("docs/examples/sso-1400km.toml")):
        model = fitting_model(case)
        assert model.environment is not None
        t, xs, p, lit, s = (ca.SX.sym(n, *d) for n, d in (("t", (1,)), ("x", (N_STATES,)), ("p", (9,)), ("lit", (1,)),
                                                           ("s", (N_STATES, N_STATES + 9))))
        xdot = model.f_lit(t, xs, p, lit)
        ds = ca.jacobian(xdot, xs) @ s + ca.horzcat(ca.SX(N_STATES, N_STATES), ca.jacobian(xdot, p))
        direct = ca.Function("direct", [t, xs, p, lit, s], [xdot, ds])
        kernel = symbolic_kernels(model).rhs_var
        for when in (0.0, 3000.0, 40000.0):
            want = [np.array(v) for v in direct(when, x, params, 1.0, seed)]
            got = [np.array(v) for v in kernel(when, x, params, 1.0, seed)]
            for g, w in zip(got, want):
                np.testing.assert_allclose(g, w, rtol=1e-12, atol=1e-18)
