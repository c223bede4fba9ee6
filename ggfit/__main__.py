"""``python -m ggfit`` and the ``ggfit`` console script: the signal handlers first, then the imports.

Importing the command line loads CasADi, numpy and matplotlib (a second or more); a Ctrl-C in that
time ends as ``ggfit: interrupted`` and exit 130, like one during the work, not as a traceback. At
the end the exit handlers run with a signal only recorded, and the process ends at once: a signal
during the interpreter's teardown (after every output is written) still ends as 128 + signal, never
as a kill by the signal's default action.

OpenBLAS starts one helper thread per core when numpy loads, and those threads' start, buffers and
busy-waits cost a short command more CPU than its BLAS work gains: the command line asks for one
thread (OPENBLAS_NUM_THREADS, unless the user set it) before numpy is imported. The fit's matrices
are small and every fit already runs BLAS on one thread (`runtime.one_blas_thread`).
"""

import atexit
import os
import sys

from ggfit.support.runtime import Interrupted, deferred, install_handlers, interrupt_signal, progress


def _finish(status: int) -> int:
    """Flush, run the exit handlers with signals only recorded, and end the process with the status."""
    try:
        with deferred():
            for stream in (sys.stdout, sys.stderr):
                try:
                    stream.flush()
                except (OSError, ValueError):
                    pass
            atexit._run_exitfuncs()
    except Interrupted:
        pass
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
