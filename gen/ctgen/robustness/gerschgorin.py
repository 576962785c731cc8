"""Robustness, Gerschgorin inclusion regions: block radii, rigorous regions, eigenvalues.

Pure numpy on the linearised closed loop of :mod:`ctgen.codegen.linearise` (A1, A2, F), batched
over any leading axes. Notation of Egeland (1986): the nominal loop has the 2x2 blocks
(F_nom)_ii = [[0, 1], [g_i1, g_i2]] with g_i1 = -kp_i, g_i2 = -kv_i, and the paper scales
each block by T_i = diag(1, |g_i1|^(1/2)) (eq 35).

Negative gains under the square roots. Eqs (35)-(42) write g_i1^(1/2) and g_i1^(-1),
but with the paper's own G = [-100 I | -20 I] g_i1 is negative. We use |g_i1| = kp_i
throughout, which is the real scaling T_i = diag(1, kp_i^(1/2)); then
T_i^-1 (F_nom)_ii T_i = [[0, s_i], [-s_i, -kv_i]] with s_i = kp_i^(1/2), and the
perturbation block (i, j) is the row [(A1_ij + kp_i d_ij) / s_i, (A2_ij + kv_i d_ij) s_j / s_i],
whose norm is the square root of eq (42)'s terms. Two printing errors of eqs (40) and (42)
are corrected: the off-diagonal block has (A1)_ij (printed (A1)_ii) and the velocity term
is scaled by (g_j1 / g_i1)^(1/2) (printed (g_i1 / g_i1)^(-1/2) in (40) and the inverse ratio
in (42)). With equal gains the ratio is 1 and both readings agree;
``ratio="printed"`` keeps eq (42) as printed.

The disks of eq (41), |lambda - sigma_i| <= r_i, rest on eq (31), which needs normal
diagonal blocks. A critically damped block (kv^2 = 4 kp, the paper's case) has the double,
non-diagonalisable eigenvalue -kv/2, and no similarity makes it normal, so the disks are
not a proven inclusion. The rigorous statement is eq (30) itself: applied to the
augmented matrix of eqs (33)-(36), whose diagonal blocks are B_i = T_i^-1 (F_nom)_ii T_i
and whose off-diagonal block norms in row i sum to r_i, every eigenvalue of F lies in
the union over i of {lambda : sigma_min(B_i - lambda I) <= r_i}. Since
sigma_min(B - lambda I) <= min |sigma - lambda|, this region contains the disks. It lies
in the open left half-plane exactly when r_i < beta(B_i) for every i, where
beta(B) = min over real w of sigma_min(B - i w I) is B's complex stability radius.
"""

from __future__ import annotations

import numpy as np

RATIOS = ("derived", "printed")
#: Frequencies scanned for the stability radius, as multiples of the block's norm: beyond
#: |w| = 2 ||B|| the smallest singular value of B - i w I exceeds ||B|| >= beta(B).
FREQUENCY_SPAN = 2.0
FREQUENCY_POINTS = 4001
#: Golden-section refinement of the minimum, to this relative width of the bracket.
REFINE_TOLERANCE = 1e-12


def gain_scaling(kp: np.ndarray) -> np.ndarray:
    """s_i = |g_i1|^(1/2) = kp_i^(1/2), shape (n,) (1/s)."""
    kp = np.asarray(kp, dtype=float)
    if np.any(kp <= 0):
        raise ValueError("the block scaling needs positive position gains kp")
    return np.sqrt(kp)


def nominal_eigenvalues(kp, kv) -> np.ndarray:
    """sigma: roots of lambda^2 + kv_i lambda + kp_i, shape (n, 2) complex (1/s)."""
    kp, kv = np.asarray(kp, float), np.asarray(kv, float)
    root = np.sqrt((kv * kv / 4 - kp).astype(complex))
    return np.stack([-kv / 2 + root, -kv / 2 - root], axis=-1)


def disk_threshold(kp, kv) -> np.ndarray:
    """The radius below which disk i stays in the left half-plane: min_i -Re(sigma_i), (n,)."""
    return np.min(-nominal_eigenvalues(kp, kv).real, axis=-1)


def nominal_blocks(kp, kv) -> np.ndarray:
    """B_i = T_i^-1 (F_nom)_ii T_i = [[0, s_i], [-s_i, -kv_i]], shape (n, 2, 2)."""
    s = gain_scaling(kp)
    kv = np.asarray(kv, float)
    blocks = np.zeros((len(s), 2, 2))
    blocks[:, 0, 1] = s
    blocks[:, 1, 0] = -np.asarray(kp, float) / s
    blocks[:, 1, 1] = -kv
    return blocks


