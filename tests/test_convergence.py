"""No false convergence: the baseline's step control and the poor-fit status; the method
as a value and the retries after a failed start."""

import numpy as np
import pytest

from ggfit.estimation.fit import METHODS, FitOptions, Fitter, fitting_model, method_named
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.quasilinear import Quasilinearization
from ggfit.estimation.retries import DEFAULT_RETRIES, RESTART_FROM_ZERO
from ggfit.estimation.shooting import MultipleShooting
from ggfit.model.cases import CASES
from ggfit.model.instruments import parse_instruments
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import simulate_record
from ggfit.support.errors import GGFitError

CASE = CASES["III"]  # not the default case
# The wide starts that fail are run only to reach the restart from zero: IPOPT stops them at 30 iterations, not
# 100 (about 5 s each); the start that converges takes 15 iterations here, the fit from zero 4.
WIDE = {"quasilinearization": Quasilinearization(), "multiple-shooting": MultipleShooting(max_iter=30)}
HALF_WIDTHS = np.repeat([np.radians(5.0), 1.0, 3e-5], 3)  # alpha +-5 deg, d +-1 m, m +-3e-5 Wb m


@pytest.fixture(scope="module")
def sun_readings():
    record, _ = simulate_record(ACTUAL, CASE, parse_instruments("sun"), seed=3)
    return readings_from_record(record, parse_instruments("sun"))


def test_poor_fit_is_converged_but_poor_not_converged(sun_readings):
    """Sigmas a third of the readings' own: reduced chi-square about 9 times the honest one (0.7-1.0),
    so the status says converged but poor, warns, and `converged` is False (exit status 1)."""
    fitter = Fitter(fitting_model(CASE), sun_readings, FitOptions())
    honest = fitter.run()
    poor = fitter.run(sigmas=sun_readings.stacked()[1] / 3.0)
    assert honest.converged and honest.reduced_chi2 < 1.5
    assert poor.status.startswith("converged but poor") and poor.poor and not poor.converged
    assert poor.reduced_chi2 > 3.0
    assert any("converged but poor" in w for w in poor.warnings)


@pytest.mark.parametrize("method", ["quasilinearization", "multiple-shooting"])
def test_no_false_convergence_from_wide_starts(sun_readings, method):
    """Two seeded wide starts (alpha +-5 deg, d +-1 m, m +-3e-5 Wb m), observability test off: a plain
    "converged" lies within 0.1 stderr of the fit from zero; the baseline never claims it at iteration 0. With
    multiple shooting the first start fails and is restarted from zero, the second converges from where it is
    (a third, failing like the first, added 5-10 s and no new path)."""
    fitter = Fitter(fitting_model(CASE), sun_readings, FitOptions(method=WIDE[method]))
    reference = fitter.run()
    rng = np.random.default_rng(14)
    for guess in rng.uniform(-HALF_WIDTHS, HALF_WIDTHS, size=(2, 9)):
        result = fitter.run(guess=guess, check=False)
        if result.converged:
            assert result.iterations >= 1
            assert np.max(np.abs(result.params - reference.params) / reference.stderr) < 0.1


@pytest.mark.slow
def test_a_failed_start_is_rescued_by_the_baseline_estimate():
    """A hidden satellite whose truth yaws by 15 deg (perturbed.draw seed 101, case II): multiple shooting from zero
    fails (IPOPT runs off to alpha_3 = -22 deg), the quasilinearization converges from zero, and multiple shooting
    from its estimate converges to the optimum it reaches from the truth (same cost to 1e-6), saying so."""
    from ggfit.experiment.twin import twin_fit
    from ggfit.model.perturbed import draw, true_unknowns
    from ggfit.model.satellite import ASSUMED

    truth, _ = draw(ASSUMED, 101)
    twin = twin_fit(CASES["II"], seed=1, truth=truth)
    result = twin.result
    assert result.converged
    assert any("restarted from the quasilinearization's estimate" in w for w in result.warnings)
    assert result.retries == ("rescue-by-baseline",)  # from zero: no restart from zero
    plain = twin.fitter.run(guess=true_unknowns(truth), check=False)
    assert plain.converged and abs(plain.cost - result.cost) < 1e-6 * plain.cost
    no_rescue = Fitter(twin.fitter.records[0].model, twin.fitter.records[0].readings,
                       FitOptions(retries=())).run()
    assert not no_rescue.converged


