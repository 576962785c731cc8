"""Codegen, functions (ctgen.codegen.functions): building blocks of the CasADi function set."""

from __future__ import annotations

import casadi as ca
import numpy as np

from ctgen.codegen import functions, pipeline


def test_ldl_solve_matches_numpy_on_random_spd_matrices():
    rng = np.random.default_rng(0)
    for n in (1, 2, 5, 7):
        A = ca.SX.sym("A", n, n)
        b = ca.SX.sym("b", n)
        f = ca.Function("solve", [A, b], [functions.ldl_solve(A, b)])
        for _ in range(5):
            R = rng.normal(size=(n, n))
            spd = R @ R.T + n * np.eye(n)
            rhs = rng.normal(size=n)
            np.testing.assert_allclose(np.asarray(f(spd, rhs)).ravel(), np.linalg.solve(spd, rhs), rtol=1e-12)


def test_ldl_solve_takes_several_right_hand_sides():
    A, B = ca.SX.sym("A", 3, 3), ca.SX.sym("B", 3, 2)
    f = ca.Function("solve", [A, B], [functions.ldl_solve(A, B)])
    R = np.random.default_rng(1).normal(size=(3, 3))
    spd, rhs = R @ R.T + 3 * np.eye(3), np.arange(6.0).reshape(3, 2)
    np.testing.assert_allclose(np.asarray(f(spd, rhs)), np.linalg.solve(spd, rhs), rtol=1e-12)


def test_function_set_names_ports_and_order(planar2_spec):
    model = pipeline.symbolic_model(planar2_spec, pipeline.GenerationOptions(symbolic_parameters=False))
    fset = pipeline.function_set(model)
    assert [f.function.name() for f in fset] == [f"planar2_{q}" for q in
                                                 ("M", "N", "G", "C", "fd", "id", "dN_dq", "dN_ddq",
                                                  "id_derivatives", "fd_derivatives", "step", "step_jacobian",
                                                  "fk", "J", "Jdot_dq", "fk_J", "Lambda", "ct_pd",
                                                  "ct_pid", "pd_gravity", "pd_joint", "pid_joint", "ct_approx",
                                                  "ct_task", "osc", "slotine_li", "adaptive_ct", "robust_ct", "dMu_dq", "lin_A1", "lin_A2",
                                                  "lin_F", "regressor", "regressor_base", "regressor_sl", "regressor_sl_base",
                                                  "theta")]
    for f in fset:
        assert f.function.name_in() == [p.name for p in f.inputs]
        assert f.function.name_out() == [p.name for p in f.outputs]
        assert all(p.doc for p in f.inputs + f.outputs)
        assert not f.function.has_free()


def test_symbolic_model_keeps_parameters_as_input(planar2_spec):
    model = pipeline.symbolic_model(planar2_spec, pipeline.GenerationOptions(symbolic_parameters=True))
    assert model.parameter_names == ("m1", "m2", "a1", "a2", "g")
    M = functions.inertia_matrix_function(model).function
    assert M.name_in() == ["q", "p"]
    # doubling every mass doubles M
    q = [0.2, 0.9]
    np.testing.assert_allclose(np.asarray(M(q, [2, 2, 1, 1, 9.8])), 2 * np.asarray(M(q, [1, 1, 1, 1, 9.8])),
                               rtol=1e-15)
