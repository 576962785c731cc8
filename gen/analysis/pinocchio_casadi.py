"""Analysis, bench: Pinocchio's own code-generation route (Pinocchio templated on casadi::SX,
emitted as C by CasADi) beside ctgen's C, for ``ctgen bench --pinocchio-casadi``.

The route, for the same model ctgen derives:

1. Python's Pinocchio builds the model (``pinocchio_reference.reference_for``: the URDF
   read by Pinocchio's own parser with the joints ctgen does not move locked at their
   values, or a TOML chain assembled from the spec) and writes it as numbers
   (``write_model_text``, the text ``runtime_c/pinocchio_bench`` reads too).
2. ``runtime_c/pinocchio_casadi`` (C++, built once per pin/casadi version and source into
   the build cache: minutes and several GB of memory) runs rnea, crba, aba,
   nonLinearEffects and an rnea-based computed-torque law on casadi::SX symbols and saves
   the CasADi functions (``casadi::Function::save``).
3. Python's CasADi (the same version) loads them and emits their C with ctgen's own
   CodeGenerator settings and clean-ups (``ctgen.codegen.emit``), compiled with the flags
   of ctgen's benchmark (``bench.BENCH_CFLAGS``) together with ``runtime_c/
   pinocchio_casadi_bench.c``, the timing loop of ``bench_main.c`` for these functions.
4. Both are timed at ``ctgen_bench``'s state, side by side in one run, after checking that
   the compiled C of both agree there to :data:`AGREEMENT_TOLERANCE`.

The model reaches the C++ program as data (a file of numbers and Pinocchio joint type
names), never as code; the generated function names are fixed.
"""

from __future__ import annotations

import importlib.metadata
import subprocess
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import casadi
import numpy as np
import sympy as sp

from ctgen.codegen import emit
from ctgen.common.errors import BuildError
from ctgen.common.files import write_text
from ctgen.common.verification import EXACT_TOLERANCE, relative_error
from ctgen.run import build
from ctgen.run.cache import cache_dir, content_digest
from ctgen.spec.types import RobotSpec

#: The functions compared, in the table's order: ctgen quantity -> Pinocchio's algorithm.
COMPARED = {"ct_pd": "rnea(q, dq, ddqr + kv (dqr - dq) + kp (qr - q))", "id": "rnea",
            "M": "crba (upper triangle mirrored)", "fd": "aba", "N": "nonLinearEffects"}
#: Both sides are exact formulations of one model in double precision: they differ by
#: rounding only (EXACT_TOLERANCE's reasoning), relative to the output's size.
AGREEMENT_TOLERANCE = EXACT_TOLERANCE
#: The C names of Pinocchio's functions: fixed, never taken from the input.
PREFIX = "pinocchio_casadi"
#: Rounds of timing, ctgen's program and Pinocchio's alternately, best of each kept: on a
#: shared machine a burst of load then slows both sides, not one.
PAIRED_ROUNDS = 3


def casadi_dir() -> Path:
    """The casadi wheel's package folder: its C++ ``include/`` and ``libcasadi.so``."""
    return Path(casadi.__file__).resolve().parent


def cmake_program(source: Path, name: str, files: list[Path], definitions: dict) -> Path:
    """Configure and build the CMake project ``source`` into the build cache, once per
    content of ``files``, the ``definitions`` (``-D``) and the pin wheel's version."""
    version = importlib.metadata.version("pin")
    key = content_digest(files, [version, casadi.__version__, *(f"{k}={v}" for k, v in sorted(definitions.items()))])
    folder = cache_dir() / name / key
    program = folder / name
    if not program.exists():
        build.run_tool(["cmake", "-S", str(source), "-B", str(folder), "-DCMAKE_BUILD_TYPE=Release",
                        *(f"-D{k}={v}" for k, v in sorted(definitions.items()))])
        build.run_tool(["cmake", "--build", str(folder)])
    if not program.exists():
        raise BuildError(f"{program}: not built")
    return program


def build_generator(prefix: Path) -> Path:
    """``runtime_c/pinocchio_casadi`` built once per pin/casadi version and source (the
    first build takes minutes and several GB of memory)."""
    return cmake_program(build.runtime_dir() / "pinocchio_casadi", "pinocchio_casadi", generator_sources(),
                         {"CMAKE_PREFIX_PATH": str(prefix), "CASADI_DIR": str(casadi_dir())})


def generator_sources() -> list[Path]:
    """What the generator program is built from (its cache key): the C++ source, its
    CMake project and the model reader it shares with ``pinocchio_bench``."""
    runtime = build.runtime_dir()
    return [runtime / "pinocchio_casadi" / "pinocchio_casadi.cpp", runtime / "pinocchio_casadi" / "CMakeLists.txt",
            runtime / "pinocchio_bench" / "model_text.hpp"]


