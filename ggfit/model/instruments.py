"""The instruments of TN D-5592: sun sensor heads, horizon scanner, damper angle indicator; and a magnetometer.

Appendix A (eqs. A1-A3, A10) and Appendix B (eq. B4), with the "Simulation" section's error model: a
normal error sigma_e is added to the exact reading before it is quantized. Angles in rad, variances in rad^2.
Beyond the paper, a three-axis magnetometer reads B_b plus white noise, one row per axis (head 1, 2, 3:
b1, b2, b3) in counts of 1 nT, riding in the angle slots as radians(nT) (`nt_slot`): a record's deg
columns then hold nT, its variance columns nT^2.
"""

from collections.abc import Callable
from dataclasses import dataclass

import casadi
import numpy as np

from ggfit.model.constants import (
    DAMPER_QUANTUM_DEG,
    HORIZON_QUANTUM_DEG,
    QUARTZ_INDEX,
    SIGMA_E_DEG,
    SUN_COUNT_MAX,
    SUN_SENSOR_FOV_DEG,
)
from ggfit.support.errors import GGFitError

SUN = "sun"
HORIZON = "horizon"
DAMPER = "damper"
MAGNETOMETER = "magnetometer"
MAGNETOMETER_AXES = (1, 2, 3)  # b1, b2, b3
MAGNETOMETER_SIGMA_NT = 100.0  # white noise per axis, a typical fluxgate or AMR sensor in orbit
MAGNETOMETER_COUNT_MAX = 100000  # counts of 1 nT: |B| < 65000 nT anywhere in low orbit
HEADS = (1, 2, 3, 4, 5)  # Appendix A: three heads in the b1-b3 plane, two along +-b2

SIGMA_E_RAD = np.radians(SIGMA_E_DEG)
HORIZON_QUANTUM_RAD = np.radians(HORIZON_QUANTUM_DEG)
DAMPER_QUANTUM_RAD = np.radians(DAMPER_QUANTUM_DEG)
FOV_RAD = np.radians(SUN_SENSOR_FOV_DEG)
RETICLE_R = 1.0 / QUARTZ_INDEX  # eq. (A1): R, reciprocal of the reticle's index
RETICLE_K = 1.0 - RETICLE_R**2  # the (1 - R^2) of eqs. (A1), (A3)
L_COUNTS = SUN_COUNT_MAX * np.sqrt(1.0 - RETICLE_R**2 * np.sin(FOV_RAD) ** 2) / np.sin(FOV_RAD)  # (A1)

READING_DTYPE = np.dtype([("time_s", "f8"), ("instrument", "U12"), ("head", "i8"), ("count_1", "f8"), ("count_2", "f8"),
                          ("angle_1_rad", "f8"), ("angle_2_rad", "f8"), ("variance_1_rad2", "f8"),
                          ("variance_2_rad2", "f8")])


def _head_frames():
    """Rows (x_h, y_h, z_h) in b of heads 1..5; z_h is the boresight (Appendix A)."""
    b1, b2 = np.eye(3)[0], np.eye(3)[1]
    frames = []
    for rotation in np.radians([0.0, 120.0, -120.0]):
        z = np.array([-np.sin(rotation), 0.0, -np.cos(rotation)])  # -b3 turned about b2
        frames.append((np.cross(b2, z), b2, z))
    for z in (b2, -b2):
        frames.append((b1, np.cross(z, b1), z))
    frames = np.array(frames)
    frames.setflags(write=False)
    return frames


HEAD_FRAMES = _head_frames()


def head_frame(head):
    """The (3, 3) rows (x_h, y_h, z_h) in b of sun sensor head 1..5."""
    if head not in HEADS:
        raise GGFitError(f"sun sensor head must be one of 1..5, not {head!r}")
    return HEAD_FRAMES[int(head) - 1]


def select_head(sun_b):
    """Head read for sun directions (N, 3) in b, and whether inside its 64 deg cone: Appendix A, "the reading is
    selected from the sensor for which the sun is more nearly centered in the field of view"."""
    sun_b = np.atleast_2d(np.asarray(sun_b, dtype=float))
    unit = sun_b / np.linalg.norm(sun_b, axis=1, keepdims=True)
    cosines = unit @ HEAD_FRAMES[:, 2, :].T
    nearest = np.argmax(cosines, axis=1)
    in_view = cosines[np.arange(len(unit)), nearest] >= np.cos(FOV_RAD)
    return nearest + 1, in_view


