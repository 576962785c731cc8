"""Verify, derivatives (``ctgen derivatives``): every Jacobian by four routes, side by side.

At seeded random states, each of dN/dq, dN/d(dq) and d(M u)/dq is computed

- by sympy: the symbolic derivative of the model as derived or written (before any
  simplification or lowering), evaluated in numpy;
- by CasADi AD in forward mode (one directional derivative per column) and in reverse
  mode (one adjoint per row) of the lowered SX expression;
- by central finite differences of the lowered function;
- by the generated C (``<r>_dN_dq``, ``<r>_dN_ddq``, ``<r>_dMu_dq``, compiled, via ctypes);

and the closed-loop system matrix F (``<r>_lin_F``) by the sympy derivatives assembled in
numpy, by the CasADi Function, by central differences of the closed-loop acceleration
with M^-1 held at the operating point, and by the generated C. The table gives the worst
disagreement of every pair, relative to the size of the reference (ctgen.common.verification).
"""

from __future__ import annotations

from itertools import combinations

import casadi as ca
import numpy as np
import sympy as sp

from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen import linearise
from ctgen.codegen.pipeline import symbolic_model
from ctgen.common.verification import (
    EXACT_TOLERANCE,
    FD_TOLERANCE,
    Check,
    Report,
    central_difference,
    relative_error,
)
from ctgen.dynamics.symbolic import sympy_dynamics
from ctgen.robustness.gerschgorin import interleave
from ctgen.spec.types import RobotSpec

JACOBIANS = ("dN_dq", "dN_ddq", "dMu_dq")
#: Model error at the random states of the F comparison: M_C entries scaled by up to this
#: much either way, N_C rows by a factor in [0, 1] (0: no compensation).
MC_SCALE_SPREAD = 0.3


def _tolerance(first: str, second: str) -> float:
    return FD_TOLERANCE if "fd" in (first, second) else EXACT_TOLERANCE


class Routes:
    """The same model as sympy (lambdified), lowered SX (CasADi) and generated C."""

    def __init__(self, spec: RobotSpec):
        self.n = spec.nq
        raw = sympy_dynamics(spec)
        nominal = spec.parameter_values
        self.u_sym = sp.Matrix(sp.symbols(f"u1:{self.n + 1}", real=True))
        q, dq, u = list(raw.q), list(raw.dq), list(self.u_sym)
        N = raw.N.subs(nominal)
        M = raw.M.subs(nominal)
        Mu = M * self.u_sym
        self.sympy = {
            "M": sp.lambdify([q], M, "numpy"),
            "N": sp.lambdify([q, dq], N, "numpy"),
            "dN_dq": sp.lambdify([q, dq], N.jacobian(q), "numpy"),
            "dN_ddq": sp.lambdify([q, dq], N.jacobian(dq), "numpy"),
            "dMu_dq": sp.lambdify([q, u], Mu.jacobian(q), "numpy"),
        }
        model = symbolic_model(spec)
        self.model = model
        u_sx = ca.SX.sym("u", self.n)
        Mu_sx = ca.mtimes(model.M, u_sx)
        self.casadi_values = {
            "dN_dq": ca.Function("N", [model.q, model.dq], [model.N]),
            "dN_ddq": ca.Function("N", [model.q, model.dq], [model.N]),
            "dMu_dq": ca.Function("Mu", [model.q, u_sx], [Mu_sx]),
        }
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
        generated, _ = cached_generation(spec)
        self.library = host.load_library(generated, spec.name, (*JACOBIANS, "lin_F", "M", "N"))

    # -- the F routes -----------------------------------------------------------------

    def sympy_F(self, q, dq, ddq, kp, kv, mc, nc) -> np.ndarray:
        """F assembled in numpy from the sympy derivatives (ctgen.codegen.linearise's formula)."""
        M = np.asarray(self.sympy["M"](q), float)
        M_C = mc * M
        dN_dq = np.asarray(self.sympy["dN_dq"](q, dq), float)
        dN_ddq = np.asarray(self.sympy["dN_ddq"](q, dq), float)
        dMa_dq = np.asarray(self.sympy["dMu_dq"](q, ddq), float)
        # d(mc .* M) a / dq = sum_j mc_ij dM_ij/dq a_j: differentiate row by row with scaled a
        dMCa_dq = np.array([np.asarray(self.sympy["dMu_dq"](q, mc[i] * ddq), float)[i] for i in range(self.n)])
        stiffness = nc[:, None] * dN_dq - dN_dq + dMCa_dq - dMa_dq - M_C * kp[None, :]
        damping = nc[:, None] * dN_ddq - dN_ddq - M_C * kv[None, :]
        return interleave(np.linalg.solve(M, stiffness), np.linalg.solve(M, damping))

    def difference_F(self, q, dq, ddq, kp, kv, mc, nc) -> np.ndarray:
        """F by central differences of the closed-loop acceleration, M^-1 held at q."""
        n = self.n
        M0 = np.asarray(self.sympy["M"](q), float)

        def qdd(state):
            qs, dqs = state[0::2], state[1::2]
            M = np.asarray(self.sympy["M"](qs), float)
            N = np.asarray(self.sympy["N"](qs, dqs), float).ravel()
            command = ddq - kp * (qs - q) - kv * (dqs - dq)
            torque = (mc * M) @ command + nc * N
            return np.linalg.solve(M0, torque - N - M @ ddq)

        state = np.zeros(2 * n)
        state[0::2], state[1::2] = q, dq
        J = central_difference(qdd, state)  # columns in the state ordering [q1, dq1, ...]
        return interleave(J[:, 0::2], J[:, 1::2])


