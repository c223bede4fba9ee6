"""``ggfit simulate``: the true motion (CVODES) over a span, as a CSV and a plot."""

from __future__ import annotations

from ggfit.cli._arguments import (
    MAX_ORBITS,
    PERIOD_MIN,
    case_argument,
    check_outputs,
    command,
    float_in,
    input_paths,
    out_folder,
    points_per_orbit,
    satellite_argument,
)
from ggfit.simulation.simulate import SETTLE_ORBITS
from ggfit.support.files import write_files


def add_simulate(subparsers) -> None:
    p = command(subparsers, _run_simulate)
    case_argument(p, None, required=True)
    p.add_argument("--orbits", type=float_in(0.0, MAX_ORBITS, "orbits"), required=True,
                   help=f"length of the output span from t = 0, in orbits (one orbit is {PERIOD_MIN:.1f} min at "
                   "1400 km)")
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if absent)")
    satellite_argument(p, "actual")
    p.add_argument("--points-per-orbit", type=points_per_orbit, default=200, metavar="N",
                   help="output samples per orbit, evenly spaced in time; default 200 (one every 34 s)")


def _run_simulate(args) -> int:
    """simulate the true motion (CVODES) and write a CSV and a plot

    Simulate the truth: the satellite starts at the undisturbed equilibrium {settle_orbits} orbits
    before t = 0 and is integrated by CVODES (abstol 1e-13, reltol 1e-11) with every torque of the
    model; the span from t = 0 is written to DIR/trajectory.csv (angles in deg, rates in rad/s) and
    plotted in DIR/trajectory.png.
    """
    from ggfit.experiment import pipeline
    from ggfit.experiment.plots import save_figure
    from ggfit.io import config

    case = config.resolve_case(args.case)
    satellite = config.resolve_satellite(args.satellite)
    out = out_folder(args.out)
    if out.is_dir():
        check_outputs(input_paths(args), out=str(out / "trajectory.csv"))
        check_outputs(input_paths(args), out=str(out / "trajectory.png"))
    sim = pipeline.simulation(satellite, case, args.satellite, args.orbits, args.points_per_orbit)
    write_files(out, {"trajectory.csv": lambda path: path.write_text(sim.csv_text, encoding="utf-8"),
                      "trajectory.png": lambda path: save_figure(sim.figure, path, "png")})
    span = f"{args.orbits:g} orbit" + ("" if args.orbits == 1 else "s")
    print(f"case {case.name}, satellite {sim.satellite_label}: {span} after {SETTLE_ORBITS} settle orbits")
    print(f"wrote {out / 'trajectory.csv'} and {out / 'trajectory.png'}")
    print(sim.trajectory.summary_text())
    return 0
