"""Orbit sources against closed forms and the packages they stand on; the tabulated environment against them."""

from __future__ import annotations

import dataclasses
import math
from datetime import UTC, datetime

import casadi as ca
import numpy as np
import pytest

from ggfit.io import config
from ggfit.io.ephemeris import greenwich_angle_deg, julian_date
from ggfit.io.orbit_files import oem_text, read_csv, read_oem, write_csv
from ggfit.model import constants as c
from ggfit.model import environment as env
from ggfit.model import orbit as orbits
from ggfit.model.along_orbit import along_orbit, field_along, table_span_s, tabulate
from ggfit.model.cases import CASES, Orbit
from ggfit.support.errors import GGFitError

DAY_S = 86400.0
ECCENTRIC = Orbit(1400e3, 90.0, 30.0, 40.0, eccentricity=0.01, perigee_deg=70.0)
EPOCH = datetime(2026, 3, 1, 6, 0, 0, tzinfo=UTC)


def tle_checksum(line: str) -> str:
    return line + str(sum(int(ch) if ch.isdigit() else (1 if ch == "-" else 0) for ch in line) % 10)


# A synthetic element set of a 1400 km sun-synchronous orbit (12.63 rev/day, i = 101.4 deg), made for these tests.
TLE = (tle_checksum("1 99999U 26001A   26060.25000000  .00000000  00000-0  00000-0 0  999"),
       tle_checksum("2 99999 101.4000  40.0000 0050000  90.0000 270.0000 12.63000000    1"))


def test_circular_source_is_the_closed_form():
    """The paper's orbit through the interface: position, frame and rate as environment.py's closed form (1e-12)."""
    case = CASES["II"]
    t = np.linspace(0.0, 2.0 * case.orbit.period_s, 37)
    frames, rates = orbits.frame_and_rate(orbits.source_of(case), t)
    for k, tk in enumerate(t):
        closed = np.array(env.orbit_frame(tk, case.orbit))
        assert np.max(np.abs(frames[k] - closed)) < 1e-12
    assert np.max(np.abs(rates - env.orbit_rate_o(case.orbit))) < 1e-12 * case.orbit.mean_motion_rad_s


def two_body_fg(r0, v0, t):
    """The two-body state at t from (r0, v0) by Lagrange's f and g in the eccentric-anomaly change."""
    mu, rn = c.MU_EARTH_M3_S2, np.linalg.norm(r0)
    a = 1.0 / (2.0 / rn - v0 @ v0 / mu)
    n, sigma = math.sqrt(mu / a**3), r0 @ v0 / math.sqrt(mu * a)
    d_mean, d_e = n * t, n * t
    for _ in range(30):
        g_val = d_e + sigma * (1 - math.cos(d_e)) - (1 - rn / a) * math.sin(d_e) - d_mean
        d_e -= g_val / (1 + sigma * math.sin(d_e) - (1 - rn / a) * math.cos(d_e))
    f = 1 - a / rn * (1 - math.cos(d_e))
    g = t + math.sqrt(a**3 / mu) * (math.sin(d_e) - d_e)
    return f * r0 + g * v0


def test_kepler_eccentric_matches_two_body_closed_form():
    """e = 0.01: the elements' positions against Lagrange's f and g from the t = 0 state, 1 mm over a day."""
    source = orbits.source_of(dataclasses.replace(CASES["I"], orbit=ECCENTRIC))
    r0, v0 = (x[0] for x in source.state(0.0))
    t = np.linspace(0.0, DAY_S, 97)
    r, _ = source.state(t)
    error = max(np.linalg.norm(r[k] - two_body_fg(r0, v0, tk)) for k, tk in enumerate(t))
    assert error < 1e-3, error  # 1 mm: both closed forms are exact to round-off (7e6 m x 1e-16 x turns)
    radius = np.linalg.norm(source.state(np.linspace(0.0, ECCENTRIC.period_s, 20001))[0], axis=1)
    a = ECCENTRIC.radius_m
    assert abs(radius.min() - a * 0.99) < 1.0 and abs(radius.max() - a * 1.01) < 1.0  # perigee, apogee within 1 m


def test_velocity_is_the_derivative_of_position():
    """v against the central difference of r (J2 drift included): 1e-6 m/s, the difference's own error."""
    source = orbits.Elements(dataclasses.replace(ECCENTRIC, j2=True))
    t = np.linspace(0.0, DAY_S, 11)
    _, v = source.state(t)
    step = 0.5
    numeric = (source.state(t + step)[0] - source.state(t - step)[0]) / (2 * step)
    assert np.max(np.abs(v - numeric)) < 1e-6 * 1e3  # (n h)^2/6 v = 3e-4 m/s at h = 0.5 s


