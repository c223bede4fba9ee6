"""Orbits as sources of position and velocity in time, the orbit frame along them, the shadow on them.

Every source gives r_i(t), v_i(t) (m, m/s; numpy, t in s from the case's t = 0). The orbit frame
(docs/model.md): o3 = -r/|r|, o2 = -(r x v)/|r x v|, o1 = o2 x o3; its angular velocity in o is
(0, -|r x v|/r^2, -r (a.h)/|r x v|), h the orbit normal and a the acceleration (a central difference of v).
Sources: `Circular` (the paper's); `Elements` (Keplerian, optionally with the first-order J2 secular
drift, Vallado eq. 9-41); `Tle` (SGP4; its TEME is taken as i: its x axis is the Greenwich mean
sidereal angle east of Greenwich, so the Earth-fixed field is placed exactly, and it differs from the
sun's equinox of date by under 20 arcsec); `Ephemeris` (a table, cubic Hermite between its rows).
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from ggfit.model import constants as c
from ggfit.model.cases import Case, Orbit, Sun
from ggfit.support.errors import GGFitError

ACCELERATION_STEP_S = 1.0  # central difference of v for the out-of-plane rate: (n h)^2/6 = 1.4e-7 relative
SHADOW_SCAN_S = 20.0  # the cylinder's edges are bracketed on this grid (a shadow shorter than it can be missed)
SHADOW_EDGE_TOLERANCE_S = 1e-9  # bisection of each edge time
# the span of the along-orbit table (along_orbit.py): a 25-orbit settle (2 days), a day of data, a 24-h prediction
TABLE_SPAN_S = (-3.0 * 86400.0, 3.0 * 86400.0)


@dataclass(frozen=True)
class Circular:
    """The paper's circular orbit (cases.Orbit with no eccentricity or drift)."""

    orbit: Orbit

    def state(self, t_s):
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        o = self.orbit
        u = o.mean_motion_rad_s * t + math.radians(o.phase_deg)
        x_node, y_node = node_axes(math.radians(o.node_deg), math.radians(o.inclination_deg))
        cu, su = np.cos(u)[:, None], np.sin(u)[:, None]
        speed = o.radius_m * o.mean_motion_rad_s
        return o.radius_m * (cu * x_node + su * y_node), speed * (-su * x_node + cu * y_node)


@dataclass(frozen=True)
class Elements:
    """Keplerian elements at t = 0, with the J2 secular drift when `j2` (cases.Orbit's fields)."""

    orbit: Orbit

    @property
    def semi_major_axis_m(self) -> float:
        return self.orbit.radius_m

    @property
    def rates_rad_s(self) -> tuple[float, float, float]:
        """(dOmega/dt, domega/dt, dM/dt): node, perigee and mean anomaly (J2 first-order secular, eq. 9-41)."""
        o, a = self.orbit, self.semi_major_axis_m
        n = math.sqrt(c.MU_EARTH_M3_S2 / a**3)
        if not o.j2:
            return 0.0, 0.0, n
        e, ci = o.eccentricity, math.cos(math.radians(o.inclination_deg))
        k = c.J2_EARTH * (c.R_EARTH_M / (a * (1.0 - e * e))) ** 2
        node = -1.5 * n * k * ci
        perigee = 0.75 * n * k * (5.0 * ci * ci - 1.0)
        mean = n * (1.0 + 0.75 * k * math.sqrt(1.0 - e * e) * (3.0 * ci * ci - 1.0))
        return node, perigee, mean

    def state(self, t_s):
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        o, a, e = self.orbit, self.semi_major_axis_m, self.orbit.eccentricity
        n = math.sqrt(c.MU_EARTH_M3_S2 / a**3)
        node_rate, perigee_rate, mean_rate = self.rates_rad_s
        node = math.radians(o.node_deg) + node_rate * t
        perigee = math.radians(o.perigee_deg) + perigee_rate * t
        mean = math.radians(o.phase_deg - o.perigee_deg) + mean_rate * t
        big_e = kepler_eccentric_anomaly(mean, e)
        ce, se, root = np.cos(big_e), np.sin(big_e), math.sqrt(1.0 - e * e)
        xp, yp = a * (ce - e), a * root * se  # perifocal position
        scale = a * n / (1.0 - e * ce) * (mean_rate / n)  # dE/dt a, with the drifting mean motion
        vxp, vyp = -scale * se, scale * root * ce
        inc = math.radians(o.inclination_deg)
        p_axis, q_axis = _perifocal_axes(node, inc, perigee)
        r = xp[:, None] * p_axis + yp[:, None] * q_axis
        v = vxp[:, None] * p_axis + vyp[:, None] * q_axis
        if node_rate or perigee_rate:
            normal = np.cross(p_axis, q_axis)
            v = v + perigee_rate * np.cross(normal, r) + node_rate * np.cross(np.array([0.0, 0.0, 1.0]), r)
        return r, v


