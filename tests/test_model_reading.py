"""The model's reading of Table 1 (docs/model.md): product integrals, and bending on the solar geometry only."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ggfit.model.cases import CASES
from ggfit.model.dynamics import UNDISTURBED, Physics, build_model, euler_321
from ggfit.model.equilibrium import rest_state
from ggfit.model.satellite import ACTUAL, ASSUMED, DAMPER_AZIMUTH_DEG

CASE = CASES["I"]


def test_products_are_product_integrals_and_the_rod_cancels_them():
    # Table 1's I12 = 58.8 kg m^2 is an integral of x y dm, so J12 = -58.8; the rod at eta = -37.03 deg
    # cancels it and the whole assumed satellite is principal in v (relative to its largest moment).
    assert DAMPER_AZIMUTH_DEG == pytest.approx(-37.03, abs=0.005)
    assert ASSUMED.main_inertia_v()[0, 1] == -58.8
    total = ASSUMED.total_inertia_v()
    off = total - np.diag(np.diag(total))
    assert np.max(np.abs(off)) < 1e-9 * np.max(total)
    # The actual satellite's products are tensor elements of the opposite sign too.
    j = ACTUAL.main_inertia_v()
    assert (j[0, 1], j[0, 2], j[1, 2]) == (-65.0, -6.6, 5.0)


def _mass_properties(model, lit):
    x = np.r_[0.0, 0.0, 0.0, 0.0, -CASE.orbit.mean_motion_rad_s, 0.0, 0.0, 0.0]
    t = 0.25 * CASE.orbit.period_s  # sun well off every boom axis
    inertia, com = model.mass_properties(t, x, np.zeros(model.n_unknowns), lit)
    return np.array(inertia), np.array(com).ravel(), np.array(model.sun_body(t, x)).ravel()


def test_rigid_by_default_inertia_and_centre_of_mass_same_in_sun_and_shadow():
    model = build_model(ACTUAL, CASE, Physics())
    sun_j, sun_c, _ = _mass_properties(model, 1.0)
    dark_j, dark_c, _ = _mass_properties(model, 0.0)
    assert np.array_equal(sun_j, dark_j) and np.array_equal(sun_c, dark_c)
    np.testing.assert_allclose(dark_c, ACTUAL.com_offset_m, rtol=0, atol=0)


def test_bending_moves_mass_by_the_closed_form_of_the_bowed_booms():
    # Each tip moves away from the sun by L^2 / (2 R) times the sunline's part normal to the boom
    # (curvature sin(g)/R over the length L); the change of inertia and centre of mass is that of the
    # four tip masses, 1.0-1.7 m deflections for Table 1 actual.
    model = build_model(ACTUAL, CASE, Physics(bending_moves_mass=True))
    sun_j, sun_c, s = _mass_properties(model, 1.0)
    dark_j, dark_c, _ = _mass_properties(model, 0.0)
    want_j, want_c = np.zeros((3, 3)), np.zeros(3)
    for boom, axis in zip(ACTUAL.booms, ACTUAL.boom_axes_b()):
        tip = (ACTUAL.sphere_radius_m + boom.length_m) * axis
        deflection = -(boom.length_m**2 / (2.0 * boom.bending_radius_m)) * (s - (s @ axis) * axis)
        assert 0.3 < np.linalg.norm(deflection) < 1.8
        moved = tip + deflection
        want_j += boom.tip_mass_kg * (
            (moved @ moved - tip @ tip) * np.eye(3) - np.outer(moved, moved) + np.outer(tip, tip)
        )
        want_c += boom.tip_mass_kg * deflection / ACTUAL.mass_kg
    np.testing.assert_allclose(sun_j - dark_j, want_j, rtol=1e-12, atol=1e-9)  # kg m^2
    np.testing.assert_allclose(sun_c - dark_c, want_c, rtol=1e-12, atol=1e-12)  # m
    assert np.max(np.abs(want_j - np.diag(np.diag(want_j)))) > 1.0  # products of a few kg m^2


def test_actual_rest_attitude_is_the_principal_axes_of_its_whole_inertia():
    # Undisturbed, the actual satellite rests with its whole inertia (damper at its rest angle) principal
    # in the orbit frame: smallest moment along nadir o3, largest along o2. docs/model.md: (-0.067, -0.122, -0.445) deg.
    x = rest_state(build_model(ACTUAL, CASE, UNDISTURBED))
    np.testing.assert_allclose(np.degrees(x[0:3]), (-0.0674, -0.1222, -0.4448), atol=5e-4)
    inertia = ACTUAL.main_inertia_v() + ACTUAL.damper_inertia_v(x[6])
    _, vectors = np.linalg.eigh(inertia)
    o_in_b = np.array(euler_321(x[0:3]))  # column j: o_j in b
    for o_axis, principal in ((2, vectors[:, 0]), (0, vectors[:, 1]), (1, vectors[:, 2])):
        angle_deg = math.degrees(math.asin(min(1.0, np.linalg.norm(np.cross(o_in_b[:, o_axis], principal)))))
        assert angle_deg < 1e-6
