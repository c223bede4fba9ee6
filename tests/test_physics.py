"""Physics checks of the model layer: invariants, limit cases and closed forms.

Each test states its tolerance in physical units and why it is that size. Fast: the whole
file runs in well under a minute on two cores.
"""

from __future__ import annotations

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from ggfit.model import compiled
from ggfit.model import constants as const
from ggfit.model import environment as env
from ggfit.model.cases import CASES
from ggfit.model.dynamics import N_UNKNOWNS, UNDISTURBED, build_model
from ggfit.model.equilibrium import equilibrium_state
from ggfit.model.modes import linear_modes
from ggfit.model.satellite import ACTUAL, ASSUMED
from ggfit.simulation.integrators import cvodes_propagate, fixed_step_propagate, pieces
from ggfit.simulation.simulate import orbit_grid, simulate, truth_physics

CASE_I = CASES["I"]
N_ORBIT = CASE_I.orbit.mean_motion_rad_s  # rad/s
ZERO_P = np.zeros(N_UNKNOWNS)
# Natural scale of each component of dx/dt: angle rates ~ n, accelerations ~ n^2.
XDOT_SCALE = np.array([N_ORBIT, N_ORBIT, N_ORBIT, N_ORBIT**2, N_ORBIT**2, N_ORBIT**2, N_ORBIT, N_ORBIT**2])


def with_damping(satellite, damping_n_m_s_per_rad):
    return dataclasses.replace(
        satellite, damper=dataclasses.replace(satellite.damper, damping_n_m_s_per_rad=damping_n_m_s_per_rad)
    )


def xdot(model, t, x, p=ZERO_P):
    return np.array(model.f(t, x, p)).ravel()


def jacobi_along(model, t, x):
    return np.array([float(model.jacobi(tk, xk, ZERO_P, 1.0)) for tk, xk in zip(t, x)])


def simpson(y, t):
    """Composite Simpson rule on an even number of equal intervals."""
    assert len(t) % 2 == 1
    h = (t[-1] - t[0]) / (len(t) - 1)
    return h / 3.0 * (y[0] + y[-1] + 4.0 * y[1:-1:2].sum() + 2.0 * y[2:-1:2].sum())


def big_motion(model):
    """Several degrees in each attitude angle and the damper 30 deg off its rest (swings ~45 deg)."""
    return equilibrium_state(model) + np.r_[np.radians([3.0, -4.0, 5.0]), 0.0, 0.0, 0.0, math.radians(30.0), 0.0]


# --- energy -------------------------------------------------------------------------------------


def test_jacobi_integral_is_constant_without_damping():
    """Undamped, undisturbed: the Jacobi integral is a constant of the motion in the orbit frame.

    Tolerance 1e-8 of |E|: CVODES at reltol 1e-11 over five orbits loses ~1e-9 (measured 1.2e-9, Adams; 8.5e-10 BDF);
    a missing or wrong torque term would show at the 1e-3 level.
    """
    model = build_model(with_damping(ACTUAL, 0.0), CASE_I, UNDISTURBED)
    t = np.linspace(0.0, 5.0 * model.period_s, 501)
    x = cvodes_propagate(model, big_motion(model), 0.0, t)
    energy = jacobi_along(model, t, x)
    assert np.degrees(np.ptp(x[:, 6])) > 40.0  # the damper really swings by tens of degrees
    assert np.max(np.abs(energy - energy[0])) < 1e-8 * abs(energy[0])


def test_jacobi_rate_equals_minus_damper_power_at_any_state():
    """dE/dt = (dE/dx) f + dE/dt|_x equals minus the hinge power c (d delta/dt)^2, identically.

    Exact symbolic identity (CasADi AD); tolerance 1e-12 of n |E|, i.e. round-off only.
    """
    rng = np.random.default_rng(20240601)
    for satellite in (ACTUAL, ASSUMED):
        model = build_model(satellite, CASE_I, UNDISTURBED)
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", 8)
        energy = model.jacobi(t, x, ZERO_P, 1.0)
        rate = ca.jacobian(energy, x) @ model.f(t, x, ZERO_P) + ca.jacobian(energy, t)
        fn = ca.Function("energy_rate", [t, x], [rate, model.dissipation(x, ZERO_P), energy])
        for _ in range(5):
            state = (
                equilibrium_state(model)
                + np.r_[
                    np.radians(rng.normal(0.0, 5.0, 3)),
                    rng.normal(0.0, N_ORBIT, 3),
                    math.radians(30.0) * rng.normal(),
                    N_ORBIT * rng.normal(),
                ]
            )
            e_rate, power, e = (float(v) for v in fn(rng.uniform(0.0, 1e4), state))
            assert power > 0.0
            assert abs(e_rate + power) < 1e-12 * N_ORBIT * abs(e)


