"""Egeland (1986) eqs (45)-(49) typed into numpy from the paper, importing nothing from ctgen.

Convention of the paper: M(q) qdd = n(q, dq) + tau. ``corrected=True`` applies the three
corrections the README explains (2 J23 C2 C23 in M11, + 2 J23 S3 dq2 dq3 and M3 C23 in n2).
"""

from __future__ import annotations

import numpy as np

J11, J22, J23, J33, M2, M3 = 2.0, 18.1, 8.0, 6.67, 12.5, 10.0


def inertia(q, corrected=False):
    _, q2, q3 = q
    C2, C3, C23 = np.cos(q2), np.cos(q3), np.cos(q2 + q3)
    J1 = J11 + J22 * C2**2 + J33 * C23**2 + (2 if corrected else 1) * J23 * C2 * C23
    return np.array([
        [J1, 0, 0],
        [0, J22 + 2 * J23 * C3 + J33, J23 * C3 + J33],
        [0, J23 * C3 + J33, J33],
    ])


def nonlinear(q, dq, corrected=False):
    """The paper's n (so that M qdd = n + tau)."""
    _, q2, q3 = q
    d1, d2, d3 = dq
    S2, C2, S3 = np.sin(q2), np.cos(q2), np.sin(q3)
    S23, C23 = np.sin(q2 + q3), np.cos(q2 + q3)
    n1 = 2 * (J23 * S2 * C23 + J22 * S2 * C2) * d1 * d2 + 2 * (J23 * S23 * C2 + J33 * S23 * C23) * d1 * (d2 + d3)
    n2 = (-(J23 * (C23 * S2 + C2 * S23) + J22 * C2 * S2 + J33 * C23 * S23) * d1**2 + J23 * S3 * d3**2
          + M2 * C2 + (1 if corrected else 2) * M3 * C23)
    if corrected:
        n2 += 2 * J23 * S3 * d2 * d3
    n3 = -(J23 * C2 * S23 + J33 * C23 * S23) * d1**2 - J23 * S3 * d2**2 + M3 * C23
    return np.array([n1, n2, n3])
