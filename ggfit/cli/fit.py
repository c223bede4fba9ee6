"""``ggfit fit``: estimate the unknowns and the attitude from a record (simulated or --observations)."""

from __future__ import annotations

import sys

from ggfit.cli._arguments import (
    aem_arguments,
    aem_options,
    bending_argument,
    case_argument,
    check_outputs,
    command,
    edit_sigma,
    float_in,
    input_paths,
    physics_of,
    positive_float,
    positive_int,
    record_arguments,
    truth_satellite_argument,
    unknowns_arguments,
    write_json,
    write_png,
)
from ggfit.io import checks
from ggfit.model.instruments import parse_instruments
from ggfit.support.errors import GGFitError
from ggfit.support.files import same_file, write_text


def add_fit(subparsers) -> None:
    from ggfit.estimation.fit import METHODS
    from ggfit.io.record_checks import MAX_READINGS, MAX_SPAN_ORBITS

    p = command(subparsers, _run_fit)
    case_argument(p, "I", "; several comma-separated (e.g. II,I) fit their records jointly, sharing the unknowns "
                  "(figure 8)")
    record_arguments(p, None, "seed of the simulated instrument errors; default 1 (record k of a joint fit: seed + k)")
    bending_argument(p)
    truth_satellite_argument(p)
    p.add_argument("--satellite", default="assumed", metavar="NAME|FILE",
                   help="the fitting satellite, to which the unknowns are added: a Table 1 preset (assumed, actual) "
                   "or a TOML file (see 'ggfit template satellite'; its [tolerances] feed the consider analysis); "
                   "recorded in the fit JSON, which predict and horizon propagate; default assumed")
    p.add_argument("--method", default="multiple-shooting", choices=tuple(METHODS),
                   help="IPOPT on the multiple-shooting problem (default) or the paper's quasilinearization")
    unknowns_arguments(p)
    p.add_argument("--prior", default="", metavar="NAME=MEAN:SIGMA,...",
                   help="Gaussian priors, alpha in deg, d in m, m in Wb m, theta_ds in deg, e.g. d_1=0:0.5")
    p.add_argument("--hessian", default="gauss-newton", choices=("gauss-newton", "exact"),
                   help="Hessian given to IPOPT; default gauss-newton")
    p.add_argument("--max-iter", type=positive_int, default=None, metavar="N",
                   help="most iterations of IPOPT (default 100) or of the quasilinearization (default 20)")
    p.add_argument("--guess", default="", metavar="NAME=VALUE,...|FIT.json",
                   help="where the fit starts: alpha in deg, d in m, m in Wb m (e.g. alpha_3=-5,m_3=-3e-5), "
                        "or a fit JSON's parameters; default zero")
    p.add_argument("--observations", metavar="FILE[,FILE]",
                   help="observation record (CSV) to fit instead of a simulation; one per case. A record with an "
                   "epoch is fitted in the sun, the Greenwich angle and the full IGRF (degree 13, at the actual "
                   "position) of its date; one without, in the case's sunline and the paper's 1970 dipole")
    p.add_argument("--max-readings", type=positive_int, default=MAX_READINGS, metavar="N",
                   help=f"refuse a record of more rows (memory and time); default {MAX_READINGS}")
    p.add_argument("--max-span-orbits", type=positive_float, default=MAX_SPAN_ORBITS, metavar="N",
                   help="refuse a record spanning more orbits (the fit's grid grows with it); "
                   f"default {MAX_SPAN_ORBITS:g}")
    p.add_argument("--json", metavar="PATH|-",
                   help="write the result as JSON to PATH, or '-' for stdout (the report then goes to stderr)")
    p.add_argument("--plot", metavar="PATH",
                   help="write the residuals per instrument, the fitted attitude and (simulated) the attitude error "
                   "against orbits (the paper's figure 3) as PNG")
    p.add_argument("--residuals", metavar="PATH",
                   help="write every reading's residual (time, instrument, head, O-C deg, normalized, edited) as CSV")
    p.add_argument("--aem", metavar="PATH",
                   help="write the fitted attitude over the data span as a CCSDS AEM (KVN, 3-2-1 Euler angles of "
                   "SC_BODY_1 from LVLH, UTC); needs a record with an epoch")
    aem_arguments(p)
    p.add_argument("--no-consider", action="store_true",
                   help="skip the consider covariance (the satellite's [tolerances]; the report's 'consider +/-' "
                   "and the JSON's consider block, which predict's default bands use)")
    p.add_argument("--min-correlation", type=float_in(0.0, 1.0, "|C|"), default=0.5, metavar="C",
                   help="list the pairs of unknowns whose correlation |C| is at least C in the report; default 0.5")
    p.add_argument("--starts", type=positive_int, default=None, metavar="N",
                   help="also fit from N seeded starts over the plausible values of the unknowns and report every "
                   "distinct minimum of nearly the best cost (status 'ambiguous' if several); default: "
                   "8 starts only when the geometry is weak or the fit undetermined")
    p.add_argument("--edit-sigma", type=edit_sigma, default="3", metavar="K|off",
                   help="edit out readings whose normalized residual exceeds K x RMS after a warm-up fit, refitting "
                   "until the edited set settles; off fits every reading; default 3")


SIMULATION_ONLY = {"seed": 1, "count": 100, "variance": "b4", "truth_satellite": "actual", "bending_moves_mass": False}


