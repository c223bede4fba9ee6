"""The environment along a non-circular orbit, tabulated once and read by the model as smooth functions of time.

What the torques need that depends on time only (the orbit frame C_oi, its angular velocity in o,
the gravity-gradient rate 3 mu / r^3, the position r_i for the shadow cylinder and the field B_i at
the position) is computed on a uniform grid from the orbit's source (orbit.py) and entered as one
cubic B-spline `casadi.interpolant` of 18 columns, so the model stays an SX function of (t, x, p)
and its Jacobians and generated C are built as for the circular orbit. The truth (CVODES) and the
fit read the same table. The paper's circular orbit never comes here (environment.py, closed form), except for the
full field of a dated case (`field_table`: B_i alone, on the same grid).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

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
        e = self.table(t)
        c_oi = ca.vertcat(e[0:3].T, e[3:6].T, e[6:9].T)
        return c_oi, ca.vertcat(0.0, e[9], e[10]), e[11], e[12:15], e[15:18]


def table_span_s(case: Case) -> tuple[float, float]:
    """The table's time span: TABLE_SPAN_S, within an ephemeris's own rows."""
    source = orbits.source_of(case)
    if isinstance(source, orbits.Ephemeris):
        t0, t1 = source.span_s
        return max(TABLE_SPAN_S[0], t0), min(TABLE_SPAN_S[1], t1)
    return TABLE_SPAN_S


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
    t, r_hat, radius = ca.SX.sym("t"), ca.SX.sym("r_hat", 3), ca.SX.sym("radius")
    if case.field.coefficients:
        field_i = env.igrf_field_i(t, r_hat, radius, case.field, case.field.coefficients)
    else:
        field_i = env.dipole_field_i(t, r_hat, radius, case.field)
    f = ca.Function("field", [t, r_hat, radius], [field_i])
    r_i = np.asarray(r_i, dtype=float)
    norm = np.linalg.norm(r_i, axis=1)
    out = f.map(len(norm))(np.asarray(t_s, dtype=float)[None, :], (r_i / norm[:, None]).T, norm[None, :])
    return np.asarray(out).T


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
    grid = _grid(case)
    values = tabulate(case, grid)
    table = ca.interpolant("along_orbit", "bspline", [grid], values.ravel(order="C"), {"lookup_mode": ["binary"]})
    return AlongOrbit(grid, values, table)


def _grid(case: Case) -> np.ndarray:
    t0, t1 = table_span_s(case)
    return np.linspace(t0, t1, math.ceil((t1 - t0) / TABLE_STEP_S) + 1)


_FIELD_TABLES = Memo(TABLES)  # the tabulated full fields on the paper's circular orbits, by case


def field_table(case: Case) -> ca.Function | None:
    """t -> B_i (T): the full field of the case's coefficients at the position on its circular orbit, one cubic
    B-spline of 3 columns on the table's grid (the model stays cheap: a degree-13 potential is not differentiated
    in it); None for the dipole or a non-circular orbit (its field is in the 18 columns)."""
    if not (case.circular and case.field.coefficients):
        return None

    def build():
        grid = _grid(case)
        r, _ = orbits.source_of(case).state(grid)
        values = field_along(case, grid, r)
        return ca.interpolant("field_along", "bspline", [grid], values.ravel(order="C"), {"lookup_mode": ["binary"]})

    try:
        hash(case)
    except TypeError:
        return build()
    return _FIELD_TABLES.get(case, build)

__all__ = ["COLUMNS", "TABLE_SPAN_S", "TABLE_STEP_S", "AlongOrbit", "along_orbit", "field_along", "field_table",
           "tabulate"]
