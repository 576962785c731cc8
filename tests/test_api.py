"""The Python API (gen/ctgen/api.py, ``import ctgen``): load, compile, simulate, validate,
generate and robustness on the built-in robots, and the runnable quickstart example."""

from __future__ import annotations

import re
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
from conftest import REPO, ctgen_env

import ctgen
from ctgen.common.errors import SpecError
from ctgen.robustness.egeland import make_settings
from ctgen.simulate.options import from_fields

#: planar2's numbers (gen/ctgen/robots/planar2.toml).
M1 = M2 = A1 = A2 = 1.0
G = 9.8
#: The compiled closed form against numpy's evaluation of the textbook's: a few dozen
#: flops on O(10) numbers, so rounding stays below 1e-13 absolute.
ROUNDING = 1e-12
#: The C runtime logs t with %.17g; a time summed step by step (1000 additions of 1e-3 s)
#: is off by ~1e-13 s at most, so 1e-9 s still tells the last row from the one before.
TIME_ROUNDING = 1e-9
QUICKSTART = REPO / "docs" / "examples" / "quickstart.py"


def textbook_M(q):
    """Lewis et al. Example 3.4-1, eq. 1 (from Example 2.2-2)."""
    c2 = np.cos(q[1])
    m12 = A2 * M2 * (A1 * c2 + A2)
    return np.array([[A1**2 * (M1 + M2) + 2 * A1 * A2 * M2 * c2 + A2**2 * M2, m12],
                     [m12, A2**2 * M2]])


def textbook_N(q, dq):
    """V + G of the same example: V = [-m2 a1 a2 (2 dq1 dq2 + dq2^2) s2, m2 a1 a2 dq1^2 s2],
    G = [(m1 + m2) g a1 c1 + m2 g a2 c12, m2 g a2 c12]."""
    s2, c1, c12 = np.sin(q[1]), np.cos(q[0]), np.cos(q[0] + q[1])
    V = np.array([-M2 * A1 * A2 * (2 * dq[0] * dq[1] + dq[1] ** 2) * s2, M2 * A1 * A2 * dq[0] ** 2 * s2])
    gravity = np.array([(M1 + M2) * G * A1 * c1 + M2 * G * A2 * c12, M2 * G * A2 * c12])
    return V + gravity


@pytest.fixture(scope="module")
def robot():
    return ctgen.load("planar2")


@pytest.fixture(scope="module")
def lib(robot):
    return robot.compile()


def test_load_describes_the_robot(robot):
    assert robot.name == "planar2" and robot.nq == 2
    assert robot.joint_names == ("theta1", "theta2")
    assert robot.parameters == {"m1": 1.0, "m2": 1.0, "a1": 1.0, "a2": 1.0, "g": 9.8}
    assert "planar2" in ctgen.builtin_robots()


@pytest.mark.parametrize("q", [(0.0, 0.0), (0.3, -0.8), (-2.0, 2.9), (1.0, np.pi)])
def test_compiled_M_is_the_textbook_closed_form(lib, q):
    M = lib.M(q)
    assert M.shape == (2, 2)
    np.testing.assert_allclose(M, textbook_M(q), rtol=0, atol=ROUNDING)


@pytest.mark.parametrize("q, dq", [((0.3, -0.8), (0.5, 1.0)), ((-2.0, 2.9), (-1.5, 0.25))])
def test_compiled_N_is_the_textbook_closed_form(lib, q, dq):
    np.testing.assert_allclose(lib.N(q, dq), textbook_N(q, dq), rtol=0, atol=ROUNDING)
    # fd solves M qdd = tau - N: check by the textbook's M, N.
    tau = np.array([2.0, -1.0])
    qdd = lib.fd(q, dq, tau)
    np.testing.assert_allclose(textbook_M(q) @ qdd + textbook_N(q, dq), tau, rtol=0, atol=ROUNDING)


def test_simulate_ends_at_the_duration(robot):
    run = robot.simulate(from_fields({"timing.duration": 1.0}))
    assert isinstance(run, ctgen.SimulationResult)
    assert run.t[0] == 0.0
    assert run.t[-1] == pytest.approx(1.0, abs=TIME_ROUNDING)
    assert run.block("e").shape == (len(run.t), 2)
    assert run.columns[:1] == ("t",)


