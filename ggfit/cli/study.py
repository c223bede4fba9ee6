"""``ggfit study``: the studies that reproduce the paper's figures and tables (``ggfit.studies``)."""

from __future__ import annotations

from ggfit.cli._arguments import command, out_folder


def add_study(subparsers) -> None:
    from ggfit.studies import STUDIES

    p = command(subparsers, _run_study, studies=", ".join(STUDIES))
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
    from ggfit.studies import STUDIES, describe, run_all, run_study

    if args.list or not args.name:
        for name in STUDIES:
            print(f"{name:<24} {describe(name)}")
        return 0
    out = out_folder(args.out)
    if args.name == "all":
        print(f"wrote {run_all(out, args.reduced)}")
    else:
        run_study(args.name, out, args.reduced)
        print(f"wrote {out / (args.name + '.md')}")
    return 0