def _unused_with_records(args) -> list:
    """The options of a simulated record given other than their defaults, which --observations leaves unused."""
    return [f"--{name.replace('_', '-')}" for name, default in SIMULATION_ONLY.items()
            if getattr(args, name) != default]


def _fit(args, cases, instruments, options):
    """The twin experiment (seed + k for record k), or the --observations records (one per case) read and checked."""
    from ggfit.experiment.twin import read_records, record_fit, twin_fit
    from ggfit.io.dates import record_epoch
    from ggfit.io.record_checks import RecordLimits
    from ggfit.model.unknowns import carried, parse_guess

    guess = checks.guess(parse_guess(args.guess, carried(options.unknowns)), "--guess")
    satellite, edit_sigma = args.satellite, args.edit_sigma  # the satellite loaded (and named) by the fit
    limits = RecordLimits(args.max_readings, args.max_span_orbits)
    if args.observations is None:
        return twin_fit(cases, instruments or ("sun",), options, args.count, args.seed, args.variance,
                        physics=physics_of(args), edit_sigma=edit_sigma, guess=guess,
                        truth=args.truth_satellite, limits=limits, satellite=satellite)
    paths = [p for p in args.observations.split(",") if p]
    if len(paths) != len(cases):
        raise GGFitError(f"--observations gives {len(paths)} record(s) for {len(cases)} case(s); give one per case")
    for k, path in enumerate(paths):
        if any(same_file(path, other) for other in paths[:k]):
            raise GGFitError(f"--observations {path}: given twice; a joint fit would count its readings twice")
    records, texts = read_records(paths, limits)
    if args.aem and (len(records) > 1 or record_epoch(records[0]) is None):
        raise GGFitError("--aem needs one record with an epoch (epoch_utc in its header; ggfit observe --epoch)")
    return record_fit(records, cases, instruments, options, edit_sigma, guess, texts, paths, limits, satellite)


def _run_fit(args) -> int:
    """estimate the nine unknowns (alpha, d, m) and the attitude from a record

    Fit the assumed satellite of Table 1 (or --satellite) plus the unknowns alpha (deg), d (m), m (Wb m) to an
    observation record, weighted by the readings' variances. Without --observations the case is
    simulated (truth: Table 1 actual) and the attitude error against the truth is reported. Exit
    status 1 if the fit does not converge, converges but poorly (reduced chi-square above 3), converges to
    values the readings do not determine (beyond the satellite's, or a weak geometry at the solution) or
    finds several minima of nearly the same cost (ambiguous).
    """
    from ggfit.experiment import pipeline
    from ggfit.io import config
    from ggfit.io.residuals import write_residuals_csv

    cases = [config.resolve_case(c) for c in args.case.split(",") if c]
    if not cases:
        raise GGFitError("--case: no case given")
    instruments = None if args.instruments is None else parse_instruments(args.instruments)
    if args.method == "quasilinearization" and args.hessian != "gauss-newton":
        raise GGFitError(f"--hessian {args.hessian} is IPOPT's, which the quasilinearization does not use; "
                         "drop it or use --method multiple-shooting")
    options = pipeline.fit_options(args.method, args.unknowns, args.initial_state, args.prior, args.hessian,
                                   args.max_iter, consider=not args.no_consider, starts=args.starts or 0)
    checks.labelled("--prior", lambda prior: checks.prior_fitted(prior, options.unknowns), options.prior)
    if len(cases) > 1 and not options.method.joint:
        raise GGFitError("a joint fit of several cases is solved by multiple shooting only "
                         "(drop --method quasilinearization)")
    check_outputs(input_paths(args), json=args.json, plot=args.plot, residuals=args.residuals, aem=args.aem)
    if args.aem and args.observations is None:
        raise GGFitError("--aem needs a record with an epoch: fit --observations of one written by observe --epoch")
    run = _fit(args, cases, instruments, options)
    result = run.result
    unused = _unused_with_records(args) if args.observations is not None else []
    if unused:
        print(f"ggfit: note: {', '.join(unused)} shape a simulated record only; the --observations record is fitted "
              "as read (predict --truth-satellite compares a fit with a truth)", file=sys.stderr)
    for note in run.notes:
        print(f"ggfit: note: {note}", file=sys.stderr)
    print(run.summary(args.min_correlation), file=sys.stderr if args.json == "-" else sys.stdout)
    provenance = run.provenance(args.seed, args.observations, args.unknowns, args.initial_state, args.method,
                                args.edit_sigma, args.truth_satellite, args.satellite)
    write_json(args.json, run.to_json(provenance))
    if not result.solved:
        why = result.status.removeprefix("failed: ")
        print(f"ggfit: the fit did not converge: {why} ({result.message})", file=sys.stderr)
    elif not result.converged:  # poor, undetermined or ambiguous: exit 1, and stderr says why
        print(f"ggfit: {result.status}", file=sys.stderr)
    if args.residuals:
        write_residuals_csv(args.residuals, result.residual_tables, run.epochs)
    if args.aem:
        write_text(args.aem, run.aem(**aem_options(args)))
    if args.plot:
        names = ",".join(case.name for case in cases)
        write_png(args.plot, run.figure(f"case {names}: {args.method}, {args.initial_state}"))
    return 0 if result.converged else 1
