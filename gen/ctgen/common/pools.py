"""Common, pools: thread pools that a Ctrl-C (or a failed task) ends at once.

``with ThreadPoolExecutor() as pool`` waits on exit for every task submitted, so a Ctrl-C
during a sweep of thousands of chunks, or during the compiles of a robot's functions,
was answered only when all of them had run (a minute and more on a loaded machine).
"""

from __future__ import annotations

import contextlib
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
