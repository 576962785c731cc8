"""Dynamics, symbolic: the one place that decides sympy or SX, derives a spec once and
returns its dynamics as CasADi SX expressions, ready for code generation.

Small arms (at most SYMPY_MAX_JOINTS joints whose sympy M has at most SYMPY_MAX_OPS
operations) and explicit-dynamics specs are derived in sympy, simplified entry by entry
and lowered to SX: about a second for planar arms, and compact code. Every other chain is
derived with the same formulas directly in SX (:class:`~ctgen.dynamics.algebra.CasadiAlgebra`),
where nothing is expanded: simplifying a spatial 3-joint arm with tilted axes (M of 16000
operations) would take minutes, and lowering its unsimplified sympy form gives larger C
than the SX derivation (C 1985 SX instructions against 766). Which way a chain of up to
SYMPY_MAX_JOINTS joints goes is decided by the size of its sympy M, the derivation's first
step (0.4 s of the spatial arm's 2 s): a small M is carried on to C, G and F, a large one
is the only thing computed twice.

Two formulations can be built on one derivation (:data:`FORMULATIONS`,
:func:`formulation_terms`):

- ``newton-euler``, the recursive algorithms in joint frames: M by the composite-rigid-body
  algorithm (:mod:`ctgen.dynamics.crba`, O(n^2)), id, N and G by recursive Newton-Euler
  (O(n)), C = 1/2 dV/d(dq) by AD of it; everything code generation derives from M and N
  (fd, whose ABA alternative is :mod:`ctgen.dynamics.aba`, the Jacobians, the linearised
  closed loop) is then built on these. A small arm's sympy C and G are kept (they are
  already compact). Model-error scales act on the lowered M, C, G and N of either
  formulation (:mod:`ctgen.dynamics.model_error`).
- ``lagrange``: M, C, G and N of Lagrange's equations, id = N + M a.

Choosing between them is code generation's business
(:func:`ctgen.codegen.pipeline.symbolic_model`: the one smaller in most of M, N and ct_pd),
one formulation per generated folder. Where the numbers are compiled in, the recursive
algorithms run on the regrouped parameters of :mod:`ctgen.dynamics.regroup` (the same
torques from fewer non-zero parameters: UR5 id 545 -> 420 SX instructions); ``ctgen bench``
and the headers print the counts.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import sympy as sp

from ctgen.common.errors import UsageError
from ctgen.dynamics import crba, newton_euler
from ctgen.dynamics import explicit as explicit_dynamics
from ctgen.dynamics.algebra import CasadiAlgebra, SympyAlgebra
from ctgen.dynamics.chain import Chain, chain_from_spec
from ctgen.dynamics.lagrange import Dynamics, lagrange, link_inertia, simplified
from ctgen.dynamics.lower import fewer_trig_calls, lower_matrices
from ctgen.dynamics.model_error import scale_matrices, scaled_terms, with_scale_parameters
from ctgen.dynamics.regroup import regrouped_bodies
from ctgen.spec.types import RobotSpec

#: Arms up to this many joints are derived in sympy first (see the module docstring).
SYMPY_MAX_JOINTS = 3
#: ... and simplified when their M has at most this many operations (sympy count_ops).
SYMPY_MAX_OPS = 1000
#: ``ctgen derive`` prints arms whose sympy M has at most this many operations: a spatial
#: 3-joint arm (16000) prints in seconds, a Puma 560 (110000) would take sympy hours.
DISPLAY_MAX_OPS = 50000

#: Formulations of ``id``, ``ct_pd`` and ``N``: recursive Newton-Euler, or M a + N from the
#: Lagrange expressions.
FORMULATIONS = ("newton-euler", "lagrange")


@dataclass(frozen=True)
class Derivation:
    """A spec derived once.

    Attributes
    ----------
    spec : RobotSpec
    chain : Chain or None
        The kinematic chain; None for an explicit-dynamics spec.
    sympy : Dynamics or None
        The sympy dynamics, simplified when small; None when the chain is derived in SX.
        An explicit model is always in sympy, simplified only when small.
    simplified : bool
        Whether ``sympy`` was simplified (small enough, see SYMPY_MAX_OPS).
    """

    spec: RobotSpec
    chain: Chain | None
    sympy: Dynamics | None
    simplified: bool


@dataclass(frozen=True)
class SymbolicModel:
    """The lowered dynamics: SX inputs and the SX expressions of M, C, G and N.

    Attributes
    ----------
    robot : str
    q, dq : casadi.SX, shape (n, 1)
    p : casadi.SX or None
        The runtime parameter vector, or None when the numbers are compiled in.
    parameter_names : tuple of str
        Names of the entries of p, in order (empty when p is None).
    parameter_nominal : tuple of float
        Their nominal values (the spec's, and 1 for model-error scales).
    M, C : casadi.SX, shape (n, n)
        Inertia matrix and Christoffel Coriolis matrix.
    G : casadi.SX, shape (n, 1)
    N : casadi.SX, shape (n, 1)
        By the model's formulation.
    inverse_dynamics : callable
        SX acceleration (n, 1) -> SX torque M a + N, by the formulation.
    formulation : {"newton-euler", "lagrange"}
    chain : Chain or None
        The chain behind it (None for explicit dynamics), for further chain algorithms.
    algebra : CasadiAlgebra
        Lowers the chain's constants with the same parameter bindings.
    nominal_values : dict
        The spec's parameter symbols with their nominal numbers (whether or not they are
        entries of p), for numerical work at the nominal arm (base parameters).
    inertia_method : {"crba", "lagrange"}
        How M was built (:func:`formulation_terms`).
    scaled : bool
        Whether M, C, G and N carry the model-error scales of p (then id is M a + N, and
        no recursive algorithm may bypass M and N).
    standard : list of Standard or None
        The bodies' parameters the recursive algorithms run on: the regrouped ones where the
        numbers are compiled in (:func:`ctgen.dynamics.regroup.regrouped_bodies`), None for
        the chain's own (with p, or for a model without the recursion).
    """

    robot: str
    q: ca.SX
    dq: ca.SX
    p: ca.SX | None
    parameter_names: tuple
    parameter_nominal: tuple
    M: ca.SX
    C: ca.SX
    G: ca.SX
    N: ca.SX
    inverse_dynamics: Callable
    formulation: str
    chain: Chain | None
    algebra: CasadiAlgebra
    nominal_values: dict
    inertia_method: str
    scaled: bool = False
    standard: list | None = None

    @property
    def nq(self) -> int:
        return self.q.shape[0]


def sympy_dynamics(spec: RobotSpec) -> Dynamics:
    """The dynamics in sympy, unsimplified: of a chain by Lagrange, of an explicit model as written."""
    if spec.explicit is not None:
        return explicit_dynamics.dynamics(spec.explicit, tuple(spec.symbols.values()))
    return lagrange(chain_from_spec(spec), tuple(spec.symbols.values()))


def operation_count(M: sp.Matrix, limit: int | None = None) -> int:
    """Operations in the entries of a sympy matrix (sympy's count_ops, summed), the size
    measure; with ``limit``, counted entry by entry and stopped as soon as the sum exceeds it
    (then a lower bound: counting all of the Panda's M takes 6 s, and its first entries
    already exceed any limit a symbolic route can afford)."""
    total = 0
    for entry in M:
        total += sp.count_ops(entry)
        if limit is not None and total > limit:
            break
    return total


def is_small_inertia(M: sp.Matrix) -> bool:
    """Whether sympy can afford to simplify dynamics with this M (see SYMPY_MAX_OPS)."""
    return M.shape[0] <= SYMPY_MAX_JOINTS and operation_count(M) <= SYMPY_MAX_OPS


def _sympy_first_step(chain: Chain) -> tuple[SympyAlgebra, tuple]:
    """The sympy algebra of ``chain`` and the Lagrange derivation's first step in it (the
    links and M), which decides how the derivation goes on."""
    algebra = SympyAlgebra(chain.nq)
    return algebra, link_inertia(chain, algebra)


def display_dynamics(spec: RobotSpec) -> Dynamics:
    """The sympy dynamics of a spec small enough to print, simplified when small
    (``ctgen derive``).

    Raises
    ------
    UsageError
        When M alone has more than DISPLAY_MAX_OPS operations: its Christoffel symbols
        would take sympy hours and the print would be unreadable.
    """
    if spec.explicit is not None:
        dyn = sympy_dynamics(spec)
    else:
        chain = chain_from_spec(spec)
        algebra, first_step = _sympy_first_step(chain)
        size = operation_count(first_step[1])
        if size > DISPLAY_MAX_OPS:
            raise UsageError(f"{spec.source}: M alone has {size} operations in sympy (at most {DISPLAY_MAX_OPS} "
                             "are printed); ctgen bench gives the size of the generated code instead")
        dyn = lagrange(chain, tuple(spec.symbols.values()), algebra, first_step)
    return simplified(dyn) if is_small_inertia(dyn.M) else dyn


def derive(spec: RobotSpec) -> Derivation:
    """Derive ``spec`` once, in sympy or in SX (module docstring)."""
    if spec.explicit is not None:
        dyn = sympy_dynamics(spec)
        small = is_small_inertia(dyn.M)
        return Derivation(spec, None, simplified(dyn) if small else dyn, small)
    chain = chain_from_spec(spec)
    if spec.nq > SYMPY_MAX_JOINTS:
        return Derivation(spec, chain, None, False)
    algebra, first_step = _sympy_first_step(chain)
    if not is_small_inertia(first_step[1]):
        return Derivation(spec, chain, None, False)
    dyn = lagrange(chain, tuple(spec.symbols.values()), algebra, first_step)
    return Derivation(spec, chain, simplified(dyn), True)


def _inputs(parameters: tuple, symbols: dict, n: int, symbolic_parameters: bool):
    """SX inputs q, dq, p, the names and nominal values of p's entries, and each parameter
    symbol's binding (an entry of p, or its number)."""
    q = ca.SX.sym("q", n)
    dq = ca.SX.sym("dq", n)
    if symbolic_parameters and parameters:
        p = ca.SX.sym("p", len(parameters))
        bindings = {symbols[name]: p[i] for i, (name, _) in enumerate(parameters)}
        return q, dq, p, tuple(k for k, _ in parameters), tuple(v for _, v in parameters), bindings
    return q, dq, None, (), (), {symbols[name]: value for name, value in parameters}


