"""Bench, Pinocchio-CasADi: Pinocchio's own code-generation route (Pinocchio templated on casadi::SX,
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
3. Python's CasADi (the same version) loads them, adds the route's derivatives
   (:func:`route_derivatives`: CasADi's jacobians of Pinocchio's SX rnea and aba, what a
   user of ``pinocchio::casadi`` gets for computeRNEADerivatives and computeABADerivatives)
   and emits their C with ctgen's own
   CodeGenerator settings and clean-ups (``ctgen.codegen.emit``), compiled with the flags
   of ctgen's benchmark (``timing.BENCH_CFLAGS``) together with ``runtime_c/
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

from ctgen.build import host
from ctgen.build.cache import cache_dir, content_digest
from ctgen.codegen import emit
from ctgen.common.errors import BuildError, SpecError
from ctgen.common.files import write_text
from ctgen.common.verification import EXACT_TOLERANCE, relative_error
from ctgen.spec.types import RobotSpec

#: The functions compared, in the table's order: ctgen quantity -> Pinocchio's algorithm.
COMPARED = {"ct_pd": "rnea(q, dq, ddqr + kv (dqr - dq) + kp (qr - q))", "id": "rnea",
            "M": "crba (upper triangle mirrored)", "fd": "aba", "N": "nonLinearEffects"}
#: The route's derivatives, beside ctgen's of the same name (ctgen.codegen.dynamics_derivatives):
#: ctgen quantity -> (the Pinocchio function differentiated, what the table says of it).
#: Each is CasADi's jacobian of that function's SX graph w.r.t. all three inputs, so the
#: third block is M = dtau/da (resp. M^-1 = dddq/dtau) as Pinocchio's own derivatives return it.
DERIVATIVES = {"id_derivatives": ("id", "jacobian of rnea (dtau_dq, dtau_dv, M = dtau_da)"),
               "fd_derivatives": ("fd", "jacobian of aba (ddq_dq, ddq_dv, Minv = dddq_dtau)")}
#: Pinocchio's names of the three outputs (its Data fields), by derivative.
DERIVATIVE_OUTPUTS = {"id_derivatives": ("dtau_dq", "dtau_dv", "M"), "fd_derivatives": ("ddq_dq", "ddq_dv", "Minv")}
#: Everything timed side by side, in the timing program's order.
TIMED = (*COMPARED, *DERIVATIVES)
#: Both sides are exact formulations of one model in double precision: they differ by
#: rounding only (EXACT_TOLERANCE's reasoning), relative to the output's size.
AGREEMENT_TOLERANCE = EXACT_TOLERANCE
#: The C names of Pinocchio's functions: fixed, never taken from the input.
PREFIX = "pinocchio_casadi"
#: Runs of the timing program, best of each side kept. The program itself alternates the
#: two sides of every pair repetition by repetition, so a burst of load slows both; the
#: runs guard against a whole run falling in one.
PAIRED_ROUNDS = 3


def casadi_dir() -> Path:
    """The casadi wheel's package folder: its C++ ``include/`` and ``libcasadi.so``."""
    return Path(casadi.__file__).resolve().parent


def cmake_program(source: Path, name: str, files: list[Path], definitions: dict) -> Path:
    """Configure and build the CMake project ``source`` into the build cache, once per
    content of ``files``, the ``definitions`` (``-D``) and the pin and casadi versions;
    return the program ``name`` it builds."""
    version = importlib.metadata.version("pin")
    key = content_digest(files, [version, casadi.__version__, *(f"{k}={v}" for k, v in sorted(definitions.items()))])
    folder = cache_dir() / name / key
    program = folder / name
    if not program.exists():
        host.run_tool(["cmake", "-S", str(source), "-B", str(folder), "-DCMAKE_BUILD_TYPE=Release",
                        *(f"-D{k}={v}" for k, v in sorted(definitions.items()))])
        host.run_tool(["cmake", "--build", str(folder)])
    if not program.exists():
        raise BuildError(f"{program}: not built")
    return program


def build_generator(prefix: Path) -> Path:
    """``runtime_c/pinocchio_casadi`` built once per pin/casadi version and source (the
    first build takes minutes and several GB of memory)."""
    return cmake_program(host.runtime_dir() / "pinocchio_casadi", "pinocchio_casadi", generator_sources(),
                         {"CMAKE_PREFIX_PATH": str(prefix), "CASADI_DIR": str(casadi_dir())})


