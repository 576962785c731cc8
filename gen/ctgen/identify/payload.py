"""Identify, payload: a payload's mass, centre of mass and inertia from logged data, the
arm itself known (``ctgen identify SPEC DATA.csv --payload-only``).

Only the base parameters of a whole arm are identifiable, but with the arm's own standard
parameters theta_arm known (the spec's, without its payload if it has one), a rigid
payload on body b adds its ten standard parameters pi to that body's, and the torque is

    tau = Y(q, dq, ddq) theta_arm + Y_p(q, dq, ddq) pi,

with Y the standard regressor (:mod:`ctgen.dynamics.regressor`) and Y_p its ten columns of
body b. pi is the payload's mass m, first moment m c and inertia about the origin of the
body's *joint* frame (the frame of theta, in ``BODY_FIELDS`` order): linear in the
torque, so a least-squares fit of tau - Y theta_arm on Y_p over the samples, by the
weighting of ``ctgen identify`` (:func:`ctgen.identify.identification.joint_weights`:
ordinary least squares, then each joint's rows weighted by the inverse of its residual
variance), covariance sigma^2 (Y_p^T W Y_p)^-1 with sigma^2 the weighted residual
variance. The data are read and differentiated as for ``ctgen identify``
(:func:`ctgen.identify.identification.samples_from_csv`, ``--cutoff``).

Whether the data separate the inertia is decided by the condition number of the stacked
Y_p with unit columns (scale-free; the square root of its Gram matrix's): at most
INERTIA_CONDITION_LIMIT, all ten are fitted. Above it, or when the ten-parameter fit is not
physically consistent (its inertia seen too faintly against the noise), the payload is
fitted as a point mass,
mass and centre of mass only: pi(m, c) = [m, m c, m (|c|^2 E - c c^T)] (its inertia about
the centre taken as zero, the parallel-axis terms kept), by Gauss-Newton from the fit of the
mass and first-moment columns alone; data that do not separate even those four (their
columns' condition number above the same limit: a planar arm never feels c_z) are refused,
naming what they do not excite.

Reported, by the delta method (first order: the covariance carried through the Jacobian of
the map, exact by CasADi): the mass (kg), the centre of mass (m) and the inertia about it
(kg m^2, ``(ixx, iyy, izz, ixy, ixz, iyz)``) in the frame a spec's ``[payload]`` is given
in (ctgen.spec.payload: the body's link frame i for a DH spec, its joint frame for URDF and
``origin`` specs), so that ``--payload`` and ``[payload]`` take the numbers as they are.
Physical consistency is checked (mass > 0; an estimated inertia positive definite, its
principal moments within the triangle inequality) and said; an estimate that fails it is
not written as a spec.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ctgen.build.host import compile_function
from ctgen.common.errors import SpecError
from ctgen.dynamics.algebra import CasadiAlgebra
from ctgen.dynamics.base_parameters import RANK_TOLERANCE
from ctgen.dynamics.chain import Chain
from ctgen.dynamics.regressor import BODY_FIELDS, INERTIA_ENTRIES, regressor_sx, standard_values
from ctgen.identify.identification import (
    ROWS_PER_PARAMETER,
    Samples,
    evaluate_over,
    identifiable_chain,
    joint_weights,
    link_frame,
    per_joint_rms,
    spec_text,
    unexcited,
)
from ctgen.spec.payload import PAYLOAD_FIELDS, PAYLOAD_PARAMETERS, Payload, body_index
from ctgen.spec.types import RobotSpec

#: The payload's inertia is estimated when the stacked payload columns, scaled to unit
#: norm, have at most this condition number; above it, mass and centre of mass only. A
#: choice: at 1e3 the worst-determined combination of the unit-scaled parameters is 1000
#: times more sensitive to the noise than the best one. Measured on the Stanford arm: 2.7
#: on ``ctgen excite``'s trajectory in closed loop, 3 to 10 with one joint commanded alone
#: (the closed loop moves the others a little), infinite (rank-deficient) with the base
#: joint alone turning exactly. Unit columns make it blind to how strongly the inertia is
#: excited against the noise: that shows in the std, and a fit too faint to be physical
#: falls back to the point mass as well.
INERTIA_CONDITION_LIMIT = 1e3
#: Gauss-Newton (the point-mass fit; the linear fit converges in one step, the second
#: confirming it) stops when a step changes the fitted payload torque by at most this,
#: relative to that torque (weighted norms), and gives up after MAX_ITERATIONS.
STEP_TOLERANCE = 1e-10
MAX_ITERATIONS = 50
#: The inertia's entries as (row, column) in the order of ``--payload``'s IXX..IYZ.
PAYLOAD_INERTIA_ENTRIES = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))
#: Mass and centre of mass: what is estimated without the inertia.
POINT_FIELDS = PAYLOAD_FIELDS[:4]


@dataclass(frozen=True)
class PayloadModel:
    """An arm, known, ready to estimate the payload of one body.

    Attributes
    ----------
    spec : RobotSpec
    chain : Chain
    body : int
        0-based index of the body carrying the payload (the spec's payload's, else the last).
    theta_arm : numpy.ndarray, shape (13 n,)
        The arm's own standard parameters (its payload's numbers at zero).
    rotation : numpy.ndarray, shape (3, 3)
    offset : numpy.ndarray, shape (3,)
        The body's spec frame in its joint frame (m): x_joint = rotation x_spec + offset.
    regressor : CompiledFunction
        (q, dq, ddq) -> [Y_p | Y theta_arm], (n, 11) per state, ``chunk`` states a call.
    chunk : int
    """

    spec: RobotSpec
    chain: Chain
    body: int
    theta_arm: np.ndarray
    rotation: np.ndarray
    offset: np.ndarray
    regressor: object
    chunk: int

    @property
    def link(self) -> str:
        """The name of the joint that moves the payload's body."""
        return self.spec.joints[self.body].name

    def stack(self, samples: Samples) -> tuple[np.ndarray, np.ndarray]:
        """Y_p at every sample, shape (N, n, 10), and the payload's torque tau - Y theta_arm,
        shape (N, n) (N m or N)."""
        out = evaluate_over(self.regressor, self.chunk, samples, len(BODY_FIELDS) + 1)
        return out[:, :, :-1], samples.tau - out[:, :, -1]


