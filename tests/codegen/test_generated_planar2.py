"""The generated planar2 C against the textbook's equation (1), typed in independently."""

from __future__ import annotations

import numpy as np
import pytest
import reference_planar2 as book

#: Generated C and the numpy transcription compute the same closed forms in double
#: precision, so they differ by rounding only (docs/verification.md, "Tolerances": 1e-12 relative).
RELATIVE = 1e-12
#: Central differences of a smooth O(10) function with step 1e-6: error ~1e-9.
FD_STEP = 1e-6
FD_TOLERANCE = 1e-7
SAMPLES = 500


def _close(value, reference, rtol=RELATIVE):
    scale = max(np.max(np.abs(reference)), 1.0)
    assert np.max(np.abs(np.asarray(value) - reference)) <= rtol * scale


def _states(seed=11):
    rng = np.random.default_rng(seed)
    for _ in range(SAMPLES):
        yield rng.uniform(-np.pi, np.pi, 2), rng.uniform(-3, 3, 2), rng.uniform(-10, 10, 2)


def test_M_N_G_C_against_equation_1(planar2_lib):
    for q, dq, _ in _states():
        _close(planar2_lib["M"](q)[0], book.inertia_matrix(q))
        _close(planar2_lib["N"](q, dq)[0], book.nonlinear_terms(q, dq))
        _close(planar2_lib["G"](q)[0], book.gravity_terms(q))
        _close(planar2_lib["C"](q, dq)[0], book.coriolis_matrix(q, dq))


def test_fd_id_and_ct_pd_against_equation_1(planar2_lib):
    rng = np.random.default_rng(5)
    for q, dq, a in _states():
        tau = book.inertia_matrix(q) @ a + book.nonlinear_terms(q, dq)
        _close(planar2_lib["id"](q, dq, a)[0], tau)
        _close(planar2_lib["fd"](q, dq, tau)[0], a)
        qr, dqr, ddqr = rng.uniform(-1, 1, (3, 2))
        kp, kv = rng.uniform(1, 300, 2), rng.uniform(1, 50, 2)
        _close(planar2_lib["ct_pd"](q, dq, qr, dqr, ddqr, kp, kv)[0],
               book.computed_torque_pd(q, dq, qr, dqr, ddqr, kp, kv))


def test_identities(planar2_lib):
    """M symmetric positive definite, Mdot - 2C skew, fd(id(q, dq, a)) = a."""
    for q, dq, a in _states(seed=2):
        M = planar2_lib["M"](q)[0]
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0
        M_dot = (planar2_lib["M"](q + FD_STEP * dq)[0] - planar2_lib["M"](q - FD_STEP * dq)[0]) / (2 * FD_STEP)
        S = M_dot - 2 * planar2_lib["C"](q, dq)[0]
        assert np.max(np.abs(S + S.T)) < FD_TOLERANCE * max(np.abs(M_dot).max(), 1.0)
        tau = planar2_lib["id"](q, dq, a)[0]
        _close(planar2_lib["fd"](q, dq, tau)[0], a, rtol=1e-12)


@pytest.mark.parametrize("which", ["dN_dq", "dN_ddq"])
def test_jacobians_against_central_differences_of_equation_1(planar2_lib, which):
    for q, dq, _ in _states(seed=4):
        J = planar2_lib[which](q, dq)[0]
        reference = np.zeros((2, 2))
        for j in range(2):
            e = np.zeros(2)
            e[j] = FD_STEP
            if which == "dN_dq":
                reference[:, j] = (book.nonlinear_terms(q + e, dq) - book.nonlinear_terms(q - e, dq)) / (2 * FD_STEP)
            else:
                reference[:, j] = (book.nonlinear_terms(q, dq + e) - book.nonlinear_terms(q, dq - e)) / (2 * FD_STEP)
        _close(J, reference, rtol=FD_TOLERANCE)


def test_ports_are_dense_and_named(planar2_lib):
    ct = planar2_lib["ct_pd"]
    assert ct.input_names == ["q", "dq", "qr", "dqr", "ddqr", "kp", "kv"]
    assert ct.output_names == ["tau"]
    assert [(s.rows, s.cols) for s in planar2_lib["M"].outputs] == [(2, 2)]


def test_symbolic_params_take_p_last(tmp_path, planar2_spec):
    """With --symbolic-params the numbers are an input: heavier links change M as eq. (1) says."""
    from ctgen.build import host
    from ctgen.codegen import pipeline

    pipeline.generate(planar2_spec, pipeline.GenerationOptions(symbolic_parameters=True)).write(tmp_path)
    lib = host.load_library(tmp_path, "planar2", ["M", "N", "ct_pd"])
    assert lib["M"].input_names == ["q", "p"]
    rng = np.random.default_rng(9)
    for _ in range(50):
        q, dq = rng.uniform(-2, 2, (2, 2))
        m1, m2, a1, a2 = rng.uniform(0.5, 2.0, 4)
        p = [m1, m2, a1, a2, 9.81]
        _close(lib["M"](q, p)[0], book.inertia_matrix(q, m1, m2, a1, a2))
        expected = book.velocity_terms(q, dq, m2, a1, a2) + book.gravity_terms(q, m1, m2, a1, a2, 9.81)
        _close(lib["N"](q, dq, p)[0], expected)
