"""Spec, expressions (gen/ctgen/spec/expressions.py): the arithmetic a spec field may hold, and
everything else refused with a SpecError that names the field, never evaluated."""

from __future__ import annotations

import math
import subprocess
import sys
from fractions import Fraction

import pytest
import sympy as sp
from specs import ONE_JOINT, replaced

from ctgen import spec
from ctgen.common.errors import SpecError
from ctgen.spec.expressions import number_to_sympy, parse_expression

SYMBOLS = {name: sp.Symbol(name, real=True) for name in ("a1", "a2", "m", "g")}
a1, a2, m, g = (SYMBOLS[k] for k in ("a1", "a2", "m", "g"))
SOURCE = "arm.toml"
FIELD = "joints[1].mass"


def parse(text: str) -> sp.Expr:
    return parse_expression(text, SYMBOLS, SOURCE, FIELD)


@pytest.mark.parametrize("text, expected", [
    ("a1", a1),
    ("-g", -g),
    ("+a2", a2),
    ("2*a1 + 3/4", 2 * a1 + sp.Rational(3, 4)),   # 3/4 stays an exact rational
    ("a1 - a2 * m", a1 - a2 * m),
    ("a1**2 / (m + 1)", a1**2 / (m + 1)),
    ("pi/2", sp.pi / 2),
    ("sqrt(a1**2 + a2**2)", sp.sqrt(a1**2 + a2**2)),
    ("sin(a1) * cos(a2)", sp.sin(a1) * sp.cos(a2)),
    ("tan(pi/4)", sp.Integer(1)),
    ("exp(0)", sp.Integer(1)),
    ("0.5 * m", sp.Float(0.5) * m),
    ("  a1  ", a1),                                # surrounding blanks are ignored
])
def test_accepts_arithmetic_of_parameters(text, expected):
    got = parse(text)
    assert sp.simplify(got - expected) == 0, got
    assert got.free_symbols <= set(SYMBOLS.values())


def test_result_keeps_parameters_symbolic():
    got = parse("m * g * a1")
    assert got.free_symbols == {m, g, a1}
    assert got.subs({m: 2, g: 9.5, a1: 0.5}) == sp.Float(9.5)


@pytest.mark.parametrize("text, problem", [
    ("b + 1", "unknown parameter 'b'"),
    ("a1.real", "unsupported attribute"),
    ("().__class__", "unsupported attribute"),
    ("abs(a1)", "unsupported call"),
    ("open('x')", "unsupported call"),
    ("__import__('os')", "unsupported call"),
    ("__import__('os').system('true')", "unsupported"),
    ("lambda: 1", "unsupported lambda"),
    ("[x for x in (1, 2)]", "unsupported listcomp"),
    ("sum(x for x in (1, 2))", "unsupported"),
    ("sin(a1, a2)", "unsupported call"),
    ("sin(x=a1)", "unsupported call"),
    ("'text'", "is not a number"),
    ("True", "is not a number"),
    ("1e999", "non-finite"),
    ("a1 % 2", "unsupported binop"),
    ("a1 if m else a2", "unsupported ifexp"),
    ("a1 < a2", "unsupported compare"),
    ("(a1, a2)", "unsupported tuple"),
    ("1 +", "cannot parse"),
])
def test_refuses_everything_but_arithmetic(text, problem):
    with pytest.raises(SpecError) as caught:
        parse(text)
    error = caught.value
    assert error.source == SOURCE and error.field == FIELD
    message = str(error)
    assert message.startswith(f"{SOURCE}: {FIELD}: "), message
    assert problem in message, message
    assert "\n" not in message


def test_unknown_name_lists_the_parameters():
    with pytest.raises(SpecError, match=r"parameters: a1, a2, g, m"):
        parse("2 * L")


def test_a_spec_field_reports_its_path():
    text = replaced(ONE_JOINT, "mass = 1.0", "mass = \"__import__('os').getpid()\"").encode()
    with pytest.raises(SpecError) as caught:
        spec.parse(text, "arm.toml")
    assert caught.value.field == "joints[0].mass"
    assert str(caught.value).startswith("arm.toml: joints[0].mass: ")


@pytest.mark.parametrize("value", [0, 3, -7, 2**70, -(2**63) - 1])
def test_integers_stay_exact(value):
    got = number_to_sympy(value)
    assert isinstance(got, sp.Integer) and int(got) == value


def test_integral_floats_become_integers():
    assert number_to_sympy(3.0) == sp.Integer(3) and isinstance(number_to_sympy(3.0), sp.Integer)
    assert isinstance(number_to_sympy(-0.0), sp.Integer)
    assert int(number_to_sympy(1e20)) == 10**20  # 1e20 is exactly representable


@pytest.mark.parametrize("value", [0.1, 0.1 + 0.2, 1 / 3, -2.5, 9.81, 1e-300, 5e-324, 1.7976931348623157e308,
                                   math.pi, 123456.789])
def test_floats_round_trip_exactly(value):
    got = number_to_sympy(value)
    assert float(got) == value
    # Not just the nearest double: the exact binary value, all 53 bits (Fraction is exact).
    exact = Fraction(value)
    assert sp.Rational(got) == sp.Rational(exact.numerator, exact.denominator)


def test_booleans_are_not_numbers():
    with pytest.raises(TypeError):
        number_to_sympy(True)


#: Parsing a short expression takes milliseconds, and Python's and sympy's start-up in a fresh
#: process about 1 s here; 15 s covers that on a loaded CI machine. The unbounded
#: evaluation this guards against took minutes.
PARSE_TIME_LIMIT = 15.0


def test_a_tower_of_powers_is_refused_promptly():
    script = ("import sympy as sp\n"
              "from ctgen.common.errors import SpecError\n"
              "from ctgen.spec.expressions import parse_expression\n"
              "try:\n"
              "    parse_expression('9**9**9', {}, 'arm.toml', 'joints[0].mass')\n"
              "except SpecError as exc:\n"
              "    print(exc)\n")
    try:
        done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                              check=False, timeout=PARSE_TIME_LIMIT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"parse_expression('9**9**9') still running after {PARSE_TIME_LIMIT} s")
    assert done.returncode == 0 and "joints[0].mass" in done.stdout, done.stderr
