"""Hostile numbers (gen/ctgen/spec/expressions.py, the number checks of gen/ctgen/spec/toml.py and
gen/ctgen/spec/urdf.py): every one is refused through the command line as one line on stderr that
names the file and the field, exit status 2, nothing written, and promptly; legal numbers
near the limits still load."""

from __future__ import annotations

import faulthandler
import math
import signal
import sys
from contextlib import contextmanager

import pytest
import sympy as sp

from ctgen import commands, spec
from ctgen.spec import urdf
from ctgen.spec.expressions import (
    MAX_EXPONENT,
    MAX_EXPRESSION_LENGTH,
    MAX_INTERMEDIATE,
    MAX_MAGNITUDE,
    MIN_MAGNITUDE,
    magnitude_problem,
    parse_expression,
)

#: Refusing bad input is a parse and a few checks, well under a second; 5 s covers a loaded
#: machine. Anything longer means the input is being computed with (the 370-million-digit
#: integer of '9**9**9' took minutes before the limits).
CASE_TIME_LIMIT = 5
#: A hang inside one C call (a huge exact power) never returns to Python, where the alarm's
#: exception is raised; faulthandler's watchdog thread then ends the whole run with every
#: thread's traceback, which fails it loudly instead of hanging it.
HARD_TIME_LIMIT = 60


class _TooSlow(Exception):
    pass


@contextmanager
def time_limit(seconds: int = CASE_TIME_LIMIT):
    """Fail the test when the block runs longer than ``seconds`` (SIGALRM), or end the
    process after HARD_TIME_LIMIT if it is stuck where no signal is handled."""
    def expired(signum, frame):
        raise _TooSlow(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, expired)
    signal.alarm(seconds)
    faulthandler.dump_traceback_later(HARD_TIME_LIMIT, exit=True, file=sys.__stderr__)
    try:
        yield
    finally:
        signal.alarm(0)
        faulthandler.cancel_dump_traceback_later()
        signal.signal(signal.SIGALRM, previous)


ARM = """name = "arm"
gravity = {gravity}
[parameters]
a1 = 1.0
a2 = 0.5
{parameters}
[[joints]]
type = "revolute"
dh = {{ a = {a}, alpha = 0, d = 0, theta = 0 }}
mass = {mass}
com = {com}
inertia = {inertia}
"""


def arm(mass="1.0", a='"a1"', com="[0, 0, 0]", inertia="{ ixx = 0.1, iyy = 0.1, izz = 0.1 }",
        parameters="", gravity="[0, 0, -9.81]") -> str:
    """A one-joint TOML spec with one field replaced."""
    return ARM.format(mass=mass, a=a, com=com, inertia=inertia, parameters=parameters, gravity=gravity)


def expression(text: str) -> str:
    """The arm with ``text`` as the mass expression (a TOML literal string)."""
    return arm(mass=f"'{text}'")


URDF = """<robot name="arm">
  <link name="base"/>
  <link name="upper"><inertial><origin xyz="{com}" rpy="{rpy}"/><mass value="{mass}"/>
    <inertia ixx="{ixx}" iyy="0.03" izz="0.03"/></inertial></link>
  <link name="tool"><inertial><origin xyz="{tool_xyz}"/><mass value="{tool_mass}"/>
    <inertia ixx="0.001" iyy="0.001" izz="0.001"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="{effort}" velocity="1"/></joint>
  <joint name="mount" type="fixed"><parent link="upper"/><child link="tool"/><origin xyz="0 0 0.4"/></joint>
</robot>
"""


def arm_urdf(mass="2.0", com="0 0 0.2", rpy="0 0 0", ixx="0.03", effort="10", tool_xyz="0.1 0 0",
             tool_mass="1.0") -> str:
    """A one-joint URDF (a fixed tool merged into the moving link) with one attribute replaced."""
    return URDF.format(mass=mass, com=com, rpy=rpy, ixx=ixx, effort=effort, tool_xyz=tool_xyz,
                       tool_mass=tool_mass)


