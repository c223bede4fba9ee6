"""The fit: twin experiments, Hessian and method agreement, bad input.

Twin experiments build the truth from the fitting model itself with known unknowns, so the
only differences between data and model are the ones the test puts there.
"""

import json
from dataclasses import replace

import numpy as np
import pytest

from ggfit import cli
from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import Readings, readings_from_record
from ggfit.estimation.quasilinear import Quasilinearization
from ggfit.estimation.shooting import MultipleShooting
from ggfit.model import cases
from ggfit.model.satellite import ACTUAL
from ggfit.model.unknowns import PAPER_SCALES as UNKNOWN_SCALES
from ggfit.model.unknowns import parse_prior, parse_unknowns
from ggfit.simulation.observe import simulate_record
from ggfit.support.errors import GGFitError

CASE = cases.CASES["I"]
# A plausible set of unknowns, a few nominal scales from zero: 0.1-0.3 deg, 0.1 m, 1-2e-6 Wb m.
P_TRUE = np.array([np.radians(0.05), np.radians(0.2), np.radians(0.3), 0.1, -0.05, 0.08, -1.3e-6, 0.7e-6, -2.3e-6])
FAST = MultipleShooting(settle_orbits=12.0)  # twins need only the same settle on both sides


@pytest.fixture(scope="module")
def sun_readings() -> Readings:
    record, _ = simulate_record(ACTUAL, CASE, ("sun",), seed=3, count=60)
    return readings_from_record(record, ("sun",))


def exact_readings(fitter: Fitter, params) -> np.ndarray:
    return fitter.records[0].predicted(params)


def test_noise_free_twin_recovers_the_unknowns(sun_readings):
    """From a guess 3-5 nominal scales off, the fit lands on the truth to near machine precision."""
    fitter = Fitter(fitting_model(CASE), sun_readings, FitOptions(method=replace(FAST, tol=1e-12)))
    values = exact_readings(fitter, P_TRUE)
    guess = P_TRUE + np.array([3, -4, 5, 3, -3, 4, 3, -3, 5]) * UNKNOWN_SCALES
    result = fitter.run(values=values, guess=guess)
    assert result.converged
    # 1e-6 of a nominal scale: 6e-11 deg, 1e-7 m, 1e-12 Wb m; the readings are matched to ~1e-12 rad.
    np.testing.assert_allclose((result.params - P_TRUE) / UNKNOWN_SCALES, 0.0, atol=1e-6)


def test_noisy_twins_agree_with_reported_standard_errors(sun_readings):
    """Over seeded trials the Mahalanobis distances of the errors follow chi-square(9 per trial).

    Gaussian noise of the stated sigmas on exact readings: the Gauss-Newton covariance is then the
    right one. The sum over 8 trials is chi-square(72): mean 72, sd 12; accept 72 +- 3.5 sd.
    """
    fitter = Fitter(fitting_model(CASE), sun_readings, FitOptions(method=FAST))
    exact = exact_readings(fitter, P_TRUE)
    _, sigmas = sun_readings.stacked()
    rng = np.random.default_rng(20261214)
    total, trials = 0.0, 8
    for _ in range(trials):
        result = fitter.run(values=exact + rng.normal(0.0, sigmas), guess=P_TRUE, check=False)
        assert result.converged
        err = result.params - P_TRUE
        total += float(err @ np.linalg.solve(result.covariance, err))
    dof = 9 * trials
    assert abs(total - dof) < 3.5 * np.sqrt(2 * dof), total


def test_gauss_newton_and_exact_hessian_agree(sun_readings):
    """Both Hessians reach the same minimum: unknowns equal to 1e-3 of their standard errors."""
    model = fitting_model(CASE)
    gn = Fitter(model, sun_readings, FitOptions(method=FAST)).run()
    exact = Fitter(model, sun_readings, FitOptions(method=replace(FAST, hessian="exact"))).run()
    assert gn.converged and exact.converged
    np.testing.assert_allclose((gn.params - exact.params) / gn.stderr, 0.0, atol=1e-3)
    assert abs(gn.cost - exact.cost) < 1e-6 * gn.cost


