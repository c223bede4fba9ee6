"""The environment: circular orbit and orbit frame, sun, Earth shadow, dipole field, solar pressure.

Pure CasADi expressions of time (SX or MX), so the same code serves the simulator and the fit.
Frames (docs/model.md): inertial i (x to Aries, z to the north pole); orbit o with o1 along the
velocity, o3 to the Earth's centre, o2 = o3 x o1 (minus the orbit normal).
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ggfit.model import constants as c
from ggfit.model import orbit as orbits
from ggfit.model.cases import Case, Field, Orbit, sun_direction_i, sun_orbit_angle_rad


def orbit_position_velocity_unit(t, orbit: Orbit):
    """Unit position and unit in-plane direction of motion in i at time t (s) on a circular orbit (its node at t)."""
    u = orbit.mean_motion_rad_s * t + math.radians(orbit.phase_deg)
    node, inc = math.radians(orbit.node_deg), math.radians(orbit.inclination_deg)
    ci, si = math.cos(inc), math.sin(inc)
    if orbit.node_rate_deg_per_day == 0.0:
        cn, sn = math.cos(node), math.sin(node)
    else:
        node = node + math.radians(orbit.node_rate_deg_per_day) * t / 86400.0
        cn, sn = ca.cos(node), ca.sin(node)
    cu, su = ca.cos(u), ca.sin(u)
    r_hat = ca.vertcat(cu * cn - su * ci * sn, cu * sn + su * ci * cn, su * si)
    v_hat = ca.vertcat(-su * cn - cu * ci * sn, -su * sn + cu * ci * cn, cu * si)
    return r_hat, v_hat


def orbit_frame(t, orbit: Orbit):
    """C_oi, the 3x3 matrix taking components in i to components in o (rows o1, o2, o3)."""
    r_hat, v_hat = orbit_position_velocity_unit(t, orbit)
    o1, o3 = v_hat, -r_hat
    o2 = ca.cross(o3, o1)
    return ca.horzcat(o1, o2, o3).T


def orbit_rate_o(orbit: Orbit) -> np.ndarray:
    """Angular velocity of the orbit frame in o: -n o2 (o2 is minus the orbit normal); the equilibrium's rate."""
    return np.array([0.0, -orbit.mean_motion_rad_s, 0.0])


def orbit_rate_at(t, orbit: Orbit):
    """Angular velocity of the orbit frame in o at time t: n h + dOmega/dt z of a plane turning about the pole z,
    (dOmega sin i cos u, -(n + dOmega cos i), -dOmega sin i sin u); -n o2 on a fixed plane."""
    if orbit.node_rate_deg_per_day == 0.0:
        return ca.DM(orbit_rate_o(orbit))
    node_rate = math.radians(orbit.node_rate_deg_per_day) / 86400.0
    u = orbit.mean_motion_rad_s * t + math.radians(orbit.phase_deg)
    ci, si = math.cos(math.radians(orbit.inclination_deg)), math.sin(math.radians(orbit.inclination_deg))
    return ca.vertcat(node_rate * si * ca.cos(u), -(orbit.mean_motion_rad_s + node_rate * ci),
                      -node_rate * si * ca.sin(u))


def sunlit_fraction(r_i, s_i, width_m: float):
    """1 in sunlight, 0 in the cylindrical Earth shadow (radius R_E behind the Earth), a smooth tanh switch of
    width_m; 0 gives the hard switch. Lit: on the sun side of the terminator plane or over R_E off its axis."""
    along = ca.dot(r_i, s_i)
    off_axis = ca.sqrt(ca.sumsqr(r_i - along * s_i))
    if width_m == 0.0:
        return ca.if_else(ca.logic_or(along > 0, off_axis > c.R_EARTH_M), 1.0, 0.0)
    lit_by_axis = 0.5 * (1.0 + ca.tanh(2.0 * (off_axis - c.R_EARTH_M) / width_m))
    behind = 0.5 * (1.0 + ca.tanh(-2.0 * along / width_m))
    return 1.0 - behind * (1.0 - lit_by_axis)


def shadow_fraction_closed_form(case: Case) -> float:
    """Fraction of a circular orbit spent in the cylindrical shadow: the arc 2 u* with cos(u*) =
    sqrt(1 - (R_E/a)^2) / cos(beta_s), beta_s = 90 deg - gamma the sun's elevation above the orbit plane."""
    beta_s = math.pi / 2.0 - sun_orbit_angle_rad(case)
    ratio = math.sqrt(1.0 - (c.R_EARTH_M / case.orbit.radius_m) ** 2) / max(math.cos(beta_s), 1e-300)
    if ratio >= 1.0:
        return 0.0
    return math.acos(ratio) / math.pi


def sun_direction_at(t, sun):
    """Unit vector to the sun in i at time t (s; SX, MX or a number): a moving sun for a dated record."""
    if sun.longitude_rate_deg_per_day == 0.0:
        return ca.DM(sun_direction_i(sun))
    lam = math.radians(sun.ecliptic_longitude_deg) + math.radians(sun.longitude_rate_deg_per_day) * t / 86400.0
    eps = math.radians(sun.obliquity_deg)
    return ca.vertcat(ca.cos(lam), ca.sin(lam) * math.cos(eps), ca.sin(lam) * math.sin(eps))


