"""Run, build: compile generated C and the runtime, and call generated functions via ctypes.

Builds are cached by the SHA-256 of their inputs (sources, flags, compiler) under
:func:`ctgen.run.cache.cache_dir`, so repeated validation, simulation and benchmark runs
do not recompile.
"""

from __future__ import annotations

import ctypes
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np

from ctgen.common.errors import BuildError
from ctgen.run.cache import cache_dir, content_digest

#: Flags every build of generated code must pass (DESIGN.md): any warning is an error.
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")
#: Optimisation for validation libraries; -O2 keeps IEEE semantics (no -ffast-math).
LIBRARY_FLAGS = ("-O2", "-fPIC", "-shared")

casadi_int = ctypes.c_longlong
casadi_real = ctypes.c_double


def runtime_dir() -> Path:
    """The hand-written C runtime: ``runtime_c/`` beside ``gen/`` in a source tree (an
    editable install), or the copy a wheel installs as the package data ``ctgen/runtime_c``."""
    package = Path(__file__).resolve().parents[1]
    for candidate in (package.parent / "runtime_c", package / "runtime_c"):
        if (candidate / "Makefile").exists():
            return candidate
    return Path(str(resources.files("ctgen.runtime_c")))


def compiler() -> str:
    return os.environ.get("CC", "cc")


def run_tool(command: list[str], cwd: Path | None = None) -> str:
    """Run a build tool; raise BuildError with its output when it fails."""
    try:
        done = subprocess.run(command, cwd=cwd, capture_output=True, text=True)
    except FileNotFoundError:
        raise BuildError(f"{command[0]}: not found (install a C compiler and make)") from None
    if done.returncode != 0:
        raise BuildError(f"{' '.join(command)} failed:\n{done.stdout}{done.stderr}")
    return done.stdout


def compile_library(generated_dir: Path, robot: str, flags: tuple = ()) -> Path:
    """Compile ``<generated_dir>/<robot>.c`` into a cached shared library; return its path."""
    source = Path(generated_dir) / f"{robot}.c"
    # the .c includes its header: both are inputs of the build
    return compile_shared(source, robot, (source.with_suffix(".h"),), flags)


def compile_shared(source: Path, name: str, includes: tuple = (), flags: tuple = (), strict: bool = True) -> Path:
    """Compile one C file (which includes ``includes``) into the cached ``lib<name>.so``,
    keyed by the files' contents, the compiler and the flags.

    ``strict`` adds ctgen's warning flags (STRICT_FLAGS: emitted C is warning-free); CasADi's
    raw code of a mapped function (unused arguments) is compiled without them.
    """
    all_flags = [*(STRICT_FLAGS if strict else ()), *LIBRARY_FLAGS, *flags]
    key = content_digest([Path(source), *includes], [compiler(), *all_flags])
    target = cache_dir() / "lib" / key / f"lib{name}.so"
    if not target.exists():
        target.parent.mkdir(parents=True, exist_ok=True)
        partial = target.with_suffix(".so.partial")
        run_tool([compiler(), *all_flags, str(source), "-o", str(partial), "-lm"])
        partial.replace(target)
    return target


def build_runtime_program(
    generated_dir: Path, robot: str, program: str = "ctgen_sim", variables: dict | None = None
) -> Path:
    """Build a runtime program (``ctgen_sim`` or ``ctgen_bench``) for one robot with make.

    Parameters
    ----------
    generated_dir : Path
        Folder with ``<robot>.c`` and ``<robot>.h``.
    robot : str
    program : str
        Make target in ``runtime_c/Makefile``, built into the cache.
    variables : dict of str to str, optional
        Extra make variables, e.g. ``{"CFLAGS": "...", "BENCH_BOOK": "yes"}``.
    """
    generated_dir = Path(generated_dir).resolve()
    variables = dict(variables or {})
    runtime = runtime_dir()
    sources = sorted(runtime.glob("*.c")) + sorted(runtime.glob("*.h")) + [runtime / "Makefile"]
    sources += [generated_dir / f"{robot}.c", generated_dir / f"{robot}.h"]
    extra = [compiler(), program, *(f"{k}={v}" for k, v in sorted(variables.items()))]
    build = cache_dir() / "runtime" / content_digest(sources, extra)
    target = build / program
    if not target.exists():
        build.mkdir(parents=True, exist_ok=True)
        command = ["make", "--no-print-directory", "-C", str(runtime), f"ROBOT={robot}",
                   f"GEN_DIR={generated_dir}", f"BUILD_DIR={build}", f"CC={compiler()}",
                   *(f"{k}={v}" for k, v in sorted(variables.items())), str(target)]
        run_tool(command)
    return target