@dataclass(frozen=True)
class Tle:
    """A two-line element set flown by SGP4 (WGS 72, as the element sets are made); t = 0 at the case's epoch,
    epoch_jd its Julian date (UTC) as whole and fractional parts."""

    line1: str
    line2: str
    epoch_jd: tuple[float, float]

    def __post_init__(self):
        satrec = self._satrec()
        if satrec.error:
            raise GGFitError(f"tle: SGP4 refuses the element set (error {satrec.error})")

    def _satrec(self):
        from sgp4.api import WGS72, Satrec

        try:
            return Satrec.twoline2rv(self.line1, self.line2, WGS72)
        except (ValueError, IndexError) as exc:
            raise GGFitError(f"tle: not a two-line element set ({exc})") from None

    def state(self, t_s):
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        whole, fraction = self.epoch_jd
        error, r_km, v_km_s = self._satrec().sgp4_array(np.full(t.shape, whole), fraction + t / 86400.0)
        if np.any(error):
            raise GGFitError(f"tle: SGP4 fails at t = {t[np.argmax(error != 0)]:.0f} s (error {error.max()})")
        return r_km * 1e3, v_km_s * 1e3

    def mean_orbit(self) -> Orbit:
        """Mean elements at t = 0 (period, inclination, node, phase): what the geometry and the grid read."""
        s = self._satrec()
        minutes = (self.epoch_jd[0] - s.jdsatepoch + self.epoch_jd[1] - s.jdsatepochF) * 1440.0
        a_m = s.a * s.radiusearthkm * 1e3
        return Orbit(a_m - c.R_EARTH_M, math.degrees(s.inclo), math.degrees(s.nodeo + s.nodedot * minutes) % 360.0,
                     math.degrees(s.argpo + s.mo + (s.mdot + s.argpdot) * minutes) % 360.0,
                     eccentricity=s.ecco, perigee_deg=math.degrees(s.argpo + s.argpdot * minutes) % 360.0)


