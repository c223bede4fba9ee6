"""The ``ggfit`` command line.

Each command is one pair of functions: ``_add_<name>(subparsers)`` declares its arguments and
sets ``run=_run_<name>``; ``_run_<name>(args) -> int`` does the work. Registering a command is
one entry in ``COMMANDS``. Bad input (GGFitError, OSError, usage errors) ends as one line
``ggfit: error: ...`` on stderr and exit status 2; any other exception as one line with a hint to
rerun with ``--debug``, exit 70; SIGINT or SIGTERM as ``ggfit: interrupted``, exit 128 + signal.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path

from . import compiled, config, pipeline
from .cases import CASES
from .errors import GGFitError
from .files import check_output, write_file, write_files, write_text
from .instruments import INSTRUMENTS, parse_instruments
from .runtime import install_handlers, interrupt_signal
from .satellite import SATELLITES
from .simulate import SETTLE_ORBITS

EXIT_USAGE = 2
EXIT_INTERNAL = 70  # sysexits' EX_SOFTWARE: a bug, not bad input
_PERIOD_MIN = CASES["I"].orbit.period_s / 60.0  # the paper's 1400 km orbit, for help texts


class _UsageError(Exception):
    """argparse refused the command line (message is one line)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that reports a usage error as one line instead of usage + exit."""

    def error(self, message):
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _number(convert, ok, expected: str, refused: str):
    """An argparse type: convert(text), refused in one line unless it converts and ok(value) holds."""

    def parse(text: str):
        try:
            value = convert(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
        if not ok(value):
            raise argparse.ArgumentTypeError(f"{refused}, got {text!r}")
        return value

    return parse


_positive_float = _number(float, lambda v: math.isfinite(v) and v > 0.0, "a positive number",
                          "must be a positive number")
_positive_int = _number(int, lambda v: v > 0, "a positive integer", "must be a positive integer")
_seed = _number(int, lambda v: v >= 0, "a whole number >= 0", "must be >= 0 (numpy's default_rng)")


def _float_in(low: float, high: float, unit: str):
    """An argparse type: a finite number in (low, high] (low excluded only when it is 0)."""
    if low == 0.0:
        return _number(float, lambda v: math.isfinite(v) and 0.0 < v <= high, f"a number ({unit})",
                       f"must be a positive number at most {high:g} {unit}")
    return _number(float, lambda v: math.isfinite(v) and low <= v <= high, f"a number ({unit})",
                   f"must be a finite number in {low:g}..{high:g} {unit}")


def _int_up_to(high: int, what: str):
    """An argparse type: a whole number in 1..high."""

    def parse(text: str) -> int:
        value = _positive_int(text)
        if value > high:
            raise argparse.ArgumentTypeError(f"at most {high} {what}, got {text!r}")
        return value

    return parse


MAX_ORBITS = 1000.0  # simulate --orbits: 79 days, 200 000 samples at the default rate
MAX_HOURS = 1000.0  # predict --hours: 530 orbits of CVODES per propagation, 2k + 1 of them with bands
MAX_START_HOURS = 1.0e5  # predict --start-hours: 11 years either side of the case's t = 0
MAX_POINTS_PER_ORBIT = 10_000
MAX_COUNT = 100_000  # observation times of a simulated record (the paper: at most 100)


def _satellite_argument(parser, default: str) -> None:
    parser.add_argument(
        "--satellite",
        default=default,
        metavar="NAME|FILE",
        help=f"satellite: a Table 1 preset ({', '.join(SATELLITES)}) or a TOML file "
        f"(see 'ggfit template satellite'); default {default}",
    )


def _truth_satellite_argument(parser) -> None:
    parser.add_argument("--truth-satellite", default="actual", metavar="NAME|FILE",
                        help="the satellite simulated as the truth: a Table 1 preset or a TOML file "
                             "(see 'ggfit template satellite'); default actual")


def _case_argument(parser, default: str | None, extra: str = "") -> None:
    parser.add_argument(
        "--case",
        default=default,
        required=default is None,
        metavar="NAME|FILE",
        help=f"sun-orbit geometry: a preset of the paper ({', '.join(CASES)}, any letter case) or a TOML file "
        f"(see 'ggfit template case')" + (f"; default {default}" if default else "") + extra,
    )


def _command(subparsers, run, **fields):
    """The parser of one command: its name from run's (_run_<name>), help and description from run's docstring."""
    name = run.__name__.removeprefix("_run_")
    help_line, _, rest = run.__doc__.partition("\n\n")
    description = " ".join(rest.split()).format(settle_orbits=SETTLE_ORBITS, **fields)
    parser = subparsers.add_parser(name, help=help_line.strip(), description=description)
    parser.set_defaults(run=run)
    return parser


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        text = f"{exc.strerror}{where}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


def _add_simulate(subparsers) -> None:
    p = _command(subparsers, _run_simulate)
    _case_argument(p, None)
    p.add_argument(
        "--orbits",
        type=_float_in(0.0, MAX_ORBITS, "orbits"),
        required=True,
        help=f"length of the output span from t = 0, in orbits (one orbit is {_PERIOD_MIN:.1f} min at 1400 km)",
    )
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created if absent)")
    _satellite_argument(p, "actual")
    p.add_argument("--points-per-orbit", type=_int_up_to(MAX_POINTS_PER_ORBIT, "points per orbit"), default=200,
                   metavar="N",
                   help="output samples per orbit, evenly spaced in time; default 200 (one every 34 s)")


def _run_simulate(args) -> int:
    """simulate the true motion (CVODES) and write a CSV and a plot

    Simulate the truth: the satellite starts at the undisturbed equilibrium {settle_orbits} orbits
    before t = 0 and is integrated by CVODES (abstol 1e-13, reltol 1e-11) with every torque of the
    model; the span from t = 0 is written to DIR/trajectory.csv (angles in deg, rates in rad/s) and
    plotted in DIR/trajectory.png.
    """
    from .plots import save_figure

    case = config.resolve_case(args.case)
    satellite = config.resolve_satellite(args.satellite)
    out = _out_folder(args.out)
    sim = pipeline.simulation(satellite, case, args.satellite, args.orbits, args.points_per_orbit)
    write_files(
        out,
        {
            "trajectory.csv": lambda path: path.write_text(sim.csv_text, encoding="utf-8"),
            "trajectory.png": lambda path: save_figure(sim.figure, path, "png"),
        },
    )
    span = f"{args.orbits:g} orbit" + ("" if args.orbits == 1 else "s")
    print(f"case {case.name}, satellite {sim.satellite_label}: {span} after {SETTLE_ORBITS} settle orbits")
    print(f"wrote {out / 'trajectory.csv'} and {out / 'trajectory.png'}")
    print(sim.trajectory.summary_text())
    return 0


def _out_folder(text: str) -> Path:
    """--out DIR as a Path: a folder or absent (created when written)."""
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise GGFitError(f"--out {out}: exists and is not a directory")
    return out


def _add_modes(subparsers) -> None:
    p = _command(subparsers, _run_modes)
    _satellite_argument(p, "actual")
    _case_argument(p, "I", extra=" (the modes depend only on the orbit's altitude)")
    p.add_argument("--json", action="store_true", help='print JSON {"modes": [...]} instead of a table')


def _run_modes(args) -> int:
    """linearized libration modes about the undisturbed equilibrium

    Eigenvalues of the linearized two-body equations (gravity gradient, hinge spring and damper; no
    solar, thermal or magnetic torque) about the equilibrium. Frequency in cycles per orbit (the
    same as the angular frequency in units of the orbit rate n), damping ratio (dimensionless), time
    constant 1/decay rate in orbits.
    """
    from .modes import linear_modes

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


_TEMPLATE_DEFAULTS = {"satellite": "actual", "case": "I"}


def _add_template(subparsers) -> None:
    p = _command(subparsers, _run_template)
    p.add_argument("kind", choices=tuple(_TEMPLATE_DEFAULTS), help="what to print")
    p.add_argument(
        "--preset",
        metavar="NAME|FILE",
        help=f"satellite preset ({', '.join(SATELLITES)}; default actual) or case preset "
        f"({', '.join(CASES)}; default I), or a TOML file",
    )


def _run_template(args) -> int:
    """print a preset satellite or case as TOML, to edit and pass as a file

    Print the TOML of a preset (or re-print a TOML file, checked). Field names are those of the
    dataclasses, with SI units in the names and angles in degrees.
    """

    name = args.preset or _TEMPLATE_DEFAULTS[args.kind]
    if args.kind == "satellite":
        obj = config.resolve_satellite(name)
        title = f"Table 1, {name.lower()} column" if name.lower() in SATELLITES else name
    else:
        obj = config.resolve_case(name)
        title = f"case {obj.name} of the paper" if name.upper() in CASES else name
    sys.stdout.write(config.dumps(obj, title))
    return 0


def _add_observe(subparsers) -> None:
    p = _command(subparsers, _run_observe)
    _case_argument(p, "I")
    _satellite_argument(p, "actual")
    _record_arguments(p, ",".join(INSTRUMENTS), "seed of the instrument errors (numpy default_rng); default 1")
    _bending_argument(p)
    p.add_argument("--out", required=True, metavar="FILE", help="observation record to write (CSV)")
    p.add_argument("--epoch", metavar="UTC",
                   help="ISO 8601 UTC date of t = 0 (e.g. 1970-03-21T00:00:00): the sun and the Greenwich angle "
                   "from the date, written as epoch_utc in the record; default the case's fixed sunline")


def _record_arguments(parser, instruments: str, seed_help: str, variance: bool = True) -> None:
    """--instruments, --seed, --count (and --variance) of a simulated record."""
    parser.add_argument("--instruments", default=instruments,
                        help=f"comma-separated subset of {','.join(INSTRUMENTS)}; default {instruments}")
    parser.add_argument("--seed", type=_seed, default=1, help=seed_help)
    parser.add_argument("--count", type=_int_up_to(MAX_COUNT, "observation times"), default=100,
                        help="number of observation times (at most 100 in the paper); default 100")
    if variance:
        parser.add_argument("--variance", default="b4", choices=("b4", "exact"),
                            help="variance written for each simulated reading: b4, the paper's eq. (B4) (default; "
                            "overstates the simulation's scatter by 24-75%%), or exact, p^2/12 + sigma^2 for bin "
                            "width p and edge error sigma")


def _unknowns_arguments(parser) -> None:
    """--unknowns and --initial-state, as the fit and the observability report take them."""
    parser.add_argument("--unknowns", default="alpha,d,m",
                        help="unknowns: alpha, d, m or names like alpha_1, m_3, and theta_ds (the damper spring bias, "
                        "deg; the paper adds it when the damper angle is fitted) or inertia (dI11, dI33 in kg m^2, "
                        "corrections to the main body's moments, dI22 = dI11 + dI33); default alpha,d,m")
    parser.add_argument("--initial-state", default="steady", choices=("steady", "free"),
                        help="steady: the model's own settled motion (default); free: eight more unknowns")


def _bending_argument(parser) -> None:
    parser.add_argument("--bending-moves-mass", action="store_true",
                        help="truth side only: the simulated actual satellite's thermal bending also moves its boom "
                        "tip masses (inertia and centre of mass), beyond the paper's rigid-body premise; the fitting "
                        "model stays rigid. Default off")


def _truth_physics(args):
    from .simulate import truth_physics

    return truth_physics(bending_moves_mass=args.bending_moves_mass)


def _run_observe(args) -> int:
    """simulate the truth and write the instruments' observation record (CSV)

    Simulate the truth (Table 1 actual by default) on the paper's schedule, one observation every
    0.3 rad of orbital arc from t = 0, and read it with the paper's instruments: sun sensor counts
    (eqs. A1-A3), horizon scanner (1 deg) and damper angle (2 deg), each with a normal 0.1 deg edge
    error before quantization. Writes the record atomically and prints the readings per instrument.
    """
    from .dates import case_at_epoch
    from .ephemeris import parse_epoch_utc
    from .observe import record_summary
    from .record import write_record

    epoch = parse_epoch_utc(args.epoch) if args.epoch else None
    case = case_at_epoch(config.resolve_case(args.case), epoch)
    satellite = config.resolve_satellite(args.satellite)
    instruments = parse_instruments(args.instruments)
    check_output(args.out, "--out", _input_paths(args))
    record, truth = pipeline.observed_record(satellite, case, instruments, args.seed, args.count, args.variance,
                                             _truth_physics(args), epoch)
    write_record(record, args.out)
    print(f"case {case.name}: {args.count} observation times over {truth.orbits[-1]:.2f} orbits; wrote {args.out}")
    print(record_summary(record, truth, instruments))
    return 0


def _add_fit(subparsers) -> None:
    from .fit import METHODS

    p = _command(subparsers, _run_fit)
    _case_argument(
        p, "I", "; several comma-separated (e.g. II,I) fit their records jointly, sharing the unknowns (figure 8)"
    )
    _record_arguments(
        p, "sun", "seed of the simulated instrument errors; default 1 (record k of a joint fit: seed + k)"
    )
    _bending_argument(p)
    _truth_satellite_argument(p)
    p.add_argument("--method", default="multiple-shooting", choices=tuple(METHODS),
                   help="IPOPT on the multiple-shooting problem (default) or the paper's quasilinearization")
    _unknowns_arguments(p)
    p.add_argument("--prior", default="", metavar="NAME=MEAN:SIGMA,...",
                   help="Gaussian priors, alpha in deg, d in m, m in Wb m, theta_ds in deg, e.g. d_1=0:0.5")
    p.add_argument("--hessian", default="gauss-newton", choices=("gauss-newton", "exact"),
                   help="Hessian given to IPOPT; default gauss-newton")
    p.add_argument("--max-iter", type=_positive_int, default=None, metavar="N",
                   help="most iterations of IPOPT (default 100) or of the quasilinearization (default 20)")
    p.add_argument("--guess", default="", metavar="NAME=VALUE,...|FIT.json",
                   help="where the fit starts: alpha in deg, d in m, m in Wb m (e.g. alpha_3=-5,m_3=-3e-5), "
                        "or a fit JSON's parameters; default zero")
    p.add_argument("--observations", metavar="FILE[,FILE]",
                   help="observation record (CSV) to fit instead of a simulation; one per case")
    _record_limit_arguments(p)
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
    p.add_argument("--no-consider", action="store_true",
                   help="skip the consider covariance (the satellite's [tolerances]; the report's 'consider +/-' "
                   "and the JSON's consider block, which predict's default bands use)")
    p.add_argument("--edit-sigma", default="3", metavar="K|off",
                   help="edit out readings whose normalized residual exceeds K x RMS after a warm-up fit, refitting "
                   "until the edited set settles; off fits every reading; default 3")


def _record_limit_arguments(parser) -> None:
    from .record_checks import MAX_READINGS, MAX_SPAN_ORBITS

    parser.add_argument("--max-readings", type=_positive_int, default=MAX_READINGS, metavar="N",
                        help=f"refuse a record of more rows (memory and time); default {MAX_READINGS}")
    parser.add_argument("--max-span-orbits", type=_positive_float, default=MAX_SPAN_ORBITS, metavar="N",
                        help="refuse a record spanning more orbits (the fit's grid grows with it); "
                        f"default {MAX_SPAN_ORBITS:g}")


def _fit_run(args, cases, instruments, options, edit_sigma) -> pipeline.FitRun:
    """From --observations (one per case) or simulated (seed + k for record k)."""
    from .dates import record_epoch
    from .record_checks import RecordLimits
    from .unknowns import carried, parse_guess

    guess = parse_guess(args.guess, carried(options.unknowns))
    if not args.observations:
        return pipeline.simulated_fit(cases, instruments, options, args.count, args.seed, args.variance,
                                      _truth_physics(args), edit_sigma, guess,
                                      config.resolve_satellite(args.truth_satellite))
    paths = [p for p in args.observations.split(",") if p]
    limits = RecordLimits(args.max_readings, args.max_span_orbits)
    records = pipeline.checked_records(paths, cases, instruments, options, limits)
    if args.aem and (len(records) > 1 or record_epoch(records[0]) is None):
        raise GGFitError("--aem needs one record with an epoch (epoch_utc in its header; ggfit observe --epoch)")
    return pipeline.records_fit(paths, records, cases, instruments, options, edit_sigma, guess)


def _run_fit(args) -> int:
    """estimate the nine unknowns (alpha, d, m) and the attitude from a record

    Fit the assumed satellite of Table 1 plus the unknowns alpha (deg), d (m), m (Wb m) to an
    observation record, weighted by the readings' variances. Without --observations the case is
    simulated (truth: Table 1 actual) and the attitude error against the truth is reported. Exit
    status 1 if the fit does not converge or converges but poorly (reduced chi-square above 3).
    """
    from .editing import parse_edit_sigma
    from .fit_file import fit_json
    from .report import fit_report
    from .residuals import write_residuals_csv

    edit_sigma = parse_edit_sigma(args.edit_sigma)
    cases = [config.resolve_case(c) for c in args.case.split(",") if c]
    if not cases:
        raise GGFitError("--case: no case given")
    instruments = parse_instruments(args.instruments)
    options = pipeline.fit_options(args.method, args.unknowns, args.initial_state, args.prior, args.hessian,
                                   args.max_iter, consider=not args.no_consider)
    if len(cases) > 1 and options.method != "multiple-shooting":
        raise GGFitError(
            "a joint fit of several cases is solved by multiple shooting only (drop --method quasilinearization)"
        )
    _check_outputs(_input_paths(args), json=args.json, plot=args.plot, residuals=args.residuals, aem=args.aem)
    if args.aem and not args.observations:
        raise GGFitError("--aem needs a record with an epoch: fit --observations of one written by observe --epoch")
    run = _fit_run(args, cases, instruments, options, edit_sigma)
    result = run.result
    print(fit_report(result), file=sys.stderr if args.json == "-" else sys.stdout)
    provenance = run.provenance(cases, instruments, args.seed, args.observations, args.unknowns, args.initial_state,
                                args.method, edit_sigma)
    _write_json(args.json, fit_json(result, run.fitter.z_names(), provenance))
    if not result.converged:
        why = result.status.removeprefix("failed: ")
        print(f"ggfit: the fit did not converge: {why} ({result.message})", file=sys.stderr)
    if args.residuals:
        write_residuals_csv(args.residuals, result.extra["residual_tables"])
    if args.aem:
        write_text(args.aem, run.aem())
    if args.plot:
        from .plots import save_figure

        names = ",".join(case.name for case in cases)
        fig = run.figure(cases, f"case {names}: {args.method}, {args.initial_state}")
        write_file(Path(args.plot), lambda p: save_figure(fig, p, "png"))
    return 0 if result.converged else 1


def _input_paths(args) -> list:
    """The files a command reads, which no output may overwrite."""
    given = [getattr(args, name, None) for name in ("observations", "fit", "satellite", "case", "spec")]
    return [p for text in given if text for p in text.split(",") if p and Path(p).is_file()]


def _check_outputs(inputs, **targets) -> None:
    """Each output option's target (stdout '-' aside): its folder exists, a regular file or absent, not an input."""
    for option, target in targets.items():
        if target and target != "-":
            check_output(target, f"--{option}", inputs)


