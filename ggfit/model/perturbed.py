"""Satellites off their file's values: the truths of consider twin experiments.

`row_sigma` is a considered row's a priori 1-sigma from the satellite's [tolerances]. `corrected`
applies values of the table's considered rows (unknowns.CONSIDERED) to a satellite's own numbers,
exactly as a model carrying those rows sees them (dynamics.build_model): dI11 and dI33 move
I22 with them (planar booms), dI22_hub moves I22 alone, product_ij the product integral Iij, theta_ds
the damper's spring zero; a boom's length, angle, tilt and tip mass move its solar geometry and the
main body's inertia, centre of mass and mass with it (parts.py). `draw` is a seeded satellite whose
values are drawn from its own [tolerances], with a centre-of-mass offset and a dipole of chosen
spread: a hidden satellite unlike Table 1's actual one. `true_unknowns` are the nine that make a
fitting model of the nominal satellite this one: alpha the tilt of its principal axes.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from ggfit.model import parts
from ggfit.model.satellite import Satellite
from ggfit.model.unknowns import BOOMS, CONSIDERED, NAMES, UNKNOWNS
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
    if kind == "tilt":
        return math.radians(tol.boom_tilt_deg)
    if name.startswith("tip_mass_"):
        return tol.boom_tip_mass_fraction * booms[which].tip_mass_kg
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
    """The satellite with {row name: SI value} of considered rows added to its own numbers; the booms' rows
    move the main body's inertia (in v), centre of mass and mass with them (parts.moved_main_body)."""
    inertia = list(satellite.inertia_kg_m2)
    booms = [{"length_m": b.length_m, "angle_deg": b.angle_deg, "reflectivity": b.reflectivity,
              "bending_radius_m": b.bending_radius_m, "tilt_deg": b.tilt_deg, "tip_mass_kg": b.tip_mass_kg}
             for b in satellite.booms]
    own = satellite.damper
    damper = {"inertia_kg_m2": own.inertia_kg_m2, "spring_n_m_per_rad": own.spring_n_m_per_rad,
              "damping_n_m_s_per_rad": own.damping_n_m_s_per_rad, "bias_deg": own.bias_deg}
    boom_fields = {"length": "length_m", "reflectivity": "reflectivity", "bending": "bending_radius_m",
                   "tip_mass": "tip_mass_kg"}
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
        elif kind in ("beta", "tilt"):
            booms[BOOMS.index(which)]["angle_deg" if kind == "beta" else "tilt_deg"] += math.degrees(value)
        elif kind in boom_fields:
            booms[BOOMS.index(which)][boom_fields[kind]] += value
        elif name == "theta_ds":
            damper["bias_deg"] += math.degrees(value)
        else:
            damper[damper_fields[name]] += value
    moved = replace(satellite, booms=tuple(replace(b, **f) for b, f in zip(satellite.booms, booms)))
    d_inertia, com, mass = parts.moved_main_body(satellite.mass_kg, list(satellite.com_offset_m),
                                                 satellite.sphere_radius_m, satellite.boom_parts(),
                                                 moved.boom_parts())
    d = np.array(d_inertia, float)
    inertia = [inertia[0] + d[0, 0], inertia[1] + d[1, 1], inertia[2] + d[2, 2],
               inertia[3] - d[0, 1], inertia[4] - d[0, 2], inertia[5] - d[1, 2]]  # J12 = -I12
    return replace(
        moved,
        mass_kg=float(mass),
        inertia_kg_m2=tuple(float(v) for v in inertia),
        com_offset_m=tuple(float(v) for v in com),
        damper=replace(satellite.damper, **damper),
    )


LATER_GROUPS = ("tip_masses", "tilts")  # drawn after the offset and dipole: a seed keeps what it drew before them


