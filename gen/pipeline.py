"""The generation pipeline end to end: spec -> model -> derive -> lower -> functions -> emit."""

from __future__ import annotations

from pathlib import Path

import sympy as sp

from gen import derive, emit, functions, model
from gen.spec import RobotSpec

#: Arms up to this many joints whose inertia matrix comes out of sympy small (at most
#: SYMPY_MAX_OPS operations before simplification) are simplified entry by entry before
#: lowering: about a second for planar arms, and compact code. Every other arm is derived
#: with the same formulas directly in CasADi SX, where nothing is expanded: simplifying a
#: spatial 3-joint arm with tilted axes (M of 16000 operations) takes minutes.
SYMPY_MAX_JOINTS = 3
SYMPY_MAX_OPS = 1000


def symbolic_model(spec: RobotSpec, symbolic_parameters: bool = False,
                   control_law: str = functions.DEFAULT_CONTROL_LAW) -> functions.SymbolicModel:
    """The lowered dynamics: through sympy for small arms, directly in SX for large ones."""
    chain = model.chain_from_spec(spec)
    if spec.nq <= SYMPY_MAX_JOINTS:
        raw = derive.lagrange(chain, tuple(spec.symbols.values()))
        if sum(sp.count_ops(e) for e in raw.M) <= SYMPY_MAX_OPS:
            return functions.symbolic_model(derive.simplified(raw), chain, spec, symbolic_parameters, control_law)
    return functions.symbolic_model_sx(chain, spec, symbolic_parameters, control_law)


def regenerate_command(spec: RobotSpec, reference: str, symbolic_parameters: bool,
                       control_law: str = functions.DEFAULT_CONTROL_LAW) -> str:
    """The command line a banner records; built-in names and file names, never full paths."""
    target = spec.name if spec.source.endswith("(built-in)") else Path(reference).name
    flags = "".join(f" {option}" for option in spec.load_options)
    flags += " --symbolic-params" if symbolic_parameters else ""
    flags += f" --control-law {control_law}" if control_law != functions.DEFAULT_CONTROL_LAW else ""
    return f"ctgen generate {target} --name {spec.name}{flags}"


def generated_sources(spec: RobotSpec, reference: str, symbolic_parameters: bool = False,
                      control_law: str = functions.DEFAULT_CONTROL_LAW) -> emit.GeneratedSources:
    """Derive, lower and emit the C sources for ``spec`` (nothing is written)."""
    symbolic = symbolic_model(spec, symbolic_parameters, control_law)
    return emit.sources(
        spec,
        functions.function_set(symbolic),
        symbolic.parameter_names,
        regenerate_command(spec, reference, symbolic_parameters, control_law),
    )


def generator_digest() -> str:
    """SHA-256 of the generator's own sources, so a changed generator never reuses old output."""
    import hashlib

    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode() + path.read_bytes())
    return h.hexdigest()


def cached_generated_dir(spec: RobotSpec, reference: str, symbolic_parameters: bool = False,
                         control_law: str = functions.DEFAULT_CONTROL_LAW) -> Path:
    """Generate ``spec`` into the build cache (once per spec, options and tool versions)."""
    import hashlib

    import casadi
    import sympy

    import gen
    from gen.build import cache_dir

    key = hashlib.sha256(
        f"{spec.digest} {spec.name} {symbolic_parameters} {control_law} {gen.__version__} "
        f"{casadi.__version__} {sympy.__version__} {generator_digest()}".encode()
    ).hexdigest()[:20]
    folder = cache_dir() / "generated" / key
    if not (folder / f"{spec.name}.h").exists():
        generated_sources(spec, reference, symbolic_parameters, control_law).write(folder)
    return folder
