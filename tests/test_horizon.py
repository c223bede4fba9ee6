"""ggfit horizon: the sun moving under a fit's prediction for days, per day the error and the band, the horizon."""

import json
import math
from dataclasses import replace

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
from ggfit.model.cases import CASES, Orbit
from ggfit.model.constants import OBLIQUITY_DEG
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


def test_polar_orbits_keep_their_node_and_others_are_refused_for_now():
    assert node_rate_deg_per_day(CASES["I"].orbit) == pytest.approx(0.0, abs=1e-12)
    inclined = replace(CASES["I"], orbit=Orbit(1400e3, 60.0, 0.0, 0.0))
    # -1.5 n J2 (R/a)^2 cos i at 1400 km: -2.49 deg/day at 60 deg; the sun-synchronous inclination there is
    # 101.4 deg (+0.986 deg/day, the mean sun's rate)
    assert node_rate_deg_per_day(inclined.orbit) == pytest.approx(-2.49, abs=0.01)
    assert node_rate_deg_per_day(Orbit(1400e3, 101.4, 0.0, 0.0)) == pytest.approx(MEAN_SUN_RATE_DEG_PER_DAY, abs=0.01)
    with pytest.raises(GGFitError, match="regresses its node"):
        moving_case(inclined)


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


def test_the_sweeps_truth_is_the_cvodes_truth_to_a_few_micro_degrees():
    """The truth by 60-s RK4 from simulate's own start, against simulate (CVODES) over a day with the sun moving:
    within 1e-4 deg (measured 4e-6 deg over 10 days), far below the 0.1 deg the horizon is judged at."""
    case = moving_case(CASES["I"])
    t = np.linspace(0.0, 86400.0, 97)
    ours = propagated_truth(ACTUAL, case, t)
    np.testing.assert_allclose(np.degrees(ours[:, 0:3]), np.degrees(simulate(ACTUAL, case, t).x[:, 0:3]), rtol=0,
                               atol=1e-4)