def compare(spec: RobotSpec, samples: int = 50, seed: int = 1) -> Report:
    """Compare every route pairwise at ``samples`` seeded random states; one Check per
    (quantity, pair), its reference naming the pair (e.g. ``sympy vs c``)."""
    routes = Routes(spec)
    n = routes.n
    rng = np.random.default_rng(seed)
    report = Report(spec.name, samples)
    results = {}

    def record(quantity, values: dict):
        for a, b in combinations(values, 2):
            key = (quantity, a, b)
            if key not in results:
                results[key] = Check(quantity, f"{a} vs {b}", _tolerance(a, b))
            scale = max(np.max(np.abs(values[a])), np.max(np.abs(values[b])))
            results[key].record(relative_error(values[a], values[b], scale))

    for _ in range(samples):
        q = rng.uniform(-np.pi, np.pi, n)
        dq = rng.uniform(-2, 2, n)
        u = rng.uniform(-2, 2, n)
        second = {"dN_dq": dq, "dN_ddq": dq, "dMu_dq": u}
        for name in JACOBIANS:
            x2 = second[name]
            value = routes.casadi_values[name]
            if name == "dN_ddq":
                fd = central_difference(lambda v: value(q, v), x2)
            else:
                fd = central_difference(lambda v: value(v, x2), q)
            record(name, {
                "sympy": np.asarray(routes.sympy[name](q, x2), float),
                "ad-fwd": np.asarray(routes.forward[name](q, x2)),
                "ad-rev": np.asarray(routes.reverse[name](q, x2)),
                "fd": fd,
                "c": np.asarray(routes.library[name](q, x2)[0]).reshape(n, n),
            })
        ddq = rng.uniform(-2, 2, n)
        kp, kv = rng.uniform(50, 150, n), rng.uniform(10, 30, n)
        spread = rng.uniform(-MC_SCALE_SPREAD, MC_SCALE_SPREAD, (n, n))
        mc = 1 + (spread + spread.T) / 2
        nc = rng.uniform(0, 1, n)
        args = (q, dq, ddq, kp, kv, mc, nc)
        record("lin_F", {
            "sympy": routes.sympy_F(*args),
            "casadi": np.asarray(routes.loop(*args)),
            "fd": routes.difference_F(*args),
            "c": np.asarray(routes.library["lin_F"](*args)[0]),
        })
    report.checks = list(results.values())
    return report
