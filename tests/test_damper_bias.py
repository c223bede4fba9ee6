"""The damper spring bias theta_ds as an optional tenth unknown (TN D-5592, "Observability").

Table 1's actual satellite has a 0.5 deg spring bias, the assumed one none. The paper: when the
damper angle is measured, "the bias must be included in the list of unknowns to be determined".
The tenth unknown is opt-in: the nine stay the default everywhere.
"""

import json
import math
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest

from ggfit import cli
from ggfit.estimation.fit import ALL_TEN, FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.shooting import MultipleShooting
from ggfit.experiment.observability import observability_report
from ggfit.experiment.predict import FittedSatellite
from ggfit.experiment.twin import attitude_error
from ggfit.model import cases
from ggfit.model import environment as env
from ggfit.model.dynamics import N_UNKNOWNS, THETA_DS, UNDISTURBED, build_model
from ggfit.model.equilibrium import damper_rest_angle, equilibrium_state
from ggfit.model.modes import rest_state
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.model.unknowns import SCALES, parse_prior, parse_unknowns
from ggfit.simulation.observe import simulate_record
from ggfit.simulation.simulate import simulate
from ggfit.support.errors import GGFitError

ALL_UNKNOWN_SCALES = SCALES[: THETA_DS + 1]  # the nine and theta_ds
CASE = cases.CASES["I"]
BIAS = math.radians(ACTUAL.damper.bias_deg)  # Table 1, actual: 0.5 deg
# The twins' unknowns of tests/test_fit.py plus the Table 1 bias.
P_TRUE = np.array(
    [np.radians(0.05), np.radians(0.2), np.radians(0.3), 0.1, -0.05, 0.08, -1.3e-6, 0.7e-6, -2.3e-6, BIAS]
)
FAST = MultipleShooting(settle_orbits=12.0)
SUN_DAMPER = ("sun", "damper")


@pytest.fixture(scope="module")
def model10():
    return fitting_model(CASE, damper_bias=True)


def _rod_acceleration(model, x, p) -> float:
    return float(model.f(0.0, x, p)[7])


def test_parse_and_default_selection():
    assert parse_unknowns("alpha,d,m,theta_ds") == ALL_TEN == tuple(range(10))
    assert parse_unknowns("theta_ds") == (THETA_DS,)
    assert FitOptions().unknowns == tuple(range(N_UNKNOWNS))  # the default stays the nine
    prior = parse_prior("theta_ds=0.5:0.2")  # in deg
    assert prior.index == (THETA_DS,) and prior.mean[0] == pytest.approx(BIAS, rel=1e-15)
    assert fitting_model(CASE).n_unknowns == 9 and fitting_model(CASE, unknowns=ALL_TEN).n_unknowns == 10


def test_theta_ds_adds_to_the_spring_bias_exactly():
    # The assumed satellite given Table 1's 0.5 deg bias in its data and the assumed satellite with
    # theta_ds = 0.5 deg are the same dynamics; and theta_ds = 0 is the nine-unknown model.
    biased = build_model(replace(ASSUMED, damper=replace(ASSUMED.damper, bias_deg=ACTUAL.damper.bias_deg)), CASE)
    nine = build_model(ASSUMED, CASE)
    ten = build_model(ASSUMED, CASE, damper_bias_unknown=True)
    rng = np.random.default_rng(5)
    for _ in range(5):
        t = rng.uniform(0.0, 2 * CASE.orbit.period_s)
        x = np.r_[
            np.radians(rng.normal(0, 2, 3)),
            1e-3 * rng.normal(size=3),
            np.radians(rng.normal(0, 5)),
            1e-4 * rng.normal(),
        ]
        p9 = P_TRUE[:9]
        np.testing.assert_allclose(
            np.array(ten.f(t, x, np.r_[p9, BIAS])), np.array(biased.f(t, x, p9)), rtol=1e-12, atol=1e-22
        )
        np.testing.assert_array_equal(np.array(ten.f(t, x, np.r_[p9, 0.0])), np.array(nine.f(t, x, p9)))