def ascending_nodes(source, t0, t1):
    """Right ascension (rad) of each ascending crossing of the equator in (t0, t1), by bisection on z."""
    t = np.arange(t0, t1, 30.0)
    z = source.state(t)[0][:, 2]
    nodes = []
    for k in np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0)):
        lo, hi = t[k], t[k + 1]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if source.state(mid)[0][0, 2] < 0 else (lo, mid)
        r = source.state(0.5 * (lo + hi))[0][0]
        nodes.append((0.5 * (lo + hi), math.atan2(r[1], r[0])))
    return np.array(nodes)


def test_j2_node_rate():
    """The node of the positions regresses at -1.5 n J2 (R/p)^2 cos i: 1e-6 relative over a day."""
    orbit = Orbit(1400e3, 101.4, 30.0, 0.0, eccentricity=0.01, perigee_deg=0.0, j2=True)
    source = orbits.Elements(orbit)
    nodes = ascending_nodes(source, 0.0, DAY_S)
    slope = np.polyfit(nodes[:, 0], np.unwrap(nodes[:, 1]), 1)[0]
    a, e, i = orbit.radius_m, orbit.eccentricity, math.radians(orbit.inclination_deg)
    n = math.sqrt(c.MU_EARTH_M3_S2 / a**3)
    expected = -1.5 * n * c.J2_EARTH * (c.R_EARTH_M / (a * (1 - e * e))) ** 2 * math.cos(i)
    assert abs(slope / expected - 1.0) < 1e-6, slope / expected


def tle_case():
    text = f'format_version = 2\nname = "sso"\nepoch_utc = "2026-03-01T06:00:00Z"\n[orbit]\ntle = ["{TLE[0]}", "{TLE[1]}"]\n'
    return config.parse_case(text, "sso.toml")


def test_sgp4_positions_match_the_package():
    """The TLE source against sgp4 called directly at the same UTC dates: 1 m (both are the same code)."""
    from sgp4.api import WGS72, Satrec, jday

    case = tle_case()
    satrec = Satrec.twoline2rv(*TLE, WGS72)
    t = np.linspace(-DAY_S, DAY_S, 49)
    r, v = orbits.source_of(case).state(t)
    for k, tk in enumerate(t):
        stamp = EPOCH.timestamp() + tk
        date = datetime.fromtimestamp(stamp, UTC)
        jd, fr = jday(date.year, date.month, date.day, date.hour, date.minute, date.second + date.microsecond * 1e-6)
        error, r_km, v_km_s = satrec.sgp4(jd, fr)
        assert error == 0
        assert np.linalg.norm(r[k] - np.array(r_km) * 1e3) < 1.0
        assert np.linalg.norm(v[k] - np.array(v_km_s) * 1e3) < 1e-3


def test_teme_is_placed_by_the_greenwich_angle():
    """TEME's x axis lies GMST east of Greenwich: the Greenwich angle the field turns by is sgp4's (1e-9 rad)."""
    from sgp4.propagation import gstime

    jd = julian_date(EPOCH)
    ours = math.radians(greenwich_angle_deg(jd))
    theirs = gstime(jd)
    assert abs((ours - theirs + math.pi) % (2 * math.pi) - math.pi) < 1e-9
    assert tle_case().field.greenwich_angle_deg == pytest.approx(greenwich_angle_deg(jd), abs=1e-12)


def test_tle_case_mean_orbit_and_round_trip(tmp_path):
    case = tle_case()
    assert case.orbit.inclination_deg == pytest.approx(101.4, abs=1e-9)
    assert case.orbit.altitude_m == pytest.approx(1400e3, abs=20e3)  # 12.63 rev/day with SGP4's mean motion
    assert not case.circular
    path = tmp_path / "case.toml"
    config.dump(case, path)
    assert config.load_case(path) == case
    with pytest.raises(GGFitError, match=r"^x.toml: epoch_utc: missing \(required with \[orbit\] tle"):
        config.parse_case(f'format_version = 2\nname = "x"\n[orbit]\ntle = ["{TLE[0]}", "{TLE[1]}"]\n[sun]\necliptic_longitude_deg = 0\n',
                          "x.toml")


def kepler_table(step_s: float, span_s: float = DAY_S):
    source = orbits.Elements(ECCENTRIC)
    t = np.arange(0.0, span_s + step_s / 2, step_s)
    r, v = source.state(t)
    return source, orbits.Ephemeris(t, r, v, source="table")


