"""What several commands share: argument types and limits, common options, output checks.

``command`` makes a command's parser from its ``_run_<name>`` function (name, help line and
description from the docstring). The types refuse a bad value in one line (argparse's usage error).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

from ggfit.io import checks
from ggfit.model.cases import CASES
from ggfit.model.instruments import INSTRUMENTS
from ggfit.model.satellite import SATELLITES
from ggfit.simulation.simulate import SETTLE_ORBITS, truth_physics
from ggfit.support.errors import GGFitError
from ggfit.support.files import check_output, same_file, write_file, write_text

PERIOD_MIN = CASES["I"].orbit.period_s / 60.0  # the paper's 1400 km orbit, for help texts
MAX_ORBITS, MAX_HOURS, MAX_START_HOURS = checks.MAX_ORBITS, checks.MAX_HOURS, checks.MAX_START_HOURS


def command(subparsers, run, **fields):
    """The parser of one command: its name from run's (_run_<name>), help and description from run's docstring."""
    name = run.__name__.removeprefix("_run_")
    help_line, _, rest = run.__doc__.partition("\n\n")
    description = " ".join(rest.split()).format(settle_orbits=SETTLE_ORBITS, **fields)
    parser = subparsers.add_parser(name, help=help_line.strip(), description=description)
    parser.set_defaults(run=run)
    return parser


# --- argument types ------------------------------------------------------------------------------


def checked(check, name: str | None = None):
    """An argparse type from a check of ggfit.io.checks: its GGFitError becomes argparse's one-line usage error."""

    def parse(text: str):
        try:
            return check(text)
        except GGFitError as exc:
            raise argparse.ArgumentTypeError(str(exc)) from None

    parse.__name__ = name or getattr(check, "__name__", "value")
    return parse


positive_float = checked(checks.positive_float)
positive_int = checked(checks.positive_int)
seed = checked(checks.seed)
count = checked(checks.count)
edit_sigma = checked(checks.edit_sigma)
epoch = checked(checks.epoch)
hours = checked(checks.hours, "number")
points_per_orbit = checked(checks.points_per_orbit, "whole number")
workers = checked(checks.workers, "whole number")


def float_in(low: float, high: float, unit: str):
    """An argparse type: a finite number in (low, high] (low excluded only when it is 0)."""
    return checked(checks.float_in(low, high, unit), "number")


# --- options of several commands -----------------------------------------------------------------


def satellite_argument(parser, default: str, what: str = "satellite: ") -> None:
    parser.add_argument("--satellite", default=default, metavar="NAME|FILE",
                        help=f"{what}a Table 1 preset ({', '.join(SATELLITES)}) or a TOML file "
                        f"(see 'ggfit template satellite'); default {default}")


def truth_satellite_argument(parser, fitted: bool = False) -> None:
    """--truth-satellite: of a fit, default actual; of a fit JSON's prediction (fitted), the truth ggfit simulated
    for the fit's record, and none for a record of one's own."""
    default = ("the truth ggfit simulated for the fit's record (fit without --observations), none for a fit of a "
               "record of one's own") if fitted else "actual"
    parser.add_argument("--truth-satellite", default=None if fitted else "actual", metavar="NAME|FILE",
                        help="the satellite simulated as the truth: a Table 1 preset or a TOML file "
                             f"(see 'ggfit template satellite'); default {default}")


def case_argument(parser, default: str | None, extra: str = "", required: bool = False) -> None:
    parser.add_argument("--case", default=default, required=required, metavar="NAME|FILE",
                        help=f"sun-orbit geometry: a preset of the paper ({', '.join(CASES)}, any letter case) or a "
                        f"TOML file (see 'ggfit template case')" + (f"; default {default}" if default else "") + extra)


def record_arguments(parser, instruments: str | None, seed_help: str, variance: bool = True) -> None:
    """--instruments, --seed, --count (and --variance) of a simulated record; instruments None: a record's own."""
    own = "sun when simulated, a record's own (its header) with --observations, which --instruments narrows"
    parser.add_argument("--instruments", default=instruments,
                        help=f"comma-separated subset of {','.join(INSTRUMENTS)}; default {instruments or own}")
    parser.add_argument("--seed", type=seed, default=1, help=seed_help)
    parser.add_argument("--count", type=count, default=100,
                        help="number of observation times (at most 100 in the paper); default 100")
    if variance:
        parser.add_argument("--variance", default="b4", choices=("b4", "exact"),
                            help="variance written for each simulated reading: b4, the paper's eq. (B4) (default; "
                            "overstates the simulation's scatter by 24-75%%), or exact, p^2/12 + sigma^2 for bin "
                            "width p and edge error sigma")


def unknowns_arguments(parser) -> None:
    """--unknowns and --initial-state, as the fit and the observability report take them."""
    parser.add_argument("--unknowns", default="alpha,d,m",
                        help="unknowns: alpha, d, m or names like alpha_1, m_3, and theta_ds (the damper spring bias, "
                        "deg; the paper adds it when the damper angle is fitted) or inertia (dI11, dI33 in kg m^2, "
                        "corrections to the main body's moments, dI22 = dI11 + dI33); default alpha,d,m")
    parser.add_argument("--initial-state", default="steady", choices=("steady", "free"),
                        help="steady: the model's own settled motion (default); free: eight more unknowns")


