"""A status that tells the truth: undetermined fits, other minima (multistart) and the residual tests."""

import json
import math

import numpy as np
import pytest

from ggfit.estimation.diagnostics import undetermined_reasons
from ggfit.estimation.fit import ALL_NINE, SINGULAR, FitResult, fit_status
from ggfit.estimation.multistart import START_HALF_WIDTH, _End, cluster, is_weak, start_points
from ggfit.estimation.residual_tests import FLAG_P, head_tests
from ggfit.estimation.solution import Solution
from ggfit.io.residuals import ResidualTable
from ggfit.support.stats import chi2_quantile, chi2_sf, normal_sf


def _solution(converged=True):
    return Solution(np.zeros(9), (), np.zeros(3), 0.0, 3, converged, "Solve_Succeeded", "", 0.1)


def test_chi_square_and_normal_tails_match_their_tables():
    """Table values: chi-square 95 % quantiles 3.841 (1 dof) and 16.919 (9 dof); P(chi2_191 > 200) = 0.313;
    P(N > 1.96) = 0.025."""
    assert chi2_quantile(0.95, 1) == pytest.approx(3.8415, abs=1e-4)
    assert chi2_quantile(0.95, 9) == pytest.approx(16.919, abs=1e-3)
    assert chi2_sf(200.0, 191) == pytest.approx(0.313, abs=1e-3)
    assert chi2_sf(chi2_quantile(0.999, 40), 40) == pytest.approx(1e-3, rel=1e-6)
    assert normal_sf(1.96) == pytest.approx(0.025, abs=1e-4)


def test_undetermined_reasons_name_implausible_values_and_weak_sd():
    """d_3 = -9.2 m is beyond 2 m by more than 3 sd; an alpha_3 sd of 8.7 deg exceeds 2.5 times the 3 deg threshold;
    Table 1's actual values with case I's sd give no reason, nor d_1 = 2.8 m with sd 5.5 m."""
    params = np.zeros(9)
    params[5] = -9.2
    cov = np.diag(np.r_[np.radians([0.1, 0.1, 8.7]), 1.0, 1.0, 1.0, 1e-7, 1e-7, 1e-7] ** 2)
    reasons = undetermined_reasons(params, cov, ALL_NINE)
    assert reasons == ["d_3 -9.2 m beyond 2 m", "alpha_3 sd 8.7 deg > 7.5 deg"]
    cov_ok = np.diag(np.r_[np.radians([0.1, 0.1, 2.0]), 5.5, 1.0, 1.0, 6e-7, 6e-7, 6e-7] ** 2)
    assert undetermined_reasons(np.r_[0, 0, 0, 0.16, 0, -0.04, -1.3e-6, 6.6e-7, -2.3e-6], cov_ok, ALL_NINE) == []
    assert undetermined_reasons(np.r_[0, 0, 0, 2.8, 0, 0, 0, 0, 0], cov_ok, ALL_NINE) == []


def test_an_undetermined_fit_is_not_converged():
    """Reasons turn a converged method into "converged but undetermined: ..." in one line; poor comes first."""
    status = fit_status(_solution(), 0.9, np.ones(9), False, ["d_3 -9.2 m beyond 2 m", "d_3 sd 9.9 m > 5 m"])
    assert status == "converged but undetermined: d_3 -9.2 m beyond 2 m; d_3 sd 9.9 m > 5 m"
    assert fit_status(_solution(), 0.9, np.ones(9), False, []) == "converged"
    assert fit_status(_solution(), 5.0, np.ones(9), False, ["x"]).startswith("converged but poor")
    assert fit_status(_solution(False), 0.9, np.ones(9), False, ["x"]).startswith("failed")


def _ended(status, params, sd, warnings=()):
    """A FitResult of one record ending at params (SI) with standard errors sd (NaN: H'H did not invert)."""
    cov = np.full((9, 9), np.nan) if np.all(np.isnan(sd)) else np.diag(sd**2)
    return FitResult(status, "", "multiple shooting", "steady", 20, 1.0, 1e3, 10.0, 100, ALL_NINE, params, sd,
                     cov, np.eye(9), np.zeros(100), (), warnings=tuple(warnings))