def generator_sources() -> list[Path]:
    """What the generator program is built from (its cache key): the C++ source, its
    CMake project and the model reader it shares with ``pinocchio_bench``."""
    runtime = host.runtime_dir()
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
    from ctgen.verify.pinocchio_reference import without_friction

    return without_friction(spec) if has_friction(spec) else spec


def export_model(spec: RobotSpec, state: dict, path: Path) -> None:
    """Write Pinocchio's model of ``spec`` (``reference_for``: the URDF through Pinocchio's
    parser, locked joints held at their values, the payload appended; or the TOML chain
    assembled from the spec) and the bench state as the generator's model text."""
    from ctgen.verify import pinocchio_reference  # needs the pin wheel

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
        done = subprocess.run([str(program), str(model), tmp], capture_output=True, text=True, check=False)
        if done.returncode != 0:
            raise BuildError(f"pinocchio_casadi exited {done.returncode}: {done.stderr.strip()}")
        return {quantity: casadi.Function.load(str(Path(tmp) / f"{quantity}.casadi")) for quantity in COMPARED}


def derivative_forms(output: casadi.SX, inputs: list) -> dict:
    """The jacobian of ``output`` (n long) w.r.t. each of ``inputs`` (n long each) by
    CasADi's algorithmic differentiation in each mode: form name -> list of n x n blocks.
    ``forward``: one forward sweep per input entry; ``reverse``: one adjoint sweep per
    output entry, each giving a row of every block."""
    n = output.shape[0]
    stacked = casadi.vertcat(*inputs)
    jacobians = {"forward": casadi.jtimes(output, stacked, casadi.SX.eye(stacked.shape[0]), False),
                 "reverse": casadi.jtimes(output, stacked, casadi.SX.eye(n), True).T}
    return {form: [jacobian[:, k * n:(k + 1) * n] for k in range(len(inputs))] for form, jacobian in jacobians.items()}


def route_derivatives(functions: dict) -> tuple[dict, dict]:
    """The route's derivatives (:data:`DERIVATIVES`) of Pinocchio's SX functions
    ``functions`` (``{quantity: casadi.Function}``, as :func:`pinocchio_functions` returns
    them): ``({quantity: casadi.Function}, {quantity: form})``, each function named
    ``pinocchio_casadi_<quantity>``, taking the differentiated function's inputs and
    returning Pinocchio's three outputs, densified and with common subexpressions shared
    (``casadi.cse``) as ctgen's own are (``ctgen.codegen.ports.make_function``). Of the
    forms of :func:`derivative_forms`, the one with fewer SX instructions is kept, as ctgen
    keeps the smaller of its own."""
    derived, forms = {}, {}
    for quantity, (source, _) in DERIVATIVES.items():
        function = functions[source]
        inputs = function.sx_in()
        output = function.call(inputs)[0]
        built = {form: casadi.Function(f"{PREFIX}_{quantity}", inputs, casadi.cse([casadi.densify(b) for b in blocks]),
                                       function.name_in(), list(DERIVATIVE_OUTPUTS[quantity]))
                 for form, blocks in derivative_forms(output, inputs).items()}
        forms[quantity] = min(built, key=lambda form: built[form].n_instructions())
        derived[quantity] = built[forms[quantity]]
    return derived, forms


def emit_sources(functions: dict) -> dict:
    """``{file name: text}`` of Pinocchio's functions in C, by CasADi's CodeGenerator with
    ctgen's settings and the clean-ups ctgen applies to its own C (``ctgen.codegen.emit``),
    so both sides reach the compiler in the same form."""
    with tempfile.TemporaryDirectory() as tmp:
        generator = casadi.CodeGenerator(f"{PREFIX}.c", {"with_header": True})
        for quantity in TIMED:
            generator.add(functions[quantity])
        generator.generate(tmp + "/")
        c_text, h_text = ((Path(tmp) / f"{PREFIX}.{ext}").read_text() for ext in ("c", "h"))
    return {f"{PREFIX}.c": emit.cleaned(c_text, PREFIX), f"{PREFIX}.h": h_text}


