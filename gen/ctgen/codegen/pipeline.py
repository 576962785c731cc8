"""Codegen, pipeline: a spec and one GenerationOptions value in, the generated code and
what is known about it (formulation, instruction counts, parameters, work sizes) out.

spec -> :func:`ctgen.dynamics.symbolic.derive` (once) -> symbolic models -> the function
set (dynamics, control laws, linearisation) -> :func:`ctgen.codegen.emit.sources`.
Nothing is written until :meth:`GeneratedCode.write`.
"""

from __future__ import annotations

import re
import shlex
from dataclasses import asdict, dataclass, field
from pathlib import Path

from ctgen.codegen import dynamics_derivatives, emit, functions, integration, kinematics, laws, linearise, regressor
from ctgen.codegen.ports import GeneratedFunction, Port, operation_count
from ctgen.common.errors import SpecError, UsageError
from ctgen.common.files import write_folder
from ctgen.dynamics.inertial_parameters import is_urdf_arm, with_inertial_parameters
from ctgen.dynamics.symbolic import FORMULATIONS, SymbolicModel, derive, symbolic_models
from ctgen.spec.explicit import definiteness_problem
from ctgen.spec.types import RobotSpec

#: ``auto`` takes the formulation smaller (in SX instructions, i.e. operations in the C) in
#: most of M, N and ct_pd (:func:`smaller_in_most`): the simplified Lagrange closed form
#: for small arms (planar2: M 11 against 12, N 26 against 28), the recursive algorithms,
#: whose graphs grow as O(n) (RNEA) and O(n^2) (CRBA) rather than O(n^3), for real arms
#: (Panda ct_pd: 918 against 23975). The whole formulation goes with it, one per generated
#: folder. ``ctgen bench`` times both.
AUTO = "auto"
FORMULATION_CHOICES = (AUTO, *FORMULATIONS)


@dataclass(frozen=True)
class GenerationOptions:
    """Everything besides the spec that decides the generated code.

    Attributes
    ----------
    symbolic_parameters : bool
        Keep the spec's parameters as the runtime input ``p`` (last input of every
        function) instead of compiling the numbers in.
    formulation : {"auto", "newton-euler", "lagrange"}
        How ``id``, ``ct_pd`` and ``N`` are computed; ``auto`` (default) takes the one
        with fewer operations.
    model_error : bool
        Append model-error scales ``mc_ij``, ``nc_i`` (nominal 1) to ``p``, for
        mismatched controllers; implies ``symbolic_parameters``.
    frames : tuple of str
        Frames besides the tip to emit ``fk_<frame>``, ``J_<frame>``, ``Jdot_dq_<frame>``
        for (``--frame``), duplicates dropped, in the order given.
    """

    symbolic_parameters: bool = False
    formulation: str = AUTO
    model_error: bool = False
    frames: tuple = ()

    def __post_init__(self):
        # a manifest gives a list; one spelling per meaning (and per cache entry)
        object.__setattr__(self, "frames", tuple(dict.fromkeys(self.frames)))
        if self.formulation not in FORMULATION_CHOICES:
            raise ValueError(f"formulation must be one of {', '.join(FORMULATION_CHOICES)}, "
                             f"got {self.formulation!r}")
        if self.model_error and not self.symbolic_parameters:
            # the scales are entries of p: one value for one meaning (and one cache entry)
            object.__setattr__(self, "symbolic_parameters", True)

    def flags(self) -> tuple[str, ...]:
        """The ``ctgen generate`` options that give these options."""
        out = ("--symbolic-params",) if self.symbolic_parameters else ()
        out += ("--model-error",) if self.model_error else ()
        out += ("--formulation", self.formulation) if self.formulation != AUTO else ()
        return out + tuple(part for frame in self.frames for part in ("--frame", frame))


@dataclass(frozen=True)
class FunctionInfo:
    """One generated function as data: name, ports, size and work.

    Attributes
    ----------
    quantity : str
        ``M``, ``ct_pd``, ...; the C name is ``<robot>_<quantity>``.
    name : str
    inputs, outputs : tuple of Port
    instructions : int
        SX instructions (about the operations in the C).
    work : dict
        CasADi's work sizes ``{"arg", "res", "iw", "w"}``.
    """

    quantity: str
    name: str
    inputs: tuple
    outputs: tuple
    instructions: int
    work: dict


