"""The two-body equations of motion (eq. 1 of TN D-5592), symbolic in CasADi.

State x (8): roll phi, pitch theta, yaw psi (rad; 3-2-1 Euler angles of b relative to o,
C_bo = R1(phi) R2(theta) R3(psi)), the main body's inertial angular velocity in b (rad/s),
the damper angle delta (rad) and its rate (rad/s).
Unknowns p (9): alpha (rad; 3-2-1 angles of b relative to v, so at equilibrium the attitude is
alpha), d (m; centre of mass to geometric centre, in b), m (Wb m; residual dipole, in b).
A model built for them carries the optional rows of unknowns.UNKNOWNS beyond: theta_ds (rad), a
spring bias added to the satellite's own, so the hinge spring is k (delta - bias - theta_ds) ("the
bias must be included in the list of unknowns" when the damper angle is measured); dI11, dI33 on the
assumed moments in v, dI22 = dI11 + dI33 (a planar boom set); the corrections of unknowns.CONSIDERED. The booms' rows move the main body's inertia,
centre of mass and mass with the solar geometry (parts.py). The truth is Table 1 "actual" with
p = 0, the fitting model Table 1 "assumed".

H = J w + I_d h d(delta)/dt about the system's centre of mass, J = J_main + J_rod(delta); the rod's
centre of mass sits on the hinge, so it obeys Euler's equation about its hinge axis h. Thermal
bending bows each boom away from the sun and changes the solar-pressure geometry only (eq. 1 is
rigid; docs/model.md); `Physics(bending_moves_mass=True)`, beyond the paper, moves the tip masses
quasi-statically too (the slow change of inertia left out of dH/dt).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import casadi as ca

from ggfit.model import constants as c
from ggfit.model import environment as env
from ggfit.model import parts
from ggfit.model.along_orbit import COLUMNS, along_orbit, field_table
from ggfit.model.cases import Case
from ggfit.model.satellite import BOOM_SIGNS, Satellite
from ggfit.model.unknowns import BOOMS, N_PAPER, NAMES, STATE_NAMES, THETA_DS
from ggfit.support.model_cache import Memo

N_STATES = len(STATE_NAMES)
N_UNKNOWNS = N_PAPER  # the paper's nine: alpha, d, m
FIT_SHADOW_WIDTH_M = 3000.0  # smooth shadow edge for the fitting model: about 0.4 s of flight
TRUTH_SHADOW_WIDTH_M = 10.0  # near-hard edge for the truth: about 1.4 ms of flight


@dataclass(frozen=True)
class Physics:
    """Which torques act. All on is the paper's model."""

    gravity_gradient: bool = True
    solar_pressure: bool = True
    thermal_bending: bool = True
    bending_moves_mass: bool = False  # beyond the paper: bending moves the tip masses (inertia, centre of mass)
    magnetic: bool = True
    damper_locked: bool = False
    shadow_width_m: float = FIT_SHADOW_WIDTH_M
    # beyond the paper, truth side: the full field of these Gauss coefficients in place of the dipole (IGRF)
    field_coefficients: tuple = ()


UNDISTURBED = Physics(solar_pressure=False, thermal_bending=False, magnetic=False)


def euler_321(angles):
    """C = R1(a1) R2(a2) R3(a3): takes components in the reference frame to the rotated frame."""
    a1, a2, a3 = angles[0], angles[1], angles[2]
    c1, s1, c2, s2, c3, s3 = ca.cos(a1), ca.sin(a1), ca.cos(a2), ca.sin(a2), ca.cos(a3), ca.sin(a3)
    r1 = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c1, s1), ca.horzcat(0, -s1, c1))
    r2 = ca.vertcat(ca.horzcat(c2, 0, -s2), ca.horzcat(0, 1, 0), ca.horzcat(s2, 0, c2))
    r3 = ca.vertcat(ca.horzcat(c3, s3, 0), ca.horzcat(-s3, c3, 0), ca.horzcat(0, 0, 1))
    return r1 @ r2 @ r3


def euler_321_rates(angles, w_rel):
    """Euler-angle rates from the angular velocity of b relative to o, in b."""
    phi, theta = angles[0], angles[1]
    sp, cp, ct = ca.sin(phi), ca.cos(phi), ca.cos(theta)
    q_sin = w_rel[1] * sp + w_rel[2] * cp
    return ca.vertcat(w_rel[0] + q_sin * ca.tan(theta), w_rel[1] * cp - w_rel[2] * sp, q_sin / ct)


