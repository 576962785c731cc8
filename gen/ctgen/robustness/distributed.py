"""Robustness, distributed: a sweep's chunks on this machine's cores or on a Dask cluster.

A sweep is a list of chunks and one module-level function ``task(evaluator, chunk)`` (an
evaluator of :mod:`ctgen.robustness.sweep` loaded in the process that runs it; another image
of a compiled library comes with its own module-level ``load``, as
:mod:`ctgen.identify.fleet`'s regressor does). Three ways to run
it, with identical results, because the chunks are fixed by the caller (never by the
number of workers), each chunk is computed on its own by the same compiled library, and
the results come back in chunk order:

- ``local`` (default): threads of this process, one per core (the C and LAPACK calls
  release the GIL);
- a ``LocalCluster`` of ``workers`` Dask worker processes on this machine (nothing to start);
- an existing Dask cluster at ``scheduler`` (``tcp://HOST:PORT``, or ``tls://HOST:PORT``
  with the client's :class:`TLS` files). The compiled library reaches the workers as task
  data (:class:`ctgen.robustness.sweep.LibraryImage`, scattered once to every worker), and
  each loads it from a private temporary folder, so no file system is shared; the workers
  need ctgen installed (the same version) and a C library, not a compiler.

A Dask cluster runs whatever code its clients send (``Client.run``), as the user its
workers run as: a scheduler that anyone can reach is a remote shell for them. The local
cluster listens on 127.0.0.1 only; an existing one should be bound to a private interface
or require TLS with client certificates (docs/robustness.md has both recipes).
"""

from __future__ import annotations

import asyncio
import concurrent.futures
import logging
import os
import re
import sys
from dataclasses import dataclass
from typing import Self

from tqdm import tqdm

from ctgen.common.errors import ClusterError, UsageError
from ctgen.common.pools import sigint_held, thread_pool
from ctgen.common.text import one_line, quoted
from ctgen.robustness import sweep

#: Times the chunks of a sweep whose workers were lost are submitted again.
RESUBMISSIONS = 2
#: Seconds to wait for an existing scheduler before giving up.
CONNECT_TIMEOUT = 20
#: A scheduler's address: tcp:// or tls://, a host name, an IPv4 address or an IPv6 one in
#: brackets, and a port.
SCHEDULER_ADDRESS = re.compile(r"(tcp|tls)://(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9](?:[A-Za-z0-9.-]*[A-Za-z0-9])?):([0-9]{1,5})")


@dataclass(frozen=True)
class TLS:
    """A TLS client's files (PEM): the certificate authority that signed the cluster's
    certificates, and this client's certificate and key, which the scheduler checks."""

    ca_file: str
    cert: str
    key: str

    def security(self):
        """distributed's Security: these files, encryption required."""
        from distributed import Security

        return Security(tls_ca_file=self.ca_file, tls_client_cert=self.cert, tls_client_key=self.key,
                        require_encryption=True)


def scheduler_problem(address: str, tls: TLS | None) -> str | None:
    """Why ``address`` (with these TLS files or none) cannot name a scheduler, or None."""
    match = SCHEDULER_ADDRESS.fullmatch(address)
    if match is None:
        return f"{quoted(address)} is not tcp://HOST:PORT or tls://HOST:PORT"
    if not 0 < int(match.group(3)) < 65536:
        return f"{quoted(address)}: the port must be in 1..65535"
    if match.group(1) == "tls" and tls is None:
        return f"{quoted(address)}: a tls:// scheduler needs --tls-ca-file, --tls-cert and --tls-key"
    if match.group(1) == "tcp" and tls is not None:
        return f"{quoted(address)}: the TLS files need a tls:// address"
    return None


@dataclass(frozen=True)
class Cluster:
    """Where chunks run: ``scheduler`` (an address, with ``tls`` files for a tls:// one),
    else ``workers`` local Dask processes, else (both None) this process's threads.

    Raises
    ------
    UsageError
        For an address that is not one (:func:`scheduler_problem`), an empty one included.
    """

    scheduler: str | None = None
    workers: int | None = None
    tls: TLS | None = None

    def __post_init__(self):
        if self.scheduler is not None:
            problem = scheduler_problem(self.scheduler, self.tls)
            if problem:
                raise UsageError(f"--scheduler {problem}")
        elif self.tls is not None:
            raise UsageError("--tls-ca-file, --tls-cert and --tls-key belong to --scheduler tls://HOST:PORT")

    @property
    def label(self) -> str:
        if self.scheduler:
            return f"Dask cluster at {self.scheduler}"
        if self.workers:
            return f"Dask LocalCluster of {self.workers} worker process{'es' if self.workers > 1 else ''}"
        return f"{os.cpu_count()} threads of this process"


def _worker_lost(exception: BaseException) -> bool:
    """Whether a chunk failed by its worker's loss, not by an error of the task itself: the
    task, its data or its finished result gone with the worker (cancelled), Dask's
    KilledWorker after repeated deaths, a connection closed."""
    from distributed import KilledWorker
    from distributed.comm.core import CommClosedError

    return isinstance(exception, (KilledWorker, CommClosedError, asyncio.CancelledError, concurrent.futures.CancelledError))