def sun_angles(sun_b, head):
    """True angles A, B (rad) of the sun (N, 3) in b for heads (N,): cot A = sx/sz, cot B = sy/sz in the head."""
    s = np.einsum("...ij,...j->...i", HEAD_FRAMES[np.asarray(head) - 1], np.asarray(sun_b, dtype=float))
    return np.arctan2(s[..., 2], s[..., 0]), np.arctan2(s[..., 2], s[..., 1])


def direction_from_angles(angle_a, angle_b):
    """Unit sun vector in head coordinates with angles A, B in (0, pi): proportional to (cot A, cot B, 1)."""
    s = np.stack([np.cos(angle_a) * np.sin(angle_b), np.sin(angle_a) * np.cos(angle_b),
                  np.sin(angle_a) * np.sin(angle_b)], axis=-1)
    return s / np.linalg.norm(s, axis=-1, keepdims=True)


def alpha_beta(angle_a, angle_b):
    """Eq. (A1) simplified: alpha = L sx / sqrt(1 - R^2 (sx^2 + sy^2)), beta likewise with sy. The scan prints a
    leading minus in (A1); (A3) inverts (A1) only without it, so it is dropped."""
    s = direction_from_angles(angle_a, angle_b)
    root = np.sqrt(1.0 - RETICLE_R**2 * (s[..., 0] ** 2 + s[..., 1] ** 2))
    return L_COUNTS * s[..., 0] / root, L_COUNTS * s[..., 1] / root


def alpha_beta_a1(angle_a, angle_b):
    """Eq. (A1) as printed (without its leading minus, see `alpha_beta`)."""

    def one(a, b):
        cot_b = np.cos(b) / np.sin(b)
        root = np.sqrt(1.0 - RETICLE_R**2 * np.cos(a) ** 2 + RETICLE_K * cot_b**2 * np.sin(a) ** 2)
        return L_COUNTS * np.cos(a) / root

    return one(angle_a, angle_b), one(angle_b, angle_a)


def truncate_counts(alpha):
    """Eq. (A2): E = n sgn(alpha), n <= |alpha| < n + 1, clipped to -128..128."""
    return np.clip(np.trunc(alpha), -SUN_COUNT_MAX, SUN_COUNT_MAX).astype(np.int64)


def count_bin(count):
    """Centre and width (counts) of the alpha interval that (A2) maps to the count E: [E, E + sgn E) for
    E != 0 (centre E + sgn(E)/2, width 1), (-1, 1) for E = 0 (width 2)."""
    count = np.asarray(count, dtype=float)
    centre = count + 0.5 * np.sign(count)
    width = np.where(count == 0, 2.0, 1.0)
    return centre, width


def indicated_angles(count_1, count_2):
    """Eq. (A3): A0 = arccot(E1 / sqrt(L^2 - (1 - R^2)(E1^2 + E2^2))), B0 likewise (rad), as atan2 in (0, pi);
    the root clamped at zero for counts no direction produces. Raw counts (the paper's) or bin centres."""
    count_1, count_2 = np.asarray(count_1, dtype=float), np.asarray(count_2, dtype=float)
    root = _a3_root(count_1, count_2)
    return np.arctan2(root, count_1), np.arctan2(root, count_2)


def centred_indicated_angles(count_1, count_2):
    """ggfit's indicated angles: (A3) at the centres of the count bins, since (A2) truncates."""
    return indicated_angles(count_bin(count_1)[0], count_bin(count_2)[0])


def _a3_root(alpha, beta):
    return np.sqrt(np.maximum(L_COUNTS**2 - RETICLE_K * (alpha**2 + beta**2), 0.0))


