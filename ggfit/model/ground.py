"""A pointing error as a distance on the ground: where the nadir axis meets the Earth (TN D-5592, "Conclusions").

An axis tilted by theta from the nadir of a satellite at radius r = R + h meets the spherical Earth
(radius R) at the central angle phi = asin(r sin(theta) / R) - theta from the sub-satellite point
(the triangle of the Earth's centre, the satellite and the ground point; law of sines), so the
ground distance is R phi, about h theta for small angles: the paper's 3 km at 1400 km is 0.123 deg.
Past the horizon (r sin(theta) > R) the axis misses the Earth: infinite distance.
"""

from __future__ import annotations

import numpy as np

from ggfit.model.constants import R_EARTH_M


def ground_distance_km(angle_deg, altitude_m: float, radius_m: float = R_EARTH_M):
    """Distance on the ground (km, along the surface) between the nadir and an axis angle_deg off it."""
    theta = np.radians(np.abs(np.asarray(angle_deg, dtype=float)))
    ratio = (radius_m + altitude_m) / radius_m * np.sin(theta)
    with np.errstate(invalid="ignore"):
        phi = np.where(ratio <= 1.0, np.arcsin(np.minimum(ratio, 1.0)) - theta, np.inf)
    out = radius_m * phi / 1000.0
    return float(out) if out.ndim == 0 else out


def pointing_sigma_deg(sigma_deg) -> np.ndarray:
    """(N,) 1-sigma of the pointing (the nadir axis's tilt: roll and pitch together) from (N, 3) roll, pitch, yaw
    1-sigma (deg): the root sum square of roll's and pitch's."""
    sigma_deg = np.asarray(sigma_deg, dtype=float)
    return np.hypot(sigma_deg[:, 0], sigma_deg[:, 1])


__all__ = ["ground_distance_km", "pointing_sigma_deg"]
