"""Spec, payload (ctgen.spec.payload): a payload merged into a body, against closed forms and
Pinocchio; its numbers as runtime parameters; --payload on the command line."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import DOUBLE_PENDULUM, UR5, assert_input_error, robot_data

from ctgen import Payload, commands, spec
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import SpecError
from ctgen.common.verification import EXACT_TOLERANCE, relative_error
from ctgen.spec.payload import PAYLOAD_PARAMETERS, parse_option
from ctgen.verify import pinocchio_reference

#: planar2's nominal numbers (gen/ctgen/robots/planar2.toml).
M1, M2, A1, A2, G = 1.0, 1.0, 1.0, 1.0, 9.8
#: A payload beyond the tip of link 2: mass (kg), offset along link 2 (m) and its moment of
#: inertia about z (kg m^2), the only one a planar arm feels (a flat disc in the x-y plane:
#: ixx = iyy = izz / 2, within the triangle inequality).
TIP_LOAD = (0.7, 0.25, 0.03)
OTHER_LOAD = (2.5, -0.1, 0.2)
STATES = 20


def planar2_closed_form(q, dq, load):
    """M and N of planar2 with a payload (mass mp at distance a2 + l along link 2, izz)
    from the two-link formulas (Lewis et al., Example 2.2-2, with a third point mass)."""
    mp, offset, izz = load
    L = A2 + offset
    c1, c2, s2, c12 = np.cos(q[0]), np.cos(q[1]), np.sin(q[1]), np.cos(q[0] + q[1])
    m11 = M1 * A1**2 + M2 * (A1**2 + A2**2 + 2 * A1 * A2 * c2) + mp * (A1**2 + L**2 + 2 * A1 * L * c2) + izz
    m12 = M2 * (A2**2 + A1 * A2 * c2) + mp * (L**2 + A1 * L * c2) + izz
    m22 = M2 * A2**2 + mp * L**2 + izz
    b = A1 * (M2 * A2 + mp * L)
    V = np.array([-b * s2 * (2 * dq[0] * dq[1] + dq[1] ** 2), b * s2 * dq[0] ** 2])
    Gv = np.array([(M1 + M2 + mp) * G * A1 * c1 + (M2 * A2 + mp * L) * G * c12, (M2 * A2 + mp * L) * G * c12])
    return np.array([[m11, m12], [m12, m22]]), V + Gv


def _payload(load) -> Payload:
    mp, offset, izz = load
    return Payload(mp, (offset, 0.0, 0.0), (izz / 2, izz / 2, izz, 0.0, 0.0, 0.0))


def _library(robot, options=None):
    folder, code = cached_generation(robot, options or GenerationOptions())
    return host.load_library(folder, robot.name, ("M", "N")), code


def _states(n, seed=3):
    rng = np.random.default_rng(seed)
    return [(rng.uniform(-np.pi, np.pi, n), rng.uniform(-2, 2, n)) for _ in range(STATES)]


@pytest.fixture(scope="module")
def planar2_loaded():
    return spec.load("planar2", payload=_payload(TIP_LOAD))


@pytest.fixture(scope="module")
def planar2_symbolic(planar2_loaded):
    return _library(planar2_loaded, GenerationOptions(symbolic_parameters=True))


def test_planar2_with_a_tip_payload_matches_the_closed_form(planar2_loaded):
    lib, _ = _library(planar2_loaded)
    for q, dq in _states(2):
        M, N = planar2_closed_form(q, dq, TIP_LOAD)
        assert relative_error(lib["M"](q)[0], M) < EXACT_TOLERANCE
        assert relative_error(lib["N"](q, dq)[0], N) < EXACT_TOLERANCE


def test_symbolic_payload_entries_reproduce_the_compiled_in_payload(planar2_loaded, planar2_symbolic):
    """One library with the payload in p: at the spec's payload it is the compiled-in code,
    at another payload it is that payload's closed form."""
    compiled, _ = _library(planar2_loaded)
    lib, code = planar2_symbolic
    assert code.parameter_names[-10:] == PAYLOAD_PARAMETERS
    nominal = np.array([v for _, v in code.parameters])
    other = nominal.copy()
    index = {name: i for i, name in enumerate(code.parameter_names)}
    other[index["payload_mass"]], other[index["payload_cx"]], other[index["payload_izz"]] = OTHER_LOAD
    for q, dq in _states(2, seed=4):
        assert relative_error(lib["M"](q, nominal)[0], compiled["M"](q)[0]) < EXACT_TOLERANCE
        assert relative_error(lib["N"](q, dq, nominal)[0], compiled["N"](q, dq)[0]) < EXACT_TOLERANCE
        M, N = planar2_closed_form(q, dq, OTHER_LOAD)
        assert relative_error(lib["M"](q, other)[0], M) < EXACT_TOLERANCE
        assert relative_error(lib["N"](q, dq, other)[0], N) < EXACT_TOLERANCE


def test_the_header_lists_the_payload_parameters(planar2_symbolic):
    folder, _ = cached_generation(spec.load("planar2", payload=_payload(TIP_LOAD)),
                                  GenerationOptions(symbolic_parameters=True))
    header = (folder / "planar2.h").read_text()
    for name in PAYLOAD_PARAMETERS:
        assert name in header


