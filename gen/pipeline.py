"""The generation pipeline end to end: spec -> model -> derive -> lower -> functions -> emit."""

from __future__ import annotations

from pathlib import Path

from gen import derive, emit, functions, linearise, model
from gen.spec import RobotSpec

#: Arms up to this many joints get entry-wise trigonometric simplification before
#: lowering: it costs about a second for 2-3 joints and gives compact code, while for
#: longer chains it is slow and sharing subexpressions already does the work.
SIMPLIFY_MAX_JOINTS = 3


def dynamics(spec: RobotSpec) -> derive.Dynamics:
    """Lagrange dynamics of ``spec`` (or its explicit model), simplified when the arm is small."""
    dyn = raw_dynamics(spec)
    return derive.simplified(dyn) if spec.nq <= SIMPLIFY_MAX_JOINTS else dyn


def raw_dynamics(spec: RobotSpec) -> derive.Dynamics:
    """The dynamics of a chain by Lagrange, or of an explicit model as written."""
    if spec.explicit is not None:
        from gen import explicit

        return explicit.dynamics(spec.explicit, tuple(spec.symbols.values()))
    return derive.lagrange(model.chain_from_spec(spec), tuple(spec.symbols.values()))


def regenerate_command(spec: RobotSpec, reference: str, symbolic_parameters: bool, model_error: bool = False) -> str:
    """The command line a banner records; built-in names and file names, never full paths."""
    target = spec.name if spec.source.endswith("(built-in)") else Path(reference).name
    flags = " --symbolic-params" if symbolic_parameters else ""
    flags += " --model-error" if model_error else ""
    return f"ctgen generate {target} --name {spec.name}{flags}"


def generated_sources(spec: RobotSpec, reference: str, symbolic_parameters: bool = False,
                      model_error: bool = False) -> emit.GeneratedSources:
    """Derive, lower and emit the C sources for ``spec`` (nothing is written).

    ``model_error`` appends the scale parameters of gen/model_error.py and implies
    ``symbolic_parameters``.
    """
    dyn = dynamics(spec)
    command = regenerate_command(spec, reference, symbolic_parameters or model_error, model_error)
    if model_error:
        from gen.model_error import with_model_error

        spec, dyn = with_model_error(spec, dyn)
        symbolic_parameters = True
    symbolic = functions.symbolic_model(dyn, spec, symbolic_parameters)
    return emit.sources(
        spec,
        functions.function_set(symbolic) + linearise.function_set(symbolic),
        symbolic.parameter_names,
        command,
    )


def cached_generated_dir(spec: RobotSpec, reference: str, symbolic_parameters: bool = False,
                         model_error: bool = False) -> Path:
    """Generate ``spec`` into the build cache (once per spec, options and tool versions)."""
    import hashlib

    import casadi
    import sympy

    import gen
    from gen.build import cache_dir

    # The generator's own source is part of the key: a changed function set must not be
    # served from a cache filled by an older checkout of the same version.
    generator = hashlib.sha256()
    for source in sorted(Path(gen.__file__).parent.glob("*.py")):
        generator.update(source.read_bytes())
    key = hashlib.sha256(
        f"{spec.digest} {spec.name} {symbolic_parameters} {model_error} {gen.__version__} "
        f"{casadi.__version__} {sympy.__version__} {generator.hexdigest()}".encode()
    ).hexdigest()[:20]
    folder = cache_dir() / "generated" / key
    if not (folder / f"{spec.name}.h").exists():
        generated_sources(spec, reference, symbolic_parameters, model_error).write(folder)
    return folder
