"""Bench, timing: ns per call of every generated function, timed in a C loop (``ctgen bench``).

The timing loop is C (``runtime_c/bench_main.c``, -O2); Python only builds it, runs it and
formats the figures. In the same run, side by side at the same state:

- the other formulation of the control law (Newton-Euler or Lagrange), so the default's
  choice is visible;
- for the textbook's planar arm, the book's hand-written computed-torque law;
- where the ``pin`` wheel and its build dependencies are installed, Pinocchio's C++
  ``rnea``, ``crba`` and ``computeJointTorqueRegressor`` (against ``<r>_regressor``) on
  the same model, and the tip's pose and Jacobian (``computeJointJacobians`` +
  ``updateFramePlacements`` + ``getFrameJacobian``) against the generated ``fk`` + ``J``,
  and ``computeRNEADerivatives`` and ``computeABADerivatives`` against the generated
  ``id_derivatives`` and ``fd_derivatives`` (``runtime_c/pinocchio_bench``, built once
  per wheel version and cached);
- closed-loop steps per second of the same law (ct_pd, book timing, RK4 at the default
  step) in the C runtime and with MuJoCo as the plant (ctgen.simulate.mujoco_plant), and of
  MuJoCo's physics alone, where the mujoco wheel is installed.

It also reports what the code costs: the time from spec to compiled objects, split into
derive, emit and compile (of what ``simulate`` links, then of every function, all afresh,
in parallel), and the C source and object size of every function.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ctgen.bench import pinocchio_casadi
from ctgen.bench.pinocchio_casadi import pinocchio_prefix
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen.laws import law_names
from ctgen.codegen.pipeline import GenerationOptions, emit_code, lower_functions
from ctgen.common.errors import BuildError, SpecError, UsageError
from ctgen.common.files import write_folder
from ctgen.common.verification import relative_error
from ctgen.simulate import closed_loop as simulation
from ctgen.simulate import mujoco_plant
from ctgen.simulate.options import Logging, SimulationOptions, Timing, with_value
from ctgen.spec.types import RobotSpec

#: The flags of every other build of generated code (host.DEFAULT_CFLAGS, -O2: -O3 is no
#: faster, docs/benchmarks.md), so ctgen_bench links the objects validate and simulate
#: compiled; no -march=native so figures compare across machines.
BENCH_CFLAGS = " ".join(host.DEFAULT_CFLAGS)
#: The other formulation is compiled and timed only up to this many SX instructions in all:
#: the Panda's Lagrange set (300,000, 8 MB of C) takes gcc -O3 over five minutes, and its
#: instruction counts already say how it compares.
OTHER_FORMULATION_TIMING_MAX = 60000
#: Closed-loop steps timed in each plant (best of CLOSED_LOOP_REPEATS runs), both in the one
#: C loop of ctgen_sim: with the generated plant about a million steps a second, with
#: MuJoCo's (mj_forward at each RK4 stage) some tens of thousands, so each gets a run of a
#: few tenths of a second and the program's start stays small beside it.
RUNTIME_LOOP_STEPS = 200000
MUJOCO_LOOP_STEPS = 20000
CLOSED_LOOP_REPEATS = 3


@dataclass(frozen=True)
class GenerationTimes:
    """Seconds from spec to compiled C, by stage, all afresh (no cache).

    Attributes
    ----------
    load, derive, emit : float
        Read and check the spec; derive the model and build every function in SX
        (:func:`ctgen.codegen.pipeline.lower_functions`); CasADi's C and ctgen's header
        (:func:`ctgen.codegen.pipeline.emit_code`).
    compile_simulate, compile_rest : float
        Compile (host.OBJECT_FLAGS, ``jobs`` in parallel) the functions ``ctgen simulate``
        links, then all the others.
    simulate_functions, functions, jobs : int
    warm : float
        Spec to the program ``simulate`` runs, with everything cached (best of
        :data:`WARM_REPEATS`, in this process): load, look the generated folder up, find
        the compiled program.
    command_start : float
        What a ``ctgen simulate`` command adds to ``warm`` before it can start: Python's
        start and the command's imports (best of :data:`WARM_REPEATS`, timed apart).
    """

    load: float
    derive: float
    emit: float
    compile_simulate: float
    compile_rest: float
    simulate_functions: int
    functions: int
    jobs: int
    warm: float
    command_start: float

    def rows(self) -> list[str]:
        to_simulate = self.load + self.derive + self.emit + self.compile_simulate
        flags = " ".join(host.OPTIMISATION)
        return [(f"spec to compiled C, everything simulate links ({self.simulate_functions} of {self.functions} "
                 f"functions): {to_simulate:.2f} s = load {self.load:.2f} + derive {self.derive:.2f} + emit "
                 f"{self.emit:.2f} + compile {flags} {self.compile_simulate:.2f} s ({self.jobs} jobs)"),
                (f"spec to compiled C, every function: {to_simulate + self.compile_rest:.2f} s (compile of the "
                 f"other {self.functions - self.simulate_functions} {self.compile_rest:.2f} s)"),
                (f"spec to compiled C with a warm cache (load, cache lookup, the program simulate runs): "
                 f"{self.warm:.3f} s; a ctgen simulate command adds {self.command_start:.2f} s of Python's start "
                 f"and imports")]


#: The generated derivatives of the dynamics and Pinocchio's C++ counterparts:
#: generated quantity -> (key of BenchReport.pinocchio_ns, Pinocchio's function, the
#: output whose difference is reported: the dq partial, which friction leaves alone).
DERIVATIVE_PAIRS = {"id_derivatives": ("rnea_derivatives", "computeRNEADerivatives", "dtau_dq"),
                    "fd_derivatives": ("aba_derivatives", "computeABADerivatives", "ddq_dq")}


@dataclass
class BenchReport:
    robot: str
    calls: int
    formulation: str
    ns_per_call: dict  # C function name -> ns
    instructions: dict  # C function name -> SX instruction count
    source_bytes: dict = field(default_factory=dict)  # C function name -> bytes of C
    object_bytes: dict = field(default_factory=dict)  # C function name -> bytes of its object
    generation: GenerationTimes | None = None  # spec to compiled C, by stage
    other_formulation: dict = field(default_factory=dict)  # "ct_pd"/"id" -> (ns, instructions)
    book_ns: float | None = None
    book_generated_ns: float | None = None  # ct_pd timed in alternation with the book law
    book_difference: float | None = None
    pinocchio_ns: dict = field(default_factory=dict)  # "rnea"/"crba"/"regressor"/"rnea_derivatives"/... -> ns
    pinocchio_difference: float | None = None
    # "rnea_derivatives"/"aba_derivatives" -> relative difference of their dq partial and ctgen's
    pinocchio_derivative_differences: dict = field(default_factory=dict)
    pinocchio_J00: float | None = None  # Pinocchio's J[0, 0] of the tip at the bench state
    generated_J00: float | None = None  # ... and the generated J's
    pinocchio_note: str = ""
    closed_loop: dict = field(default_factory=dict)  # "runtime"/"mujoco"/"mujoco physics" -> steps/s
    closed_loop_note: str = ""
    pinocchio_casadi: pinocchio_casadi.Comparison | None = None  # --pinocchio-casadi

    def closed_loop_rows(self) -> list[str]:
        """Closed-loop steps per second in the C runtime and with MuJoCo as the plant."""
        if not self.closed_loop:
            return [f"closed loop: {self.closed_loop_note}"] if self.closed_loop_note else []
        runtime = self.closed_loop["runtime"]
        rows = [f"closed loop ct_pd, book timing, RK4 at the default step: C runtime {runtime:,.0f} steps/s"]
        if "mujoco" in self.closed_loop:
            mujoco = self.closed_loop["mujoco"]
            physics = self.closed_loop["mujoco physics"]
            rows.append(f"closed loop with MuJoCo as the plant: {mujoco:,.0f} steps/s (C runtime / MuJoCo "
                        f"= {runtime / mujoco:.1f}); MuJoCo's physics alone (mj_step, RK4, torque held, "
                        f"from Python): {physics:,.0f} steps/s; loop / physics = {mujoco / physics:.2f}")
        else:
            rows.append(f"closed loop with MuJoCo as the plant: {self.closed_loop_note}")
        return rows

    def pinocchio_derivative_rows(self) -> list[str]:
        """The generated derivatives of the dynamics against Pinocchio's C++ ones (:data:`DERIVATIVE_PAIRS`)."""
        rows = []
        for ours, (theirs, algorithm, partial) in DERIVATIVE_PAIRS.items():
            generated = self.ns_per_call.get(f"{self.robot}_{ours}")
            if theirs not in self.pinocchio_ns or not generated:
                continue
            pinocchio = self.pinocchio_ns[theirs]
            rows.append(f"{ours} / Pinocchio {algorithm}, time ratio = {generated / pinocchio:.2f} ({generated:.1f} / "
                        f"{pinocchio:.1f} ns; Pinocchio / generated = {pinocchio / generated:.2f}; same q and dq; "
                        f"{partial} differs by {self.pinocchio_derivative_differences[theirs]:.1e} relative)")
        return rows

    def table(self) -> str:
        rows = [f"{self.robot}: best of 5 runs of up to {self.calls} calls (about 20 ms) each, {' '.join(host.OPTIMISATION)}; "
                f"formulation {self.formulation}",
                f"{'function':<26} {'ns/call':>9} {'SX instr.':>10} {'C bytes':>10} {'object bytes':>13}"]
        for name, ns in self.ns_per_call.items():
            rows.append(f"{name:<26} {ns:>9.1f} {self.instructions.get(name, 0):>10d} "
                        f"{self.source_bytes.get(name, 0):>10d} {self.object_bytes.get(name, 0):>13d}")
        ct = self.ns_per_call[f"{self.robot}_ct_pd"]
        for law in law_names("adaptive"):
            adaptive = self.ns_per_call.get(f"{self.robot}_{law}")
            if adaptive is not None:
                rows.append(f"{law} / ct_pd, time ratio = {adaptive / ct:.2f} (an adaptive law: its torque and the "
                            "estimate's rate, 13 per joint)")
        for quantity, (ns, count) in self.other_formulation.items():
            other = "lagrange" if self.formulation == "newton-euler" else "newton-euler"
            timed = f"{ns:>9.1f}" if ns is not None else f"{'-':>9}"
            rows.append(f"{quantity + ' (' + other + ')':<26} {timed} {count:>10d}")
        if self.book_ns is not None:
            rows += [f"{'book_ct_planar2 (hand)':<26} {self.book_ns:>9.1f}",
                     f"{'ct_pd beside it':<26} {self.book_generated_ns:>9.1f}",
                     f"generated ct_pd / hand-written book law, time ratio = "
                     f"{self.book_generated_ns / self.book_ns:.2f} (timed in alternating repetitions, same "
                     f"state; torques differ by {self.book_difference:.1e} N m)"]
        if self.pinocchio_ns:
            rnea = self.pinocchio_ns["rnea"]
            rows += [f"{'Pinocchio C++ rnea':<26} {rnea:>9.1f}",
                     f"{'Pinocchio C++ crba':<26} {self.pinocchio_ns['crba']:>9.1f}",
                     f"Pinocchio rnea / generated ct_pd, time ratio = {rnea / ct:.2f}; "
                     f"Pinocchio crba / generated M = {self.pinocchio_ns['crba'] / self.ns_per_call[f'{self.robot}_M']:.2f} "
                     f"(same state; rnea + F and ct_pd differ by {self.pinocchio_difference:.1e} N m in tau1)"]
            fk_j = self.ns_per_call.get(f"{self.robot}_fk_J")
            if fk_j is not None:
                pin_fk_j = self.pinocchio_ns["fk_J"]
                fk, jac = self.ns_per_call[f"{self.robot}_fk"], self.ns_per_call[f"{self.robot}_J"]
                rows += [f"{'Pinocchio C++ fk + J':<26} {pin_fk_j:>9.1f}",
                         f"Pinocchio computeJointJacobians + updateFramePlacements + getFrameJacobian / generated "
                         f"fk_J, time ratio = {pin_fk_j / fk_j:.2f}; / generated fk and J called apart "
                         f"({fk + jac:.1f} ns) = {pin_fk_j / (fk + jac):.2f} (same state; J[0, 0] differs by "
                         f"{abs(self.pinocchio_J00 - self.generated_J00):.1e})"]
            regressor = self.ns_per_call.get(f"{self.robot}_regressor")
            if "regressor" in self.pinocchio_ns and regressor:
                pinocchio = self.pinocchio_ns["regressor"]
                rows += [f"{'Pinocchio C++ regressor':<26} {pinocchio:>9.1f}",
                         (f"Pinocchio computeJointTorqueRegressor / generated regressor, time ratio = "
                          f"{pinocchio / regressor:.2f} (Pinocchio's 10 columns per body; the generated Y "
                          "adds 3 per joint)")]
            rows += self.pinocchio_derivative_rows()
        elif self.pinocchio_note:
            rows.append(f"Pinocchio C++: {self.pinocchio_note}")
        rows += self.closed_loop_rows()
        if self.pinocchio_casadi is not None:
            rows.append(self.pinocchio_casadi.table())
        if self.generation is not None:
            rows += self.generation.rows()
        return "\n".join(rows)


