"""``python -m ggfit`` and the ``ggfit`` console script: the signal handlers first, then the imports.

A Ctrl-C while CasADi, numpy and matplotlib load ends as ``ggfit: interrupted`` and exit 130, not a
traceback; at the end the exit handlers run with signals only recorded and the process ends at once,
so a signal during teardown still ends as 128 + signal. OpenBLAS is asked for one thread (unless the
user set OPENBLAS_NUM_THREADS) before numpy loads: its per-core helper threads cost a short command more
than they gain.
"""

import atexit
import contextlib
import os
import sys

from ggfit.support.runtime import Interrupted, deferred, install_handlers, interrupt_signal, progress


def _finish(status: int) -> int:
    """Flush, run the exit handlers with signals only recorded, and end the process with the status."""
    with contextlib.suppress(Interrupted), deferred():
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(OSError, ValueError):
                stream.flush()
        atexit._run_exitfuncs()
    if interrupt_signal() is not None and status < 128:
        print("ggfit: interrupted", file=sys.stderr, flush=True)
        status = 128 + interrupt_signal()
    os._exit(status)


def run() -> int:
    """The entry point: handlers installed before anything heavy is imported, then `ggfit.cli.main`."""
    install_handlers()
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    try:
        progress("loading")
        from ggfit.cli import main

        status = main()
    except BaseException:  # a C extension's import turns the Interrupted raised inside it into an ImportError
        if interrupt_signal() is None:
            raise
        print("ggfit: interrupted", file=sys.stderr)
        status = 128 + interrupt_signal()
    return _finish(status)


if __name__ == "__main__":
    sys.exit(run())