@pytest.mark.parametrize("theta_deg", [-2.0, 0.0, 0.5, 3.0])
def test_symbolic_damper_rest_angle_is_exact(model10, theta_deg):
    # At the rest angle the rod's acceleration vanishes to rounding (its size: k * theta / I_rod is
    # ~1e-7 rad/s^2 for 1 deg), and d(delta)/d(theta_ds) is the implicit-function derivative.
    theta = math.radians(theta_deg)
    undisturbed = build_model(ASSUMED, CASE, UNDISTURBED, damper_bias_unknown=True)
    rate = env.orbit_rate_o(CASE.orbit)
    delta = damper_rest_angle(model10, theta)
    p = np.r_[np.zeros(9), theta]
    assert abs(_rod_acceleration(undisturbed, np.r_[0, 0, 0, rate, delta, 0], p)) < 1e-20
    th, d = ca.SX.sym("th"), ca.SX.sym("d")
    expr = damper_rest_angle(model10, th)
    slope = float(ca.Function("s", [th], [ca.jacobian(expr, th)])(theta))
    acc = undisturbed.f(0.0, ca.vertcat(0, 0, 0, rate, d, 0), ca.vertcat(ca.DM.zeros(9), th))[7]
    partials = ca.Function("j", [d, th], [ca.jacobian(acc, d), ca.jacobian(acc, th)])(delta, theta)
    assert slope == pytest.approx(-float(partials[1]) / float(partials[0]), rel=1e-10)
    # The same balance as the nine-unknown model's numeric rest angle of a satellite with that bias.
    biased = build_model(replace(ASSUMED, damper=replace(ASSUMED.damper, bias_deg=theta_deg)), CASE)
    assert delta == pytest.approx(damper_rest_angle(biased), rel=1e-12, abs=1e-18)
    assert equilibrium_state(model10, (0.0, 0.0, 0.0), theta)[6] == pytest.approx(delta, rel=1e-15, abs=1e-18)


def test_noise_free_twin_recovers_the_damper_bias(model10):
    """Ten unknowns, sun and damper readings, guess 3-5 nominal scales off: the truth to near machine precision."""
    record, _ = simulate_record(ACTUAL, CASE, SUN_DAMPER, seed=3, count=60)
    fitter = Fitter(
        model10,
        readings_from_record(record, SUN_DAMPER),
        FitOptions(unknowns=ALL_TEN, method=replace(FAST, tol=1e-12)),
    )
    values = fitter.records[0].predicted(P_TRUE)
    guess = P_TRUE + np.array([3, -4, 5, 3, -3, 4, 3, -3, 5, -4]) * ALL_UNKNOWN_SCALES
    result = fitter.run(values=values, guess=guess)
    assert result.converged
    # 1e-6 of a nominal scale: 1e-7 deg of theta_ds.
    np.testing.assert_allclose((result.params - P_TRUE) / ALL_UNKNOWN_SCALES, 0.0, atol=1e-6)


@pytest.fixture(scope="module")
def case_one_fits():
    """Case I, Table 1 actual, 100 observations of sun and damper: the nine and the ten."""
    record, _ = simulate_record(ACTUAL, CASE, SUN_DAMPER, seed=1)
    readings = readings_from_record(record, SUN_DAMPER)
    out = {}
    for label, unknowns in (("nine", tuple(range(9))), ("ten", ALL_TEN)):
        result = Fitter(fitting_model(CASE, unknowns=unknowns), readings, FitOptions(unknowns=unknowns)).run()
        truth = simulate(ACTUAL, CASE, result.t_s[result.data_start:]).x
        out[label] = result.with_attitude_errors([attitude_error(result, truth)])
    return out


def _equivalent_bias_rad() -> float:
    """The bias that rests the assumed damper at the actual satellite's undisturbed rest angle (secant steps).

    The damper indicator sees the rest angle, not the spring zero: Table 1's actual products and boom
    angles rest the actual damper at 1.18 deg, where the assumed satellite's rests with a 0.44 deg bias.
    """
    target = rest_state(build_model(ACTUAL, CASE, UNDISTURBED))[6]

    def rest(bias_rad):
        satellite = replace(ASSUMED, damper=replace(ASSUMED.damper, bias_deg=math.degrees(bias_rad)))
        return damper_rest_angle(build_model(satellite, CASE)) - target

    a, b = 0.0, BIAS
    for _ in range(8):
        fa, fb = rest(a), rest(b)
        if fb == fa:
            break
        a, b = b, b - fb * (b - a) / (fb - fa)
    return b