def _model(spec, chain, algebra, p, names, nominal, terms, formulation: str, standard: list | None,
           scales: ca.SX | None) -> SymbolicModel:
    """One formulation's model from its M, C, G, N and how M was built (:func:`formulation_terms`),
    with M and N scaled by the model-error ``scales`` when given (:mod:`ctgen.dynamics.model_error`)."""
    M, C, G, N, inertia_method = terms
    if scales is not None:
        M, C, G, N = scaled_terms(M, C, G, N, *scale_matrices(scales, M.shape[0]))
    if formulation == "lagrange" or scales is not None:
        def inverse(a):
            # N first: CasADi emits the graph depth first from the outputs, so the sines and
            # cosines (all in N for a small arm, M's among them) are computed before the
            # inputs of M a are loaded, and nothing but them is live across the libm calls
            # (planar2 ct_pd: 1.18 -> 1.06 of the hand-written law's time, same instructions)
            return N + ca.mtimes(M, a)
    else:
        def inverse(a):
            return newton_euler.inverse_dynamics(chain, algebra, a, standard=standard)
    return SymbolicModel(spec.name, algebra.q, algebra.dq, p, names, nominal, M, C, G, N, inverse,
                         formulation, chain, algebra, spec.parameter_values, inertia_method, scales is not None,
                         standard)