def shadow_arc(case: Case, t_s: float = 0.0):
    """(centre, half-width) of the shadow in argument of latitude (rad) for the sun at t_s, or None if always lit:
    r.s = cos(beta_s) cos(u - u_s) meets the cylinder's edge -sqrt(a^2 - R_E^2)/a at |u - u_s - pi| = u*."""
    node, inc = math.radians(float(case.orbit.node_deg_at(t_s))), math.radians(case.orbit.inclination_deg)
    s = sun_direction_i(case.sun, t_s)
    x_node, y_node = orbits.node_axes(node, inc)
    a_cos, a_sin = float(s @ x_node), float(s @ y_node)
    amplitude = math.hypot(a_cos, a_sin)
    edge = math.sqrt(1.0 - (c.R_EARTH_M / case.orbit.radius_m) ** 2)
    if amplitude <= edge:
        return None
    return math.atan2(a_sin, a_cos) + math.pi, math.acos(edge / amplitude)


def shadow_boundaries(case: Case, t0: float, t1: float) -> np.ndarray:
    """Times (s) in (t0, t1) where the satellite enters or leaves the cylindrical shadow."""
    if not case.circular:
        return orbits.shadow_crossings(case, t0, t1)
    if case.sun.longitude_rate_deg_per_day != 0.0 or case.orbit.node_rate_deg_per_day != 0.0:
        return _moving_sun_boundaries(case, t0, t1)
    arc = shadow_arc(case)
    if arc is None:
        return np.zeros(0)
    centre, half = arc
    n, u0 = case.orbit.mean_motion_rad_s, math.radians(case.orbit.phase_deg)
    times = []
    for edge_u in (centre - half, centre + half):
        k = math.floor((n * t0 + u0 - edge_u) / (2 * math.pi))
        while True:
            tk = (edge_u + 2 * math.pi * k - u0) / n
            if tk >= t1:
                break
            if tk > t0:
                times.append(tk)
            k += 1
    return np.array(sorted(times))


MOVING_SUN_ITERATIONS = 3  # fixed-point steps on each edge time: the sun moves 0.08 deg an orbit, so 3 reach 1e-9 s


def _moving_sun_boundaries(case: Case, t0: float, t1: float) -> np.ndarray:
    """Shadow edges of a moving sun: each edge time solved with the arc of the sun at that time."""
    n, u0, period = case.orbit.mean_motion_rad_s, math.radians(case.orbit.phase_deg), case.orbit.period_s
    times = []
    for k in range(math.floor(t0 / period) - 1, math.ceil(t1 / period) + 2):
        for side in (-1.0, 1.0):
            tk = (k + 0.5) * period
            for _ in range(MOVING_SUN_ITERATIONS):
                arc = shadow_arc(case, tk)
                if arc is None:
                    break
                centre, half = arc
                edge_u = centre + side * half
                tk = (edge_u - u0 + 2 * math.pi * round((n * tk + u0 - edge_u) / (2 * math.pi))) / n
            if arc is not None and t0 < tk < t1:
                times.append(tk)
    times = np.sort(np.array(times))
    return times[np.r_[True, np.diff(times) > 1e-6]] if times.size else times


def is_sunlit(case: Case, t) -> np.ndarray:
    """Hard cylindrical shadow test at times t (s): True where lit."""
    if not case.circular:
        return orbits.sunlit_on_orbit(case, t)
    t = np.asarray(t, dtype=float)
    centre, half = _shadow_arcs(case, t)
    u = case.orbit.mean_motion_rad_s * t + math.radians(case.orbit.phase_deg)
    off = np.angle(np.exp(1j * (u - centre)))
    return ~(half > 0.0) | (np.abs(off) >= half)


def _shadow_arcs(case: Case, t: np.ndarray):
    """`shadow_arc` of the sun at each time t, vectorized: (centre, half-width); half NaN where always lit."""
    node, inc = np.radians(case.orbit.node_deg_at(t))[..., None], math.radians(case.orbit.inclination_deg)
    s = orbits.sun_directions(case.sun, t.ravel()).reshape(t.shape + (3,))
    zero = np.zeros_like(node)
    x_node = np.concatenate([np.cos(node), np.sin(node), zero], axis=-1)
    y_node = np.concatenate([-math.cos(inc) * np.sin(node), math.cos(inc) * np.cos(node), zero + math.sin(inc)], axis=-1)
    a_cos, a_sin = np.sum(s * x_node, axis=-1), np.sum(s * y_node, axis=-1)
    amplitude = np.hypot(a_cos, a_sin)
    edge = math.sqrt(1.0 - (c.R_EARTH_M / case.orbit.radius_m) ** 2)
    with np.errstate(invalid="ignore"):
        half = np.where(amplitude > edge, np.arccos(np.minimum(edge / amplitude, 1.0)), np.nan)
    return np.arctan2(a_sin, a_cos) + math.pi, half