def test_energy_drop_equals_dissipated_energy():
    """With damping, E(0) - E(T) = integral of the hinge power over two orbits.

    Simpson's rule at 500 points an orbit is accurate to ~1e-8 of the loss (power varies at
    <= 4 cycles an orbit); CVODES adds ~1e-9 of |E|. Tolerance 1e-6 of the loss.
    """
    model = build_model(ACTUAL, CASE_I, UNDISTURBED)
    t = np.linspace(0.0, 2.0 * model.period_s, 1001)
    x = cvodes_propagate(model, big_motion(model), 0.0, t)
    energy = jacobi_along(model, t, x)
    power = np.array([float(model.dissipation(xk, ZERO_P)) for xk in x])
    lost = simpson(power, t)
    assert lost > 0.3 * (energy[0] - float(model.jacobi(0.0, equilibrium_state(model), ZERO_P, 1.0)))  # real damping
    assert abs((energy[0] - energy[-1]) - lost) < 1e-6 * lost


# --- linear modes -------------------------------------------------------------------------------


ODD_INERTIA = dataclasses.replace(
    ASSUMED, inertia_kg_m2=(2600.0, 3500.0, 1000.0, 58.8, 0.0, 0.0)
)  # same I12: still principal


@pytest.mark.parametrize("satellite", [ASSUMED, ODD_INERTIA], ids=["assumed", "other-inertia"])
def test_locked_damper_libration_frequencies(satellite):
    """Rigid satellite: pitch sqrt(3 (I1 - I3)/I2) and the roll-yaw quartic, in units of n.

    Closed forms of the linearized rigid gravity-gradient satellite; tolerance 1e-6 relative
    (the eigenvalue solver is good to ~1e-14).
    """
    inertia = satellite.total_inertia_v()
    principal, vectors = np.linalg.eigh(inertia)
    i1, i2, i3 = (principal[np.argmax(np.abs(vectors[axis]))] for axis in range(3))  # v1 roll, v2 pitch, v3 yaw
    pitch = math.sqrt(3.0 * (i1 - i3) / i2)
    k_r, k_y = (i2 - i3) / i1, (i2 - i1) / i3
    b = 1.0 + 3.0 * k_r + k_r * k_y
    root = math.sqrt(b * b - 16.0 * k_r * k_y)
    expected = sorted([pitch, math.sqrt(0.5 * (b - root)), math.sqrt(0.5 * (b + root))])
    modes = linear_modes(satellite, CASE_I, dataclasses.replace(UNDISTURBED, damper_locked=True))
    assert len(modes) == 3
    np.testing.assert_allclose([m.frequency_per_orbit for m in modes], expected, rtol=1e-6)
    assert all(abs(m.damping_ratio) < 1e-9 for m in modes)  # nothing dissipates with the hinge locked


def test_actual_satellite_is_linearized_at_its_own_rest_state():
    """Table 1 actual: its products and boom angles tilt the rest attitude; at that point the locked
    hinge dissipates nothing (damping < 1e-9; linearizing at the assumed equilibrium gave 1e-4)."""
    from ggfit.model.dynamics import build_model
    from ggfit.model.equilibrium import rest_state
    from ggfit.model.satellite import ACTUAL

    model = build_model(ACTUAL, CASE_I, UNDISTURBED)
    x = rest_state(model)
    assert np.max(np.abs(np.array(model.f(0.0, x, np.zeros(9))))) < 1e-14
    assert 0.01 < np.max(np.abs(np.degrees(x[0:3]))) < 2.0  # tilted, by a fraction of a degree
    locked = linear_modes(ACTUAL, CASE_I, dataclasses.replace(UNDISTURBED, damper_locked=True))
    assert len(locked) == 3 and all(abs(m.damping_ratio) < 1e-9 for m in locked)


def test_free_damper_modes_are_damped():
    """With the hinge free, all four libration modes decay (the damper takes energy from each)."""
    modes = linear_modes(ASSUMED, CASE_I)
    assert len(modes) == 4
    assert all(0.0 < m.damping_ratio < 1.0 and math.isfinite(m.time_constant_orbits) for m in modes)


