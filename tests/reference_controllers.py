"""Independent numpy reference for the computed-torque-like controllers of Lewis et al.
Table 3.4-1 / Fig. 3.4-6 on the book's two-link arm, and a closed loop around them.

Written from the book, on top of ``reference_planar2`` (equation (1) typed into numpy);
nothing here imports ctgen. e = qr - q, e' = dqr - dq, z = integral of e.
"""

from __future__ import annotations

import numpy as np
import reference_planar2 as book

#: The book's arm: m1, m2 (kg), a1, a2 (m), g (m/s^2).
NOMINAL = dict(m1=book.M1, m2=book.M2, a1=book.A1, a2=book.A2, g=book.GRAVITY)


def law_torque(name, q, dq, z, qr, dqr, ddqr, kp, kv, ki, model=None):
    """tau of controller ``name`` (the laws of Table 3.4-1), shape (2,); ``model`` overrides
    parameters of NOMINAL in the controller's M, N, G (its own estimate of the arm)."""
    p = {**NOMINAL, **(model or {})}
    e, de = qr - q, dqr - dq
    M = book.inertia_matrix(q, p["m1"], p["m2"], p["a1"], p["a2"])
    G = book.gravity_terms(q, p["m1"], p["m2"], p["a1"], p["a2"], p["g"])
    N = book.velocity_terms(q, dq, p["m2"], p["a1"], p["a2"]) + G
    if name == "ct_pd":  # eq. (3.4-14)
        return M @ (ddqr + kv * de + kp * e) + N
    if name == "ct_pid":  # Fig. 3.4-6 with Ki
        return M @ (ddqr + kv * de + kp * e + ki * z) + N
    if name == "pd_gravity":
        return kv * de + kp * e + G
    if name == "pd_joint":
        return kv * de + kp * e
    if name == "pid_joint":
        return kv * de + kp * e + ki * z
    if name == "ct_approx":  # M_hat = diag(M), N_hat = G
        return np.diag(np.diag(M)) @ (ddqr + kv * de + kp * e) + G
    raise ValueError(name)


INTEGRAL_LAWS = ("ct_pid", "pid_joint")


def closed_loop(name, x0, t_end, h, kp, kv, ki, timing="continuous", sample_period=None,
                tau_max=None, disturbance=None, model=None):
    """Fixed-step RK4 of M qdd + N + tau_d = tau under law ``name``, sine reference (5).

    x = [q, dq, z]; z (two entries, zero at t = 0) is integrated with the plant in
    continuous timing; in ``sampled`` timing the law runs at multiples of
    sample_period, its torque is held, and z += Ts e at each sample (forward Euler).
    ``tau_max`` clips the torque; ``disturbance(t)`` gives tau_d; ``model`` is the
    controller's parameter estimate (the plant keeps NOMINAL). Returns the times
    and the states [q, dq] at them.
    """
    steps = int(round(t_end / h))
    per_sample = 1 if sample_period is None else int(round(sample_period / h))
    ts = per_sample * h
    x = np.concatenate([np.asarray(x0, float), np.zeros(2)])
    tau_d = disturbance or (lambda t: np.zeros(2))

    def actuator(tau):
        return tau if tau_max is None else np.clip(tau, -np.asarray(tau_max), np.asarray(tau_max))

    def torque(xs, ref):
        return actuator(law_torque(name, xs[:2], xs[2:4], xs[4:], *ref, kp, kv, ki, model))

    held = None
    states = [x[:4].copy()]
    for k in range(steps):
        t = k * h
        if timing == "sampled" and k % per_sample == 0:
            ref = book.sine_reference(t)
            held = torque(x, ref)
            if name in INTEGRAL_LAWS:
                x[4:] += ts * (ref[0] - x[:2])

        def f(s, xs):
            ref = book.sine_reference(s)
            tau = held if timing == "sampled" else torque(xs, ref)
            qdd = book.forward_dynamics(xs[:2], xs[2:4], tau - tau_d(s))
            dz = (ref[0] - xs[:2]) if (name in INTEGRAL_LAWS and timing != "sampled") else np.zeros(2)
            return np.concatenate([xs[2:4], qdd, dz])

        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        states.append(x[:4].copy())
    return np.arange(steps + 1) * h, np.array(states)


def inverse_inertia_bound(samples: int = 20001) -> float:
    """m_bar = sup_q ||M(q)^-1||_2 = 1 / min_q lambda_min(M(q)) for eq. (1); M depends on
    q2 only, so a fine grid over one period of q2 finds it (it sits at q2 = 0)."""
    grid = np.linspace(-np.pi, np.pi, samples)
    return 1.0 / min(np.linalg.eigvalsh(book.inertia_matrix(np.array([0.0, q2])))[0] for q2 in grid)