def source_sizes(generated_dir: Path, names) -> dict:
    """Bytes of C per function: its file ``<name>.c``."""
    return {name: (Path(generated_dir) / f"{name}.c").stat().st_size for name in names}


def object_sizes(objects: dict) -> dict:
    """Bytes of machine code per function: every text symbol of its object (its CasADi
    body and its exported wrappers), ``{name: object path}`` in."""
    sizes = {}
    for name, path in objects.items():
        listing = host.run_tool(["nm", "-S", str(path)])
        sizes[name] = sum(int(parts[1], 16) for parts in map(str.split, listing.splitlines())
                          if len(parts) == 4 and parts[2] in "tT")
    return sizes


def _bench_output(generated_dir: Path, robot: str, calls: int, book: bool, regressor: bool) -> str:
    """ctgen_bench's output for the generated code in ``generated_dir``."""
    variables = {"CFLAGS": BENCH_CFLAGS, "BENCH_BOOK": "yes" if book else "no"}
    if regressor:  # a chain's code: the parameter regressors are timed too
        variables["BENCH_REGRESSOR"] = "yes"
    program = host.build_runtime_program(generated_dir, robot, "ctgen_bench", variables)
    done = subprocess.run([str(program), str(calls)], capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise BuildError(f"ctgen_bench exited {done.returncode}: {done.stderr.strip()}")
    return done.stdout


def _run_bench(generated_dir: Path, robot: str, calls: int, book: bool, regressor: bool) -> tuple[dict, dict]:
    figures, _, state = pinocchio_casadi.parse_timings(_bench_output(generated_dir, robot, calls, book, regressor))
    return figures, state


def is_book_planar2(spec: RobotSpec) -> bool:
    """True for the built-in textbook arm, the one the hand-written law is written for."""
    import ctgen.spec

    return spec.source.endswith("(built-in)") and spec.digest == ctgen.spec.load("planar2").digest


#: Repetitions of the warm-cache path and of a command's start (best kept).
WARM_REPEATS = 3


def generation_times(load) -> GenerationTimes:
    """Time spec to compiled C afresh: load, derive, emit, then compile what ``simulate``
    links and then the rest, into a temporary object cache; then the same with everything
    cached, as ``simulate`` finds it on its second run, and a command's start apart.

    Parameters
    ----------
    load : callable
        Loads the spec again (no caches are involved).
    """
    start = time.perf_counter()
    spec = load()
    loaded = time.perf_counter()
    options = GenerationOptions()
    lowered = lower_functions(spec, options)
    derived = time.perf_counter()
    code = emit_code(spec, options, lowered)
    emitted = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / spec.name
        write_folder(folder, code.files)
        needed = host.program_quantities(folder, spec.name)  # make and nm: a fraction of a second
        begin = time.perf_counter()
        host.compile_objects(folder, spec.name, needed, root=Path(tmp) / "cache")
        simulate_compiled = time.perf_counter()
        host.compile_objects(folder, spec.name, root=Path(tmp) / "cache")
        all_compiled = time.perf_counter()
    return GenerationTimes(loaded - start, derived - loaded, emitted - derived, simulate_compiled - begin,
                           all_compiled - simulate_compiled, len(needed), len(code.quantities), os.cpu_count() or 1,
                           warm_generation_time(load), command_start_time())


def warm_generation_time(load) -> float:
    """Seconds from spec to the program ``simulate`` runs with everything cached (best of
    :data:`WARM_REPEATS`; a first call fills the caches)."""
    def spec_to_program():
        spec = load()
        host.build_runtime_program(cached_generation(spec)[0], spec.name)

    spec_to_program()
    return _best_seconds(spec_to_program)


def command_start_time() -> float:
    """Seconds for a fresh Python to import what ``ctgen simulate`` imports (best of
    :data:`WARM_REPEATS`)."""
    return _best_seconds(lambda: subprocess.run([sys.executable, "-c", "import ctgen.commands.simulate"], check=True))


def _best_seconds(action) -> float:
    """The shortest of :data:`WARM_REPEATS` wall times of ``action()``."""
    best = float("inf")
    for _ in range(WARM_REPEATS):
        start = time.perf_counter()
        action()
        best = min(best, time.perf_counter() - start)
    return best


def build_pinocchio_bench(prefix: Path) -> Path:
    """Compile runtime_c/pinocchio_bench once per wheel version (minutes, GBs of memory)."""
    source = host.runtime_dir() / "pinocchio_bench"
    return pinocchio_casadi.cmake_program(source, "pinocchio_bench", sorted(source.iterdir()),
                                          {"CMAKE_PREFIX_PATH": str(prefix)})


def ctgen_side(spec: RobotSpec) -> tuple[str, dict, Path]:
    """What ``pinocchio_casadi.compare`` needs of ctgen's side: ctgen_bench's output for
    ``spec``'s cached code (only its state is read, so it runs with the fewest calls: the
    timing that counts is paired in Pinocchio's program), its SX instruction counts and
    the generated folder, whose C that program compiles."""
    folder, code = cached_generation(spec)
    return _bench_output(folder, spec.name, 1, False, "regressor" in code.quantities), code.instructions, folder


def pinocchio_figures(spec: RobotSpec, state: dict, calls: int, report: BenchReport, id_at_u, lib=None) -> None:
    """Time Pinocchio's rnea and computeJointTorqueRegressor (at the ct_pd acceleration),
    crba, the tip's kinematics, computeRNEADerivatives (at the ct_pd acceleration) and
    computeABADerivatives (at the torque of that acceleration); fill them into ``report``.
    ``lib``, the generated library with ``id_derivatives`` and ``fd_derivatives``, checks the
    derivatives against Pinocchio's at the same point."""
    prefix = pinocchio_prefix()
    if prefix is None:
        report.pinocchio_note = ("not timed: needs the pin wheel with C++ build dependencies "
                                 "(pip install pin cmeel-eigen 'cmeel-urdfdom-headers==3.0.0')")
        return
    from ctgen.verify import pinocchio_reference  # needs the pin wheel

    reference = pinocchio_reference.reference_for(spec, pinocchio_casadi.chain_locks(spec))
    u = state["ddqr"] + state["kv"] * (state["dqr"] - state["dq"]) + state["kp"] * (state["qdd"] - state["q"])
    program = build_pinocchio_bench(prefix)
    with tempfile.TemporaryDirectory() as tmp:
        model_file = Path(tmp) / "model.txt"
        pinocchio_reference.write_model_text(reference.model, model_file, state["q"], state["dq"], u, spec.tip_frame)
        done = subprocess.run([str(program), str(model_file), str(calls)], capture_output=True, text=True)
    if done.returncode != 0:
        raise BuildError(f"pinocchio_bench exited {done.returncode}: {done.stderr.strip()}")
    figures, values, _ = pinocchio_casadi.parse_timings(done.stdout)
    report.pinocchio_ns = {"rnea": figures["pinocchio_rnea"], "crba": figures["pinocchio_crba"],
                           "fk_J": figures["pinocchio_fk_J"], "regressor": figures["pinocchio_regressor"],
                           "rnea_derivatives": figures["pinocchio_rnea_derivatives"],
                           "aba_derivatives": figures["pinocchio_aba_derivatives"]}
    report.pinocchio_J00 = figures["pinocchio_J00"]
    if lib is not None:
        # dtau_dq at (q, dq, u); ddq_dq at the torque of u (ctgen's, with its friction, so
        # that its ddq is u too): the dq partials, which friction (of dq alone) leaves alone
        dtau_dq = lib["id_derivatives"](state["q"], state["dq"], u)[0]
        ddq_dq = lib["fd_derivatives"](state["q"], state["dq"], id_at_u)[0]
        report.pinocchio_derivative_differences = {
            "rnea_derivatives": relative_error(values["pinocchio_dtau_dq"], np.ravel(dtau_dq, order="F")),
            "aba_derivatives": relative_error(values["pinocchio_ddq_dq"], np.ravel(ddq_dq, order="F"))}
    # Pinocchio has no joint friction: add ctgen's F(dq) to its torque before comparing
    from ctgen.verify.numeric_reference import NewtonEuler

    friction = NewtonEuler(spec).friction_terms(state["dq"])
    report.pinocchio_difference = abs(figures["pinocchio_rnea_tau0"] + friction[0] - id_at_u[0])


def _best_rate(steps: int, run_once) -> float:
    """Steps per second of the fastest of CLOSED_LOOP_REPEATS runs of ``run_once()``."""
    best = float("inf")
    for _ in range(CLOSED_LOOP_REPEATS):
        start = time.perf_counter()
        run_once()
        best = min(best, time.perf_counter() - start)
    return steps / best


def loop_options(duration: float, log_every: int) -> SimulationOptions:
    """Example 3.4-1's run over ``duration`` seconds, logging every ``log_every`` steps."""
    return SimulationOptions(timing=Timing(duration=duration), logging=Logging(every=log_every))


def closed_loop_figures(spec: RobotSpec, report: BenchReport) -> None:
    """Closed-loop steps per second of ct_pd in the C runtime (ctgen_sim, two rows logged)
    with the generated plant and with MuJoCo's, then MuJoCo's mj_step alone with the
    initial torque held (what MuJoCo's physics costs without a controller); into ``report``."""
    step = Timing().step
    runtime = loop_options(RUNTIME_LOOP_STEPS * step, RUNTIME_LOOP_STEPS)
    folder, _ = cached_generation(spec)
    simulation.run(folder, spec.name, spec.nq, runtime)  # builds ctgen_sim once, outside the timing
    report.closed_loop["runtime"] = _best_rate(RUNTIME_LOOP_STEPS, lambda: simulation.run(
        folder, spec.name, spec.nq, runtime))
    long_run = loop_options(MUJOCO_LOOP_STEPS * step, MUJOCO_LOOP_STEPS)
    try:
        with mujoco_plant.prepared(spec, long_run) as plant:
            # builds ctgen_sim with MuJoCo once, outside the timing
            start = plant.run(with_value(plant.options, "timing.duration", step))
            report.closed_loop["mujoco"] = _best_rate(MUJOCO_LOOP_STEPS, plant.run)
    except (UsageError, SpecError, BuildError) as exc:  # no mujoco wheel, no libmujoco to link, a URDF it refuses
        report.closed_loop_note = f"not timed: {exc}"
        return
    mujoco, arm = plant.arm.mujoco, plant.arm
    data = mujoco.MjData(arm.model)

    def physics():
        # every repeat from the run's start (held long enough, the torque lets an arm fall
        # until MuJoCo calls its state unstable and resets it)
        mujoco.mj_resetData(arm.model, data)
        data.qpos[arm.qpos], data.qvel[arm.dofs] = start.block("q")[0], start.block("dq")[0]
        data.qfrc_applied[arm.dofs] = start.block("tau")[0]
        for _ in range(MUJOCO_LOOP_STEPS):
            mujoco.mj_step(arm.model, data)

    with mujoco_plant.collected_warnings(mujoco, []):  # not MuJoCo's stdout and MUJOCO_LOG.TXT
        report.closed_loop["mujoco physics"] = _best_rate(MUJOCO_LOOP_STEPS, physics)


def run(spec: RobotSpec, calls: int = 200000, generated_dir: Path | None = None,
        compare: bool = True, load=None, with_pinocchio_casadi: bool = False) -> BenchReport:
    """Build ``ctgen_bench`` for ``spec`` and time every function, with the comparisons above.

    Parameters
    ----------
    spec : RobotSpec
    calls : int
        Calls per timed repetition.
    generated_dir : Path, optional
        Generated code to time; generated into the build cache by default.
    compare : bool
        Also time the other formulation and Pinocchio (the closed loop in both plants is
        timed either way; MuJoCo needs a chain, not explicit dynamics).
    load : callable, optional
        Reloads the spec; when given, the time from spec to compiled C is measured too.
    with_pinocchio_casadi : bool
        Also time Pinocchio's own code generation route (``ctgen.bench.pinocchio_casadi``;
        the first build of its generator takes minutes and several GB of memory).
    """
    if with_pinocchio_casadi:  # before minutes of work, not after
        pinocchio_casadi.check_prerequisites(spec)
    folder, code = cached_generation(spec)
    if generated_dir is None:
        generated_dir = folder
    book = is_book_planar2(spec)
    figures, state = _run_bench(generated_dir, spec.name, calls, book, "regressor" in code.quantities)
    timed = {k: v for k, v in figures.items() if k.startswith(spec.name)}
    sized = [f.name for f in code.functions if f.name in timed]
    report = BenchReport(spec.name, calls, code.formulation, timed,
                         {f.name: f.instructions for f in code.functions}, source_sizes(generated_dir, sized))
    report.book_ns = figures.get("book_ct_planar2")
    report.book_generated_ns = figures.get("ct_pd_beside_book")
    report.book_difference = figures.get("book_vs_generated_max_abs_diff")
    # the objects ctgen_bench linked, from the cache
    objects = host.compile_objects(generated_dir, spec.name, [name[len(spec.name) + 1:] for name in sized],
                                    host.generated_object_flags({"CFLAGS": BENCH_CFLAGS}))
    report.object_bytes = object_sizes(dict(zip(sized, objects)))
    closed_loop_figures(spec, report)
    if with_pinocchio_casadi:
        report.pinocchio_casadi = pinocchio_casadi.compare(spec, calls, BENCH_CFLAGS,
                                                           ctgen_side)
    if not compare:
        return report
    other = "lagrange" if code.formulation == "newton-euler" else "newton-euler"
    other_dir, other_code = cached_generation(spec, GenerationOptions(formulation=other))
    other_figures = {}
    if sum(other_code.instructions.values()) <= OTHER_FORMULATION_TIMING_MAX:
        other_figures, _ = _run_bench(other_dir, spec.name, calls, False, False)
    for quantity in ("ct_pd", "id"):
        report.other_formulation[quantity] = (other_figures.get(f"{spec.name}_{quantity}"),
                                              other_code.instructions[quantity])
    lib = host.load_library(generated_dir, spec.name, ["ct_pd", "id_derivatives", "fd_derivatives",
                                                       *(["J"] if "J" in code.quantities else [])])
    id_at_u = lib["ct_pd"](state["q"], state["dq"], state["qdd"], state["dqr"], state["ddqr"], state["kp"], state["kv"])[0]
    if "J" in code.quantities:
        report.generated_J00 = float(lib["J"](state["q"])[0][0, 0])
    pinocchio_figures(spec, state, calls, report, id_at_u, lib)
    if load is not None:
        report.generation = generation_times(load)
    return report

