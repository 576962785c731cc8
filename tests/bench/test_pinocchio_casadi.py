"""``ctgen bench --pinocchio-casadi``: Pinocchio's own code generation route beside ctgen's C.

The fast tests cover everything but the C++ generator: the model export (against Pinocchio's
full URDF model, locked joints held by hand), the friction rule, and the emit / compile /
time / check path, fed with CasADi functions of planar2 from ctgen's second formulation
(Newton-Euler; the default is Lagrange), so two independent derivations meet. The slow test
builds the C++ generator (about 2 minutes and 4 GB of memory on two cores, once per
pin/casadi version thanks to the build cache) and runs the whole route on planar2 and on a
UR5 with a joint locked at a nonzero value.
"""

from __future__ import annotations

import re

import casadi
import numpy as np
import pytest
from conftest import PANDA, UR5, robot_data

import ctgen.spec
from ctgen.bench import pinocchio_casadi, timing
from ctgen.codegen.pipeline import GenerationOptions, function_set, symbolic_model
from ctgen.common.verification import EXACT_TOLERANCE
from ctgen.spec.types import ChainSelection

pin = pytest.importorskip("pinocchio")

def bench_state(n: int) -> dict:
    """The bench state of bench_main.c (fill_inputs) for n joints."""
    s = np.arange(1, n + 1, dtype=float)
    return {"q": 0.3 * s - 0.7, "dq": 0.5 - 0.2 * s, "qdd": 0.1 * s, "dqr": 0.05 * s, "ddqr": -0.2 * s,
            "kp": np.full(n, 100.0), "kv": np.full(n, 20.0)}


def read_model_text(path) -> tuple:
    """A Pinocchio model from the model text (the format of runtime_c/pinocchio_bench/
    model_text.hpp), rebuilt here in Python, and the state of its last line."""
    lines = path.read_text().splitlines()
    n, *gravity = lines[0].split()
    model = pin.Model()
    parent = 0
    armature = []
    for k, line in enumerate(lines[1:1 + int(n)]):
        kind, *numbers = line.split()
        x = np.array([float(v) for v in numbers])
        joint = getattr(pin, kind)(x[:3]) if "Unaligned" in kind else getattr(pin, kind)()
        placement = pin.SE3(x[3:12].reshape(3, 3), x[12:15])
        parent = model.addJoint(parent, joint, placement, f"j{k}")
        model.appendBodyToJoint(parent, pin.Inertia(x[15], x[16:19], x[19:28].reshape(3, 3)), pin.SE3.Identity())
        armature.append(x[28])
    model.armature = np.array(armature)
    model.gravity = pin.Motion(np.array([float(g) for g in gravity]), np.zeros(3))
    state = np.array([float(v) for v in lines[-1].split()])
    return model, state


def test_export_holds_locked_joints_at_their_values(tmp_path):
    """The exported Panda (fingers locked, one at 2 cm) is Pinocchio's full URDF model with
    the fingers held there: same joint torques at the bench state."""
    path = robot_data(PANDA)
    arm = ctgen.spec.load(path, selection=ChainSelection(tip="panda_hand", locks={"panda_finger_joint1": 0.02}))
    state = bench_state(arm.nq)
    pinocchio_casadi.export_model(arm, state, tmp_path / "model.txt")
    model, line = read_model_text(tmp_path / "model.txt")
    assert model.nq == arm.nq == 7
    q, dq, qdd = line[:7], line[7:14], line[14:21]
    np.testing.assert_array_equal(np.concatenate([q, dq, qdd]), np.concatenate([state["q"], state["dq"], state["qdd"]]))
    full = pin.buildModelFromUrdf(path)
    fingers = [full.joints[full.getJointId(name)].idx_q for name in ("panda_finger_joint1", "panda_finger_joint2")]
    arm_q = [i for i in range(full.nq) if i not in fingers]
    x, v, a = np.zeros(full.nq), np.zeros(full.nv), np.zeros(full.nv)
    x[arm_q], v[arm_q], a[arm_q] = q, dq, qdd
    x[fingers[0]] = 0.02
    expected = pin.rnea(full, full.createData(), x, v, a)[arm_q]
    np.testing.assert_allclose(pin.rnea(model, model.createData(), q, dq, qdd), expected, rtol=EXACT_TOLERANCE,
                               atol=EXACT_TOLERANCE)


