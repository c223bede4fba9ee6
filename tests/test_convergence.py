"""No false convergence (issue 14, section 4): the baseline's step control and the poor-fit status."""

import numpy as np
import pytest

from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.model.cases import CASES
from ggfit.model.instruments import parse_instruments
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.observe import simulate_record

CASE = CASES["III"]  # not the default case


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
    assert any("converged but poor" in w for w in poor.extra["warnings"])


@pytest.mark.parametrize("method", ["quasilinearization", "multiple-shooting"])
def test_no_false_convergence_from_wide_starts(sun_readings, method):
    """Three seeded wide starts (alpha +-5 deg, d +-1 m, m +-3e-5 Wb m), observability test off: a plain
    "converged" lies within 0.1 stderr of the fit from zero; the baseline never claims it at iteration 0."""
    fitter = Fitter(fitting_model(CASE), sun_readings, FitOptions(method=method))
    reference = fitter.run()
    rng = np.random.default_rng(14)
    half = np.repeat([np.radians(5.0), 1.0, 3e-5], 3)
    for guess in rng.uniform(-half, half, size=(3, 9)):
        result = fitter.run(guess=guess, check=False)
        if result.converged:
            assert result.iterations >= 1
            assert np.max(np.abs(result.params - reference.params) / reference.stderr) < 0.1


@pytest.mark.slow
def test_a_failed_start_is_rescued_by_the_baseline_estimate():
    """A hidden satellite whose truth yaws by 12 deg (perturbed.draw seed 102, case II): multiple shooting from zero
    fails (IPOPT runs off to alpha_3 = -52 deg), the quasilinearization converges from zero, and multiple shooting
    from its estimate converges to the optimum it reaches from the truth (same cost to 1e-6), saying so."""
    from ggfit.experiment.twin import twin_fit
    from ggfit.model.perturbed import draw, true_unknowns
    from ggfit.model.satellite import ASSUMED

    truth, _ = draw(ASSUMED, 102)
    twin = twin_fit(CASES["II"], seed=1, truth=truth)
    result = twin.result
    assert result.converged
    assert any("restarted from the quasilinearization's estimate" in w for w in result.extra["warnings"])
    plain = twin.fitter.run(guess=true_unknowns(truth), check=False)
    assert plain.converged and abs(plain.cost - result.cost) < 1e-6 * plain.cost
    no_rescue = Fitter(twin.fitter.records[0].model, twin.fitter.records[0].readings,
                       FitOptions(restart_from_zero=False)).run()
    assert not no_rescue.converged
