"""``ggfit predict``: propagate a fitted satellite (a fit JSON) with 1-sigma bands, against a truth when there is one."""

from __future__ import annotations

from ggfit.cli._arguments import (
    MAX_HOURS,
    MAX_START_HOURS,
    aem_arguments,
    aem_options,
    bending_argument,
    case_argument,
    check_outputs,
    command,
    float_in,
    hours,
    input_paths,
    physics_of,
    points_per_orbit,
    truth_satellite_argument,
    write_json,
    write_png,
)
from ggfit.support.errors import GGFitError
from ggfit.support.files import write_text


def add_predict(subparsers) -> None:
    p = command(subparsers, _run_predict)
    p.add_argument("--fit", required=True, metavar="FILE", help="JSON written by 'ggfit fit --json'")
    case_argument(p, None, "; default the fit's own (at its record's epoch)")
    p.add_argument("--hours", type=hours, default=24.0,
                   help=f"length of the prediction (h, at most {MAX_HOURS:g}); default 24")
    p.add_argument("--start-hours", type=float_in(-MAX_START_HOURS, MAX_START_HOURS, "h"), default=None,
                   help="start of the span (h from the case's t = 0); default 0 (steady) or the fit's end (continue)")
    p.add_argument("--mode", default="steady", choices=("steady", "continue"),
                   help="steady (default) or continue from the fit's final state")
    p.add_argument("--points-per-orbit", type=points_per_orbit, default=40, metavar="N",
                   help="output samples per orbit; default 40")
    p.add_argument("--bands", default=None, choices=("consider", "noise"),
                   help="1-sigma bands from the fit's consider covariance (noise plus the satellite's [tolerances]) or "
                   "its noise covariance alone; one sweep of the variational equations; default consider, or noise "
                   "for a fit without a consider analysis (fit --no-consider), as ggfit.predict")
    p.add_argument("--no-bands", action="store_true", help="skip the 1-sigma bands")
    bending_argument(p)
    truth_satellite_argument(p, fitted=True)
    p.add_argument("--plot", metavar="PATH",
                   help="write roll, pitch, yaw against time as PNG: with a truth the errors and their 1-sigma band "
                   "(the paper's figure 7), without one the predicted attitude with its 1- and 2-sigma bands")
    p.add_argument("--json", metavar="PATH|-",
                   help="write the summary and the attitude over time as JSON to PATH, or '-' for stdout")
    p.add_argument("--csv", metavar="PATH", help="write the predicted attitude and its 1-sigma over time (deg) as CSV")
    p.add_argument("--aem", metavar="PATH",
                   help="write the predicted attitude as a CCSDS AEM (KVN, UTC); needs a fit of a record with an epoch")
    aem_arguments(p)


def _run_predict(args) -> int:
    """predict the attitude with a fitted satellite (from 'ggfit fit --json'), with its bands

    Propagate the fitting model (the fit JSON's satellite: Table 1 assumed unless fit --satellite named another)
    with the fitted unknowns in the fit's own geometry
    at its record's epoch, or in --case (at that epoch too): steady (default) starts at its equilibrium {settle_orbits} orbits before the span, like the
    truth; continue starts from the fit's final state at the fit's final time (same geometry). The
    prediction is compared with a truth only when there is one: --truth-satellite, or the satellite ggfit
    simulated for the fit's record (a fit without --observations); a fit of a record of one's own gives
    the predicted attitude and its bands. 1-sigma bands propagate the fit's consider covariance (or with
    --bands noise its noise covariance) by the variational equations of the steady attitude.
    """
    from ggfit.experiment.fit_file import fit_truth
    from ggfit.experiment.pipeline import prediction_case, satellite_label
    from ggfit.experiment.predict import load_fit, prediction_figure, prediction_times, propagate_fitted
    from ggfit.io import config
    from ggfit.io.aem import aem_text

    if args.no_bands and args.bands is not None:
        raise GGFitError(f"--no-bands with --bands {args.bands}: give one or the other")
    check_outputs(input_paths(args), json=args.json, plot=args.plot, csv=args.csv, aem=args.aem)
    fitted = load_fit(args.fit)
    case, epoch = prediction_case(args.fit, args.case)
    if args.aem and epoch is None:
        raise GGFitError(f"--aem needs dates: {args.fit} is a fit of a record without an epoch")
    t = prediction_times(case, fitted, args.mode, args.hours, args.points_per_orbit, args.start_hours)
    truth = args.truth_satellite or fit_truth(args.fit)
    if truth is None and args.bending_moves_mass:
        raise GGFitError("--bending-moves-mass bends a simulated truth, and there is none (give --truth-satellite)")
    pred = propagate_fitted(fitted, case, t, args.mode, bands=False if args.no_bands else args.bands or True,
                   truth_physics=physics_of(args),
                   truth_satellite=None if truth is None else config.resolve_satellite(truth),
                   truth_label=None if truth is None else satellite_label(truth), epoch=epoch)
    if args.json != "-":
        print(pred.text())
    write_json(args.json, pred.to_json())
    if args.csv:
        write_text(args.csv, pred.attitude_csv())
    if args.aem:
        write_text(args.aem, aem_text(pred.t_s, pred.predicted[:, :3], epoch, **aem_options(args)))
    if args.plot:
        what = "predicted minus true attitude" if pred.truth is not None else "predicted attitude"
        write_png(args.plot, prediction_figure(pred, f"case {case.name}: {what} ({args.mode})"))
    return 0