def refused(tmp_path, capsys, text: str, field: str, problem: str, suffix: str = ".toml"):
    """Generate from ``text`` on the command line: exit 2, one stderr line naming the file,
    ``field`` and ``problem``, nothing on stdout, no output folder, within CASE_TIME_LIMIT."""
    path = tmp_path / f"bad{suffix}"
    path.write_text(text)
    out = tmp_path / "out"
    with time_limit():
        status = commands.main(["generate", str(path), "-o", str(out)])
    captured = capsys.readouterr()
    lines = captured.err.splitlines()
    assert status == 2, captured.err
    assert len(lines) == 1, captured.err
    assert f"{path}: {field}: " in lines[0], lines[0]
    assert problem in lines[0], lines[0]
    assert len(lines[0]) < 400, lines[0]  # the offending input is quoted short
    assert captured.out == ""
    assert not out.exists()


BIG_INTEGER = "1" + "0" * 400  # a TOML integer, 1e400: not a double


@pytest.mark.parametrize("text, field, problem", [
    (arm(mass="1e400"), "joints[0].mass", "must be a finite number, got inf"),
    (arm(mass=BIG_INTEGER), "joints[0].mass", "integer of about 401 digits"),
    (arm(mass="-" + BIG_INTEGER), "joints[0].mass", "integer of about 401 digits"),
    (arm(parameters=f"big = {BIG_INTEGER}"), "parameters.big", "integer of about 401 digits"),
    (arm(parameters="big = -1e400"), "parameters.big", "must be a finite number, got -inf"),
    (arm(parameters="big = nan"), "parameters.big", "must be a finite number, got nan"),
    (arm(mass="1" + "0" * 5000), "joints[0].mass", "integer literal of more than 4300 digits"),
], ids=["inf", "integer", "negative-integer", "integer-parameter", "inf-parameter", "nan-parameter",
        "integer-too-long-for-python"])
def test_numbers_beyond_double_range(text, field, problem, tmp_path, capsys):
    refused(tmp_path, capsys, text, field, problem)


@pytest.mark.parametrize("text, problem", [
    ("sqrt(2)**100000", f"exceeds {MAX_INTERMEDIATE:g} in magnitude"),
    ("exp(exp(exp(exp(10))))", "'exp(exp(10))' exceeds"),
    ("9**9**9**9", "'9**9**9' exceeds"),
    ("9**9**9", "'9**9**9' exceeds"),
    ("1e300*1e300", "exceeds"),
    ("a1**65", f"the exponent '65' of a power of parameters is beyond ±{MAX_EXPONENT}"),
    ("a1**(9**9)", "the exponent '9**9'"),
    ("(a1**64)**64", "to the power '4096'"),
    ("((10**300 + 1)/10**300)**64", "exact fraction of more than 4096 bits"),
    ("1e200*1e-10", f"must be at most {MAX_MAGNITUDE:g} in magnitude"),
    ("1/(a1 - 1)", "divides by zero at the nominal parameters"),
], ids=["sqrt-power", "exp-tower", "power-tower-4", "power-tower-3", "product", "parameter-power",
        "parameter-tower", "folded-power", "exact-fraction", "result-too-large", "division-by-zero"])
def test_expressions_that_explode(text, problem, tmp_path, capsys):
    refused(tmp_path, capsys, expression(text), "joints[0].mass", problem)


@pytest.mark.parametrize("text, field", [
    (arm(mass="1e-320"), "joints[0].mass"),
    (arm(mass="-5e-324"), "joints[0].mass"),
    (arm(parameters="tiny = 1e-320"), "parameters.tiny"),
    (arm(inertia="{ ixx = 0.1, iyy = 0.1, izz = 0.1, ixy = 4e-310 }"), "joints[0].inertia.ixy"),
    (arm(com="[0, 2.2e-308, 0]"), "joints[0].com[1]"),  # just below the smallest normal double
    (expression("1e-320"), "joints[0].mass"),
    (expression("1e-160*1e-160"), "joints[0].mass"),
    (expression("exp(-1000)"), "joints[0].mass"),
    (expression("(a2**64)**16"), "joints[0].mass"),  # 2**-1024 at the nominal a2 = 0.5
], ids=["mass", "negative", "parameter", "inertia", "com", "in-expression", "product", "exp", "power"])
def test_subnormal_numbers(text, field, tmp_path, capsys):
    refused(tmp_path, capsys, text, field, f"{MIN_MAGNITUDE:g} in magnitude")