def test_ur5_payload_matches_pinocchio_with_the_body_appended():
    """Pinocchio reads the UR5 URDF itself and appends the payload to the last joint's body
    with its own inertia algebra; ctgen's merged body must give the same M and N."""
    pin = pytest.importorskip("pinocchio")
    load = Payload(2.0, (0.01, 0.02, 0.05), (0.01, 0.012, 0.008, 0.001, -0.0005, 0.0007))
    robot = pinocchio_reference.without_friction(spec.load(robot_data(UR5), payload=load))
    lib, _ = _library(robot)
    model = pin.buildModelFromUrdf(robot_data(UR5))
    last = model.njoints - 1
    model.appendBodyToJoint(last, pin.Inertia(load.mass, np.array(load.com), load.inertia_matrix), pin.SE3.Identity())
    reference = pinocchio_reference.PinocchioReference(model)
    assert model.names[last] == robot.joints[-1].name
    for q, dq in _states(6, seed=5):
        assert relative_error(lib["M"](q)[0], reference.M(q)) < EXACT_TOLERANCE
        assert relative_error(lib["N"](q, dq)[0], reference.N(q, dq)) < EXACT_TOLERANCE


def test_validate_against_pinocchio_with_a_payload_on_a_named_link(capsys):
    """The command line: --payload on a URDF body named by its link; Pinocchio's model gets
    the payload appended too, and a payload ctgen dropped would fail (the wrong-mass check)."""
    pytest.importorskip("pinocchio")
    path = robot_data(DOUBLE_PENDULUM)
    first = spec.load(path).joints[0]
    argv = ["validate", path, "--against", "pinocchio", "--samples", "20", "--payload", "1.5,0.1,0,0.2",
            "--payload-link", first.link]
    assert commands.main(argv) == 0, capsys.readouterr().out
    loaded = spec.load(path, payload=Payload(1.5, (0.1, 0.0, 0.2), link=first.link))
    assert loaded.payload.link == first.name
    assert loaded.joints[0].mass == spec.load(path).joints[0].mass + loaded.symbols["payload_mass"]


def test_payload_option_forms():
    assert parse_option("2").values == (2.0,) + (0.0,) * 9
    assert parse_option("2,0.1,0,0.3").com == (0.1, 0.0, 0.3)
    ten = parse_option("2,0,0,0,1,2,3,0.1,0.2,0.3")
    assert ten.inertia == (1.0, 2.0, 3.0, 0.1, 0.2, 0.3)
    assert parse_option(ten.option()) == ten and parse_option("2,0,0,0").option() == "2.0"
    for bad in ("2,1", "1,2,3,4,5", "x", "nan"):
        with pytest.raises(ValueError):
            parse_option(bad)


def test_spec_payload_table_and_the_option_agree(tmp_path):
    """[payload] in a TOML file and --payload give the same arm; --payload replaces the table."""
    text = spec.builtin_text("planar2").decode() + '\n[payload]\nmass = "2*m1"\ncom = [0.25, 0, 0]\n' \
                                                   'inertia = { ixx = 0.015, iyy = 0.015, izz = 0.03 }\nlink = "theta2"\n'
    path = tmp_path / "loaded.toml"
    path.write_text(text)
    table = spec.load(str(path))
    inertia = (0.015, 0.015, 0.03, 0.0, 0.0, 0.0)
    assert table.payload == Payload(2.0, (0.25, 0.0, 0.0), inertia, "theta2")
    option = spec.load("planar2", payload=Payload(2.0, (0.25, 0.0, 0.0), inertia))
    assert table.joints == option.joints and table.parameters == option.parameters
    replaced = spec.load(str(path), payload=Payload(0.5))
    assert dict(replaced.parameters)["payload_mass"] == 0.5
    assert replaced.digest not in (table.digest, option.digest)
    assert option.load_options == ("--payload 2.0,0.25,0.0,0.0,0.015,0.015,0.03,0.0,0.0,0.0",)


def test_the_banner_regenerates_with_the_payload(planar2_loaded):
    folder, _ = cached_generation(planar2_loaded)
    header = (folder / "planar2.h").read_text()
    assert f"ctgen generate planar2 --name planar2 --payload {_payload(TIP_LOAD).option()}" in header


@pytest.mark.parametrize("argv, message", [
    (["--payload", "1,2"], "expected 1, 4 or 10 numbers"),
    (["--payload", "-1"], "--payload.mass: must be >= 0"),
    (["--payload", "1,0,0,0,1,1,5,0,0,0"], "--payload.inertia: violates the triangle inequality"),
    # the option is --payload-link (the message said --payload.link)
    (["--payload", "1", "--payload-link", "elbow"], "--payload-link: no moving body named 'elbow'"),
    (["--payload-link", "theta1"], "--payload-link needs --payload"),
])
def test_bad_payload_options_are_one_line_exit_2(argv, message, tmp_path, capsys):
    out = tmp_path / "gen"
    assert_input_error(["generate", "planar2", "-o", str(out), *argv], capsys, message, out)


def test_a_payload_on_an_explicit_model_is_refused():
    with pytest.raises(SpecError, match="a payload needs a chain"):
        spec.load("egeland3", payload=Payload(1.0))
