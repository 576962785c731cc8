"""Common, pools: thread pools that a Ctrl-C (or a failed task) ends at once, and SIGINT
held back where it must not land.

``with ThreadPoolExecutor() as pool`` waits on exit for every task submitted, so a Ctrl-C
during a sweep of thousands of chunks, or during the compiles of a robot's functions,
was answered only when all of them had run (a minute and more on a loaded machine).

A terminal's Ctrl-C goes to every process of the foreground group: Dask's worker
processes printed a hundred lines of tracebacks beside ctgen's one; they are started with
SIGINT ignored (:func:`sigint_held`), which they inherit, and ctgen closes them.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from concurrent.futures import ThreadPoolExecutor


@contextlib.contextmanager
def thread_pool(workers: int):
    """A ThreadPoolExecutor of ``workers`` threads that, however the block ends, drops the
    tasks not yet started and waits only for the running ones."""
    pool = ThreadPoolExecutor(max_workers=workers)
    try:
        yield pool
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


@contextlib.contextmanager
def sigint_held():
    """A Ctrl-C during the block delivered at its end (raised as KeyboardInterrupt there),
    and never seen by the processes started inside.

    SIGINT is blocked in this thread, so that one arriving is kept pending, and ignored
    meanwhile, the disposition child processes inherit across exec (a blocked mask is not:
    multiprocessing's spawn starts its children with none), so that Dask's worker
    processes ignore the terminal's Ctrl-C; the handler comes back before the signal is
    unblocked. Outside the main thread, or where the platform cannot block signals, nothing
    is held."""
    if not hasattr(signal, "pthread_sigmask") or threading.current_thread() is not threading.main_thread():
        yield
        return
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, handler)
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