@dataclass(frozen=True)
class Model:
    """The symbolic model for one satellite in one geometry. f(t, x, p) -> dx/dt."""

    satellite: Satellite
    case: Case
    physics: Physics
    f: ca.Function  # (t, x, p) -> xdot, with the smooth shadow switch
    f_lit: ca.Function  # (t, x, p, lit) -> xdot, with the sunlit fraction given
    sun_body: ca.Function  # (t, x) -> unit sun vector in b
    sunlit: ca.Function  # (t) -> 1 lit, 0 shadow (smooth)
    jacobi: ca.Function  # (t, x, p, lit) -> Jacobi integral (J) of the conservative part
    dissipation: ca.Function  # (x, p) -> power lost in the hinge damper (W)
    mass_properties: ca.Function  # (t, x, p, lit) -> (inertia in b, kg m^2; centre of mass from the sphere's, m)
    n_unknowns: int = N_UNKNOWNS  # length of p: 9, or 10 with theta_ds
    field_body: ca.Function | None = None  # (t, x) -> the geomagnetic field in b (T)
    # the along-orbit table (along_orbit.py) and f_lit with its values e an input (compiled.symbolic_kernels)
    environment: ca.Function | None = None
    f_lit_environment: ca.Function | None = None  # (t, x, p, lit, e) -> xdot
    # what is built for this model (kernels, integrators, Jacobians), kept with it; not copied by replace()
    memo: Memo = field(default_factory=Memo, init=False, compare=False, repr=False)

    @property
    def mean_motion_rad_s(self) -> float:
        return self.case.orbit.mean_motion_rad_s

    @property
    def period_s(self) -> float:
        return self.case.orbit.period_s