def _write_json(target, data: dict) -> None:
    """JSON to stdout ('-') or to a file; nothing without a target."""
    if not target:
        return
    text = json.dumps(data, indent=2)
    if target == "-":
        print(text)
    else:
        write_text(target, text + "\n")


def _add_observability(subparsers) -> None:
    p = _command(subparsers, _run_observability)
    _case_argument(p, "I")
    _record_arguments(p, "sun", "seed of the simulated record; default 1", variance=False)
    _unknowns_arguments(p)
    p.add_argument("--gamma", metavar="DEG,DEG,...",
                   help="sweep: sunline angles to the orbit normal (deg), node = 90 - gamma, sun longitude 0")
    p.add_argument("--json", metavar="PATH|-", help="write the report as JSON to PATH, or '-' for stdout")


def _run_observability(args) -> int:
    """rank, condition and Cramer-Rao standard deviations of the unknowns from a schedule

    The paper's observability test: the exact weighted Jacobian H of the readings of a simulated
    record (Table 1 actual) with respect to the unknowns, at the reference motion of p = 0. Prints
    its rank (tolerance 1e-8 relative, columns in nominal scales), singular values, condition
    number, weakest directions, correlations, Cramer-Rao standard deviations (deg, m, Wb m) and the
    information per instrument and per orbit. With --gamma, sweeps the sunline's angle to the orbit
    normal instead.
    """
    from .observability import parse_gammas
    from .unknowns import parse_unknowns

    case = config.resolve_case(args.case)
    instruments = parse_instruments(args.instruments)
    unknowns = parse_unknowns(args.unknowns)
    _check_outputs(_input_paths(args), json=args.json)
    gammas = parse_gammas(args.gamma) if args.gamma else None
    result = pipeline.observability(case, instruments, unknowns, args.initial_state, args.count, args.seed, gammas)
    if args.json != "-":
        print(result.text())
    _write_json(args.json, result.to_json())
    return 0


