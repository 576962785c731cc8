"""Block Gerschgorin radii, rigorous regions and eigenvalues against independent constructions."""

from __future__ import annotations

import numpy as np
import pytest

from ctgen.robustness import gerschgorin as g

# Closed forms and numpy's SVD/eig agree to rounding: matrices of norm <= ~1e3.
ROUNDING_TOLERANCE = 1e-10


def _augmented_scaled(A1, A2, kp, kv):
    """Eqs (32)-(36) built literally with numpy: S^-1 F_aug S, then T^-1 ( ) T."""
    n = len(kp)
    F = g.interleave(A1, A2)
    F_nom = g.interleave(-np.diag(kp), -np.diag(kv))
    dF = F - F_nom
    top = np.block([[F_nom, dF], [dF, F_nom]])
    T = np.diag(np.tile(np.ravel(np.column_stack([np.ones(n), np.sqrt(kp)])), 2))
    return np.linalg.inv(T) @ top @ T


def test_radii_are_the_block_norms_of_the_scaled_augmented_matrix():
    rng = np.random.default_rng(1)
    for _ in range(20):
        n = 3
        kp, kv = rng.uniform(20, 200, n), rng.uniform(5, 30, n)  # unequal gains: the ratio matters
        A1, A2 = rng.normal(0, 50, (n, n)), rng.normal(0, 10, (n, n))
        X = _augmented_scaled(A1, A2, kp, kv)
        expected = []
        for i in range(n):
            row = X[2 * i:2 * i + 2]
            blocks = [row[:, 2 * k:2 * k + 2] for k in range(2 * n) if k != i]
            expected.append(sum(np.linalg.norm(b, 2) for b in blocks))
        np.testing.assert_allclose(g.radii(A1, A2, kp, kv), expected, rtol=ROUNDING_TOLERANCE)
        # eq (42) as printed scales the velocity term by the inverse ratio: different here
        assert not np.allclose(g.radii(A1, A2, kp, kv, "printed"), expected)


def test_alpha_radius_is_linear_in_alpha_minus_one():
    # hand: A1_11 = -alpha kp, A2_11 = -alpha kv, so r1 = |alpha - 1| (kp + kv^2)^(1/2)
    kp, kv = np.full(3, 100.0), np.full(3, 20.0)
    for alpha in (0.3, 0.9, 1.0, 1.7):
        A1, A2 = -np.diag(kp), -np.diag(kv)
        A1[0, 0], A2[0, 0] = -alpha * kp[0], -alpha * kv[0]
        r = g.radii(A1, A2, kp, kv)
        assert r[0] == pytest.approx(abs(alpha - 1) * np.sqrt(500.0), abs=ROUNDING_TOLERANCE)
        assert r[1] == r[2] == 0


def test_smallest_singular_value_closed_form_matches_svd():
    rng = np.random.default_rng(2)
    X = rng.normal(size=(500, 2, 2)) + 1j * rng.normal(size=(500, 2, 2))
    X[0] = [[1, 2], [2, 4]]  # singular
    expected = np.linalg.svd(X, compute_uv=False)[:, -1]
    np.testing.assert_allclose(g.smallest_singular_value_2x2(X), expected, atol=ROUNDING_TOLERANCE)


def test_stability_radius_of_the_critically_damped_block():
    # hand: B = s [[0, 1], [-1, -2]]; at w = 0, B^T B / s^2 = [[1, 2], [2, 5]] has eigenvalues
    # 3 -+ 2 sqrt 2, so sigma_min = s (sqrt 2 - 1); and no frequency does better
    block = g.nominal_blocks([100.0], [20.0])[0]
    np.testing.assert_array_equal(block, [[0, 10], [-10, -20]])
    beta = g.stability_radius(block)
    assert beta == pytest.approx(10 * (np.sqrt(2) - 1), rel=1e-9)
    w = np.linspace(-100, 100, 20001)
    assert g.block_distance(block[None], 1j * w).min() >= beta - 1e-9


def test_rigorous_region_contains_the_disks_and_every_eigenvalue():
    rng = np.random.default_rng(3)
    kp, kv = np.full(3, 100.0), np.full(3, 20.0)
    blocks = g.nominal_blocks(kp, kv)
    sigma = g.nominal_eigenvalues(kp, kv)
    for _ in range(200):
        A1 = -np.diag(kp) + rng.normal(0, 30, (3, 3))
        A2 = -np.diag(kv) + rng.normal(0, 5, (3, 3))
        r = g.radii(A1, A2, kp, kv)
        eig = np.linalg.eigvals(g.interleave(A1, A2))
        np.testing.assert_allclose(np.sort_complex(g.eigenvalues(g.interleave(A1, A2))), np.sort_complex(eig))
        assert np.all(g.in_rigorous_region(eig, blocks, r, slack=ROUNDING_TOLERANCE))
        # the mirror image 2 F_nom - F of eq (32) is covered too
        mirror = np.linalg.eigvals(2 * g.interleave(-np.diag(kp), -np.diag(kv)) - g.interleave(A1, A2))
        assert np.all(g.in_rigorous_region(mirror, blocks, r, slack=ROUNDING_TOLERANCE))
    # sigma_min(B - lambda) <= |sigma - lambda|: every disk point is in the region
    lam = sigma[0, 0] + 3.0 * np.exp(1j * np.linspace(0, 2 * np.pi, 100))
    assert np.all(g.in_rigorous_region(lam, blocks, np.full(3, 3.0), slack=ROUNDING_TOLERANCE))
    # and the region is not everything: far points and the origin are outside for small r
    assert not np.any(g.in_rigorous_region(np.array([0.0, 50.0, -60.0 + 0j]), blocks, np.full(3, 1.0)))


def test_interleave_uses_the_papers_state_ordering():
    A1 = np.array([[1.0, 2.0], [3.0, 4.0]])
    A2 = np.array([[5.0, 6.0], [7.0, 8.0]])
    # states [q1, dq1, q2, dq2]: eqs (21), (22) written out by hand
    expected = np.array([[0, 1, 0, 0], [1, 5, 2, 6], [0, 0, 0, 1], [3, 7, 4, 8]], dtype=float)
    np.testing.assert_array_equal(g.interleave(A1, A2), expected)


def test_nominal_eigenvalues_and_disk_threshold():
    np.testing.assert_allclose(g.nominal_eigenvalues([100.0], [20.0]), [[-10, -10]])
    np.testing.assert_allclose(g.disk_threshold([100.0, 100.0], [20.0, 30.0]), [10.0, 15 - np.sqrt(125)])
    with pytest.raises(ValueError):
        g.gain_scaling([-100.0])
