"""Tests of the sun sensor (Appendix A), the quantizers and their variances (Appendix B)."""

import casadi
import numpy as np
import pytest

from ggfit.model import instruments as ins
from ggfit.support.errors import GGFitError

SIGMA = ins.SIGMA_E_RAD


def _trapezoid(y, x):
    """Trapezoid rule (numpy's own is named differently across numpy 1 and 2)."""
    return np.sum((y[1:] + y[:-1]) * np.diff(x)) / 2


def _fibonacci_sphere(n):
    """n nearly uniform unit vectors (golden-angle spiral)."""
    k = np.arange(n) + 0.5
    z = 1.0 - 2.0 * k / n
    azimuth = np.pi * (1.0 + 5.0**0.5) * k
    r = np.sqrt(1.0 - z**2)
    return np.stack([r * np.cos(azimuth), r * np.sin(azimuth), z], axis=1)


def _field_grid(step_deg=0.5):
    """Head-frame directions on a polar grid out to the 64 deg edge of the field."""
    off = np.radians(np.arange(0.0, 64.0 + 1e-9, step_deg))
    off, azimuth = np.meshgrid(off, np.radians(np.arange(0.0, 360.0, 3.0)))
    return np.stack(
        [np.sin(off) * np.cos(azimuth), np.sin(off) * np.sin(azimuth), np.cos(off)], axis=-1
    ).reshape(-1, 3)


def _angles(s):
    return np.arctan2(s[:, 2], s[:, 0]), np.arctan2(s[:, 2], s[:, 1])


def test_head_frames_are_right_handed_and_as_specified():
    for frame in ins.HEAD_FRAMES:
        np.testing.assert_allclose(frame @ frame.T, np.eye(3), atol=1e-15)
        np.testing.assert_allclose(np.cross(frame[0], frame[1]), frame[2], atol=1e-15)
    c, s = np.cos(np.radians(120.0)), np.sin(np.radians(120.0))
    boresights = [[0, 0, -1], [-s, 0, -c], [s, 0, -c], [0, 1, 0], [0, -1, 0]]
    np.testing.assert_allclose(ins.HEAD_FRAMES[:, 2], boresights, atol=1e-15)
    np.testing.assert_allclose(ins.HEAD_FRAMES[:3, 1], [[0, 1, 0]] * 3, atol=1e-15)
    np.testing.assert_allclose(ins.HEAD_FRAMES[3:, 0], [[1, 0, 0]] * 2, atol=1e-15)


def test_simplified_a1_equals_printed_a1():
    angle_a, angle_b = _angles(_field_grid())
    simple = np.array(ins.alpha_beta(angle_a, angle_b))
    printed = np.array(ins.alpha_beta_a1(angle_a, angle_b))
    np.testing.assert_allclose(simple, printed, rtol=0, atol=1e-10)  # counts; both O(128) in doubles


def test_edge_of_field_reads_128_counts():
    edge = np.radians(90.0 - 64.0)
    alpha, beta = ins.alpha_beta(np.array([edge, np.pi - edge]), np.array([np.pi / 2] * 2))
    np.testing.assert_allclose(alpha, [128.0, -128.0], rtol=0, atol=1e-9)
    np.testing.assert_allclose(beta, [0.0, 0.0], rtol=0, atol=1e-9)


def test_a3_inverts_a1_exactly():
    angle_a, angle_b = _angles(_field_grid())
    back = ins.indicated_angles(*ins.alpha_beta(angle_a, angle_b))
    np.testing.assert_allclose(back, [angle_a, angle_b], rtol=0, atol=1e-12)  # rad


def test_round_trip_within_one_count_over_the_field():
    angle_a, angle_b = _angles(_field_grid())
    counts = ins.truncate_counts(np.array(ins.alpha_beta(angle_a, angle_b)))
    assert np.abs(counts).max() == 128
    (c1, w1), (c2, w2) = ins.count_bin(counts[0]), ins.count_bin(counts[1])
    jac = np.abs(ins.indicated_angle_jacobian(c1, c2))
    # Truth lies within half a bin of the centre in each count; 2 % covers the curvature in a bin.
    bound_a = 1.02 * (jac[:, 0, 0] * w1 + jac[:, 0, 1] * w2) / 2
    bound_b = 1.02 * (jac[:, 1, 0] * w1 + jac[:, 1, 1] * w2) / 2
    centred_a, centred_b = ins.centred_indicated_angles(*counts)
    assert np.all(np.abs(centred_a - angle_a) <= bound_a)
    assert np.all(np.abs(centred_b - angle_b) <= bound_b)
    raw_a, _raw_b = ins.indicated_angles(*counts)
    assert np.all(np.abs(raw_a - angle_a) <= 2 * bound_a)
    boresight_deg_per_count = np.degrees(-ins.indicated_angle_jacobian(0.5, 0.5)[0, 0])
    assert 0.45 < boresight_deg_per_count < 0.55  # the paper: "sensitivity of 0.5 deg per digit"


