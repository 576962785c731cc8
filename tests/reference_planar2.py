"""Independent numpy reference for the two-link planar arm, written from the textbook.

Equation (1) of Example 3.4-1 (Lewis, Dawson and Abdallah), the PD computed-torque law
(3.4-14), the sinusoidal reference (5) and a fixed-step RK4 closed loop like TRESP. Nothing
here imports ctgen: it is the yardstick the generated C is measured with.
"""

from __future__ import annotations

import numpy as np

M1 = M2 = 1.0  # kg
A1 = A2 = 1.0  # m
GRAVITY = 9.8  # m/s^2


def inertia_matrix(q, m1=M1, m2=M2, a1=A1, a2=A2):
    c2 = np.cos(q[1])
    m11 = (m1 + m2) * a1**2 + m2 * a2**2 + 2 * m2 * a1 * a2 * c2
    m12 = m2 * a2**2 + m2 * a1 * a2 * c2
    return np.array([[m11, m12], [m12, m2 * a2**2]])


def velocity_terms(q, dq, m2=M2, a1=A1, a2=A2):
    s2 = np.sin(q[1])
    return np.array([
        -m2 * a1 * a2 * (2 * dq[0] * dq[1] + dq[1] ** 2) * s2,
        m2 * a1 * a2 * dq[0] ** 2 * s2,
    ])


def gravity_terms(q, m1=M1, m2=M2, a1=A1, a2=A2, g=GRAVITY):
    c1, c12 = np.cos(q[0]), np.cos(q[0] + q[1])
    return np.array([(m1 + m2) * g * a1 * c1 + m2 * g * a2 * c12, m2 * g * a2 * c12])


def nonlinear_terms(q, dq):
    return velocity_terms(q, dq) + gravity_terms(q)


def coriolis_matrix(q, dq, m2=M2, a1=A1, a2=A2):
    """The Christoffel-symbol C of eq. (1): h = m2 a1 a2 sin q2 (Spong's form)."""
    h = m2 * a1 * a2 * np.sin(q[1])
    return np.array([[-h * dq[1], -h * (dq[0] + dq[1])], [h * dq[0], 0.0]])


def computed_torque_pd(q, dq, qr, dqr, ddqr, kp, kv):
    """Eq. (3.4-14): tau = M (ddqr + Kv edot + Kp e) + N."""
    u = ddqr + kv * (dqr - dq) + kp * (qr - q)
    return inertia_matrix(q) @ u + nonlinear_terms(q, dq)


def forward_dynamics(q, dq, tau):
    return np.linalg.solve(inertia_matrix(q), tau - nonlinear_terms(q, dq))


def sine_reference(t, amplitude=0.1, period=2.0):
    """Eq. (5): theta1d = g1 sin(2 pi t / T), theta2d = g2 cos(2 pi t / T)."""
    w = 2 * np.pi / period
    qr = amplitude * np.array([np.sin(w * t), np.cos(w * t)])
    dqr = amplitude * w * np.array([np.cos(w * t), -np.sin(w * t)])
    ddqr = -(w**2) * qr
    return qr, dqr, ddqr


def closed_loop(x0, t_end, h, timing="book", kp=100.0, kv=20.0, sample_period=None):
    """RK4 closed loop like TRESP; returns times (k h) and states x = [q, dq] at them.

    timing ``continuous`` evaluates the reference at every stage; ``book`` holds the
    reference of the step's start over the step (SYSINP); ``sampled`` evaluates the
    controller at multiples of sample_period and holds the torque.
    """
    steps = int(round(t_end / h))
    per_sample = 1 if sample_period is None else int(round(sample_period / h))
    x = np.array(x0, dtype=float)
    times, states = [0.0], [x.copy()]
    tau_held = None
    for k in range(steps):
        t = k * h
        held = sine_reference(t)
        if timing == "sampled" and k % per_sample == 0:
            tau_held = computed_torque_pd(x[:2], x[2:], *held, kp, kv)

        def f(s, xs):
            if timing == "sampled":
                tau = tau_held
            else:
                ref = sine_reference(s) if timing == "continuous" else held
                tau = computed_torque_pd(xs[:2], xs[2:], *ref, kp, kv)
            return np.concatenate([xs[2:], forward_dynamics(xs[:2], xs[2:], tau)])

        k1 = f(t, x)
        k2 = f(t + h / 2, x + h / 2 * k1)
        k3 = f(t + h / 2, x + h / 2 * k2)
        k4 = f(t + h, x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        times.append((k + 1) * h)
        states.append(x.copy())
    return np.array(times), np.array(states)
