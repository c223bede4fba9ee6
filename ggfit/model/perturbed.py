"""Satellites off their file's values: the truths of consider twin experiments.

`row_sigma` is a considered row's a priori 1-sigma from the satellite's [tolerances]. `corrected`
applies values of the table's considered rows (unknowns.CONSIDERED) to a satellite's own numbers,
exactly as a model carrying those rows sees them (dynamics.build_model): dI11 and dI33 move
I22 with them (planar booms), dI22_hub moves I22 alone, product_ij the product integral Iij, theta_ds
the damper's spring zero. `draw` is a seeded satellite whose values are drawn from its own
[tolerances], with a centre-of-mass offset and a dipole of chosen spread: a hidden satellite unlike
Table 1's actual one.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ggfit.model.satellite import Satellite
from ggfit.model.unknowns import BOOMS, CONSIDERED, NAMES
from ggfit.support.errors import GGFitError


def row_sigma(satellite, name: str) -> float:
    """The a priori 1-sigma (SI) of one considered row of the table of unknowns, from satellite.tolerances."""
    tol = satellite.tolerances
    booms = dict(zip(BOOMS, satellite.booms))
    kind, _, which = name.rpartition("_")
    if name in ("dI11", "dI33"):
        return tol.moments_fraction[name == "dI33"] * satellite.inertia_kg_m2[0 if name == "dI11" else 2]
    if name == "dI22_hub":
        return tol.hub_moment_kg_m2
    if kind == "product":
        return tol.products_kg_m2
    if kind == "length":
        return tol.boom_length_m
    if kind == "beta":
        return math.radians(tol.boom_angle_deg)
    if kind == "reflectivity":
        return tol.reflectivity
    if kind == "bending":
        return tol.bending_radius_fraction * booms[which].bending_radius_m
    damper = satellite.damper
    return {
        "theta_ds": math.radians(tol.damper_bias_deg),
        "damper_inertia": tol.damper_inertia_fraction * damper.inertia_kg_m2,
        "damper_spring": tol.damper_spring_fraction * abs(damper.spring_n_m_per_rad),
        "damper_damping": tol.damper_damping_fraction * abs(damper.damping_n_m_s_per_rad),
    }[name]


def corrected(satellite: Satellite, values: dict) -> Satellite:
    """The satellite with {row name: SI value} of considered rows added to its own numbers."""
    inertia = list(satellite.inertia_kg_m2)
    booms = [{"length_m": b.length_m, "angle_deg": b.angle_deg, "reflectivity": b.reflectivity,
                  "bending_radius_m": b.bending_radius_m} for b in satellite.booms]
    own = satellite.damper
    damper = {"inertia_kg_m2": own.inertia_kg_m2, "spring_n_m_per_rad": own.spring_n_m_per_rad,
              "damping_n_m_s_per_rad": own.damping_n_m_s_per_rad, "bias_deg": own.bias_deg}
    boom_fields = {"length": "length_m", "reflectivity": "reflectivity", "bending": "bending_radius_m"}
    damper_fields = {"damper_inertia": "inertia_kg_m2", "damper_spring": "spring_n_m_per_rad",
                     "damper_damping": "damping_n_m_s_per_rad"}
    for name, value in values.items():
        if name not in NAMES or NAMES.index(name) not in CONSIDERED:
            raise GGFitError(f"{name!r} is not a considered row of the table of unknowns")
        kind, _, which = name.rpartition("_")
        if name in ("dI11", "dI33"):
            inertia[0 if name == "dI11" else 2] += value
            inertia[1] += value
        elif name == "dI22_hub":
            inertia[1] += value
        elif kind == "product":
            inertia[3 + ("12", "13", "23").index(which)] += value
        elif kind == "beta":
            booms[BOOMS.index(which)]["angle_deg"] += math.degrees(value)
        elif kind in boom_fields:
            booms[BOOMS.index(which)][boom_fields[kind]] += value
        elif name == "theta_ds":
            damper["bias_deg"] += math.degrees(value)
        else:
            damper[damper_fields[name]] += value
    return replace(
        satellite,
        inertia_kg_m2=tuple(inertia),
        booms=tuple(replace(b, **f) for b, f in zip(satellite.booms, booms)),
        damper=replace(satellite.damper, **damper),
    )


def draw(satellite: Satellite, seed: int, com_sd_m: float = 0.1, dipole_sd_wb_m: float = 2e-6) -> tuple:
    """(satellite, {row: value}): considered values drawn from the satellite's own tolerances (normal, seeded;
    a reflectivity kept in 0..1), its centre-of-mass offset and dipole drawn with the given spreads."""
    rng = np.random.default_rng(seed)
    values = {NAMES[i]: float(rng.normal(0.0, row_sigma(satellite, NAMES[i]))) for i in CONSIDERED}
    for b, boom in zip(BOOMS, satellite.booms):
        key = f"reflectivity_{b}"
        values[key] = float(np.clip(boom.reflectivity + values[key], 0.0, 1.0) - boom.reflectivity)
    hidden = corrected(satellite, values)
    return replace(hidden, com_offset_m=tuple(rng.normal(0.0, com_sd_m, 3).tolist()),
                   dipole_wb_m=tuple(rng.normal(0.0, dipole_sd_wb_m, 3).tolist())), values


def true_unknowns(satellite: Satellite) -> np.ndarray:
    """The nine unknowns that make the assumed model this satellite where the considered rows are exact:
    alpha 0 (its own v frame), d = -(centre-of-mass offset) (d runs to the geometric centre), m = its dipole."""
    return np.r_[0.0, 0.0, 0.0, -np.asarray(satellite.com_offset_m, float), np.asarray(satellite.dipole_wb_m, float)]


__all__ = ["corrected", "draw", "row_sigma", "true_unknowns"]