def indicated_angle_jacobian(alpha, beta):
    """Partials of (A3), the smooth inverse of (A1), at (alpha, beta): array (..., 2, 2) rad/count.

    Rows (A, B), columns (alpha, beta). With D the root of (A3) and k = 1 - R^2:
    dA/dalpha = -(k alpha^2 + D^2) / (D (alpha^2 + D^2)), dA/dbeta = -k alpha beta / (D (alpha^2 + D^2)).
    These equal the scan's (A11) once its "-L^2 - (1-N^2) beta^2" is read -(L^2 - (1-R^2) beta^2)
    with N = R; (A11) as printed is not used.
    """
    alpha, beta = np.asarray(alpha, dtype=float), np.asarray(beta, dtype=float)
    root = _a3_root(alpha, beta)
    over_a = 1.0 / (root * (alpha**2 + root**2))
    over_b = 1.0 / (root * (beta**2 + root**2))
    cross = -RETICLE_K * alpha * beta
    return np.stack([np.stack([-(RETICLE_K * alpha**2 + root**2) * over_a, cross * over_a], axis=-1),
                     np.stack([cross * over_b, -(RETICLE_K * beta**2 + root**2) * over_b], axis=-1)], axis=-2)


def boundary_error_variance(width, sigma_n):
    """Eq. (B4): variance of a digital reading whose bin edges carry normal errors sigma_n.

    sigma^2 = (p^3/12 + (p^2/4) sqrt(2 pi) s + 2 p s^2 + sqrt(2 pi) s^3) / (p + s sqrt(2 pi)),
    p the bin width and s = sigma_n in the same units. The scan prints "2 sigma_n^2" in the
    numerator; (B3) shows it is 2 p sigma_n^2.
    """
    p, s = np.asarray(width, dtype=float), np.asarray(sigma_n, dtype=float)
    root_2pi = np.sqrt(2.0 * np.pi)
    numerator = p**3 / 12.0 + p**2 / 4.0 * root_2pi * s + 2.0 * p * s**2 + root_2pi * s**3
    return numerator / (p + s * root_2pi)


def uniform_normal_variance(width, sigma_n):
    """Variance p^2/12 + s^2 of (bin centre - truth) under the paper's own simulation (uniform truth, normal noise
    added before quantizing); not in the paper, (B4) exceeds it at first order in s/p."""
    return np.asarray(width, dtype=float) ** 2 / 12.0 + np.asarray(sigma_n, dtype=float) ** 2


def sun_variances(count_1, count_2, sigma_e_rad=SIGMA_E_RAD, count_variance=boundary_error_variance):
    """Variances (rad^2) of the centred indicated angles A0, B0: eq. (A10) on (B4) count variances.

    The count noise is sigma_e |dalpha/dA| (E1), |dbeta/dB| (E2) at the bin centre, its variance
    count_variance(bin width, noise); (A10) carries it to angles by the partials of (A3) there.
    """
    (centre_1, width_1), (centre_2, width_2) = count_bin(count_1), count_bin(count_2)
    to_angles = indicated_angle_jacobian(centre_1, centre_2)
    to_counts = np.linalg.inv(to_angles)
    var_1 = count_variance(width_1, sigma_e_rad * np.abs(to_counts[..., 0, 0]))
    var_2 = count_variance(width_2, sigma_e_rad * np.abs(to_counts[..., 1, 1]))
    var_a = to_angles[..., 0, 0] ** 2 * var_1 + to_angles[..., 0, 1] ** 2 * var_2
    var_b = to_angles[..., 1, 0] ** 2 * var_1 + to_angles[..., 1, 1] ** 2 * var_2
    return var_a, var_b


def sun_counts(angle_a, angle_b, noise_rad):
    """Counts E1, E2 of eqs. (A1)-(A2) after adding noise (..., 2) rad to the true A and B."""
    alpha, beta = alpha_beta(angle_a + noise_rad[..., 0], angle_b + noise_rad[..., 1])
    return truncate_counts(alpha), truncate_counts(beta)


def quantized_counts(value_rad, quantum_rad, noise_rad):
    """Counts of the horizon scanner or damper indicator: round((x + noise) / q); reading q * count."""
    return np.round((np.asarray(value_rad) + noise_rad) / quantum_rad).astype(np.int64)


def sun_angles_symbolic(sun_b, head):
    """CasADi true angles A, B (rad) of a sun 3-vector in b for head 1..5: the head the record says was read, so
    predictions stay smooth across switches."""
    s = casadi.mtimes(casadi.DM(head_frame(head)), sun_b)
    return casadi.atan2(s[2], s[0]), casadi.atan2(s[2], s[1])


def horizon_symbolic(phi, theta):
    """CasADi horizon scanner prediction: it reads roll phi and pitch theta exactly (rad)."""
    return phi, theta


