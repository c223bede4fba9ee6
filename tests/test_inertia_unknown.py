"""The optional moment corrections dI11, dI33 (issue 9 section 5): one row pair of the table of unknowns.

The paper's caveat: alpha "does not allow for changes in the magnitude of the principal moments".
dI11 and dI33 (kg m^2) are added to the assumed main body's moments in v before the alpha rotation,
with dI22 = dI11 + dI33 as for a planar boom set; Table 1 actual minus assumed is (-59.8, +19.3, +74.5).
"""

import numpy as np
import pytest

from ggfit.estimation.fit import ALL_NINE, FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.shooting import MultipleShooting
from ggfit.experiment.twin import exact_readings
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.model.unknowns import NAMES, parse_unknowns, to_json
from ggfit.simulation.observe import simulate_record

CASE = CASES["I"]
INERTIA = parse_unknowns("alpha,d,m,inertia")
TRUE_CORRECTION = np.array(ACTUAL.inertia_kg_m2[0:3]) - np.array(ASSUMED.inertia_kg_m2[0:3])  # I11, I22, I33


def test_inertia_pair_is_optional_and_adds_planar_moments():
    assert INERTIA == (*ALL_NINE, NAMES.index("dI11"), NAMES.index("dI33"))
    assert fitting_model(CASE).n_unknowns == 9 and fitting_model(CASE, unknowns=INERTIA).n_unknowns == 12
    model = fitting_model(CASE, unknowns=INERTIA)
    params = np.zeros(12)
    base = np.array(model.mass_properties(0.0, np.zeros(8), params, 1.0)[0])
    params[10], params[11] = -59.8, 74.5
    moved = np.array(model.mass_properties(0.0, np.zeros(8), params, 1.0)[0])
    np.testing.assert_allclose(moved - base, np.diag([-59.8, -59.8 + 74.5, 74.5]), atol=1e-9)  # alpha = 0: b = v
    shown = to_json(params, 12)
    assert shown["inertia_kg_m2"] == [-59.8, 74.5] and shown["damper_bias_deg"] == [0.0]


@pytest.mark.slow
def test_noise_free_profile_has_its_minimum_near_the_actual_moments():
    """100 noise-free case I sun readings of Table 1 actual; the nine fitted at each (dI11, dI33) of a 3 x 3 grid.

    The lowest cost of the grid is at the actual pair, and the minimum of the quadratic through the nine costs
    lies within one nominal scale (10 kg m^2) of it (measured (-54.4, +76.9)): the other differences of the two
    satellites in Table 1 (products of inertia, boom angles) are left for alpha to absorb.
    """
    record, _ = simulate_record(ACTUAL, CASE, ("sun",), seed=1, count=100)
    readings = readings_from_record(record, ("sun",))
    values = exact_readings(readings, CASE)
    options = FitOptions(unknowns=ALL_NINE, method=MultipleShooting(tol=1e-10))
    fitter = Fitter(fitting_model(CASE, unknowns=INERTIA), readings, options)
    actual = TRUE_CORRECTION[[0, 2]]
    grid = [(actual[0] + a, actual[1] + b) for a in (-20.0, 0.0, 20.0) for b in (-20.0, 0.0, 20.0)]
    costs = []
    for d11, d33 in grid:
        guess = np.zeros(12)
        guess[10], guess[11] = d11, d33
        result = fitter.run(values=values, guess=guess, check=False)
        assert result.converged
        costs.append(result.cost)
    assert int(np.argmin(costs)) == 4  # the centre: the actual (-59.8, +74.5)
    x, y = np.array(grid).T
    c = np.linalg.lstsq(np.c_[np.ones(9), x, y, x * x, x * y, y * y], np.array(costs), rcond=None)[0]
    minimum = np.linalg.solve([[2 * c[3], c[4]], [c[4], 2 * c[5]]], -c[1:3])
    np.testing.assert_allclose(minimum, actual, atol=10.0)
