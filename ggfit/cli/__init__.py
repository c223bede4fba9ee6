"""The ``ggfit`` command line: the parser, ``main`` and its error lines.

One module per command, its ``add_<name>(subparsers)`` in ``COMMANDS``. Bad input (GGFitError, OSError,
usage errors) ends as one line ``ggfit: error: ...`` and exit 2; any other exception as one line with a
``--debug`` hint, exit 70; SIGINT, SIGTERM or SIGHUP as ``ggfit: interrupted``, exit 128 + signal; a
closed stdout pipe quietly as 141.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import signal
import sys
import warnings

from ggfit.cli.campaign import add_campaign
from ggfit.cli.fit import add_fit
from ggfit.cli.horizon import add_horizon
from ggfit.cli.modes import add_modes
from ggfit.cli.observability import add_observability
from ggfit.cli.observe import add_observe
from ggfit.cli.predict import add_predict
from ggfit.cli.simulate import add_simulate
from ggfit.cli.study import add_study
from ggfit.cli.template import add_template
from ggfit.model import compiled
from ggfit.support.errors import GGFitError
from ggfit.support.runtime import check_interrupted, install_handlers, interrupt_signal, one_blas_thread

EXIT_USAGE = 2
EXIT_INTERNAL = 70  # sysexits' EX_SOFTWARE: a bug, not bad input

COMMANDS = (add_simulate, add_modes, add_template, add_observe, add_fit, add_observability, add_predict, add_study,
            add_campaign, add_horizon)


class _UsageError(Exception):
    """argparse refused the command line (message is one line)."""


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that reports a usage error as one line instead of usage + exit, and takes a negative number
    in exponent form (--start-hours -1e3) as a value, as it takes -1000 (argparse's own pattern has no exponent)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = re.compile(r"^-(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?$")

    def error(self, message):
        raise _UsageError(f"{message} (see '{self.prog} --help')")


def _one_line(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        where = f": {exc.filename}" if exc.filename else ""
        text = f"{exc.strerror}{where}"
    else:
        text = str(exc) or type(exc).__name__
    return " ".join(text.split())


class _Version(argparse.Action):
    """--version, with the installed version read only when asked (importlib.metadata is slow to import)."""

    def __init__(self, option_strings, dest, **kwargs):
        super().__init__(option_strings, dest, nargs=0, default=argparse.SUPPRESS, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        from ggfit.experiment.fit_file import ggfit_version

        print(f"ggfit {ggfit_version()}")  # on stdout, as argparse's own version action prints
        parser.exit()


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ggfit", description="Attitude of the passive gravity-gradient satellite of NASA TN D-5592 "
                     "(Tinling & Merrick 1969): truth simulation, linear modes, trajectory fitting.")
    parser.add_argument("--no-compile", action="store_true",
                        help="run the model on CasADi's SX virtual machine instead of compiled C "
                        f"(also: {compiled.ENV_NO_COMPILE}=1)")
    parser.add_argument("--cache-dir", metavar="DIR",
                        help=f"folder of the compiled model; default ${compiled.ENV_CACHE_DIR}, else "
                        "$XDG_CACHE_HOME/ggfit (~/.cache/ggfit)")
    parser.add_argument("--version", action=_Version, help="show the version and exit")
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an unexpected error, and numpy's warnings")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for add in COMMANDS:
        add(subparsers)
    return parser


def _run_command(args) -> int:
    """The command's own work, with numpy's RuntimeWarnings kept off stderr (a failed fit says why itself)."""
    compiled.configure(compile=False if args.no_compile else None, cache_dir=args.cache_dir)
    with warnings.catch_warnings(), one_blas_thread():
        if not args.debug:
            warnings.simplefilter("ignore", RuntimeWarning)
        return int(args.run(args) or 0)


EXIT_BROKEN_PIPE = 128 + signal.SIGPIPE  # what a shell shows for a tool killed by SIGPIPE (head closed the pipe)


class _CheckedStream:
    """stdout with the interrupt flag checked before each write: nothing is printed after a signal."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text):
        check_interrupted()
        return self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


def main(argv=None) -> int:
    """Run one command; returns the exit status (0; 1 a failed fit; 2 bad input; 70 a bug; 128 + signal; 141 a
    closed stdout pipe). A signal received at any point, even one a library swallowed, ends as 128 + signal."""
    install_handlers(clear=argv is not None)  # run as a program, keep a signal of the imports (ggfit.__main__)
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    stdout = sys.stdout
    sys.stdout = _CheckedStream(stdout)
    try:
        check_interrupted()
        args = build_parser().parse_args(argv)
        status = _run_command(args)
        check_interrupted()
        sys.stdout.flush()
        return status
    except _UsageError as exc:
        print(f"ggfit: error: {_one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except BaseException as exc:
        if interrupt_signal() is not None:
            print("ggfit: interrupted", file=sys.stderr)
            return 128 + interrupt_signal()
        if isinstance(exc, BrokenPipeError):  # stdout's reader went away: quiet, and nothing more written to it
            with contextlib.suppress(OSError, ValueError, AttributeError):
                os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return EXIT_BROKEN_PIPE
        if debug or not isinstance(exc, Exception):
            raise
        if isinstance(exc, (GGFitError, OSError)):
            print(f"ggfit: error: {_one_line(exc)}", file=sys.stderr)
            return EXIT_USAGE
        hint = "(rerun as 'ggfit --debug ...' for the traceback)"
        print(f"ggfit: internal error: {type(exc).__name__}: {_one_line(exc)} {hint}", file=sys.stderr)
        return EXIT_INTERNAL
    finally:
        sys.stdout = stdout


if __name__ == "__main__":
    sys.exit(main())