# --- equilibrium --------------------------------------------------------------------------------

SYMMETRIC = dataclasses.replace(  # zero products, equal booms (as in ASSUMED), rod along v1: J diagonal
    ASSUMED,
    inertia_kg_m2=(3000.0, 3700.0, 700.0, 0.0, 0.0, 0.0),
    damper=dataclasses.replace(ASSUMED.damper, azimuth_deg=0.0, bias_deg=0.0),
)


@pytest.mark.parametrize("satellite", [SYMMETRIC, ASSUMED], ids=["symmetric", "assumed-diagonal-total"])
def test_principal_satellite_rests_at_equilibrium(satellite):
    """A satellite principal in v feels no gravity-gradient torque at b = o: x_eq is a fixed point.

    Tolerance 1e-14 of n (rates) and n^2 (accelerations): machine precision with the 1e-15
    relative round-off of eta's product cancellation in ASSUMED.
    """
    np.testing.assert_allclose(np.diag(np.diag(satellite.total_inertia_v())), satellite.total_inertia_v(), atol=1e-10)
    model = build_model(satellite, CASE_I, UNDISTURBED)
    x_eq = equilibrium_state(model)
    for t in (0.0, 1234.5, 0.37 * model.period_s):
        assert np.all(np.abs(xdot(model, t, x_eq)) <= 1e-14 * XDOT_SCALE)


def test_fit_unknowns_zero_is_the_assumed_satellite():
    """p = 0 adds nothing, and p's d and m act exactly as a centre-of-mass offset and a dipole.

    d is from the centre of mass to the geometric centre, so d = -com_offset. Round-off only:
    1e-15 relative for p = 0 (same expression), 1e-13 of the component's scale for d and m.
    """
    rng = np.random.default_rng(7)
    model = build_model(ASSUMED, CASE_I)
    again = build_model(dataclasses.replace(ASSUMED), CASE_I)
    d, m = np.array([0.12, -0.05, 0.03]), np.array([-1.3e-6, 0.7e-6, -2.3e-6])
    shifted = build_model(dataclasses.replace(ASSUMED, com_offset_m=tuple(-d), dipole_wb_m=tuple(m)), CASE_I)
    for _ in range(5):
        t = rng.uniform(0.0, 5.0 * model.period_s)
        x = (
            equilibrium_state(model)
            + np.r_[
                np.radians(rng.normal(0, 3, 3)),
                rng.normal(0, 0.1 * N_ORBIT, 3),
                np.radians(rng.normal(0, 10)),
                0.1 * N_ORBIT * rng.normal(),
            ]
        )
        base = xdot(model, t, x)
        np.testing.assert_allclose(xdot(again, t, x, ZERO_P), base, rtol=1e-15, atol=0.0)
        with_p = xdot(model, t, x, np.r_[0.0, 0.0, 0.0, d, m])
        assert np.all(np.abs(with_p - xdot(shifted, t, x)) <= 1e-13 * XDOT_SCALE)
        assert np.any(np.abs(with_p - base) > 1e-9 * XDOT_SCALE)  # d and m do change the motion


@pytest.mark.parametrize("alpha_deg", [(0.5, -0.3, 1.2), (10.0, -20.0, 30.0)])
def test_misalignment_offsets_the_equilibrium_by_alpha(alpha_deg):
    """Undisturbed, the body b rests where v (the principal axes) is aligned with o: attitude = alpha.

    Machine precision: 1e-14 of n and n^2; the attitude angles equal alpha to 1e-15 rad.
    """
    alpha = np.radians(alpha_deg)
    model = build_model(ASSUMED, CASE_I, UNDISTURBED)
    x_eq = equilibrium_state(model, alpha)
    np.testing.assert_allclose(x_eq[0:3], alpha, rtol=0.0, atol=1e-15)
    p = np.r_[alpha, np.zeros(6)]
    for t in (0.0, 2000.0):
        assert np.all(np.abs(xdot(model, t, x_eq, p)) <= 1e-14 * XDOT_SCALE)
    assert np.any(np.abs(xdot(model, 0.0, equilibrium_state(model), p)) > 1e-6 * XDOT_SCALE)  # b = o is not at rest


# --- environment --------------------------------------------------------------------------------


