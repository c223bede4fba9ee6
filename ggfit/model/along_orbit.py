"""The environment along a non-circular orbit, tabulated once and read by the model as smooth functions of time.

What the torques need that depends on time only (C_oi, the frame's rate in o, 3 mu / r^3, r_i and
B_i) is computed on a uniform grid from the orbit's source (orbit.py) and entered as one cubic
B-spline `casadi.interpolant` of 18 columns, so the model stays an SX function of (t, x, p) for the
truth and the fit alike. The paper's circular orbit comes here only for a dated case's full field
(`field_table`: a map of the Earth-fixed field on the orbit's sphere).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ggfit.model import constants as c
from ggfit.model import environment as env
from ggfit.model import orbit as orbits
from ggfit.model.cases import Case
from ggfit.support.model_cache import Memo

# 60 s knots: the cubic spline's error (5/384)(n h)^4 is 1.2e-7 rad of the frame at 1400 km (n = 9.2e-4 rad/s),
# 1 m of position; measured against the source in tests/test_orbit.py
TABLE_STEP_S = 60.0
TABLE_SPAN_S = orbits.TABLE_SPAN_S
COLUMNS = 18  # C_oi by rows (9), rate o2 and o3 (2), 3 mu / r^3 (1), r_i (3), B_i (3)
TABLES = 8  # tables kept per process


@dataclass(frozen=True, eq=False)
class AlongOrbit:
    """The tabulated environment of one case: grid t_s (s), values (N, 18), and their B-spline `table`."""

    t_s: np.ndarray
    values: np.ndarray
    table: ca.Function  # t -> the 18 columns

    def at(self, t):
        """(C_oi 3x3, rate of o in o (3), 3 mu / r^3, r_i (3), B_i (3)) at t (SX, MX or a number)."""
        return self.unpack(self.table(t))

    @staticmethod
    def unpack(e):
        """The 18 columns e as (C_oi 3x3, rate of o in o (3), 3 mu / r^3, r_i (3), B_i (3))."""
        c_oi = ca.vertcat(e[0:3].T, e[3:6].T, e[6:9].T)
        return c_oi, ca.vertcat(0.0, e[9], e[10]), e[11], e[12:15], e[15:18]


def table_span_s(case: Case) -> tuple[float, float]:
    """The table's time span: the case's (TABLE_SPAN_S unless a propagation widened it), within an ephemeris's rows
    less the step of the frame's rate (orbit.frame_and_rate reads the velocity that far either side)."""
    span = case.table_span_s or TABLE_SPAN_S
    source = orbits.source_of(case)
    if isinstance(source, orbits.Ephemeris):
        t0, t1 = source.span_s
        return max(span[0], t0 + orbits.ACCELERATION_STEP_S), min(span[1], t1 - orbits.ACCELERATION_STEP_S)
    return span


def covering(case: Case, t0: float, t1: float) -> Case:
    """The case with its table widened, in whole days, to cover t0..t1 (s) if a non-circular orbit's does not (its
    model is another, compiled once); the case itself otherwise. An ephemeris still ends at its rows."""
    span = case.table_span_s or TABLE_SPAN_S
    if case.circular or (span[0] <= t0 and t1 <= span[1]):
        return case
    day = 86400.0
    return replace(case, table_span_s=(min(span[0], math.floor(t0 / day) * day), max(span[1], math.ceil(t1 / day) * day)))


def tabulate(case: Case, t_s: np.ndarray) -> np.ndarray:
    """The 18 columns at times t_s, from the orbit's source and the environment's field."""
    source = orbits.source_of(case)
    r, _ = source.state(t_s)
    c_oi, rate = orbits.frame_and_rate(source, t_s)
    radius = np.linalg.norm(r, axis=1)
    field = field_along(case, t_s, r)
    gg = 3.0 * c.MU_EARTH_M3_S2 / radius**3
    return np.column_stack([c_oi.reshape(-1, 9), rate[:, 1:3], gg, r, field])


