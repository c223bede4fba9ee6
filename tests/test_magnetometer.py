"""The three-axis magnetometer: its readings, variances and record rows, its consider biases, a noise-free twin."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ggfit.estimation.consider import considered_quantities
from ggfit.estimation.fit import FitOptions, Fitter, fitting_model
from ggfit.estimation.measurements import readings_from_record
from ggfit.estimation.shooting import MultipleShooting
from ggfit.io.record import read_record, write_record
from ggfit.model import instruments as inst
from ggfit.model.cases import CASES
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.model.unknowns import PAPER_SCALES
from ggfit.simulation.observe import field_in_body, simulate_record

CASE = CASES["I"]
P_TRUE = np.array([np.radians(0.05), np.radians(0.2), np.radians(0.3), 0.1, -0.05, 0.08, -1.3e-6, 0.7e-6, -2.3e-6])
FAST = MultipleShooting(settle_orbits=12.0)


@pytest.fixture(scope="module")
def observed():
    return simulate_record(ACTUAL, CASE, ("sun", inst.MAGNETOMETER), seed=4, count=60)


def test_readings_are_the_field_in_body_plus_noise(observed, tmp_path):
    """Rows per axis in nT: within 5 sigma (500 nT) of 1e9 C_bi B_i, scatter about 100 nT; the sun rows untouched."""
    record, truth = observed
    rows = record.instrument == inst.MAGNETOMETER
    assert np.sum(rows) == 3 * len(truth.t_s)
    field_nt = 1e9 * field_in_body(ACTUAL, CASE, truth)
    axis = record.head[rows] - 1
    at = np.searchsorted(truth.t_s, record.time_s[rows])
    error = record.angle_1_deg[rows] - field_nt[at, axis]
    assert np.max(np.abs(error)) < 5.0 * inst.MAGNETOMETER_SIGMA_NT
    assert 70.0 < np.std(error) < 130.0  # 180 draws of 100 nT: the sample sd within 30 %
    assert np.allclose(record.variance_1_deg2[rows], inst.MAGNETOMETER_SIGMA_NT**2 + 1.0 / 12.0)
    assert np.all(np.isnan(record.angle_2_deg[rows]))
    sun_only, _ = simulate_record(ACTUAL, CASE, ("sun",), seed=4, count=60)
    sun = record.instrument == inst.SUN
    assert np.array_equal(record.angle_1_deg[sun], sun_only.angle_1_deg)  # noise drawn after the paper's
    path = tmp_path / "record.csv"
    write_record(record, path)
    back = read_record(path)
    assert np.array_equal(back.angle_1_deg[rows], record.angle_1_deg[rows])


def test_considered_biases_per_axis(observed):
    readings = readings_from_record(observed[0], (inst.MAGNETOMETER,))
    biases = [q for q in considered_quantities(ASSUMED, tuple(range(9)), [readings]) if q.bias is not None]
    assert [q.name for q in biases] == ["bias_magnetometer_1_B", "bias_magnetometer_2_B", "bias_magnetometer_3_B"]
    assert all(q.unit == "nT" and q.sigma * q.factor == pytest.approx(300.0) for q in biases)


def test_noise_free_twin_with_the_magnetometer_alone(observed):
    """The magnetometer alone, noise-free, from a guess 3-5 scales off: the unknowns to 1e-6 of their scales.

    The field in b depends on the whole attitude, so alpha and m are seen directly and d through the
    attitude's response to the solar torque; the readings are matched to round-off (1e-12 of 1e4 nT).
    """
    readings = readings_from_record(observed[0], (inst.MAGNETOMETER,))
    fitter = Fitter(fitting_model(CASE), readings, FitOptions(method=replace(FAST, tol=1e-12)))
    values = fitter.records[0].predicted(P_TRUE)
    guess = P_TRUE + np.array([3, -4, 5, 3, -3, 4, 3, -3, 5]) * PAPER_SCALES
    result = fitter.run(values=values, guess=guess)
    assert result.converged
    np.testing.assert_allclose((result.params - P_TRUE) / PAPER_SCALES, 0.0, atol=1e-6)


def test_a_magnetometer_record_passes_the_record_checks(observed, tmp_path):
    """Written, read back and checked as `ggfit fit --observations` does: counts of 1 nT agree with the values."""
    from ggfit.io.record_checks import RecordLimits, check_record_for_fit

    path = tmp_path / "record.csv"
    write_record(observed[0], path)
    check_record_for_fit(read_record(path), str(path), CASE, 9, ("sun", inst.MAGNETOMETER), RecordLimits())