def arm_values(spec: RobotSpec) -> dict:
    """The spec's parameter values with its payload's numbers at zero: the arm alone (a
    merged body less its payload is the body as it was, ctgen.spec.payload)."""
    return {**spec.parameter_values, **{spec.symbols[k]: 0 for k in PAYLOAD_PARAMETERS if k in spec.symbols}}


def payload_regressor(chain: Chain, values: dict, body: int, theta_arm: np.ndarray) -> ca.Function:
    """(q, dq, ddq) -> [Y_p | Y theta_arm], shape (n, 11): body ``body``'s ten columns of
    the standard regressor Y, and the arm's torque (N m or N), the spec's numbers
    (``values``) compiled in."""
    n = chain.nq
    q, dq, ddq = ca.SX.sym("q", n), ca.SX.sym("dq", n), ca.SX.sym("ddq", n)
    Y = regressor_sx(chain, CasadiAlgebra(q, dq, values), ddq)
    width = len(BODY_FIELDS)
    columns = Y[:, width * body:width * (body + 1)]
    out = ca.densify(ca.cse(ca.horzcat(columns, ca.mtimes(Y, ca.DM(theta_arm)))))
    return ca.Function("Y_payload", [q, dq, ddq], [out])


def payload_model(spec: RobotSpec) -> PayloadModel:
    """The arm of ``spec`` known, its payload (if any) removed, and the compiled payload
    regressor of the body that carries it (the spec's payload's body, else the last).

    Raises
    ------
    SpecError
        An explicit-dynamics spec (no bodies).
    """
    chain = identifiable_chain(spec)
    body = body_index(spec, spec.payload.link if spec.payload is not None else None)
    values = arm_values(spec)
    theta_arm = standard_values(chain, values)
    rotation, offset = link_frame(chain.joints[body], values)
    compiled, chunk = compile_function(payload_regressor(chain, values, body, theta_arm))
    return PayloadModel(spec, chain, body, theta_arm, rotation, offset, compiled, chunk)


# -- the maps between parameters --------------------------------------------------------


def _symmetric(entries, order) -> ca.SX:
    """A symmetric (3, 3) SX of six ``entries`` at the (row, column) places ``order``."""
    matrix = ca.SX.zeros(3, 3)
    for value, (r, c) in zip(entries, order):
        matrix[r, c] = value
        matrix[c, r] = value
    return matrix


