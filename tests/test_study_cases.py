"""The cases I-IV overview with the paper's 100 observations and 3-hour predictions, TN D-5592 cases table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggfit.model import constants as c
from ggfit.model.cases import CASES
from ggfit.simulation.observe import schedule
from ggfit.studies import load_study
from ggfit.studies._common import FULL_COUNT

co = load_study('cases_overview')

# The paper's 100 observations, not the studies' reduced 40: with issue 9's reading case II (gamma = 30,
# alpha_3 Cramer-Rao sd 2 deg at 100 observations) with nine unknowns and 40 observations does not
# converge in 100 IPOPT iterations, as 30 did not before; at 100 all four converge (4-6 iterations).
COUNT = FULL_COUNT


@pytest.fixture(scope="module")
def runs():
    return {name: co.run_case(CASES[name], COUNT) for name in co.ORDER}


@pytest.fixture(scope="module")
def preds(runs):
    return {(a, b): p for a, b, p in co.chain(runs, co.REDUCED_HOURS)}


@pytest.mark.slow
def test_every_case_is_observable_and_converges(runs):
    # None of the four geometries has the sunline along the orbit normal (gamma = 0, where the gamma
    # sweep finds rank 7), so the nine are observable in each and the steady fit must converge.
    for name, r in runs.items():
        assert r.observability.rank == 9, name
        assert r.result is not None and r.result.converged, (name, r.refusal)
        assert np.all(np.isfinite(r.result.stderr)), name


@pytest.mark.slow
def test_shadow_counts_match_the_cylinder_geometry(runs):
    # Case I (Omega = lambda = 0, polar): the sun is along +x and the satellite at r (cos u, 0, sin u),
    # u = 0.3 rad per observation; the cylinder hides it where cos u < 0 and r |sin u| < R_E.
    case = CASES["I"]
    u = case.orbit.mean_motion_rad_s * schedule(case, COUNT)
    hidden = (np.cos(u) < 0) & (case.orbit.radius_m * np.abs(np.sin(u)) < c.R_EARTH_M)
    assert runs["I"].in_shadow == int(hidden.sum()) > 0
    # Case II: every position is at least 90 - 30 = 60 deg from the sunline, r sin 60 deg = 6736 km > R_E:
    # never in shadow, so a sun reading at every observation.
    assert case.orbit.radius_m * math.sin(math.radians(60.0)) > c.R_EARTH_M
    assert runs["II"].in_shadow == 0 and runs["II"].sun_readings == COUNT
    # Five heads with a 64 deg half-cone (three 120 deg apart in b1-b3, two along +-b2) leave no gap: the
    # farthest direction is 63.4 deg from a head. So every sunlit observation gives a sun reading.
    for name, r in runs.items():
        assert r.not_in_view == 0, name


@pytest.mark.slow
def test_case_two_is_the_poorly_conditioned_one(runs):
    # Paper: poorly conditioned "even when the orbit normal was as far as 30 deg from the sunline",
    # alpha_3 in particular. Case II (gamma = 30) is the nearest of the four to the gamma = 0
    # degeneracy: its condition is the largest and its Cramer-Rao sd of alpha_3 at least 3 times any other's.
    cond = {n: r.observability.condition for n, r in runs.items()}
    assert max(cond, key=cond.get) == "II"
    a3 = {n: r.observability.cr_std[2] for n, r in runs.items()}
    assert all(a3["II"] > 3.0 * a3[n] for n in a3 if n != "II")


@pytest.mark.slow
def test_attitude_error_beats_a_single_reading(runs):
    # A fit of nine unknowns to 140 or more scalar sun readings, even with Table 1 actual differing from
    # assumed, must follow the motion better than one reading does: RMS error of roll, pitch and yaw
    # below the median standard deviation of one sun reading (about 0.23 deg: 0.5 deg quantum, 0.1 deg
    # edge noise). The reduced chi-square near or below 1 says the residuals are of the readings' size.
    for name, r in runs.items():
        rms = r.result.attitude_error_deg["rms"]
        assert all(rms[a] < r.reading_sd_deg for a in co.ANGLES), (name, rms, r.reading_sd_deg)
        assert 0.2 < r.result.reduced_chi2 < 1.5, name


@pytest.mark.slow
def test_fitted_dipole_keeps_the_signs_of_table_1(runs):
    # The residual dipole is the one unknown that is also a physical deviation (Table 1 actual
    # -1.31, +0.66, -2.27 e-6 Wb m); the estimate absorbs model error but its torque dominates, so each
    # component keeps its sign in every case.
    for name, r in runs.items():
        assert np.all(np.sign(r.result.params[6:9]) == np.sign(co.TRUE_DIPOLE_WB_M)), (name, r.result.params[6:9])


@pytest.mark.slow
def test_prediction_degrades_with_the_change_of_geometry(preds):
    # Paper: the compensating estimate "would be expected to be altered as the relationship of the
    # orbit to the sun changes". From gamma = 90 into gamma = 30 (I -> II) the geometry changes most;
    # between the two gamma ~ 60 cases (III -> IV) least, so its pointing error is the smaller.
    assert set(preds) == {("I", "II"), ("II", "III"), ("III", "IV"), ("IV", "I")}
    pointing = {k: p.summary()["max_pointing_deg"] for k, p in preds.items()}
    assert pointing[("III", "IV")] < pointing[("I", "II")]
    assert all(np.all(np.isfinite(p.error_deg)) for p in preds.values())