def test_friction_is_left_out_of_ctgens_side_only_where_there_is_some():
    panda = ctgen.spec.load(robot_data(PANDA), selection=ChainSelection(tip="panda_hand"))
    assert pinocchio_casadi.has_friction(panda)  # <dynamics damping="0.003">
    ours = pinocchio_casadi.compared_spec(panda)
    assert ours is not panda and not pinocchio_casadi.has_friction(ours)
    no_friction = ctgen.spec.load(robot_data(PANDA), selection=ChainSelection(tip="panda_hand", friction=False))
    assert pinocchio_casadi.compared_spec(no_friction) is no_friction
    ur5 = ctgen.spec.load(robot_data(UR5))  # damping="0.0"
    assert pinocchio_casadi.compared_spec(ur5) is ur5


def renamed(function: casadi.Function, name: str) -> casadi.Function:
    inputs = function.sx_in()
    return casadi.Function(name, inputs, function.call(inputs), function.name_in(), function.name_out())


@pytest.fixture(scope="module")
def newton_euler_planar2():
    """planar2's ct_pd, id, M, fd and N by ctgen's Newton-Euler formulation, under the
    names and inputs of Pinocchio's functions, with the route's derivatives of that id and
    fd (route_derivatives, as of Pinocchio's), and the forms those derivatives took."""
    planar2 = ctgen.spec.load("planar2")
    model = symbolic_model(planar2, GenerationOptions(formulation="newton-euler"))
    functions = {f.quantity: f.function for f in function_set(model)}
    ours = {q: renamed(functions[q], f"{pinocchio_casadi.PREFIX}_{q}") for q in pinocchio_casadi.COMPARED}
    derivatives, forms = pinocchio_casadi.route_derivatives(ours)
    return planar2, {**ours, **derivatives}, forms


def test_route_derivatives_are_casadis_jacobians_of_rnea_and_aba(newton_euler_planar2):
    """Both forms are built and the smaller kept; the outputs are Pinocchio's three, and
    the third block is M (resp. its inverse), by differentiation alone."""
    _, functions, forms = newton_euler_planar2
    assert set(forms) == set(pinocchio_casadi.DERIVATIVES) and set(forms.values()) <= {"forward", "reverse"}
    state = bench_state(2)
    q, dq, qdd = state["q"], state["dq"], state["qdd"]
    for quantity, outputs in pinocchio_casadi.DERIVATIVE_OUTPUTS.items():
        function = functions[quantity]
        assert function.name() == f"{pinocchio_casadi.PREFIX}_{quantity}"
        assert function.name_out() == list(outputs) and function.n_in() == 3
    M = np.array(functions["M"](q))
    _, _, M_by_ad = (np.array(x) for x in functions["id_derivatives"](q, dq, qdd))
    _, _, Minv_by_ad = (np.array(x) for x in functions["fd_derivatives"](q, dq, qdd))
    np.testing.assert_allclose(M_by_ad, M, rtol=EXACT_TOLERANCE, atol=EXACT_TOLERANCE)
    np.testing.assert_allclose(Minv_by_ad @ M, np.eye(2), atol=EXACT_TOLERANCE)
    # the dq partial against central differences of id itself
    eps = 1e-6
    dtau_dq = np.array(functions["id_derivatives"](q, dq, qdd)[0])
    columns = [(np.array(functions["id"](q + eps * e, dq, qdd)) - np.array(functions["id"](q - eps * e, dq, qdd)))
               / (2 * eps) for e in np.eye(2)]
    np.testing.assert_allclose(dtau_dq, np.hstack(columns), rtol=1e-7, atol=1e-7)