def test_simulate_with_mujoco_as_the_plant(robot):
    pytest.importorskip("mujoco")
    options = from_fields({"timing.duration": 0.5})
    mujoco, runtime = robot.simulate(options, plant="mujoco"), robot.simulate(options)
    assert mujoco.columns == runtime.columns
    assert np.abs(mujoco.block("q") - runtime.block("q")).max() < 1e-9  # the same loop (test_mujoco_plant.py)
    with pytest.raises(ValueError, match="plant must be"):
        robot.simulate(options, plant="bullet")


def test_validate_passes(robot):
    report = robot.validate(samples=10)
    assert isinstance(report, ctgen.Report)
    assert report.samples == 10 and report.checks
    assert report.passed, report.table()


def test_generate_writes_the_sources(robot, tmp_path):
    code = robot.generate()
    assert isinstance(code, ctgen.GeneratedCode)
    written = code.write(tmp_path / "out")
    expected = sorted(["CMakeLists.txt", "planar2.h", *(f"planar2_{q}.c" for q in code.quantities)])
    assert sorted(p.name for p in written) == expected
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == expected
    assert "#define PLANAR2_NQ 2" in (tmp_path / "out" / "planar2.h").read_text()


def test_casadi_gives_the_functions_the_c_is_generated_from(robot, lib):
    functions = robot.casadi()
    assert list(functions) == list(lib.functions)  # every quantity, in header order
    rng = np.random.default_rng(3)
    for quantity, function in functions.items():
        compiled = lib[quantity]
        assert function.is_a("SXFunction"), quantity  # step_jacobian's MX expanded
        assert function.name() == compiled.name == f"planar2_{quantity}"
        assert function.name_in() == compiled.input_names and function.name_out() == compiled.output_names
        inputs = [rng.uniform(-1, 1, function.size_in(i)) for i in range(function.n_in())]
        for got, want in zip(function.call([ca.DM(x) for x in inputs]), compiled(*inputs)):
            np.testing.assert_allclose(np.array(got).reshape(np.shape(want)), want, rtol=1e-11, atol=1e-11,
                                       err_msg=quantity)
    np.testing.assert_allclose(np.array(functions["M"]([0.3, -0.8])), textbook_M((0.3, -0.8)), rtol=0, atol=ROUNDING)


def test_casadi_with_symbolic_parameters_takes_p_last(robot):
    functions = robot.casadi(ctgen.GenerationOptions(symbolic_parameters=True))
    assert all(f.name_in()[-1] == "p" and f.size_in(f.n_in() - 1) == (5, 1) for f in functions.values())
    M = functions["M"]([0.3, -0.8], list(robot.parameters.values()))
    np.testing.assert_allclose(np.array(M), textbook_M((0.3, -0.8)), rtol=0, atol=ROUNDING)


def test_load_of_a_missing_file_is_a_spec_error(tmp_path):
    missing = tmp_path / "no" / "arm.toml"
    with pytest.raises(SpecError) as caught:
        ctgen.load(str(missing))
    assert str(missing) in str(caught.value)
    with pytest.raises(SpecError, match="no such spec file or built-in robot"):
        ctgen.load("no_such_robot")


def test_robustness_on_egeland3():
    result = ctgen.load("egeland3").robustness(make_settings(3, [100.0], [20.0], velocity_grid=2, angle_step=30.0))
    assert isinstance(result, ctgen.RobustnessResult)
    assert result.text().startswith("ctgen robustness egeland3")
    assert isinstance(result.data, dict) and result.data


def test_quickstart_runs(tmp_path):
    done = subprocess.run([sys.executable, str(QUICKSTART)], cwd=tmp_path, env=ctgen_env(),
                          capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "robot planar2: 2 joints (theta1, theta2)" in out
    assert "fd(q, dq, id(q, dq, a)) = a within 1e-12: True" in out
    assert "all checks passed" in out
    for name in ("CMakeLists.txt", "planar2.h"):
        assert f"wrote {name} (" in out
    assert re.search(r"wrote \d+ sources planar2_<quantity>\.c, one per function \(\d+ lines\)", out)
    assert str(tmp_path) not in out  # nothing machine-specific is printed
    assert list(tmp_path.iterdir()) == []  # and nothing is left in the working folder
