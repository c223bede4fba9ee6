"""The satellite as frozen data: Table 1 of TN D-5592, "actual" and "assumed".

Geometry (docs/model.md): four main booms in the b1-b3 plane as an X, each at beta from the
vertical b3; b3 points to nadir, so "up" is -b3. Boom a points up and forward
(+b1, -b3), b up and back, c down and back, d down and forward. The damper rod lies
horizontal at azimuth eta from v1 and turns about the horizontal hinge axis normal to it.

Inertia convention (docs/model.md): Table 1's I12, I13, I23 are product integrals (I12 = integral of
x y dm, the convention of the paper's time), so the tensor element is J12 = -I12. The rod along
(cos eta, sin eta, 0) adds the tensor element -I_d sin(eta) cos(eta); cancelling the main body's
J12 = -58.8 kg m^2 (assumed values) puts it at eta = -37.03 deg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from ggfit.model import parts
from ggfit.support.errors import GGFitError

BOOM_SIGNS = ((1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0))  # (b1, b3) signs of booms a..d
# A beryllium-copper tube of Table 1's 1.14 cm diameter and 0.05 mm wall, its edges overlapping by a third
# (8250 kg/m^3 x 0.05 mm x 1.35 x pi x 1.14 cm = 0.020 kg/m). On Table 1 assumed it leaves the hub an I33 of
# 12 kg m^2, what a 200 kg sphere of 0.4 m radius has (2/5 M r^2 = 12.8): the hub's share is plausible.
LINE_DENSITY_KG_PER_M = 0.02


@dataclass(frozen=True)
class Boom:
    """One main boom (Table 1, "Main booms")."""

    length_m: float
    diameter_m: float
    tip_mass_kg: float
    reflectivity: float  # specular fraction, the rest absorbed
    bending_radius_m: float  # minimum radius of curvature due to solar radiation
    angle_deg: float  # beta, acute angle from the vertical b3
    line_density_kg_per_m: float = LINE_DENSITY_KG_PER_M  # the tube's own mass per length (parts.py)
    tilt_deg: float = 0.0  # out of the b1-b3 plane, toward +b2 (parts.py)

    def __post_init__(self):
        _positive("length_m", self.length_m)
        _nonnegative("line_density_kg_per_m", self.line_density_kg_per_m)
        if not (isinstance(self.tilt_deg, (int, float)) and abs(self.tilt_deg) <= 90.0):
            raise GGFitError(f"tilt_deg must lie in -90..90 deg, got {self.tilt_deg!r}")
        _positive("diameter_m", self.diameter_m)
        _nonnegative("tip_mass_kg", self.tip_mass_kg)
        _positive("bending_radius_m", self.bending_radius_m)
        if not 0.0 <= self.reflectivity <= 1.0:
            raise GGFitError(f"reflectivity must lie in 0..1, got {self.reflectivity}")
        if not 0.0 <= self.angle_deg <= 90.0:
            raise GGFitError(f"angle_deg must lie in 0..90 deg, got {self.angle_deg}")


@dataclass(frozen=True)
class Damper:
    """The damper rod and its hinge (Table 1, "Damper booms"; docs/model.md)."""

    inertia_kg_m2: float  # about the hinge axis
    boom_length_m: float  # each of the two collinear booms
    tip_mass_kg: float
    spring_n_m_per_rad: float  # signed as in Table 1: negative is restoring
    damping_n_m_s_per_rad: float  # signed as in Table 1: negative is dissipative
    bias_deg: float  # theta_ds, spring zero relative to the rod's horizontal position
    azimuth_deg: float  # eta, rod direction from v1 toward v2 in the horizontal plane

    def __post_init__(self):
        _positive("inertia_kg_m2", self.inertia_kg_m2)
        _positive("boom_length_m", self.boom_length_m)
        _nonnegative("tip_mass_kg", self.tip_mass_kg)
        if self.spring_n_m_per_rad > 0.0:
            raise GGFitError("spring_n_m_per_rad must be <= 0 (Table 1 sign: negative restores)")
        if self.damping_n_m_s_per_rad > 0.0:
            raise GGFitError("damping_n_m_s_per_rad must be <= 0 (Table 1 sign: negative dissipates)")
        if not -90.0 <= self.azimuth_deg <= 90.0:
            raise GGFitError(f"azimuth_deg must lie in -90..90 deg, got {self.azimuth_deg}")

    def rod_axis_v(self) -> np.ndarray:
        """Unit vector along the rod at delta = 0, in v."""
        eta = math.radians(self.azimuth_deg)
        return np.array([math.cos(eta), math.sin(eta), 0.0])

    def hinge_axis_v(self) -> np.ndarray:
        """Unit hinge axis, horizontal and normal to the rod, in v."""
        eta = math.radians(self.azimuth_deg)
        return np.array([-math.sin(eta), math.cos(eta), 0.0])


@dataclass(frozen=True)
class Tolerances:
    """A priori 1-sigma uncertainties of what the fit holds fixed: the consider covariance's inputs.

    Pre-flight values, each set beside Table 1's actual-minus-assumed differences. The booms' share of
    the inertia and centre of mass follows from their own rows (parts.py); the moment and product rows
    are what the booms do not carry:
    - moments 1% of I11, 3% of I33: the tubes' line density and the hub's moments to 5% (a swing test),
      I33's hub share the least known; dI22 = dI11 + dI33 (planar tubes), plus the hub's own 5 kg m^2;
      Table 1's actual column is not made of parts (its booms alone imply I13 = -59 kg m^2 against its
      6.6): a stress case, not the yardstick;
    - products 3 kg m^2: a ground balance of the hub to 1% of its ~320 kg m^2 moments;
    - boom length 0.5 m (Table 1: -0.3..+0.7 m), angle 1 deg (Table 1: -1.1..+1.5 deg), out-of-plane
      tilt 0.5 deg (the mounting face sets the plane), tip mass 2% (bodies weighed, fittings estimated);
    - reflectivity 0.04 (coating ageing; Table 1: -0.02..-0.06); bending radius 30% (Table 1: -20..-43%);
    - damper, measured on the ground: inertia 1%, spring 2%, damping 5% (drifts with temperature);
      spring zero 0.5 deg (Table 1: 0.5 deg);
    - reading biases: sun sensor 0.05 deg (aligned to 3 arcmin), horizon scanner 0.1 deg, damper
      indicator 0.2 deg, magnetometer 300 nT per axis (beyond the paper: a calibrated residual offset).
    """

    moments_fraction: tuple = (0.01, 0.03)  # of I11 and I33, beyond the booms' rows; I22 follows them
    hub_moment_kg_m2: float = 5.0  # the hub's own share of I22 beyond I11 + I33
    products_kg_m2: float = 3.0  # the hub's own
    boom_length_m: float = 0.5
    boom_angle_deg: float = 1.0
    reflectivity: float = 0.04
    bending_radius_fraction: float = 0.3
    damper_inertia_fraction: float = 0.01
    damper_spring_fraction: float = 0.02
    damper_damping_fraction: float = 0.05
    damper_bias_deg: float = 0.5
    sun_bias_deg: float = 0.05
    horizon_bias_deg: float = 0.1
    damper_reading_bias_deg: float = 0.2
    magnetometer_bias_nt: float = 300.0  # per axis
    boom_tilt_deg: float = 0.5
    boom_tip_mass_fraction: float = 0.02

    def __post_init__(self):
        if len(self.moments_fraction) != 2:
            raise GGFitError("moments_fraction: expected 2 fractions (of I11 and I33; I22 follows them)")
        for k, v in enumerate(self.moments_fraction):
            _nonnegative(f"moments_fraction[{k}]", v)
        for f in fields(self)[1:]:  # every one after moments_fraction, in order
            _nonnegative(f.name, getattr(self, f.name))


@dataclass(frozen=True)
class Satellite:
    """The whole satellite (Table 1). Vectors are in b; the inertia is in v."""

    mass_kg: float
    inertia_kg_m2: tuple  # main body (I11, I22, I33, I12, I13, I23) in v; I12.. are product integrals
    booms: tuple  # four Boom, in the order a, b, c, d
    damper: Damper
    com_offset_m: tuple  # centre of mass relative to the centre of the sphere, in b
    dipole_wb_m: tuple  # residual magnetic dipole (Coulombian, Wb m), in b
    sphere_radius_m: float
    tolerances: Tolerances = field(default_factory=lambda: Tolerances())  # 1-sigma of what the fit holds fixed

    def __post_init__(self):
        _positive("mass_kg", self.mass_kg)
        _positive("sphere_radius_m", self.sphere_radius_m)
        if len(self.booms) != 4:
            raise GGFitError(f"booms: expected 4 main booms (a, b, c, d), got {len(self.booms)}")
        _vector("com_offset_m", self.com_offset_m)
        _vector("dipole_wb_m", self.dipole_wb_m)
        if len(self.inertia_kg_m2) != 6:
            raise GGFitError("inertia_kg_m2: expected 6 values (I11, I22, I33, I12, I13, I23)")
        check_inertia("inertia_kg_m2", self.main_inertia_v())
        check_inertia("total inertia", self.total_inertia_v())

    def main_inertia_v(self) -> np.ndarray:
        """Main-body inertia tensor in v (booms included, damper rod excluded); J12 = -I12 (Table 1)."""
        i11, i22, i33, i12, i13, i23 = self.inertia_kg_m2
        return np.array([[i11, -i12, -i13], [-i12, i22, -i23], [-i13, -i23, i33]], dtype=float)

    def damper_inertia_v(self, delta_rad: float = 0.0) -> np.ndarray:
        """Inertia of the rod about its centre (the hinge), a thin rod, in v; the rod turned by delta about h."""
        e0 = self.damper.rod_axis_v()
        e = math.cos(delta_rad) * e0 + math.sin(delta_rad) * np.cross(self.damper.hinge_axis_v(), e0)
        return self.damper.inertia_kg_m2 * (np.eye(3) - np.outer(e, e))

    def total_inertia_v(self) -> np.ndarray:
        """Whole-satellite inertia in v with the damper at rest."""
        return self.main_inertia_v() + self.damper_inertia_v(0.0)

    def boom_axes_b(self) -> np.ndarray:
        """(4, 3) unit vectors along booms a..d in b (parts.boom_axis)."""
        return np.array([parts.boom_axis(math.radians(b.angle_deg), math.radians(b.tilt_deg), signs)
                         for b, signs in zip(self.booms, BOOM_SIGNS)], dtype=float)

    def boom_parts(self) -> list:
        """The booms as parts.booms_about_centre takes them: (axis, length, tip mass, line density) each."""
        return [(list(axis), b.length_m, b.tip_mass_kg, b.line_density_kg_per_m)
                for b, axis in zip(self.booms, self.boom_axes_b())]

    def hub_inertia_v(self) -> np.ndarray:
        """The hub's share of the main body's inertia, about the sphere's centre: Table 1's tensor moved there
        (parallel axes) less the booms' (parts.py). The booms' tolerances move the rest."""
        _, _, booms = parts.booms_about_centre(self.sphere_radius_m, self.boom_parts())
        c = np.asarray(self.com_offset_m, float)
        return self.main_inertia_v() + self.mass_kg * (c @ c * np.eye(3) - np.outer(c, c)) - np.array(booms)


def check_inertia(name: str, inertia: np.ndarray) -> None:
    """Refuse a tensor that no rigid body can have: not positive, or breaking the triangle rule."""
    if not np.all(np.isfinite(inertia)):
        raise GGFitError(f"{name}: inertia must be finite")
    principal = np.linalg.eigvalsh(inertia)
    if principal[0] <= 0.0:
        raise GGFitError(f"{name}: inertia tensor is not positive definite (principal {principal.min():.4g} kg m^2)")
    a, b, c = principal
    if c > a + b + 1e-9 * c:
        raise GGFitError(f"{name}: principal moments {a:.4g}, {b:.4g}, {c:.4g} kg m^2 break the triangle inequality")


def _positive(name, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
        raise GGFitError(f"{name} must be a positive number, got {value!r}")


def _nonnegative(name, value):
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value >= 0.0):
        raise GGFitError(f"{name} must be a non-negative number, got {value!r}")


def _vector(name, value):
    if len(value) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value):
        raise GGFitError(f"{name}: expected 3 finite numbers, got {value!r}")


def _damper_azimuth_deg(i12: float, rod_inertia: float) -> float:
    """eta with -I_d sin(eta) cos(eta) - I12 = 0 (I12 a product integral), so the whole satellite is principal in v."""
    return math.degrees(0.5 * math.asin(-2.0 * i12 / rod_inertia))


_ASSUMED_I12 = 58.8  # Table 1, assumed, kg m^2
_ROD_INERTIA = 122.3  # Table 1, damper about hinge axis, kg m^2
DAMPER_AZIMUTH_DEG = _damper_azimuth_deg(_ASSUMED_I12, _ROD_INERTIA)  # -37.03 deg, same hardware in both


def _damper(bias_deg: float) -> Damper:
    return Damper(inertia_kg_m2=_ROD_INERTIA, boom_length_m=15.0, tip_mass_kg=0.178, spring_n_m_per_rad=-0.000536,
                  damping_n_m_s_per_rad=-0.119, bias_deg=bias_deg, azimuth_deg=DAMPER_AZIMUTH_DEG)  # Table 1


def _booms(lengths, reflectivities, radii, angles):
    return tuple(
        Boom(length_m=l, diameter_m=0.0114, tip_mass_kg=0.727, reflectivity=r, bending_radius_m=R, angle_deg=b)
        for l, r, R, b in zip(lengths, reflectivities, radii, angles)
    )


SPHERE_RADIUS_M = 0.4  # not given in the paper (docs/model.md: a value near 0.4 m)

ACTUAL = Satellite(  # Table 1, "Actual" column
    mass_kg=223.0,
    inertia_kg_m2=(3005.0, 3774.0, 780.0, 65.0, 6.6, -5.0),
    booms=_booms(
        (30.7, 30.1, 30.6, 29.7), (0.88, 0.86, 0.90, 0.86), (305.0, 261.0, 366.0, 261.0), (27.1, 25.6, 28.2, 27.3)
    ),
    damper=_damper(0.5),
    com_offset_m=(0.16, 0.0, -0.04),
    dipole_wb_m=(-0.131e-5, 0.066e-5, -0.227e-5),
    sphere_radius_m=SPHERE_RADIUS_M,
)

ASSUMED = Satellite(  # Table 1, "Assumed" column
    mass_kg=223.0,
    inertia_kg_m2=(3064.8, 3754.7, 705.5, 58.8, 0.0, 0.0),
    booms=_booms((30.0,) * 4, (0.92,) * 4, (457.0,) * 4, (26.7,) * 4),
    damper=_damper(0.0),
    com_offset_m=(0.0, 0.0, 0.0),
    dipole_wb_m=(0.0, 0.0, 0.0),
    sphere_radius_m=SPHERE_RADIUS_M,
)

SATELLITES = {"actual": ACTUAL, "assumed": ASSUMED}