def facet_force_per_length(axis, sun, diameter_m, reflectivity, count=20000):
    """Sum over `count` flat strips around the cylinder: each lit strip (n.s > 0) takes
    -P w cos(i) [(1 - rho) s + 2 rho cos(i) n], w the strip's width per unit length."""
    normal_part = sun - (sun @ axis) * axis
    u = normal_part / np.linalg.norm(normal_part)
    w = np.cross(axis, u)
    phi = 2.0 * np.pi * (np.arange(count) + 0.5) / count
    n = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * w
    cos_i = n @ sun
    lit = cos_i > 0.0
    width = 0.5 * diameter_m * 2.0 * np.pi / count
    c_i = cos_i[lit, None]
    return (
        -const.SOLAR_PRESSURE_N_M2 * width * c_i * ((1.0 - reflectivity) * sun + 2.0 * reflectivity * c_i * n[lit])
    ).sum(axis=0)


@pytest.mark.parametrize("g_deg", [5.0, 30.0, 60.0, 90.0, 135.0])
@pytest.mark.parametrize("reflectivity", [0.0, 0.5, 0.88, 1.0])
def test_cylinder_force_equals_sum_over_facets(g_deg, reflectivity):
    """The closed form f = -P D sin g [(1 - rho) s + 4/3 rho sin g u] is the facet integral.

    20000 strips converge as 1/N^2 (measured 4e-9 relative); tolerance 1e-6 relative.
    """
    rng = np.random.default_rng(int(g_deg * 10 + reflectivity * 100))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    across = np.cross(axis, rng.normal(size=3))
    across /= np.linalg.norm(across)
    g = math.radians(g_deg)
    sun = math.cos(g) * axis + math.sin(g) * across
    closed = np.array(env.cylinder_force_per_length(ca.DM(axis), ca.DM(sun), 0.0114, reflectivity)).ravel()
    summed = facet_force_per_length(axis, sun, 0.0114, reflectivity)
    assert np.linalg.norm(closed - summed) < 1e-6 * np.linalg.norm(closed)


def test_cylinder_end_on_feels_no_force():
    """Sunline along the axis: no lit side area, so no force (below 1e-12 of P D)."""
    axis = np.array([0.0, 0.6, 0.8])
    force = np.array(env.cylinder_force_per_length(ca.DM(axis), ca.DM(axis), 0.0114, 0.9)).ravel()
    assert np.linalg.norm(force) < 1e-12 * const.SOLAR_PRESSURE_N_M2 * 0.0114


@pytest.mark.parametrize("name", list(CASES))
def test_shadow_fraction_matches_closed_form(name):
    """Time in the cylindrical shadow from the integrator's pieces, and from dense sampling of
    is_sunlit, equals the closed form. Pieces: 1e-9 s an orbit (round-off of the edge times);
    sampling 10^5 points an orbit: 2e-5 of an orbit (two samples' worth)."""
    case = CASES[name]
    period = case.orbit.period_s
    expected = env.shadow_fraction_closed_form(case)
    grid = pieces(case, np.linspace(0.0, 3.0 * period, 31))
    dark_s = float(np.sum(np.diff(grid.t) * (1.0 - grid.lit)))
    assert abs(dark_s - 3.0 * expected * period) < 3e-9 * period
    t = (np.arange(100000) + 0.5) * period / 100000
    assert abs(np.mean(~env.is_sunlit(case, t)) - expected) < 2e-5


def test_shadow_durations_of_cases_i_and_ii():
    """Case I (sunline in the orbit plane): shadow half-arc asin(R_E/a) about the anti-sun point,
    34.6 min of 113.8 min (30 %); case II (sun 60 deg above the plane): no shadow at 1400 km.
    Exact geometry to 1e-9 min."""
    case = CASE_I
    period_min = case.orbit.period_s / 60.0
    minutes = env.shadow_fraction_closed_form(case) * period_min
    assert abs(minutes - period_min * math.asin(const.R_EARTH_M / case.orbit.radius_m) / math.pi) < 1e-9
    assert 34.0 < minutes < 35.0 and 113.0 < period_min < 115.0
    assert 0.29 < minutes / period_min < 0.32
    assert env.shadow_fraction_closed_form(CASES["II"]) == 0.0
    assert env.shadow_boundaries(CASES["II"], 0.0, 10.0 * CASES["II"].orbit.period_s).size == 0


