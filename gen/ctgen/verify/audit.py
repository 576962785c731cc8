"""Verify, audit (``ctgen audit``): is a dynamic model physically consistent, and if not, where?

Rigid-body dynamics M(q) qdd + V(q, dq) + G(q) = tau has three structural properties, and
a model typed in by hand (or recovered from a scan) can violate each:

1. M is symmetric and positive definite over the joint range.
2. The velocity terms come from M: V_k = sum_ij Gamma_kij dq_i dq_j with the Christoffel
   symbols Gamma_kij = 1/2 (dM_ki/dq_j + dM_kj/dq_i - dM_ij/dq_k). Conversely the
   symbols determine the gradient of M, dM_ij/dq_k = Gamma_ijk + Gamma_jik, so the
   velocity terms either imply an inertia matrix (when that gradient is integrable) or
   are not the velocity terms of any inertia matrix.
3. G is the gradient of one potential: dG_i/dq_j = dG_j/dq_i.

Where M and the velocity terms disagree, the audit decides entry by entry which side to
believe: an entry of M is corrected when the velocity terms imply an integrable gradient
for it that differs from the given one (several printed terms then agree with each other
against one entry); the velocity terms are corrected where they imply no inertia matrix.
The corrected expressions are reported in the model's own sign convention. The constant
the velocity terms cannot determine is kept from the given entry (its mean over the
revolute joint angles). Zero tests are numeric, at seeded random joint states and
randomly perturbed parameters, so no simplification has to succeed for a check to be
right; the printed expressions are simplified for reading only.

That is the symbolic route, taken when sympy's M is small
(:func:`ctgen.verify.derivatives.symbolic_dynamics`, SYMBOLIC_MAX_OPS): its Christoffel
symbols, expansions and corrections grow with M (the Panda with three joints: 49 s; all
seven: more than 15 minutes). Beyond, the numeric route (:func:`numeric_audit`) makes the
same checks on the lowered SX model (``ctgen generate``'s, friction removed, parameters
as inputs), its derivatives by CasADi AD, at the same states and by the same rules: it
locates an inconsistency (the entry, the row) but prints no correction, since the
corrections integrate symbolic expressions; the velocity terms are compared with the
Christoffel terms of M's gradient with the implied gradient in place of a disagreeing
entry's, which is what the symbolic route's corrected M contributes to them.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
import sympy as sp

from ctgen.codegen.pipeline import GenerationOptions, symbolic_model
from ctgen.common import progress
from ctgen.dynamics.algebra import SympyAlgebra
from ctgen.dynamics.explicit import potential_from_gravity
from ctgen.dynamics.lagrange import Dynamics, coriolis_matrix
from ctgen.spec.explicit import DEFAULT_RANGE, configurations, smallest_eigenvalues
from ctgen.spec.types import RobotSpec
from ctgen.verify.derivatives import symbolic_dynamics
from ctgen.verify.pinocchio_reference import without_friction

#: Joint states (and parameter perturbations) at which each identity is tested.
ZERO_TEST_POINTS = 24
#: An expression is zero when it stays below this, relative to the size of the terms it
#: compares (all O(1) to O(100) here), at every test point: identities that hold exactly
#: leave double-precision rounding, about 1e-14 relative, so 1e-9 has a wide margin and
#: no misprinted term (a coefficient, at least 1e-3 of the others) hides below it.
ZERO_RELATIVE_TOLERANCE = 1e-9
#: Parameters are scaled by random factors in this range for the zero tests, so that a
#: coincidence of the nominal numbers cannot make an inconsistent term vanish.
PARAMETER_PERTURBATION = (0.5, 1.5)
#: Points of the joint range at which M is checked positive definite.
DEFINITENESS_POINTS = 4000
SEED = 20260
#: The numeric route's line under the heading (:func:`numeric_audit`).
NUMERIC_ROUTE = (f"numeric route: CasADi AD of the lowered model at {ZERO_TEST_POINTS} seeded states; "
                 "inconsistencies are located, not corrected")


@dataclass(frozen=True)
class Finding:
    """One inconsistency (or note) of a model.

    Attributes
    ----------
    check : str
        Which property: "M symmetric", "M positive definite", "M from velocity terms",
        "velocity terms from M", "gravity from a potential", "velocity terms quadratic".
    entry : str
        Where, e.g. ``M[1,1]`` or ``n[2]`` (1-based, the model's own names).
    problem : str
    given, corrected : str
        The expression as given and as corrected (empty when not applicable).
    failure : bool
        False for notes that do not make the model inconsistent.
    """

    check: str
    entry: str
    problem: str
    given: str = ""
    corrected: str = ""
    failure: bool = True


@dataclass(frozen=True)
class AuditReport:
    """What the audit found; ``corrected`` holds the consistent M, V and G.

    Attributes
    ----------
    robot : str
    findings : tuple of Finding
    checks : tuple of (str, bool)
        Every property and whether it holds.
    corrected_M, corrected_V, corrected_G : sympy.Matrix or None
        The consistent model (symbolic route); None from the numeric route.
    route : {"symbolic", "numeric"}
    skipped : str
        Why the symbolic route was skipped (empty when it ran).
    """

    robot: str
    findings: tuple
    checks: tuple
    corrected_M: sp.Matrix | None
    corrected_V: sp.Matrix | None
    corrected_G: sp.Matrix | None
    route: str = "symbolic"
    skipped: str = ""

    @property
    def consistent(self) -> bool:
        return not any(f.failure for f in self.findings)

    def text(self) -> str:
        lines = [f"ctgen audit {self.robot}: physical consistency of the model"]
        if self.skipped:
            lines += [f"symbolic route skipped: {self.skipped}", NUMERIC_ROUTE]
        lines += [f"  {name:<28} {'ok' if ok else 'INCONSISTENT'}" for name, ok in self.checks]
        for f in self.findings:
            lines.append(f"{'inconsistent' if f.failure else 'note'}: {f.check}: {f.entry}: {f.problem}")
            if f.given:
                lines.append(f"    given:     {f.given}")
            if f.corrected:
                lines.append(f"    corrected: {f.corrected}")
        lines.append("model is consistent" if self.consistent else
                     f"{sum(f.failure for f in self.findings)} inconsistent term(s)")
        return "\n".join(lines)


def zero_test_points(ranges: tuple, nominal: list) -> np.ndarray:
    """The seeded states of the zero tests, shape (2n + P, ZERO_TEST_POINTS): rows q (rad or
    m, uniform in ``ranges``), dq (in [-2, 2]) and the P parameters (``nominal`` scaled by
    factors in PARAMETER_PERTURBATION)."""
    rng = np.random.default_rng(SEED)
    points = []
    for _ in range(ZERO_TEST_POINTS):
        q = [rng.uniform(lo, hi) for lo, hi in ranges]
        dq = list(rng.uniform(-2.0, 2.0, size=len(ranges)))
        p = [v * rng.uniform(*PARAMETER_PERTURBATION) for v in nominal]
        points.append(q + dq + p)
    return np.array(points, dtype=float).reshape(ZERO_TEST_POINTS, -1).T


def negligible(difference: np.ndarray, *compared: np.ndarray) -> bool:
    """Whether ``difference`` (values at the test points) is zero: at most
    ZERO_RELATIVE_TOLERANCE of the largest of ``compared`` (and of 1) everywhere."""
    scale = max([1.0, *(float(np.max(np.abs(c))) for c in compared)])
    return bool(np.max(np.abs(difference)) <= ZERO_RELATIVE_TOLERANCE * scale)


class _ZeroTest:
    """Numeric zero tests of expressions in q, dq and the parameters (see module doc)."""

    def __init__(self, dyn: Dynamics, nominal: dict, ranges: tuple):
        self.symbols = [*dyn.q, *dyn.dq, *nominal]
        self.points = zero_test_points(ranges, list(nominal.values()))

    def values(self, expr: sp.Expr) -> np.ndarray:
        f = sp.lambdify(self.symbols, expr, "numpy")
        return np.broadcast_to(np.asarray(f(*self.points), dtype=float), self.points.shape[1:])

    def is_zero(self, difference: sp.Expr, *compared: sp.Expr) -> bool:
        return negligible(self.values(difference), *(self.values(e) for e in compared))


def christoffel_from_velocity_terms(V: sp.Matrix, dq: sp.Matrix) -> list:
    """Gamma[k][i][j] = 1/2 d^2 V_k / d dq_i d dq_j, the symbols a quadratic V implies."""
    n = len(dq)
    return [[[sp.expand(V[k].diff(dq[i], dq[j]) / 2) for j in range(n)] for i in range(n)] for k in range(n)]


def implied_inertia_gradient(gamma: list, n: int) -> list:
    """dM_ij/dq_k = Gamma_ijk + Gamma_jik, as grad[i][j] = [d/dq_1, ..., d/dq_n]."""
    return [[[gamma[i][j][k] + gamma[j][i][k] for k in range(n)] for j in range(n)] for i in range(n)]


def angle_mean(expr: sp.Expr, angles: list) -> sp.Expr:
    """The constant Fourier coefficient of a trigonometric polynomial in ``angles``."""
    if not angles:
        return expr
    expanded = sp.expand(expr.rewrite(sp.exp))
    angle_set = set(angles)
    return sp.simplify(sum((t for t in sp.Add.make_args(expanded) if not (t.free_symbols & angle_set)),
                           sp.Integer(0)))


def _tidy(expr: sp.Expr) -> str:
    """Readable form: trigonometric simplification, then sin^2 written as 1 - cos^2 (the
    form inertia matrices are usually printed in)."""
    simple = sp.trigsimp(sp.expand(expr))
    squares = simple.replace(lambda e: e.is_Pow and e.exp == 2 and getattr(e.base, "func", None) == sp.sin,
                             lambda e: 1 - sp.cos(e.base.args[0]) ** 2)
    return str(sp.factor_terms(sp.expand(squares)))


def _integrable(gradient: list, q: sp.Matrix, zero: _ZeroTest) -> bool:
    n = len(q)
    return all(zero.is_zero(gradient[a].diff(q[b]) - gradient[b].diff(q[a]),
                            gradient[a].diff(q[b]), gradient[b].diff(q[a]))
               for a in range(n) for b in range(a + 1, n))


def _nonlinear_names(spec: RobotSpec) -> tuple[str, int]:
    """How the model writes its vector: ('n', -1) for M qdd = n + tau, ('N', +1) otherwise."""
    if spec.explicit is not None and spec.explicit.convention == "M qdd = n + tau":
        return "n", -1
    return "N", 1


def audit(spec: RobotSpec, dyn: Dynamics) -> AuditReport:
    """Check ``dyn`` (the dynamics of ``spec``, unsimplified) for physical consistency.

    Parameters
    ----------
    spec : RobotSpec
        For names, nominal parameters, joint types and ranges.
    dyn : Dynamics
        From :func:`ctgen.dynamics.symbolic.sympy_dynamics`.
    """
    n = dyn.nq
    q, dq = dyn.q, dyn.dq
    ranges = _ranges(spec)
    zero = _ZeroTest(dyn, spec.parameter_values, ranges)
    vec_name, sign = _nonlinear_names(spec)
    angles = [q[i] for i, j in enumerate(spec.joints) if j.type == "revolute"]
    findings: list[Finding] = []
    M = dyn.M

    symmetric = True
    for i in range(n):
        for j in range(i + 1, n):
            if not zero.is_zero(M[i, j] - M[j, i], M[i, j], M[j, i]):
                symmetric = False
                findings.append(Finding("M symmetric", f"M[{i + 1},{j + 1}]", f"differs from M[{j + 1},{i + 1}]",
                                        str(M[i, j]), str(M[j, i])))
    findings += _definiteness(M, q, spec, ranges)

    # velocity terms: the quadratic part in dq, and what it implies about M
    V = dyn.V.applyfunc(sp.expand)
    gamma = christoffel_from_velocity_terms(V, dq)
    quadratic = sp.Matrix([sum((gamma[k][i][j] * dq[i] * dq[j] for i in range(n) for j in range(n)), sp.Integer(0))
                           for k in range(n)])
    for k in range(n):
        rest = V[k] - quadratic[k]
        if not zero.is_zero(rest, V[k]):
            findings.append(Finding("velocity terms quadratic", f"{vec_name}[{k + 1}]",
                                    "has velocity terms that are not quadratic in dq (friction?); "
                                    "they are left out of the Christoffel checks", _tidy(sign * rest), failure=False))
    implied = implied_inertia_gradient(gamma, n)
    # Rows of V whose symbols imply a non-integrable gradient for some entry of M are
    # wrong themselves, so they cannot be used to correct M.
    unreliable_rows = {r for i in range(n) for j in range(i, n)
                       if not _integrable(implied[i][j], q, zero) for r in (i, j)}
    corrected_M = sp.Matrix(M)
    for i in range(n):
        for j in range(i, n):
            given_gradient = [M[i, j].diff(v) for v in q]
            if all(zero.is_zero(a - b, a, b) for a, b in zip(implied[i][j], given_gradient)):
                continue
            if i in unreliable_rows or j in unreliable_rows:
                continue  # entry (i, j) is implied by rows i and j of V only
            rebuilt = potential_from_gravity(sp.Matrix(implied[i][j]), q)
            if rebuilt is None:
                findings.append(Finding(
                    "M from velocity terms", f"M[{i + 1},{j + 1}]",
                    "disagrees with the Christoffel symbols of the velocity terms; the entry they imply is too large "
                    "to integrate (ctgen.dynamics.explicit.POTENTIAL_MAX_TRIG_POWER)", _tidy(M[i, j]), ""))
                continue
            rebuilt = rebuilt - angle_mean(rebuilt, angles) + angle_mean(M[i, j], angles)
            if not angles:
                rebuilt = rebuilt - rebuilt.subs({v: 0 for v in q}) + M[i, j].subs({v: 0 for v in q})
            corrected_M[i, j] = corrected_M[j, i] = sp.expand(rebuilt)
            findings.append(Finding(
                "M from velocity terms", f"M[{i + 1},{j + 1}]",
                "disagrees with the Christoffel symbols of the velocity terms, which imply the corrected entry",
                _tidy(M[i, j]), _tidy(rebuilt)))

    corrected_V = (coriolis_matrix(corrected_M, SympyAlgebra(len(q), (q, dq))) * dq).applyfunc(sp.expand)
    G = dyn.G.applyfunc(sp.expand)
    potential = potential_from_gravity(G, q)
    # without a potential (too large to integrate), G itself in place of the corrected G:
    # the gravity check is then the symmetry of dG/dq alone, and nothing is corrected
    corrected_G = G if potential is None else sp.Matrix([potential.diff(v) for v in q]).applyfunc(sp.expand)
    velocity_rows = [k for k in range(n) if not zero.is_zero(quadratic[k] - corrected_V[k], quadratic[k],
                                                             corrected_V[k])]
    gravity_rows = [k for k in range(n) if not zero.is_zero(G[k] - corrected_G[k], G[k], corrected_G[k])]
    if potential is None and not _integrable(list(G), q, zero):
        findings.append(Finding("gravity from a potential", f"{vec_name} (gravity terms)",
                                "is not the gradient of one potential (dG/dq is not symmetric); the potential is too "
                                "large to integrate for a correction", "", ""))
    for k in velocity_rows:
        findings.append(Finding(
            "velocity terms from M", f"{vec_name}[{k + 1}] (velocity terms)",
            f"differs from the Christoffel terms of the {'corrected ' if corrected_M != M else ''}inertia matrix by "
            f"{_tidy(sign * (corrected_V[k] - quadratic[k]))}",
            _tidy(sign * quadratic[k]), _tidy(sign * corrected_V[k])))
    for k in gravity_rows:
        findings.append(Finding(
            "gravity from a potential", f"{vec_name}[{k + 1}] (gravity terms)",
            f"is not the gradient of one potential with the other rows; the potential "
            f"P = {_tidy(potential)} (tau = ... + dP/dq) changes it by "
            f"{_tidy(sign * (corrected_G[k] - G[k]))}",
            _tidy(sign * G[k]), _tidy(sign * corrected_G[k])))

    checks = (
        ("M symmetric", symmetric),
        ("M positive definite", not any(f.check == "M positive definite" for f in findings)),
        ("M from velocity terms", not any(f.check == "M from velocity terms" for f in findings)),
        ("velocity terms from M", not velocity_rows),
        ("gravity from a potential", not any(f.check == "gravity from a potential" for f in findings)),
    )
    return AuditReport(spec.name, tuple(findings), checks, corrected_M, corrected_V, corrected_G)


def _ranges(spec: RobotSpec) -> tuple:
    """The joints' ranges: an explicit model's own, DEFAULT_RANGE for a chain's joints."""
    return spec.explicit.ranges if spec.explicit is not None else (DEFAULT_RANGE,) * spec.nq


def _definiteness(M: sp.Matrix, q: sp.Matrix, spec: RobotSpec, ranges: tuple) -> list:
    """M positive definite at the nominal parameters over a seeded sample of the range
    and its corners (ctgen.spec.explicit.configurations)."""
    points = configurations(ranges, DEFINITENESS_POINTS, SEED)
    smallest, _ = smallest_eigenvalues(M, q, spec.parameter_values, points)
    return _definiteness_finding(smallest, points)


def _definiteness_finding(smallest: np.ndarray, points: np.ndarray) -> list:
    """The finding when a smallest eigenvalue (K,) at the configurations ``points`` (K, n)
    is not positive (NaN: no finite M there), else none."""
    if np.all(np.isnan(smallest)) or np.nanmin(smallest) > 0:
        return []
    k = int(np.nanargmin(smallest))
    return [Finding("M positive definite", "M", f"smallest eigenvalue {smallest[k]:.6g} at q = "
                    f"{np.array2string(points[k], precision=4)} rad (nominal parameters)")]


def run(spec: RobotSpec) -> AuditReport:
    """Audit a loaded spec (chain or explicit): by the symbolic route when sympy's M is
    small (:func:`ctgen.verify.derivatives.symbolic_dynamics`), else by the numeric one."""
    dyn, reason = symbolic_dynamics(spec)
    if dyn is None:
        return numeric_audit(spec, reason)
    with progress.stage("auditing in sympy"):
        return audit(spec, dyn)


# -- the numeric route -----------------------------------------------------------------------


def numeric_terms(spec: RobotSpec) -> tuple[ca.Function, ca.Function]:
    """The audit's quantities of the lowered model, by CasADi AD.

    The model is ``ctgen generate``'s (:func:`ctgen.codegen.pipeline.symbolic_model`) with
    the parameters as inputs p and, for a chain, friction removed (its F(dq) is not part of
    any check, as in the symbolic route, whose V excludes it). V = N(q, dq) - N(q, 0) and
    G = N(q, 0), as an explicit model's are read.

    Returns
    -------
    terms : casadi.Function
        (q (n,), dq (n,), p (P,)) -> M (n, n); V and its quadratic part
        1/2 dq^T (d^2 V_k / d dq^2) dq, (n,) each; dM_ij/dq_k and the gradient the velocity
        terms imply for M_ij (Gamma_ijk + Gamma_jik with Gamma_ijk = 1/2 d^2 V_i / d dq_j
        d dq_k), (n^2, n) each, row i n + j; the Jacobians of the implied gradients,
        (n^3, n), row (i n + j) n + k; and dG/dq, (n, n). In the model's units (kg m^2 and
        N m, per rad or m).
    inertia : casadi.Function
        (q, p) -> M (n, n), for the positive-definiteness sample.
    """
    plain = spec if spec.explicit is not None else without_friction(spec)
    model = symbolic_model(plain, GenerationOptions(symbolic_parameters=True))
    q, dq, n = model.q, model.dq, model.nq
    p = model.p if model.p is not None else ca.SX.sym("p", 0)
    M, G = model.M, model.G
    V = model.N - G
    hessians = [ca.hessian(V[k], dq)[0] for k in range(n)]
    quadratic = ca.vertcat(*[ca.mtimes([dq.T, hessians[k], dq]) / 2 for k in range(n)])
    given = ca.vertcat(*[ca.jacobian(M[i, j], q) for i in range(n) for j in range(n)])
    implied = ca.vertcat(*[ca.horzcat(*[(hessians[i][j, k] + hessians[j][i, k]) / 2 for k in range(n)])
                           for i in range(n) for j in range(n)])
    integrability = ca.vertcat(*[ca.jacobian(implied[r, :].T, q) for r in range(n * n)])
    terms = ca.Function("audit_terms", [q, dq, p], [M, V, quadratic, given, implied, integrability, ca.jacobian(G, q)])
    return terms, ca.Function("audit_M", [q, p], [M])


@dataclass(frozen=True)
class NumericTerms:
    """:func:`numeric_terms` at the K test points (q, dq and p of :func:`zero_test_points`).

    Attributes
    ----------
    dq : numpy.ndarray, shape (K, n)
    M : numpy.ndarray, shape (K, n, n)
    V, quadratic : numpy.ndarray, shape (K, n)
    given, implied : numpy.ndarray, shape (K, n, n, n)
        [:, i, j, k] = dM_ij/dq_k as given, and as the velocity terms imply.
    implied_jacobian : numpy.ndarray, shape (K, n, n, n, n)
        [:, i, j, k, l] = d(implied[:, i, j, k])/dq_l.
    dG : numpy.ndarray, shape (K, n, n)
    """

    dq: np.ndarray
    M: np.ndarray
    V: np.ndarray
    quadratic: np.ndarray
    given: np.ndarray
    implied: np.ndarray
    implied_jacobian: np.ndarray
    dG: np.ndarray

    @staticmethod
    def at(terms: ca.Function, points: np.ndarray, n: int) -> NumericTerms:
        """Evaluate ``terms`` at ``points`` (2n + P, K)."""
        outputs = [terms(points[:n, k], points[n:2 * n, k], points[2 * n:, k]) for k in range(points.shape[1])]
        M, V, quadratic, given, implied, jacobian, dG = (np.array([np.asarray(out[i]) for out in outputs])
                                                         for i in range(terms.n_out()))
        K = points.shape[1]
        return NumericTerms(points[n:2 * n].T, M, V.reshape(K, n), quadratic.reshape(K, n),
                            given.reshape(K, n, n, n), implied.reshape(K, n, n, n),
                            jacobian.reshape(K, n, n, n, n), dG)


def _symmetric(matrix: np.ndarray, a: int, b: int) -> bool:
    """Entries (a, b) and (b, a) of matrices (K, m, m) agree at every point."""
    return negligible(matrix[:, a, b] - matrix[:, b, a], matrix[:, a, b], matrix[:, b, a])


def christoffel_terms(gradient: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """V_k = sum_ij 1/2 (dM_ki/dq_j + dM_kj/dq_i - dM_ij/dq_k) dq_i dq_j from the gradient
    of M, (K, n, n, n) as [:, i, j, k] = dM_ij/dq_k, at velocities (K, n): shape (K, n)."""
    gamma = (gradient + gradient.transpose(0, 1, 3, 2) - gradient.transpose(0, 3, 1, 2)) / 2
    return np.einsum("xkij,xi,xj->xk", gamma, dq, dq)


def _inertia_from_velocity_terms(terms: NumericTerms, n: int) -> list[tuple[int, int]]:
    """The entries (i <= j) of M whose gradient disagrees with the one the velocity terms
    imply, where those are to be believed: rows of V whose implied gradient for some entry
    is not integrable are wrong themselves, and correct nothing (the symbolic route's rule)."""
    unreliable = {r for i in range(n) for j in range(i, n)
                  if not all(_symmetric(terms.implied_jacobian[:, i, j], a, b)
                             for a in range(n) for b in range(a + 1, n))
                  for r in (i, j)}
    return [(i, j) for i in range(n) for j in range(i, n)
            if not negligible(terms.implied[:, i, j] - terms.given[:, i, j], terms.implied[:, i, j],
                              terms.given[:, i, j])
            and i not in unreliable and j not in unreliable]


def numeric_audit(spec: RobotSpec, skipped: str) -> AuditReport:
    """The audit's checks by the numeric route (module docstring), where the symbolic one
    was skipped for ``skipped`` (one line). Findings name the entry or row; the corrected
    matrices are None. The velocity terms are compared with the Christoffel terms of M with
    the implied gradient in place of a disagreeing entry's, as the symbolic route compares
    them with the corrected M."""
    n = spec.nq
    ranges = _ranges(spec)
    vec_name, _ = _nonlinear_names(spec)
    nominal = [float(v) for v in spec.parameter_values.values()]
    with progress.stage("deriving the lowered model's derivatives"):
        terms, inertia = numeric_terms(spec)
    with progress.stage(f"evaluating at {ZERO_TEST_POINTS} states"):
        at = NumericTerms.at(terms, zero_test_points(ranges, nominal), n)
    findings: list[Finding] = []
    asymmetric = [(i, j) for i in range(n) for j in range(i + 1, n) if not _symmetric(at.M, i, j)]
    findings += [Finding("M symmetric", f"M[{i + 1},{j + 1}]", f"differs from M[{j + 1},{i + 1}]")
                 for i, j in asymmetric]
    samples = configurations(ranges, DEFINITENESS_POINTS, SEED)
    with progress.stage(f"M's eigenvalues at {len(samples)} configurations"):
        findings += _definiteness_finding(_smallest_eigenvalues(inertia, samples, np.array(nominal)), samples)
    findings += [Finding("velocity terms quadratic", f"{vec_name}[{k + 1}]",
                         "has velocity terms that are not quadratic in dq (friction?); "
                         "they are left out of the Christoffel checks", failure=False)
                 for k in range(n) if not negligible(at.V[:, k] - at.quadratic[:, k], at.V[:, k])]
    corrected = _inertia_from_velocity_terms(at, n)
    findings += [Finding("M from velocity terms", f"M[{i + 1},{j + 1}]",
                         "disagrees with the Christoffel symbols of the velocity terms") for i, j in corrected]
    gradient = at.given.copy()
    for i, j in corrected:
        gradient[:, i, j] = gradient[:, j, i] = at.implied[:, i, j]
    expected = christoffel_terms(gradient, at.dq)
    velocity_rows = [k for k in range(n)
                     if not negligible(at.quadratic[:, k] - expected[:, k], at.quadratic[:, k], expected[:, k])]
    findings += [Finding("velocity terms from M", f"{vec_name}[{k + 1}] (velocity terms)",
                         f"differs from the Christoffel terms of the {'corrected ' if corrected else ''}inertia matrix")
                 for k in velocity_rows]
    findings += [Finding("gravity from a potential", f"{vec_name}[{a + 1}], {vec_name}[{b + 1}] (gravity terms)",
                         f"are not the gradient of one potential: dG{a + 1}/dq{b + 1} differs from dG{b + 1}/dq{a + 1}")
                 for a in range(n) for b in range(a + 1, n) if not _symmetric(at.dG, a, b)]
    checks = (
        ("M symmetric", not asymmetric),
        ("M positive definite", not any(f.check == "M positive definite" for f in findings)),
        ("M from velocity terms", not corrected),
        ("velocity terms from M", not velocity_rows),
        ("gravity from a potential", not any(f.check == "gravity from a potential" for f in findings)),
    )
    return AuditReport(spec.name, tuple(findings), checks, None, None, None, "numeric", skipped)


def _smallest_eigenvalues(inertia: ca.Function, configurations: np.ndarray, parameters: np.ndarray) -> np.ndarray:
    """The smallest eigenvalue of M's symmetric part at each configuration (K, n), with the
    parameters at ``parameters`` (P,): shape (K,), NaN where M is not finite."""
    count, n = configurations.shape
    stacked = np.asarray(inertia.map(count)(configurations.T, np.tile(parameters.reshape(-1, 1), (1, count))))
    matrices = stacked.reshape(n, count, n).transpose(1, 0, 2)
    smallest = np.full(count, np.nan)
    finite = np.isfinite(matrices).all(axis=(1, 2))
    symmetric = (matrices[finite] + matrices[finite].transpose(0, 2, 1)) / 2
    smallest[finite] = np.linalg.eigvalsh(symmetric)[:, 0]
    return smallest