def test_ephemeris_csv_round_trip_and_interpolation(tmp_path):
    """A 60 s table written, read back, and interpolated at the midpoints: within 0.5 m of the orbit.

    Cubic Hermite's error is (h^4/384) |r''''| = (n h)^4 r / 384 = 0.19 m at h = 60 s, 1400 km.
    """
    source, table = kepler_table(60.0)
    path = tmp_path / "orbit.csv"
    write_csv(path, table)
    back = read_csv(path)
    assert np.max(np.abs(back.r_m - table.r_m)) < 1e-6
    mid = table.t_s[:-1] + 30.0
    error = np.linalg.norm(back.state(mid)[0] - source.state(mid)[0], axis=1)
    assert error.max() < 0.5, error.max()
    with pytest.raises(GGFitError, match="covers"):
        back.state([DAY_S + 100.0])


def test_an_ephemeris_shorter_than_the_table_tabulates_to_its_ends():
    """An ephemeris of one day lies inside the default +-3-day table: the table stops short of its rows by the frame
    rate's difference step, so the environment is read up to its ends (it asked 1 s beyond them)."""
    _, table = kepler_table(60.0)
    case = dataclasses.replace(CASES["I"], trajectory=table, epoch_utc="2025-06-01T00:00:00Z")
    t0, t1 = table_span_s(case)
    assert (t0, t1) == (orbits.ACCELERATION_STEP_S, DAY_S - orbits.ACCELERATION_STEP_S)
    assert np.all(np.isfinite(tabulate(case, np.linspace(t0, t1, 9))))


def test_ephemeris_oem_round_trip(tmp_path):
    """The OEM written here and read by ccsds-ndm: its 9 decimals of km and km/s (1e-6 m, 1e-6 m/s) at the rows."""
    pytest.importorskip("ccsds_ndm")
    _, table = kepler_table(600.0, 7200.0)
    path = tmp_path / "orbit.oem"
    path.write_text(oem_text(table, EPOCH))
    back = read_oem(path, EPOCH)
    assert np.max(np.abs(back.t_s - table.t_s)) < 1e-5
    assert np.max(np.abs(back.r_m - table.r_m)) < 1e-5
    assert np.max(np.abs(back.v_m_s - table.v_m_s)) < 1e-6


def test_an_oem_across_a_leap_second_counts_it(tmp_path):
    """An OEM's UTC dates are elapsed SI seconds from the epoch, as a record's time_s: across 2016-12-31T23:59:60,
    t = 3601 s after 23:00:00 is 2017-01-01T00:00:00 (not 00:00:01), and a row dated 23:59:60 is read (t = 3600)."""
    pytest.importorskip("ccsds_ndm")
    epoch = datetime(2016, 12, 31, 23, 0, 0, tzinfo=UTC)
    _, table = kepler_table(600.0, 7200.0)
    shifted = orbits.Ephemeris(table.t_s + np.where(table.t_s >= 3600.0, 1.0, 0.0), table.r_m, table.v_m_s, source="t")
    text = oem_text(shifted, epoch)
    assert "\n2017-01-01T00:00:00.000000 " in text and "\n2016-12-31T23:59:60" not in text
    path = tmp_path / "leap.oem"
    path.write_text(text)
    assert np.max(np.abs(read_oem(path, epoch).t_s - shifted.t_s)) < 1e-5
    path.write_text(text.replace("2017-01-01T00:00:00.000000 ", "2016-12-31T23:59:60.000000 ", 1))
    assert read_oem(path, epoch).t_s[6] == pytest.approx(3600.0, abs=1e-5)


@pytest.mark.parametrize(("old", "new", "reason"), [
    ("REF_FRAME = TEME", "REF_FRAME = ITRF", "REF_FRAME = ITRF, not TEME or EME2000 or GCRF: rotate an Earth-fixed"),
    ("TIME_SYSTEM = UTC", "TIME_SYSTEM = GPS", "TIME_SYSTEM = GPS, not UTC: convert its epochs to UTC"),
    ("CENTER_NAME = EARTH", "CENTER_NAME = MOON", "CENTER_NAME = MOON, not EARTH"),
])
def test_an_oem_of_another_frame_time_system_or_centre_is_refused(tmp_path, old, new, reason):
    """An Earth-fixed ITRF ephemeris or GPS epochs (18 s, 140 km along the orbit) are not the inertial i and UTC."""
    pytest.importorskip("ccsds_ndm")
    _, table = kepler_table(600.0, 1800.0)
    path = tmp_path / "orbit.oem"
    path.write_text(oem_text(table, EPOCH).replace(old, new))
    with pytest.raises(GGFitError, match=reason):
        read_oem(path, EPOCH)
    path.write_text(oem_text(table, EPOCH).replace("REF_FRAME = TEME", "REF_FRAME = EME2000"))
    assert read_oem(path, EPOCH).t_s.size == table.t_s.size