@pytest.mark.parametrize("name", ["I", "III", "IV"])
def test_shadow_edges_lie_on_the_cylinder(name):
    """At each entry and exit time the satellite is R_E from the shadow axis, behind the Earth (1 mm)."""
    case = CASES[name]
    s_i = env.sun_direction_i(case.sun)
    edges = env.shadow_boundaries(case, 0.0, 2.0 * case.orbit.period_s)
    assert edges.size == 4
    for t in edges:
        r = case.orbit.radius_m * np.array(env.orbit_position_velocity_unit(float(t), case.orbit)[0]).ravel()
        along = r @ s_i
        assert along < 0.0
        assert abs(np.linalg.norm(r - along * s_i) - const.R_EARTH_M) < 1e-3


@pytest.mark.parametrize("name", ["I", "IV"])
def test_smooth_shadow_switch_agrees_away_from_edges(name):
    """The fit's smooth switch (3 km wide) equals the hard test to 1e-12 more than 30 s
    (> 100 km of flight) from an edge, and is exactly 0/1 with width 0 everywhere."""
    case = CASES[name]
    period = case.orbit.period_s
    t = np.linspace(0.0, period, 4001)
    edges = env.shadow_boundaries(case, -period, 2.0 * period)
    far = np.min(np.abs(t[:, None] - edges[None, :]), axis=1) > 30.0
    hard = env.is_sunlit(case, t).astype(float)
    s_i = ca.DM(env.sun_direction_i(case.sun))
    tau = ca.SX.sym("t")
    r_i = case.orbit.radius_m * env.orbit_position_velocity_unit(tau, case.orbit)[0]
    smooth = ca.Function("smooth", [tau], [env.sunlit_fraction(r_i, s_i, 3000.0)]).map(t.size)
    sharp = ca.Function("sharp", [tau], [env.sunlit_fraction(r_i, s_i, 0.0)]).map(t.size)
    np.testing.assert_allclose(np.array(smooth(t)).ravel()[far], hard[far], rtol=0.0, atol=1e-12)
    np.testing.assert_array_equal(np.array(sharp(t)).ravel(), hard)


def test_dipole_field_strength_at_equator_and_pole():
    """Centred dipole at 1400 km: |B| = B0 (R_E/r)^3 on the magnetic equator, twice that at the
    pole; the equatorial field points north (the moment points south). 1e-12 relative."""
    field = CASE_I.field
    radius = CASE_I.orbit.radius_m
    b_eq = field.equatorial_field_t * (const.R_EARTH_M / radius) ** 3
    assert 16.5e-6 < b_eq < 17.5e-6  # about 17000 nT at 1400 km
    t = 1000.0
    axis = np.array(env.dipole_axis_i(t, field)).ravel()
    normal = np.cross(axis, [0.3, -0.2, 0.9])
    normal /= np.linalg.norm(normal)
    at_pole = np.array(env.dipole_field_i(t, ca.DM(axis), radius, field)).ravel()
    at_equator = np.array(env.dipole_field_i(t, ca.DM(normal), radius, field)).ravel()
    assert abs(np.linalg.norm(at_pole) - 2.0 * b_eq) < 1e-12 * b_eq
    assert abs(np.linalg.norm(at_equator) - b_eq) < 1e-12 * b_eq
    assert at_equator @ axis < 0.0 and axis[2] < 0.0  # field antiparallel to the moment, which points south


# --- integrators and the truth ------------------------------------------------------------------


@pytest.fixture(scope="module")
def settled_case_i():
    """Table 1 actual, case I, at t = 0 after the standard settle (25 orbits)."""
    return simulate(ACTUAL, CASE_I, [0.0]).x[0]


@pytest.mark.parametrize(("stepping", "bound_deg"), [(None, 1e-3), (("rk4", 3), 1e-3)], ids=["fit dp5", "rk4 x3"])
def test_fit_integrator_matches_cvodes_truth(settled_case_i, stepping, bound_deg):
    """The fit's steps (one Dormand-Prince 5 step per 0.3 rad of arc, split at the shadow edges) follow CVODES
    within 0.001 deg in roll, pitch, yaw and the damper over five orbits (measured 9e-5 deg attitude, 2.2e-4 deg
    damper; three RK4 steps, 12 evaluations to DP5's 6: 4e-5 and 1e-4 deg), well inside the 0.1 deg sensor noise."""
    from ggfit.estimation.shooting import MultipleShooting
    from ggfit.simulation.integrators import Stepping, interval

    model = build_model(ACTUAL, CASE_I, truth_physics())
    step = interval(model, MultipleShooting().stepping if stepping is None else Stepping(*stepping))
    t = np.arange(0.0, 5.0 * model.period_s, const.OBSERVATION_ARC_RAD / model.mean_motion_rad_s)
    truth = cvodes_propagate(model, settled_case_i, 0.0, t)
    grid = pieces(CASE_I, t)
    states = [settled_case_i]
    for k, lit in enumerate(grid.lit):
        states.append(np.array(step(grid.t[k], states[-1], np.zeros(9), grid.t[k + 1] - grid.t[k], lit)).ravel())
    fast = np.vstack(states)[grid.output_index]
    error_deg = np.degrees(np.abs(fast - truth)[:, [0, 1, 2, 6]]).max(axis=0)
    assert np.all(error_deg < bound_deg), error_deg
    assert np.max(error_deg) > 1e-6  # a fixed step, not CVODES again: the test can fail