#: Name of the data file the build cache keeps beside generated code (:meth:`GeneratedCode.manifest`).
MANIFEST = "ctgen-generation.json"
# The banner line that names the spec a generated file came from (C and CMake comments).
_SPEC_LINE = re.compile(r"^(?: \*|#) Spec: (?P<source>.*), sha256 (?P<digest>[0-9a-f]{64})$", re.MULTILINE)


@dataclass(frozen=True)
class GeneratedCode:
    """What :func:`generate` produced for one spec and one GenerationOptions.

    Attributes
    ----------
    robot : str
    spec_digest : str
    spec_source : str
        The spec's file name as the banner records it (``banner_source``).
    options : GenerationOptions
    formulation : {"newton-euler", "lagrange"}
        The formulation chosen (``auto`` resolved).
    parameters : tuple of (str, float)
        Entries of ``p`` with nominal values, in order; empty when compiled in.
    functions : tuple of FunctionInfo
        In header order.
    files : dict of str to str
        File name -> text (empty when rebuilt from a manifest).
    """

    robot: str
    spec_digest: str
    spec_source: str
    options: GenerationOptions
    formulation: str
    parameters: tuple
    functions: tuple
    files: dict = field(default_factory=dict, compare=False)

    @property
    def parameter_names(self) -> tuple[str, ...]:
        return tuple(name for name, _ in self.parameters)

    @property
    def quantities(self) -> tuple[str, ...]:
        return tuple(f.quantity for f in self.functions)

    @property
    def instructions(self) -> dict:
        """``{quantity: SX instructions}``."""
        return {f.quantity: f.instructions for f in self.functions}

    def function(self, quantity: str) -> FunctionInfo:
        for info in self.functions:
            if info.quantity == quantity:
                return info
        raise KeyError(quantity)

    def write(self, folder: Path | str, force: bool = False) -> list[Path]:
        """Write every file into ``folder`` atomically; return the paths.

        Raises
        ------
        UsageError
            Unless ``force``: if a file this would replace was generated from another spec
            (another spec digest) or not by ctgen (see :func:`check_overwrite`).
        """
        folder = Path(folder)
        stale = stale_sources(folder, self.robot, self.files)
        if not force:
            check_overwrite(folder, [*self.files, *stale], self.spec_digest, self.spec_source)
        return write_folder(folder, self.files, drop=stale)

    def manifest(self) -> dict:
        """Everything but the file texts, as JSON-ready data (see :func:`from_manifest`)."""
        data = asdict(self)
        data.pop("files")
        return data


def from_manifest(data: dict) -> GeneratedCode:
    """The GeneratedCode of :meth:`GeneratedCode.manifest`, without file texts."""
    infos = tuple(FunctionInfo(f["quantity"], f["name"], tuple(Port(**p) for p in f["inputs"]),
                               tuple(Port(**p) for p in f["outputs"]), f["instructions"], f["work"])
                  for f in data["functions"])
    return GeneratedCode(data["robot"], data["spec_digest"], data["spec_source"], GenerationOptions(**data["options"]),
                         data["formulation"], tuple(tuple(p) for p in data["parameters"]), infos)


def generated_file_names(robot: str) -> tuple[str, ...]:
    """The files :func:`generate` writes for ``robot`` whatever its functions, the header
    and the CMakeLists.txt (the sources are ``<robot>_<quantity>.c``, one per function)."""
    return (f"{robot}.h", "CMakeLists.txt")


def _banner_spec(path: Path):
    """The banner's Spec line of a file (a match with ``source`` and ``digest``), None
    when it has none; UsageError when it cannot be read."""
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            head = handle.read(4000)
    except OSError as exc:
        raise UsageError(f"{path}: cannot read it to check what it is ({exc.strerror})") from None
    return _SPEC_LINE.search(head)