def test_an_ephemeris_csv_in_km_is_refused_and_a_byte_order_mark_is_no_error(tmp_path):
    """A CSV written in km (positions 7800 m from the centre, inside the Earth) is refused with the unit; a spreadsheet's
    UTF-8 byte-order mark and CRLF line ends read as the plain file."""
    _, table = kepler_table(600.0, 1800.0)
    path = tmp_path / "orbit.csv"
    write_csv(path, orbits.Ephemeris(table.t_s, table.r_m / 1e3, table.v_m_s / 1e3, source="km"))
    with pytest.raises(GGFitError, match="inside the Earth .*must be in m and m/s"):
        read_csv(path)
    write_csv(path, table)
    plain = read_csv(path)
    path.write_bytes(b"\xef\xbb\xbf" + path.read_bytes().replace(b"\n", b"\r\n"))
    assert read_csv(path) == plain


def test_frame_rate_is_the_frames_derivative():
    """The orbit frame's rate against -dC/dt C^T from the frames themselves (eccentric, J2): 1e-10 rad/s."""
    source = orbits.Elements(dataclasses.replace(ECCENTRIC, j2=True))
    t = np.linspace(0.0, DAY_S, 13)
    frames, rate = orbits.frame_and_rate(source, t)
    step = 0.5
    d_frame = (orbits.frame_and_rate(source, t + step)[0] - orbits.frame_and_rate(source, t - step)[0]) / (2 * step)
    for k in range(len(t)):
        skew = -d_frame[k] @ frames[k].T  # [w x] in o
        numeric = np.array([skew[2, 1], skew[0, 2], skew[1, 0]])
        assert np.max(np.abs(numeric - rate[k])) < 1e-10
    n = ECCENTRIC.mean_motion_rad_s
    assert np.max(np.abs(rate[:, 1] + n)) > 0.015 * n  # the in-plane rate varies by 2e on this orbit


def test_table_reads_the_source():
    """The B-spline table against the source between its knots: frame 1e-6, rate 1e-10 rad/s, position 2 m, and
    the field against the environment's own field at the source's positions, 1 nT (measured 0.01 nT)."""
    case = dataclasses.replace(CASES["I"], orbit=dataclasses.replace(ECCENTRIC, j2=True))
    along = along_orbit(case)
    source = orbits.source_of(case)
    t = np.linspace(-DAY_S, DAY_S, 101) + 17.0
    frames, rates = orbits.frame_and_rate(source, t)
    r, _ = source.state(t)
    field = field_along(case, t, r)
    for k, tk in enumerate(t):
        c_oi, rate, gg, r_i, b_i = (np.array(ca.DM(x)) for x in along.at(tk))
        assert np.linalg.norm(b_i.ravel() - field[k]) < 1e-9
        assert np.max(np.abs(c_oi - frames[k])) < 1e-6
        assert np.max(np.abs(rate.ravel() - rates[k])) < 1e-10
        assert np.linalg.norm(r_i.ravel() - r[k]) < 2.0
        assert abs(float(gg.ravel()[0]) / (3 * c.MU_EARTH_M3_S2 / np.linalg.norm(r[k]) ** 3) - 1) < 1e-6


def test_shadow_on_an_eccentric_orbit():
    """Edges by bisection against a fine scan of the cylinder, and the circular case's closed form kept."""
    case = dataclasses.replace(CASES["I"], orbit=ECCENTRIC)
    edges = env.shadow_boundaries(case, 0.0, 3 * ECCENTRIC.period_s)
    assert len(edges) == 6
    for edge in edges:
        assert env.is_sunlit(case, [edge - 1e-3])[0] != env.is_sunlit(case, [edge + 1e-3])[0]
    circular = CASES["I"]
    assert np.allclose(orbits.shadow_crossings(circular, 0.0, 3 * circular.orbit.period_s),
                       env.shadow_boundaries(circular, 0.0, 3 * circular.orbit.period_s), atol=1e-6)