@pytest.mark.parametrize("initial_state", ["steady", "free"])
def test_quasilinearization_and_multiple_shooting_agree(sun_readings, initial_state):
    """Where the paper's iteration converges, both methods find the same unknowns and multiple
    shooting's cost is no higher. Tolerance 0.35 stderr: the baseline's finite-difference H (the
    paper's increments, one nominal scale) stops it up to 0.28 stderr short along m_1 (steady),
    measured on this record with docs/model.md's product-integral reading (0.17 before it)."""
    model = fitting_model(CASE)
    ms = Fitter(model, sun_readings, FitOptions(initial_state=initial_state, method=FAST)).run()
    ql = Fitter(
        model, sun_readings, FitOptions(method=Quasilinearization(settle_orbits=12.0), initial_state=initial_state)
    ).run()
    assert ms.solved and ql.solved  # free, 60 observations: d_1 sd 14.9 m > 12.5 m, "converged but undetermined"
    np.testing.assert_allclose((ms.params - ql.params) / ms.stderr, 0.0, atol=0.35)
    assert ms.cost <= ql.cost * (1 + 1e-9)


def test_case_one_attitude_is_recovered_from_sun_sensors():
    """Table 1 actual versus assumed, sun sensors alone: RMS attitude errors below 0.1 deg (paper: within 0.1 deg)."""
    record, _truth = simulate_record(ACTUAL, CASE, ("sun",), seed=1)
    fitter = Fitter(fitting_model(CASE), readings_from_record(record, ("sun",)), FitOptions())
    result = fitter.run()
    from ggfit.experiment.twin import attitude_error
    from ggfit.simulation.simulate import simulate

    err = attitude_error(result, simulate(ACTUAL, CASE, result.t_s[result.data_start:]).x)
    assert result.converged
    assert max(err["rms"].values()) < 0.1, err


def test_unobservable_geometry_is_refused_naming_directions(sun_readings):
    """Sunline along the orbit normal (gamma = 0): alpha and d cannot be told apart (the paper)."""
    case = cases.with_geometry(CASE, node_deg=90.0)
    assert abs(case.sun_orbit_angle_deg()) < 1e-9
    record, _ = simulate_record(ACTUAL, case, ("sun",), seed=1, count=40)
    fitter = Fitter(fitting_model(case), readings_from_record(record, ("sun",)), FitOptions(method=FAST))
    with pytest.raises(GGFitError, match="unobservable directions: .*(alpha|d_)"):
        fitter.run()


def test_bad_unknowns_and_priors_are_refused():
    with pytest.raises(GGFitError, match="unknown unknown 'beta'"):
        parse_unknowns("alpha,beta")
    with pytest.raises(GGFitError, match="variance must be positive"):
        parse_prior("d_1=0:0")
    with pytest.raises(GGFitError, match="variance must be positive"):
        parse_prior("m_3=0:-1e-6")
    assert parse_unknowns("alpha,m") == (0, 1, 2, 6, 7, 8)


def test_record_without_usable_readings_is_refused():
    """A record whose only readings are of an instrument not fitted (all sun readings lost) is refused."""
    record, _ = simulate_record(ACTUAL, CASE, ("horizon",), seed=1, count=10)
    with pytest.raises(GGFitError, match="no readings of the chosen instruments"):
        readings_from_record(record, ("sun",))


def test_cli_fit_writes_json_and_bad_input_exits_cleanly(tmp_path, capsys):
    out = tmp_path / "fit.json"
    code = cli.main(["fit", "--case", "I", "--count", "40", "--unknowns", "alpha,m", "--json", str(out)])
    assert code == 0
    data = json.loads(out.read_text())
    assert data["status"] == "converged" and data["stderr"]["d_m"] == [None, None, None]
    assert set(data["attitude_error_deg"]["rms"]) == {"roll", "pitch", "yaw"}
    capsys.readouterr()
    bad = tmp_path / "bad.json"
    assert cli.main(["fit", "--unknowns", "alpha,q", "--json", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("ggfit: error: unknown unknown 'q'")
    assert not bad.exists() and list(tmp_path.iterdir()) == [out]


def test_the_fit_runs_numpy_blas_on_one_thread_and_restores_it(sun_readings, monkeypatch):
    """Inside Fitter.run numpy's BLAS has one thread (runtime.one_blas_thread: its helper busy-waits between the
    fit's small calls, 20-30% more CPU for no gain in wall time); outside, the process's own setting is back."""
    from threadpoolctl import threadpool_info

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    before = blas_threads()
    seen = []
    original = Fitter.start

    def recording(self, *args, **kwargs):
        seen.append(blas_threads())
        return original(self, *args, **kwargs)

    monkeypatch.setattr(Fitter, "start", recording)
    Fitter(fitting_model(cases.CASES["I"]), sun_readings).run()
    assert seen and all(threads == [1] * len(before) for threads in seen)
    assert blas_threads() == before