def test_a_failed_fit_that_ran_beyond_the_satellite_is_weak():
    """Hidden satellite 102 in case II, seed 2: multiple shooting ends 'failed: Restoration_Failed' at alpha_1 -22.5,
    alpha_3 -39.5 deg, d (58, 41, -178) m, with no weak geometry at the guess (a good geometry); the test of an
    undetermined fit finds that end beyond the satellite, so it is weak and calls the search of other minima (so is a
    poor minimum there). A failure near Table 1's values, or on a singular information (the readings' limit), is
    not."""
    lost = np.r_[np.radians([-22.5, 3.9, -39.5]), 58.2, 41.4, -178.0, 3.5e-6, -4.1e-5, 7.0e-5]
    case_i_sd = np.r_[np.radians([0.1, 0.1, 0.5]), 3.5, 1.0, 1.0, 6e-7, 6e-7, 6e-7]
    assert is_weak(_ended("failed: Restoration_Failed", lost, np.zeros(9)))
    assert is_weak(_ended("failed: Restoration_Failed", lost, np.full(9, np.nan)))  # seeds 3 and 5
    assert is_weak(_ended("failed: Maximum_Iterations_Exceeded", lost, case_i_sd))
    assert is_weak(_ended("converged but poor: reduced chi-square 405 > 3", lost, case_i_sd))
    near = np.r_[0.0, 0.0, 0.0, 0.16, 0.0, -0.04, -1.3e-6, 6.6e-7, -2.3e-6]
    assert not is_weak(_ended("failed: Restoration_Failed", near, case_i_sd))
    assert not is_weak(_ended(f"{SINGULAR} (unknowns run off; give a prior or a guess)", lost, np.zeros(9)))
    assert not is_weak(_ended("converged", near, case_i_sd))


def test_a_failed_fit_beyond_the_satellite_is_not_sigma_edited(monkeypatch):
    """Editing refits from a failed end beyond the satellite are refits from nonsense (hidden 102, case II, seed 8:
    the baseline's least squares from such an end raised 'SVD did not converge'): such a fit is left as it is, once,
    saying so, as an undetermined one is."""
    from dataclasses import replace

    from ggfit.estimation import editing
    from ggfit.experiment.twin import twin_fit
    from ggfit.model.cases import CASES

    fitter = twin_fit(CASES["I"], count=40, seed=1).fitter
    lost = np.r_[np.radians([-22.5, 3.9, -39.5]), 58.2, 41.4, -178.0, 3.5e-6, -4.1e-5, 7.0e-5]
    failed = replace(fitter.run(), status="failed: Restoration_Failed", params=lost)
    calls = []
    monkeypatch.setattr(fitter, "run", lambda **kw: calls.append(kw) or failed)
    monkeypatch.setattr(editing, "explore_minima", lambda f, data, result: result)
    result = editing.fit_with_editing(fitter, 3.0)
    assert len(calls) == 1 and result.editing.passes == 0 and result.status == failed.status
    assert "sigma editing not run: the fit is failed" in result.warnings


def test_starts_fill_a_seeded_latin_hypercube_of_the_box():
    """Eight starts: one in each eighth of every chosen unknown's range, the same for the same seed."""
    points = start_points(8, 3, ALL_NINE, np.zeros(9))
    assert np.array_equal(points, start_points(8, 3, ALL_NINE, np.zeros(9)))
    half = np.repeat([START_HALF_WIDTH["alpha"], START_HALF_WIDTH["d"], START_HALF_WIDTH["m"]], 3)
    cells = np.floor((points / half + 1.0) / 2.0 * 8).astype(int)
    assert all(sorted(cells[:, j]) == list(range(8)) for j in range(9))


def test_ends_cluster_by_their_distance_in_standard_errors():
    """Two ends 0.01 se apart are one minimum (counted twice), one 5 se away another; lowest cost first."""
    cov = np.eye(2)
    a = _End(np.array([0.0, 0.0]), 10.0, "", cov, np.ones(2))
    b = _End(np.array([0.01, 0.0]), 10.0 + 1e-9, "", cov, np.ones(2))
    c = _End(np.array([5.0, 0.0]), 9.0, "", cov, np.ones(2))
    groups = cluster([a, b, c], (0, 1))
    assert [(g.cost, n) for g, n in groups] == [(9.0, 1), (10.0, 2)]


