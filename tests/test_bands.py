"""Prediction bands from the variational equations against the finite differences they replace, and the pointing
error as a distance on the ground."""

import math

import numpy as np
import pytest

from ggfit.estimation.fit import FitOptions
from ggfit.experiment.bands import fitting_model_of, steady_bands
from ggfit.experiment.predict import FittedSatellite, attitude_sigma, propagate_fitted, steady_attitude
from ggfit.experiment.twin import twin_fit
from ggfit.model.cases import ALTITUDE_M, CASES
from ggfit.model.constants import R_EARTH_M
from ggfit.model.ground import ground_distance_km
from ggfit.simulation.variational import steady_sensitivity
from ggfit.support.errors import GGFitError

CASE_II = CASES["II"]


@pytest.fixture(scope="module")
def fitted():
    """Case I (nine unknowns, 100 sun readings, seed 1) with its consider analysis: the fit of figure 7's I -> II."""
    return FittedSatellite.from_result(twin_fit(CASES["I"], options=FitOptions(consider=True), seed=1).result)


@pytest.fixture(scope="module")
def times():
    return np.linspace(0.0, 6 * 3600.0, 61)


@pytest.mark.parametrize("bands", ["noise", "consider"])
def test_variational_bands_match_the_finite_differences(fitted, times, bands):
    """Within 2% at every time and angle (measured over 24 h: 1.3% at most, median 0.4%; the differences carry the
    curvature of a step of one nominal scale, the variational equations none)."""
    old = attitude_sigma(CASE_II, fitted, times, bands=bands, method="differences")
    new = attitude_sigma(CASE_II, fitted, times, bands=bands)
    assert np.all(old > 0)
    assert np.max(np.abs(new / old - 1.0)) < 0.02


def test_the_sweep_carries_the_steady_state_and_its_exact_derivative(fitted, times):
    """The sweep's states are the steady prediction's (to 1e-12 rad: the same RK4 schedule), and its derivative
    with respect to m_1 is the central difference of two steady predictions (a step of 1e-8 Wb m: the attitude is
    linear in m to 1e-6 of the band there) to 1e-4 relative."""
    model = fitting_model_of(CASE_II, len(fitted.params))
    x, d = steady_sensitivity(model, fitted.params, times, 25)
    np.testing.assert_allclose(x, steady_attitude(CASE_II, fitted.params, times), rtol=0, atol=1e-12)
    step = np.zeros(len(fitted.params))
    step[6] = 1e-8
    diff = (steady_attitude(CASE_II, fitted.params + step, times) - steady_attitude(CASE_II, fitted.params - step,
                                                                                  times)) / 2e-8
    scale = np.max(np.abs(diff[:, 0:3]))
    assert np.max(np.abs(d[:, 0:3, 6] - diff[:, 0:3])) < 1e-4 * scale


def test_bands_of_a_fit_without_covariance_are_nan_and_an_unknown_method_is_refused(fitted, times):
    blind = FittedSatellite(fitted.params, fitted.selection, np.full_like(fitted.covariance, math.nan))
    assert np.all(np.isnan(steady_bands(CASE_II, blind, times).sigma_deg))
    with pytest.raises(GGFitError, match="method"):
        attitude_sigma(CASE_II, fitted, times, method="guess")


def test_ground_distance_closed_forms():
    """Small angles: h theta (0.1 deg from 1400 km is 2.44 km; the paper's 3 km is 0.123 deg). The tangent ray
    (sin theta = R / r) meets the ground at the central angle pi/2 - theta. Any angle: the ray's intersection
    with the sphere found by the quadratic."""
    h = ALTITUDE_M
    assert ground_distance_km(0.1, h) == pytest.approx(h * math.radians(0.1) / 1000, rel=2e-3)
    assert ground_distance_km(0.0, h) == 0.0
    r = R_EARTH_M + h
    tangent = math.degrees(math.asin(R_EARTH_M / r))
    assert ground_distance_km(tangent, h) == pytest.approx(R_EARTH_M * (math.pi / 2 - math.radians(tangent)) / 1e3)
    assert math.isinf(ground_distance_km(tangent + 1.0, h))
    for theta_deg in (0.05, 1.0, 10.0, 40.0):
        th = math.radians(theta_deg)
        # satellite at (0, r), ray direction (sin th, -cos th): |s + t u| = R, nearest root
        b = -r * math.cos(th)
        t = -b - math.sqrt(b * b - (r * r - R_EARTH_M**2))
        point = np.array([t * math.sin(th), r - t * math.cos(th)])
        central = math.atan2(point[0], point[1])
        assert ground_distance_km(theta_deg, h) == pytest.approx(R_EARTH_M * central / 1e3, rel=1e-9)


def test_every_prediction_reports_the_pointing_on_the_ground(fitted):
    t = np.linspace(0.0, 3600.0, 21)
    s = propagate_fitted(fitted, CASE_II, t, bands="noise").summary()
    assert s["altitude_km"] == pytest.approx(1400.0)
    assert s["max_pointing_km"] == pytest.approx(ground_distance_km(s["max_pointing_deg"], ALTITUDE_M))
    assert s["max_pointing_km"] > 0 and s["max_pointing_sigma_km"] > 0
