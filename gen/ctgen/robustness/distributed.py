"""Robustness, distributed: a sweep's chunks on this machine's cores or on a Dask cluster.

A sweep is a list of chunks and one module-level function ``task(evaluator, chunk)`` (an
evaluator of :mod:`ctgen.robustness.sweep` loaded in the process that runs it). Three ways to run
it, with identical results, because the chunks are fixed by the caller (never by the
number of workers), each chunk is computed on its own by the same compiled library, and
the results come back in chunk order:

- ``local`` (default): threads of this process, one per core (the C and LAPACK calls
  release the GIL);
- a ``LocalCluster`` of ``workers`` Dask worker processes on this machine (nothing to start);
- an existing Dask cluster at ``scheduler`` (``tcp://HOST:PORT``). The compiled library
  reaches the workers as task data (:class:`ctgen.robustness.sweep.LibraryImage`, scattered once
  to every worker), and each loads it from a private temporary folder, so no file system
  is shared; the workers need ctgen installed (the same version) and a C library, not a
  compiler.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from typing import Self

from tqdm import tqdm

from ctgen.common.errors import UsageError
from ctgen.common.pools import thread_pool
from ctgen.robustness import sweep

#: Seconds to wait for an existing scheduler before giving up.
CONNECT_TIMEOUT = 20


@dataclass(frozen=True)
class Cluster:
    """Where chunks run: ``scheduler`` (an address), else ``workers`` local Dask processes,
    else (both None) this process's threads."""

    scheduler: str | None = None
    workers: int | None = None

    @property
    def label(self) -> str:
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}"
        if self.workers:
            return f"Dask LocalCluster of {self.workers} worker process{'es' if self.workers > 1 else ''}"
        return f"{os.cpu_count()} threads of this process"


def _progress(label: str, total: int) -> tqdm:
    return tqdm(total=total, desc=label, unit="chunk", leave=False, disable=not sys.stderr.isatty())


def _run(task, chunk, image: sweep.LibraryImage):
    """One chunk in whichever process runs it: the library loaded (once per process), the task run."""
    return task(sweep.load(image), chunk)


class Runner:
    """Runs sweeps of one library on one :class:`Cluster`; a context manager (closes Dask).

    Parameters
    ----------
    image : ctgen.robustness.sweep.LibraryImage
    cluster : Cluster
    """

    def __init__(self, image: sweep.LibraryImage, cluster: Cluster = Cluster()):
        self.image, self.cluster = image, cluster
        self._client = self._local_cluster = self._image_future = None
        if cluster.scheduler or cluster.workers:
            self._connect()

    def _connect(self) -> None:
        from dask.distributed import Client, LocalCluster

        try:
            if self.cluster.scheduler:
                self._client = Client(self.cluster.scheduler, timeout=CONNECT_TIMEOUT)
            else:
                self._local_cluster = LocalCluster(n_workers=self.cluster.workers, threads_per_worker=1,
                                                   processes=True, dashboard_address=":0")
                self._client = Client(self._local_cluster)
        except (OSError, TimeoutError) as exc:
            raise UsageError(f"--scheduler {self.cluster.scheduler}: cannot connect ({exc})") from None
        self._image_future = self._client.scatter(self.image, broadcast=True)

    def map(self, task, chunks: list, label: str) -> list:
        """``[task(evaluator, chunk) for chunk in chunks]``, in chunk order."""
        with _progress(label, len(chunks)) as progress:
            if self._client is None:
                with thread_pool(os.cpu_count() or 1) as pool:
                    futures = [pool.submit(_run, task, chunk, self.image) for chunk in chunks]
                    results = []
                    for future in futures:
                        results.append(future.result())
                        progress.update(1)
                    return results
            from dask.distributed import as_completed

            futures = self._client.map(_run, [task] * len(chunks), chunks, image=self._image_future, pure=False)
            for _ in as_completed(futures):
                progress.update(1)
            return self._client.gather(futures)

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
        if self._local_cluster is not None:
            self._local_cluster.close()
        self._client = self._local_cluster = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
