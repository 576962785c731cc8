"""Robustness, sweep: the compiled batch linearisation of an analysis, loaded in any process.

The C of :func:`ctgen.codegen.linearise.batch_source` (A1 and A2 of the closed loop at any
number of points per call, plant parameters per point, the controller's shared) is
generated into the build cache once per spec and its uncertain parameters, compiled once
(:func:`ctgen.build.host.compile_shared`), and called from numpy through ctypes, which
releases the GIL, so threads evaluate batches on every core. A :class:`LibraryImage` carries
the compiled library's bytes, so that a process on another machine (a Dask worker) loads
the same binary from a private temporary folder, with no shared file system.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi
import numpy as np

from ctgen.build import host
from ctgen.build.cache import cache_dir, generator_digest
from ctgen.codegen import linearise
from ctgen.codegen.pipeline import GenerationOptions, symbolic_model
from ctgen.common.files import write_text
from ctgen.common.version import __version__
from ctgen.spec.types import RobotSpec

#: Compile the analysis library at -O3: it is never part of generated/ and only ever
#: called from the host; -O3 still keeps IEEE semantics (no -ffast-math).
OPTIMISATION = ("-O3",)


@dataclass(frozen=True)
class LibraryImage:
    """A compiled batch library as data (picklable, a few hundred kB).

    Attributes
    ----------
    function : str
        C name of the batch function, ``<robot>_robust_batch``.
    digest : str
        SHA-256 of ``data``, naming the private copy a process loads.
    data : bytes
        The shared library.
    n, n_p : int
        Joints and parameters (length of p).
    """

    function: str
    digest: str
    data: bytes
    n: int
    n_p: int


def _key(spec: RobotSpec) -> str:
    h = hashlib.sha256()
    items = (spec.digest, spec.name, json.dumps(spec.parameters), json.dumps(list(spec.load_options)),
             __version__, casadi.__version__, generator_digest(), host.compiler())
    for item in items:
        h.update(len(item).to_bytes(8, "little") + item.encode())
    return h.hexdigest()[:20]


def analysis_library(spec: RobotSpec) -> LibraryImage:
    """Generate (once) and compile (once) the batch linearisation of ``spec`` with its
    parameters symbolic; return the library's image.

    The cache key is the spec (its digest and its parameters, which name every uncertain
    quantity ctgen.spec.uncertain adds) and the generator; a cached source skips the
    derivation, a cached library the compiler.
    """
    folder = cache_dir() / "analysis" / _key(spec)
    name = f"{spec.name}_robust_batch"
    source = folder / f"{name}.c"
    sizes = folder / "sizes.json"
    if not (source.exists() and sizes.exists()):
        model = symbolic_model(spec, GenerationOptions(symbolic_parameters=True))
        write_text(source, linearise.batch_source(model))
        write_text(sizes, json.dumps({"n": model.nq, "n_p": int(model.p.shape[0])}) + "\n")
    path = host.compile_shared(source, name, flags=OPTIMISATION)
    dims = json.loads(sizes.read_text())
    data = path.read_bytes()
    return LibraryImage(name, hashlib.sha256(data).hexdigest(), data, dims["n"], dims["n_p"])


class BatchEvaluator:
    """A1 and A2 at any number of points, by the compiled batch loop (one C call).

    Parameters
    ----------
    library : ctypes.CDLL
    image : LibraryImage
        Its sizes (the bytes are not used here).
    """

    def __init__(self, library: ctypes.CDLL, image: LibraryImage):
        self._call = getattr(library, image.function)
        self._call.restype = ctypes.c_int
        self._call.argtypes = [ctypes.c_longlong] + [ctypes.c_void_p] * (len(linearise.BATCH_ARGUMENTS) + 2)
        self.n, self.n_p = image.n, image.n_p
        self._library = library  # keeps the library loaded as long as the evaluator lives

    def __call__(self, q, dq, ddq, p, kp, kv, pc) -> tuple[np.ndarray, np.ndarray]:
        """A1, A2 of shape (N, n, n).

        Parameters
        ----------
        q, dq, ddq : array_like, shape (N, n)
            Operating points on the reference (rad, rad/s, rad/s^2).
        p : array_like, shape (N, n_p)
            The plant's parameters at each point.
        kp, kv : array_like, shape (n,)
        pc : array_like, shape (n_p,)
            The controller's parameters.
        """
        n = self.n
        q, dq, ddq, p = (np.ascontiguousarray(np.atleast_2d(x), dtype=float) for x in (q, dq, ddq, p))
        total = len(q)
        if q.shape != (total, n) or dq.shape != q.shape or ddq.shape != q.shape or p.shape != (total, self.n_p):
            raise ValueError(f"expected (N, {n}) points and (N, {self.n_p}) parameters")
        kp, kv, pc = (np.ascontiguousarray(x, dtype=float) for x in (kp, kv, pc))
        A1, A2 = np.empty((total, n, n)), np.empty((total, n, n))
        if self._call(total, *(x.ctypes.data for x in (q, dq, ddq, kp, kv, pc, p, A1, A2))) != 0:
            raise RuntimeError(f"{self._call.__name__} returned an error")
        # each point's matrices are column-major
        return A1.transpose(0, 2, 1), A2.transpose(0, 2, 1)


# One loaded copy per process and library: a Dask worker keeps it across tasks.
_LOADED: dict = {}


def load(image: LibraryImage) -> BatchEvaluator:
    """The evaluator of ``image`` in this process: its bytes written once into a private
    temporary folder and loaded from there (no path of the machine that built it)."""
    evaluator = _LOADED.get(image.digest)
    if evaluator is None:
        evaluator = BatchEvaluator(private_library(image.data, image.function, "ctgen-sweep-"), image)
        _LOADED[image.digest] = evaluator
    return evaluator


def private_library(data: bytes, function: str, prefix: str) -> ctypes.CDLL:
    """A shared library's bytes loaded in this process: written into a private temporary
    folder (``prefix``), loaded from there and deleted (a loaded library needs no file:
    nothing is left behind, and no path of the machine that built it is used)."""
    folder = Path(tempfile.mkdtemp(prefix=prefix))
    path = folder / f"lib{function}.so"
    try:
        path.write_bytes(data)
        os.chmod(path, 0o700)
        return ctypes.CDLL(str(path))
    finally:
        path.unlink(missing_ok=True)
        folder.rmdir()
