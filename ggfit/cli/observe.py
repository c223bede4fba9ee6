"""``ggfit observe``: simulate the truth and write the instruments' observation record (CSV)."""

from __future__ import annotations

from ggfit.cli._arguments import (
    bending_argument,
    case_argument,
    check_outputs,
    command,
    epoch,
    input_paths,
    physics_of,
    record_arguments,
    satellite_argument,
)
from ggfit.model.instruments import PAPER_INSTRUMENTS, parse_instruments


def add_observe(subparsers) -> None:
    p = command(subparsers, _run_observe)
    case_argument(p, "I")
    satellite_argument(p, "actual")
    record_arguments(p, ",".join(PAPER_INSTRUMENTS), "seed of the instrument errors (numpy default_rng); default 1")
    bending_argument(p)
    p.add_argument("--out", required=True, metavar="FILE", help="observation record to write (CSV)")
    p.add_argument("--epoch", type=epoch, metavar="UTC",
                   help="ISO 8601 UTC date of t = 0 (e.g. 1970-03-21T00:00:00): the sun, the Greenwich angle and the "
                   "IGRF from the date, written as epoch_utc in the record; default the case's epoch_utc if it has "
                   "one, else its fixed sunline and the paper's 1970 dipole")
    p.add_argument("--truth-field", default="case", choices=("case", "dipole", "igrf"),
                   help="the truth's magnetic field: 'case' (default) the field a fit of the record flies, the full "
                   "IGRF-14 of the epoch to degree 13 at the actual position (tabulated along the orbit) or, undated, "
                   "the paper's 1970 dipole; 'dipole' the case's dipole alone (the IGRF dipole of the epoch); 'igrf' "
                   "the full IGRF of the epoch evaluated at every step (needs an epoch)")


def _run_observe(args) -> int:
    """simulate the truth and write the instruments' observation record (CSV)

    Simulate the truth (Table 1 actual by default) on the paper's schedule, one observation every
    0.3 rad of orbital arc from t = 0, and read it with the paper's instruments: sun sensor counts
    (eqs. A1-A3), horizon scanner (1 deg) and damper angle (2 deg), each with a normal 0.1 deg edge
    error before quantization. Writes the record atomically and prints the readings per instrument.
    """
    from ggfit.experiment import pipeline
    from ggfit.io import checks, config
    from ggfit.io.record import write_record
    from ggfit.simulation.observe import record_summary

    checks.labelled("--count", checks.observed_count, args.count)
    case, epoch, physics, note = pipeline.observation_case(config.resolve_case(args.case), args.epoch,
                                                           args.truth_field, physics_of(args))
    satellite = config.resolve_satellite(args.satellite)
    instruments = parse_instruments(args.instruments)
    check_outputs(input_paths(args), out=args.out)
    record, truth = pipeline.observed_record(satellite, case, instruments, args.seed, args.count, args.variance,
                                             physics, epoch)
    if note:
        print(note)
    write_record(record, args.out)
    print(f"case {case.name}: {args.count} observation times over {truth.orbits[-1]:.2f} orbits; wrote {args.out}")
    print(record_summary(record, truth, instruments))
    return 0