def dipole_axis_i(t, field: Field):
    """Unit vector of the Earth's dipole moment in i (toward the south geomagnetic pole)."""
    lat, lon = math.radians(field.pole_latitude_deg), math.radians(field.pole_longitude_deg)
    angle = math.radians(field.greenwich_angle_deg) + c.EARTH_RATE_RAD_S * t + lon
    return -ca.vertcat(math.cos(lat) * ca.cos(angle), math.cos(lat) * ca.sin(angle), math.sin(lat))  # minus the north


def dipole_field_i(t, r_hat_i, radius_m: float, field: Field):
    """Field of the centred tilted dipole, in tesla, in i: B0 (R_E/r)^3 [3 (m.r) r - m]."""
    m_hat = dipole_axis_i(t, field)
    scale = field.equatorial_field_t * (c.R_EARTH_M / radius_m) ** 3
    return scale * (3.0 * ca.dot(m_hat, r_hat_i) * r_hat_i - m_hat)


def cylinder_force_per_length(axis, sun, diameter_m: float, reflectivity: float):
    """Solar force per unit length on a thin cylinder (N/m), in the frame of axis and sun: f = -P D sin(g)
    [(1 - rho) s + (4/3) rho sin(g) u] (docs/model.md), g the axis-sun angle; sin(g) u is s's normal part."""
    normal = sun - ca.dot(sun, axis) * axis
    sin_g = ca.sqrt(ca.sumsqr(normal) + 1e-30)
    return -c.SOLAR_PRESSURE_N_M2 * diameter_m * ((1.0 - reflectivity) * sin_g * sun
                                                  + (4.0 / 3.0) * reflectivity * sin_g * normal)


def sphere_force(sun, radius_m: float):
    """Solar force on an absorbing sphere (N): -P pi r^2 s, acting at its centre."""
    return -c.SOLAR_PRESSURE_N_M2 * math.pi * radius_m**2 * sun


def _schmidt_factor(n: int, m: int) -> float:
    """Schmidt semi-normalization of P_n^m: sqrt(2 (n-m)!/(n+m)!) for m > 0, 1 for m = 0 (no Condon-Shortley phase)."""
    return 1.0 if m == 0 else math.sqrt(2.0 * math.factorial(n - m) / math.factorial(n + m))


_FIELD_FUNCTIONS: dict = {}


def _spherical_harmonic_field(coefficients: tuple, radius_m: float):
    """ca.Function r_e (m, Earth-fixed) -> B_e (T) = -grad V of the Gauss coefficients ((n, m, g_nT, h_nT), ...).

    V = a sum (a/r)^(n+1) S_nm P_n^(m)(z/r) (g C_m + h S_m) / r^m with C_m + i S_m = (x + i y)^m: the Schmidt
    functions written as polynomials in x, y, z, so the field has no singularity at the poles.
    """
    key = (coefficients, radius_m)
    if key not in _FIELD_FUNCTIONS:
        r = ca.SX.sym("r_e", 3)
        x, y, z = r[0], r[1], r[2]
        rho = ca.sqrt(ca.sumsqr(r))
        mu = z / rho
        top = max(m for _, m, _, _ in coefficients)
        cos_m, sin_m = [ca.SX(1.0)], [ca.SX(0.0)]
        for _ in range(top):  # (x + i y)^m
            cos_m.append(cos_m[-1] * x - sin_m[-1] * y)
            sin_m.append(cos_m[-2] * y + sin_m[-1] * x)
        potential = 0.0
        for n, m, g, h in coefficients:
            legendre_m = np.polynomial.legendre.Legendre.basis(n).deriv(m).convert(kind=np.polynomial.Polynomial)
            poly = 0.0
            for k, a_k in enumerate(legendre_m.coef):
                poly += a_k * mu**k
            potential += (radius_m * (radius_m / rho) ** (n + 1) * _schmidt_factor(n, m) * poly
                          * (g * cos_m[m] + h * sin_m[m]) / rho**m)
        _FIELD_FUNCTIONS[key] = ca.Function("igrf_field", [r], [-1e-9 * ca.gradient(potential, r)])
    return _FIELD_FUNCTIONS[key]


def igrf_field_i(t, r_hat_i, radius_m: float, field: Field, coefficients: tuple):
    """Full spherical-harmonic field (T) in i at the position radius_m r_hat_i: the Earth turns from the field's
    Greenwich angle at the Earth's rate; coefficients ((n, m, g_nT, h_nT), ...) of reference radius a."""
    angle = math.radians(field.greenwich_angle_deg) + c.EARTH_RATE_RAD_S * t
    ca_, sa = ca.cos(angle), ca.sin(angle)
    r_i = radius_m * r_hat_i
    r_e = ca.vertcat(ca_ * r_i[0] + sa * r_i[1], -sa * r_i[0] + ca_ * r_i[1], r_i[2])
    b_e = _spherical_harmonic_field(coefficients, c.IGRF_RADIUS_M)(r_e)
    return ca.vertcat(ca_ * b_e[0] - sa * b_e[1], sa * b_e[0] + ca_ * b_e[1], b_e[2])