def draw(satellite: Satellite, seed: int, com_sd_m: float = 0.1, dipole_sd_wb_m: float = 2e-6) -> tuple:
    """(satellite, {row: value}): considered values drawn from the satellite's own tolerances (normal, seeded;
    a reflectivity kept in 0..1), the hub's centre-of-mass offset and the dipole drawn with the given spreads
    (the booms' rows then move the centre of mass further: `corrected`)."""
    rng = np.random.default_rng(seed)
    later = [i for i in CONSIDERED if UNKNOWNS[i].group in LATER_GROUPS]
    values = {NAMES[i]: float(rng.normal(0.0, row_sigma(satellite, NAMES[i]))) for i in CONSIDERED if i not in later}
    for b, boom in zip(BOOMS, satellite.booms):
        key = f"reflectivity_{b}"
        values[key] = float(np.clip(boom.reflectivity + values[key], 0.0, 1.0) - boom.reflectivity)
    own = replace(satellite, com_offset_m=tuple(rng.normal(0.0, com_sd_m, 3).tolist()),
                  dipole_wb_m=tuple(rng.normal(0.0, dipole_sd_wb_m, 3).tolist()))
    values |= {NAMES[i]: float(rng.normal(0.0, row_sigma(satellite, NAMES[i]))) for i in later}
    return corrected(own, values), values


def principal_frame(inertia: np.ndarray) -> np.ndarray:
    """(3, 3) columns: the principal axes of a nearly diagonal inertia, each the eigenvector nearest its own
    axis, signed along it, right-handed."""
    _, vectors = np.linalg.eigh(inertia)
    order = np.argmax(np.abs(vectors), axis=1)  # the eigenvector each axis carries most of
    if sorted(order) != [0, 1, 2]:
        raise GGFitError("the principal axes are not near the body axes: no small tilt defines alpha")
    frame = vectors[:, order]
    frame = frame * np.sign(np.diag(frame))
    if np.linalg.det(frame) < 0.0:
        raise GGFitError("the principal axes are not a right-handed frame near the body axes")
    return frame


def principal_tilt(satellite: Satellite, nominal: Satellite | None = None) -> np.ndarray:
    """alpha (rad; 3-2-1 angles, C_bv = R1 R2 R3): the rotation from the nominal satellite's principal frame
    to this one's, both of the whole satellite with the damper at rest (total_inertia_v, in b). Without a
    nominal, the body axes themselves (Table 1 assumed is principal in v)."""
    c_bv = principal_frame(satellite.total_inertia_v())
    if nominal is not None:
        c_bv = c_bv @ principal_frame(nominal.total_inertia_v()).T
    return np.array([math.atan2(c_bv[1, 2], c_bv[2, 2]), -math.asin(c_bv[0, 2]), math.atan2(c_bv[0, 1], c_bv[0, 0])])


def true_unknowns(satellite: Satellite, nominal: Satellite | None = None) -> np.ndarray:
    """The nine unknowns that make a fitting model of the nominal satellite this one: alpha the small tilt of
    this satellite's principal axes (whole satellite, damper at rest) from the nominal's (`principal_tilt`),
    d = nominal centre of mass - this one's (its booms' share included: `corrected` moves it), m its dipole
    less the nominal's. Without a nominal: principal body axes, centre of mass at the sphere's centre, no dipole
    (Table 1 assumed)."""
    com0 = np.zeros(3) if nominal is None else np.asarray(nominal.com_offset_m, float)
    m0 = np.zeros(3) if nominal is None else np.asarray(nominal.dipole_wb_m, float)
    return np.r_[principal_tilt(satellite, nominal), com0 - np.asarray(satellite.com_offset_m, float),
                 np.asarray(satellite.dipole_wb_m, float) - m0]


def truth_sensitivity(satellite: Satellite, names, nominal: Satellite | None = None) -> np.ndarray:
    """(9, len(names)) d true_unknowns / d row at the satellite's own values (central differences at 1e-3 of each
    row's 1-sigma; the rows act smoothly): how the nine's truth moves with each considered row (alpha with the
    principal axes, d with the booms' centre of mass). A truth off by dc moves the estimate by -S dc
    (consider.py), so the error of an estimate against true_unknowns has the covariance P + (S + T) C (S + T)',
    T this matrix."""
    out = np.zeros((9, len(names)))
    for j, name in enumerate(names):
        h = 1e-3 * (row_sigma(satellite, name) or 1.0)
        up, down = (true_unknowns(corrected(satellite, {name: s * h}), nominal) for s in (1.0, -1.0))
        out[:, j] = (up - down) / (2.0 * h)
    return out


__all__ = ["corrected", "draw", "principal_frame", "principal_tilt", "row_sigma", "true_unknowns", "truth_sensitivity"]