@pytest.mark.parametrize("text, field", [
    (arm(parameters="x = " + "[" * 5000 + "]" * 5000), "parameters.x"),
    (arm(parameters="x = " + "{ a = " * 5000 + "1" + " }" * 5000), "parameters.x"),
    (arm(mass="[" * 5000 + "]" * 5000), "joints[0].mass"),
    (arm() + '[[joints]]\ntype = "revolute"\ncom = ' + "[" * 3000 + "]" * 3000 + "\n", "joints[1].com"),
], ids=["arrays", "inline-tables", "joint-field", "second-joint"])
def test_toml_nested_thousands_deep(text, field, tmp_path, capsys):
    refused(tmp_path, capsys, text, field, "nested")


@pytest.mark.parametrize("text, problem", [
    ("+".join(["a1"] * 5000), f"more than the {MAX_EXPRESSION_LENGTH} allowed"),
    ("a1 " * 400, f"more than the {MAX_EXPRESSION_LENGTH} allowed"),
    ("+".join(["a1"] * 300), "nested more than 100 operations deep"),
    ("-" * 900 + "a1", "nested more than 100 operations deep"),
    ("(" * 400 + "a1" + ")" * 400, "cannot parse expression"),  # Python's parser: 200 parentheses
], ids=["5000-terms", "long-text", "300-terms", "unary-chain", "parentheses"])
def test_expressions_too_long_or_deep(text, problem, tmp_path, capsys):
    refused(tmp_path, capsys, expression(text), "joints[0].mass", problem)


@pytest.mark.filterwarnings("error")  # numpy's RuntimeWarning on overflow must not happen
@pytest.mark.parametrize("text, field, suffix", [
    (arm(inertia="{ ixx = 1e308, iyy = 1e308, izz = 1e308 }"), "joints[0].inertia.ixx", ".toml"),
    (arm(mass="1e308"), "joints[0].mass", ".toml"),
    (arm(a="1.5e150"), "joints[0].dh.a", ".toml"),
    (arm(gravity="[0, 0, -1e200]"), "gravity[2]", ".toml"),
    (arm(parameters="far = 1e160"), "parameters.far", ".toml"),
    (arm_urdf(ixx="1e308"), "link[upper].inertial.inertia@ixx", ".urdf"),
    (arm_urdf(com="1e200 0 0"), "link[upper].inertial.origin@xyz", ".urdf"),
], ids=["inertia", "mass", "length", "gravity", "parameter", "urdf-inertia", "urdf-origin"])
def test_huge_magnitudes(text, field, suffix, tmp_path, capsys):
    refused(tmp_path, capsys, text, field, f"must be at most {MAX_MAGNITUDE:g} in magnitude", suffix)


@pytest.mark.filterwarnings("error")
def test_urdf_merging_that_overflows_is_refused(tmp_path, capsys):
    """Each number in range, but the parallel-axis term m d^2 of the merged tool is 1e450."""
    text = arm_urdf(mass="1e150", tool_mass="1e150", tool_xyz="1e150 0 0")
    refused(tmp_path, capsys, text, "link[upper].inertial", "overflow", ".urdf")


@pytest.mark.parametrize("text, field, problem", [
    (arm_urdf(mass="1e-320"), "link[upper].inertial.mass@value", f"at least {MIN_MAGNITUDE:g}"),
    (arm_urdf(mass="nan"), "link[upper].inertial.mass@value", "must be finite, got 'nan'"),
    (arm_urdf(mass="1e999"), "link[upper].inertial.mass@value", "must be finite, got '1e999'"),
    (arm_urdf(effort="-inf"), "joint[shoulder].limit@effort", "must be finite"),
    (arm_urdf(com="1 2"), "link[upper].inertial.origin@xyz", "needs 3 numbers, got 2: '1 2'"),
    (arm_urdf(rpy="a b c"), "link[upper].inertial.origin@rpy", "not a list of numbers: 'a b c'"),
    (arm_urdf(mass="1_000"), "link[upper].inertial.mass@value", "not a list of numbers"),
    (arm_urdf(mass="\u0661"), "link[upper].inertial.mass@value", "not a list of numbers"),  # Arabic-Indic 1
    (arm_urdf(mass="1 2"), "link[upper].inertial.mass@value", "must be one number, got 2"),
    (arm_urdf(rpy=" ".join(["1"] * 10000)), "link[upper].inertial.origin@rpy", "needs 3 numbers, got 10000"),
], ids=["subnormal", "nan", "inf", "inf-limit", "two-numbers", "letters", "underscore", "non-ascii-digit",
        "two-masses", "long-attribute"])