def test_truncation_and_bins():
    counts = ins.truncate_counts([-0.5, 0.99, -1.0, 5.7, -5.7, 128.7, 300.0])
    np.testing.assert_array_equal(counts, [0, 0, -1, 5, -5, 128, 128])
    centre, width = ins.count_bin([-3, 0, 4])
    np.testing.assert_array_equal(centre, [-3.5, 0.0, 4.5])
    np.testing.assert_array_equal(width, [1.0, 2.0, 1.0])


def test_jacobian_matches_finite_differences_and_corrected_a11():
    alpha, beta = np.array([40.5, -90.5, 3.5]), np.array([-20.5, 60.5, 0.5])
    jac = ins.indicated_angle_jacobian(alpha, beta)
    h = 1e-6
    for column, (da, db) in enumerate(((h, 0), (0, h))):
        plus = np.array(ins.indicated_angles(alpha + da, beta + db))
        minus = np.array(ins.indicated_angles(alpha - da, beta - db))
        # Central differences: truncation O(h^2) and rounding ~1e-16 / h, far below 1e-9 rad/count.
        np.testing.assert_allclose(jac[:, :, column].T, (plus - minus) / (2 * h), rtol=1e-6, atol=1e-9)
    angle_a, _angle_b = ins.indicated_angles(alpha, beta)
    k, lsq = ins.RETICLE_K, ins.L_COUNTS**2
    a11_a_alpha = -(lsq - k * beta**2) * np.cos(angle_a) ** 3 / (alpha**3 * np.sin(angle_a))
    a11_a_beta = -beta * k * np.cos(angle_a) ** 3 / (alpha**2 * np.sin(angle_a))
    np.testing.assert_allclose(jac[:, 0, 0], a11_a_alpha, rtol=1e-12)
    np.testing.assert_allclose(jac[:, 0, 1], a11_a_beta, rtol=1e-12)


def test_heads_cover_the_sphere_and_nearest_is_read():
    sun = _fibonacci_sphere(20000)
    head, in_view = ins.select_head(sun)
    assert in_view.all()
    c, s = np.cos(np.radians(120.0)), np.sin(np.radians(120.0))
    boresights = np.array([[0, 0, -1], [-s, 0, -c], [s, 0, -c], [0, 1, 0], [0, -1, 0]])
    angles = np.arccos(np.clip(sun @ boresights.T, -1, 1))
    np.testing.assert_array_equal(head, np.argmin(angles, axis=1) + 1)
    assert np.degrees(angles.min(axis=1).max()) < 64.0
    assert np.degrees(angles.min(axis=1).max()) > 63.0  # worst gap is arctan-geometry 63.43 deg


def test_b4_is_the_variance_of_the_b1_density():
    p, s = 1.0, 0.3
    x = np.linspace(-p / 2 - 12 * s, p / 2 + 12 * s, 400001)
    tail = np.exp(-((np.abs(x) - p / 2) ** 2) / (2 * s**2))
    density = np.where(np.abs(x) <= p / 2, 1.0, tail)
    density /= _trapezoid(density, x)
    assert _trapezoid(x**2 * density, x) == pytest.approx(ins.boundary_error_variance(p, s), rel=1e-8)
    assert ins.boundary_error_variance(p, 0.0) == pytest.approx(p**2 / 12)
    assert ins.boundary_error_variance(0.0, s) == pytest.approx(s**2)


@pytest.mark.parametrize("quantum", [ins.HORIZON_QUANTUM_RAD, ins.DAMPER_QUANTUM_RAD])
def test_quantizer_variance_against_monte_carlo(quantum):
    rng = np.random.default_rng(20240601)
    n = 200_000
    truth = rng.uniform(-quantum / 2, quantum / 2, n) + 3 * quantum
    reading = quantum * ins.quantized_counts(truth, quantum, rng.normal(0, SIGMA, n))
    squared = (reading - truth) ** 2
    empirical, standard_error = squared.mean(), squared.std() / np.sqrt(n)
    assert abs(empirical - ins.uniform_normal_variance(quantum, SIGMA)) < 4 * standard_error
    # The paper's (B4) overstates this simulation's error variance (by 44 % at q = 1 deg, 24 % at 2 deg).
    assert ins.boundary_error_variance(quantum, SIGMA) > empirical + 50 * standard_error


def test_sun_variance_against_monte_carlo():
    rng = np.random.default_rng(7)
    n = 200_000
    # True directions spread uniformly over 10 x 10 whole counts near A ~ 60 deg, B ~ 78 deg.
    angle_a, angle_b = ins.indicated_angles(rng.uniform(55.0, 65.0, n), rng.uniform(25.0, 35.0, n))
    counts = ins.sun_counts(angle_a, angle_b, rng.normal(0, SIGMA, (n, 2)))
    centred = ins.centred_indicated_angles(*counts)
    empirical = [np.mean((centred[0] - angle_a) ** 2), np.mean((centred[1] - angle_b) ** 2)]
    exact = ins.sun_variances(*counts, count_variance=ins.uniform_normal_variance)
    # 2 %: sampling error ~0.4 %, and (A10) drops the A-B noise coupling (~0.5 % here, ~5 % near a corner).
    np.testing.assert_allclose(empirical, [exact[0].mean(), exact[1].mean()], rtol=0.02)
    paper = ins.sun_variances(*counts)
    assert np.all(np.array([paper[0].mean(), paper[1].mean()]) > 1.3 * np.array(empirical))