def perturbation_norms(A1, A2, kp, kv, ratio: str = "derived") -> np.ndarray:
    """||(T^-1 Delta F T)_ij||, the terms of eq (42), shape (..., n, n).

    Parameters
    ----------
    A1, A2 : array_like, shape (..., n, n)
        Closed-loop Jacobians (1/s^2, 1/s).
    kp, kv : array_like, shape (n,)
        Positive gains; the paper's g_i1 = -kp_i, g_i2 = -kv_i.
    ratio : {"derived", "printed"}
        Scale the velocity term by (kp_j / kp_i)^(1/2) (derived from eq 35) or by its
        inverse (eq 42 as printed); see the module docstring.
    """
    if ratio not in RATIOS:
        raise ValueError(f"ratio must be one of {RATIOS}")
    A1, A2 = np.asarray(A1, float), np.asarray(A2, float)
    s = gain_scaling(kp)
    n = len(s)
    eye = np.eye(n)
    position = (A1 + eye * np.asarray(kp, float)[:, None]) / s[:, None]
    factor = s[None, :] / s[:, None] if ratio == "derived" else s[:, None] / s[None, :]
    velocity = (A2 + eye * np.asarray(kv, float)[:, None]) * factor
    return np.sqrt(position**2 + velocity**2)


def radii(A1, A2, kp, kv, ratio: str = "derived") -> np.ndarray:
    """r_i of eq (42): the sum over j of the block norms of row i, shape (..., n) (1/s)."""
    return perturbation_norms(A1, A2, kp, kv, ratio).sum(axis=-1)


def smallest_singular_value_2x2(X: np.ndarray) -> np.ndarray:
    """sigma_min of complex 2x2 matrices, shape (..., 2, 2) -> (...), in closed form.

    sigma_min^2 = (f - (f^2 - 4 |det X|^2)^(1/2)) / 2 with f = ||X||_F^2; written as
    2 |det X|^2 / (f + (f^2 - 4 |det X|^2)^(1/2)) to avoid cancellation when it is small.
    """
    frob = np.sum(np.abs(X) ** 2, axis=(-2, -1))
    det = np.abs(X[..., 0, 0] * X[..., 1, 1] - X[..., 0, 1] * X[..., 1, 0]) ** 2
    root = np.sqrt(np.maximum(frob * frob - 4 * det, 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        value = np.where(frob > 0, 2 * det / (frob + root), 0.0)
    return np.sqrt(value)


def block_distance(blocks: np.ndarray, lam: np.ndarray) -> np.ndarray:
    """sigma_min(B_i - lambda I) for every block and point, shape (n, *lam.shape)."""
    lam = np.asarray(lam, dtype=complex)
    eye = np.eye(2)
    shifted = blocks.reshape(blocks.shape[0], *([1] * lam.ndim), 2, 2) - lam[None, ..., None, None] * eye
    return smallest_singular_value_2x2(shifted)


def in_rigorous_region(lam, blocks: np.ndarray, r: np.ndarray, slack: float = 0.0) -> np.ndarray:
    """True where sigma_min(B_i - lambda I) <= r_i + slack for at least one i (eq 30)."""
    return np.any(block_distance(blocks, lam) <= np.asarray(r, float).reshape(-1, *([1] * np.ndim(lam))) + slack,
                  axis=0)


def stability_radius(block: np.ndarray) -> float:
    """beta(B) = min over real w of sigma_min(B - i w I) for one real 2x2 block (1/s)."""
    span = FREQUENCY_SPAN * max(np.linalg.norm(block, 2), 1e-300)
    w = np.linspace(-span, span, FREQUENCY_POINTS)

    def distance(freq):
        return block_distance(block[None], 1j * np.asarray(freq))[0]

    values = distance(w)
    k = int(np.argmin(values))
    low, high = w[max(k - 1, 0)], w[min(k + 1, len(w) - 1)]
    golden = (np.sqrt(5) - 1) / 2
    while high - low > REFINE_TOLERANCE * span:
        a = high - golden * (high - low)
        b = low + golden * (high - low)
        if distance(a) < distance(b):
            high = b
        else:
            low = a
    return float(min(values[k], distance((low + high) / 2)))


def stability_radii(blocks: np.ndarray) -> np.ndarray:
    """beta(B_i) for every nominal block, shape (n,)."""
    return np.array([stability_radius(b) for b in blocks])


def eigenvalues(F) -> np.ndarray:
    """Exact eigenvalues of F (LAPACK), shape (..., 2n) complex."""
    return np.linalg.eigvals(np.asarray(F, float))


def interleave(A1, A2) -> np.ndarray:
    """F from A1, A2 in the state ordering [q1, dq1, ..., qn, dqn], shape (..., 2n, 2n)."""
    A1, A2 = np.asarray(A1, float), np.asarray(A2, float)
    n = A1.shape[-1]
    F = np.zeros((*A1.shape[:-2], 2 * n, 2 * n))
    F[..., 0::2, 1::2] = np.eye(n)
    F[..., 1::2, 0::2] = A1
    F[..., 1::2, 1::2] = A2
    return F