def test_bad_urdf_numbers(text, field, problem, tmp_path, capsys):
    refused(tmp_path, capsys, text, field, problem, ".urdf")


# -- legal numbers near the limits ---------------------------------------------------------


def test_legal_numbers_near_the_limits_load():
    robot = spec.parse(arm(mass="1e-6", a="1e3", com='["2**10", 0, "sqrt(a1**2 + a2**2)"]').encode(), "arm.toml")
    joint = robot.joints[0]
    assert float(joint.mass) == 1e-6
    assert joint.dh["a"] == 1000
    assert joint.com[0] == 1024
    a1, a2 = robot.symbols["a1"], robot.symbols["a2"]
    assert joint.com[2] == sp.sqrt(a1**2 + a2**2)


@pytest.mark.parametrize("text", [
    "2**10", "sqrt(a1**2 + a2**2)", "a1**64", "2**-64", "10**150", "(3/2)**100", "1e-150*1e-150",
    "exp(-690)", "exp(345)", "1.0000001**(10**9)", "sin(10**100)", "tan(pi/4)", "a1**a2",
    " + ".join(["a1"] * 100), "-" * 50 + "a1",
], ids=lambda text: text[:24])
def test_legal_expressions_near_the_limits(text):
    symbols = {"a1": sp.Symbol("a1", real=True), "a2": sp.Symbol("a2", real=True)}
    values = {symbols["a1"]: 1.0, symbols["a2"]: 0.5}
    with time_limit():
        got = parse_expression(text, symbols, "arm.toml", "joints[0].mass", values)
    value = complex(got.subs(values))
    assert value.imag == 0 and math.isfinite(value.real)
    assert magnitude_problem(value.real) is None


@pytest.mark.parametrize("value, problem", [
    (MAX_MAGNITUDE, None), (-MAX_MAGNITUDE, None), (MIN_MAGNITUDE, None), (-MIN_MAGNITUDE, None),
    (0.0, None), (-0.0, None), (0, None), (10**150, None),
    (math.nextafter(MAX_MAGNITUDE, math.inf), "at most"), (math.nextafter(MIN_MAGNITUDE, 0), "at least"),
    (10**151, "at most"), (2**1024, "integer of about 309 digits"), (math.nan, "finite"),
])
def test_magnitude_limits_are_inclusive(value, problem):
    got = magnitude_problem(value)
    assert got is None if problem is None else problem in got


def test_legal_urdf_numbers_near_the_limits_load():
    robot = urdf.parse(arm_urdf(mass="1e-6", com="1e3 0 -1e3", tool_mass="0", effort="1e16").encode(), "arm.urdf")
    joint = robot.joints[0]
    assert float(joint.mass) == 1e-6 + 0.0
    assert joint.effort == 1e16


def test_near_limit_arm_generates(tmp_path, capsys):
    path = tmp_path / "small.toml"
    path.write_text(arm(mass="1e-6", a="1e3", com='["2**10 * 1e-3", 0, "sqrt(a1**2 + a2**2)"]',
                        inertia="{ ixx = 1e-9, iyy = 1e-9, izz = 1e-9 }"))
    out = tmp_path / "out"
    assert commands.main(["generate", str(path), "-o", str(out)]) == 0, capsys.readouterr().err
    assert (out / "arm.h").exists() and (out / "arm_M.c").exists() and (out / "arm_ct_pd.c").exists()
