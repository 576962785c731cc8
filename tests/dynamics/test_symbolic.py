"""dynamics.symbolic: the two formulations give the same generated functions.

The Newton-Euler formulation builds M by the CRBA, N and id by RNEA, fd by the smaller of
an LDL^T solve and the ABA, and every derivative (C, dN_dq, dN_ddq, dMu_dq, lin_A1, lin_A2,
lin_F, the robustness batch point) by AD of those; the Lagrange formulation builds all of
them from Lagrange's M and N as before. Same ports, same numbers at random inputs.
"""

from __future__ import annotations

import functools

import numpy as np
import pytest
from conftest import PANDA, robot_data

from ctgen import spec
from ctgen.codegen import linearise, pipeline
from ctgen.common.verification import EXACT_TOLERANCE, SCALE_FLOOR
from ctgen.dynamics.symbolic import FORMULATIONS

#: fd, lin_A1, lin_A2, lin_F, fd's derivatives, the step (and the laws that solve with M)
#: divide by M: their rounding grows with cond(M), up to about 1e3 at the states drawn here.
SOLVES = ("fd", "lin_A1", "lin_A2", "lin_F", "Lambda", "osc", "ct_task", "fd_derivatives", "step",
          "step_jacobian")
SOLVE_TOLERANCE = 1e3 * EXACT_TOLERANCE


def _robot(name: str):
    if name == "panda":
        return spec.load(robot_data(PANDA), selection=spec.ChainSelection(tip="panda_hand"))
    return spec.load(name)


@functools.cache
def _function_sets(name: str, symbolic: bool):
    robot = _robot(name)
    sets = {}
    for formulation in FORMULATIONS:
        options = pipeline.GenerationOptions(symbolic_parameters=symbolic, formulation=formulation)
        model = pipeline.symbolic_model(robot, options)
        assert model.formulation == formulation
        sets[formulation] = {f.quantity: f for f in pipeline.function_set(model)}
    return robot, sets


def _inputs(ports, rng, nominal: tuple) -> list:
    values = []
    for port in ports:
        if port.name in ("p", "pc"):
            values.append(np.asarray(nominal) * rng.uniform(0.8, 1.2, len(nominal)))
        elif port.name in ("kp", "kv"):
            values.append(rng.uniform(5, 100, port.rows))
        elif port.name == "h":  # a control loop's step, not 1.5 s of an arm's flow
            values.append(rng.uniform(1e-4, 2e-2, (1, 1)))
        else:
            values.append(rng.uniform(-1.5, 1.5, (port.rows, port.cols)))
    return values


def _assert_same(name: str, got, expected, tolerance: float) -> None:
    got, expected = np.asarray(got), np.asarray(expected)
    scale = max(np.abs(expected).max(), SCALE_FLOOR)
    assert np.abs(got - expected).max() <= tolerance * scale, (name, np.abs(got - expected).max(), scale)


@pytest.mark.parametrize("name, symbolic", [("planar2", False), ("planar2", True), ("puma560", False),
                                            pytest.param("panda", False, marks=pytest.mark.slow)])
def test_newton_euler_functions_equal_lagrange_ones(name, symbolic):
    robot, sets = _function_sets(name, symbolic)
    recursive, lagrange = sets["newton-euler"], sets["lagrange"]
    assert recursive.keys() == lagrange.keys()
    nominal = tuple(v for _, v in robot.parameters)
    rng = np.random.default_rng(31)
    for quantity, generated in recursive.items():
        assert generated.inputs == lagrange[quantity].inputs
        tolerance = SOLVE_TOLERANCE if quantity in SOLVES else EXACT_TOLERANCE
        for _ in range(3):
            args = _inputs(generated.inputs, rng, nominal)
            for got, expected in zip(generated.function.call(args), lagrange[quantity].function.call(args)):
                _assert_same(quantity, got, expected, tolerance)


def test_robustness_batch_point_equals_lagrange():
    robot = _robot("planar2")
    points = {}
    for formulation in FORMULATIONS:
        options = pipeline.GenerationOptions(symbolic_parameters=True, formulation=formulation)
        points[formulation] = linearise.plant_controller_point(pipeline.symbolic_model(robot, options))
    nominal = tuple(v for _, v in robot.parameters)
    rng = np.random.default_rng(32)
    point = points["newton-euler"]
    for _ in range(5):
        args = [np.asarray(nominal) * rng.uniform(0.8, 1.2, len(nominal)) if point.name_in(i) in ("pc", "p")
                else rng.uniform(5, 100, point.size1_in(i)) if point.name_in(i) in ("kp", "kv")
                else rng.uniform(-1.5, 1.5, point.size1_in(i)) for i in range(point.n_in())]
        for got, expected in zip(point.call(args), points["lagrange"].call(args)):
            _assert_same("robust_point", got, expected, SOLVE_TOLERANCE)


def test_recursive_forms_are_smaller_for_a_real_arm():
    # the point of the Newton-Euler formulation's M, fd and linearisation (Panda's counts
    # are in docs/benchmarks.md; Lagrange's M is O(n^3), the CRBA's O(n^2))
    _, sets = _function_sets("puma560", False)
    for quantity in ("M", "fd", "dMu_dq", "lin_A1", "lin_F"):
        assert (sets["newton-euler"][quantity].function.n_instructions()
                < sets["lagrange"][quantity].function.n_instructions() / 2), quantity
