"""Ctrl-C stops the library's long native calls in every thread, not only the main one.

Python delivers a signal to the main thread only, so a simulation or batch started from a
worker thread (a GUI's, a web server's, a ``concurrent.futures`` pool's) would not see the
KeyboardInterrupt that stops the program. At import, the library therefore chains its own
handler before the SIGINT handler it finds (Python's default, which raises KeyboardInterrupt,
or any handler of the program's): the handler calls :func:`interrupt`, then the handler it
found, so the main thread behaves exactly as before. Every library call that began before the
interrupt, in any thread, stops at its next look (within 20 ms in a native run or batch, between
chunks of a Monte Carlo) and raises KeyboardInterrupt; calls that begin afterwards run. A call
begins when it is entered (:func:`watched`), so an interrupt during its Python preparation
counts too. A library imported first from another thread has its handler installed by the main
thread as soon as that thread runs Python again.

A program that installs its own SIGINT handler after importing the library replaces the
chain: call :func:`interrupt` from that handler (or from anywhere) to stop the calls.
"""

from __future__ import annotations

import functools
import signal
import threading

from . import _native


def interrupt() -> None:
    """Stop every long native call (``simulate``, ``simulate_batch``) under way in any thread.

    Each stops at its next look (within 20 ms) and raises KeyboardInterrupt in the thread that
    called it; calls that begin afterwards run. Safe to call from any thread and from a signal
    handler.
    """
    _native.interrupt()


def watched(function):
    """Decorate a long library call: interrupts from its entry on stop the native calls it
    makes (and :func:`check` raises), whichever thread it runs in.

    Parameters
    ----------
    function : callable
        The library function.

    Returns
    -------
    callable
        The function, watched.
    """

    @functools.wraps(function)
    def call(*args, **kwargs):
        _native.begin_call()
        try:
            return function(*args, **kwargs)
        finally:
            _native.end_call()

    return call


def check() -> None:
    """KeyboardInterrupt if an interrupt came since the watched call under way in this thread
    began: for a long call's own loop between native calls.

    Raises
    ------
    KeyboardInterrupt
        An interrupt came.
    """
    _native.check_interrupted()


def _chained(previous):
    """A SIGINT handler that calls :func:`interrupt`, then ``previous``."""

    def on_interrupt(signum, frame):
        interrupt()
        return previous(signum, frame)

    on_interrupt.chained_by_suspension = True
    return on_interrupt


def install() -> bool:
    """Chain :func:`interrupt` before the current SIGINT handler (done once, at import).

    Returns
    -------
    bool
        Whether the handler is chained now: not when called outside the main thread (the main
        thread installs it at its next look at pending calls), nor when SIGINT is ignored,
        left to the operating system or handled outside Python.
    """
    if threading.current_thread() is not threading.main_thread():
        _native.install_in_main_thread()
        return False
    previous = signal.getsignal(signal.SIGINT)
    if getattr(previous, "chained_by_suspension", False):
        return True
    if not callable(previous):
        return False
    signal.signal(signal.SIGINT, _chained(previous))
    return True