def field_along(case: Case, t_s, r_i) -> np.ndarray:
    """(N, 3) geomagnetic field (T) in i at times t_s and positions r_i (m): environment's field, the full field of
    the case's coefficients (a dated case's IGRF) if it has them, else its dipole."""
    r_i = np.asarray(r_i, dtype=float)
    if case.field.coefficients:
        angle = math.radians(case.field.greenwich_angle_deg) + c.EARTH_RATE_RAD_S * np.asarray(t_s, dtype=float)
        return _to_earth(-angle, harmonic_field_e(_to_earth(angle, r_i), case.field.coefficients))
    t, r_hat, radius = ca.SX.sym("t"), ca.SX.sym("r_hat", 3), ca.SX.sym("radius")
    f = ca.Function("field", [t, r_hat, radius], [env.dipole_field_i(t, r_hat, radius, case.field)])
    norm = np.linalg.norm(r_i, axis=1)
    out = f.map(len(norm))(np.asarray(t_s, dtype=float)[None, :], (r_i / norm[:, None]).T, norm[None, :])
    return np.asarray(out).T


def _to_earth(angle, v):
    ca_, sa = np.cos(angle), np.sin(angle)
    return np.stack([ca_ * v[:, 0] + sa * v[:, 1], -sa * v[:, 0] + ca_ * v[:, 1], v[:, 2]], axis=1)


def harmonic_field_e(r_e, coefficients: tuple) -> np.ndarray:
    """(N, 3) field (T) in Earth-fixed axes at r_e (N, 3; m) of the Gauss coefficients ((n, m, g_nT, h_nT), ...):
    -grad V with the Schmidt semi-normalized functions by their recursions in colatitude (environment.igrf_field_i
    is the same field in CasADi). Not at the poles themselves (B_phi divides by sin(colatitude))."""
    r_e = np.asarray(r_e, dtype=float)
    r = np.linalg.norm(r_e, axis=1)
    theta = np.arccos(np.clip(r_e[:, 2] / r, -1.0, 1.0))
    phi = np.arctan2(r_e[:, 1], r_e[:, 0])
    top = max(n for n, _, _, _ in coefficients)
    ct, st = np.cos(theta), np.sin(theta)
    p = np.zeros((top + 1, top + 1, len(r)))
    dp = np.zeros_like(p)
    p[0, 0] = 1.0
    for n in range(1, top + 1):
        k = 1.0 if n == 1 else math.sqrt(1.0 - 0.5 / n)
        p[n, n] = k * st * p[n - 1, n - 1]
        dp[n, n] = k * (ct * p[n - 1, n - 1] + st * dp[n - 1, n - 1])
        for m in range(n):
            a, b = 2 * n - 1, math.sqrt((n - 1) ** 2 - m**2) if n > 1 else 0.0
            previous, before = (p[n - 2, m], dp[n - 2, m]) if n > 1 else (0.0, 0.0)
            p[n, m] = (a * ct * p[n - 1, m] - b * previous) / math.sqrt(n**2 - m**2)
            dp[n, m] = (a * (ct * dp[n - 1, m] - st * p[n - 1, m]) - b * before) / math.sqrt(n**2 - m**2)
    b_r, b_t, b_p = np.zeros(len(r)), np.zeros(len(r)), np.zeros(len(r))
    for n, m, g, h in coefficients:
        scale = (c.IGRF_RADIUS_M / r) ** (n + 2)
        cm, sm = np.cos(m * phi), np.sin(m * phi)
        b_r += (n + 1) * scale * (g * cm + h * sm) * p[n, m]
        b_t -= scale * (g * cm + h * sm) * dp[n, m]
        b_p -= scale * m * (-g * sm + h * cm) * p[n, m] / st
    r_hat = r_e / r[:, None]
    t_hat = np.stack([ct * np.cos(phi), ct * np.sin(phi), -st], axis=1)
    p_hat = np.stack([-np.sin(phi), np.cos(phi), np.zeros(len(r))], axis=1)
    return 1e-9 * (b_r[:, None] * r_hat + b_t[:, None] * t_hat + b_p[:, None] * p_hat)


