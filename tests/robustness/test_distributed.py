"""Sweeps on Dask: a real scheduler and two workers started as processes, results identical
to the serial run; the library reaches the workers as bytes, not through the file system."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import assert_input_error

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


def _stop(processes: list) -> None:
    """Terminate the cluster's processes, workers first; kill what does not end."""
    for process in reversed(processes):
        process.terminate()
    for process in processes:
        try:
            process.wait(timeout=20)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _dask_cluster(tmp_path_factory, scheduler_env: dict | None = None):
    """``dask scheduler`` and two ``dask worker`` processes (each with its nanny), each worker
    with an empty build cache of its own and another working folder, so nothing of this
    process's files is there; yields the scheduler's address."""
    dask = str(Path(sys.executable).with_name("dask"))
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    processes = [subprocess.Popen([dask, "scheduler", "--host", "127.0.0.1", "--port", str(port),
                                   "--no-dashboard"], env={**os.environ, **(scheduler_env or {})},
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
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
        _stop(processes)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    yield from _dask_cluster(tmp_path_factory)


@pytest.fixture(scope="module")
def fragile_cluster(tmp_path_factory):
    """A cluster of its own for killing workers, whose scheduler gives up on a task the
    first time its worker dies (Dask's default is to retry it on another, three times)."""
    yield from _dask_cluster(tmp_path_factory, {"DASK_DISTRIBUTED__SCHEDULER__ALLOWED_FAILURES": "0"})


def _dies_once():
    """A sweep task whose worker process dies (SIGKILL, as an OOM killer or a lost machine
    would end it) the first time it meets chunk 3; otherwise twice the chunk's number. Made
    here, a local function, so that Dask sends it by value (cloudpickle): the workers
    cannot import this test module."""
    def task(evaluator, chunk):
        marker, k = chunk
        if k == 3 and not os.path.exists(marker):
            open(marker, "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
        return 2 * k
    return task


def _always_dies():
    def task(evaluator, chunk):
        os.kill(os.getpid(), signal.SIGKILL)
    return task


def _runner(address: str):
    image = sweep.analysis_library(spec.load("planar2"))
    return distributed.Runner(image, distributed.Cluster(scheduler=address))


def test_a_worker_killed_mid_sweep_has_its_chunks_run_again(fragile_cluster, tmp_path):
    """Chunk 3's worker dies holding its data (scattered there): before, the sweep ended in
    a FutureCancelledError traceback; now the lost chunks are submitted again."""
    marker = tmp_path / "died"
    with _runner(fragile_cluster) as runner:
        out = runner.map(_dies_once(), [(str(marker), k) for k in range(8)], "test")
    assert marker.exists() and out == [2 * k for k in range(8)]


def test_workers_lost_again_and_again_end_the_sweep_with_one_line(fragile_cluster, monkeypatch):
    from ctgen.common.errors import ClusterError

    monkeypatch.setattr(distributed, "RESUBMISSIONS", 1)  # each round waits for the nannies' restarts
    with _runner(fragile_cluster) as runner, pytest.raises(ClusterError, match="the Dask cluster lost the workers"):
        runner.map(_always_dies(), [None] * 2, "test")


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


@pytest.fixture(scope="module")
def tls_files(tmp_path_factory):
    """One self-signed certificate and key (distributed's Security.temporary, by the
    cryptography package) as PEM files: CA, scheduler, worker and client certificate alike."""
    from distributed import Security

    temporary = Security.temporary()
    folder = tmp_path_factory.mktemp("tls")
    (folder / "cert.pem").write_text(temporary.tls_ca_file)
    (folder / "key.pem").write_text(temporary.tls_client_key)
    return distributed.TLS(str(folder / "cert.pem"), str(folder / "cert.pem"), str(folder / "key.pem"))


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory, tls_files):
    """``dask scheduler --protocol tls`` and one ``dask worker``, both requiring the
    certificate: the recipe of docs/robustness.md."""
    dask = str(Path(sys.executable).with_name("dask"))
    port = _free_port()
    address = f"tls://127.0.0.1:{port}"
    files = ["--tls-ca-file", tls_files.ca_file, "--tls-cert", tls_files.cert, "--tls-key", tls_files.key]
    processes = [subprocess.Popen([dask, "scheduler", "--protocol", "tls", "--host", "127.0.0.1", "--port", str(port),
                                   "--no-dashboard", *files], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    folder = tmp_path_factory.mktemp("tls-worker")
    env = {**os.environ, "CTGEN_CACHE": str(folder / "cache")}
    processes.append(subprocess.Popen([dask, "worker", address, "--nthreads", "1", "--no-dashboard",
                                       "--local-directory", str(folder), *files], cwd=folder, env=env,
                                      stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
    from dask.distributed import Client

    try:
        with Client(address, timeout=STARTUP, security=tls_files.security()) as client:
            client.wait_for_workers(1, timeout=STARTUP)
        yield address, port
    finally:
        _stop(processes)


def test_a_tls_cluster_gives_the_serial_result(tls_cluster, tls_files, serial):
    address, _ = tls_cluster
    assert _analyse(distributed.Cluster(scheduler=address, tls=tls_files)) == serial


def test_a_tls_cluster_refuses_a_client_without_the_certificate(tls_cluster, monkeypatch):
    """What makes the recipe safe: a client that does not speak TLS with a certificate the
    cluster's CA signed is not let in (it cannot run code on the workers)."""
    from ctgen.common.errors import UsageError

    monkeypatch.setattr(distributed, "CONNECT_TIMEOUT", 3)
    _, port = tls_cluster
    image = sweep.LibraryImage("x", "0", b"", 1, 0)
    with pytest.raises(UsageError, match="cannot connect"):
        distributed.Runner(image, distributed.Cluster(scheduler=f"tcp://127.0.0.1:{port}"))


@pytest.mark.parametrize("address, message", [
    ("notaurl", "is not tcp://HOST:PORT or tls://HOST:PORT"),
    ("http://127.0.0.1:8786", "is not tcp://HOST:PORT"),
    ("inproc://x", "is not tcp://HOST:PORT"),
    ("ucx://127.0.0.1:8786", "is not tcp://HOST:PORT"),
    ("tcp://127.0.0.1:8786\n", "is not tcp://HOST:PORT"),
    ("", "is not tcp://HOST:PORT"),
    ("tcp://127.0.0.1:0", "the port must be in 1..65535"),
    ("tcp://127.0.0.1:70000", "the port must be in 1..65535"),
    ("tls://127.0.0.1:8786", "needs --tls-ca-file, --tls-cert and --tls-key"),
])
def test_a_scheduler_address_that_is_not_one_is_one_line(address, message, tmp_path, capsys):
    """These were tracebacks (ValueError, TypeError) or, for "", a silent run on threads (issue 23)."""
    out = tmp_path / "out.json"
    assert_input_error(["robustness", "puma560", "--uncertain", "payload.mass=0:2", "--scheduler", address,
                        "--json", str(out)], capsys, message, out)


def test_tls_files_go_together(tmp_path, capsys, tls_files):
    out = tmp_path / "out.json"
    assert_input_error(["robustness", "puma560", "--uncertain", "payload.mass=0:2", "--tls-cert", tls_files.cert,
                        "--json", str(out)], capsys, "go together", out)
    assert_input_error(["robustness", "puma560", "--uncertain", "payload.mass=0:2", "--scheduler",
                        "tcp://127.0.0.1:8786", "--tls-ca-file", tls_files.ca_file, "--tls-cert", tls_files.cert,
                        "--tls-key", tls_files.key, "--json", str(out)], capsys, "need a tls:// address", out)
