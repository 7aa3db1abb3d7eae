"""Interrupts that stop the work (DESIGN.md: exit 130, nothing written as if complete).

The command line runs each command inside :func:`stop_on_signals`: SIGINT (Ctrl-C) and
SIGTERM raise :class:`Interrupted`, a KeyboardInterrupt, and the signal is remembered
until the command ends. A library may swallow the KeyboardInterrupt: nlopt's CRS2 turns
one raised in the objective (often while its first call compiles a kernel) into a
SystemError, which a caller that records a failed fit as a result would then catch and
carry on. So the remembered signal is checked again where it matters:

- :func:`brdfkit.files.atomic_write` puts no file in place once a signal came;
- code that records an exception as a result (compare's failed fits and figures) calls
  :func:`reraise_interrupt` first, which also finds a KeyboardInterrupt in the
  exception's chain (nlopt keeps it there) when no handler is installed (library use);
- :func:`brdfkit.cli.main` exits 130 after a command that returned in spite of one.

A signal that lands while a finalizer (``__del__``, a weakref callback) runs raises
there, where Python can only report the exception as unraisable, with a traceback on
stderr; inside :func:`stop_on_signals` that report is dropped (the signal is remembered
and stops the command all the same).
"""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_received: list[int] = []


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM (:attr:`signum`) arrived."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _handler(signum, frame):
    _received.append(signum)
    raise Interrupted(signum)


@contextmanager
def stop_on_signals():
    """Inside, SIGINT and SIGTERM raise :class:`Interrupted` (and are remembered, see
    :func:`requested`); the previous handlers are back afterwards. Off the main thread
    (where Python cannot set handlers) it changes nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _received.clear()
    previous = {s: signal.signal(s, _handler) for s in SIGNALS}
    hook = sys.unraisablehook

    def unraisable(report):
        if not isinstance(report.exc_value, Interrupted):
            hook(report)

    sys.unraisablehook = unraisable
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
        sys.unraisablehook = hook
        _received.clear()


def requested() -> bool:
    """Whether SIGINT or SIGTERM arrived inside the current :func:`stop_on_signals`."""
    return bool(_received)


def check() -> None:
    """Raise :class:`Interrupted` if a signal arrived (though something swallowed it)."""
    if _received:
        raise Interrupted(_received[0])


def reraise_interrupt(error: BaseException) -> None:
    """Raise a KeyboardInterrupt where ``error`` stands for one: a signal arrived, or a
    KeyboardInterrupt is in its chain of causes and contexts (nlopt's SystemError).
    Call it before recording ``error`` as a result; it returns for any other error."""
    check()
    seen = set()
    e = error
    while e is not None and id(e) not in seen:
        if isinstance(e, KeyboardInterrupt):
            raise e
        seen.add(id(e))
        e = e.__cause__ or e.__context__