def test_side_by_side_times_and_checks_two_derivations_of_one_arm(newton_euler_planar2):
    planar2, functions, forms = newton_euler_planar2
    assert planar2.nq == 2
    comparison = pinocchio_casadi.side_by_side(planar2, functions, 300, timing.BENCH_CFLAGS,
                                               timing.ctgen_side, forms=forms)
    assert comparison.agreed, comparison.differences
    assert set(comparison.ctgen_ns) == set(comparison.pinocchio_ns) == set(pinocchio_casadi.TIMED)
    assert all(ns > 0 for ns in [*comparison.ctgen_ns.values(), *comparison.pinocchio_ns.values()])
    assert comparison.pinocchio_instructions == {q: f.n_instructions() for q, f in functions.items()}
    table = comparison.table().splitlines()
    assert f"compiled {timing.BENCH_CFLAGS}" in table[0] and "without friction" not in table[0]
    compared = len(pinocchio_casadi.COMPARED)
    rows = {line.split()[0]: line.split() for line in table[2:2 + compared]}
    assert list(rows) == list(pinocchio_casadi.COMPARED)
    # the derivatives: one ratio line each, time and SX instructions of both sides
    derivative_lines = table[2 + compared:-2]
    assert len(derivative_lines) == len(pinocchio_casadi.DERIVATIVES)
    for quantity, line in zip(pinocchio_casadi.DERIVATIVES, derivative_lines):
        found = re.fullmatch(rf"{quantity} / Pin->CasADi jacobian of (rnea|aba) \(.*\), time ratio = ([0-9.]+) "
                             r"\(([0-9.]+) / ([0-9.]+) ns\), SX instructions (\d+) / (\d+) = ([0-9.]+) "
                             r"\(CasADi (forward|reverse) mode, the smaller; rel. difference ([0-9.e+-]+)\)", line)
        assert found, line
        ours, theirs = comparison.ctgen_ns[quantity], comparison.pinocchio_ns[quantity]
        assert float(found[2]) == pytest.approx(ours / theirs, abs=0.006)
        assert float(found[3]) == pytest.approx(ours, abs=0.06) and float(found[4]) == pytest.approx(theirs, abs=0.06)
        assert int(found[5]) == comparison.ctgen_instructions[quantity] > 0
        assert int(found[6]) == functions[quantity].n_instructions() > 0
        assert found[8] == forms[quantity] and float(found[9]) <= EXACT_TOLERANCE
    for quantity, row in rows.items():  # function, ctgen ns, Pinocchio ns, ratio, instructions of both
        ours, theirs = comparison.ctgen_ns[quantity], comparison.pinocchio_ns[quantity]
        assert float(row[3]) == pytest.approx(ours / theirs, abs=0.006)
        assert int(row[4]) == comparison.ctgen_instructions[quantity] and int(row[5]) == functions[quantity].n_instructions()
    assert table[-1].endswith("agree to 1e-12 (relative)")
    # the libm floor, timed in the same program: sin and cos of q2 for planar2
    assert 0 < comparison.trig_floor_ns and table[-2].startswith("sin and cos of q2..qn alone: ")
    assert float(table[-2].split(" = ")[1].split()[0]) == pytest.approx(
        comparison.trig_floor_ns / comparison.pinocchio_ns["M"], abs=0.006)


def with_inertia_scaled(functions: dict, factor: float) -> dict:
    """``functions`` with M multiplied by ``factor``: another arm's inertia matrix."""
    q = functions["M"].sx_in()[0]
    return dict(functions, M=casadi.Function(f"{pinocchio_casadi.PREFIX}_M", [q], [factor * functions["M"](q)],
                                             ["q"], ["M"]))


