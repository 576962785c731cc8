"""Identify, identification: base parameters from logged joint data by weighted least
squares, and a physically consistent full parameter set (``ctgen identify``).

The data are a CSV with the simulator's columns (``t``, ``q<i>``, ``dq<i>``, ``tau<i>``;
others ignored, ``dq`` optional), read by the rules of every CSV input
(:mod:`ctgen.common.csv_table`), at uniform times. Velocities (when absent) and
accelerations come from a zero-phase filtered derivative: positions (or the logged
velocities) through a Butterworth low-pass run forwards and backwards (scipy
``filtfilt``), then central differences. The torques are left as logged: their noise stays
white, so the residual gives honest standard deviations (filtered, its samples would be
correlated and the deviations too small by the square root of the oversampling). The ends,
where the filter has no past, are cut.

The base regressor Y_b (:mod:`ctgen.dynamics.base_parameters`) is compiled once per arm
into the build cache and evaluated over the samples in C (Panda: 5 us a state, against
165 us in CasADi's evaluator). Least squares (Gautier 1997): ordinary least squares first,
then every joint's rows weighted by the inverse of that joint's residual standard
deviation, sigma_j^2 = |r_j|^2 / (N - n_b); the covariance of beta is
sigma^2 (W^T W)^-1 of the weighted stack W (sigma^2 of about 1 once weighted). A stack that does not excite every base
parameter is refused, naming the ones it misses.

``physical=True`` solves instead for the whole standard parameter vector theta with
every body's pseudo-inertia [[tr(I)/2 1 - I, h], [h^T, m]] positive semidefinite (Wensing,
Kim and Slotine 2017) and non-negative friction and armature, by cvxpy: the weighted
least-squares misfit |R (P theta - beta_ls)|^2
(R the Cholesky factor of the weighted Gram matrix) plus PRIOR_WEIGHT times |theta - theta_spec|^2, which picks, among the parameter sets with
the same base parameters, the one nearest the spec's.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.linalg
import scipy.signal
import sympy as sp

from ctgen.build.host import compile_function
from ctgen.common import csv_table
from ctgen.common.errors import SpecError
from ctgen.common.text import toml_comment, toml_string
from ctgen.dynamics.base_parameters import BaseParameters, base_parameters, numeric_base_regressor
from ctgen.dynamics.chain import Chain, chain_from_spec
from ctgen.dynamics.regressor import BODY_FIELDS, JOINT_FIELDS, body_inertial, standard_values
from ctgen.spec.payload import Payload
from ctgen.spec.types import RobotSpec

#: Low-pass cut-off of the derivative filter when none is given (Hz): ten times the top
#: harmonic of ``ctgen excite``'s default trajectory (5 harmonics of a 10 s period).
DEFAULT_CUTOFF_HZ = 5.0
#: Order of the Butterworth filter (run twice by filtfilt: order 8, zero phase).
FILTER_ORDER = 4
#: Samples are uniform when every step is within this of the median (relative): the
#: simulator logs fixed steps, printed to 17 digits.
UNIFORM_STEP = 1e-6
#: Shortest sample period (s), a log at 1 MHz: beyond any joint controller's (servo loops
#: run at 1 to 40 kHz). Samples 1e-300 s apart made the derivatives overflow and the filter
#: fail with a traceback (issue 23); from this period on, with every value at most
#: csv_table.MAX_VALUE, dq stays below 1e18 and ddq below 1e30.
MIN_STEP = 1e-6
#: Lowest cut-off the filter takes, as a fraction of the Nyquist frequency. Below it the
#: Butterworth filter's transfer-function coefficients (scipy's b, a) lose the precision the
#: filtered positions need; measured against the same filter in second-order sections, the
#: filtered signal is off by 4e-6 of its amplitude at 1e-3, 1.5e-4 at 5e-4 and 2e11 at 3e-5,
#: and below about 1e-7 filtfilt's initial state is a singular linear system.
MIN_CUTOFF_RATIO = 1e-3
#: At least this many samples after the ends are cut, and at least as many rows as base
#: parameters times this (fewer leave the standard deviations meaningless).
MIN_SAMPLES = 20
ROWS_PER_PARAMETER = 3
#: A base parameter is excited when its column of the unit-column stack has a QR diagonal
#: above this (relative): computed from the Gram matrix, whose rounding leaves 1e-8 where a
#: parameter is not excited at all; below 1e-6 it could be identified only with a condition
#: number beyond 1e6, i.e. not in practice.
EXCITATION_TOLERANCE = 1e-6
#: Relative weight of the spec's own parameters in the physical fit (module docstring):
#: small against the data, enough to fix the directions the data cannot see.
PRIOR_WEIGHT = 1e-6


@dataclass(frozen=True)
class Samples:
    """Logged joint data, shape (N, n) each but ``t``, (N,)."""

    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    tau: np.ndarray


@dataclass
class Identification:
    """What ``ctgen identify`` found.

    Attributes
    ----------
    robot : str
    names, expressions : list of str
        The base parameters and their combinations of standard parameters.
    values, std : numpy.ndarray, shape (n_b,)
        Estimates and standard deviations.
    condition_number : float
        Of the stacked base regressor (unweighted).
    residual_rms : numpy.ndarray, shape (n,)
        Torque residual per joint on the data (N m or N).
    samples : int
    validation_rms : numpy.ndarray or None
        The same on ``--validate`` data.
    physical : numpy.ndarray or None
        The physically consistent standard parameters (``--physical``).
    physical_rms : numpy.ndarray or None
        Torque residual per joint with them.
    covariance : numpy.ndarray or None, shape (n_b, n_b)
        Of the estimates (``std`` is the root of its diagonal): what a quantity linear in
        the base parameters inherits from the noise.
    """

    robot: str
    names: list
    expressions: list
    values: np.ndarray
    std: np.ndarray
    condition_number: float
    residual_rms: np.ndarray
    samples: int
    weights: np.ndarray
    validation_rms: np.ndarray | None = None
    physical: np.ndarray | None = None
    physical_rms: np.ndarray | None = None
    standard_names: tuple = field(default_factory=tuple)
    covariance: np.ndarray | None = None

    @property
    def relative_std(self) -> np.ndarray:
        """std / |value| in percent (inf for a value of zero)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.values != 0, 100 * self.std / np.abs(self.values), np.inf)

    def to_dict(self) -> dict:
        """JSON-ready: ``base_parameters`` ({name, expression, value, std}), ``condition_number``,
        ``residual_rms``, ``samples``, and ``validation_residual_rms``, ``physical`` when computed."""
        out = {
            "robot": self.robot,
            "base_parameters": [{"name": n, "expression": e, "value": float(v), "std": float(s)}
                                for n, e, v, s in zip(self.names, self.expressions, self.values, self.std)],
            "condition_number": float(self.condition_number),
            "residual_rms": [float(r) for r in self.residual_rms],
            "samples": int(self.samples),
        }
        if self.validation_rms is not None:
            out["validation_residual_rms"] = [float(r) for r in self.validation_rms]
        if self.physical is not None:
            out["physical"] = {"standard_parameters": dict(zip(self.standard_names, map(float, self.physical))),
                               "residual_rms": [float(r) for r in self.physical_rms]}
        return out

    def text(self) -> str:
        width = max(len(n) for n in self.names)
        rows = [(f"{self.robot}: {self.samples} samples, {len(self.names)} base parameters, condition number "
                 f"{self.condition_number:.4g}"),
                f"  {'name':<{width}} {'value':>13} {'std':>11} {'rel. std':>9}  combination"]
        for n, e, v, s, r in zip(self.names, self.expressions, self.values, self.std, self.relative_std):
            rows.append(f"  {n:<{width}} {v:>13.6g} {s:>11.3g} {r:>8.3g}%  {e}")
        rows.append("torque residual RMS per joint (data): " + ", ".join(f"{r:.4g}" for r in self.residual_rms))
        if self.validation_rms is not None:
            rows.append("torque residual RMS per joint (validation): "
                        + ", ".join(f"{r:.4g}" for r in self.validation_rms))
        if self.physical_rms is not None:
            rows.append("physically consistent set (pseudo-inertias PSD): torque residual RMS per joint "
                        + ", ".join(f"{r:.4g}" for r in self.physical_rms))
        return "\n".join(rows)


