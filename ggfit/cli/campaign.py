"""``ggfit campaign``: many simulated fits on Dask (``ggfit.campaign``), appended to one CSV table."""

from __future__ import annotations

from ggfit.cli._arguments import check_outputs, command, count, input_paths, positive_int, workers


def add_campaign(subparsers) -> None:
    p = command(subparsers, _run_campaign)
    p.add_argument("--spec", metavar="FILE", help="TOML with cases, instruments, unknowns (lists), seeds ('1-20' or "
                   "a list), count, initial_state, truth, consider, satellite (beside the spec); flags override it")
    p.add_argument("--cases", help="comma-separated cases, e.g. I,II; II+I is a joint fit of a record in each "
                   "(record k read with seed + k); default I")
    p.add_argument("--instruments", action="append", metavar="SET",
                   help="an instrument set, e.g. sun or sun,horizon; repeat for several; default sun")
    p.add_argument("--unknowns", action="append", metavar="SET",
                   help="an unknown set as for fit --unknowns; repeat for several; default alpha,d,m")
    p.add_argument("--seeds", help="seeds of the instrument errors, e.g. 1-20 or 1,3,5; default 1-3")
    p.add_argument("--count", type=count,
                   help="observation times per record; default 100")
    p.add_argument("--initial-state", choices=("steady", "free"), help="default steady")
    p.add_argument("--truth", metavar="LIST",
                   help="comma-separated truths: actual, Table 1 (attitude errors only, default); assumed, the "
                   "fitting model with zero unknowns; hidden:N or hidden:N-M, satellites drawn from the fitting one's "
                   "tolerances with seed N (both also z = (estimate - truth)/stderr)")
    p.add_argument("--satellite", metavar="NAME|FILE",
                   help="the fitting satellite, as fit --satellite: a Table 1 preset or a TOML file (the truths "
                   "assumed and hidden:N are then that satellite and draws from its tolerances); default assumed")
    p.add_argument("--edit-sigma", metavar="K|off",
                   help="sigma editing at K x RMS, as fit --edit-sigma, or off to keep every reading; default 3 "
                   "(or the spec's edit_sigma)")
    p.add_argument("--consider", action="store_true", default=None,
                   help="also the consider standard errors (cse_ columns; zc_ against a truth)")
    p.add_argument("--out", required=True, metavar="FILE", help="CSV table to append to (created if absent)")
    p.add_argument("--scheduler", default="local", metavar="local|serial|tcp://HOST:PORT",
                   help="a local Dask cluster (default), this process, or an existing scheduler")
    p.add_argument("--workers", type=workers, help="processes of the local cluster; default one per core")
    p.add_argument("--limit", type=positive_int, help="stop after this many new fits")


def _run_campaign(args) -> int:
    """many simulated fits (seeds x cases x truths x instruments x unknowns) on Dask, into one CSV table

    Run many simulated fits and append one row per finished fit to a CSV table; running it again resumes,
    skipping the rows already there. A summary per group is printed at the end. Needs Dask unless
    --scheduler serial (pip install 'ggfit[campaign]').
    """
    from ggfit import campaign

    check_outputs(input_paths(args), out=args.out)
    spec = campaign.spec_from(args.spec, args.cases, args.instruments, args.unknowns, args.seeds, args.count,
                              args.initial_state, args.truth, args.consider, args.satellite, args.edit_sigma)
    check_outputs([*input_paths(args), spec.satellite], out=args.out)  # the spec's satellite file too
    rows = campaign.run_campaign(spec, args.out, args.scheduler, args.workers, args.limit,
                                 compile=False if args.no_compile else None, cache_dir=args.cache_dir)
    print(campaign.summary(rows, spec))
    return 0
