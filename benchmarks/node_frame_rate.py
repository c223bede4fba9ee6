"""Does the orbit frame's out-of-plane rate matter where the node regresses? The truth with it and without it.

Table 1 actual on a circular 1400-km orbit whose node regresses by J2 (experiment.horizon.moving_case,
the sun moving), from its steady start 25 orbits before t = 0, by the horizon's 60-s RK4: once with the
frame's full angular velocity (environment.orbit_rate_at: dOmega sin i cos u about o1, -(n + dOmega
cos i) about o2, -dOmega sin i sin u about o3), once with its o2 part alone. Prints the largest
difference of roll, pitch, yaw and pointing over --days.

    python benchmarks/node_frame_rate.py [--days 10] [--inclinations 101.4,60]
"""

from __future__ import annotations

import argparse

import casadi as ca
import numpy as np

from ggfit.experiment.horizon import horizon_times, moving_case
from ggfit.model import environment as env
from ggfit.model.cases import Case, Orbit, Sun
from ggfit.model.dynamics import build_model
from ggfit.model.equilibrium import equilibrium_state
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.integrators import fixed_step_propagate
from ggfit.simulation.simulate import SETTLE_ORBITS, truth_physics


def truth(case: Case, t: np.ndarray) -> np.ndarray:
    model = build_model(ACTUAL, case, truth_physics())
    zero = np.zeros(model.n_unknowns)
    start = -SETTLE_ORBITS * model.period_s
    return fixed_step_propagate(model, equilibrium_state(model), start, np.r_[start, t], zero)[1:]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--days", type=float, default=10.0)
    parser.add_argument("--inclinations", default="101.4,60")
    args = parser.parse_args(argv)
    full_rate = env.orbit_rate_at
    for inclination in (float(v) for v in args.inclinations.split(",")):
        case = moving_case(Case(f"i={inclination:g}", Orbit(1400e3, inclination, 0.0, 0.0), Sun(0.0)))
        t = horizon_times(case, args.days, 20)
        full = truth(case, t)
        env.orbit_rate_at = lambda time, orbit: ca.vertcat(0.0, full_rate(time, orbit)[1], 0.0)
        try:
            normal_only = truth(case, t)
        finally:
            env.orbit_rate_at = full_rate
        diff = np.degrees(np.abs(full[:, 0:3] - normal_only[:, 0:3]))
        print(f"inclination {inclination:g} deg, node {case.orbit.node_rate_deg_per_day:+.4f} deg/day, {args.days:g} "
              f"days: largest difference roll {diff[:, 0].max():.4f}, pitch {diff[:, 1].max():.4f}, yaw "
              f"{diff[:, 2].max():.4f}, pointing {np.hypot(diff[:, 0], diff[:, 1]).max():.4f} deg", flush=True)


if __name__ == "__main__":
    main()