def formulation_terms(formulation: str, chain: Chain, algebra: CasadiAlgebra, sympy_terms: tuple | None,
                      standard: list | None = None) -> tuple:
    """M, C, G and N of one formulation, in SX, and how M was built ("crba" or "lagrange").

    Lagrange: the lowered sympy terms of a small arm (``sympy_terms``), else Lagrange's
    formulas in SX with C = 1/2 dV/d(dq) of the Newton-Euler V. Newton-Euler: M by the
    composite-rigid-body algorithm, N by the recursive Newton-Euler algorithm, and C and
    G from the sympy terms when there are (small arms) or by Newton-Euler (C = 1/2
    dV/d(dq), G = RNEA(q, 0, 0) without friction). ``standard``,
    the regrouped parameters (:mod:`ctgen.dynamics.regroup`) or None for the chain's own,
    goes to the recursive algorithms.
    """
    if formulation not in FORMULATIONS:
        raise ValueError(f"unknown formulation {formulation!r} (known: {', '.join(FORMULATIONS)})")
    if formulation == "lagrange":
        if sympy_terms is not None:
            return (*sympy_terms, "lagrange")
        sx = lagrange(chain, (), algebra)
        # The Christoffel matrix as 1/2 dV/d(dq) of the Newton-Euler V: exact and far
        # smaller than the sums over derivatives of M (newton_euler.coriolis_matrix).
        return sx.M, newton_euler.coriolis_matrix(chain, algebra), sx.G, sx.N, "lagrange"
    N = newton_euler.inverse_dynamics(chain, algebra, ca.SX.zeros(chain.nq, 1), standard=standard)
    if sympy_terms is not None:
        _, C, G, _ = sympy_terms
        return crba.inertia_matrix(chain, algebra, standard), C, G, N, "crba"
    return (crba.inertia_matrix(chain, algebra, standard), newton_euler.coriolis_matrix(chain, algebra, standard),
            newton_euler.gravity_terms(chain, algebra, standard), N, "crba")


