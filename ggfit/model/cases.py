"""The orbit, the sun, the field and the paper's cases I-IV as frozen data.

Cases (TN D-5592, table of cases): I (node, sun longitude) = (0, 0) deg, the orbit plane
holds the sunline; II (60, 0), sunline 30 deg from the orbit normal; III (30, 0), 60 deg;
IV (120, 90), about -60 deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ggfit.model import constants as c
from ggfit.support.errors import GGFitError


@dataclass(frozen=True)
class Orbit:
    """An orbit by its elements: circular (the paper's) unless eccentric or drifting under J2."""

    altitude_m: float  # of the semi-major axis above R_E
    inclination_deg: float
    node_deg: float  # right ascension of the ascending node, Omega
    phase_deg: float  # argument of latitude u0 at t = 0 (mean, omega + M0, when eccentric)
    eccentricity: float = 0.0
    perigee_deg: float = 0.0  # argument of perigee omega at t = 0
    j2: bool = False  # the J2 secular drift of node, perigee and mean anomaly
    node_rate_deg_per_day: float = 0.0  # dOmega/dt of a circular orbit whose plane turns; 0 holds it as the paper does

    def __post_init__(self):
        if not (math.isfinite(self.altitude_m) and self.altitude_m > 0.0):
            raise GGFitError(f"altitude_m must be a positive number, got {self.altitude_m!r}")
        if not 0.0 <= self.inclination_deg <= 180.0:
            raise GGFitError(f"inclination_deg must lie in 0..180 deg, got {self.inclination_deg}")
        if not 0.0 <= self.eccentricity < 1.0:
            raise GGFitError(f"eccentricity must lie in 0..1, got {self.eccentricity!r}")
        if self.radius_m * (1.0 - self.eccentricity) <= c.R_EARTH_M:
            raise GGFitError(f"eccentricity {self.eccentricity} puts the perigee below the Earth's surface")
        if not math.isfinite(self.node_rate_deg_per_day):
            raise GGFitError(f"node_rate_deg_per_day must be a number, got {self.node_rate_deg_per_day!r}")
        if self.node_rate_deg_per_day != 0.0 and not self.circular:
            raise GGFitError("node_rate_deg_per_day turns a circular orbit's plane; an eccentric or j2 orbit carries "
                             "its own drift")

    @property
    def circular(self) -> bool:
        """The paper's orbit: no eccentricity, no drift (the model's symbolic, exact path)."""
        return self.eccentricity == 0.0 and not self.j2

    def node_deg_at(self, t_s=0.0):
        """Omega at time t_s (s from t = 0), linear in time."""
        return self.node_deg + self.node_rate_deg_per_day * np.asarray(t_s, dtype=float) / 86400.0

    @property
    def radius_m(self) -> float:
        return c.R_EARTH_M + self.altitude_m

    @property
    def mean_motion_rad_s(self) -> float:
        return math.sqrt(c.MU_EARTH_M3_S2 / self.radius_m**3)

    @property
    def period_s(self) -> float:
        return 2.0 * math.pi / self.mean_motion_rad_s


@dataclass(frozen=True)
class Sun:
    """The sun at t = 0: fixed for one data sample as in the paper, or moving along the ecliptic (a dated record)."""

    ecliptic_longitude_deg: float  # lambda at t = 0, from the first point of Aries
    obliquity_deg: float = c.OBLIQUITY_DEG
    longitude_rate_deg_per_day: float = 0.0  # d(lambda)/dt; 0 is the paper's fixed sunline

    def longitude_deg(self, t_s: float = 0.0) -> float:
        """lambda at time t_s (s from t = 0), linear in time (about 0.986 deg/day, nearly constant over days)."""
        return self.ecliptic_longitude_deg + self.longitude_rate_deg_per_day * t_s / 86400.0


@dataclass(frozen=True)
class Field:
    """Centred tilted dipole fixed in the rotating Earth (DGRF 1970), or the full field of its coefficients."""

    equatorial_field_t: float = c.DIPOLE_EQUATORIAL_FIELD_T
    pole_latitude_deg: float = c.DIPOLE_POLE_LATITUDE_DEG
    pole_longitude_deg: float = c.DIPOLE_POLE_LONGITUDE_DEG
    greenwich_angle_deg: float = 0.0  # sidereal angle of Greenwich at t = 0
    # beyond the paper: a dated case's IGRF, Gauss coefficients ((n, m, g_nT, h_nT), ...) in place of the dipole
    coefficients: tuple = ()

    def __post_init__(self):
        if not self.equatorial_field_t >= 0.0:
            raise GGFitError(f"equatorial_field_t must be >= 0, got {self.equatorial_field_t!r}")
        if not -90.0 <= self.pole_latitude_deg <= 90.0:
            raise GGFitError(f"pole_latitude_deg must lie in -90..90 deg, got {self.pole_latitude_deg}")


@dataclass(frozen=True)
class Case:
    """One sun-orbit geometry of the paper."""

    name: str
    orbit: Orbit
    sun: Sun
    field: Field = Field()
    trajectory: object = None  # a TLE or an ephemeris (model.orbit) flown instead of `orbit`, its mean elements
    epoch_utc: str | None = None  # t = 0 (ISO 8601 UTC) when dated: the sun and the Greenwich angle follow it
    # (t0, t1) s: the span of a non-circular orbit's table (None: the default; widened by along_orbit.covering)
    table_span_s: tuple | None = None

    @property
    def circular(self) -> bool:
        """The paper's circular orbit, in closed form."""
        return self.trajectory is None and self.orbit.circular

    def sun_orbit_angle_deg(self) -> float:
        """gamma, the sunline's angle to the orbit normal."""
        return math.degrees(sun_orbit_angle_rad(self))


def sun_direction_i(sun: Sun, t_s: float = 0.0) -> np.ndarray:
    """Unit vector to the sun in i at time t_s, from its ecliptic longitude then."""
    lam, eps = math.radians(sun.longitude_deg(t_s)), math.radians(sun.obliquity_deg)
    return np.array([math.cos(lam), math.sin(lam) * math.cos(eps), math.sin(lam) * math.sin(eps)])


def orbit_normal_i(orbit: Orbit, t_s: float = 0.0) -> np.ndarray:
    """The orbit normal in i at time t_s (its node turning at node_rate_deg_per_day)."""
    node, inc = math.radians(float(orbit.node_deg_at(t_s))), math.radians(orbit.inclination_deg)
    return np.array([math.sin(inc) * math.sin(node), -math.sin(inc) * math.cos(node), math.cos(inc)])


def sun_orbit_angle_rad(case: Case) -> float:
    """gamma, the sunline's angle to the orbit normal (0: sunline along the normal)."""
    return math.acos(float(np.clip(sun_direction_i(case.sun) @ orbit_normal_i(case.orbit), -1.0, 1.0)))


ALTITUDE_M = 1400e3  # "a polar orbit at an altitude of 1400 km"
POLAR_DEG = 90.0


def paper_case(name: str, node_deg: float, sun_longitude_deg: float) -> Case:
    return Case(name, Orbit(ALTITUDE_M, POLAR_DEG, node_deg, 0.0), Sun(sun_longitude_deg))


CASES = {
    "I": paper_case("I", 0.0, 0.0),
    "II": paper_case("II", 60.0, 0.0),
    "III": paper_case("III", 30.0, 0.0),
    "IV": paper_case("IV", 120.0, 90.0),
}


def with_geometry(case: Case, node_deg: float | None = None, sun_longitude_deg: float | None = None) -> Case:
    """The same case in another sun-orbit geometry."""
    orbit = case.orbit if node_deg is None else replace(case.orbit, node_deg=node_deg)
    sun = case.sun if sun_longitude_deg is None else replace(case.sun, ecliptic_longitude_deg=sun_longitude_deg)
    return replace(case, orbit=orbit, sun=sun)