@dataclass(frozen=True)
class Shape:
    rows: int
    cols: int

    @property
    def size(self) -> int:
        return self.rows * self.cols


class CompiledFunction:
    """One generated function, callable with numpy arrays.

    Parameters
    ----------
    library : ctypes.CDLL
    name : str
        Full C name, ``<robot>_<quantity>``.

    Notes
    -----
    Ports are read from the generated code itself (``_n_in``, ``_sparsity_in``,
    ``_work``), so the harness relies on nothing but the CasADi C API. Every port must be
    dense, as DESIGN.md promises.
    """

    def __init__(self, library: ctypes.CDLL, name: str):
        self.name = name
        self._eval = getattr(library, name)
        self._eval.restype = ctypes.c_int
        self._eval.argtypes = [ctypes.POINTER(ctypes.POINTER(casadi_real)),
                               ctypes.POINTER(ctypes.POINTER(casadi_real)),
                               ctypes.POINTER(casadi_int), ctypes.POINTER(casadi_real), ctypes.c_int]
        for suffix, restype in (("n_in", casadi_int), ("n_out", casadi_int)):
            getattr(library, f"{name}_{suffix}").restype = restype
        for suffix in ("sparsity_in", "sparsity_out"):
            fn = getattr(library, f"{name}_{suffix}")
            fn.restype = ctypes.POINTER(casadi_int)
            fn.argtypes = [casadi_int]
        names = getattr(library, f"{name}_name_in"), getattr(library, f"{name}_name_out")
        for fn in names:
            fn.restype = ctypes.c_char_p
            fn.argtypes = [casadi_int]
        n_in = getattr(library, f"{name}_n_in")()
        n_out = getattr(library, f"{name}_n_out")()
        self.input_names = [names[0](i).decode() for i in range(n_in)]
        self.output_names = [names[1](i).decode() for i in range(n_out)]
        self.inputs = [self._shape(library, "sparsity_in", i) for i in range(n_in)]
        self.outputs = [self._shape(library, "sparsity_out", i) for i in range(n_out)]
        sizes = [casadi_int() for _ in range(4)]
        getattr(library, f"{name}_work")(*[ctypes.byref(s) for s in sizes])
        self.sz_arg, self.sz_res, self.sz_iw, self.sz_w = (s.value for s in sizes)

    def _shape(self, library, which: str, index: int) -> Shape:
        pattern = getattr(library, f"{self.name}_{which}")(index)
        rows, cols = pattern[0], pattern[1]
        # CasADi's compact format: [rows, cols, 1] for dense, else [rows, cols, colind..., row...]
        # with colind[0] = 0, so the third entry tells the two apart.
        dense = pattern[2] == 1 or pattern[2 + cols] == rows * cols
        if not dense:
            raise BuildError(f"{self.name}: port {index} is sparse; DESIGN.md requires dense ports")
        return Shape(rows, cols)

    def __call__(self, *inputs) -> list[np.ndarray]:
        """Evaluate; inputs are array-likes of the port sizes; outputs are column-major reshaped."""
        if len(inputs) != len(self.inputs):
            raise TypeError(f"{self.name} takes {len(self.inputs)} inputs, got {len(inputs)}")
        keep = []
        arg = (ctypes.POINTER(casadi_real) * max(self.sz_arg, 1))()
        for i, (value, shape) in enumerate(zip(inputs, self.inputs)):
            data = np.ascontiguousarray(np.asarray(value, dtype=float).reshape(-1, order="F"))
            if data.size != shape.size:
                raise ValueError(f"{self.name} input {self.input_names[i]}: expected {shape.size} values")
            keep.append(data)
            arg[i] = data.ctypes.data_as(ctypes.POINTER(casadi_real))
        res = (ctypes.POINTER(casadi_real) * max(self.sz_res, 1))()
        outputs = [np.zeros(shape.size) for shape in self.outputs]
        for i, out in enumerate(outputs):
            res[i] = out.ctypes.data_as(ctypes.POINTER(casadi_real))
        iw = (casadi_int * max(self.sz_iw, 1))()
        w = (casadi_real * max(self.sz_w, 1))()
        if self._eval(arg, res, iw, w, 0) != 0:
            raise RuntimeError(f"{self.name} returned an error")
        return [out.reshape(shape.rows, shape.cols, order="F") if shape.cols > 1 else out
                for out, shape in zip(outputs, self.outputs)]


    def bound(self) -> BoundCall:
        """This function with buffers of its own, for a loop that calls it many times."""
        return BoundCall(self)