def build_timer(sources: dict, nq: int, cflags: str, generated: Path, robot: str) -> Path:
    """``pinocchio_casadi_bench`` for these sources and ctgen's C of the compared functions
    in ``generated`` (robot ``robot``), all compiled with ``cflags`` (ctgen's benchmark
    flags) into one program in the build cache."""
    runtime = host.runtime_dir()
    driver = runtime / "pinocchio_casadi" / "pinocchio_casadi_bench.c"
    ours = [generated / f"{robot}_{quantity}.c" for quantity in TIMED]
    folder = cache_dir() / "pinocchio_casadi_bench" / content_digest(
        [driver, runtime / "bench_timing.h", generated / f"{robot}.h", *ours],
        [*sources.values(), host.compiler(), cflags, str(nq), robot])
    program = folder / "pinocchio_casadi_bench"
    if not program.exists():
        folder.mkdir(parents=True, exist_ok=True)
        for name, text in sources.items():
            write_text(folder / name, text)
        # staged and renamed like every other cache entry: a half-linked timer is never reused.
        # robot is the spec's name, a checked C identifier (ctgen.common.text.identifier_problem)
        host.build_atomically(program, lambda partial: host.run_tool(
            [host.compiler(), *cflags.split(), f"-DNQ={nq}", f"-DCTGEN_PAIR_ROBOT={robot}",
             f'-DCTGEN_PAIR_HEADER="{robot}.h"', f"-I{runtime}", f"-I{folder}", f"-I{generated}",
             str(driver), str(folder / f"{PREFIX}.c"), *map(str, ours), "-o", str(partial), "-lm"]))
    return program


def parse_timings(stdout: str) -> tuple[dict, dict, dict]:
    """``({name: ns}, {name: first output}, {state name: vector})`` from the lines
    ``NAME,ns,calls``, ``value,NAME,v1 v2 ...`` and ``state,NAME,v1 v2 ...`` that
    ctgen_bench (``runtime_c/bench_main.c``) and pinocchio_casadi_bench print."""
    ns, values, state = {}, {}, {}
    for line in stdout.strip().splitlines():
        kind, name, value = line.split(",")
        if kind in ("value", "state"):
            (values if kind == "value" else state)[name] = np.array([float(v) for v in value.split()])
        else:
            ns[kind] = float(name)
    return ns, values, state


def state_lines(state: dict) -> str:
    """The bench state in ctgen_bench's own ``state,NAME,...`` lines (Pinocchio's timer reads them)."""
    return "".join(f"state,{name},{' '.join(repr(float(v)) for v in values)}\n" for name, values in state.items())


