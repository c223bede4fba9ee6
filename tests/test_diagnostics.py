"""Warnings in physical units: weak geometry near gamma = 0, implausible values."""

import numpy as np
import pytest

from ggfit.estimation.diagnostics import implausible_warnings
from ggfit.estimation.fit import ALL_NINE
from ggfit.experiment.twin import twin_fit
from ggfit.model.cases import CASES, with_geometry


def _weak(result) -> list[str]:
    return [w for w in result.warnings if w.startswith("weak geometry")]


@pytest.mark.slow  # the weak fits search other minima: 15-35 s each
@pytest.mark.parametrize("gamma_deg", [5.0, 10.0])
def test_weak_geometry_warns_near_the_orbit_normal(gamma_deg):
    """Sun 5 and 10 deg from the orbit normal (node 90 - gamma, sun longitude 0), seed 2: alpha_3's
    Cramer-Rao sd at the guess is 21 and 8.7 deg (threshold 3 deg); the warning names it and a weak
    direction, kept whichever start the reported fit comes from. The weakest direction (8.5 and 2.9 thresholds)
    calls for the search of other minima; a fit that then ends plainly converged is within a degree of the truth
    (the single start from zero wandered to d_3 of 15-140 m, degrees off)."""
    case = with_geometry(CASES["I"], node_deg=90.0 - gamma_deg, sun_longitude_deg=0.0)
    result = twin_fit(case, seed=2).result
    weak = [w for w in result.warnings if "weak geometry at the guess" in w]
    assert len(weak) == 1 and "alpha_3" in weak[0] and "deg (> 3 deg)" in weak[0] and "weak directions: " in weak[0]
    assert result.multistart is not None
    if result.converged:
        assert max(result.attitude_error_deg["max"].values()) < 1.0


@pytest.mark.parametrize("name", ["I", "II", "III", "IV"])
def test_paper_cases_do_not_warn_of_weak_geometry(name):
    """The paper's four cases, seed 2: no weak-geometry warning (largest sd: case II alpha_3 2.0 deg, case I d_1
    4.6 m)."""
    assert _weak(twin_fit(CASES[name], seed=2).result) == []


def test_implausible_offset_and_dipole_are_flagged():
    """d_1 = 4 m and m_3 = 2e-4 Wb m exceed the plausible 2 m and 1e-4 Wb m; Table 1's actual values do not."""
    params = np.zeros(9)
    params[[3, 8]] = 4.0, 2e-4
    flagged = implausible_warnings(params, np.ones(9), ALL_NINE)
    assert [w.split(" =")[0] for w in flagged] == ["d_1", "m_3"]
    actual = np.r_[0.0, 0.0, 0.0, 0.16, 0.0, -0.04, -0.131e-5, 0.066e-5, -0.227e-5]
    assert implausible_warnings(actual, np.ones(9), ALL_NINE) == []
