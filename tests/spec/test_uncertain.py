"""--uncertain NAME=LO:HI: parsing, names resolved against specs, the map theta -> p, bad input."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from ctgen import spec
from ctgen.codegen.pipeline import GenerationOptions, symbolic_model
from ctgen.common.errors import UsageError
from ctgen.spec import uncertain

# Two routes to the same M through sympy and CasADi: rounding only.
ROUNDING_TOLERANCE = 1e-12


def _resolve(robot, *texts):
    return uncertain.resolve(spec.load(robot), [uncertain.parse_option(t) for t in texts])


def _inertia(model_spec, p, q):
    model = symbolic_model(model_spec, GenerationOptions(symbolic_parameters=True))
    return np.asarray(ca.Function("M", [model.q, model.p], [model.M])(q, p))


@pytest.mark.parametrize("text, problem", [("m2", "NAME=LO:HI"), ("m2=a:b", "numbers"), ("m2=2:1", "below"),
                                           ("m2=0:inf", "finite")])
def test_bad_options_are_refused(text, problem):
    with pytest.raises(ValueError, match=problem):
        uncertain.parse_option(text)


def test_body_mass_is_the_same_plant_as_the_spec_parameter():
    # planar2's theta2 body is the point mass m2: theta2.mass = 1.7 kg and m2 = 1.7 kg are one plant
    by_body = _resolve("planar2", "theta2.mass=0.5:2")
    by_parameter = _resolve("planar2", "m2=0.5:2")
    assert by_body.uncertain[0].nominal == 1.0 and by_body.uncertain[0].unit == "kg"
    q = np.array([0.3, -1.1])
    np.testing.assert_allclose(_inertia(by_body.spec, by_body.plant_parameters([1.7]), q),
                               _inertia(by_parameter.spec, by_parameter.plant_parameters([1.7]), q),
                               rtol=ROUNDING_TOLERANCE)


def test_payload_mass_at_the_tip_adds_to_the_point_mass():
    # hand: a payload at the origin of planar2's last frame sits on the point mass m2
    import reference_planar2 as book

    model = _resolve("planar2", "payload.mass=0:5")
    assert [u.name for u in model.uncertain] == ["payload.mass"] and model.nominal[0] == 0.0
    q = np.array([0.7, 0.4])
    np.testing.assert_allclose(_inertia(model.spec, model.plant_parameters([2.5]), q),
                               book.inertia_matrix(q, m2=3.5), rtol=ROUNDING_TOLERANCE)


def test_payload_com_moves_along_the_last_joint_axis_and_inertia_adds_equally():
    model = _resolve("puma560", "payload.com=0:0.2", "payload.inertia=0:0.1", "payload.mass=0:3")
    names = [k for k, _ in model.spec.parameters]
    p = model.plant_parameters([0.1, 0.05, 2.0])
    values = dict(zip(names, p))
    # puma560's joints are DH: the joint axis is z of the joint frame
    assert (values["payload_cx"], values["payload_cy"], values["payload_cz"]) == (0.0, 0.0, 0.1)
    assert values["payload_ixx"] == values["payload_iyy"] == values["payload_izz"] == 0.05
    assert values["payload_mass"] == 2.0 and values["payload_ixy"] == 0.0


def test_friction_and_inertia_scale_become_parameters():
    model = _resolve("puma560", "q3.viscous=0:1", "q2.inertia=0.5:1.5")
    assert [u.unit for u in model.uncertain] == ["N m s/rad", "x nominal"]
    assert [u.nominal for u in model.uncertain] == [0.0, 1.0]
    assert {"joint3_viscous", "body2_inertia"} <= {k for k, _ in model.spec.parameters}
    np.testing.assert_array_equal(model.plant_parameters(model.nominal), model.nominal_p)


@pytest.mark.parametrize("texts, message", [
    (("nosuch=0:1",), "not a spec parameter"),
    (("q9.mass=0:1",), "no joint or link named"),
    (("payload.mass=1:2",), "must contain the controller's nominal value 0"),
    (("payload.mass=-1:2",), "cannot be negative"),
    (("m2=0:2", "m2=0:3"), "given twice"),
])
def test_bad_names_and_ranges_are_usage_errors(texts, message):
    robot = "puma560" if "q9" in texts[0] else "planar2"
    with pytest.raises(UsageError, match=message):
        _resolve(robot, *texts)


def test_explicit_specs_take_only_their_parameters():
    assert _resolve("egeland3c", "J22=10:40").uncertain[0].nominal > 0
    with pytest.raises(UsageError, match="explicitly"):
        _resolve("egeland3c", "payload.mass=0:1")