def symbolic_models(derivation: Derivation, symbolic_parameters: bool, model_error: bool,
                    formulations: tuple) -> list[SymbolicModel]:
    """The lowered dynamics of ``derivation``, one model per formulation asked for.

    Parameters
    ----------
    derivation : Derivation
        From :func:`derive`.
    symbolic_parameters : bool
        Keep the spec's parameters as the runtime input ``p`` instead of compiling them in.
    model_error : bool
        Append the model-error scales of :mod:`ctgen.dynamics.model_error` to p (implies
        symbolic parameters).
    formulations : tuple of str
        Entries of :data:`FORMULATIONS`. An explicit model has no chain, hence no
        Newton-Euler form: it is given the Lagrange formulation whatever is asked.

    Raises
    ------
    SpecError
        ``model_error`` when a spec parameter has a scale's name.
    """
    spec, chain, dyn = derivation.spec, derivation.chain, derivation.sympy
    if chain is None:
        formulations = ("lagrange",)
    parameters, symbols = spec.parameters, spec.symbols
    if model_error:
        parameters, symbols = with_scale_parameters(spec)
        symbolic_parameters = True
    q, dq, p, names, nominal, bindings = _inputs(parameters, symbols, spec.nq, symbolic_parameters)
    scales = p[len(spec.parameters):] if model_error else None
    algebra = CasadiAlgebra(q, dq, bindings)
    sympy_terms = None
    if dyn is not None:
        joint_bindings = {**bindings, **{dyn.q[i]: q[i] for i in range(spec.nq)},
                          **{dyn.dq[i]: dq[i] for i in range(spec.nq)}}
        sympy_terms = tuple(lower_matrices([fewer_trig_calls(m) for m in (dyn.M, dyn.C, dyn.G, dyn.N)],
                                           joint_bindings))
    # the regrouped parameters, for the recursion only, where the numbers are compiled in
    # (with p they would be sums of its entries, computed on every call)
    regroup = p is None and chain is not None and "newton-euler" in formulations
    standard = regrouped_bodies(chain, bindings, algebra.constant) if regroup else None
    return [_model(spec, chain, algebra, p, names, nominal,
                   formulation_terms(f, chain, algebra, sympy_terms, standard), f, standard, scales)
            for f in formulations]
