"""ggfit horizon: the sun moving under a fit's prediction for days, per day the error and the band, the horizon."""

import json
import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ggfit.experiment.bands import steady_bands
from ggfit.experiment.horizon import (
    MEAN_SUN_RATE_DEG_PER_DAY,
    gamma_deg,
    horizon,
    horizon_times,
    moving_case,
    node_rate_deg_per_day,
    propagated_truth,
)
from ggfit.experiment.predict import FittedSatellite
from ggfit.experiment.twin import twin_fit
from ggfit.io import config
from ggfit.model import environment as env
from ggfit.model.cases import CASES, Case, Orbit, Sun, orbit_normal_i, sun_direction_i
from ggfit.model.constants import J2_EARTH, MU_EARTH_M3_S2, OBLIQUITY_DEG, R_EARTH_M
from ggfit.model.orbit import Elements
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.simulate import simulate
from ggfit.support.errors import GGFitError


@pytest.fixture(scope="module")
def fitted():
    """Case I, nine unknowns, 100 sun readings, seed 1 (noise covariance only: quick)."""
    return FittedSatellite.from_result(twin_fit(CASES["I"], seed=1).result)


def test_the_sun_moves_and_gamma_follows_it_in_closed_form():
    """Case I (node 0, polar, sun at longitude 0): the orbit normal is -y, so cos gamma = -sin(lambda) cos(eps)."""
    case = moving_case(CASES["I"])
    assert case.sun.longitude_rate_deg_per_day == pytest.approx(0.98565, abs=1e-5)
    t = np.array([0.0, 30.0, 91.3]) * 86400.0
    lam = np.radians(MEAN_SUN_RATE_DEG_PER_DAY * t / 86400.0)
    expected = np.degrees(np.arccos(-np.sin(lam) * math.cos(math.radians(OBLIQUITY_DEG))))
    np.testing.assert_allclose(gamma_deg(case, t), expected, atol=1e-9)


def closed_form_node_rate_deg_per_day(inclination_deg: float, altitude_m: float = 1400e3) -> float:
    """-1.5 n J2 (R/a)^2 cos i, written out here from the constants (Vallado eq. 9-41 at e = 0)."""
    a = R_EARTH_M + altitude_m
    n = math.sqrt(MU_EARTH_M3_S2 / a**3)
    return math.degrees(-1.5 * n * J2_EARTH * (R_EARTH_M / a) ** 2 * math.cos(math.radians(inclination_deg))) * 86400


def sun_synchronous_inclination_deg(altitude_m: float = 1400e3) -> float:
    return math.degrees(math.acos(MEAN_SUN_RATE_DEG_PER_DAY / closed_form_node_rate_deg_per_day(0.0, altitude_m)))


def test_the_node_regresses_by_j2_at_the_closed_form_rate():
    """The rate the horizon gives the orbit: the closed form to 1e-6 relative (60 deg: -2.49 deg/day; 101.4 deg:
    +0.983, near the mean sun's 0.9856), a j2 orbit's own drift the same; the polar orbit's plane stays exactly."""
    assert moving_case(CASES["I"]).orbit.node_rate_deg_per_day == 0.0
    for inc in (60.0, 101.4, 140.0):
        case = replace(CASES["I"], orbit=Orbit(1400e3, inc, 0.0, 0.0))
        rate = moving_case(case).orbit.node_rate_deg_per_day
        assert rate == pytest.approx(closed_form_node_rate_deg_per_day(inc), rel=1e-6)
        j2 = moving_case(replace(case, orbit=replace(case.orbit, j2=True))).orbit
        assert not j2.j2 and j2.node_rate_deg_per_day == pytest.approx(rate, rel=1e-12)
        elements_rate = math.degrees(Elements(replace(case.orbit, j2=True)).rates_rad_s[0]) * 86400.0
        assert rate == pytest.approx(elements_rate, rel=1e-6)
    assert node_rate_deg_per_day(Orbit(1400e3, 60.0, 0.0, 0.0)) == pytest.approx(-2.49, abs=0.01)
    assert 101.3 < sun_synchronous_inclination_deg() < 101.5
    with pytest.raises(GGFitError, match="circular orbits"):
        moving_case(replace(CASES["I"], orbit=Orbit(1400e3, 60.0, 0.0, 0.0, eccentricity=0.01)))
    with pytest.raises(GGFitError, match="carries its own drift"):
        Orbit(1400e3, 60.0, 0.0, 0.0, j2=True, node_rate_deg_per_day=-2.49)