def test_side_by_side_fails_loudly_on_another_model(newton_euler_planar2):
    """An inertia matrix 0.1 % off (a different arm, as a wrong lock would make) is caught."""
    planar2, functions, _ = newton_euler_planar2
    wrong = with_inertia_scaled(functions, 1.001)
    comparison = pinocchio_casadi.side_by_side(planar2, wrong, 100, timing.BENCH_CFLAGS,
                                               timing.ctgen_side)
    assert not comparison.agreed and comparison.disagreements() == ["M"]
    assert comparison.differences["M"] == pytest.approx(1e-3, rel=1e-6)
    assert "DIFFER beyond 1e-12 in M" in comparison.table()


def test_bench_exits_1_when_the_outputs_differ(newton_euler_planar2, monkeypatch, capsys):
    from ctgen.commands import main

    wrong = with_inertia_scaled(newton_euler_planar2[1], 1.01)
    monkeypatch.setattr(pinocchio_casadi, "check_prerequisites", lambda spec: None)  # no C++ build here
    monkeypatch.setattr(pinocchio_casadi, "compare", lambda spec, calls, cflags, ctgen_side: pinocchio_casadi.side_by_side(
        pinocchio_casadi.compared_spec(spec), wrong, calls, cflags, ctgen_side))
    assert main(["bench", "planar2", "--quick", "--pinocchio-casadi", "--calls", "100"]) == 1
    captured = capsys.readouterr()
    assert "DIFFERENT" in captured.out
    assert captured.err.strip() == ("ctgen bench: Pinocchio->CasADi and ctgen differ in M at the bench state: "
                                    "not the same model")


def test_explicit_dynamics_is_refused_before_any_work(capsys):
    from ctgen.commands import main

    assert main(["bench", "egeland3", "--quick", "--pinocchio-casadi"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "egeland3 (built-in): [dynamics]: an explicit-dynamics spec" in err


def test_a_state_round_trips_through_the_bench_lines():
    state = bench_state(3)
    _, _, parsed = pinocchio_casadi.parse_timings(pinocchio_casadi.state_lines(state))
    assert list(parsed) == list(state)
    for name, values in state.items():
        np.testing.assert_array_equal(parsed[name], values)


@pytest.mark.slow
@pytest.mark.skipif(pinocchio_casadi.pinocchio_prefix() is None,
                    reason="needs the pin wheel's C++ build dependencies (the bench extra: cmeel-eigen, urdfdom headers)")
def test_pinocchio_casadi_route_matches_ctgen(capsys):
    """The C++ generator (built once into the build cache) on a TOML chain and on a URDF
    arm with a joint locked at 0.3 rad: outputs equal to 1e-12, the table printed."""
    from ctgen.commands import main

    planar2 = ctgen.spec.load("planar2")
    comparison = pinocchio_casadi.compare(planar2, 300, timing.BENCH_CFLAGS, timing.ctgen_side)
    assert comparison.agreed, comparison.differences
    # Pinocchio's recursive algorithms on 2 joints: more instructions than nothing, fewer than a thousand
    assert all(0 < n < 1000 for n in comparison.pinocchio_instructions.values())
    status = main(["bench", robot_data(UR5), "--lock", "wrist_3_joint=0.3", "--quick",
                   "--pinocchio-casadi", "--calls", "300"])
    out = capsys.readouterr().out
    assert status == 0, out
    assert "Pinocchio->CasADi (Pinocchio" in out and "agree to 1e-12 (relative)" in out
    assert re.search(r"id_derivatives / Pin->CasADi jacobian of rnea .*, time ratio = [0-9.]+ .*SX instructions "
                     r"\d+ / \d+ = [0-9.]+", out)
    assert re.search(r"fd_derivatives / Pin->CasADi jacobian of aba .*, time ratio = [0-9.]+ .*SX instructions "
                     r"\d+ / \d+ = [0-9.]+", out)