def damper_symbolic(delta):
    """CasADi damper angle indicator prediction: it reads the damper angle delta (rad)."""
    return delta


def nt_slot(value_nt):
    """A magnetometer value (nT, or nT^2 twice for a variance) in the readings' rad slot: radians(nT)."""
    return np.radians(value_nt)


def magnetometer_symbolic(field_b, head):
    """CasADi magnetometer prediction: the field's component along b_head, as radians(nT) (`nt_slot`)."""
    return field_b[int(head) - 1] * (1e9 * np.pi / 180.0)


def _magnetometer_rows(time_s, seen, noise_nt, sigma_e_rad, count_variance):
    """One row per axis and time: round(1e9 B_b + noise) counts of 1 nT; variance sigma^2 + 1/12 nT^2."""
    field_nt = 1e9 * np.asarray(seen["field_b"], dtype=float)
    parts = []
    nan = np.full(len(time_s), np.nan)
    variance = np.full(len(time_s), nt_slot(nt_slot(MAGNETOMETER_SIGMA_NT**2 + 1.0 / 12.0)))
    for k in MAGNETOMETER_AXES:
        bias_nt = np.degrees(seen.get("biases", {}).get((MAGNETOMETER, k, 0), 0.0))  # nt_slot undone
        counts = np.round(field_nt[:, k - 1] + noise_nt[:, k - 1] + bias_nt).astype(np.int64)
        parts.append(_rows(time_s, MAGNETOMETER, k, [counts, nan], [nt_slot(counts.astype(float)), nan],
                           [variance, nan]))
    return np.concatenate(parts)


def _rows(time_s, instrument, head, counts, angles, variances):
    rows = np.zeros(len(time_s), dtype=READING_DTYPE)
    rows["time_s"], rows["instrument"], rows["head"] = time_s, instrument, head
    for i in range(2):
        rows[f"count_{i + 1}"] = counts[i]
        rows[f"angle_{i + 1}_rad"] = angles[i]
        rows[f"variance_{i + 1}_rad2"] = variances[i]
    return rows


def _sun_rows(time_s, seen, noise_rad, sigma_e_rad, count_variance):
    sun_b = seen["sun_b"]
    head, in_view = select_head(sun_b)
    lit = np.asarray(seen["in_sun"], dtype=bool) & in_view
    angle_a, angle_b = sun_angles(sun_b[lit], head[lit])
    biases = seen.get("biases", {})
    bias = np.array([[biases.get((SUN, int(h), c), 0.0) for c in range(2)] for h in head[lit]]).reshape(-1, 2)
    counts = sun_counts(angle_a, angle_b, noise_rad[lit] + bias)
    return _rows(time_s[lit], SUN, head[lit], counts, centred_indicated_angles(*counts),
                 sun_variances(*counts, sigma_e_rad=sigma_e_rad, count_variance=count_variance))


def _quantized_reader(name, states, quantum_rad):
    """Rows of an instrument that reads the states `states` (indices into x) in steps of quantum_rad."""

    def read(time_s, seen, noise_rad, sigma_e_rad, count_variance):
        biases = seen.get("biases", {})
        counts = [quantized_counts(seen["x"][:, k], quantum_rad, noise_rad[:, i] + biases.get((name, 0, i), 0.0))
                  for i, k in enumerate(states)]
        variance = np.full(len(time_s), count_variance(quantum_rad, sigma_e_rad))
        pad = [np.full(len(time_s), np.nan)] * (2 - len(counts))
        angles = [quantum_rad * c for c in counts] + pad
        return _rows(time_s, name, 0, counts + pad, angles, [variance] * len(counts) + pad)

    return read


@dataclass(frozen=True)
class Instrument:
    """One instrument: what a record row of it holds, how it is simulated and how it is predicted.

    read(time_s, seen, noise (N, 2), sigma_e, count_variance) -> READING_DTYPE rows, seen = {"sun_b", "in_sun",
    "x", "field_b"}; predict(sun_b, x, head, field_b (T)) -> the CasADi prediction (rad) of the row's values.
    """

    name: str
    heads: tuple  # head numbers a row may carry (0: the instrument has one)
    values: int  # readings per row, 1 or 2 (the second's columns empty on a one-valued row)
    count_max: int  # |count| at most, in a record
    read: Callable
    predict: Callable
    labels: tuple = ()  # a name per value, for its bias in the consider covariance (consider.py)