# -- data ------------------------------------------------------------------------------


def read_csv(path: Path | str, n: int) -> tuple[np.ndarray, dict]:
    """The columns ``t``, ``q1..qn``, ``tau1..taun`` and, if present, ``dq1..dqn`` of a CSV,
    read by the rules of every CSV input (:mod:`ctgen.common.csv_table`).

    Returns
    -------
    t : numpy.ndarray, shape (N,)
        Sample times (s).
    columns : dict
        ``"q"`` (rad or m), ``"tau"`` (N m or N) and maybe ``"dq"`` (rad/s or m/s), each
        shape (N, n).

    Raises
    ------
    SpecError
        Naming the file, the line and column, and what breaks the rules.
    """
    q, tau, dq = ([f"{group}{i + 1}" for i in range(n)] for group in ("q", "tau", "dq"))
    table = csv_table.read_table(path, "the data", ["t", *q, *tau], [dq])
    columns = {"q": table.block(q), "tau": table.block(tau)}
    if dq[0] in table.names:
        columns["dq"] = table.block(dq)
    return table.column("t"), columns


def samples_from_csv(path: Path | str, n: int, cutoff: float | None = None) -> Samples:
    """Read ``path`` and estimate dq (if absent) and ddq by the zero-phase filtered
    derivative (module docstring); the ends are cut.

    Parameters
    ----------
    path : path
    n : int
        Joints.
    cutoff : float, optional
        Low-pass cut-off (Hz), DEFAULT_CUTOFF_HZ by default; at or above the Nyquist
        frequency nothing is filtered.

    Raises
    ------
    SpecError
        The file breaks the rules of a CSV input, or its samples are too few, not at uniform
        times, closer than MIN_STEP, or too fast for the filter at ``cutoff``.
    """
    source = str(path)
    t, columns = read_csv(path, n)
    if t.size < MIN_SAMPLES:
        raise SpecError(source, "", f"too few samples: {t.size} rows (at least {MIN_SAMPLES})")
    step = _sample_period(t, source)
    rate = 1.0 / step
    cutoff = DEFAULT_CUTOFF_HZ if cutoff is None else cutoff
    filtering = _filters(cutoff, rate, source)
    edge = max(2, int(np.ceil(rate / cutoff))) if filtering else 2
    keep = slice(edge, t.size - edge)
    if t[keep].size < MIN_SAMPLES:  # before filtering: it would be work thrown away
        raise SpecError(source, "", f"too few samples: {t.size} rows, {t[keep].size} once the filter's ends are "
                                    f"cut (at least {MIN_SAMPLES}; a higher --cutoff cuts less)")
    filtered = _low_pass(cutoff, rate) if filtering else (lambda x: x)
    q = filtered(columns["q"])
    dq = filtered(columns["dq"]) if "dq" in columns else np.gradient(q, step, axis=0)
    ddq = np.gradient(dq, step, axis=0)
    return Samples(t[keep], columns["q"][keep], dq[keep], ddq[keep], columns["tau"][keep])


