"""Mismatched controllers in the C simulator: --model-error scales and ctgen simulate --ctrl-param."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import ctgen_env
from scipy.linalg import expm

import ctgen
from ctgen import spec
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import SpecError
from ctgen.dynamics.model_error import scale_names, with_scale_parameters
from ctgen.robustness import egeland, gerschgorin
from ctgen.simulate import closed_loop
from ctgen.simulate.options import from_fields

POINT = np.radians([0.0, 60.0, -60.0])
#: Initial error (rad) small enough that the linearisation predicts the nonlinear loop
#: to about this relative size (second-order terms), far below the effects compared.
INITIAL_ERROR = 1e-4
LINEAR_AGREEMENT = 2e-2


def book_planar2(q, dq, m1=1.0, m2=1.0, a1=1.0, a2=1.0, g=9.8):
    """M and N = V + G of the book's equation (1) (Lewis et al., Example 3.4-1), written out."""
    c2, s2 = np.cos(q[1]), np.sin(q[1])
    M = np.array([[(m1 + m2) * a1**2 + m2 * a2**2 + 2 * m2 * a1 * a2 * c2, m2 * a2**2 + m2 * a1 * a2 * c2],
                  [m2 * a2**2 + m2 * a1 * a2 * c2, m2 * a2**2]])
    V = np.array([-m2 * a1 * a2 * (2 * dq[0] * dq[1] + dq[1]**2) * s2, m2 * a1 * a2 * dq[0]**2 * s2])
    G = np.array([(m1 + m2) * g * a1 * np.cos(q[0]) + m2 * g * a2 * np.cos(q[0] + q[1]),
                  m2 * g * a2 * np.cos(q[0] + q[1])])
    return M, V + G


#: Scales far from 1 and of both signs, each entry and row its own (0 drops a term).
SCALES = {"mc_11": 0.7, "mc_12": -1.3, "mc_22": 2.5, "nc_1": 0.0, "nc_2": -4.0}


@pytest.mark.parametrize("formulation", ["newton-euler", "lagrange"])
def test_scales_change_every_law_as_the_scaled_model_predicts(formulation):
    """planar2 --model-error, in each formulation: M, N, id and ct_pd with the scales of p
    equal mc .* M and nc .* N of the book's closed form (in either formulation, before this
    test's fix the Newton-Euler id, N and ct_pd ignored the scales)."""
    robot = ctgen.load("planar2")
    options = GenerationOptions(model_error=True, formulation=formulation)
    lib, code = robot.compile(options), robot.generate(options)
    names = [name for name, _ in robot.spec.parameters] + scale_names(2)
    assert code.parameter_names == tuple(names) and code.formulation == formulation
    p = np.array([{"m1": 1.0, "m2": 1.0, "a1": 1.0, "a2": 1.0, "g": 9.8}.get(k, SCALES.get(k)) for k in names])
    mc = np.array([[SCALES["mc_11"], SCALES["mc_12"]], [SCALES["mc_12"], SCALES["mc_22"]]])
    nc = np.array([SCALES["nc_1"], SCALES["nc_2"]])
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, dq, qr, dqr, ddqr, qdd = rng.uniform(-2, 2, (6, 2))
        kp, kv = np.array([100.0, 80.0]), np.array([20.0, 15.0])
        M, N = book_planar2(q, dq)
        u = ddqr + kv * (dqr - dq) + kp * (qr - q)
        np.testing.assert_allclose(lib.M(q, p), mc * M, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(lib.N(q, dq, p).ravel(), nc * N, rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(lib.id(q, dq, qdd, p).ravel(), (mc * M) @ qdd + nc * N, rtol=1e-12, atol=1e-11)
        np.testing.assert_allclose(lib.ct_pd(q, dq, qr, dqr, ddqr, kp, kv, p).ravel(), (mc * M) @ u + nc * N,
                                   rtol=1e-12, atol=1e-10)


def test_scales_act_on_an_arm_derived_in_sx():
    """A 6-joint arm (derived in SX, never in sympy) takes the scales too: nc_6 = 0 drops the
    last row of N, mc_11 = 2 doubles M's first entry."""
    robot = ctgen.load("puma560")
    lib, code = robot.compile(GenerationOptions(model_error=True)), robot.generate(GenerationOptions(model_error=True))
    names = list(code.parameter_names)
    nominal = np.array([value for _, value in code.parameters])
    scaled = nominal.copy()
    scaled[names.index("mc_11")], scaled[names.index("nc_6")] = 2.0, 0.0
    q, dq = np.full(6, 0.3), np.full(6, -0.4)
    M0, M1 = lib.M(q, nominal), lib.M(q, scaled)
    N0, N1 = lib.N(q, dq, nominal).ravel(), lib.N(q, dq, scaled).ravel()
    assert M1[0, 0] == pytest.approx(2 * M0[0, 0], rel=1e-14) and np.array_equal(M1[1:, 1:], M0[1:, 1:])
    assert N1[5] == 0 and N0[5] != 0 and np.array_equal(N1[:5], N0[:5])
    # id and fd carry the same scales (the recursive id and the articulated-body fd would
    # bypass M and N): id = M1 a + N1 from the library's own scaled M and N, fd(id(a)) = a
    a = np.linspace(-1.0, 1.0, 6)
    tau = lib.id(q, dq, a, scaled).ravel()
    np.testing.assert_allclose(tau, M1 @ a + N1, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(lib.fd(q, dq, tau, scaled).ravel(), a, rtol=1e-9, atol=1e-9)


def test_scale_names_may_not_clash_with_parameters():
    s = spec.load("planar2")
    text = (b'name = "clash"\n[parameters]\nmc_11 = 1.0\n[[joints]]\nname = "a"\n[dynamics]\n'
            b'form = "mass_matrix"\nconvention = "M qdd + N = tau"\nM = [["mc_11"]]\nN = ["0"]\n')
    clash = spec.parse(text, "clash.toml")
    with pytest.raises(SpecError):
        with_scale_parameters(clash)
    parameters, symbols = with_scale_parameters(s)
    assert [k for k, _ in parameters] == ["m1", "m2", "a1", "a2", "g", "mc_11", "mc_12", "mc_22", "nc_1", "nc_2"]
    assert scale_names(3) == ["mc_11", "mc_12", "mc_13", "mc_22", "mc_23", "mc_33", "nc_1", "nc_2", "nc_3"]
    assert parameters[-1] == ("nc_2", 1.0) and set(symbols) == {k for k, _ in parameters}


@pytest.mark.parametrize("beta,duration", [(1.3, 2.0), (1.45, 0.8)])
def test_c_simulation_of_a_mismatched_loop_follows_the_linearisation(beta, duration):
    """beta = 1.3: stable though the radius test fails (r_3 > 10); beta = 1.45: M_C is
    indefinite and the loop diverges. Either way the C simulation of the nonlinear loop
    follows exp(F t) of the linearisation from a small initial error."""
    options = from_fields({"law.kp": [100.0], "law.kv": [20.0], "reference.amplitude": [0.0], "reference.offset": list(POINT), "initial.q": list(POINT + INITIAL_ERROR), "initial.dq": [0.0], "timing.duration": duration, "timing.mode": "continuous", "model.params": {"mc_23": beta}})
    result = closed_loop.simulate_spec(spec.load("egeland3c"), options)
    evaluator = egeland.LoopEvaluator(spec.load("egeland3c"))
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
