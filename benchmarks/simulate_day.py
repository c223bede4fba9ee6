"""How long does one simulated day take, by the CVODES truth and by the fixed steps of the fit and the predictions?

Case I, Table 1 actual, full physics, 24 h starting from the state after the standard settle
(SETTLE_ORBITS orbits, computed once and not timed). CVODES (abstol 1e-13, reltol 1e-11)
reports a state every 60 s. The fixed steps: the fit's, one Dormand-Prince 5 step per 0.3 rad
of orbital arc (327 s a step), and the former three RK4 steps there (109 s a step), each one
call per interval; the predictions' RK4 in steps of at most 60 s as one compiled call
(`fixed_step_propagate`). All split at the shadow edges. Prints the median of several repeats,
the ratio to CVODES, and the largest angle error against CVODES at common times.

    python benchmarks/simulate_day.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from ggfit.estimation.shooting import MultipleShooting
from ggfit.model.cases import CASES
from ggfit.model.constants import OBSERVATION_ARC_RAD
from ggfit.model.dynamics import build_model
from ggfit.model.satellite import ACTUAL
from ggfit.simulation.integrators import Stepping, cvodes_propagate, fixed_step_propagate, interval_propagate
from ggfit.simulation.simulate import SETTLE_ORBITS, simulate, truth_physics

DAY_S = 86400.0
OUTPUT_STEP_S = 60.0
ANGLES = [0, 1, 2, 6]  # roll, pitch, yaw, damper


def timed(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times), result


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5, help="timed runs of each integrator (default 5)")
    args = parser.parse_args(argv)

    case = CASES["I"]
    model = build_model(ACTUAL, case, truth_physics())
    x0 = simulate(ACTUAL, case, [0.0]).x[0]
    t_out = np.arange(0.0, DAY_S + 0.5 * OUTPUT_STEP_S, OUTPUT_STEP_S)
    t_arc = np.arange(0.0, DAY_S, OBSERVATION_ARC_RAD / model.mean_motion_rad_s)
    t_arc = np.r_[t_arc, DAY_S]

    cvodes_propagate(model, x0, 0.0, t_out[:3])  # build the integrator once, outside the timing
    fit = MultipleShooting().stepping
    fixed_step_propagate(model, x0, 0.0, t_out)  # build the compiled mapaccum once, outside the timing
    runs = {
        "cvodes, output every 60 s": lambda: cvodes_propagate(model, x0, 0.0, t_out),
        "dp5, 1 step per 0.3 rad": lambda: interval_propagate(model, x0, t_arc, stepping=fit),
        "rk4, 3 steps per 0.3 rad": lambda: interval_propagate(model, x0, t_arc, stepping=Stepping("rk4", 3)),
        "rk4 <= 60 s, one call": lambda: fixed_step_propagate(model, x0, 0.0, t_out),
    }
    results = {}
    print(f"one day of case I (actual satellite) after {SETTLE_ORBITS} settle orbits; {args.repeats} repeats each")
    for name, fn in runs.items():
        median, best, x = timed(fn, args.repeats)
        results[name] = (median, x)
        print(f"{name:<28} median {median:8.3f} s   best {best:8.3f} s")

    truth = results["cvodes, output every 60 s"]
    cv_time = truth[0]
    truth_arc = cvodes_propagate(model, x0, 0.0, t_arc)
    for name, t_grid, reference in (
        ("dp5, 1 step per 0.3 rad", t_arc, truth_arc),
        ("rk4, 3 steps per 0.3 rad", t_arc, truth_arc),
        ("rk4 <= 60 s, one call", t_out, truth[1]),
    ):
        median, x = results[name]
        err = np.degrees(np.abs(x - reference)[:, ANGLES]).max(axis=0)
        print(
            f"{name:<28} cvodes/this time ratio {cv_time / median:6.1f}   max error vs cvodes (deg): "
            f"roll {err[0]:.1e} pitch {err[1]:.1e} yaw {err[2]:.1e} damper {err[3]:.1e}"
        )


if __name__ == "__main__":
    main()