def _progress(label: str, total: int) -> tqdm:
    return tqdm(total=total, desc=label, unit="chunk", leave=False, disable=not sys.stderr.isatty())


def _run(task, chunk, image, load):
    """One chunk in whichever process runs it: the library loaded (once per process), the task run."""
    return task(load(image), chunk)


class Runner:
    """Runs sweeps of one library on one :class:`Cluster`; a context manager (closes Dask).

    Parameters
    ----------
    image : ctgen.robustness.sweep.LibraryImage, or any picklable image of a library
        Scattered once to every Dask worker.
    cluster : Cluster
    load : callable
        ``load(image)``, the evaluator the tasks take, loaded once per process: a
        module-level function (Dask sends it by name), :func:`ctgen.robustness.sweep.load`
        by default.
    """

    def __init__(self, image, cluster: Cluster = Cluster(), load=sweep.load):
        self.image, self.cluster, self.load = image, cluster, load
        self._client = self._local_cluster = self._image_future = None
        if cluster.scheduler or cluster.workers:
            self._connect()

    def _connect(self) -> None:
        from dask.distributed import Client, LocalCluster

        try:
            if self.cluster.scheduler:
                security = self.cluster.tls.security() if self.cluster.tls else None
                self._client = Client(self.cluster.scheduler, timeout=CONNECT_TIMEOUT, security=security)
            else:
                # the scheduler and workers on the loopback interface only: nobody else can reach them
                # the workers never see a Ctrl-C (ctgen closes them), and their logs stay quiet
                # below CRITICAL: a task's failure reaches ctgen as its exception, and a close
                # after a Ctrl-C logged a page of heartbeat errors and warnings
                with sigint_held():
                    self._local_cluster = LocalCluster(n_workers=self.cluster.workers, threads_per_worker=1,
                                                       processes=True, dashboard_address="127.0.0.1:0",
                                                       host="127.0.0.1", silence_logs=logging.CRITICAL)
                    self._client = Client(self._local_cluster)
        except Exception as exc:  # noqa: BLE001 - refused, timed out, a bad certificate, not a Dask server
            where = f"--scheduler {self.cluster.scheduler}" if self.cluster.scheduler else "the local Dask cluster"
            raise UsageError(one_line(f"{where}: cannot connect ({type(exc).__name__}: {exc})")) from None
        self._image_future = self._client.scatter(self.image, broadcast=True)

    def map(self, task, chunks: list, label: str) -> list:
        """``[task(evaluator, chunk) for chunk in chunks]``, in chunk order."""
        with _progress(label, len(chunks)) as progress:
            if self._client is None:
                with thread_pool(os.cpu_count() or 1) as pool:
                    futures = [pool.submit(_run, task, chunk, self.image, self.load) for chunk in chunks]
                    results = []
                    for future in futures:
                        results.append(future.result())
                        progress.update(1)
                    return results
            return self._dask_map(task, chunks, progress)

    def _dask_map(self, task, chunks: list, progress) -> list:
        """The chunks on the Dask cluster, sent as data straight to the workers (in the task
        graph a 65536-sample sweep's was 224 MB, and Dask warned). A chunk whose worker was
        lost (killed, its machine gone: the task, or the data it needs, is cancelled) is
        submitted again, up to RESUBMISSIONS times, with the library scattered anew; a task
        that raised is raised at once."""
        from dask.distributed import as_completed

        results, missing = [None] * len(chunks), list(range(len(chunks)))
        for attempt in range(RESUBMISSIONS + 1):
            if attempt:
                self._image_future = self._client.scatter(self.image, broadcast=True, hash=False)
            data = self._client.scatter([chunks[i] for i in missing], hash=False)
            futures = dict(zip(self._client.map(_run, [task] * len(missing), data, image=self._image_future,
                                                load=self.load, pure=False), missing))
            done, lost = set(), None
            for future in as_completed(list(futures)):
                try:
                    results[futures[future]] = future.result()
                except (Exception, asyncio.CancelledError) as exc:  # asyncio's cancellation is a BaseException
                    if not _worker_lost(exc):
                        raise  # the task's own exception
                    lost = exc
                    continue
                done.add(futures[future])
                progress.update(1)
            missing = [i for i in missing if i not in done]
            if not missing:
                return results
        raise ClusterError(one_line(f"the Dask cluster lost the workers of {len(missing)} of {len(chunks)} chunks "
                                    f"{RESUBMISSIONS + 1} times ({type(lost).__name__}: {lost}); the sweep was not "
                                    "finished"))

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
        if self._local_cluster is not None:
            self._local_cluster.close()
        self._client = self._local_cluster = None

    def __enter__(self) -> Self:
        return self

    def __exit__(self, kind, value, traceback) -> None:
        if kind is not None:
            # torn down on an error or a Ctrl-C: the client's half-done sends (a scatter, a
            # gather) end in closed connections that asyncio and Dask would log, a page of
            # tracebacks beside ctgen's one line
            for name in ("asyncio", "distributed", "tornado"):
                logging.getLogger(name).setLevel(logging.CRITICAL)
        self.close()