def stale_sources(folder: Path, robot: str, files) -> list[str]:
    """C sources of ``robot`` in ``folder`` that ctgen generated and ``files`` no longer
    has (a function dropped, or the single ``<robot>.c`` of the one-file layout): removed
    when the new set is written, so no build picks up a function the header does not
    declare. Files without ctgen's banner are never touched."""
    folder = Path(folder)
    if not folder.is_dir():
        return []
    # the name is an identifier: no glob wildcards
    candidates = sorted(folder.glob(f"{robot}_*.c")) + [folder / f"{robot}.c"]
    return [p.name for p in candidates if p.name not in files and p.is_file() and _banner_spec(p) is not None]


def check_overwrite(folder: Path, names, digest: str, source: str) -> None:
    """UsageError unless each file of ``names`` (what ``generate`` would write into
    ``folder``) is absent or was generated by ctgen from this spec: the same contents
    (sha256 ``digest``) or the same file (``source``, the banner's file name: an edited
    spec regenerated in place).

    So a spec of another file never replaces code generated from a different one (such as
    a copy named like a built-in robot over the committed ``generated/<robot>/``). It runs
    before any work, so that a refusal costs nothing, and again when writing.
    """
    for name in names:
        path = Path(folder) / name
        if not path.exists():
            continue
        found = _banner_spec(path)
        if found is None:
            raise UsageError(f"{path}: exists and was not generated by ctgen; refusing to overwrite "
                             "it (pass --force to replace it)")
        if found.group("digest") != digest and found.group("source") != source:
            raise UsageError(f"{folder}: holds code generated from another spec ({found.group('source')}, sha256 "
                             f"{found.group('digest')[:12]}...; this is {source}, {digest[:12]}...); refusing to "
                             "overwrite it (pass --force, or choose another folder with -o)")


def function_set(model: SymbolicModel, frames: tuple = ()) -> list[GeneratedFunction]:
    """Every function ctgen emits for one robot, in header order: the dynamics, their
    derivatives and one integration step, the kinematics of the tip and of ``frames``,
    the control laws of the catalog, then the linearised closed loop and the regressors
    (of a chain; an explicit-dynamics model has none)."""
    fd = functions.forward_dynamics_function(model)
    partials = dynamics_derivatives.id_partials(model)  # shared by id's and fd's derivatives
    fd_derivatives = dynamics_derivatives.fd_derivatives_function(model, fd, partials)
    return [
        functions.inertia_matrix_function(model),
        functions.nonlinear_terms_function(model),
        functions.gravity_function(model),
        functions.coriolis_function(model),
        fd,
        functions.inverse_dynamics_function(model),
        *functions.nonlinear_jacobian_functions(model),
        dynamics_derivatives.id_derivatives_function(model, partials),
        fd_derivatives,
        integration.step_function(model, fd),
        integration.step_jacobian_function(model, fd, fd_derivatives),
        *kinematics.kinematics_functions(model, frames),
        *laws.law_functions(model),
        *linearise.linearisation_functions(model),
        *regressor.regressor_functions(model),
    ]


def law_size(model: SymbolicModel) -> int:
    """SX instructions of the model's ct_pd."""
    return laws.law_function(model, laws.law("ct_pd")).function.n_instructions()


#: What ``auto`` compares, cheapest first (:func:`smaller_in_most`); M and N counted as a
#: header counts them (:meth:`ctgen.dynamics.algebra.CasadiAlgebra.instructions`).
CORE_MEASURES = (lambda m: m.algebra.instructions(m.M), lambda m: m.algebra.instructions(m.N), law_size)


def core_sizes(model: SymbolicModel) -> tuple[int, ...]:
    """SX instructions of the model's M, N and ct_pd, the figures ``auto`` compares."""
    return tuple(measure(model) for measure in CORE_MEASURES)