def _add_predict(subparsers) -> None:
    p = _command(subparsers, _run_predict)
    p.add_argument("--fit", required=True, metavar="FILE", help="JSON written by 'ggfit fit --json'")
    _case_argument(p, "II")
    p.add_argument("--hours", type=_float_in(0.0, MAX_HOURS, "h"), default=24.0,
                   help=f"length of the prediction (h, at most {MAX_HOURS:g}); default 24")
    p.add_argument("--start-hours", type=_float_in(-MAX_START_HOURS, MAX_START_HOURS, "h"), default=None,
                   help="start of the span (h from the case's t = 0); default 0 (steady) or the fit's end (continue)")
    p.add_argument("--mode", default="steady", choices=("steady", "continue"),
                   help="steady (default) or continue from the fit's final state")
    p.add_argument(
        "--points-per-orbit", type=_int_up_to(MAX_POINTS_PER_ORBIT, "points per orbit"), default=40, metavar="N",
        help="output samples per orbit; default 40"
    )
    p.add_argument("--bands", default="consider", choices=("consider", "noise"),
                   help="1-sigma bands from the fit's consider covariance (default; noise plus the satellite's "
                   "[tolerances], 2k + 27 propagations) or its noise covariance alone (2k)")
    p.add_argument("--no-bands", action="store_true", help="skip the 1-sigma bands")
    _bending_argument(p)
    _truth_satellite_argument(p)
    p.add_argument("--plot", metavar="PATH", help="write the errors against time (the paper's figure 7) as PNG")
    p.add_argument("--json", metavar="PATH|-",
                   help="write the summary and the attitude over time as JSON to PATH, or '-' for stdout")
    p.add_argument("--csv", metavar="PATH", help="write the predicted attitude and its 1-sigma over time (deg) as CSV")
    p.add_argument("--aem", metavar="PATH",
                   help="write the predicted attitude as a CCSDS AEM (KVN, UTC); needs a fit of a record with an epoch")