INSTRUMENTS = {
    SUN: Instrument(SUN, HEADS, 2, SUN_COUNT_MAX, _sun_rows,
                    lambda sun_b, x, head, field_b: casadi.vertcat(*sun_angles_symbolic(sun_b, head)), ("A", "B")),
    HORIZON: Instrument(HORIZON, (0,), 2, SUN_COUNT_MAX, _quantized_reader(HORIZON, (0, 1), HORIZON_QUANTUM_RAD),
                        lambda sun_b, x, head, field_b: casadi.vertcat(*horizon_symbolic(x[0], x[1])),
                        ("roll", "pitch")),
    DAMPER: Instrument(DAMPER, (0,), 1, SUN_COUNT_MAX, _quantized_reader(DAMPER, (6,), DAMPER_QUANTUM_RAD),
                       lambda sun_b, x, head, field_b: damper_symbolic(x[6]), ("angle",)),
    MAGNETOMETER: Instrument(MAGNETOMETER, MAGNETOMETER_AXES, 1, MAGNETOMETER_COUNT_MAX, _magnetometer_rows,
                             lambda sun_b, x, head, field_b: magnetometer_symbolic(field_b, head), ("B",)),
}  # the record's count columns hold -128..128 (eq. A2) for the paper's instruments, nT for the magnetometer
PAPER_INSTRUMENTS = (SUN, HORIZON, DAMPER)  # what a record holds unless told otherwise


def parse_instruments(text: str, option: str = "--instruments") -> tuple:
    """'sun,damper' -> ("sun", "damper"): distinct names of the registry."""
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    bad = [n for n in names if n not in INSTRUMENTS]
    if bad or not names or len(set(names)) != len(names):
        raise GGFitError(f"{option}: expected distinct names from {', '.join(INSTRUMENTS)}, got {text!r}")
    return names


def simulate_readings(time_s, sun_b, in_sun, phi, theta, delta, instruments, rng, sigma_e_rad=SIGMA_E_RAD,
                      count_variance=boundary_error_variance, field_b=None, biases=None):
    """Readings at times (N,) as a READING_DTYPE array, sorted by time, then in registry order.

    sun_b (N, 3) is the sun unit vector in b, in_sun (N,) False in shadow; phi, theta, delta (N,) rad;
    field_b (N, 3) the field in b (T), needed by the magnetometer.
    biases: {(instrument, head, value index): bias} (rad; radians(nT) for the magnetometer), added with the
    noise before quantizing (the consider analysis's bias rows); None or a missing key: no bias, as in the paper.
    Noise is drawn for every time and instrument in a fixed order, read or not, so a seed fixes the whole
    record. count_variance(bin width, noise): (B4) by default, `uniform_normal_variance` the exact one.
    """
    unknown = sorted(set(instruments) - set(INSTRUMENTS))
    if unknown or not instruments:
        raise GGFitError(f"instruments must be a non-empty subset of {', '.join(INSTRUMENTS)}; got {unknown}")
    if MAGNETOMETER in instruments and field_b is None:
        raise GGFitError("the magnetometer reads the field in b: give field_b")
    time_s = np.asarray(time_s, dtype=float)
    n = len(time_s)
    noise = {name: rng.normal(0.0, sigma_e_rad, size=(n, 2)) for name in INSTRUMENTS if name != MAGNETOMETER}
    noise[MAGNETOMETER] = rng.normal(0.0, MAGNETOMETER_SIGMA_NT, size=(n, 3))  # drawn last: older records keep theirs
    x = np.zeros((n, 8))
    x[:, 0], x[:, 1], x[:, 6] = phi, theta, delta
    seen = {"sun_b": np.asarray(sun_b, dtype=float).reshape(n, 3) if SUN in instruments else None, "in_sun": in_sun,
            "x": x, "field_b": None if field_b is None else np.asarray(field_b, dtype=float).reshape(n, 3),
            "biases": dict(biases or {})}
    parts = [spec.read(time_s, seen, noise[name], sigma_e_rad, count_variance)
             for name, spec in INSTRUMENTS.items() if name in instruments]
    rows = np.concatenate(parts)
    return rows[np.argsort(rows["time_s"], kind="stable")]