@dataclass
class Comparison:
    """ctgen's functions against Pinocchio->CasADi's, timed side by side at one state.

    Attributes
    ----------
    robot : str
    ctgen_ns, pinocchio_ns : dict
        quantity -> ns per call (best over PAIRED_ROUNDS rounds of best-of-5 timings).
    ctgen_instructions, pinocchio_instructions : dict
        quantity -> SX instructions.
    differences : dict
        quantity -> max |Pinocchio - ctgen| relative to ctgen's output (``relative_error``;
        of each output apart for the derivatives, the largest kept).
    frictionless : bool
        ctgen's side was generated without the spec's friction (Pinocchio has none).
    trig_floor_ns : float or None
        ns of sin and cos of q_2..q_n alone, timed in Pinocchio's program (the libm calls
        of an M(q) that depends on every angle but the first).
    versions : str
        Pinocchio's and CasADi's versions.
    cflags : str
        The flags both sides were compiled with.
    derivative_forms : dict
        derivative quantity -> the form of Pinocchio's (:func:`route_derivatives`), for
        the quantities of :data:`DERIVATIVES` that were timed.
    """

    robot: str
    ctgen_ns: dict
    pinocchio_ns: dict
    ctgen_instructions: dict
    pinocchio_instructions: dict
    differences: dict
    frictionless: bool = False
    versions: str = ""
    cflags: str = ""
    trig_floor_ns: float | None = None
    derivative_forms: dict = field(default_factory=dict)

    @property
    def agreed(self) -> bool:
        """Every output agrees to AGREEMENT_TOLERANCE (a NaN never does)."""
        return all(d <= AGREEMENT_TOLERANCE for d in self.differences.values())

    def disagreements(self) -> list[str]:
        return [q for q, d in self.differences.items() if not d <= AGREEMENT_TOLERANCE]

    def table(self) -> str:
        """One row per function: ns of both, ctgen / Pinocchio->CasADi, SX instructions of both."""
        friction = "; ctgen's side generated without friction, as Pinocchio has none" if self.frictionless else ""
        title = (f"Pinocchio->CasADi ({self.versions}: Pinocchio templated on casadi::SX, C by CasADi), timed side by "
                 f"side with ctgen at the same state, both compiled {self.cflags}{friction}")
        header = (f"{'function':<8} {'ctgen ns':>9} {'Pin->CasADi ns':>15} {'ratio':>6} {'ctgen SX instr.':>16} "
                  f"{'Pin SX instr.':>14} {'rel. difference':>16}  Pinocchio algorithm")
        rows = [title, header]
        for quantity, algorithm in COMPARED.items():
            ours, theirs = self.ctgen_ns[quantity], self.pinocchio_ns[quantity]
            mark = "" if self.differences[quantity] <= AGREEMENT_TOLERANCE else "  DIFFERENT"
            rows.append(f"{quantity:<8} {ours:>9.1f} {theirs:>15.1f} {ours / theirs:>6.2f} "
                        f"{self.ctgen_instructions[quantity]:>16d} {self.pinocchio_instructions[quantity]:>14d} "
                        f"{self.differences[quantity]:>16.1e}  {algorithm}{mark}")
        rows += self.derivative_rows()
        if self.trig_floor_ns is not None:
            rows.append(f"sin and cos of q2..qn alone: {self.trig_floor_ns:.1f} ns = "
                        f"{self.trig_floor_ns / self.pinocchio_ns['M']:.2f} of Pin->CasADi's M (an M that depends on "
                        "every angle but q1, as the arms' do, computes at least these; both sides call libm alike)")
        rows.append("ratio = ctgen ns / Pinocchio->CasADi ns; outputs "
                    + (f"agree to {AGREEMENT_TOLERANCE:.0e} (relative)" if self.agreed else
                       f"DIFFER beyond {AGREEMENT_TOLERANCE:.0e} in {', '.join(self.disagreements())}: "
                       "not the same model"))
        return "\n".join(rows)

    def derivative_rows(self) -> list[str]:
        """One ratio line per derivative: time and SX instructions, ctgen / Pinocchio->CasADi."""
        rows = []
        for quantity, (_, what) in DERIVATIVES.items():
            if quantity not in self.ctgen_ns:
                continue
            ours, theirs = self.ctgen_ns[quantity], self.pinocchio_ns[quantity]
            ours_count, theirs_count = self.ctgen_instructions[quantity], self.pinocchio_instructions[quantity]
            mark = "" if self.differences[quantity] <= AGREEMENT_TOLERANCE else "  DIFFERENT"
            rows.append(f"{quantity} / Pin->CasADi {what}, time ratio = {ours / theirs:.2f} ({ours:.1f} / "
                        f"{theirs:.1f} ns), SX instructions {ours_count} / {theirs_count} = "
                        f"{ours_count / theirs_count:.2f} (CasADi {self.derivative_forms.get(quantity, '?')} mode, "
                        f"the smaller; rel. difference {self.differences[quantity]:.1e}){mark}")
        return rows


def pinocchio_prefix() -> Path | None:
    """The ``cmeel.prefix`` of the installed ``pin`` wheel, if its headers can build C++."""
    try:
        prefix = Path(str(importlib.metadata.distribution("pin").locate_file("cmeel.prefix")))
    except importlib.metadata.PackageNotFoundError:
        return None
    return prefix if (prefix / "include" / "eigen3").exists() else None


def check_prerequisites(spec: RobotSpec) -> Path:
    """The pin wheel's prefix, if ``spec`` is a chain and the wheel can build C++.

    Raises
    ------
    SpecError
        For explicit dynamics (no bodies: Pinocchio has no model of it).
    BuildError
        Without the pin wheel's C++ build dependencies.
    """
    if spec.explicit is not None:
        raise SpecError(spec.source, "[dynamics]", "an explicit-dynamics spec has no bodies or joint placements: "
                                                   "Pinocchio has no model of it (--pinocchio-casadi needs a chain)")
    prefix = pinocchio_prefix()
    if prefix is None:
        raise BuildError("Pinocchio->CasADi needs the pin wheel with its C++ build dependencies "
                         "(pip install pin cmeel-eigen 'cmeel-urdfdom-headers==3.0.0')")
    return prefix