def _run_predict(args) -> int:
    """predict the attitude with a fitted satellite (from 'ggfit fit --json') and compare with the truth

    Propagate the fitting model (Table 1 assumed) with the fitted unknowns in a sun-orbit geometry:
    steady (default) starts at its equilibrium {settle_orbits} orbits before the span, like the
    truth; continue starts from the fit's final state at the fit's final time (same geometry). The
    truth is Table 1 actual or --truth-satellite. 1-sigma bands propagate the fit's consider covariance (or with
    --bands noise its noise covariance) by finite differences of the steady attitude.
    """
    from .aem import aem_text
    from .dates import case_at_epoch
    from .fit_file import fit_epoch
    from .predict import load_fit, predict, prediction_figure, prediction_times

    _check_outputs(_input_paths(args), json=args.json, plot=args.plot, csv=args.csv, aem=args.aem)
    fitted = load_fit(args.fit)
    epoch = fit_epoch(args.fit)
    if args.aem and epoch is None:
        raise GGFitError(f"--aem needs dates: {args.fit} is a fit of a record without an epoch")
    case = case_at_epoch(config.resolve_case(args.case), epoch)
    t = prediction_times(case, fitted, args.mode, args.hours, args.points_per_orbit, args.start_hours)
    pred = predict(fitted, case, t, args.mode, bands=False if args.no_bands else args.bands,
                   truth_physics=_truth_physics(args),
                   truth_satellite=config.resolve_satellite(args.truth_satellite))
    if args.json != "-":
        print(pred.text())
    _write_json(args.json, pred.to_json())
    if args.csv:
        write_text(args.csv, pred.attitude_csv())
    if args.aem:
        write_text(args.aem, aem_text(pred.t_s, pred.predicted[:, :3], epoch))
    if args.plot:
        from .plots import save_figure

        fig = prediction_figure(pred, f"case {case.name}: predicted minus true attitude ({args.mode})")
        write_file(Path(args.plot), lambda p: save_figure(fig, p, "png"))
    return 0