def test_the_orbit_frame_turns_with_the_node_at_its_own_rate():
    """The frame the dynamics use (environment.orbit_frame) on a regressing node: its angular velocity
    (orbit_rate_at, with the out-of-plane parts dOmega sin i cos u and -dOmega sin i sin u) is the derivative of the
    frame itself (central difference, 1e-9 rad/s of 9.2e-4), and its o2 is minus the normal that gamma_deg uses."""
    orbit = moving_case(replace(CASES["I"], orbit=Orbit(1400e3, 60.0, 20.0, 10.0))).orbit
    t = ca.SX.sym("t")
    frame = ca.Function("frame", [t], [env.orbit_frame(t, orbit)])
    rate = ca.Function("rate", [t], [env.orbit_rate_at(t, orbit)])
    for when in (0.0, 1234.5, 40 * 86400.0):
        c_oi = np.array(frame(when))
        skew = -(np.array(frame(when + 0.5)) - np.array(frame(when - 0.5))) @ c_oi.T
        np.testing.assert_allclose([skew[2, 1], skew[0, 2], skew[1, 0]], np.array(rate(when)).ravel(), atol=1e-9)
        np.testing.assert_allclose(c_oi[1], -orbit_normal_i(orbit, when), atol=1e-12)
    assert abs(float(rate(0.0)[0])) > 1e-7  # the plane's turn, 2e-4 of n, is there


def test_a_sun_synchronous_orbit_keeps_gamma_while_a_polar_one_follows_the_sun():
    """Over 90 days from the sunline in the plane (gamma 90): on the equator's mean sun (obliquity 0) the
    sun-synchronous orbit holds gamma to 1e-6 deg; on the ecliptic at 101.4 deg gamma moves only with the sun's
    declination (within 5 deg, 90 -> 94.6 measured), while the polar orbit's moves 66 deg (90 -> 156.5)."""
    days = np.linspace(0.0, 90.0, 91) * 86400.0
    sso = replace(CASES["I"], orbit=Orbit(1400e3, sun_synchronous_inclination_deg(), 0.0, 0.0), sun=Sun(0.0, 0.0))
    assert np.ptp(gamma_deg(moving_case(sso), days)) < 1e-6
    ecliptic = moving_case(replace(CASES["I"], orbit=Orbit(1400e3, 101.4, 0.0, 0.0)))
    assert np.max(np.abs(gamma_deg(ecliptic, days) - 90.0)) < 5.0
    assert gamma_deg(moving_case(CASES["I"]), days)[-1] - 90.0 > 60.0


def test_the_sweep_is_the_steady_prediction_carried_day_by_day(fitted):
    """Day 0 of the sweep equals one steady prediction with bands over the same times (the same RK4 schedule from the
    same start, to 1e-9 deg), and later days go on from it; the first passing time is a sample time."""
    h = horizon(fitted, CASES["I"], days=2.0, points_per_orbit=10, bands="noise", truth_satellite=ACTUAL)
    case = moving_case(CASES["I"])
    t = horizon_times(case, 2.0, 10)
    first = t[t < 86400.0]
    one = steady_bands(case, fitted, first, "noise")
    band = 2.0 * np.hypot(one.sigma_deg[:, 0], one.sigma_deg[:, 1])
    assert h.max_pointing_2sigma_deg[0] == pytest.approx(np.max(band), abs=1e-9)
    assert h.day_count == 2 and h.samples == len(t)
    assert np.all(h.max_pointing_deg > 0) and np.all(h.inside_2sigma <= 1.0)
    for value in (h.horizon_days, h.band_horizon_days):
        assert value is None or np.min(np.abs(t / 86400.0 - value)) < 1e-12
    if h.horizon_days is not None:
        assert h.max_pointing_deg[int(h.horizon_days)] > h.threshold_deg


def test_a_higher_threshold_holds_at_least_as_long(fitted):
    h = horizon(fitted, CASES["I"], days=1.0, points_per_orbit=10, bands="noise", truth_satellite=ACTUAL)
    last = -1.0
    for k in sorted(h.by_threshold):
        err = h.by_threshold[k][0]
        held = math.inf if err is None else err
        assert held >= last
        last = held


