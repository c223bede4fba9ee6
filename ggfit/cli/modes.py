"""``ggfit modes``: the linearized libration modes about the undisturbed equilibrium, as a table or JSON."""

from __future__ import annotations

import json

from ggfit.cli._arguments import case_argument, command, satellite_argument


def add_modes(subparsers) -> None:
    p = command(subparsers, _run_modes)
    satellite_argument(p, "actual")
    case_argument(p, "I", extra=" (the modes depend only on the orbit's altitude)")
    p.add_argument("--json", action="store_true", help='print JSON {"modes": [...]} instead of a table')


def _run_modes(args) -> int:
    """linearized libration modes about the undisturbed equilibrium

    Eigenvalues of the linearized two-body equations (gravity gradient, hinge spring and damper; no
    solar, thermal or magnetic torque) about the equilibrium. Frequency in cycles per orbit (the
    same as the angular frequency in units of the orbit rate n), damping ratio (dimensionless), time
    constant 1/decay rate in orbits.
    """
    from ggfit.io import config
    from ggfit.model.modes import linear_modes

    satellite = config.resolve_satellite(args.satellite)
    case = config.resolve_case(args.case)
    rows = [m.to_json() for m in linear_modes(satellite, case)]
    if args.json:
        print(json.dumps({"modes": rows}, indent=2))
        return 0
    print(f"{'frequency_per_orbit':>20}{'damping_ratio':>15}{'time_constant_orbits':>22}")
    for row in rows:
        tau = "inf" if row["time_constant_orbits"] is None else f"{row['time_constant_orbits']:.4f}"
        print(f"{row['frequency_per_orbit']:>20.4f}{row['damping_ratio']:>15.4f}{tau:>22}")
    return 0