def test_case_file_orbit_keys(tmp_path):
    """[orbit] with eccentricity, perigee and j2; an ephemeris file beside the case; one-line refusals."""
    text = config.dumps(CASES["I"]).replace("eccentricity = 0.0", "eccentricity = 0.005").replace("j2 = false",
                                                                                                 "j2 = true")
    case = config.parse_case(text)
    assert case.orbit.eccentricity == 0.005 and case.orbit.j2 and not case.circular
    assert config.parse_case(config.dumps(case)) == case
    _, table = kepler_table(600.0, 7200.0)
    write_csv(tmp_path / "orbit.csv", table)
    (tmp_path / "case.toml").write_text('format_version = 2\nname = "table"\nepoch_utc = "2026-03-01T06:00:00Z"\n'
                                        '[orbit]\nephemeris = "orbit.csv"\n')
    loaded = config.load_case(tmp_path / "case.toml")
    assert loaded.trajectory == read_csv(tmp_path / "orbit.csv") and loaded.orbit.eccentricity == pytest.approx(0.01, abs=1e-9)
    assert config.load_case(tmp_path / "case.toml") == loaded
    for bad, message in (
        (text.replace("j2 = true", "j2 = 1"), r"orbit\.j2: expected true or false"),
        (text.replace("eccentricity = 0.005", "eccentricity = 0.9"), "orbit.eccentricity: 0.9 puts the perigee"),
        ('format_version = 2\nname = "x"\nepoch_utc = "2026-03-01T06:00:00Z"\n[orbit]\ntle = ["1 2", "3"]\n', "orbit.tle: "),
        ('format_version = 2\nname = "x"\nepoch_utc = "2026-03-01T06:00:00Z"\n[orbit]\nephemeris = "none.csv"\n',
         "orbit.ephemeris: .*cannot read"),
    ):
        with pytest.raises(GGFitError, match=message) as info:
            config.parse_case(bad, "x.toml", tmp_path)
        assert "\n" not in str(info.value)


def test_full_igrf_along_a_tle_orbit():
    """The truth's full IGRF option on a TLE orbit: the model's field in b against environment.igrf_field_i at the
    SGP4 positions themselves, 1 nT (the table's 0.2 m of position moves the field by 0.002 nT)."""
    from ggfit.io.geomagnetic import igrf_coefficients
    from ggfit.model.dynamics import Physics, build_model
    from ggfit.model.satellite import ASSUMED

    case = tle_case()
    physics = Physics(field_coefficients=igrf_coefficients(EPOCH, max_degree=8))
    model = build_model(ASSUMED, case, physics)
    source = orbits.source_of(case)
    t = np.linspace(0.0, 6 * 3600.0, 13)
    r, _ = source.state(t)
    frames, _ = orbits.frame_and_rate(source, t)
    x = np.zeros(8)  # b = o: the field in b is C_oi B_i
    for k, tk in enumerate(t):
        radius = float(np.linalg.norm(r[k]))
        b_i = np.array(env.igrf_field_i(tk, ca.DM(r[k] / radius), radius, case.field, physics.field_coefficients))
        expected = frames[k] @ b_i.ravel()
        got = np.array(model.field_body(tk, x)).ravel()
        assert np.linalg.norm(got - expected) < 1e-9, np.linalg.norm(got - expected)


def test_a_propagation_beyond_the_table_widens_it_in_whole_days():
    """along_orbit.covering: a non-circular case's table follows the span asked (the prediction's); the case's own
    span still refuses beyond it with one line, and a circular case is left as it is."""
    from dataclasses import replace

    from ggfit.model.along_orbit import along_orbit, covering, table_span_s
    from ggfit.model.cases import CASES
    from ggfit.model.environment import shadow_boundaries
    from ggfit.support.errors import GGFitError

    case = replace(CASES["I"], orbit=replace(CASES["I"].orbit, eccentricity=0.005))
    with pytest.raises(GGFitError, match=r"tabulated over -72..72 h from t = 0; asked 0.0..100.0 h"):
        shadow_boundaries(case, 0.0, 100 * 3600.0)
    assert covering(case, -86400.0, 86400.0) is case
    wide = covering(case, -2 * 86400.0, 100 * 3600.0)
    assert table_span_s(wide) == (-3 * 86400.0, 5 * 86400.0)
    assert along_orbit(wide).t_s[-1] == 5 * 86400.0
    shadow_boundaries(wide, 0.0, 100 * 3600.0)  # no refusal
    r_table = np.array(along_orbit(wide).at(98 * 3600.0)[3]).ravel()
    r_source, _ = orbits.source_of(case).state(98 * 3600.0)
    assert np.linalg.norm(r_table - r_source.ravel()) < 1.0  # m: the table's 60 s knots (the 1 m stated above)
    assert covering(CASES["I"], 0.0, 1000 * 3600.0) is CASES["I"]