def build_model(satellite: Satellite, case: Case, physics: Physics = Physics(), damper_bias_unknown: bool = False,
                n_params: int | None = None) -> Model:
    """Build the CasADi dynamics for one satellite and geometry: params carries the first n_params unknowns of
    unknowns.UNKNOWNS (the nine by default, ten with damper_bias_unknown); one not carried is zero."""
    n_unknowns = n_params if n_params is not None else (THETA_DS + 1 if damper_bias_unknown else N_UNKNOWNS)
    t = ca.SX.sym("t")
    x = ca.SX.sym("x", N_STATES)
    p = ca.SX.sym("p", n_unknowns)

    def carries(name):
        return NAMES.index(name) < n_unknowns

    def optional(name):
        return p[NAMES.index(name)] if carries(name) else 0.0

    n = case.orbit.mean_motion_rad_s
    att, w, delta, delta_rate = x[0:3], x[3:6], x[6], x[7]
    alpha, d_unknown, m_unknown = p[0:3], p[3:6], p[6:9]
    spring_zero = math.radians(satellite.damper.bias_deg) + optional("theta_ds")

    c_bv = euler_321(alpha)
    j_main_v = ca.DM(satellite.main_inertia_v())
    if carries("dI33"):  # moment corrections in v, dI22 = dI11 + dI33 (planar boom set)
        d11, d33 = optional("dI11"), optional("dI33")
        j_main_v = j_main_v + ca.diag(ca.vertcat(d11, d11 + d33, d33))
    if carries("product_23"):  # the hub's own I22 and the product integrals (J12 = -I12), considered
        hub = optional("dI22_hub")
        i12, i13, i23 = (optional(f"product_{k}") for k in ("12", "13", "23"))
        j_main_v = j_main_v + ca.vertcat(ca.horzcat(0.0, -i12, -i13), ca.horzcat(-i12, hub, -i23),
                                         ca.horzcat(-i13, -i23, 0.0))
    booms_move = carries("length_a")  # the booms' rows move the main body's inertia and centre of mass (parts.py)
    moved_booms = []
    for boom, label, signs in zip(satellite.booms, BOOMS, BOOM_SIGNS):
        beta = math.radians(boom.angle_deg) + optional(f"beta_{label}")
        tilt = math.radians(boom.tilt_deg) + optional(f"tilt_{label}")
        moved_booms.append((parts.boom_axis(beta, tilt, signs), boom.length_m + optional(f"length_{label}"),
                            boom.tip_mass_kg + optional(f"tip_mass_{label}"), boom.line_density_kg_per_m))
    com_main, mass = ca.DM(satellite.com_offset_m), satellite.mass_kg
    if booms_move:
        d_inertia, com, mass = parts.moved_main_body(satellite.mass_kg, list(satellite.com_offset_m),
                                                     satellite.sphere_radius_m, satellite.boom_parts(), moved_booms)
        j_main_v = j_main_v + ca.vertcat(*(ca.horzcat(*row) for row in d_inertia))
        com_main = ca.vertcat(*com)
    j_main = c_bv @ j_main_v @ c_bv.T
    damper = satellite.damper
    i_rod = damper.inertia_kg_m2 + optional("damper_inertia")
    spring_k = damper.spring_n_m_per_rad + optional("damper_spring")
    damping_c = damper.damping_n_m_s_per_rad + optional("damper_damping")
    h = c_bv @ ca.DM(damper.hinge_axis_v())
    e0 = c_bv @ ca.DM(damper.rod_axis_v())
    h_x_e0 = ca.cross(h, e0)
    e = ca.cos(delta) * e0 + ca.sin(delta) * h_x_e0
    de = -ca.sin(delta) * e0 + ca.cos(delta) * h_x_e0
    j_rod = i_rod * (ca.SX.eye(3) - e @ e.T)
    dj_rod = -i_rod * (de @ e.T + e @ de.T)

    c_bo = euler_321(att)
    along = along_orbit(case)  # None: the paper's circular orbit in closed form
    environment = None  # (symbol, its value at t): what depends on time only, read from a table
    if along is None:
        c_oi, w_orbit_o = env.orbit_frame(t, case.orbit), env.orbit_rate_at(t, case.orbit)
        r_hat_i, _ = env.orbit_position_velocity_unit(t, case.orbit)
        r_i, gg_rate2 = case.orbit.radius_m * r_hat_i, 3.0 * n**2
    else:  # tabulated along the orbit: frame, its rate, 3 mu / r^3, position, field
        environment = (ca.SX.sym("environment", COLUMNS), along.table(t))
        c_oi, w_orbit_o, gg_rate2, r_i, field_i = along.unpack(environment[0])
    c_bi = c_bo @ c_oi
    o2_b, o3_b = c_bo[:, 1], c_bo[:, 2]
    w_orbit_b = c_bo @ w_orbit_o
    w_rel = w - w_orbit_b

    s_i = env.sun_direction_at(t, case.sun)
    lit = ca.SX.sym("lit")
    smooth_lit = env.sunlit_fraction(r_i, s_i, physics.shadow_width_m)
    s_b = c_bi @ s_i

    torque = ca.SX.zeros(3)
    j_bend = ca.SX.zeros(3, 3)
    com_shift = ca.SX.zeros(3)
    force = ca.SX.zeros(3)
    torque_at_centre = ca.SX.zeros(3)
    for boom, axis_np, label, (moved_axis, length, tip, _) in zip(satellite.booms, satellite.boom_axes_b(), BOOMS,
                                                                  moved_booms):
        axis = ca.vertcat(*moved_axis) if carries(f"beta_{label}") else ca.DM(axis_np)
        normal = s_b - ca.dot(s_b, axis) * axis  # sin(g) u
        radius = boom.bending_radius_m + optional(f"bending_{label}")
        bend = lit * normal / radius if physics.thermal_bending else ca.SX.zeros(3)  # curvature * u
        if physics.solar_pressure:
            reflectivity = boom.reflectivity + optional(f"reflectivity_{label}")
            f_len = lit * env.cylinder_force_per_length(axis, s_b, boom.diameter_m, reflectivity)
            root = satellite.sphere_radius_m * axis
            force += length * f_len
            torque_at_centre += (length * ca.cross(root, f_len) + 0.5 * length**2 * ca.cross(axis, f_len)
                                 - (length**3 / 6.0) * ca.cross(bend, f_len))
        if physics.thermal_bending and physics.bending_moves_mass:
            r_tip = (satellite.sphere_radius_m + length) * axis
            moved = r_tip - 0.5 * length**2 * bend  # the boom bows away from the sun
            j_bend += tip * (ca.sumsqr(moved) * ca.SX.eye(3) - moved @ moved.T
                             - (ca.sumsqr(r_tip) * ca.SX.eye(3) - r_tip @ r_tip.T))
            com_shift += tip * (moved - r_tip) / mass
    if physics.solar_pressure:
        force += lit * env.sphere_force(s_b, satellite.sphere_radius_m)
        d_total = -(com_main + com_shift) + d_unknown
        torque += torque_at_centre + ca.cross(d_total, force)
    if physics.field_coefficients:  # the full IGRF at the actual position (the truth's option)
        radius = case.orbit.radius_m if along is None else ca.norm_2(r_i)
        r_unit = r_hat_i if along is None else r_i / radius
        field_i = env.igrf_field_i(t, r_unit, radius, case.field, physics.field_coefficients)
    elif along is None and case.field.coefficients:  # a dated case's full field, from its map
        environment = (ca.SX.sym("environment", 3), field_table(case)(t))
        field_i = environment[0]
    elif along is None:
        field_i = env.dipole_field_i(t, r_hat_i, case.orbit.radius_m, case.field)
    b_b = c_bi @ field_i  # the geomagnetic field in b (T): the dipole's torque, the magnetometer's reading
    if physics.magnetic:
        torque += ca.cross((ca.DM(satellite.dipole_wb_m) + m_unknown) / c.MU0, b_b)

    j_total = j_main + j_bend + j_rod
    rod_gg = 0.0
    if physics.gravity_gradient:
        torque += gg_rate2 * ca.cross(o3_b, j_total @ o3_b)
        rod_gg = gg_rate2 * ca.dot(h, ca.cross(o3_b, j_rod @ o3_b))

    att_dot = euler_321_rates(att, w_rel)
    if physics.damper_locked:
        w_dot = ca.solve(j_total, torque - ca.cross(w, j_total @ w))
        xdot = ca.vertcat(att_dot, w_dot, 0, 0)
    else:
        hinge = spring_k * (delta - spring_zero) + damping_c * delta_rate
        momentum = j_total @ w + i_rod * h * delta_rate
        rhs_body = torque - ca.cross(w, momentum) - delta_rate * (dj_rod @ w)
        rhs_rod = rod_gg + hinge - ca.dot(h, ca.cross(w, j_rod @ w))
        w_dot = ca.solve(j_total - i_rod * (h @ h.T), rhs_body - h * rhs_rod)
        delta_acc = rhs_rod / i_rod - ca.dot(h, w_dot)
        xdot = ca.vertcat(att_dot, w_dot, delta_rate, delta_acc)

    w_rod = w_rel + h * delta_rate
    potential = n**2 * (1.5 * ca.dot(o3_b, j_total @ o3_b) - 0.5 * ca.dot(o2_b, j_total @ o2_b))  # circular orbit
    spring = -0.5 * spring_k * (delta - spring_zero) ** 2
    jacobi = 0.5 * ca.dot(w_rel, j_main @ w_rel) + 0.5 * ca.dot(w_rod, j_rod @ w_rod) + potential + spring
    lost = -damping_c * delta_rate**2

    def bound(expr):  # the table's values in place of its symbol
        return expr if environment is None else ca.substitute(expr, environment[0], environment[1])

    return Model(
        satellite=satellite,
        case=case,
        physics=physics,
        f=ca.Function("f", [t, x, p], [bound(ca.substitute(xdot, lit, smooth_lit))], ["t", "x", "p"], ["xdot"]),
        f_lit=ca.Function("f_lit", [t, x, p, lit], [bound(xdot)], ["t", "x", "p", "lit"], ["xdot"]),
        sun_body=ca.Function("sun_body", [t, x], [bound(s_b)], ["t", "x"], ["sun_b"]),
        sunlit=ca.Function("sunlit", [t], [bound(smooth_lit)], ["t"], ["lit"]),
        jacobi=ca.Function("jacobi", [t, x, p, lit], [bound(jacobi)], ["t", "x", "p", "lit"], ["jacobi"]),
        dissipation=ca.Function("dissipation", [x, p], [lost], ["x", "p"], ["power"]),
        mass_properties=ca.Function("mass_properties", [t, x, p, lit], [bound(j_total), com_main + bound(com_shift)],
                                    ["t", "x", "p", "lit"], ["inertia_b", "com_b"]),
        n_unknowns=n_unknowns,
        field_body=ca.Function("field_body", [t, x], [bound(b_b)], ["t", "x"], ["field_b"]),
        environment=None if environment is None else ca.Function("environment", [t], [environment[1]]),
        f_lit_environment=None if environment is None else ca.Function(
            "f_lit_environment", [t, x, p, lit, environment[0]], [xdot]),
    )


_SHARED = Memo(8)  # the truths' models of this process, by (satellite, case, physics): a few at most


def shared_model(satellite: Satellite, case: Case, physics: Physics = Physics()) -> Model:
    """build_model(satellite, case, physics), built once per process for equal arguments (the truth's model,
    simulated, observed and continued by the same model, with what `Model.memo` keeps); unhashable ones afresh."""
    try:
        return _SHARED.get((satellite, case, physics), lambda: build_model(satellite, case, physics))
    except TypeError:
        return build_model(satellite, case, physics)
