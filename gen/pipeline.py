"""The generation pipeline end to end: spec -> model -> derive -> lower -> functions -> emit."""

from __future__ import annotations

import hashlib
from pathlib import Path

import sympy as sp

from gen import derive, emit, functions, linearise, model
from gen.errors import SpecError
from gen.spec import RobotSpec

#: Arms up to this many joints whose inertia matrix comes out of sympy small (at most
#: SYMPY_MAX_OPS operations before simplification) are simplified entry by entry before
#: lowering: about a second for planar arms, and compact code. Every other arm is derived
#: with the same formulas directly in CasADi SX, where nothing is expanded: simplifying a
#: spatial 3-joint arm with tilted axes (M of 16000 operations) takes minutes.
SYMPY_MAX_JOINTS = 3
SYMPY_MAX_OPS = 1000


def raw_dynamics(spec: RobotSpec) -> derive.Dynamics:
    """The dynamics in sympy: of a chain by Lagrange, or of an explicit model as written."""
    if spec.explicit is not None:
        from gen import explicit

        return explicit.dynamics(spec.explicit, tuple(spec.symbols.values()))
    return derive.lagrange(model.chain_from_spec(spec), tuple(spec.symbols.values()))


def is_small(dyn: derive.Dynamics) -> bool:
    """Whether sympy can afford to simplify ``dyn`` (see SYMPY_MAX_OPS)."""
    return dyn.nq <= SYMPY_MAX_JOINTS and sum(sp.count_ops(e) for e in dyn.M) <= SYMPY_MAX_OPS


def dynamics(spec: RobotSpec) -> derive.Dynamics:
    """The sympy dynamics of ``spec``, simplified entry by entry when small."""
    dyn = raw_dynamics(spec)
    return derive.simplified(dyn) if is_small(dyn) else dyn


def symbolic_model(spec: RobotSpec, symbolic_parameters: bool = False,
                   control_law: str = functions.DEFAULT_CONTROL_LAW) -> functions.SymbolicModel:
    """The lowered dynamics: through sympy for small arms and explicit models, directly in
    SX for large chains.

    Parameters
    ----------
    spec : RobotSpec
    symbolic_parameters : bool
        Keep the spec's parameters as the runtime input p.
    control_law : {"auto", "newton-euler", "lagrange"}
        Formulation of id, ct_pd and N; an explicit model has no chain, so no Newton-Euler
        form, and uses Lagrange's.
    """
    if spec.explicit is not None:
        return functions.symbolic_model(dynamics(spec), None, spec, symbolic_parameters, "lagrange")
    chain = model.chain_from_spec(spec)
    if spec.nq <= SYMPY_MAX_JOINTS:
        dyn = dynamics(spec)
        if is_small(dyn):
            return functions.symbolic_model(dyn, chain, spec, symbolic_parameters, control_law)
    return functions.symbolic_model_sx(chain, spec, symbolic_parameters, control_law)


def model_error_model(spec: RobotSpec) -> tuple[RobotSpec, functions.SymbolicModel]:
    """The spec with the model-error scales of gen/model_error.py appended to its
    parameters, and its lowered dynamics with the scales applied (parameters symbolic).

    The scales multiply entries of sympy's M and N, so the Lagrange formulation is used
    and the arm must be small enough for sympy.
    """
    from gen.model_error import with_model_error

    dyn = dynamics(spec)
    if not is_small(dyn):
        raise SpecError(spec.source, "", "--model-error scales the entries of sympy's M and N and "
                                         f"needs a small arm (at most {SYMPY_MAX_JOINTS} joints)")
    extended, scaled = with_model_error(spec, dyn)
    chain = None if spec.explicit is not None else model.chain_from_spec(spec)
    return extended, functions.symbolic_model(scaled, chain, extended, True, "lagrange")


def regenerate_command(spec: RobotSpec, reference: str, symbolic_parameters: bool,
                       control_law: str = functions.DEFAULT_CONTROL_LAW, model_error: bool = False) -> str:
    """The command line a banner records; built-in names and file names, never full paths."""
    target = spec.name if spec.source.endswith("(built-in)") else Path(reference).name
    flags = "".join(f" {option}" for option in spec.load_options)
    flags += " --symbolic-params" if symbolic_parameters else ""
    flags += " --model-error" if model_error else ""
    flags += f" --control-law {control_law}" if control_law != functions.DEFAULT_CONTROL_LAW else ""
    return f"ctgen generate {target} --name {spec.name}{flags}"


def generated_sources(spec: RobotSpec, reference: str, symbolic_parameters: bool = False,
                      control_law: str = functions.DEFAULT_CONTROL_LAW,
                      model_error: bool = False) -> emit.GeneratedSources:
    """Derive, lower and emit the C sources for ``spec`` (nothing is written)."""
    command = regenerate_command(spec, reference, symbolic_parameters or model_error, control_law, model_error)
    if model_error:
        spec, symbolic = model_error_model(spec)
    else:
        symbolic = symbolic_model(spec, symbolic_parameters, control_law)
    return emit.sources(
        spec,
        functions.function_set(symbolic) + linearise.function_set(symbolic),
        symbolic.parameter_names,
        command,
    )


def generator_digest() -> str:
    """SHA-256 of the generator's own sources, so a changed generator never reuses old output."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()


def cached_generated_dir(spec: RobotSpec, reference: str, symbolic_parameters: bool = False,
                         control_law: str = functions.DEFAULT_CONTROL_LAW, model_error: bool = False) -> Path:
    """Generate ``spec`` into the build cache (once per spec, options and generator sources)."""
    import casadi

    import gen
    from gen.build import cache_dir

    key = hashlib.sha256(
        f"{spec.digest} {spec.name} {symbolic_parameters} {control_law} {model_error} {gen.__version__} "
        f"{casadi.__version__} {sp.__version__} {generator_digest()}".encode()
    ).hexdigest()[:20]
    folder = cache_dir() / "generated" / key
    if not (folder / f"{spec.name}.h").exists():
        generated_sources(spec, reference, symbolic_parameters, control_law, model_error).write(folder)
    return folder
