"""Ctrl-C in kac-bench: a SIGINT is never lost, whatever code it lands in.

Python turns SIGINT into ``KeyboardInterrupt`` at the next bytecode of the
main thread. Where that is a finalizer (``__del__``, a weakref callback,
multiprocessing's ``Finalize``), Python prints "Exception ignored" and goes
on: the command ran to its end and exited 0 although it had been
interrupted. So, while a command runs (:func:`recording_sigint`):

- the SIGINT handler records the signal, then raises ``KeyboardInterrupt``
  as Python's default handler does;
- the run loop calls :func:`raise_if_interrupted` after every result, so a
  swallowed interrupt stops the command at the next result;
- the command's end checks :func:`interrupted`: a recorded SIGINT exits 130
  ("interrupted"), never 0.
"""

from __future__ import annotations

import contextlib
import signal
import threading

_seen = threading.Event()


def _handler(signum, frame):
    _seen.set()
    raise KeyboardInterrupt


@contextlib.contextmanager
def recording_sigint():
    """Install the recording SIGINT handler while the block runs (main thread only)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _seen.clear()
    previous = signal.signal(signal.SIGINT, _handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def interrupted() -> bool:
    """Whether a SIGINT was received since :func:`recording_sigint` started."""
    return _seen.is_set()


def raise_if_interrupted() -> None:
    """``KeyboardInterrupt`` if a SIGINT was received (and maybe swallowed) earlier."""
    if _seen.is_set():
        raise KeyboardInterrupt