def test_prediction_integrator_matches_cvodes_over_a_settle_and_a_day():
    """The prediction's RK4 (steps <= 60 s) follows CVODES within 1e-4 deg over the 25-orbit settle from
    equilibrium and 24 h of case IV, with the nine unknowns off zero (measured 8e-6 deg roll, 2e-5 deg
    damper): a thousandth of the 0.1 deg prediction errors the studies report."""
    from ggfit.estimation.fit import fitting_model
    from ggfit.model.unknowns import SCALES

    model = fitting_model(CASES["IV"])
    params = np.asarray(SCALES[:9]) * np.array([3.0, -2.0, 5.0, -1.6, 0.0, 0.4, 2.0, -1.0, 3.0])
    start = -25 * model.period_s
    t = np.r_[start, np.linspace(0.0, 86400.0, 361)]
    x0 = equilibrium_state(model, params[0:3])
    truth = cvodes_propagate(model, x0, start, t, params)
    fast = fixed_step_propagate(model, x0, start, t, params)
    error_deg = np.degrees(np.abs(fast - truth)[:, [0, 1, 2, 6]]).max(axis=0)
    assert np.all(error_deg < 1e-4), error_deg
    with compiled.settings(compile=False):
        vm = fixed_step_propagate(model, x0, start, t[:50], params)
    assert np.abs(vm - fast[:50]).max() < 1e-12


def test_truth_has_settled_after_25_orbits():
    """Settling 25 or 45 orbits gives the same five orbits of case I within 5e-4 deg: the slowest
    mode (2.4 orbits) has decayed by exp(-10) ~ 5e-5 of its start-up amplitude of a few degrees
    (measured 1.5e-4 deg, in yaw and the damper)."""
    t = orbit_grid(CASE_I, 5.0, 60)
    short = simulate(ACTUAL, CASE_I, t, settle_orbits=25)
    long = simulate(ACTUAL, CASE_I, t, settle_orbits=45)
    diff_deg = np.degrees(np.abs(short.x - long.x)[:, [0, 1, 2, 6]]).max()
    assert diff_deg < 5e-4, diff_deg


@pytest.mark.parametrize("name", ["II", "IV"])
def test_truth_integrator_is_within_1e_7_deg_of_a_100x_tighter_solve(name, monkeypatch):
    """The truth's CVODES (Adams, reltol 1e-11) over the 25-orbit settle and five orbits, with the nine
    unknowns off zero, against the same at 100x tighter tolerances. 1e-7 deg is a hundred-thousandth of the
    finest instrument's 0.01 deg (measured 6e-9 deg in II and IV; reltol 1e-8 gives 2.7e-6)."""
    from ggfit.estimation.fit import fitting_model
    from ggfit.model.unknowns import SCALES
    from ggfit.simulation import integrators

    model = fitting_model(CASES[name])
    params = np.asarray(SCALES[:9]) * np.array([3.0, -2.0, 5.0, -1.6, 0.0, 0.4, 2.0, -1.0, 3.0])
    start = -25 * model.period_s
    t = np.r_[start, orbit_grid(CASES[name], 5.0, 40)]
    x0 = equilibrium_state(model, params[0:3])
    truth = cvodes_propagate(model, x0, start, t, params)
    tight = dict(integrators.CVODES_OPTIONS, abstol=1e-15, reltol=1e-13)
    monkeypatch.setattr(integrators, "CVODES_OPTIONS", tight)
    reference = cvodes_propagate(model, x0, start, t, params)
    error_deg = np.degrees(np.abs(truth - reference)[:, [0, 1, 2, 6]]).max()
    assert error_deg < 1e-7, error_deg
