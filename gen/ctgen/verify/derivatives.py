"""Verify, derivatives (``ctgen derivatives``): every Jacobian by several routes, side by side.

At seeded random states, each of dN/dq, dN/d(dq) and d(M u)/dq is computed

- by sympy: the symbolic derivative of the model as derived or written (before any
  simplification or lowering), evaluated in numpy;
- by CasADi AD in forward mode (one directional derivative per column) and in reverse
  mode (one adjoint per row) of the lowered SX expression;
- by central finite differences of the lowered function;
- by the generated C (``<r>_dN_dq``, ``<r>_dN_ddq``, ``<r>_dMu_dq``, compiled, via ctypes);

the derivatives of the dynamics, ``<r>_id_derivatives`` (dtau/dq and dtau/d(dq) side by
side, n x 2n), ``<r>_fd_derivatives`` (d(ddq)/dq, d(ddq)/d(dq)) and ``<r>_step_jacobian``
(d x+/dx and d x+/dtau, 2n x 3n), by CasADi AD of the lowered id, fd and step, by their
central differences, by the generated C and, for id and fd, by sympy's (or Pinocchio's) M,
N and Jacobians assembled in numpy (:func:`assembled_dynamics_partials`);
and the closed-loop system matrix F (``<r>_lin_F``) by the sympy derivatives assembled in
numpy, by the CasADi Function, by central differences of the closed-loop acceleration
with M^-1 held at the operating point, and by the generated C. The table gives the worst
disagreement of every pair, relative to the size of the reference (ctgen.common.verification).

The symbolic route is the one derivation independent of the lowered model, and the one
that does not scale: sympy's Coriolis matrix, its Jacobians and their lambdified code grow
with M's size (a 3-joint arm with M of 1023 operations takes 11 s, the Panda with three
joints and 5266 operations 70 s, the 6-joint Stanford arm with 43973 more than 15 minutes).
It runs only when sympy's M, derived first and counted (:func:`symbolic_dynamics`), has at
most SYMBOLIC_MAX_OPS operations. Otherwise Pinocchio (``computeRNEADerivatives``, where
the ``pin`` wheel is installed) takes its place as the independent route, beside AD,
differences and C; the finite differences of F then differentiate the lowered M and N.
The report lists every route with whether it ran and why (:class:`Route`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import combinations

import casadi as ca
import numpy as np
import sympy as sp

from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen import functions, integration, linearise
from ctgen.codegen.pipeline import symbolic_model
from ctgen.common import progress
from ctgen.common.errors import SpecError
from ctgen.common.verification import (
    EXACT_TOLERANCE,
    FD_TOLERANCE,
    Check,
    Report,
    central_difference,
    relative_error,
)
from ctgen.dynamics.algebra import SympyAlgebra
from ctgen.dynamics.chain import chain_from_spec
from ctgen.dynamics.lagrange import Dynamics, link_inertia
from ctgen.dynamics.symbolic import operation_count, sympy_dynamics
from ctgen.robustness.gerschgorin import interleave
from ctgen.spec.types import RobotSpec
from ctgen.verify.numeric_reference import numeric_chain
from ctgen.verify.validate import PINOCCHIO_TOLERANCE

JACOBIANS = ("dN_dq", "dN_ddq", "dMu_dq")
#: The derivatives of the dynamics and of one step, each compared as one matrix.
DYNAMICS_PARTIALS = ("id_derivatives", "fd_derivatives", "step_jacobian")
#: The step length step_jacobian is compared at (s).
PARTIALS_STEP = 1e-2
#: Model error at the random states of the F comparison: M_C entries scaled by up to this
#: much either way, N_C rows by a factor in [0, 1] (0: no compensation).
MC_SCALE_SPREAD = 0.3
#: Largest sympy M (operations, sympy count_ops summed over its entries, before any
#: simplification) for which ``derivatives`` and ``audit`` take the symbolic route. The
#: route's time grows with M's size: planar2's M of 146 operations takes 1 s of sympy in
#: ``derivatives`` and 1 s in ``audit``, a planar 3-joint arm's of 1023 11 s and 4 s, the
#: Panda with three joints (5266) 70 s and 49 s, a 6-joint arm (Stanford, 43973) more than
#: 15 minutes. At this limit the symbolic route takes about 20 s.
SYMBOLIC_MAX_OPS = 2000
#: Where the routes and the limit are described, for the one line that says a route was skipped.
ROUTES_DOC = "docs/verification.md#routes"


@dataclass(frozen=True)
class Route:
    """One route of a comparison.

    Attributes
    ----------
    name : str
        As in the table's pairs: ``sympy``, ``ad-fwd``, ``ad-rev``, ``fd``, ``c``,
        ``pinocchio`` (``casadi`` for F's CasADi Function).
    ran : bool
    reason : str
        Why it ran or was skipped, one line.
    """

    name: str
    ran: bool
    reason: str


@dataclass
class DerivativesReport(Report):
    """A :class:`~ctgen.common.verification.Report` that also lists its routes."""

    routes: list = field(default_factory=list)

    def skipped_lines(self) -> list[str]:
        """One line per skipped route, then the routes that ran (nothing when none was skipped)."""
        skipped = [r for r in self.routes if not r.ran]
        if not skipped:
            return []
        return ([f"{r.name} route skipped: {r.reason}" for r in skipped]
                + ["routes: " + ", ".join(r.name for r in self.routes if r.ran)])

    def table(self) -> str:
        """The table, with :meth:`skipped_lines` under its first line."""
        rows = super().table().split("\n")
        return "\n".join(rows[:1] + self.skipped_lines() + rows[1:])

    def to_dict(self) -> dict:
        """The checks, and ``routes``: ``{name, ran, reason}`` of every route."""
        return {**super().to_dict(), "routes": [{"name": r.name, "ran": r.ran, "reason": r.reason}
                                                for r in self.routes]}


def _tolerance(quantity: str, first: str, second: str) -> float:
    if "fd" in (first, second):
        return FD_TOLERANCE
    # forward dynamics' derivatives go through a solve with M by each route in its own way
    # (AD of the LDL^T, or M^-1 times id's): forward errors of cond(M) eps, 1e4 x 2e-16
    if "pinocchio" in (first, second) or quantity in ("fd_derivatives", "step_jacobian"):
        return PINOCCHIO_TOLERANCE
    return EXACT_TOLERANCE


def assembled_dynamics_partials(jacobians: dict, q, dq, second, quantity: str) -> np.ndarray:
    """id's or fd's derivatives, [d/dq, d/d(dq)] (n x 2n), from a route's M, N and
    Jacobians (sympy's or Pinocchio's callables, :class:`Routes`): d id/dq = dN/dq +
    d(M a)/dq and d id/d(dq) = dN/d(dq) at a = ``second``, and for fd at tau = ``second``
    the same at a = M^-1 (tau - N) times -M^-1 (M ddq + N = tau differentiated)."""
    M = np.asarray(jacobians["M"](q), float)
    a = second
    if quantity == "fd_derivatives":
        a = np.linalg.solve(M, second - np.asarray(jacobians["N"](q, dq), float).ravel())
    partials = np.hstack([np.asarray(jacobians["dN_dq"](q, dq), float) + np.asarray(jacobians["dMu_dq"](q, a), float),
                          np.asarray(jacobians["dN_ddq"](q, dq), float)])
    return partials if quantity == "id_derivatives" else -np.linalg.solve(M, partials)


def symbolic_dynamics(spec: RobotSpec) -> tuple[Dynamics | None, str]:
    """The unsimplified sympy dynamics of ``spec`` when its M is small enough for the
    symbolic route, and why (one line).

    A chain's M is derived first (1 s for the Panda, 3 s for Baxter's arm) and its
    operations counted up to SYMBOLIC_MAX_OPS (:func:`ctgen.dynamics.symbolic.operation_count`,
    read when called); only a small one is carried on to the Coriolis matrix. An explicit
    model is read as written.

    Returns
    -------
    dynamics : Dynamics or None
        None when M has more than SYMBOLIC_MAX_OPS operations.
    reason : str
    """
    limit = SYMBOLIC_MAX_OPS
    dyn = None
    if spec.explicit is not None:
        with progress.stage("reading the model in sympy"):
            dyn = sympy_dynamics(spec)
        M = dyn.M
    else:
        with progress.stage("deriving M in sympy"):
            chain = chain_from_spec(spec)
            M = link_inertia(chain, SympyAlgebra(chain.nq))[1]
    with progress.stage("counting the operations of M"):
        size = operation_count(M, limit)
    if size > limit:
        return None, f"M has {size}+ operations in sympy, above SYMBOLIC_MAX_OPS = {limit} ({ROUTES_DOC})"
    if dyn is None:
        with progress.stage("deriving the dynamics in sympy"):
            dyn = sympy_dynamics(spec)
    return dyn, f"M has {size} operations in sympy, at most SYMBOLIC_MAX_OPS = {limit}"


def pinocchio_jacobians(spec: RobotSpec) -> tuple[dict | None, str]:
    """Pinocchio's M and Jacobians of ``spec`` (computeRNEADerivatives), keyed as the
    sympy route's (``M``, ``dN_dq``, ``dN_ddq``, ``dMu_dq``), or None and why not.

    Pinocchio has no friction: its d tau/d(dq) is given the viscous friction's diag(F_v)
    (Coulomb's sign(dq) has derivative 0 off dq = 0, as in the AD routes). d(M u)/dq is
    d rnea(q, 0, u)/dq - d rnea(q, 0, 0)/dq.
    """
    if spec.explicit is not None:
        return None, "an explicit-dynamics spec has no chain to give Pinocchio"
    from ctgen.verify import pinocchio_reference

    try:
        reference = pinocchio_reference.reference_for(spec, spec.selection.locks if spec.selection else None)
    except SpecError as exc:
        return None, exc.problem
    pin, model, data = reference.pin, reference.model, reference.data
    viscous = np.diag([joint.viscous for joint in numeric_chain(spec)])

    def dtau_dq(q, acceleration) -> np.ndarray:
        pin.computeRNEADerivatives(model, data, reference.config(q), np.zeros(model.nv),
                                   np.asarray(acceleration, float))
        return data.dtau_dq.copy()

    joints = numeric_chain(spec)

    def N(q, dq):
        friction = [j.viscous * v + j.coulomb * np.sign(v) for j, v in zip(joints, dq)]
        return reference.N(q, dq) + np.array(friction)

    jacobians = {
        "M": reference.M,
        "N": N,
        "dN_dq": lambda q, dq: reference.dN(q, dq)[0],
        "dN_ddq": lambda q, dq: reference.dN(q, dq)[1] + viscous,
        "dMu_dq": lambda q, u: dtau_dq(q, u) - dtau_dq(q, np.zeros(model.nv)),
    }
    return jacobians, "Pinocchio computeRNEADerivatives, the independent route in place of sympy"


def assembled_F(jacobians: dict, q, dq, ddq, kp, kv, mc, nc) -> np.ndarray:
    """F assembled in numpy from M and the Jacobians (ctgen.codegen.linearise's formula).

    Parameters
    ----------
    jacobians : dict
        Callables ``M(q)`` (n, n), ``dN_dq(q, dq)``, ``dN_ddq(q, dq)`` and ``dMu_dq(q, u)``
        (n, n) each: the sympy route's or Pinocchio's.
    q, dq, ddq : numpy.ndarray, shape (n,)
        Operating point (rad, rad/s, rad/s^2).
    kp, kv : numpy.ndarray, shape (n,)
        Gains (1/s^2, 1/s).
    mc : numpy.ndarray, shape (n, n)
        Scales of M_C's entries.
    nc : numpy.ndarray, shape (n,)
        Scales of N_C's rows.

    Returns
    -------
    numpy.ndarray, shape (2n, 2n)
        In the interleaved state ordering [q1, dq1, ...] (1/s^2 and 1/s entries).
    """
    n = len(q)
    M = np.asarray(jacobians["M"](q), float)
    M_C = mc * M
    dN_dq = np.asarray(jacobians["dN_dq"](q, dq), float)
    dN_ddq = np.asarray(jacobians["dN_ddq"](q, dq), float)
    dMa_dq = np.asarray(jacobians["dMu_dq"](q, ddq), float)
    # d(mc .* M) a / dq = sum_j mc_ij dM_ij/dq a_j: differentiate row by row with scaled a
    dMCa_dq = np.array([np.asarray(jacobians["dMu_dq"](q, mc[i] * ddq), float)[i] for i in range(n)])
    stiffness = nc[:, None] * dN_dq - dN_dq + dMCa_dq - dMa_dq - M_C * kp[None, :]
    damping = nc[:, None] * dN_ddq - dN_ddq - M_C * kv[None, :]
    return interleave(np.linalg.solve(M, stiffness), np.linalg.solve(M, damping))


def difference_F(M: Callable, N: Callable, q, dq, ddq, kp, kv, mc, nc) -> np.ndarray:
    """F by central differences of the closed-loop acceleration, M^-1 held at q.

    Parameters
    ----------
    M, N : callable
        ``M(q)`` (n, n) and ``N(q, dq)`` (n,) of the model (sympy's or the lowered one).
    q, dq, ddq, kp, kv, mc, nc
        As for :func:`assembled_F`.

    Returns
    -------
    numpy.ndarray, shape (2n, 2n)
    """
    n = len(q)
    M0 = np.asarray(M(q), float)

    def qdd(state):
        qs, dqs = state[0::2], state[1::2]
        Ms = np.asarray(M(qs), float)
        Ns = np.asarray(N(qs, dqs), float).ravel()
        command = ddq - kp * (qs - q) - kv * (dqs - dq)
        torque = (mc * Ms) @ command + nc * Ns
        return np.linalg.solve(M0, torque - Ns - Ms @ ddq)

    state = np.zeros(2 * n)
    state[0::2], state[1::2] = q, dq
    J = central_difference(qdd, state)  # columns in the state ordering [q1, dq1, ...]
    return interleave(J[:, 0::2], J[:, 1::2])


class Routes:
    """The same model as sympy (lambdified, when small), lowered SX (CasADi), generated C
    and, in place of sympy, Pinocchio.

    Attributes
    ----------
    routes : list of Route
        Every route, in the order of the table's pairs, with why it ran or was skipped.
    sympy, pinocchio : dict or None
        The sympy route's callables (M, N and the three Jacobians, at the nominal
        parameters), or None where it was skipped; Pinocchio's (M and the Jacobians, see
        :func:`pinocchio_jacobians`), or None where sympy ran or Pinocchio was skipped.
    """

    def __init__(self, spec: RobotSpec):
        self.n = spec.nq
        raw, reason = symbolic_dynamics(spec)
        self.routes = [Route("sympy", raw is not None, reason)]
        self.sympy = None if raw is None else self._lambdified(spec, raw)
        with progress.stage("deriving the SX model and its derivatives"):
            model = symbolic_model(spec)
            self.model = model
            u_sx = ca.SX.sym("u", self.n)
            Mu_sx = ca.mtimes(model.M, u_sx)
            self.casadi_values = {
                "dN_dq": ca.Function("N", [model.q, model.dq], [model.N]),
                "dN_ddq": ca.Function("N", [model.q, model.dq], [model.N]),
                "dMu_dq": ca.Function("Mu", [model.q, u_sx], [Mu_sx]),
            }
            self.lowered = {"M": ca.Function("M", [model.q], [model.M]),
                            "N": ca.Function("N", [model.q, model.dq], [model.N])}
            wrt = {"dN_dq": (model.N, model.q, [model.q, model.dq]),
                   "dN_ddq": (model.N, model.dq, [model.q, model.dq]),
                   "dMu_dq": (Mu_sx, model.q, [model.q, u_sx])}
            self.forward, self.reverse = {}, {}
            for name, (expr, x, inputs) in wrt.items():
                eye = np.eye(self.n)
                fwd = ca.horzcat(*[ca.jtimes(expr, x, ca.DM(eye[:, j]), False) for j in range(self.n)])
                rev = ca.vertcat(*[ca.jtimes(expr, x, ca.DM(eye[:, i]), True).T for i in range(self.n)])
                self.forward[name] = ca.Function(f"{name}_fwd", inputs, [fwd])
                self.reverse[name] = ca.Function(f"{name}_rev", inputs, [rev])
            loop = linearise.scaled_own_model(model)
            self.loop = ca.Function("F", [sx for _, sx in loop.inputs], [loop.F])
            self._dynamics_routes(model)
        self.routes += [Route("ad-fwd", True, "CasADi forward AD of the lowered SX model"),
                        Route("ad-rev", True, "CasADi reverse AD of the lowered SX model"),
                        Route("fd", True, "central differences of the lowered model"),
                        Route("casadi", True, "F's CasADi Function, the one lin_F is generated from")]
        generated, _ = cached_generation(spec)  # each step shows its own progress
        self.library = host.load_library(generated, spec.name, (*JACOBIANS, *DYNAMICS_PARTIALS, "lin_F", "M", "N"))
        self.routes.append(Route("c", True, "the generated C, compiled"))
        self.pinocchio = None
        if raw is None:
            self.pinocchio, reason = pinocchio_jacobians(spec)
            self.routes.append(Route("pinocchio", self.pinocchio is not None, reason))

    def _dynamics_routes(self, model) -> None:
        """The lowered id, fd and step as functions of one stacked input (``lowered_partials``:
        (q, dq, a), (q, dq, tau), (q, dq, tau) with h = PARTIALS_STEP), and their forward and
        reverse AD in it (``partials_forward``, ``partials_reverse``)."""
        n = self.n
        fd = functions.forward_dynamics_function(model)
        step = integration.step_function(model, fd).function
        x, h = ca.SX.sym("x", 3 * n), ca.DM(PARTIALS_STEP)
        q, dq, third = x[:n], x[n:2 * n], x[2 * n:]
        values = {"id_derivatives": ca.substitute(model.inverse_dynamics(third), ca.vertcat(model.q, model.dq),
                                                  ca.vertcat(q, dq)),
                  "fd_derivatives": fd.function(q, dq, third),
                  "step_jacobian": ca.vertcat(*step(q, dq, third, h))}
        columns = {"id_derivatives": 2 * n, "fd_derivatives": 2 * n, "step_jacobian": 3 * n}
        self.lowered_partials, self.partials_forward, self.partials_reverse = {}, {}, {}
        for name, expr in values.items():
            rows = expr.shape[0]
            fwd = ca.jtimes(expr, x, ca.DM(np.eye(3 * n)[:, :columns[name]]), False)
            rev = ca.jtimes(expr, x, ca.DM(np.eye(rows)), True).T[:, :columns[name]]
            self.lowered_partials[name] = ca.Function(name, [x], [expr])
            self.partials_forward[name] = ca.Function(f"{name}_fwd", [x], [fwd])
            self.partials_reverse[name] = ca.Function(f"{name}_rev", [x], [rev])

    def dynamics_partials(self, name: str, q: np.ndarray, dq: np.ndarray, third: np.ndarray) -> dict:
        """Derivative ``name`` of :data:`DYNAMICS_PARTIALS` at (q, dq, third) by every route that ran."""
        n = self.n
        x = np.concatenate([q, dq, third])
        value = self.lowered_partials[name]
        width = 3 * n if name == "step_jacobian" else 2 * n
        stacked = central_difference(lambda v: np.asarray(value(np.concatenate([v, x[width:]]))).ravel(), x[:width])
        out = {}
        for label, table in (("sympy", self.sympy), ("pinocchio", self.pinocchio)):
            if table is not None and name != "step_jacobian":
                out[label] = assembled_dynamics_partials(table, q, dq, third, name)
        if name == "step_jacobian":
            c_value = np.hstack(self.library[name](q, dq, third, PARTIALS_STEP))
        else:
            c_value = np.hstack(self.library[name](q, dq, third)[:2])
        out.update({"ad-fwd": np.asarray(self.partials_forward[name](x)),
                    "ad-rev": np.asarray(self.partials_reverse[name](x)), "fd": stacked, "c": c_value})
        return out

    def _lambdified(self, spec: RobotSpec, raw: Dynamics) -> dict:
        """M, N and the three Jacobians of the sympy model at the nominal parameters, in numpy."""
        nominal = spec.parameter_values
        u_sym = sp.Matrix(sp.symbols(f"u1:{self.n + 1}", real=True))
        q, dq, u = list(raw.q), list(raw.dq), list(u_sym)
        N = raw.N.subs(nominal)
        M = raw.M.subs(nominal)
        with progress.stage("differentiating and lambdifying in sympy"):
            return {
                "M": sp.lambdify([q], M, "numpy"),
                "N": sp.lambdify([q, dq], N, "numpy"),
                "dN_dq": sp.lambdify([q, dq], N.jacobian(q), "numpy"),
                "dN_ddq": sp.lambdify([q, dq], N.jacobian(dq), "numpy"),
                "dMu_dq": sp.lambdify([q, u], (M * u_sym).jacobian(q), "numpy"),
            }

    def jacobians(self, name: str, q: np.ndarray, x2: np.ndarray) -> dict:
        """Jacobian ``name`` at (q, x2) by every route that ran, shape (n, n) each."""
        n = self.n
        value = self.casadi_values[name]
        if name == "dN_ddq":
            fd = central_difference(lambda v: value(q, v), x2)
        else:
            fd = central_difference(lambda v: value(v, x2), q)
        out = {} if self.sympy is None else {"sympy": np.asarray(self.sympy[name](q, x2), float)}
        out.update({
            "ad-fwd": np.asarray(self.forward[name](q, x2)),
            "ad-rev": np.asarray(self.reverse[name](q, x2)),
            "fd": fd,
            "c": np.asarray(self.library[name](q, x2)[0]).reshape(n, n),
        })
        if self.pinocchio is not None:
            out["pinocchio"] = np.asarray(self.pinocchio[name](q, x2), float)
        return out

    def system_matrices(self, args: tuple) -> dict:
        """F at ``args`` = (q, dq, ddq, kp, kv, mc, nc) by every route that ran, shape (2n, 2n) each."""
        if self.sympy is not None:
            M, N = self.sympy["M"], self.sympy["N"]
        else:
            M, N = self.lowered["M"], self.lowered["N"]
        out = {} if self.sympy is None else {"sympy": assembled_F(self.sympy, *args)}
        out.update({
            "casadi": np.asarray(self.loop(*args)),
            "fd": difference_F(M, N, *args),
            "c": np.asarray(self.library["lin_F"](*args)[0]),
        })
        if self.pinocchio is not None:
            out["pinocchio"] = assembled_F(self.pinocchio, *args)
        return out


def compare(spec: RobotSpec, samples: int = 50, seed: int = 1) -> DerivativesReport:
    """Compare every route that ran pairwise at ``samples`` seeded random states; one Check
    per (quantity, pair), its reference naming the pair (e.g. ``sympy vs c``), and the
    routes with why each ran or was skipped."""
    routes = Routes(spec)
    n = routes.n
    rng = np.random.default_rng(seed)
    report = DerivativesReport(spec.name, samples, routes=routes.routes)
    results = {}

    def record(quantity, values: dict):
        for a, b in combinations(values, 2):
            key = (quantity, a, b)
            if key not in results:
                results[key] = Check(quantity, f"{a} vs {b}", _tolerance(quantity, a, b))
            scale = max(np.max(np.abs(values[a])), np.max(np.abs(values[b])))
            results[key].record(relative_error(values[a], values[b], scale))

    with progress.bar("derivatives: seeded states", samples, unit="state") as shown:
        for _ in range(samples):
            q = rng.uniform(-np.pi, np.pi, n)
            dq = rng.uniform(-2, 2, n)
            u = rng.uniform(-2, 2, n)
            second = {"dN_dq": dq, "dN_ddq": dq, "dMu_dq": u}
            for name in JACOBIANS:
                record(name, routes.jacobians(name, q, second[name]))
            ddq = rng.uniform(-2, 2, n)
            kp, kv = rng.uniform(50, 150, n), rng.uniform(10, 30, n)
            spread = rng.uniform(-MC_SCALE_SPREAD, MC_SCALE_SPREAD, (n, n))
            mc = 1 + (spread + spread.T) / 2
            nc = rng.uniform(0, 1, n)
            record("lin_F", routes.system_matrices((q, dq, ddq, kp, kv, mc, nc)))
            tau = rng.uniform(-20, 20, n)
            for name, third in zip(DYNAMICS_PARTIALS, (ddq, tau, tau)):
                record(name, routes.dynamics_partials(name, q, dq, third))
            shown.update(1)
    report.checks = list(results.values())
    return report