def test_a_method_name_and_its_value_give_the_same_fit(sun_readings):
    """A key of METHODS is that method's default value: the same options and the same numbers."""
    model = fitting_model(CASE)
    assert FitOptions(method="quasilinearization").method == Quasilinearization() == METHODS["quasilinearization"]
    by_name = Fitter(model, sun_readings, FitOptions(method="multiple-shooting")).run()
    by_value = Fitter(model, sun_readings, FitOptions(method=MultipleShooting())).run()
    assert by_name.converged and by_name.method == by_value.method == "multiple-shooting"
    np.testing.assert_array_equal(by_name.params, by_value.params)
    np.testing.assert_array_equal(by_name.covariance, by_value.covariance)


def test_unknown_method_settings_are_refused():
    """Each method holds only its own settings: an unknown one raises (keyword-only, so no positional slip)."""
    with pytest.raises(TypeError):
        MultipleShooting(tolerance=1e-6)
    with pytest.raises(TypeError):
        Quasilinearization(tol=1e-3)  # IPOPT's, not the iteration's
    with pytest.raises(TypeError):
        Quasilinearization(20)
    with pytest.raises(GGFitError, match="quasilinearization has no setting 'hessian'"):
        method_named("quasilinearization", hessian="exact")
    with pytest.raises(GGFitError, match="method must be one of"):
        FitOptions(method="newton")
    with pytest.raises(GGFitError, match="retries must be among"):
        FitOptions(retries=("again",))
    assert method_named("multiple-shooting", max_iter=7) == MultipleShooting(max_iter=7)


def test_the_result_names_the_retries_that_ran(sun_readings):
    """From zero no retry runs; a wide start that fails (the baseline halves its step to nothing) is restarted
    from zero, which the result names and warns of; with no retries the same start stays a failure."""
    model = fitting_model(CASE)
    fitter = Fitter(model, sun_readings, FitOptions(method="quasilinearization"))
    assert fitter.options.retries == DEFAULT_RETRIES and fitter.run().retries == ()
    guess = np.random.default_rng(14).uniform(-HALF_WIDTHS, HALF_WIDTHS, size=9)
    restarted = fitter.run(guess=guess, check=False)
    assert restarted.converged and restarted.retries == (RESTART_FROM_ZERO,)
    assert any(w.endswith("kept the fit from zero") for w in restarted.warnings)
    alone = Fitter(model, sun_readings, FitOptions(method="quasilinearization", retries=())).run(guess=guess, check=False)
    assert not alone.converged and alone.retries == () and alone.status.startswith("failed: ")


def test_the_quasilinearization_ends_failed_when_a_bumped_trajectory_runs_off():
    """A guess from which a bumped trajectory is not finite ends as a failed iteration with its reason, not
    LinAlgError from the SVD of lstsq (seen from a far guess in an editing refit)."""
    from types import SimpleNamespace

    from ggfit.estimation.quasilinear import QuasilinearProblem
    from ggfit.model.unknowns import Prior

    def sim(x0, params):
        y = np.full(5, np.nan if abs(params[0]) > 0 else 1.0)
        return np.zeros((8, 2)), y

    record = SimpleNamespace(sim=sim, settled=lambda params: np.zeros(8))
    problem = QuasilinearProblem(record, (0, 1), "steady", Prior())
    data = [(np.ones(5), np.ones(5))]
    solution = Quasilinearization().solve(problem, data, np.zeros(9), [(np.zeros(8),)])
    assert not solution.converged and solution.status == "sensitivities not finite" and solution.iterations == 0
