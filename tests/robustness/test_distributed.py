"""Sweeps on Dask: a real scheduler and two workers started as processes, results identical
to the serial run; the library reaches the workers as bytes, not through the file system."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from ctgen import spec
from ctgen.robustness import distributed, region, sweep
from ctgen.spec import uncertain

pytest.importorskip("distributed")
#: Seconds to wait for the scheduler and the workers to come up.
STARTUP = 60


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """``dask scheduler`` and two ``dask worker`` processes, each worker with an empty build
    cache of its own and another working folder, so nothing of this process's files is there."""
    dask = str(Path(sys.executable).with_name("dask"))
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    processes = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                   "--no-dashboard"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    for k in range(2):
        folder = tmp_path_factory.mktemp(f"worker{k}")
        env = {**os.environ, "CTGEN_CACHE": str(folder / "cache")}
        processes.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard",
                                           "--local-directory", str(folder)], cwd=folder, env=env,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from dask.distributed import Client

    try:
        with Client(address, timeout=STARTUP) as client:
            client.wait_for_workers(2, timeout=STARTUP)
        yield address
    finally:
        for process in reversed(processes):
            process.terminate()
        for process in processes:
            try:
                process.wait(timeout=20)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()


def _analyse(cluster: distributed.Cluster):
    model = uncertain.resolve(spec.load("puma560"), [uncertain.parse_option("payload.mass=0:10")])
    loop = region.Loop.of(np.full(6, 100.0), np.full(6, 20.0), model.nominal_p)
    box = region.make_region(model.spec)
    with distributed.Runner(sweep.analysis_library(model.spec), cluster) as runner:
        # 128 samples x 16 steps x 1 ray in chunks of 256: 8 chunks to share between the workers
        out = region.analyse(model, loop, box, 128, 3, runner, chunk=256)
    for volatile in ("throughput", "cluster"):
        out.pop(volatile)
    return out


@pytest.fixture(scope="module")
def serial():
    return _analyse(distributed.Cluster())


def test_two_workers_give_the_serial_result_exactly(cluster, serial):
    assert _analyse(distributed.Cluster(scheduler=cluster)) == serial


def test_the_workers_loaded_the_shipped_library_in_private_folders(cluster, serial):
    from dask.distributed import Client

    with Client(cluster) as client:
        loaded = client.run(lambda: sorted(sweep._LOADED))
        caches = client.run(lambda: os.environ["CTGEN_CACHE"])
    assert len(loaded) == 2 and all(len(v) == 1 for v in loaded.values())
    assert all(not Path(c).exists() for c in caches.values())  # nothing was built on a worker


def test_local_cluster_of_one_worker_gives_the_serial_result(serial):
    assert _analyse(distributed.Cluster(workers=1)) == serial


def test_unreachable_scheduler_is_a_usage_error(monkeypatch):
    from ctgen.common.errors import UsageError

    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 2)
    image = sweep.LibraryImage("x", "0", b"", 1, 0)
    with pytest.raises(UsageError, match="cannot connect"):
        distributed.Runner(image, distributed.Cluster(scheduler=f"tcp://127.0.0.1:{_free_port()}"))