def _add_study(subparsers) -> None:
    from .studies import STUDIES

    p = _command(subparsers, _run_study, studies=", ".join(STUDIES))
    p.add_argument("name", nargs="?", help="a study name, or 'all'")
    p.add_argument("--list", action="store_true", help="list the studies and the question each answers")
    p.add_argument("--out", default="study-output", metavar="DIR",
                   help="output directory (created if absent); default study-output")
    p.add_argument(
        "--reduced", action="store_true", help="small version (40 observations, short spans), for a quick look"
    )


def _run_study(args) -> int:
    """run a study that reproduces a figure or table of the paper (or all of them)

    Each study writes a PNG and a markdown table into --out and prints ggfit's headline number
    beside the paper's. Studies: {studies}. 'all' also writes OUT/report.md with every figure and
    table.
    """
    from .studies import STUDIES, describe, run_all, run_study

    if args.list or not args.name:
        for name in STUDIES:
            print(f"{name:<24} {describe(name)}")
        return 0
    out = _out_folder(args.out)
    if args.name == "all":
        print(f"wrote {run_all(out, args.reduced)}")
    else:
        run_study(args.name, out, args.reduced)
        print(f"wrote {out / (args.name + '.md')}")
    return 0


# --- ggfit campaign -----------------------------------------------------------------------------


