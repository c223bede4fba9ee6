"""Figure 4 (observation count) and the data-span study: the linear model's quantizer, the
prefix of H, the 1/sqrt(N) fall of the Cramer-Rao sd, and the reduced runs of both studies."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from ggfit.estimation.measurements import Group, Readings
from ggfit.experiment.observability import observability_report
from ggfit.model import instruments as inst
from ggfit.model.cases import CASES
from ggfit.model.unknowns import PAPER_FACTORS as DISPLAY_FACTOR
from ggfit.studies import load_study, run_study

cramer_rao_curve = load_study('data_span').cramer_rao_curve
log_slope = load_study('data_span').log_slope
linear_run = load_study('fig4_observation_count').linear_run
quantized_readings = load_study('fig4_observation_count').quantized_readings

CASE = CASES["I"]


def _cells(table: str, first: str) -> list[str]:
    row = next(line for line in table.splitlines() if line.startswith(f"| {first} |"))
    return [c.strip() for c in row.strip().strip("|").split("|")][1:]


def test_horizon_quantizer_error_has_the_closed_form_variance():
    """Exact readings spread evenly over many 1-deg bins: the error of q round((x + e) / q) - x has
    mean 0 and variance q^2/12 + sigma_e^2 exactly (`uniform_normal_variance`). With 20000
    readings the sample variance has a relative sd of about 1%; accept 5%. The sigmas carried are
    those of the record, eq. (B4)."""
    n = 20000
    rng = np.random.default_rng(11)
    exact = rng.uniform(-np.radians(20.0), np.radians(20.0), size=(n // 2, 2))
    group = Group(("horizon", 0), np.arange(n // 2, dtype=float), exact, np.ones_like(exact))
    values, sigmas = quantized_readings(Readings((group,)), exact.ravel(), np.random.default_rng(12))
    err = values - exact.ravel()
    var = float(inst.uniform_normal_variance(inst.HORIZON_QUANTUM_RAD, inst.SIGMA_E_RAD))
    assert abs(err.mean()) < 4 * np.sqrt(var / n)
    assert abs(err.var() / var - 1.0) < 0.05
    np.testing.assert_allclose(
        sigmas, np.sqrt(inst.boundary_error_variance(inst.HORIZON_QUANTUM_RAD, inst.SIGMA_E_RAD))
    )


def test_sun_quantizer_is_centred_and_its_variance_conservative():
    """Sun angles within 30 deg of boresight read through the counts of (A1)-(A2) and the bin
    centres of (A3): unbiased (mean error within 4 standard errors of 0), never off by more than
    one count (about 0.5 deg, 1 deg for the double-width bin at zero) plus 5 sigma_e of noise, and
    the (B4) variances no smaller than the actual error variance ((B4) exceeds it at first order
    in sigma_e / quantum): RMS of error / sigma between 0.4 and 1."""
    n = 5000
    rng = np.random.default_rng(13)
    exact = np.radians(90.0 + rng.uniform(-30.0, 30.0, size=(n, 2)))
    group = Group(("sun", 1), np.arange(n, dtype=float), exact, np.ones_like(exact))
    values, sigmas = quantized_readings(Readings((group,)), exact.ravel(), np.random.default_rng(14))
    err = values - exact.ravel()
    assert abs(err.mean()) < 4 * err.std() / np.sqrt(err.size)
    assert np.max(np.abs(err)) < np.radians(1.0) + 5 * inst.SIGMA_E_RAD
    z_rms = np.sqrt(np.mean((err / sigmas) ** 2))
    assert 0.4 < z_rms < 1.0, z_rms


def test_first_rows_of_a_long_record_are_a_short_record():
    """The Cramer-Rao sd from the first 20 observations of a 40-observation H equals the one
    observability_report gives for a 20-observation record, to 1e-6 relative: the steady state at
    the first reading does not depend on later readings, and a sun-only record's noise is drawn
    row by row, so its first 20 rows are the 20-observation record."""
    prefix = cramer_rao_curve(CASE, (20, 40))[0] * DISPLAY_FACTOR
    short = observability_report(CASE, ("sun",), count=20, seed=1).cr_std
    np.testing.assert_allclose(prefix, short, rtol=1e-6)


def test_cramer_rao_falls_about_as_one_over_root_n():
    """From 50 to 200 observations (2.4 to 9.5 orbits) every Cramer-Rao sd falls. For readings of
    equal information the slope of log sd against log N is -0.5; longer spans also break up
    correlations (d_3 with m_1: measured -1.1 over 52..209), so the slopes lie between -1.5 and
    -0.3 and their median between -0.9 and -0.45 (measured -0.66)."""
    counts = (50, 100, 200)
    cr = cramer_rao_curve(CASE, counts)
    assert np.all(np.diff(cr, axis=0) < 0)
    slope = log_slope(counts, cr)
    assert np.all((slope > -1.5) & (slope < -0.3)), slope
    assert -0.9 < np.median(slope) < -0.45, slope


def test_linear_model_errors_follow_cramer_rao_and_fall_with_n():
    """The paper's perfect linear model, 50 seeded draws: every unknown's RMS error is smaller at 40
    observations than at 10, and at 40 it is 0.5..1.25 of its Cramer-Rao sd. Below 1 because the
    (B4) weights overstate the reading variance (previous test); the RMS of 50 draws has a ~10%
    sampling sd, so 1.25 is 2.5 sd above 1; 0.5 would catch a factor-two slip in the weights."""
    run = linear_run(CASE, ("sun",), (10, 20, 40), trials=50)
    assert run.rows[0] < run.rows[1] < run.rows[2]
    assert np.all(run.rms_error[-1] < run.rms_error[0])
    ratio = run.rms_error[-1] / run.cr_sd[-1]
    assert np.all((ratio > 0.5) & (ratio < 1.25)), ratio
    # The Gaussian expectation of the change to N_max is zero at N_max and grows as N shrinks.
    expected = run.expected_change()
    assert expected[-1] == 0.0 and expected[0] > expected[1] > 0.0


@pytest.fixture(scope="module")
def fig4_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("fig4")
    text = run_study("fig4_observation_count", out, reduced=True)
    assert text.startswith("## Figure 4") and (out / "fig4_observation_count.png").stat().st_size > 1000
    return (out / "fig4_observation_count.md").read_text()


@pytest.fixture(scope="module")
def span_table(tmp_path_factory):
    out = tmp_path_factory.mktemp("span")
    text = run_study("data_span", out, reduced=True)
    assert text.startswith("## Data span") and (out / "data_span.png").stat().st_size > 1000
    return (out / "data_span.md").read_text()


@pytest.mark.slow
def test_fig4_reduced_change_shrinks_with_n_and_fits_converge(fig4_table):
    """Reduced figure 4 (N = 10..40): the largest change of the linear model's estimate from N to
    N = 40 (RMS over draws, in CR sd) does not grow with N (10% slack for the draws' sampling error)
    and at N = 10 is at least three times that at N = 30; every full nonlinear fit converges."""
    for label in ("sun", "sun+horizon"):
        change = [float(c) for c in _cells(fig4_table, f"{label}: RMS over draws")]
        assert change[-1] == 0.0
        assert all(b <= 1.1 * a for a, b in itertools.pairwise(change)), change
        assert change[0] > 3 * change[-2], change
    assert all(c == "converged" for c in _cells(fig4_table, "status")[1:])


@pytest.mark.slow
def test_data_span_reduced_stderr_falls_about_as_one_over_root_n(span_table):
    """Reduced data span (1.5 and 3 orbits): both fits converge; every standard error is smaller
    with twice the span; the median slope of log stderr against log N lies between -1.2 and -0.4
    (1/sqrt(N) is -0.5; measured -0.76, the steeper unknowns being the correlated d_3, m_1, alpha_3)."""
    lines = [line for line in span_table.splitlines() if line.startswith(("| 1.5 |", "| 3 |"))]
    assert len(lines) == 2 and all("| converged |" in line for line in lines)
    slopes = []
    for name in ("alpha_1", "alpha_2", "alpha_3", "d_1", "d_2", "d_3", "m_1", "m_2", "m_3"):
        cells = _cells(span_table, name)
        short, long_, slope = float(cells[1]), float(cells[2]), float(cells[3])
        assert long_ < short, name
        slopes.append(slope)
    assert -1.2 < np.median(slopes) < -0.4, slopes
