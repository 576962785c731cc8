"""What an adaptive law estimates (ctgen.simulate.adaptation): names to entries of theta_hat,
bounds to the runtime's box, and the refusals."""

import math

import pytest

from ctgen.common.errors import OptionError
from ctgen.simulate import adaptation

#: A 2-joint arm: theta has 26 entries, m1..Izz1 (0..9), m2..Izz2 (10..19), fv1, fc1, Ia1,
#: fv2, fc2, Ia2 (20..25). The model's body 2 weighs 1.5 kg, of which 0.5 kg is its payload.
THETA0 = [1.0, 0.5, 0, 0, 0.1, 0, 0.2, 0, 0, 0.3, 1.5, 0.75, 0, 0, 0.1, 0, 0.4, 0, 0, 0.5,
          0.1, 0.2, 0.01, 0.1, 0.2, 0.01]


def adapted(text):
    return [k for k, on in enumerate(adaptation.resolve(text, 2, 1, THETA0, 0.5).mask) if on]


def test_names_pick_the_entries_of_theta_hat():
    assert adapted(None) == list(range(10, 20))  # the default: the payload body's ten
    assert adapted("payload.mass") == [10]
    assert adapted("payload.com") == [11, 12, 13]
    assert adapted("payload.inertia") == list(range(14, 20))
    assert adapted("fv2,m1") == [0, 23]
    assert adapted("base") == list(range(26))


def test_payload_mass_bounds_are_the_payloads_own_mass():
    resolved = adaptation.resolve("payload.mass=0:5,fv1=0:1", 2, 1, THETA0, 0.5)
    # the body without its payload weighs 1.0 kg: the body's m may go from 1 + 0 to 1 + 5
    assert (resolved.lower[10], resolved.upper[10]) == (1.0, 6.0)
    assert (resolved.lower[20], resolved.upper[20]) == (0.0, 1.0)
    assert resolved.lower[0] == -math.inf and resolved.upper[0] == math.inf


def test_gamma_is_zero_where_nothing_adapts():
    resolved = adaptation.resolve("payload.mass", 2, 1, THETA0, 0.5)
    gamma = resolved.gamma([2.0])
    assert gamma[10] == 2.0 and sum(gamma) == 2.0
    assert resolved.gamma(None)[10] == 10.0  # ctgen_defaults.h's CTGEN_ADAPTIVE_DEFAULT_GAMMA
    per_entry = resolved.gamma([float(k) for k in range(26)])
    assert per_entry[10] == 10.0 and sum(per_entry) == 10.0


@pytest.mark.parametrize("text, problem", [
    ("wheel", "nothing called 'wheel' adapts"),
    ("payload.com=0:1", "payload.com has 3 entries: bounds go on payload.mass"),
    ("payload.mass=1:5", "the controller's model has payload.mass = 0.5"),
    ("payload.mass=5:1", "LO <= HI"),
    ("payload.mass=0:nan", "two finite numbers"),
    ("payload.mass=0", "bounds are LO:HI"),
    ("m1,,m2", "an empty name"),
])
def test_refusals_name_the_field_and_the_problem(text, problem):
    with pytest.raises(OptionError) as caught:
        adaptation.resolve(text, 2, 1, THETA0, 0.5)
    assert caught.value.field == adaptation.FIELD
    assert problem in caught.value.problem
