"""Linearized modes of the undisturbed satellite (gravity gradient and hinge only)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ggfit.model.cases import Case
from ggfit.model.dynamics import N_STATES, UNDISTURBED, Physics, build_model
from ggfit.model.equilibrium import rest_state
from ggfit.model.satellite import Satellite


@dataclass(frozen=True)
class Mode:
    frequency_per_orbit: float  # damped frequency, cycles per orbit
    damping_ratio: float
    time_constant_orbits: float  # 1 / (-Re lambda), in orbits

    def to_json(self) -> dict:
        tau = self.time_constant_orbits
        return {"frequency_per_orbit": float(self.frequency_per_orbit), "damping_ratio": float(self.damping_ratio),
                "time_constant_orbits": float(tau) if math.isfinite(tau) else None}


def linear_modes(satellite: Satellite, case: Case, physics: Physics = UNDISTURBED) -> list[Mode]:
    """Oscillatory modes sorted by frequency, of A = df/dx at the rest state (time-invariant in the orbit frame)."""
    model = build_model(satellite, case, physics)
    x = ca.SX.sym("x", N_STATES)
    jac = ca.Function("A", [x], [ca.jacobian(model.f(0.0, x, np.zeros(model.n_unknowns)), x)])
    a = np.array(jac(rest_state(model)))
    n = case.orbit.mean_motion_rad_s
    modes = []
    for lam in np.linalg.eigvals(a):
        if lam.imag > 1e-12 * n:
            decay = -lam.real
            modes.append(Mode(frequency_per_orbit=lam.imag / n, damping_ratio=decay / abs(lam),
                              time_constant_orbits=(n / (2 * math.pi)) / decay if decay > 0 else math.inf))
    return sorted(modes, key=lambda m: m.frequency_per_orbit)