_TABLES = Memo(TABLES)  # the tabulated environments of this process, by case


def along_orbit(case: Case) -> AlongOrbit | None:
    """The tabulated environment of a case, built once per process (an unhashable case afresh); None on the
    circular orbit."""
    if case.circular:
        return None
    try:
        hash(case)
    except TypeError:
        return _tabulated(case)
    return _TABLES.get(case, lambda: _tabulated(case))


def _tabulated(case: Case) -> AlongOrbit:
    t0, t1 = table_span_s(case)
    grid = np.linspace(t0, t1, math.ceil((t1 - t0) / TABLE_STEP_S) + 1)
    values = tabulate(case, grid)
    table = ca.interpolant("along_orbit", "bspline", [grid], values.ravel(order="C"), {"lookup_mode": ["binary"]})
    return AlongOrbit(grid, values, table)


# The full field on a circular orbit: a map of the Earth-fixed field on its sphere, valid at any time. Knots every
# 2 deg, latitudes off the poles (odd degrees, continued past them), longitudes 6 deg past +-180: 0.01 nT at 1400 km
# for degree 13 (tests/test_field.py).
MAP_STEP_DEG = 2.0
_MAP_LATITUDES_DEG = np.arange(-95.0, 95.0 + 1e-9, MAP_STEP_DEG)
_MAP_LONGITUDES_DEG = np.arange(-186.0, 186.0 + 1e-9, MAP_STEP_DEG)
_FIELD_MAPS = Memo(TABLES)  # the maps of this process, by (coefficients, radius)


def field_map(coefficients: tuple, radius_m: float) -> ca.Function:
    """(latitude_deg, longitude_deg) -> B_e (T, Earth-fixed): one cubic B-spline of the field on the sphere."""

    def build():
        lat, lon = np.meshgrid(np.radians(_MAP_LATITUDES_DEG), np.radians(_MAP_LONGITUDES_DEG), indexing="ij")
        points = radius_m * np.stack([np.cos(lat) * np.cos(lon), np.cos(lat) * np.sin(lon), np.sin(lat)], axis=-1)
        values = harmonic_field_e(points.reshape(-1, 3), coefficients).reshape(lat.shape + (3,))
        return ca.interpolant("field_map", "bspline", [_MAP_LATITUDES_DEG, _MAP_LONGITUDES_DEG],
                              values.transpose(1, 0, 2).ravel(order="C"))

    return _FIELD_MAPS.get((coefficients, radius_m), build)


def field_table(case: Case):
    """t -> B_i (T), SX: the full field of the case's coefficients at the position on its circular orbit, read from
    `field_map` (the model stays cheap: a degree-13 potential is not differentiated in it); None for the dipole or a
    non-circular orbit (its field is in the 18 columns)."""
    if not (case.circular and case.field.coefficients):
        return None
    table = field_map(case.field.coefficients, case.orbit.radius_m)

    def at(t):
        angle = math.radians(case.field.greenwich_angle_deg) + c.EARTH_RATE_RAD_S * t
        cg, sg = ca.cos(angle), ca.sin(angle)
        r_hat, _ = env.orbit_position_velocity_unit(t, case.orbit)
        x, y, z = cg * r_hat[0] + sg * r_hat[1], -sg * r_hat[0] + cg * r_hat[1], r_hat[2]
        b_e = table(ca.vertcat(ca.atan2(z, ca.sqrt(x**2 + y**2)) * (180.0 / math.pi), ca.atan2(y, x) * (180.0 / math.pi)))
        return ca.vertcat(cg * b_e[0] - sg * b_e[1], sg * b_e[0] + cg * b_e[1], b_e[2])

    return at


__all__ = ["COLUMNS", "TABLE_SPAN_S", "TABLE_STEP_S", "AlongOrbit", "along_orbit", "covering", "field_along", "field_map",
           "field_table", "harmonic_field_e", "tabulate"]
