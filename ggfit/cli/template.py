"""``ggfit template``: a preset satellite or case (or a checked TOML file) printed as TOML."""

from __future__ import annotations

import sys

from ggfit.cli._arguments import command
from ggfit.model.cases import CASES
from ggfit.model.satellite import SATELLITES

_TEMPLATE_DEFAULTS = {"satellite": "actual", "case": "I"}


def add_template(subparsers) -> None:
    p = command(subparsers, _run_template)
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
    from ggfit.io import config

    name = args.preset or _TEMPLATE_DEFAULTS[args.kind]
    if args.kind == "satellite":
        obj = config.resolve_satellite(name)
        title = f"Table 1, {name.lower()} column" if name.lower() in SATELLITES else name
    else:
        obj = config.resolve_case(name)
        title = f"case {obj.name} of the paper" if name.upper() in CASES else name
    sys.stdout.write(config.dumps(obj, title))
    return 0