def bending_argument(parser) -> None:
    parser.add_argument("--bending-moves-mass", action="store_true",
                        help="truth side only: the simulated actual satellite's thermal bending also moves its boom "
                        "tip masses (inertia and centre of mass), beyond the paper's rigid-body premise; the fitting "
                        "model stays rigid. Default off")


def physics_of(args):
    """The truth's physics as --bending-moves-mass asks."""
    return truth_physics(bending_moves_mass=args.bending_moves_mass)


# --- inputs and outputs --------------------------------------------------------------------------


def check_writable(folder, label: str) -> None:
    """Refuse, before any work, a folder in which no file can be created (no permission, a read-only file system):
    a file is created there and removed at once."""
    try:
        fd, probe = tempfile.mkstemp(prefix=".ggfit-probe.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise GGFitError(f"{label}: cannot write in {folder} ({exc.strerror or exc})") from None
    try:
        os.close(fd)
    finally:
        os.unlink(probe)


def out_folder(text: str) -> Path:
    """--out DIR as a Path: a folder or absent (created when written, so its nearest existing folder writable)."""
    if not text.strip():
        raise GGFitError("--out: the folder name is empty; give --out a folder name")
    if text == "-":
        raise GGFitError("--out -: a folder is written, not stdout; give --out a folder name")
    out = Path(text)
    if out.exists() and not out.is_dir():
        raise GGFitError(f"--out {out}: exists and is not a directory")
    existing = next(folder for folder in (out, *out.parents) if folder.exists())
    if not existing.is_dir():
        raise GGFitError(f"--out {out}: {existing} exists and is not a directory")
    check_writable(existing, f"--out {out}")
    return out


INPUT_OPTIONS = ("observations", "fit", "satellite", "truth_satellite", "case", "spec", "guess", "preset")  # files read


def input_paths(args) -> list:
    """The files a command reads (every option of INPUT_OPTIONS it has), which no output may overwrite."""
    given = [getattr(args, name, None) for name in INPUT_OPTIONS]
    return [p for text in given if isinstance(text, str) and text for p in dict.fromkeys([text, *text.split(",")])
            if p and Path(p).is_file()]


def check_outputs(inputs, **targets) -> None:
    """Each output option's target: its folder exists, a regular file or absent, not an input, and not another
    output's, and its folder writable; stdout ('-') for --json only (another option would write a file named '-');
    an empty name (an unset shell variable) refused, not taken as no output."""
    seen = {}
    for option, target in targets.items():
        if target is not None and not target.strip():
            raise GGFitError(f"--{option}: the file name is empty; give --{option} a file name")
        if target == "-" and option != "json":
            raise GGFitError(f"--{option} -: only --json writes to stdout; give --{option} a file name")
        if target and target != "-":
            check_output(target, f"--{option}", inputs)
            check_writable(Path(target).parent, f"--{option} {target}")
            for other, path in seen.items():
                if same_file(target, path):
                    raise GGFitError(f"--{option} {target}: the same file as --{other}; give each output its own name")
            seen[option] = target


def write_json(target, data: dict) -> None:
    """JSON to stdout ('-') or to a file; nothing without a target."""
    if not target:
        return
    text = json.dumps(data, indent=2)
    if target == "-":
        print(text)
    else:
        write_text(target, text + "\n")


def write_png(path, figure) -> None:
    """A matplotlib figure written to path as PNG."""
    from ggfit.experiment.plots import save_figure

    write_file(Path(path), lambda p: save_figure(figure, p, "png"))


def _aem_name(key: str):
    """An argparse type: an AEM header value as io.aem writes it (one line of printable text without '='), checked
    when parsed rather than after the fit or the propagation."""

    def check(text: str) -> str:
        from ggfit.io.aem import _name  # imported when a name is given: the parser of every command is built

        return _name(text, key)

    return checked(check, "name")


def aem_arguments(parser) -> None:
    """--aem-version, --object-name, --object-id: how an --aem file is written."""
    parser.add_argument("--aem-version", type=int, choices=(1, 2), default=2,
                        help="CCSDS AEM version: 2 (ADM version 2, 504.0-B-2; default) or 1 for older readers")
    parser.add_argument("--object-name", type=_aem_name("OBJECT_NAME"), default="UNKNOWN", metavar="NAME",
                        help="the AEM's OBJECT_NAME (the satellite's name); default UNKNOWN, as CCSDS asks when not known")
    parser.add_argument("--object-id", type=_aem_name("OBJECT_ID"), default="UNKNOWN", metavar="ID",
                        help="the AEM's OBJECT_ID (international designator, e.g. 1969-041A); default UNKNOWN")


def aem_options(args) -> dict:
    """The keywords of io.aem.aem_text from the parsed --aem-version, --object-name, --object-id."""
    return {"version": args.aem_version, "object_name": args.object_name, "object_id": args.object_id}