def chain_locks(spec: RobotSpec) -> dict:
    """The joints a URDF spec holds still, with their values (the rest off the chain at 0)."""
    return dict(spec.selection.locks) if spec.selection is not None else {}


def has_friction(spec: RobotSpec) -> bool:
    """True if any joint has viscous or Coulomb friction (which Pinocchio's algorithms ignore)."""
    return any(float(sp.sympify(value).subs(spec.parameter_values)) != 0.0
               for j in spec.joints for value in (j.viscous, j.coulomb))


def compared_spec(spec: RobotSpec) -> RobotSpec:
    """The spec ctgen's side of the comparison is generated from: ``spec`` itself, or,
    if it has friction, the same arm without it, since Pinocchio's rnea and aba have none."""
    from ctgen.analysis.pinocchio_reference import without_friction

    return without_friction(spec) if has_friction(spec) else spec


def export_model(spec: RobotSpec, state: dict, path: Path) -> None:
    """Write Pinocchio's model of ``spec`` (``reference_for``: the URDF through Pinocchio's
    parser, locked joints held at their values, the payload appended; or the TOML chain
    assembled from the spec) and the bench state as the generator's model text."""
    from ctgen.analysis import pinocchio_reference  # needs the pin wheel

    reference = pinocchio_reference.reference_for(spec, chain_locks(spec))
    pinocchio_reference.write_model_text(reference.model, path, state["q"], state["dq"], state["qdd"],
                                         spec.tip_frame)


def pinocchio_functions(spec: RobotSpec, state: dict, prefix: Path) -> dict:
    """Pinocchio<casadi::SX>'s functions for ``spec``, ``{quantity: casadi.Function}``,
    named ``pinocchio_casadi_<quantity>`` and taking ctgen's inputs in ctgen's order."""
    program = build_generator(prefix)
    with tempfile.TemporaryDirectory() as tmp:
        model = Path(tmp) / "model.txt"
        export_model(spec, state, model)
        done = subprocess.run([str(program), str(model), tmp], capture_output=True, text=True)
        if done.returncode != 0:
            raise BuildError(f"pinocchio_casadi exited {done.returncode}: {done.stderr.strip()}")
        return {quantity: casadi.Function.load(str(Path(tmp) / f"{quantity}.casadi")) for quantity in COMPARED}


def emit_sources(functions: dict) -> dict:
    """``{file name: text}`` of Pinocchio's functions in C, by CasADi's CodeGenerator with
    ctgen's settings and the clean-ups ctgen applies to its own C (``ctgen.codegen.emit``),
    so both sides reach the compiler in the same form."""
    with tempfile.TemporaryDirectory() as tmp:
        generator = casadi.CodeGenerator(f"{PREFIX}.c", {"with_header": True})
        for quantity in COMPARED:
            generator.add(functions[quantity])
        generator.generate(tmp + "/")
        c_text, h_text = ((Path(tmp) / f"{PREFIX}.{ext}").read_text() for ext in ("c", "h"))
    c_text = emit.precision_generic(emit.tighten_linkage(emit.silence_unused_arguments(c_text), PREFIX), PREFIX)
    return {f"{PREFIX}.c": c_text, f"{PREFIX}.h": h_text}


def build_timer(sources: dict, nq: int, cflags: str) -> Path:
    """``pinocchio_casadi_bench`` for these sources, compiled with ``cflags`` (ctgen's
    benchmark flags) into the build cache."""
    runtime = build.runtime_dir()
    driver = runtime / "pinocchio_casadi" / "pinocchio_casadi_bench.c"
    folder = cache_dir() / "pinocchio_casadi_bench" / content_digest(
        [driver, runtime / "bench_timing.h"], [*sources.values(), build.compiler(), cflags, str(nq)])
    program = folder / "pinocchio_casadi_bench"
    if not program.exists():
        folder.mkdir(parents=True, exist_ok=True)
        for name, text in sources.items():
            write_text(folder / name, text)
        build.run_tool([build.compiler(), *cflags.split(), f"-DNQ={nq}", f"-I{runtime}", f"-I{folder}",
                        str(driver), str(folder / f"{PREFIX}.c"), "-o", str(program), "-lm"])
    return program


def parse_timings(stdout: str) -> tuple[dict, dict]:
    """``({name: ns}, {name: first output})`` from the lines ``NAME,ns,calls`` and
    ``value,NAME,v1 v2 ...`` that ctgen_bench and pinocchio_casadi_bench print."""
    ns, values = {}, {}
    for line in stdout.strip().splitlines():
        kind, name, value = line.split(",")
        if kind == "value":
            values[name] = np.array([float(v) for v in value.split()])
        elif kind != "state":
            ns[kind] = float(name)
    return ns, values


def state_lines(state: dict) -> str:
    """The bench state in ctgen_bench's own ``state,NAME,...`` lines (Pinocchio's timer reads them)."""
    return "".join(f"state,{name},{' '.join(repr(float(v)) for v in values)}\n" for name, values in state.items())