def test_numpy_and_casadi_sun_angles_agree():
    rng = np.random.default_rng(3)
    sun = rng.normal(size=(200, 3))
    sun /= np.linalg.norm(sun, axis=1, keepdims=True)
    x = casadi.SX.sym("sun_b", 3)
    for head in ins.HEADS:
        symbolic = casadi.Function("angles", [x], list(ins.sun_angles_symbolic(x, head)))
        predicted = np.array([np.array(symbolic(v), dtype=float).ravel() for v in sun])
        np.testing.assert_allclose(predicted.T, ins.sun_angles(sun, np.full(200, head)), rtol=0, atol=1e-12)
    phi, theta = casadi.SX.sym("phi"), casadi.SX.sym("theta")
    horizon = casadi.Function("horizon", [phi, theta], list(ins.horizon_symbolic(phi, theta)))
    assert [float(v) for v in horizon(0.1, -0.2)] == [0.1, -0.2]
    assert float(casadi.Function("damper", [phi], [ins.damper_symbolic(phi)])(0.3)) == 0.3


def test_bad_head_is_refused():
    with pytest.raises(GGFitError, match="head"):
        ins.head_frame(6)


def _inputs(n=60):
    rng = np.random.default_rng(11)
    time_s = np.arange(n) * 60.0
    sun = rng.normal(size=(n, 3))
    sun /= np.linalg.norm(sun, axis=1, keepdims=True)
    in_sun = np.arange(n) % 4 != 0
    return time_s, sun, in_sun, rng.normal(0, 0.05, n), rng.normal(0, 0.05, n), rng.normal(0, 0.3, n)


def test_simulate_readings_rows():
    time_s, sun, in_sun, phi, theta, delta = _inputs()
    rows = ins.simulate_readings(time_s, sun, in_sun, phi, theta, delta, ins.PAPER_INSTRUMENTS, np.random.default_rng(5))
    again = ins.simulate_readings(time_s, sun, in_sun, phi, theta, delta, ins.PAPER_INSTRUMENTS, np.random.default_rng(5))
    for name in rows.dtype.names:
        np.testing.assert_array_equal(rows[name], again[name])
    assert np.all(np.diff(rows["time_s"]) >= 0)
    sun_rows, horizon, damper = (rows[rows["instrument"] == name] for name in ins.PAPER_INSTRUMENTS)
    np.testing.assert_array_equal(sun_rows["time_s"], time_s[in_sun])
    np.testing.assert_array_equal(sun_rows["head"], ins.select_head(sun[in_sun])[0])
    assert np.all(np.abs(sun_rows["angle_1_rad"] - ins.sun_angles(sun[in_sun], sun_rows["head"])[0]) < np.radians(1.0))
    np.testing.assert_allclose(horizon["angle_1_rad"], ins.HORIZON_QUANTUM_RAD * horizon["count_1"], rtol=0, atol=1e-15)
    assert np.all(np.abs(horizon["angle_2_rad"] - theta) <= ins.HORIZON_QUANTUM_RAD / 2 + 5 * SIGMA)
    assert np.all(np.abs(damper["angle_1_rad"] - delta) <= ins.DAMPER_QUANTUM_RAD / 2 + 5 * SIGMA)
    assert np.isnan(damper["angle_2_rad"]).all() and np.isnan(damper["count_2"]).all()
    assert np.all(rows["variance_1_rad2"] > 0) and (sun_rows["variance_2_rad2"] > 0).all()
    assert damper["variance_1_rad2"][0] == pytest.approx(ins.boundary_error_variance(ins.DAMPER_QUANTUM_RAD, SIGMA))


def test_simulate_readings_refuses_unknown_instrument():
    with pytest.raises(GGFitError, match="instruments"):
        ins.simulate_readings(*_inputs(), ("sun", "star"), np.random.default_rng(0))


def test_simulate_readings_with_exact_variances():
    time_s, sun, in_sun, phi, theta, delta = _inputs()
    rng = np.random.default_rng(5)
    exact = ins.uniform_normal_variance
    rows = ins.simulate_readings(time_s, sun, in_sun, phi, theta, delta, ("horizon",), rng, count_variance=exact)
    expected = ins.HORIZON_QUANTUM_RAD**2 / 12 + SIGMA**2
    np.testing.assert_allclose(rows["variance_1_rad2"], expected, rtol=1e-15)
    assert set(rows["instrument"]) == {"horizon"}
