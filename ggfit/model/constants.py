"""Physical constants and instrument values, each with its source.

SI units throughout unless the name says otherwise.
"""

import math

MU_EARTH_M3_S2 = 3.986004418e14  # IERS 2010 conventions, GM of the Earth
R_EARTH_M = 6378137.0  # WGS 84 equatorial radius
EARTH_RATE_RAD_S = 7.2921159e-5  # IERS 2010, mean angular velocity of the Earth
J2_EARTH = 1.08262668e-3  # EGM96 / WGS 84, second zonal harmonic (unnormalized)
IGRF_RADIUS_M = 6371200.0  # IGRF reference radius of the Gauss coefficients
OBLIQUITY_DEG = 23.44  # mean obliquity of the ecliptic, epoch near 1970 (docs/model.md)
SOLAR_PRESSURE_N_M2 = 4.56e-6  # solar radiation pressure at 1 AU, fully absorbed (docs/model.md)
MU0 = 4.0e-7 * math.pi  # vacuum permeability, H/m (pre-2019 SI exact value)

DIPOLE_EQUATORIAL_FIELD_T = 30829e-9  # DGRF 1970, g10..h11 dipole strength at the surface
DIPOLE_POLE_LATITUDE_DEG = 78.6  # DGRF 1970 north geomagnetic pole (docs/model.md)
DIPOLE_POLE_LONGITUDE_DEG = -70.2  # DGRF 1970 north geomagnetic pole, 70.2 W (docs/model.md)

SUN_SENSOR_FOV_DEG = 64.0  # Appendix A: 64 deg field of view in any plane through the normal
QUARTZ_INDEX = 1.4553  # fused silica reticle, refractive index (docs/model.md)
SUN_COUNT_MAX = 128  # eq. (A2): n = 0..128
SIGMA_E_DEG = 0.1  # instrument table: normal edge error, all instruments
HORIZON_QUANTUM_DEG = 1.0  # instrument table: horizon scanner quantum
DAMPER_QUANTUM_DEG = 2.0  # instrument table: damper boom angle quantum

OBSERVATION_ARC_RAD = 0.3  # "observations were taken 0.3 of a radian apart along the orbital path"
MAX_OBSERVATIONS = 100  # "the maximum number of observations for any solution was limited to 100"