def _add_campaign(subparsers) -> None:
    p = subparsers.add_parser(
        "campaign",
        help="many simulated fits (seeds x cases x instruments x unknowns) on Dask, into one CSV table",
        description="Run many simulated fits and append one row per finished fit to a CSV table; running it again "
        "resumes, skipping the rows already there. A summary per group is printed at the end. Needs Dask unless "
        "--scheduler serial (pip install 'ggfit[campaign]').",
    )
    p.add_argument("--spec", metavar="FILE", help="TOML with cases, instruments, unknowns (lists), seeds ('1-20' or "
                   "a list), count, initial_state, truth; flags override it")
    p.add_argument("--cases", help="comma-separated cases, e.g. I,II; default I")
    p.add_argument("--instruments", action="append", metavar="SET",
                   help="an instrument set, e.g. sun or sun,horizon; repeat for several; default sun")
    p.add_argument("--unknowns", action="append", metavar="SET",
                   help="an unknown set as for fit --unknowns; repeat for several; default alpha,d,m")
    p.add_argument("--seeds", help="seeds of the instrument errors, e.g. 1-20 or 1,3,5; default 1-3")
    p.add_argument("--count", type=_int_up_to(MAX_COUNT, "observation times"),
                   help="observation times per fit; default 100")
    p.add_argument("--initial-state", choices=("steady", "free"), help="default steady")
    p.add_argument("--truth", choices=("actual", "assumed"), help="actual: Table 1 (attitude errors only, default); "
                   "assumed: the fitting model with zero unknowns (also z)")
    p.add_argument("--out", required=True, metavar="FILE", help="CSV table to append to (created if absent)")
    p.add_argument("--scheduler", default="local", metavar="local|serial|tcp://HOST:PORT",
                   help="a local Dask cluster (default), this process, or an existing scheduler")
    p.add_argument("--workers", type=_positive_int, help="processes of the local cluster; default one per core")
    p.add_argument("--limit", type=_positive_int, help="stop after this many new fits")
    p.set_defaults(run=_run_campaign)