@functools.lru_cache(maxsize=1)
def point_mass_map() -> ca.Function:
    """x = (m, cx, cy, cz) (kg, m, joint frame) -> (pi, d pi / dx): a point mass's ten
    standard parameters, shape (10,), and their Jacobian, shape (10, 4)."""
    x = ca.SX.sym("x", 4)
    mass, centre = x[0], x[1:4]
    origin = mass * (ca.dot(centre, centre) * ca.SX.eye(3) - ca.mtimes(centre, centre.T))
    pi = ca.vertcat(mass, mass * centre, *(origin[r, c] for r, c in INERTIA_ENTRIES))
    return ca.Function("point_mass", [x], [pi, ca.jacobian(pi, x)])


def payload_numbers_map(rotation: np.ndarray, offset: np.ndarray) -> ca.Function:
    """pi (ten standard parameters, joint frame) -> (numbers, d numbers / d pi): the
    payload's ten numbers in :data:`ctgen.spec.payload.PAYLOAD_FIELDS` order (mass kg,
    centre of mass m and inertia about it kg m^2, in the spec frame x_joint = ``rotation``
    x + ``offset``), shape (10,), and their Jacobian, shape (10, 10)."""
    pi = ca.SX.sym("pi", len(BODY_FIELDS))
    mass = pi[0]
    centre = pi[1:4] / mass
    origin = _symmetric([pi[k] for k in range(4, 10)], INERTIA_ENTRIES)
    centroidal = origin - mass * (ca.dot(centre, centre) * ca.SX.eye(3) - ca.mtimes(centre, centre.T))
    R = ca.DM(rotation)
    com = ca.mtimes(R.T, centre - ca.DM(offset))
    inertia = ca.mtimes([R.T, centroidal, R])
    numbers = ca.vertcat(mass, com, *(inertia[r, c] for r, c in PAYLOAD_INERTIA_ENTRIES))
    return ca.Function("payload_numbers", [pi], [numbers, ca.jacobian(numbers, pi)])


