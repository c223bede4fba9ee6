"""The rest state: where the undisturbed satellite stays still in the orbit frame.

`equilibrium_state` is the paper's equilibrium for a misalignment alpha (v along o, the damper at its
rest angle), exact for a satellite principal in v; `rest_state` solves f(x) = 0 of the undisturbed
model (Newton) for one whose products of inertia tilt it slightly, such as Table 1 actual.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ggfit.model import environment as env
from ggfit.model.dynamics import N_STATES, UNDISTURBED, Model, build_model, euler_321
from ggfit.model.unknowns import N_PAPER, THETA_DS

REST_NEWTON_STEPS = 5  # symbolic: from delta = 0, residual at rounding level for biases up to a few deg (tests)
NUMERIC_STEPS = 20  # numeric: at most this many steps, stopping when one changes delta by < 1e-14 rad


def _rest_newton(model: Model) -> ca.Function:
    """One Newton step delta -> delta - acc / (d acc / d delta) of the undisturbed rod at alpha = 0."""
    undisturbed = build_model(model.satellite, model.case, UNDISTURBED, damper_bias_unknown=True)
    rate = ca.DM(env.orbit_rate_o(model.case.orbit))
    d, th = ca.SX.sym("delta"), ca.SX.sym("theta_ds")
    acc = undisturbed.f(0.0, ca.vertcat(ca.DM.zeros(3), rate, d, 0.0), ca.vertcat(ca.DM.zeros(N_PAPER), th))[7]
    return ca.Function("rest_newton", [d, th], [d - acc / ca.jacobian(acc, d)])


def damper_rest_angle(model: Model, theta_ds=0.0):
    """delta where the hinge spring balances the gravity-gradient torque on the rod, whatever alpha (the whole
    satellite turns with it). A number for a number theta_ds; for a CasADi symbol REST_NEWTON_STEPS steps written
    out, so that the steady start and its Jacobian follow theta_ds exactly."""
    symbolic = isinstance(theta_ds, (ca.SX, ca.MX))
    if not symbolic and model.satellite.damper.bias_deg == 0.0 and theta_ds == 0.0:
        return 0.0
    newton, delta = _rest_newton(model), 0.0
    if symbolic:
        for _ in range(REST_NEWTON_STEPS):
            delta = newton(delta, theta_ds)
        return delta
    for _ in range(NUMERIC_STEPS):
        step = float(newton(delta, theta_ds)) - delta
        delta += step
        if abs(step) < 1e-14:
            break
    return delta


def equilibrium_expression(model: Model, alpha, theta_ds=0.0):
    """The undisturbed equilibrium for misalignment alpha: attitude alpha, orbit rate, damper at rest."""
    rate = euler_321(alpha) @ ca.DM(env.orbit_rate_o(model.case.orbit))
    return ca.vertcat(alpha[0], alpha[1], alpha[2], rate, damper_rest_angle(model, theta_ds), 0)


def equilibrium_state(model: Model, alpha=(0.0, 0.0, 0.0), theta_ds: float = 0.0) -> np.ndarray:
    """Numeric equilibrium state (near-equilibrium for a disturbed model)."""
    a = ca.SX.sym("a", 3)
    fn = ca.Function("eq", [a], [equilibrium_expression(model, a, theta_ds)])
    return np.array(fn(np.asarray(alpha, dtype=float))).ravel()


def params_equilibrium(model: Model, params) -> np.ndarray:
    """The equilibrium state of params: its alpha and, if the model carries it, its theta_ds."""
    params = np.asarray(params, dtype=float)
    if params.shape != (model.n_unknowns,):
        raise ValueError(f"the model takes {model.n_unknowns} unknowns, got a vector of shape {params.shape}")
    return equilibrium_state(model, params[0:3], float(params[THETA_DS]) if model.n_unknowns > THETA_DS else 0.0)


def rest_state(model: Model) -> np.ndarray:
    """The state where the undisturbed model is at rest in the orbit frame: f(x) = 0, by Newton (`equilibrium_state`
    for a satellite principal in v; Table 1 actual's products of inertia and boom angles tilt it slightly)."""
    start = equilibrium_state(model)
    free = 6 if model.physics.damper_locked else N_STATES  # a locked hinge keeps its angle
    z = ca.SX.sym("z", free)
    x = ca.vertcat(z, ca.DM(start[free:])) if free < N_STATES else z
    residual = ca.Function("rest", [z], [model.f(0.0, x, np.zeros(model.n_unknowns))[:free]])
    solver = ca.rootfinder("rest_solver", "newton", residual, {"abstol": 1e-14, "max_iter": 50, "error_on_fail": True})
    return np.r_[np.array(solver(start[:free])).ravel(), start[free:]]
