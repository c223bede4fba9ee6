"""The attitude on an eccentric orbit: the pitch forced at orbit rate, and the tabulated environment's model."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ggfit.model.cases import CASES
from ggfit.model.dynamics import UNDISTURBED, build_model
from ggfit.model.equilibrium import equilibrium_state
from ggfit.model.satellite import ASSUMED
from ggfit.simulation.integrators import cvodes_propagate

# A principal satellite (zero products, rod along v1 at zero bias): pitch decouples from roll and yaw.
PRINCIPAL = dataclasses.replace(
    ASSUMED,
    inertia_kg_m2=(3000.0, 3700.0, 700.0, 0.0, 0.0, 0.0),
    damper=dataclasses.replace(ASSUMED.damper, azimuth_deg=0.0, bias_deg=0.0),
)
LOCKED = dataclasses.replace(UNDISTURBED, damper_locked=True)


def test_eccentricity_forces_pitch_at_orbit_rate():
    """e = 0.001, torques other than gravity gradient off, hinge locked: pitch = 2e/(3K - 1) sin M within 2 %.

    Linearized: theta'' + 3 K n^2 theta = -nu'' = 2 e n^2 sin M (nu the true anomaly), K = (J11 - J33)/J22 of
    the locked system. The free libration (sqrt(3K) n) left by the start is fitted beside it; the 2 % allow the
    O(e) terms the linearization drops (n^2 (a/r)^3 against n^2) and the least-squares split of the two tones.
    """
    e = 0.001
    orbit = dataclasses.replace(CASES["I"].orbit, eccentricity=e, perigee_deg=0.0, phase_deg=0.0)
    case = dataclasses.replace(CASES["I"], orbit=orbit)
    model = build_model(PRINCIPAL, case, LOCKED)
    x0 = equilibrium_state(model)
    inertia = np.array(model.mass_properties(0.0, x0, np.zeros(9), 1.0)[0])
    k = (inertia[0, 0] - inertia[2, 2]) / inertia[1, 1]
    n, period = orbit.mean_motion_rad_s, orbit.period_s
    t = np.linspace(0.0, 12 * period, 1201)
    pitch = cvodes_propagate(model, x0, 0.0, t)[:, 1]
    free = math.sqrt(3.0 * k) * n
    basis = np.column_stack([np.sin(n * t), np.cos(n * t), np.sin(free * t), np.cos(free * t), np.ones_like(t)])
    coef, *_ = np.linalg.lstsq(basis, pitch, rcond=None)
    amplitude = math.hypot(coef[0], coef[1])
    expected = 2.0 * e / (3.0 * k - 1.0)
    assert abs(amplitude / expected - 1.0) < 0.02, (amplitude, expected, k)
    assert abs(coef[1]) < 0.05 * amplitude  # in phase with sin M: the peak a quarter orbit after perigee
    residual = pitch - basis @ coef
    assert np.max(np.abs(residual)) < 0.05 * amplitude


def test_circular_orbit_through_the_table_matches_the_closed_form():
    """The circular orbit forced through the table (e = 1e-12, below any effect) against the closed form: within
    1e-5 of each rate (or of its scale n, n^2 where smaller). The B-spline on 60 s knots reads the frame to 2.4e-8 rad and the field,
    whose harmonics reach 3n, to (5/384)(3 n h)^4 = 1e-5 of it (0.01 nT): the table and the exact path agree."""
    orbit = dataclasses.replace(CASES["II"].orbit, eccentricity=1e-12)
    tabled = build_model(ASSUMED, dataclasses.replace(CASES["II"], orbit=orbit))
    exact = build_model(ASSUMED, CASES["II"])
    rng = np.random.default_rng(5)
    n = CASES["II"].orbit.mean_motion_rad_s
    scale = np.array([n, n, n, n * n, n * n, n * n, n, n * n])
    for t in rng.uniform(-86400.0, 86400.0, 20):
        x = equilibrium_state(exact) + rng.normal(0.0, 0.02, 8) * np.r_[1, 1, 1, n, n, n, 1, n]
        p = rng.normal(0.0, 1e-3, 9)
        a = np.array(tabled.f_lit(t, x, p, 1.0)).ravel()
        b = np.array(exact.f_lit(t, x, p, 1.0)).ravel()
        error = np.abs(a - b) / np.maximum(np.abs(b), scale)
        assert np.max(error) < 1e-5, error