def compare(spec: RobotSpec, calls: int, cflags: str, ctgen_side) -> Comparison:
    """Time ctgen's C and Pinocchio->CasADi's C of the same model side by side.

    Parameters
    ----------
    spec : RobotSpec
        A chain (URDF or TOML); its friction, if any, is left out on both sides.
    calls : int
        Calls per timed repetition (at most; see bench_timing.h).
    cflags : str
        Compiler flags of ctgen's benchmark, used for Pinocchio's C too.
    ctgen_side : callable
        ``ctgen_side(spec) -> (stdout, instructions, folder)``: runs ctgen_bench on the
        code generated for ``spec`` and returns its output (the state, read here),
        ``{quantity: SX instructions}`` and the generated folder, whose C is compiled into
        the timing program beside Pinocchio's.

    Raises
    ------
    SpecError, BuildError
        As :func:`check_prerequisites` says, or when a build fails.
    """
    prefix = check_prerequisites(spec)
    ours = compared_spec(spec)
    first = ctgen_side(ours)
    functions = pinocchio_functions(spec, parse_timings(first[0])[2], prefix)
    derivatives, forms = route_derivatives(functions)
    return side_by_side(ours, {**functions, **derivatives}, calls, cflags, ctgen_side, first,
                        frictionless=ours is not spec, forms=forms)


def side_by_side(ours: RobotSpec, functions: dict, calls: int, cflags: str, ctgen_side, first=None,
                 frictionless: bool = False, forms: dict | None = None) -> Comparison:
    """Emit and compile ``functions`` (``{quantity: casadi.Function}`` for every quantity
    of :data:`TIMED`, named ``pinocchio_casadi_<quantity>``, ctgen's inputs) and time them
    against ctgen's code for ``ours``, at the state ctgen_bench prints: one program holds
    both, times each pair in alternating repetitions, and runs PAIRED_ROUNDS times, the
    best of each kept.

    ``first``, if given, is a first result of ``ctgen_side(ours)`` to reuse;
    ``frictionless`` says ``ours`` is the spec with its friction removed; ``forms``, the
    derivatives' forms (:func:`route_derivatives`).
    """
    stdout, instructions, generated = first if first is not None else ctgen_side(ours)
    _, _, state = parse_timings(stdout)
    timer = build_timer(emit_sources(functions), ours.nq, cflags, generated, ours.name)
    best, values = {}, {}
    for _ in range(PAIRED_ROUNDS):
        done = subprocess.run([str(timer), str(calls)], input=state_lines(state), capture_output=True, text=True,
                              check=False)
        if done.returncode != 0:
            raise BuildError(f"pinocchio_casadi_bench exited {done.returncode}: {done.stderr.strip()}")
        ns, values, _ = parse_timings(done.stdout)
        best = {name: min(t, best.get(name, t)) for name, t in ns.items()}
    name = {quantity: (f"{ours.name}_{quantity}", f"{PREFIX}_{quantity}") for quantity in TIMED}
    return Comparison(
        ours.name,
        {q: best[c] for q, (c, _) in name.items()},
        {q: best[p] for q, (_, p) in name.items()},
        {q: instructions[q] for q in TIMED},
        {q: functions[q].n_instructions() for q in TIMED},
        {q: output_difference(functions[q], values[p], values[c]) for q, (c, p) in name.items()},
        frictionless=frictionless,
        versions=f"Pinocchio {importlib.metadata.version('pin')}, CasADi {casadi.__version__}",
        cflags=cflags, trig_floor_ns=best.get("trig_floor"), derivative_forms=dict(forms or {}))


def output_difference(function: casadi.Function, theirs: np.ndarray, ours: np.ndarray) -> float:
    """The largest ``relative_error`` of Pinocchio's outputs against ctgen's, each output
    apart (a value line holds all of them, one after the other), so that a small output
    (M^-1 beside M) is judged against its own size."""
    ends = np.cumsum([function.numel_out(i) for i in range(function.n_out())])[:-1]
    return max(relative_error(a, b) for a, b in zip(np.split(theirs, ends), np.split(ours, ends)))
