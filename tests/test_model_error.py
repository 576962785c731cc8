"""Mismatched controllers in the C simulator: --model-error scales and ctgen simulate --ctrl-param."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ctgen_env
from scipy.linalg import expm

from ctgen import spec
from ctgen.analysis import gerschgorin, robustness
from ctgen.common.errors import SpecError
from ctgen.dynamics.model_error import scale_names, with_model_error
from ctgen.dynamics.symbolic import sympy_dynamics
from ctgen.run import simulate

POINT = np.radians([0.0, 60.0, -60.0])
#: Initial error (rad) small enough that the linearisation predicts the nonlinear loop
#: to about this relative size (second-order terms), far below the effects compared.
INITIAL_ERROR = 1e-4
LINEAR_AGREEMENT = 2e-2


def test_scales_multiply_entries_and_rows():
    s = spec.load("egeland3c")
    dyn = sympy_dynamics(s)
    parameters, symbols, scaled = with_model_error(s, dyn)
    names = [k for k, _ in parameters]
    assert names[-9:] == scale_names(3) == ["mc_11", "mc_12", "mc_13", "mc_22", "mc_23", "mc_33",
                                            "nc_1", "nc_2", "nc_3"]
    values = {**{symbols[k]: v for k, v in parameters}, symbols["mc_23"]: 1.3, symbols["nc_2"]: 0.0}
    at = {**values, **dict(zip(dyn.q, POINT)), **dict(zip(dyn.dq, [0.5, -0.2, 0.9]))}
    M0, M1 = (np.array(m.subs(at).evalf(), dtype=float) for m in (dyn.M, scaled.M))
    N0, N1 = (np.array(v.subs(at).evalf(), dtype=float).ravel() for v in (dyn.N, scaled.N))
    np.testing.assert_allclose(M1, M0 * np.array([[1, 1, 1], [1, 1, 1.3], [1, 1.3, 1]]), rtol=1e-12)
    np.testing.assert_allclose(N1, N0 * np.array([1, 0, 1]), rtol=1e-12)


def test_scale_names_may_not_clash_with_parameters():
    s = spec.load("planar2")
    text = (b'name = "clash"\n[parameters]\nmc_11 = 1.0\n[[joints]]\nname = "a"\n[dynamics]\n'
            b'form = "mass_matrix"\nconvention = "M qdd + N = tau"\nM = [["mc_11"]]\nN = ["0"]\n')
    clash = spec.parse(text, "clash.toml")
    with pytest.raises(SpecError):
        with_model_error(clash, sympy_dynamics(clash))
    assert with_model_error(s, sympy_dynamics(s))[0][-1] == ("nc_2", 1.0)


@pytest.mark.parametrize("beta,duration", [(1.3, 2.0), (1.45, 0.8)])
def test_c_simulation_of_a_mismatched_loop_follows_the_linearisation(beta, duration):
    """beta = 1.3: stable though the radius test fails (r_3 > 10); beta = 1.45: M_C is
    indefinite and the loop diverges. Either way the C simulation of the nonlinear loop
    follows exp(F t) of the linearisation from a small initial error."""
    options = simulate.SimulationOptions(
        kp=[100.0], kv=[20.0], amplitude=[0.0], offset=list(POINT), q0=list(POINT + INITIAL_ERROR), dq0=[0.0],
        duration=duration, timing="continuous", ctrl_params={"mc_23": beta})
    result = simulate.simulate_spec(spec.load("egeland3c"), options)
    evaluator = robustness.LoopEvaluator(spec.load("egeland3c"))
    mc = np.ones((3, 3))
    mc[1, 2] = mc[2, 1] = beta
    A1, A2 = evaluator.evaluate(POINT[None], np.zeros((1, 3)), np.full(3, 100.0), np.full(3, 20.0), mc, np.ones(3))
    F = gerschgorin.interleave(A1, A2)[0]
    x0 = np.zeros(6)
    x0[0::2] = INITIAL_ERROR
    predicted = np.array([-(expm(F * t) @ x0)[0::2] for t in result.t])  # e = qr - q = -delta q
    simulated = result.block("e")
    worst = np.abs(simulated - predicted).max() / np.abs(predicted).max()
    assert worst < LINEAR_AGREEMENT
    growth = np.abs(simulated[-1]).max() / INITIAL_ERROR
    assert (growth < 0.1) if beta == 1.3 else (growth > 10)


def test_unknown_controller_parameter_is_exit_2(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "simulate", "egeland3c", "--ctrl-param", "mass=2"], cwd=tmp_path,
                          capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 2 and "no parameter 'mass'" in done.stderr and done.stderr.count("\n") == 1
