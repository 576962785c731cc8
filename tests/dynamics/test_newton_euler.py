"""The symbolic Newton-Euler formulation against Lagrange's and against numpy's RNEA."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest
from conftest import PANDA, UR5, robot_data
from specs import SPATIAL_ARM

from ctgen import spec
from ctgen.codegen import pipeline
from ctgen.dynamics import symbolic
from ctgen.dynamics.algebra import CasadiAlgebra
from ctgen.dynamics.symbolic import FORMULATIONS
from ctgen.verify.numeric_reference import NewtonEuler

#: Two formulations of the same dynamics in double precision (the issue asks 1e-10).
FORMULATIONS_AGREE = 1e-10


def _robots():
    yield "planar2", spec.load("planar2")
    yield "spatial3", spec.parse(SPATIAL_ARM, "spatial3.toml")
    yield "puma560", spec.load("puma560")
    yield "stanford", spec.load("stanford")
    yield "panda", spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
    yield "ur5", spec.load(robot_data(UR5))


ROBOTS = dict(_robots())


def _inverse_dynamics(robot, law):
    model = pipeline.symbolic_model(robot, pipeline.GenerationOptions(formulation=law))
    assert model.formulation == law
    qdd = ca.SX.sym("qdd", robot.nq)
    return ca.Function("id", [model.q, model.dq, qdd], [model.inverse_dynamics(qdd), model.N])


#: The 6- and 7-joint arms, whose Lagrange form is large: behind the slow marker.
LARGE = ("puma560", "stanford", "panda", "ur5")


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in LARGE else n for n in ROBOTS])
def test_newton_euler_equals_lagrange_and_numpy_rnea(name):
    robot = ROBOTS[name]
    newton_euler = _inverse_dynamics(robot, "newton-euler")
    lagrange = _inverse_dynamics(robot, "lagrange")
    reference = NewtonEuler(robot)
    rng = np.random.default_rng(3)
    for _ in range(100):
        q, dq, qdd = rng.uniform(-2, 2, (3, robot.nq))
        tau_ne, n_ne = (np.asarray(v).ravel() for v in newton_euler(q, dq, qdd))
        tau_l, n_l = (np.asarray(v).ravel() for v in lagrange(q, dq, qdd))
        scale = max(np.abs(tau_l).max(), 1.0)
        assert np.abs(tau_ne - tau_l).max() < FORMULATIONS_AGREE * scale
        assert np.abs(n_ne - n_l).max() < FORMULATIONS_AGREE * max(np.abs(n_l).max(), 1.0)
        assert np.abs(tau_ne - reference.inverse_dynamics(q, dq, qdd)).max() < FORMULATIONS_AGREE * scale


def test_auto_takes_the_formulation_smaller_in_most_core_functions():
    """planar2's simplified closed form is shorter than Newton-Euler in M and N (not in
    ct_pd, by three instructions); for the Panda Newton-Euler is shorter in all three."""
    for name, expected in (("planar2", "lagrange"), ("panda", "newton-euler")):
        robot = ROBOTS[name]
        sizes = {law: pipeline.core_sizes(pipeline.symbolic_model(robot, pipeline.GenerationOptions(formulation=law)))
                 for law in FORMULATIONS}
        other = next(law for law in FORMULATIONS if law != expected)
        assert sum(a < b for a, b in zip(sizes[expected], sizes[other])) >= 2, sizes
        assert pipeline.symbolic_model(robot).formulation == expected


def test_coriolis_from_newton_euler_is_the_christoffel_matrix():
    """C = 1/2 dV/d(dq) of the Newton-Euler V equals the Christoffel sums over dM/dq (sympy)."""
    from ctgen.dynamics import chain as model
    from ctgen.dynamics import lagrange as derive
    from ctgen.dynamics import newton_euler

    robot = ROBOTS["spatial3"]
    chain = model.chain_from_spec(robot)
    q, dq, _, _, _, bindings = symbolic._inputs(robot.parameters, robot.symbols, chain.nq, False)
    algebra = CasadiAlgebra(q, dq, bindings)
    christoffel = derive.lagrange(chain, (), algebra).C
    from_rnea = newton_euler.coriolis_matrix(chain, algebra)
    f = ca.Function("C", [q, dq], [christoffel, from_rnea])
    rng = np.random.default_rng(5)
    for _ in range(50):
        a, b = (np.asarray(v) for v in f(*rng.uniform(-2, 2, (2, chain.nq))))
        assert np.abs(a - b).max() < FORMULATIONS_AGREE * max(np.abs(a).max(), 1.0)