def _evaluate(function: ca.Function, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    value, jacobian = function(x)
    return np.array(value, float).ravel(), np.array(jacobian, float)


def point_mass(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The parametrisation of the point-mass fit: :func:`point_mass_map` at x, shape (4,)."""
    return _evaluate(point_mass_map(), x)


def all_ten(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The parametrisation of the ten-parameter fit: pi = x, shape (10,), d pi / dx = E."""
    return np.asarray(x, float), np.eye(len(x))


# -- least squares -----------------------------------------------------------------------


def unit_condition_number(gram: np.ndarray) -> float:
    """The condition number of a stack with unit columns, from its Gram matrix, shape
    (k, k): the square root of the scaled Gram matrix's; inf for a rank-deficient stack or
    a column of zeros (below ctgen.dynamics.base_parameters.RANK_TOLERANCE of the largest:
    rounding, which unit scaling would make look independent)."""
    norms = np.sqrt(np.clip(np.diag(gram), 0.0, None))
    if not np.all(norms > RANK_TOLERANCE * norms.max()):  # a column of rounding is a column of zeros
        return float("inf")
    eigenvalues = np.linalg.eigvalsh(gram / np.outer(norms, norms))
    return float(np.sqrt(eigenvalues[-1] / eigenvalues[0])) if eigenvalues[0] > 0 else float("inf")


def gauss_newton(gram: np.ndarray, moment: np.ndarray, parametrise, start: np.ndarray, source: str) -> np.ndarray:
    """x minimising |y - Y pi(x)|^2 (weighted), given the weighted Gram matrix
    ``gram`` = Y^T W Y, shape (10, 10), and ``moment`` = Y^T W y, shape (10,);
    ``parametrise(x)`` -> (pi (10,), d pi / dx (10, k)); from ``start``, shape (k,).

    Raises
    ------
    SpecError
        The normal equations are singular, or no convergence in MAX_ITERATIONS.
    """
    x = np.array(start, float)
    for _ in range(MAX_ITERATIONS):
        pi, A = parametrise(x)
        normal = A.T @ gram @ A
        try:
            step = np.linalg.solve(normal, A.T @ (moment - gram @ pi))
        except np.linalg.LinAlgError:
            raise SpecError(source, "", "the payload's normal equations are singular: the data do not excite "
                                        "it (use a richer trajectory, e.g. ctgen excite)") from None
        x = x + step
        if step @ normal @ step <= STEP_TOLERANCE ** 2 * max(float(pi @ gram @ pi), 1e-300):
            return x
    raise SpecError(source, "", f"the payload's fit did not converge in {MAX_ITERATIONS} Gauss-Newton steps")


@dataclass(frozen=True)
class Fit:
    """A weighted least-squares fit of the payload's torque.

    Attributes
    ----------
    x : numpy.ndarray, shape (k,)
        The fitted parameters (pi itself, or a point mass's m, c).
    covariance : numpy.ndarray, shape (k, k)
    residual : numpy.ndarray, shape (N, n)
        The torque residual (N m or N).
    """

    x: np.ndarray
    covariance: np.ndarray
    residual: np.ndarray


def weighted_fit(columns: np.ndarray, target: np.ndarray, parametrise, start: np.ndarray, source: str) -> Fit:
    """Gautier's weighted least squares of ``target``, shape (N, n), on ``columns``,
    shape (N, n, 10), through ``parametrise`` (see :func:`gauss_newton`): an unweighted fit,
    each joint weighted by the inverse of its residual variance, the fit again; covariance
    sigma^2 (J^T W J)^-1, J = Y d pi / dx at the estimate and sigma^2 the weighted residual
    variance."""
    grams = np.einsum("tjk,tjl->jkl", columns, columns)
    moments = np.einsum("tjk,tj->jk", columns, target)
    x = gauss_newton(grams.sum(axis=0), moments.sum(axis=0), parametrise, start, source)
    k = x.size
    weights = joint_weights(target - columns @ parametrise(x)[0], k, target)
    gram = np.tensordot(weights, grams, axes=1)
    x = gauss_newton(gram, np.tensordot(weights, moments, axes=1), parametrise, x, source)
    pi, A = parametrise(x)
    residual = target - columns @ pi
    variance = float(np.sum(weights * np.sum(residual ** 2, axis=0))) / max(target.size - k, 1)
    return Fit(x, variance * np.linalg.inv(A.T @ gram @ A), residual)


# -- the estimate ------------------------------------------------------------------------


def consistency_problem(values: np.ndarray, inertia_estimated: bool) -> str | None:
    """Why the payload's ten numbers (PAYLOAD_FIELDS order) are not a physical body, or
    None: mass > 0, and, when estimated, an inertia about the centre of mass positive
    definite with its principal moments within the triangle inequality (the spec readers'
    own check, ctgen.spec.payload.Payload.problem, and definiteness)."""
    if not values[0] > 0:
        return f"its mass {values[0]:.6g} kg is not positive"
    problem = Payload.from_values(values).problem()
    if problem:
        return f"its {problem[0]} {problem[1]}"
    if inertia_estimated and np.linalg.eigvalsh(Payload.from_values(values).inertia_matrix)[0] <= 0:
        return "its inertia is not positive definite"
    return None


@dataclass
class PayloadEstimate:
    """What ``ctgen identify --payload-only`` found.

    Attributes
    ----------
    robot, link : str
        The arm, and the joint whose body carries the payload.
    frame : str
        The frame of the centre of mass and the inertia's axes, in words.
    samples : int
    condition_number : float
        Of the stacked payload columns with unit columns.
    inertia_estimated : bool
    note : str or None
        Why the inertia was not estimated.
    values, std : numpy.ndarray, shape (10,)
        mass (kg), com (m), inertia about it (kg m^2) in PAYLOAD_FIELDS order; std of the
        inertia NaN when not estimated (its value then 0).
    standard, standard_std : numpy.ndarray, shape (10,)
        pi in BODY_FIELDS order (joint frame) and its std.
    residual_rms : numpy.ndarray, shape (n,)
    problem : str or None
        Why the estimate is not a physical body.
    validation_rms : numpy.ndarray or None, shape (n,)
    """

    robot: str
    link: str
    frame: str
    samples: int
    condition_number: float
    inertia_estimated: bool
    note: str | None
    values: np.ndarray
    std: np.ndarray
    standard: np.ndarray
    standard_std: np.ndarray
    residual_rms: np.ndarray
    problem: str | None
    validation_rms: np.ndarray | None = None

    @property
    def payload(self) -> Payload:
        """The estimate as a payload on its body."""
        return Payload.from_values(self.values, self.link)

    def option(self) -> str:
        """``--payload`` numbers to 6 significant digits (mass and centre alone without the
        inertia)."""
        shown = self.values if self.inertia_estimated else self.values[:len(POINT_FIELDS)]
        return ",".join(f"{v:.6g}" for v in shown)

    def to_dict(self) -> dict:
        """JSON-ready: ``payload`` with ``mass``, ``com``, ``inertia`` each ``{value, std}``
        (``inertia`` in ``--payload`` order ixx, iyy, izz, ixy, ixz, iyz; its std null when
        not estimated), and the fit's figures."""
        std = [None if np.isnan(s) else float(s) for s in self.std]
        out = {
            "robot": self.robot, "link": self.link, "frame": self.frame, "samples": int(self.samples),
            "condition_number": float(self.condition_number), "condition_limit": INERTIA_CONDITION_LIMIT,
            "estimated": ["mass", "com", "inertia"] if self.inertia_estimated else ["mass", "com"],
            "note": self.note,
            "payload": {"mass": {"value": float(self.values[0]), "std": std[0]},
                        "com": {"value": [float(v) for v in self.values[1:4]], "std": std[1:4]},
                        "inertia": {"value": [float(v) for v in self.values[4:]],
                                    "std": std[4:] if self.inertia_estimated else None}},
            "standard_parameters": [{"name": n, "value": float(v), "std": float(s)}
                                    for n, v, s in zip(BODY_FIELDS, self.standard, self.standard_std)],
            "physical_problem": self.problem,
            "residual_rms": [float(r) for r in self.residual_rms],
        }
        if self.validation_rms is not None:
            out["validation_residual_rms"] = [float(r) for r in self.validation_rms]
        return out

    def text(self) -> str:
        rows = [f"{self.robot}: payload on the body of {self.link}, the arm known; {self.samples} samples, "
                f"payload columns' condition number {self.condition_number:.4g} (unit columns; inertia "
                f"estimated up to {INERTIA_CONDITION_LIMIT:g})"]
        if self.note:
            rows.append(self.note)
        rows.append(f"  {'field':<5} {'value':>13} {'std':>11}  unit  ({self.frame})")
        units = ["kg", *["m"] * 3, *["kg m^2"] * 6]
        for name, value, std, unit in zip(PAYLOAD_FIELDS, self.values, self.std, units):
            if np.isnan(std):
                continue
            rows.append(f"  {name:<5} {value:>13.6g} {std:>11.3g}  {unit}")
        rows.append("torque residual RMS per joint (data): " + ", ".join(f"{r:.4g}" for r in self.residual_rms))
        if self.validation_rms is not None:
            rows.append("torque residual RMS per joint (validation): "
                        + ", ".join(f"{r:.4g}" for r in self.validation_rms))
        rows.append(f"not physically consistent: {self.problem}" if self.problem else
                    "physically consistent: mass > 0" + (", inertia positive definite, triangle inequality"
                                                         if self.inertia_estimated else ""))
        rows.append(f"as an option: --payload {self.option()}")
        return "\n".join(rows)


def frame_words(spec: RobotSpec, body: int) -> str:
    """The frame a spec's [payload] on ``body`` is given in, in words."""
    frame = "link frame" if spec.joints[body].placement in ("dh", "mdh") else "joint frame"
    return f"{frame} of {spec.joints[body].name}, inertia about the centre of mass"


def estimate_payload(model: PayloadModel, samples: Samples, source: str = "data",
                     validation: Samples | None = None) -> PayloadEstimate:
    """The payload's ten numbers (or mass and centre of mass) from ``samples`` (module
    docstring).

    Raises
    ------
    SpecError
        Too few samples, data that do not excite the payload's mass and centre of mass
        (named), or a fit that does not converge.
    """
    n, count, width = model.chain.nq, samples.t.size, len(BODY_FIELDS)
    if count * n < ROWS_PER_PARAMETER * width:
        raise SpecError(source, "", f"too few samples: {count} states of {n} joints for the payload's {width} "
                                    f"parameters (at least {-(-ROWS_PER_PARAMETER * width // n)} states)")
    columns, target = model.stack(samples)
    gram = np.einsum("tjk,tjl->kl", columns, columns)
    condition = unit_condition_number(gram)
    numbers = payload_numbers_map(model.rotation, model.offset)
    note = None
    if condition <= INERTIA_CONDITION_LIMIT:
        fit = weighted_fit(columns, target, all_ten, np.zeros(width), source)
        report = _reported(fit, all_ten, numbers)
        problem = consistency_problem(report[0], True)
        if problem:
            note = (f"inertia not estimated: the ten-parameter fit is not physically consistent ({problem}), "
                    "the data do not separate the inertia well enough")
    else:
        note = (f"inertia not estimated: the condition number {condition:.3g} of the payload's columns is above "
                f"{INERTIA_CONDITION_LIMIT:g}, the data do not separate the inertia")
    if note is not None:
        note += "; mass and centre of mass fitted as a point mass (inertia about the centre of mass 0)"
        fit = _point_mass_fit(columns, target, gram, source)
        report = _reported(fit, point_mass, numbers)
        report[0][4:], report[1][4:] = 0.0, np.nan
        problem = consistency_problem(report[0], False)
    values, std, pi, pi_std = report
    result = PayloadEstimate(
        model.spec.name, model.link, frame_words(model.spec, model.body), count, condition, note is None, note,
        values, std, pi, pi_std, per_joint_rms(fit.residual.reshape(-1), n), problem)
    if validation is not None:
        other, other_target = model.stack(validation)
        result.validation_rms = per_joint_rms((other_target - other @ pi).reshape(-1), n)
    return result


def _reported(fit: Fit, parametrise, numbers: ca.Function) -> tuple[np.ndarray, ...]:
    """(numbers, their std, pi, its std), each shape (10,), of a fit: the covariance carried
    through the Jacobians of ``parametrise`` and ``numbers`` (first order)."""
    pi, A = parametrise(fit.x)
    values, J = _evaluate(numbers, pi)
    covariance = A @ fit.covariance @ A.T
    std = np.sqrt(np.clip(np.diag(J @ covariance @ J.T), 0.0, None))
    return values, std, pi, np.sqrt(np.clip(np.diag(covariance), 0.0, None))


def _point_mass_fit(columns: np.ndarray, target: np.ndarray, gram: np.ndarray, source: str) -> Fit:
    """The point-mass fit (:func:`point_mass`): refused when the mass and first-moment
    columns are not separable; started from their fit alone (no parallel-axis terms)."""
    point = len(POINT_FIELDS)
    if unit_condition_number(gram[:point, :point]) > INERTIA_CONDITION_LIMIT:
        missing = unexcited(gram[:point, :point], POINT_FIELDS) or list(POINT_FIELDS)
        raise SpecError(source, "", f"the data do not separate the payload's {', '.join(missing)} (the condition "
                                    f"number of its mass and first-moment columns is above "
                                    f"{INERTIA_CONDITION_LIMIT:g}): a planar arm never feels some of them, "
                                    "another arm needs a richer trajectory (e.g. ctgen excite)")
    first = np.linalg.solve(gram[:point, :point], np.einsum("tjk,tj->k", columns[:, :, :point], target))
    if not first[0] > 0:
        raise SpecError(source, "", f"the data give the payload a mass of {first[0]:.3g} kg, not positive")
    return weighted_fit(columns, target, point_mass, np.concatenate([[first[0]], first[1:] / first[0]]), source)


def payload_spec_text(model: PayloadModel, estimate: PayloadEstimate, source: str, note: str) -> str:
    """A TOML spec of the arm with the estimated payload as its ``[payload]``
    (:func:`ctgen.identify.identification.spec_text`); ``note`` goes into its first comment.

    Raises
    ------
    SpecError
        Naming ``source`` (the data): the estimate is not physically consistent (a spec
        reader would refuse it).
    """
    if estimate.problem:
        raise SpecError(source, "-o", f"the estimated payload is not physically consistent "
                                                 f"({estimate.problem}); no spec written")
    return spec_text(model.spec, model.chain, model.theta_arm, note, "ctgen identify --payload-only",
                     estimate.payload)