def _table(normalized, times=None):
    n = len(normalized)
    t = np.arange(n, dtype=float) if times is None else times
    return ResidualTable(t, np.array(["sun"] * n), np.full(n, 5), np.ones(n, int), normalized * 0.2, normalized,
                         np.zeros(n, bool))


def test_white_residuals_pass_and_correlated_or_large_ones_are_flagged():
    """200 white N(0, 1) residuals (seeded): no flag; an AR(1) with coefficient 0.5 of the same size: lag-1 flagged;
    white ones twice as large: the chi-square flagged."""
    rng = np.random.default_rng(7)
    white = rng.standard_normal(200)
    assert not head_tests([_table(white)], 9)[0].flagged
    ar = np.zeros(200)
    for k in range(1, 200):
        ar[k] = 0.5 * ar[k - 1] + math.sqrt(0.75) * white[k]
    test = head_tests([_table(ar)], 9)[0]
    assert test.lag1_p < FLAG_P and any("lag-1" in f for f in test.flagged)
    assert any("reduced chi-square" in f for f in head_tests([_table(2.0 * white)], 9)[0].flagged)


@pytest.mark.parametrize("bending", [False, True])
def test_a_bending_truth_leaves_correlated_residuals(bending):
    """Case II, (alpha, m), seed 1: the rigid truth's residuals are white (lag-1 -0.09); a truth whose bending moves
    its tip masses leaves lag-1 +0.40 (p 8e-9) at a reduced chi-square of 1.03 that the chi-square alone passes."""
    from ggfit.estimation.fit import FitOptions
    from ggfit.experiment.twin import twin_fit
    from ggfit.model.cases import CASES
    from ggfit.model.unknowns import parse_unknowns
    from ggfit.simulation.simulate import truth_physics

    options = FitOptions(unknowns=parse_unknowns("alpha,m"))
    result = twin_fit(CASES["II"], ("sun",), options, seed=1, physics=truth_physics(bending),
                      edit_sigma=3.0).result
    test = result.residual_tests[0]
    assert bool(test.flagged) is bending
    assert test.chi2_p > FLAG_P
    assert any("structure the noise does not explain" in w for w in result.warnings) is bending


@pytest.mark.slow  # eight starts at gamma = 5 deg: about 35 s
def test_node_85_fit_searches_other_minima_and_keeps_the_lowest(tmp_path):
    """Sunline 5 deg from the orbit normal, seed 1 (before: exit 0, 'converged' at alpha_3 -46 deg, chi-square 173,
    8.3 deg of pitch error). The weakest direction at the guess (8.5 thresholds) calls 8 seeded starts; the lowest
    minimum (chi-square 118) is kept, within a degree of the truth, and the warning at the guess is kept with it."""
    from ggfit.cli import main
    from ggfit.io import config
    from ggfit.model.cases import CASES, with_geometry

    case = tmp_path / "node85.toml"
    config.dump(with_geometry(CASES["I"], node_deg=85.0, sun_longitude_deg=0.0), case)
    out = tmp_path / "fit.json"
    code = main(["fit", "--case", str(case), "--seed", "1", "--no-consider", "--json", str(out)])
    data = json.loads(out.read_text())
    assert (code == 0) == (data["status"] == "converged")
    assert data["multistart"]["starts"] == 8 and data["minima"]
    assert 2.0 * data["cost"] < 150.0
    assert data["attitude_error_deg"]["max"]["pitch"] < 1.0
    assert any("weak geometry at the guess" in w for w in data["warnings"])


def test_starts_on_request_find_case_one_unique(tmp_path):
    """Case I, seed 1, --starts 4: the ends cluster at the fit's own minimum; one minimum, status unchanged."""
    from ggfit.cli import main

    out = tmp_path / "fit.json"
    code = main(["fit", "--case", "I", "--seed", "1", "--no-consider", "--edit-sigma", "off", "--starts", "4",
                 "--json", str(out)])
    data = json.loads(out.read_text())
    assert code == 0 and data["status"] == "converged"
    assert data["multistart"]["starts"] == 4 and len(data["minima"]) == 1
    assert data["minima"][0]["distance_se"] < 1e-2