def _sample_period(t: np.ndarray, source: str) -> float:
    """The period (s) of the sample times ``t``, shape (N,), refused unless uniform and at
    least MIN_STEP."""
    steps = np.diff(t)
    step = float(np.median(steps))
    if not step > 0 or np.max(np.abs(steps - step)) > UNIFORM_STEP * step:
        raise SpecError(source, "t", "the samples must be at uniform, increasing times")
    if step < MIN_STEP * (1 - UNIFORM_STEP):  # a log at 1 MHz passes, its rounded times too
        raise SpecError(source, "t", f"the samples are {step:.3g} s apart; at least {MIN_STEP:g} s, a log of at "
                                     f"most {1 / MIN_STEP:g} Hz")
    return step


def _filters(cutoff: float, rate: float, source: str) -> bool:
    """Whether samples at ``rate`` (Hz) are low-pass filtered at ``cutoff`` (Hz): not at or
    above the Nyquist frequency; refused below MIN_CUTOFF_RATIO of it."""
    if not (cutoff > 0 and math.isfinite(cutoff)):
        raise SpecError(source, "--cutoff", f"must be a positive number, got {cutoff}")
    nyquist = rate / 2
    if cutoff >= nyquist:
        return False
    if cutoff < MIN_CUTOFF_RATIO * nyquist:
        raise SpecError(source, "--cutoff", f"{cutoff:g} Hz is below {MIN_CUTOFF_RATIO:g} of the Nyquist frequency "
                                            f"{nyquist:g} Hz of samples {1 / rate:.3g} s apart, where the filter "
                                            f"loses its precision: at least {MIN_CUTOFF_RATIO * nyquist:g} Hz, "
                                            f"or the data decimated")
    return True