def test_case_one_sun_damper_fit_estimates_the_bias(case_one_fits):
    ten, nine = case_one_fits["ten"], case_one_fits["nine"]
    assert ten.converged
    # The nine cannot hold the spring's bias: they run to a d_1 no satellite could have, and the fit says so.
    assert nine.solved and nine.undetermined and "d_1" in nine.status
    est, se = ten.params[THETA_DS], ten.stderr[THETA_DS]
    equivalent = _equivalent_bias_rad()
    assert math.degrees(equivalent) == pytest.approx(0.44, abs=0.01)
    assert abs(est - equivalent) < 3 * se, (math.degrees(est), math.degrees(se), math.degrees(equivalent))
    assert math.degrees(se) < 0.1  # the damper indicator determines it (measured 0.026 deg)
    # With the bias estimated the attitude comes back to the sun-alone level (measured max 0.13 roll,
    # 0.12 pitch there; nine unknowns with the damper: 0.73, 0.48).
    e10, e9 = ten.attitude_error_deg, nine.attitude_error_deg
    assert max(e10["max"]["roll"], e10["max"]["pitch"]) < 0.15
    assert max(e9["max"]["roll"], e9["max"]["pitch"]) > 0.5
    assert max(e10["rms"].values()) < 0.1


def test_default_fit_keeps_nine_unknowns_and_json_keys(tmp_path):
    out, out10 = tmp_path / "fit.json", tmp_path / "fit10.json"
    # exit 1: with the damper's readings the nine end 'converged but undetermined' (they cannot hold its bias)
    assert cli.main(["fit", "--case", "I", "--count", "40", "--instruments", "sun,damper", "--json", str(out)]) == 1
    data = json.loads(out.read_text())
    assert len(data["unknowns"]) == 9 and "theta_ds" not in data["unknowns"]
    assert set(data["parameters"]) == set(data["stderr"]) == {"alpha_deg", "d_m", "m_Wbm"}
    assert FittedSatellite.from_json(data).params.shape == (9,)
    assert (
        cli.main(
            [
                "fit", "--case", "I", "--count", "40", "--instruments", "sun,damper", "--unknowns",
                "alpha,d,m,theta_ds", "--json",
                str(out10),
            ]
        )
        == 0
    )
    data10 = json.loads(out10.read_text())
    assert data10["unknowns"][-1] == "theta_ds" and len(data10["correlation"]) == 10
    assert len(data10["parameters"]["damper_bias_deg"]) == 1 and data10["stderr"]["damper_bias_deg"][0] > 0
    fitted = FittedSatellite.from_json(data10)
    assert fitted.params.shape == (10,) and fitted.selection == ALL_TEN
    assert fitted.params[THETA_DS] == pytest.approx(math.radians(data10["parameters"]["damper_bias_deg"][0]), rel=1e-15)


def test_theta_ds_needs_a_model_that_carries_it():
    record, _ = simulate_record(ACTUAL, CASE, SUN_DAMPER, seed=1, count=10)
    with pytest.raises(GGFitError, match="theta_ds"):
        Fitter(fitting_model(CASE), readings_from_record(record, SUN_DAMPER), FitOptions(unknowns=ALL_TEN))


def test_theta_ds_from_sun_sensors_alone():
    # What is true (measured, case I, 100 observations): the observability check does not refuse
    # theta_ds without damper readings. Alone it is determined (the rod's rest angle shifts the
    # principal axes, which the sun sensors see: CR sd 0.19 deg), but beside the nine it is
    # almost a rotation alpha: rank 10 only at the 1e-8 tolerance, CR sd hundreds of degrees
    # (0.025 deg with the damper indicator). Hence the paper's advice: fit it with the damper angle.
    alone = observability_report(CASE, ("sun",), (THETA_DS,))
    assert alone.full_rank and alone.cr_std[0] < 0.5
    sun = observability_report(CASE, ("sun",), ALL_TEN)
    with_damper = observability_report(CASE, SUN_DAMPER, ALL_TEN)
    assert sun.full_rank and with_damper.full_rank
    assert sun.cr_std[THETA_DS] > 100.0 and with_damper.cr_std[THETA_DS] < 0.1
    weakest = sun.weak_directions[0][1]
    assert max(weakest, key=lambda n: abs(weakest[n])) == "theta_ds"


def test_fit_warns_when_an_unknown_is_barely_determined():
    # Sun sensors alone: theta_ds beside the nine has a Cramer-Rao sd of thousands of nominal
    # scales (0.1 deg), so the fit carries a warning naming it; with the damper angle it does not.
    fits = {}
    for instruments in (("sun",), SUN_DAMPER):
        record, _ = simulate_record(ACTUAL, CASE, instruments, seed=1, count=40)
        fitter = Fitter(
            fitting_model(CASE, unknowns=ALL_TEN),
            readings_from_record(record, instruments),
            FitOptions(unknowns=ALL_TEN),
        )
        x_ref = fitter.reference(np.zeros(10))
        fits[instruments] = fitter.check_observable(x_ref, np.zeros(10))
    assert any(w.startswith("theta_ds is barely determined") for w in fits[("sun",)])
    assert not any("theta_ds" in w for w in fits[SUN_DAMPER])
