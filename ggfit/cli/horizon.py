"""``ggfit horizon``: how long a fit's prediction holds as the sun moves and the node turns, per day."""

from __future__ import annotations

from ggfit.cli._arguments import (
    bending_argument,
    case_argument,
    check_outputs,
    command,
    float_in,
    input_paths,
    physics_of,
    points_per_orbit,
    truth_satellite_argument,
    write_json,
    write_png,
)
from ggfit.io import config
from ggfit.support.files import write_text

MAX_DAYS = 400.0  # experiment.horizon.MAX_DAYS: a year and a month


def add_horizon(subparsers) -> None:
    p = command(subparsers, _run_horizon)
    p.add_argument("--fit", required=True, metavar="FILE", help="JSON written by 'ggfit fit --json'")
    case_argument(p, None, "; default the fit's own (at its record's epoch): the geometry at t = 0, from which the sun "
                  "moves and a non-polar orbit's node regresses")
    p.add_argument("--days", type=float_in(0.0, MAX_DAYS, "days"), default=90.0,
                   help=f"length of the sweep (days from the record's t = 0, at most {MAX_DAYS:g}); default 90")
    p.add_argument("--threshold-deg", type=float_in(0.0, 90.0, "deg"), default=0.1,
                   help="pointing error (roll and pitch together) whose passing ends the horizon; default 0.1 "
                   "(the paper's 3 km on the ground from 1400 km is 0.12 deg)")
    p.add_argument("--points-per-orbit", type=points_per_orbit, default=20, metavar="N",
                   help="samples per orbit; default 20")
    p.add_argument("--bands", default=None, choices=("consider", "noise"),
                   help="1-sigma bands from the fit's consider covariance or its noise covariance; default consider, "
                   "or noise for a fit without a consider analysis (fit --no-consider), as predict")
    p.add_argument("--no-bands", action="store_true", help="skip the bands (the error against the truth alone)")
    p.add_argument("--no-truth", action="store_true",
                   help="no truth: the horizon of the 2-sigma band alone (what a user without the truth sees)")
    bending_argument(p)
    truth_satellite_argument(p, fitted=True)
    p.add_argument("--plot", metavar="PATH", help="write the daily error and band against days, gamma beside, as PNG")
    p.add_argument("--json", metavar="PATH|-", help="write the summary and the per-day table as JSON ('-': stdout)")
    p.add_argument("--csv", metavar="PATH", help="write the per-day table as CSV")


def _run_horizon(args) -> int:
    """predict a fit over days to a year as the sun moves, and say when the pointing passes a threshold

    The fitted satellite (the fit's satellite, Table 1 assumed unless fit --satellite named another, with the
    fitted unknowns) is propagated without a break from
    its steady start ({settle_orbits} orbits before the record's t = 0) while the sun moves along the
    ecliptic from the record's epoch (the mean sun from the case's longitude for a record without
    one) and the node of a non-polar circular orbit regresses by J2 (the polar orbit's stays). Per day: the largest pointing error against the
    truth (--truth-satellite, or the satellite ggfit simulated for the fit's record), the largest 2-sigma pointing band from the fit's
    covariance by the variational equations, and gamma. The horizon is the first time the error (or
    the band) passes --threshold-deg.
    """
    from ggfit.experiment.fit_file import fit_truth
    from ggfit.experiment.horizon import horizon, horizon_figure
    from ggfit.experiment.pipeline import prediction_case, satellite_label
    from ggfit.experiment.predict import load_fit
    from ggfit.support.errors import GGFitError

    if args.no_bands and args.no_truth:
        raise GGFitError("--no-bands with --no-truth leaves nothing to predict against")
    if args.no_truth and args.truth_satellite is not None:
        raise GGFitError("--no-truth with --truth-satellite: give one or the other")
    if args.no_bands and args.bands is not None:
        raise GGFitError(f"--no-bands with --bands {args.bands}: give one or the other")
    check_outputs(input_paths(args), json=args.json, plot=args.plot, csv=args.csv)
    fitted = load_fit(args.fit)
    case, _ = prediction_case(args.fit, args.case)
    truth = None if args.no_truth else (args.truth_satellite or fit_truth(args.fit))
    if truth is None and args.bending_moves_mass:
        raise GGFitError("--bending-moves-mass bends a simulated truth, and there is none (give --truth-satellite)")
    if truth is None and args.no_bands:
        raise GGFitError(f"{args.fit} is a fit of a record with no truth to compare with: keep the bands or give "
                         "--truth-satellite")
    bands = args.bands or ("consider" if fitted.consider is not None else "noise")
    result = horizon(fitted, case, args.days, args.points_per_orbit, None if args.no_bands else bands,
                     truth_satellite=None if truth is None else config.resolve_satellite(truth),
                     truth_label=None if truth is None else satellite_label(truth), physics=physics_of(args),
                     threshold_deg=args.threshold_deg)
    if args.json != "-":
        print(result.text())
    write_json(args.json, result.to_json())
    if args.csv:
        write_text(args.csv, result.csv_text())
    if args.plot:
        title = f"case {case.name}: how long the estimate holds ({result.motion_text()})"
        write_png(args.plot, horizon_figure(result, title))
    return 0