def test_horizon_command_writes_json_csv_and_figure(tmp_path, capsys):
    from ggfit.cli import main

    fit = tmp_path / "fit.json"
    assert main(["fit", "--case", "I", "--no-consider", "--json", str(fit)]) == 0  # the sweep starts in its case
    out = [str(tmp_path / n) for n in ("h.json", "h.csv", "h.png")]
    code = main(["horizon", "--fit", str(fit), "--days", "1", "--points-per-orbit", "8", "--bands", "noise",
                 "--json", out[0], "--csv", out[1], "--plot", out[2]])
    assert code == 0
    data = json.loads((tmp_path / "h.json").read_text())
    assert data["bands"] == "noise" and data["truth"] == "actual" and data["threshold_km"] == pytest.approx(2.44, abs=0.01)
    lines = (tmp_path / "h.csv").read_text().splitlines()
    assert lines[0].startswith("day,gamma_deg,max_pointing_deg") and len(lines) == 2
    assert (tmp_path / "h.png").read_bytes()[:4] == b"\x89PNG"
    capsys.readouterr()
    assert main(["horizon", "--fit", str(fit), "--days", "1000"]) == 2
    assert main(["horizon", "--fit", str(fit), "--no-bands", "--no-truth"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and all(line.startswith("ggfit: error:") for line in err)


@pytest.mark.slow
def test_horizon_command_on_a_non_polar_orbit(tmp_path):
    """The 101.4-deg orbit end to end (a case file, which a fit names but does not hold, given again): the sweep
    regresses the node at the closed-form rate and writes JSON and CSV. 1.5 s warm, 8.5-10 s on a cold cache (it
    compiles the orbit's models)."""
    from ggfit.cli import main

    fit, case = tmp_path / "fit.json", tmp_path / "sso.toml"
    case.write_text(config.dumps(Case("I-SSO", Orbit(1400e3, 101.4, 0.0, 0.0), Sun(0.0))))
    assert main(["fit", "--case", str(case), "--no-consider", "--count", "40", "--json", str(fit)]) == 0
    out = [str(tmp_path / n) for n in ("h.json", "h.csv")]
    assert main(["horizon", "--fit", str(fit), "--case", str(case), "--days", "1", "--points-per-orbit", "8",
                 "--bands", "noise", "--json", out[0], "--csv", out[1]]) == 0
    data = json.loads((tmp_path / "h.json").read_text())
    assert data["node_rate_deg_per_day"] == pytest.approx(closed_form_node_rate_deg_per_day(101.4), rel=1e-6)
    assert data["inclination_deg"] == 101.4 and data["truth"] == "actual"
    assert 0.0 < data["per_day"]["max_pointing_deg"][0] < 1.0 and data["per_day"]["gamma_deg"][0] == pytest.approx(90.0)
    assert len((tmp_path / "h.csv").read_text().splitlines()) == 2


@pytest.mark.parametrize("orbit", [CASES["I"].orbit, Orbit(1400e3, 60.0, 0.0, 0.0)], ids=["polar", "node-regressing"])
def test_the_sweeps_truth_is_the_cvodes_truth_to_a_few_micro_degrees(orbit):
    """The truth by 60-s RK4 from simulate's own start, against simulate (CVODES) over a day with the sun moving (and
    the node of a 60-deg orbit regressing -2.49 deg/day): within 1e-4 deg (measured 4e-6 deg over 10 days polar,
    3.5e-6 over the day at 60 deg), far below the 0.1 deg the horizon is judged at."""
    case = moving_case(replace(CASES["I"], orbit=orbit))
    t = np.linspace(0.0, 86400.0, 97)
    ours = propagated_truth(ACTUAL, case, t)
    np.testing.assert_allclose(np.degrees(ours[:, 0:3]), np.degrees(simulate(ACTUAL, case, t).x[:, 0:3]), rtol=0,
                               atol=1e-4)


def test_the_shadow_edges_follow_the_turning_plane():
    """On a 60-deg orbit 30 days on (the node 75 deg from where it was), each shadow edge is where the position the
    dynamics use (environment.orbit_position_velocity_unit, the node at t) crosses the Earth's shadow cylinder
    (checked 1 ms either side), and is_sunlit agrees; 2 edges an orbit."""
    case = moving_case(replace(CASES["II"], orbit=Orbit(1400e3, 60.0, 60.0, 0.0)))
    t = ca.SX.sym("t")
    position = ca.Function("r", [t], [case.orbit.radius_m * env.orbit_position_velocity_unit(t, case.orbit)[0]])
    start = 30 * 86400.0
    edges = env.shadow_boundaries(case, start, start + 2 * case.orbit.period_s)
    assert len(edges) == 4
    for edge in edges:
        lit = []
        for when in (edge - 1e-3, edge + 1e-3):
            r, s = np.array(position(when)).ravel(), sun_direction_i(case.sun, when)
            lit.append(bool(r @ s > 0 or np.linalg.norm(r - (r @ s) * s) > R_EARTH_M))
        assert lit[0] != lit[1]
        assert list(env.is_sunlit(case, np.array([edge - 1e-3, edge + 1e-3]))) == lit