class BoundCall:
    """A :class:`CompiledFunction` bound once to fixed buffers: write the inputs into
    ``inputs[i]`` (flat float arrays, column-major), call, read ``outputs[i]``. Nothing is
    allocated or converted per call, so a closed loop in Python (ctgen.run.mujoco_plant)
    calls the generated C at close to its own cost.
    """

    def __init__(self, function: CompiledFunction):
        self.function = function
        self.inputs = [np.zeros(shape.size) for shape in function.inputs]
        self.outputs = [np.zeros(shape.size) for shape in function.outputs]
        pointer = ctypes.POINTER(casadi_real)
        self._arg = (pointer * max(function.sz_arg, 1))(*(a.ctypes.data_as(pointer) for a in self.inputs))
        self._res = (pointer * max(function.sz_res, 1))(*(a.ctypes.data_as(pointer) for a in self.outputs))
        self._iw = (casadi_int * max(function.sz_iw, 1))()
        self._w = (casadi_real * max(function.sz_w, 1))()

    def __call__(self) -> None:
        if self.function._eval(self._arg, self._res, self._iw, self._w, 0) != 0:
            raise RuntimeError(f"{self.function.name} returned an error")


class GeneratedLibrary:
    """The compiled functions of one robot, by quantity.

    ``lib["M"]`` is the :class:`CompiledFunction` (a list of outputs per call);
    ``lib.M(q)`` calls it and returns the one output as an array, or a tuple of arrays
    for a function with several outputs (``tau, dz = lib.ct_pid(...)``).

    Parameters
    ----------
    path : Path
        The shared library.
    robot : str
    quantities : iterable of str
        Quantities to bind, e.g. ``("M", "N", "fd")``.
    """

    def __init__(self, path: Path, robot: str, quantities):
        self.path = Path(path)
        self.robot = robot
        self._library = ctypes.CDLL(str(self.path))
        self.functions = {q: CompiledFunction(self._library, f"{robot}_{q}") for q in quantities}

    def __getitem__(self, quantity: str) -> CompiledFunction:
        return self.functions[quantity]

    def __getattr__(self, quantity: str):
        functions = self.__dict__.get("functions", {})
        if quantity not in functions:
            raise AttributeError(f"{self.__dict__.get('robot', 'library')} has no generated function {quantity!r} "
                                 f"(bound: {', '.join(functions)})")
        function = functions[quantity]

        def call(*inputs):
            outputs = function(*inputs)
            return outputs[0] if len(outputs) == 1 else tuple(outputs)

        call.__doc__ = f"{function.name}({', '.join(function.input_names)}) -> {', '.join(function.output_names)}"
        return call

    def __dir__(self):
        return [*super().__dir__(), *self.functions]


def load_library(generated_dir: Path, robot: str, quantities) -> GeneratedLibrary:
    """Compile (cached) and load the generated functions of ``robot``."""
    return GeneratedLibrary(compile_library(generated_dir, robot), robot, quantities)


def clean_cache() -> None:
    shutil.rmtree(cache_dir(), ignore_errors=True)


#: Columns (states) per call of a mapped function compiled by :func:`compile_function`.
MAP_CHUNK = 1000


def compile_function(function, chunk: int = MAP_CHUNK) -> tuple[CompiledFunction, int]:
    """A CasADi Function of column inputs evaluated over ``chunk`` states per call, as C
    (CasADi's serial map is a loop in the generated code), compiled into the cache.

    For numerical work over many states (``ctgen identify``): CasADi's own evaluator takes
    about 165 us per Panda base regressor, the compiled loop a few.

    Returns
    -------
    CompiledFunction
        Inputs and outputs side by side, ``chunk`` blocks each.
    chunk : int
    """
    mapped = function.map(f"{function.name()}_map", "serial", chunk, [], [])
    with tempfile.TemporaryDirectory() as name:
        tmp = Path(name)
        generator = ca.CodeGenerator(f"{mapped.name()}.c", {"with_header": False})
        generator.add(mapped)
        generator.generate(str(tmp) + "/")
        source = tmp / f"{mapped.name()}.c"
        target = compile_shared(source, mapped.name(), strict=False)
    return CompiledFunction(ctypes.CDLL(str(target)), mapped.name()), chunk