def _low_pass(cutoff: float, rate: float):
    b, a = scipy.signal.butter(FILTER_ORDER, cutoff / (rate / 2))
    return lambda x: scipy.signal.filtfilt(b, a, x, axis=0)


# -- the regressor over the samples ----------------------------------------------------


@dataclass(frozen=True)
class Model:
    """An arm ready for identification: chain, base parameters, compiled Y_b."""

    spec: RobotSpec
    chain: Chain
    base: BaseParameters
    regressor: object  # CompiledFunction of the mapped Y_b
    chunk: int

    def stack(self, samples: Samples) -> np.ndarray:
        """Y_b at every sample, rows sample by sample: shape (N n, n_b)."""
        return evaluate_over(self.regressor, self.chunk, samples, self.base.count).reshape(-1, self.base.count)


def evaluate_over(function, chunk: int, samples: Samples, width: int) -> np.ndarray:
    """A compiled function of (q, dq, ddq) with an (n, width) output
    (:func:`ctgen.build.host.compile_function`, ``chunk`` states a call) at every sample:
    shape (N, n, width)."""
    n, count = samples.q.shape[1], samples.t.size
    out = np.empty((count, n, width))
    padded = -(-count // chunk) * chunk
    inputs = [np.zeros((padded, n)) for _ in range(3)]
    for buffer, values in zip(inputs, (samples.q, samples.dq, samples.ddq)):
        buffer[:count] = values
    for start in range(0, count, chunk):
        size = min(chunk, count - start)
        block = function(*(x[start:start + chunk].T for x in inputs))[0]  # (n, width chunk)
        out[start:start + size] = block.reshape(n, chunk, -1).transpose(1, 0, 2)[:size]
    return out


def identifiable_chain(spec: RobotSpec) -> Chain:
    """The chain of ``spec``, refused for an explicit-dynamics spec (no bodies, no regressor).

    Raises
    ------
    SpecError
    """
    if spec.explicit is not None:
        raise SpecError(spec.source, "", "an explicit-dynamics spec gives M directly and has no bodies, "
                                         "hence no parameter regressor to identify")
    return chain_from_spec(spec)


def identification_model(spec: RobotSpec) -> Model:
    """Chain, base parameters and the compiled base regressor of ``spec``.

    Raises
    ------
    SpecError
        An explicit-dynamics spec (no bodies, no regressor).
    """
    chain = identifiable_chain(spec)
    base = base_parameters(chain, spec.parameter_values)
    compiled, chunk = compile_function(numeric_base_regressor(chain, spec.parameter_values, base))
    return Model(spec, chain, base, compiled, chunk)


# -- least squares ----------------------------------------------------------------------


def per_joint_rms(residual: np.ndarray, n: int) -> np.ndarray:
    """RMS per joint, shape (n,), of a residual stacked sample by sample, shape (N n,)."""
    return np.sqrt(np.mean(residual.reshape(-1, n) ** 2, axis=0))


def joint_weights(residual: np.ndarray, parameters: int, tau: np.ndarray) -> np.ndarray:
    """Gautier's weights, shape (n,): 1 / sigma_j^2 of each joint's residual of an ordinary
    least-squares fit, ``residual`` shape (N, n), sigma_j^2 = |r_j|^2 / (N - parameters);
    equal weights where the residual vanishes (noise-free data), below 1e-12 of the
    torques' RMS (``tau``, any shape)."""
    sigma = np.sqrt(np.sum(residual ** 2, axis=0) / max(residual.shape[0] - parameters, 1))
    floor = 1e-12 * max(float(np.sqrt(np.mean(tau ** 2))), 1e-300)
    return 1.0 / np.maximum(sigma, floor) ** 2


def unexcited(gram: np.ndarray, names: tuple) -> list[str]:
    """The parameters (``names``: base parameters, or a payload's) the stack does not
    excite, from its Gram matrix W^T W: the QR diagonal of the unit-column stack is that of
    the Cholesky factor of the scaled Gram matrix, pivoted (the small QR of that factor)."""
    norms = np.sqrt(np.clip(np.diag(gram), 0.0, None))
    live = norms > 0
    scaled = gram / np.outer(np.where(live, norms, 1.0), np.where(live, norms, 1.0))
    eigenvalues, vectors = np.linalg.eigh(scaled)
    factor = (vectors * np.sqrt(np.clip(eigenvalues, 0.0, None))).T  # factor^T factor = scaled
    R, pivots = scipy.linalg.qr(factor, mode="r", pivoting=True)
    diagonal = np.abs(np.diag(R))
    rank = int(np.sum(diagonal > EXCITATION_TOLERANCE * max(diagonal[0], 1e-300)))
    return [names[j] for j in sorted(set(pivots[rank:]) | set(np.flatnonzero(~live)))]


def times(matrix: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """``matrix @ vector``, shapes (m, k) and (k,), by numpy's own loop (einsum), not BLAS.

    A threaded BLAS splits such a product (and W^T tau, and the weighted sum of the joints'
    Gram matrices, which :func:`identify` forms by einsum too) at places that depend on its
    number of threads, and the sums it splits end in other bits: of 48 UR5 logs, 33 of the 288
    residual RMS values and the standard deviations of 6 logs differed in their last bits
    between 1 and 2 OpenBLAS threads, so that a fleet's numbers depended on where its logs ran
    (:mod:`ctgen.identify.fleet`). The Gram matrices W_j^T W_j, the bulk of the work, stay
    BLAS's: its threads split their output, not the sums (the same bits with 1, 2 and 3
    threads on those logs)."""
    return np.einsum("ik,k->i", matrix, vector)


def identify(model: Model, samples: Samples, source: str = "data", validation: Samples | None = None,
             physical: bool = False) -> Identification:
    """Weighted least squares for the base parameters (module docstring).

    The stack enters only through each joint's Gram matrix W_j^T W_j and W_j^T tau_j
    (one pass of matrix products over it; the QR of the whole 100 000-sample stack of a
    7-joint arm would take several times longer), which is accurate while the condition
    number stays far below 1e8.

    Raises
    ------
    SpecError
        Fewer rows than ROWS_PER_PARAMETER per base parameter, or a stack that does not
        excite every base parameter (named).
    """
    n, base = model.chain.nq, model.base
    count = samples.t.size
    if count * n < ROWS_PER_PARAMETER * base.count:
        raise SpecError(source, "", f"too few samples: {count} states of {n} joints for {base.count} base "
                                    f"parameters (at least {-(-ROWS_PER_PARAMETER * base.count // n)} states)")
    W = model.stack(samples)
    tau = samples.tau.reshape(-1)
    by_joint = W.reshape(count, n, -1)
    grams = np.array([by_joint[:, j].T @ by_joint[:, j] for j in range(n)])
    moments = np.einsum("kjb,kj->jb", by_joint, samples.tau)  # W_j^T tau_j, not by BLAS (see times)
    missing = unexcited(grams.sum(axis=0), base.names)
    if missing:
        raise SpecError(source, "", f"the data do not excite {len(missing)} of the {base.count} base parameters, "
                                    f"which cannot be identified: {', '.join(missing)} (use a richer trajectory, "
                                    "e.g. ctgen excite)")
    beta = np.linalg.solve(grams.sum(axis=0), moments.sum(axis=0))  # ordinary least squares
    weights = joint_weights((tau - times(W, beta)).reshape(-1, n), base.count, tau)
    gram = np.einsum("j,jab->ab", weights, grams)
    beta = np.linalg.solve(gram, np.einsum("j,jb->b", weights, moments))
    residual = (tau - times(W, beta)).reshape(-1, n)
    variance = float(np.sum(weights * np.sum(residual ** 2, axis=0))) / max(count * n - base.count, 1)
    covariance = variance * np.linalg.inv(gram)
    eigenvalues = np.linalg.eigvalsh(grams.sum(axis=0))
    result = Identification(
        model.spec.name, list(base.names), base.readable(), beta, np.sqrt(np.diag(covariance)),
        float(np.sqrt(eigenvalues[-1] / eigenvalues[0])), per_joint_rms(residual, n), count, np.sqrt(weights),
        standard_names=base.standard, covariance=covariance)
    if validation is not None:
        Wv = model.stack(validation)
        result.validation_rms = per_joint_rms(validation.tau.reshape(-1) - times(Wv, beta), n)
    if physical:
        result.physical = physical_parameters(model, np.linalg.cholesky(gram).T, beta)
        P = base.projection(model.spec.parameter_values)
        result.physical_rms = per_joint_rms(tau - times(W, P @ result.physical), n)
    return result


def physical_parameters(model: Model, R: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """theta with every pseudo-inertia PSD nearest the least-squares fit (module docstring)."""
    import cvxpy as cp

    n, base = model.chain.nq, model.base
    values = model.spec.parameter_values
    P = base.projection(values)
    prior = standard_values(model.chain, values)
    theta = cp.Variable(prior.size)
    width = len(BODY_FIELDS)
    constraints = []
    for i in range(n):
        p = theta[width * i:width * (i + 1)]
        inertia = cp.bmat([[p[4], p[5], p[7]], [p[5], p[6], p[8]], [p[7], p[8], p[9]]])
        h = cp.reshape(p[1:4], (3, 1), order="F")
        sigma = 0.5 * cp.trace(inertia) * np.eye(3) - inertia
        constraints.append(cp.bmat([[sigma, h], [h.T, cp.reshape(p[0], (1, 1), order="F")]]) >> 0)
    constraints.append(theta[width * n:] >= 0)  # viscous, Coulomb, armature
    R = R / np.sqrt(float(np.sum(R ** 2)) / prior.size)  # the misfit scaled to about 1 (the solver's tolerances)
    objective = cp.sum_squares(R @ (P @ theta - beta)) + PRIOR_WEIGHT * cp.sum_squares(theta - prior)
    problem = cp.Problem(cp.Minimize(objective), constraints)
    problem.solve(solver=cp.CLARABEL)
    if theta.value is None or problem.status not in ("optimal", "optimal_inaccurate"):
        raise SpecError(model.spec.source, "--physical", f"the semidefinite program failed ({problem.status})")
    return np.asarray(theta.value, float)


# -- the identified arm as a spec ------------------------------------------------------


def _number(value) -> str:
    text = repr(float(value))
    return text if any(c in text for c in ".en") else text + ".0"


def _vector(values) -> str:
    return "[" + ", ".join(_number(v) for v in values) + "]"


def _value(expr, values: dict) -> float:
    return float(sp.sympify(expr).subs(values))


def link_frame(joint, values: dict) -> tuple[np.ndarray, np.ndarray]:
    """The rotation R_B, shape (3, 3), and offset p_B (m), shape (3,), of a chain joint's
    transform after its motion (its ``after``, ``values`` put in): a point at x in the
    link frame (the spec's frame of the body) is at R_B x + p_B in the joint frame, the
    frame of the standard parameters."""
    after = np.array(sp.Matrix(joint.after).subs(values).evalf(), dtype=float)
    return after[:3, :3], after[:3, 3]


def spec_text(spec: RobotSpec, chain: Chain, theta: np.ndarray, note: str,
              writer: str = "ctgen identify --physical", payload: Payload | None = None) -> str:
    """A TOML spec of ``spec``'s arm with the standard parameters ``theta``: the same
    kinematics as numbers (DH and origin rows as they were; a URDF's merged joint
    transforms as ``origin`` xyz/rpy), each link's mass, centre of mass and inertia in its
    link frame, and the joints' friction and armature. URDF joint limits are not kept (a
    TOML spec has none). ``writer`` names the command in the first comment; ``payload``
    (its ``link`` a joint's name), if given, is written as the spec's ``[payload]``."""
    from scipy.spatial.transform import Rotation

    values = spec.parameter_values
    n = spec.nq
    lines = [f"# Written by {writer}: {toml_comment(note)}",
             f"name = {toml_string(spec.name)}",
             f"description = {toml_string(spec.description)}",
             f"gravity = {_vector(_value(g, values) for g in spec.gravity)}", ""]
    for i, (joint, link_joint) in enumerate(zip(spec.joints, chain.joints)):
        mass, com, inertia = body_inertial(theta, i)
        r_b, p_b = link_frame(link_joint, values)
        com_link = r_b.T @ (com - p_b)
        inertia_link = r_b.T @ inertia @ r_b
        lines += ["[[joints]]", f"name = {toml_string(joint.name)}", f"type = {toml_string(joint.type)}"]
        if joint.placement in ("dh", "mdh"):
            dh = ", ".join(f"{k} = {_number(_value(joint.dh[k], values))}" for k in ("a", "alpha", "d", "theta"))
            lines.append(f"{joint.placement} = {{ {dh} }}")
        else:
            if joint.placement == "origin":
                xyz = [_value(v, values) for v in joint.origin_xyz]
                rpy = [_value(v, values) for v in joint.origin_rpy]
            else:
                matrix = np.array(joint.origin_matrix.subs(values).evalf(), dtype=float)
                with warnings.catch_warnings():  # gimbal lock: any of the equivalent angles will do
                    warnings.simplefilter("ignore", UserWarning)
                    xyz, rpy = matrix[:3, 3], Rotation.from_matrix(matrix[:3, :3]).as_euler("xyz")
            lines.append(f"origin = {{ xyz = {_vector(xyz)}, rpy = {_vector(rpy)} }}")
            lines.append(f"axis = {_vector(_value(a, values) for a in joint.axis)}")
        start = len(BODY_FIELDS) * n + len(JOINT_FIELDS) * i
        viscous, coulomb, armature = theta[start:start + 3]
        entries = ", ".join(f"{k} = {_number(inertia_link[r, c])}"
                            for k, (r, c) in zip(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"),
                                                 ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))))
        lines += [f"mass = {_number(max(mass, 0.0))}", f"com = {_vector(com_link)}", f"inertia = {{ {entries} }}",
                  f"viscous = {_number(max(viscous, 0.0))}", f"coulomb = {_number(max(coulomb, 0.0))}",
                  f"armature = {_number(max(armature, 0.0))}", ""]
    if payload is not None:
        entries = ", ".join(f"{k} = {_number(v)}" for k, v in zip(("ixx", "iyy", "izz", "ixy", "ixz", "iyz"),
                                                                  payload.inertia))
        lines += ["[payload]", f"mass = {_number(payload.mass)}", f"com = {_vector(payload.com)}",
                  f"inertia = {{ {entries} }}", f"link = {toml_string(payload.link)}", ""]
    return "\n".join(lines)