def _run_campaign(args) -> int:
    from . import campaign

    check_output(args.out, "--out", _input_paths(args))
    spec = campaign.spec_from(args.spec, args.cases, args.instruments, args.unknowns, args.seeds, args.count,
                              args.initial_state, args.truth)
    rows = campaign.run_campaign(spec, args.out, args.scheduler, args.workers, args.limit,
                                 compile=False if args.no_compile else None, cache_dir=args.cache_dir)
    print(campaign.summary(rows, spec))
    return 0


COMMANDS = (
    _add_simulate, _add_modes, _add_template, _add_observe, _add_fit, _add_observability, _add_predict, _add_study,
    _add_campaign,
)


def _add_compile_options(parser) -> None:
    """Options of every command (before it): where the compiled model is cached, or not to compile."""
    parser.add_argument("--no-compile", action="store_true",
                        help="run the model on CasADi's SX virtual machine instead of compiled C "
                        f"(also: {compiled.ENV_NO_COMPILE}=1)")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help=f"folder of the compiled model; default ${compiled.ENV_CACHE_DIR}, else "
                        "$XDG_CACHE_HOME/ggfit (~/.cache/ggfit)")


def _version() -> str:
    from .fit_file import ggfit_version

    return ggfit_version()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="ggfit",
        description="Attitude of the passive gravity-gradient satellite of NASA TN D-5592 "
        "(Tinling & Merrick 1969): truth simulation, linear modes, trajectory fitting.",
    )
    _add_compile_options(parser)
    parser.add_argument("--version", action="version", version=f"ggfit {_version()}")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an unexpected error, and numpy's warnings")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in COMMANDS:
        add(subparsers)
    return parser


