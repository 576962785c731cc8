"""Simulate, robust: the bound rho of ``robust_ct``'s outer loop from the uncertainty the
user states, and the ultimate bound on the tracking error it gives.

The law (ctgen.codegen.laws, docs/controllers.md) is tau = M_hat (u) + N_hat with
u = ddqr + Kv e' + Kp e + w. On the plant M qdd + N = tau the error obeys

    e'' = -Kp e - Kv e' - w + eta,    eta = M^-1 ((M - M_hat) u + N - N_hat).

With E = I - M^-1 M_hat, |E| <= alpha < 1 and |M^-1 (N - N_hat)| <= beta, and |w| <= rho,
|eta| <= alpha (|u~| + rho) + beta (u~ = u - w), which is <= rho when

    rho >= (alpha |u~| + beta) / (1 - alpha).

:func:`model_error_bound` takes the largest right-hand side over the stated box of plant
parameters (``--uncertain NAME=LO:HI``, ctgen.spec.uncertain: its vertices and centre, or
Sobol points beyond MAX_VERTEX_NAMES names) and every logged step of the run's reference,
on the reference (q = qr, dq = dqr, u~ = ddqr). It is a search over those points, not a
proof: M^-1 is not affine in the parameters, and a run that leaves the reference's
neighbourhood sees other states. The tests check it along runs: the model error's
acceleration of the run itself stays within rho.

With |eta| <= rho, V = x^T P x (x = (e, e') per joint, P of A^T P + P A = -I) has
dV/dt <= -|x|^2 + rho eps / 2 (inside the boundary layer |z| <= eps, z = B^T P x, the term
2 z^T (eta - rho z / eps) is at most rho eps / 2; outside it is <= 0), so V ends below
c = lambda_max(P) rho eps / 2 and |e_i| below sqrt(c / s_i), s_i = p11 - p12^2 / p22 the
least V of joint i per unit e_i^2 (:func:`ultimate_bound`).
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.stats import qmc

from ctgen.build.host import compile_function
from ctgen.codegen.laws import lyapunov_blocks
from ctgen.codegen.pipeline import GenerationOptions, symbolic_model
from ctgen.common.errors import OptionError, UsageError
from ctgen.spec.types import RobotSpec
from ctgen.spec.uncertain import UncertainModel, parse_option, resolve

#: The field of the options these errors name.
FIELD = "robust.uncertain"
#: Up to this many uncertain names the box is searched at its 2^m vertices and centre;
#: beyond, at SOBOL_POINTS Sobol points and the centre.
MAX_VERTEX_NAMES = 6
SOBOL_POINTS = 64
#: States per compiled call of M and N.
BATCH = 1024


@dataclass(frozen=True)
class ModelErrorBound:
    """rho and what it is made of.

    Attributes
    ----------
    rho : float
        The bound on |eta| (rad/s^2).
    alpha, beta : float
        The largest |I - M^-1 M_hat| (2-norm) and |M^-1 (N - N_hat)| (rad/s^2) found.
    points, samples : int
        Points of the box and reference samples searched.
    """

    rho: float
    alpha: float
    beta: float
    points: int
    samples: int


def box_points(model: UncertainModel) -> np.ndarray:
    """The plant's uncertain quantities to search, shape (points, names): the vertices of
    the box and its nominal point, or Sobol points beyond MAX_VERTEX_NAMES names."""
    low = np.array([u.low for u in model.uncertain])
    high = np.array([u.high for u in model.uncertain])
    if len(low) <= MAX_VERTEX_NAMES:
        corners = np.array(list(itertools.product(*zip(low, high))), float)
    else:
        corners = qmc.scale(qmc.Sobol(len(low), seed=1).random(SOBOL_POINTS), low, high)
    return np.vstack([model.nominal, corners])


def _mass_and_bias(spec: RobotSpec):
    """A compiled (q, dq, p) -> (M, N) over BATCH states per call."""
    model = symbolic_model(spec, GenerationOptions(symbolic_parameters=True))
    function = ca.Function("mass_and_bias", [model.q, model.dq, model.p], [model.M, model.N])
    return compile_function(function, BATCH)[0]


def _evaluate(batched, n: int, q: np.ndarray, dq: np.ndarray, p: np.ndarray):
    """M (N, n, n) and N (N, n) at N states with one parameter vector p."""
    total = q.shape[0]
    M, bias = np.empty((total, n, n)), np.empty((total, n))
    column = np.tile(p.reshape(-1, 1), (1, BATCH))
    for begin in range(0, total, BATCH):
        end = min(begin + BATCH, total)
        pad = BATCH - (end - begin)
        qb = np.pad(q[begin:end], ((0, pad), (0, 0)), mode="edge").T
        dqb = np.pad(dq[begin:end], ((0, pad), (0, 0)), mode="edge").T
        m, b = batched(qb, dqb, column)
        M[begin:end] = np.asarray(m).reshape(n, BATCH, n).transpose(1, 0, 2)[: end - begin]
        bias[begin:end] = np.asarray(b).T[: end - begin]
    return M, bias


def model_error_bound(spec: RobotSpec, ranges: list[str], qr: np.ndarray, dqr: np.ndarray,
                      ddqr: np.ndarray) -> ModelErrorBound:
    """rho for a controller with ``spec``'s own model and a plant anywhere in the box
    ``ranges`` (``NAME=LO:HI`` strings, ctgen.spec.uncertain), along the reference samples
    qr, dqr, ddqr (each shape (samples, n)); see the module docstring.

    Raises
    ------
    OptionError
        Naming ``robust.uncertain``: no ranges, or a plant in the box whose |E| reaches 1
        (no robust bound of this form exists there).
    """
    if not ranges:
        raise OptionError(FIELD, "robust_ct needs the uncertainty its bound covers (e.g. payload.mass=0:3), "
                                 "or robust.rho itself")
    try:
        model = resolve(spec, [parse_option(text) for text in ranges])
    except OptionError:
        raise
    except UsageError as exc:  # the parser's and the resolver's: their message names --uncertain
        raise OptionError(FIELD, str(exc).removeprefix("--uncertain ")) from None
    n = spec.nq
    batched = _mass_and_bias(model.spec)
    M_hat, N_hat = _evaluate(batched, n, qr, dqr, model.nominal_p)
    points = box_points(model)
    rho = alpha_max = beta_max = 0.0
    u_norm = np.linalg.norm(ddqr, axis=1)
    for theta in points:
        M, bias = _evaluate(batched, n, qr, dqr, model.plant_parameters(theta))
        E = np.eye(n) - np.linalg.solve(M, M_hat)
        alpha = np.linalg.norm(E, ord=2, axis=(1, 2))
        beta = np.linalg.norm(np.linalg.solve(M, (bias - N_hat)[..., None])[..., 0], axis=1)
        worst = int(np.argmax(alpha))
        if alpha[worst] >= 1:
            where = ", ".join(f"{u.name} = {v:g}" for u, v in zip(model.uncertain, theta))
            raise OptionError(FIELD, f"with {where} the model error is too large for a robust bound: "
                                     f"|I - M^-1 M_hat| = {alpha[worst]:.3g} >= 1 at reference sample {worst}")
        rho = max(rho, float(np.max((alpha * u_norm + beta) / (1 - alpha))))
        alpha_max, beta_max = max(alpha_max, float(alpha.max())), max(beta_max, float(beta.max()))
    return ModelErrorBound(rho, alpha_max, beta_max, len(points), qr.shape[0])


def ultimate_bound(kp, kv, rho: float, eps: float) -> np.ndarray:
    """The ultimate bound on |e_i| (rad) per joint for gains kp, kv (shape (n,)), a model
    error within rho (rad/s^2) and the boundary layer eps (module docstring)."""
    kp, kv = np.asarray(kp, float), np.asarray(kv, float)
    p11, p12, p22 = lyapunov_blocks(kp, kv)
    largest = max(float(np.linalg.eigvalsh(np.array([[a, b], [b, c]]))[-1]) for a, b, c in zip(p11, p12, p22))
    level = largest * rho * eps / 2
    return np.sqrt(level / (p11 - p12 ** 2 / p22))