def smaller_in_most(candidates: list[SymbolicModel]) -> SymbolicModel:
    """The candidate smaller than the other in at least two of M, N and ct_pd
    (:func:`core_sizes`, measured only until two agree); the first when neither is. A
    majority and not one figure, since the two formulations can come within a few
    instructions: planar2's ct_pd is 57 by Newton-Euler against Lagrange's 60, but its M
    12 against 11 and N 28 against 26, and Lagrange is the smaller in most of the rest
    too (fd, dMu_dq, lin_F)."""
    first, second = candidates
    wins = [0, 0]
    for measure in CORE_MEASURES:
        a, b = measure(first), measure(second)
        wins[0] += a < b
        wins[1] += b < a
        if max(wins) == 2:
            break
    return second if wins[1] == 2 else first


def symbolic_model(spec: RobotSpec, options: GenerationOptions = GenerationOptions()) -> SymbolicModel:
    """The lowered dynamics ``generate`` would emit, ``auto`` resolved (derived once)."""
    wanted = FORMULATIONS if options.formulation == AUTO else (options.formulation,)
    candidates = symbolic_models(derive(spec), options.symbolic_parameters, options.model_error, wanted)
    return smaller_in_most(candidates) if len(candidates) > 1 else candidates[0]


def regenerate_command(spec: RobotSpec, options: GenerationOptions) -> str:
    """The command line a banner records; built-in names and file names, never full paths."""
    flags = "".join(f" {option}" for option in (*spec.load_options, *options.flags()))
    return f"ctgen generate {shlex.quote(Path(spec.reference).name)} --name {spec.name}{flags}"


@dataclass(frozen=True)
class LoweredFunctions:
    """The first half of :func:`generate`: the derived model and its function set in SX,
    before any C exists (``ctgen bench`` times the halves apart)."""

    model: SymbolicModel
    functions: list


def lower_functions(spec: RobotSpec, options: GenerationOptions = GenerationOptions()) -> LoweredFunctions:
    """Derive ``spec`` and build every function to emit (the derive stage of :func:`generate`).

    Raises
    ------
    SpecError
        For an explicit model whose inertia matrix is not positive definite
        (ctgen.spec.explicit.definiteness_problem), a frame that cannot be emitted.
    """
    if spec.explicit is not None:
        problem = definiteness_problem(spec.explicit, spec.parameter_values)
        if problem:
            raise SpecError(spec.source, *problem)
    kinematics.check_frames(spec, options.frames)
    model = symbolic_model(spec, options)
    return LoweredFunctions(model, function_set(model, options.frames))


def emit_code(spec: RobotSpec, options: GenerationOptions, lowered: LoweredFunctions) -> GeneratedCode:
    """CasADi's C of ``lowered`` and ctgen's header and CMakeLists.txt around it, as data
    (the emit stage of :func:`generate`)."""
    model, generated = lowered.model, lowered.functions
    parameters = tuple(zip(model.parameter_names, model.parameter_nominal))
    emitted = emit.sources(spec, generated, parameters, regenerate_command(spec, options))
    infos = tuple(FunctionInfo(f.quantity, f.function.name(), f.inputs, f.outputs,
                               operation_count(f.function), emitted.work[f.quantity]) for f in generated)
    return GeneratedCode(spec.name, spec.digest, emit.banner_source(spec), options, model.formulation, parameters,
                         infos, emitted.files)


def generation_spec(spec: RobotSpec, options: GenerationOptions) -> RobotSpec:
    """The spec ``ctgen generate`` and the Python API generate from: ``spec``, or under
    symbolic parameters a URDF arm with its inertial numbers (theta) as parameters, so its
    ``p`` is not empty (:mod:`ctgen.dynamics.inertial_parameters`). The closed loop, the
    robustness analysis and the other internal users generate from the spec they build."""
    if options.symbolic_parameters and is_urdf_arm(spec):
        return with_inertial_parameters(spec)
    return spec


def generate(spec: RobotSpec, options: GenerationOptions = GenerationOptions()) -> GeneratedCode:
    """Derive, lower and emit the C of ``spec`` (nothing is written).

    Parameters
    ----------
    spec : RobotSpec
        From :func:`ctgen.spec.load`.
    options : GenerationOptions

    Returns
    -------
    GeneratedCode
        The files' texts and, as data, the formulation chosen, the parameters and every
        function's ports, instruction count and work sizes.
    """
    return emit_code(spec, options, lower_functions(spec, options))
