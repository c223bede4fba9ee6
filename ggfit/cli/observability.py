"""``ggfit observability``: rank, condition and Cramer-Rao deviations of the unknowns from a schedule."""

from __future__ import annotations

from ggfit.cli._arguments import (
    case_argument,
    check_outputs,
    command,
    input_paths,
    record_arguments,
    satellite_argument,
    truth_satellite_argument,
    unknowns_arguments,
    write_json,
)
from ggfit.model.instruments import parse_instruments


def add_observability(subparsers) -> None:
    p = command(subparsers, _run_observability)
    case_argument(p, "I")
    record_arguments(p, "sun", "seed of the simulated record; default 1", variance=False)
    unknowns_arguments(p)
    satellite_argument(p, "assumed", "the fitting satellite, at whose reference motion H is taken: ")
    truth_satellite_argument(p)
    p.add_argument("--gamma", metavar="DEG,DEG,...",
                   help="sweep: sunline angles to the orbit normal (deg), node = 90 - gamma, sun longitude 0")
    p.add_argument("--json", metavar="PATH|-", help="write the report as JSON to PATH, or '-' for stdout")


def _run_observability(args) -> int:
    """rank, condition and Cramer-Rao standard deviations of the unknowns from a schedule

    The paper's observability test: the exact weighted Jacobian H of the readings of a record simulated
    as fit simulates it (from Table 1 actual, or --truth-satellite) with respect to the unknowns, at the
    reference motion of p = 0 of the fitting satellite (Table 1 assumed, or --satellite, as fit takes it).
    Prints its rank (tolerance 1e-8 relative, columns in nominal scales), singular values, condition
    number, weakest directions, correlations, Cramer-Rao standard deviations (deg, m, Wb m) and the information per
    instrument and per orbit. With --gamma, sweeps the sunline's angle to the orbit normal instead.
    """
    from ggfit.experiment import pipeline
    from ggfit.experiment.observability import parse_gammas
    from ggfit.io import config
    from ggfit.model.unknowns import parse_unknowns

    case = config.resolve_case(args.case)
    instruments = parse_instruments(args.instruments)
    unknowns = parse_unknowns(args.unknowns)
    for given in (args.satellite, args.truth_satellite):  # refused before any work; passed on by name, kept
        config.resolve_satellite(given)
    check_outputs(input_paths(args), json=args.json)
    gammas = parse_gammas(args.gamma) if args.gamma is not None else None
    result = pipeline.observability(case, instruments, unknowns, args.initial_state, args.count, args.seed, gammas,
                                   args.satellite, args.truth_satellite)
    if args.json != "-":
        print(result.text())
    write_json(args.json, result.to_json())
    return 0
