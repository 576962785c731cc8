"""Spec (ctgen.spec): loading and validating specs, including every invalid spec under specs_invalid/."""

from __future__ import annotations

import subprocess
import sys

import pytest
import sympy as sp
from conftest import INVALID_SPECS, ctgen_env
from specs import EXPRESSION_ARM, PLANAR2_MDH, PLANAR2_ORIGIN, SLIDER, replaced

from ctgen import commands, spec
from ctgen.common.errors import SpecError
from ctgen.dynamics import chain as model
from ctgen.dynamics import lagrange as derive


def test_builtin_planar2_loads(planar2_spec):
    assert planar2_spec.name == "planar2"
    assert planar2_spec.nq == 2
    assert dict(planar2_spec.parameters) == {"m1": 1.0, "m2": 1.0, "a1": 1.0, "a2": 1.0, "g": 9.8}
    assert [j.name for j in planar2_spec.joints] == ["theta1", "theta2"]
    assert planar2_spec.gravity == (0, -planar2_spec.symbols["g"], 0)
    assert "planar2" in spec.builtin_robots()


def test_name_override_and_digest():
    a = spec.load("planar2", name="arm_a")
    b = spec.load("planar2")
    assert a.name == "arm_a" and b.name == "planar2"
    assert a.digest == b.digest and len(a.digest) == 64


@pytest.mark.parametrize("text", [PLANAR2_MDH, PLANAR2_ORIGIN])
def test_three_placements_give_the_same_arm(planar2_spec, text):
    """Standard DH, modified DH and URDF-style origin/axis (with an unnormalised axis)
    describe the same planar arm, so their derived M, V, G must agree symbolically."""
    other = spec.parse(text, "alt.toml")
    reference = derive.lagrange(model.chain_from_spec(planar2_spec), ())
    dyn = derive.lagrange(model.chain_from_spec(other), ())
    rename = {other.symbols[k]: planar2_spec.symbols[k] for k in other.symbols}
    for a, b in [(reference.M, dyn.M), (reference.V, dyn.V), (reference.G, dyn.G)]:
        assert sp.simplify(a - b.subs(rename)) == sp.zeros(*a.shape)


def test_expressions_reference_parameters():
    robot = spec.parse(EXPRESSION_ARM, "expr.toml")
    joint = robot.joints[0]
    assert joint.mass == robot.symbols["m"] + robot.symbols["payload"]
    assert joint.dh["alpha"] == sp.pi / 2
    assert float(joint.dh["a"]) == 1.0


def _expected(path):
    first = path.read_bytes().split(b"\n", 1)[0].decode("ascii")
    assert first.startswith("# expect: "), f"{path.name} lacks its '# expect:' line"
    return first[len("# expect: "):]


INVALID = sorted(INVALID_SPECS.glob("*.toml"))


def test_the_invalid_spec_suite_covers_the_issue():
    names = {p.stem for p in INVALID}
    for required in ["malformed_toml", "unknown_joint_key", "unknown_top_key", "missing_mass",
                     "negative_mass", "inertia_not_pd", "zero_axis", "nan_com", "unknown_parameter"]:
        assert required in names


@pytest.mark.parametrize("path", INVALID, ids=[p.stem for p in INVALID])
def test_invalid_spec_is_one_line_exit_2_nothing_written(path, tmp_path, capsys):
    out = tmp_path / "out"
    status = commands.main(["generate", str(path), "-o", str(out)])
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert str(path) in lines[0]
    assert _expected(path) in lines[0]
    assert not out.exists()


def test_invalid_spec_from_a_real_process_has_no_traceback(tmp_path):
    path = INVALID_SPECS / "negative_mass.toml"
    done = subprocess.run([sys.executable, "-m", "ctgen", "generate", str(path), "-o", str(tmp_path / "o")],
                          capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 2
    assert "Traceback" not in done.stderr
    assert done.stderr.count("\n") == 1
    assert not (tmp_path / "o").exists()


def test_unknown_robot_and_urdf_are_errors():
    with pytest.raises(SpecError, match="no such spec file or built-in robot"):
        spec.load("no_such_robot")
    with pytest.raises(SpecError, match="cannot read URDF"):
        spec.load("no_such_arm.urdf")


def test_point_mass_default_and_zero_mass_allowed():
    robot = spec.parse(replaced(SLIDER, b"mass = 1", b"mass = 0"), "m.toml")
    assert robot.joints[0].inertia == sp.zeros(3, 3)
    assert robot.joints[0].mass == 0


def test_bodies_problem_checks_a_spec_at_other_parameter_values(planar2_spec):
    from ctgen.spec.payload import Payload, attach
    from ctgen.spec.types import bodies_problem

    assert bodies_problem(planar2_spec, {}) is None
    assert bodies_problem(planar2_spec, {"m1": 0.0, "m2": 3.0}) is None
    assert bodies_problem(planar2_spec, {"m2": -1e-9}) == ("joints[1] ('theta2').mass", "must be >= 0, got -1e-09")
    loaded = attach(planar2_spec, Payload(0.5, (0.1, 0.0, 0.0), (0.01, 0.01, 0.01, 0.0, 0.0, 0.0)), "t", "payload")
    assert bodies_problem(loaded, {}) is None
    # a payload of negative inertia on a body of none: the merged body's inertia is not physical
    field, problem = bodies_problem(loaded, {"payload_ixx": -0.05})
    assert field == "joints[1] ('theta2').inertia" and "positive semi-definite" in problem
    # body and payload both massless: the merged centre of mass is 0/0
    field, problem = bodies_problem(loaded, {"m2": 0.0, "payload_mass": 0.0})
    assert field == "joints[1] ('theta2').com[0]" and "mass plus the payload's must stay > 0" in problem
