"""What a running command shares: the interrupt flag (SIGINT, SIGTERM, SIGHUP) and its stage boundaries.

IPOPT and CVODES catch an exception raised inside their callbacks, print its traceback and carry
on or report their own error. So inside `solver_call()` the signal handler only records the
signal (IPOPT's iteration callback asks `interrupt_signal()` and stops the solve); elsewhere it
records and raises `Interrupted`. The command line turns the record into exit 128 + signal.
"""

from __future__ import annotations

import contextlib
import signal

from ggfit.support.progress import stage

_received: list[int] = []
_in_solver: list[bool] = []


class Interrupted(BaseException):
    """The user interrupted the work (SIGINT, SIGTERM or SIGHUP); not an Exception, so no handler swallows it."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _on_signal(signum, _frame) -> None:
    """Record the signal; raise `Interrupted` for the first one outside a solver. A second Ctrl-C is only
    recorded, so it cannot break the clean-up the first one started (temporary files removed, a cluster closed)."""
    _received.append(signum)
    if not _in_solver and len(_received) == 1:
        raise Interrupted(signum)


@contextlib.contextmanager
def solver_call():
    """A call into CasADi: a signal is only recorded inside, and raised as `Interrupted` on the way out."""
    _in_solver.append(True)
    try:
        yield
    finally:
        _in_solver.pop()
    check_interrupted()


deferred = solver_call  # a block a signal does not break (an output's rename): check_interrupted() before each step


STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP") if hasattr(signal, name))


def install_handlers(clear: bool = True) -> None:
    """Route SIGINT, SIGTERM and SIGHUP (a closed terminal) to `Interrupted` (main thread only; elsewhere a
    no-op); a signal the process was started ignoring stays ignored (`nohup`, a shell's background job, as
    Python itself leaves an ignored SIGINT); clear: forget earlier ones."""
    if clear:
        _received.clear()
    with contextlib.suppress(ValueError):
        for signum in STOP_SIGNALS:
            if signal.getsignal(signum) is not signal.SIG_IGN:
                signal.signal(signum, _on_signal)


def interrupt_signal() -> int | None:
    """The first signal received since `install_handlers`, or None."""
    return _received[0] if _received else None


def check_interrupted() -> None:
    """Raise `Interrupted` if a signal arrived while a solver held control."""
    if _received:
        raise Interrupted(_received[0])


_BLAS: list = []  # threadpoolctl's controller, made at first use


def one_blas_thread():
    """A with block in which numpy's BLAS runs on one thread (threadpoolctl), restored on the way out: the fit's
    matrices are too small for BLAS threads to pay, and OpenBLAS's helper threads busy-wait after each call."""
    if not _BLAS:
        from threadpoolctl import ThreadpoolController

        _BLAS.append(ThreadpoolController())  # finds the loaded BLAS libraries once
    return _BLAS[0].limit(limits=1, user_api="blas")


def progress(name: str) -> None:
    """A stage boundary: `Interrupted` if a signal was recorded (a library may have swallowed it), then the
    stage's line (`support.progress.stage`: 'ggfit: NAME' on stderr when GGFIT_PROGRESS=1)."""
    check_interrupted()
    stage(name)