def _run_command(args) -> int:
    """The command's own work, with numpy's RuntimeWarnings kept off stderr (a failed fit says why itself)."""
    compiled.configure(compile=False if args.no_compile else None, cache_dir=args.cache_dir)
    with warnings.catch_warnings():
        if not args.debug:
            warnings.simplefilter("ignore", RuntimeWarning)
        return int(args.run(args) or 0)


def _unexpected(exc: Exception) -> int:
    """One line for an exception that is not the project's: its type, its text and how to see more."""
    hint = "(rerun as 'ggfit --debug ...' for the traceback)"
    print(f"ggfit: internal error: {type(exc).__name__}: {_one_line(exc)} {hint}", file=sys.stderr)
    return EXIT_INTERNAL


def main(argv=None) -> int:
    """Run one command; returns the exit status (0; 1 a failed fit; 2 bad input; 70 a bug; 128 + signal)."""
    install_handlers()
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    try:
        args = build_parser().parse_args(argv)
        return _run_command(args)
    except _UsageError as exc:
        print(f"ggfit: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except BaseException as exc:
        if interrupt_signal() is not None:
            print("ggfit: interrupted", file=sys.stderr)
            return 128 + interrupt_signal()
        if debug or not isinstance(exc, Exception):
            raise
        if isinstance(exc, (GGFitError, OSError)):
            print(f"ggfit: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        return _unexpected(exc)

if __name__ == "__main__":
    sys.exit(main())