@dataclass(frozen=True, eq=False)
class Ephemeris:
    """A table of t (s from the case's t = 0), r_i (m) and v_i (m/s), cubic Hermite between rows; equal tables
    hash equal (SHA-256 of their numbers), so a case carrying one keys the caches."""

    t_s: np.ndarray
    r_m: np.ndarray
    v_m_s: np.ndarray
    source: str = ""  # the file it came from, for messages and case files
    digest: str = field(default="", init=False)

    def __post_init__(self):
        t, r, v = (np.ascontiguousarray(a, dtype=float) for a in (self.t_s, self.r_m, self.v_m_s))
        if t.ndim != 1 or t.size < 4 or r.shape != (t.size, 3) or v.shape != (t.size, 3):
            raise GGFitError(f"ephemeris {self.source}: needs at least 4 rows of t, x, y, z, vx, vy, vz")
        if not np.all(np.isfinite(t)) or not np.all(np.isfinite(r)) or not np.all(np.isfinite(v)):
            raise GGFitError(f"ephemeris {self.source}: every number must be finite")
        if np.any(np.diff(t) <= 0.0):
            raise GGFitError(f"ephemeris {self.source}: times must increase")
        for name, value in (("t_s", t), ("r_m", r), ("v_m_s", v)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        digest = hashlib.sha256(t.tobytes() + r.tobytes() + v.tobytes()).hexdigest()
        object.__setattr__(self, "digest", digest)

    def __eq__(self, other):
        return isinstance(other, Ephemeris) and other.digest == self.digest

    def __hash__(self):
        return hash(self.digest)

    @property
    def span_s(self) -> tuple[float, float]:
        return float(self.t_s[0]), float(self.t_s[-1])

    def state(self, t_s):
        t = np.atleast_1d(np.asarray(t_s, dtype=float))
        t0, t1 = self.span_s
        if t.size and (t.min() < t0 - 1e-6 or t.max() > t1 + 1e-6):
            raise GGFitError(f"ephemeris {self.source}: covers {t0:.0f}..{t1:.0f} s, asked "
                             f"{t.min():.0f}..{t.max():.0f} s")
        k = np.clip(np.searchsorted(self.t_s, t, side="right") - 1, 0, self.t_s.size - 2)
        h = (self.t_s[k + 1] - self.t_s[k])[:, None]
        s = ((t - self.t_s[k]) / h[:, 0])[:, None]
        r0, r1, v0, v1 = self.r_m[k], self.r_m[k + 1], self.v_m_s[k] * h, self.v_m_s[k + 1] * h
        h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
        d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
        r = h00 * r0 + h10 * v0 + h01 * r1 + h11 * v1
        v = (d00 * r0 + d10 * v0 + d01 * r1 + d11 * v1) / h
        return r, v

    def mean_orbit(self) -> Orbit:
        """The osculating elements at the row nearest t = 0 (period, inclination, node, phase)."""
        k = int(np.argmin(np.abs(self.t_s)))
        orbit = osculating_orbit(self.r_m[k], self.v_m_s[k])
        n = orbit.mean_motion_rad_s
        return Orbit(orbit.altitude_m, orbit.inclination_deg, orbit.node_deg,
                     (orbit.phase_deg - math.degrees(n * self.t_s[k])) % 360.0,
                     eccentricity=orbit.eccentricity, perigee_deg=orbit.perigee_deg)


def source_of(case: Case):
    """The case's orbit as a source: its trajectory (TLE, ephemeris), else its elements (circular or not)."""
    if case.trajectory is not None:
        return case.trajectory
    return Circular(case.orbit) if case.orbit.circular else Elements(case.orbit)


def kepler_eccentric_anomaly(mean_anomaly, e: float) -> np.ndarray:
    """E with E - e sin E = M (Newton from E = M; e < 1)."""
    m = np.asarray(mean_anomaly, dtype=float)
    big_e = m + e * np.sin(m)
    for _ in range(50):
        step = (big_e - e * np.sin(big_e) - m) / (1.0 - e * np.cos(big_e))
        big_e = big_e - step
        if np.max(np.abs(step), initial=0.0) < 1e-15:
            break
    return big_e


def osculating_orbit(r_m, v_m_s) -> Orbit:
    """Keplerian elements of one state (two-body), as an Orbit at that instant."""
    r, v = np.asarray(r_m, dtype=float), np.asarray(v_m_s, dtype=float)
    mu, rn = c.MU_EARTH_M3_S2, float(np.linalg.norm(r))
    h = np.cross(r, v)
    a = 1.0 / (2.0 / rn - float(v @ v) / mu)
    e_vec = np.cross(v, h) / mu - r / rn
    e = float(np.linalg.norm(e_vec))
    hn = h / np.linalg.norm(h)
    inc = math.acos(float(np.clip(hn[2], -1.0, 1.0)))
    node = math.atan2(hn[0], -hn[1])
    x_node, y_node = node_axes(node, inc)
    u = math.atan2(float(r @ y_node), float(r @ x_node))
    if e < 1e-12:
        return Orbit(a - c.R_EARTH_M, math.degrees(inc), math.degrees(node) % 360.0, math.degrees(u) % 360.0)
    perigee = math.atan2(float(e_vec @ y_node), float(e_vec @ x_node))
    nu = u - perigee
    big_e = 2.0 * math.atan2(math.sqrt(1.0 - e) * math.sin(nu / 2.0), math.sqrt(1.0 + e) * math.cos(nu / 2.0))
    mean = big_e - e * math.sin(big_e)
    return Orbit(a - c.R_EARTH_M, math.degrees(inc), math.degrees(node) % 360.0,
                 math.degrees(perigee + mean) % 360.0, eccentricity=e, perigee_deg=math.degrees(perigee) % 360.0)


def frame_and_rate(source, t_s):
    """(C_oi (N, 3, 3), rows o1, o2, o3 in i; the frame's angular velocity in o (N, 3), rad/s) at times t_s."""
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    r, v = source.state(t)
    _, v_plus = source.state(t + ACCELERATION_STEP_S)
    _, v_minus = source.state(t - ACCELERATION_STEP_S)
    acc = (v_plus - v_minus) / (2.0 * ACCELERATION_STEP_S)
    rn = np.linalg.norm(r, axis=1)
    h = np.cross(r, v)
    hn = np.linalg.norm(h, axis=1)
    o3 = -r / rn[:, None]
    o2 = -h / hn[:, None]
    o1 = np.cross(o2, o3)
    normal_acc = np.einsum("ij,ij->i", acc, h / hn[:, None])
    rate = np.stack([np.zeros_like(rn), -hn / rn**2, -rn * normal_acc / hn], axis=1)
    return np.stack([o1, o2, o3], axis=1), rate


def sun_directions(sun: Sun, t_s) -> np.ndarray:
    """(N, 3) unit vectors to the sun in i at times t_s (cases.sun_direction_i, vectorized)."""
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    lam = np.radians(sun.ecliptic_longitude_deg + sun.longitude_rate_deg_per_day * t / 86400.0)
    eps = math.radians(sun.obliquity_deg)
    return np.stack([np.cos(lam), np.sin(lam) * math.cos(eps), np.sin(lam) * math.sin(eps)], axis=1)


def _lit_margin(source, sun: Sun, t) -> np.ndarray:
    """> 0 in sunlight, < 0 in the cylindrical shadow (m): off-axis distance minus R_E behind the Earth."""
    r, _ = source.state(t)
    s = sun_directions(sun, t)
    along = np.einsum("ij,ij->i", r, s)
    off_axis = np.linalg.norm(r - along[:, None] * s, axis=1)
    return np.where(along > 0.0, np.maximum(off_axis - c.R_EARTH_M, along), off_axis - c.R_EARTH_M)


def sunlit_on_orbit(case: Case, t_s) -> np.ndarray:
    """Hard cylindrical shadow at the actual position: True where lit."""
    t = np.asarray(t_s, dtype=float)
    return (_lit_margin(source_of(case), case.sun, t.ravel()) > 0.0).reshape(t.shape)


def shadow_crossings(case: Case, t0: float, t1: float) -> np.ndarray:
    """Times (s) in (t0, t1) where the satellite crosses the shadow cylinder at its actual position."""
    if not t1 > t0:
        return np.zeros(0)
    span = case.table_span_s or TABLE_SPAN_S
    if t0 < span[0] or t1 > span[1]:
        raise GGFitError(f"the orbit's environment is tabulated over {span[0] / 3600:.0f}.."
                         f"{span[1] / 3600:.0f} h from t = 0; asked {t0 / 3600:.1f}..{t1 / 3600:.1f} h")
    source, sun = source_of(case), case.sun
    grid = np.linspace(t0, t1, max(2, math.ceil((t1 - t0) / SHADOW_SCAN_S) + 1))
    lit = _lit_margin(source, sun, grid) > 0.0
    times = []
    for k in np.flatnonzero(lit[1:] != lit[:-1]):
        lo, hi, lit_lo = grid[k], grid[k + 1], lit[k]
        while hi - lo > SHADOW_EDGE_TOLERANCE_S:
            mid = 0.5 * (lo + hi)
            if (_lit_margin(source, sun, [mid])[0] > 0.0) == lit_lo:
                lo = mid
            else:
                hi = mid
        edge = 0.5 * (lo + hi)
        if t0 < edge < t1:
            times.append(edge)
    return np.array(times)


def node_axes(node: float, inc: float):
    """Unit vectors in i to the ascending node and 90 deg ahead of it in the orbit plane."""
    x_node = np.array([math.cos(node), math.sin(node), 0.0])
    y_node = np.array([-math.cos(inc) * math.sin(node), math.cos(inc) * math.cos(node), math.sin(inc)])
    return x_node, y_node


def _perifocal_axes(node, inc: float, perigee):
    """(N, 3) unit vectors P (to perigee) and Q (90 deg ahead) in i; node and perigee arrays (rad)."""
    cn, sn, cw, sw = np.cos(node), np.sin(node), np.cos(perigee), np.sin(perigee)
    ci, si = math.cos(inc), math.sin(inc)
    p_axis = np.stack([cn * cw - sn * sw * ci, sn * cw + cn * sw * ci, sw * si * np.ones_like(cn)], axis=-1)
    q_axis = np.stack([-cn * sw - sn * cw * ci, -sn * sw + cn * cw * ci, cw * si * np.ones_like(cn)], axis=-1)
    return np.atleast_2d(p_axis), np.atleast_2d(q_axis)


__all__ = ["Circular", "Elements", "Ephemeris", "Tle", "frame_and_rate", "kepler_eccentric_anomaly", "osculating_orbit",
           "shadow_crossings", "source_of", "sun_directions", "sunlit_on_orbit"]
