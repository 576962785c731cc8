"""Named specs the tests share: each a valid TOML spec, as the text the tests parse or write.

Bytes where the tests hand the text to ``spec.parse`` as it is, str where they edit it or
write it to a file. A test that needs a variant builds it with :func:`replaced` (or, of the
built-in planar2, :func:`planar2_with`): the fragment replaced must occur exactly once, so
an edit that stops matching fails instead of silently testing the original. Specs made to
be refused stay beside the test that refuses them (and the files of ``specs_invalid/``).
Imported like conftest's helpers: ``from specs import NAME``.
"""

from __future__ import annotations

from typing import AnyStr

from ctgen import spec


def replaced(text: AnyStr, old: AnyStr, new: AnyStr) -> AnyStr:
    """``text`` with the fragment ``old`` (typically one line) replaced by ``new``; ``old``
    must occur exactly once."""
    count = text.count(old)
    assert count == 1, f"{old!r} occurs {count} times in the spec, not once"
    return text.replace(old, new)


#: The built-in planar2 (Lewis et al., Example 2.2-2) as text, for variants of it.
PLANAR2_TEXT = spec.builtin_text("planar2").decode()


def planar2_with(old: str, new: str) -> str:
    """The built-in planar2's text with its one fragment ``old`` replaced by ``new``."""
    return replaced(PLANAR2_TEXT, old, new)


# -- planar arms -------------------------------------------------------------------------

#: planar2 placed by modified DH rows (Craig): frame i sits at joint i, so each point mass
#: is a link length out along its frame's x axis. The same arm as the built-in one (standard
#: DH): test_spec derives the same M, V, G from it; test_chain finds the same tip.
PLANAR2_MDH = b"""
name = "planar2_mdh"
gravity = [0, "-g", 0]
[parameters]
m1 = 1.0
m2 = 1.0
a1 = 1.0
a2 = 1.0
g = 9.8
[[joints]]
type = "revolute"
mdh = { a = 0, alpha = 0, d = 0, theta = 0 }
mass = "m1"
com = ["a1", 0, 0]
[[joints]]
type = "revolute"
mdh = { a = "a1", alpha = 0, d = 0, theta = 0 }
mass = "m2"
com = ["a2", 0, 0]
"""

#: planar2 placed URDF-style by origin and axis, the second axis unnormalised ([0, 0, 2]):
#: test_spec derives the same M, V, G as the built-in's; test_chain finds the same tip.
PLANAR2_ORIGIN = b"""
name = "planar2_urdf_style"
gravity = [0, "-g", 0]
[parameters]
m1 = 1.0
m2 = 1.0
a1 = 1.0
a2 = 1.0
g = 9.8
[[joints]]
type = "revolute"
origin = { xyz = [0, 0, 0], rpy = [0, 0, 0] }
axis = [0, 0, 1]
mass = "m1"
com = ["a1", 0, 0]
[[joints]]
type = "revolute"
origin = { xyz = ["a1", 0, 0] }
axis = [0, 0, 2]
mass = "m2"
com = ["a2", 0, 0]
"""

#: planar2 with a third link (a3, m3): its best posture depends on the link lengths, as
#: planar2's does not (test_posture: the controller's numbers give the posture).
PLANAR3 = replaced(PLANAR2_TEXT, "g = 9.8 ", "a3 = 1.0\nm3 = 1.0\ng = 9.8 ") + """
[[joints]]
name = "theta3"
type = "revolute"
dh = { a = "a3", alpha = 0, d = 0, theta = 0 }
mass = "m3"
com = [0, 0, 0]
"""

#: planar2 as explicit dynamics in Lagrangian form: T and V of the two point masses typed
#: from the tip positions. test_explicit derives the chain's M, N and G from it.
LAGRANGIAN_PLANAR2 = b'''
name = "lagrange2"
[parameters]
m1 = 1.0
m2 = 1.0
a1 = 1.0
a2 = 1.0
g = 9.8
[[joints]]
name = "theta1"
[[joints]]
name = "theta2"
[dynamics]
form = "lagrangian"
# point masses at the link tips, typed from the positions x = a1 c1 + a2 c12, y = a1 s1 + a2 s12
T = "m1/2*a1**2*dq1**2 + m2/2*(a1**2*dq1**2 + a2**2*(dq1 + dq2)**2 + 2*a1*a2*cos(q2)*dq1*(dq1 + dq2))"
V = "m1*g*a1*sin(q1) + m2*g*(a1*sin(q1) + a2*sin(q1 + q2))"
'''

#: Two joints as explicit dynamics in mass-matrix form, M = a I and N = (0, a dq1): the
#: valid spec that each of test_explicit's bad explicit specs breaks in one field.
EXPLICIT_MASS_MATRIX = '''
name = "mass_matrix2"
[parameters]
a = 1.0
[[joints]]
name = "j1"
[[joints]]
name = "j2"
[dynamics]
form = "mass_matrix"
convention = "M qdd + N = tau"
M = [["a", 0], [0, "a"]]
N = ["0", "a*dq1"]
'''

# -- spatial and prismatic arms ----------------------------------------------------------

#: A 3-D arm of three joints with everything a chain may have: origin offsets and rpy,
#: tilted axes, a prismatic joint, full inertia tensors, viscous and Coulomb friction,
#: armature and a parameter (L) in a com and an origin. test_derive checks Lagrange's
#: derivation on it against the numeric Newton-Euler and the identities of the derivation;
#: test_newton_euler the formulations against each other and against numpy's RNEA.
SPATIAL_ARM = b"""
name = "spatial3"
gravity = [0, 0, "-g"]
[parameters]
g = 9.81
L = 0.4
[[joints]]
type = "revolute"
origin = { xyz = [0, 0, 0.3], rpy = [0, 0, 0] }
axis = [0, 0, 1]
mass = 2.0
com = [0.02, 0.01, 0.1]
inertia = { ixx = 0.03, iyy = 0.025, izz = 0.01, ixy = 0.001 }
viscous = 0.3
armature = 0.05
[[joints]]
type = "revolute"
origin = { xyz = [0.05, 0, 0.1], rpy = [1.5707963267948966, 0, 0.3] }
axis = [0, 1, 1]
mass = 1.5
com = ["L/2", 0, 0.02]
inertia = [[0.004, 0, 0.0005], [0, 0.03, 0], [0.0005, 0, 0.03]]
coulomb = 0.2
[[joints]]
type = "prismatic"
origin = { xyz = ["L", 0, 0], rpy = [0, -0.4, 0] }
axis = [1, 0, 0.2]
mass = 0.8
com = [0.1, 0.02, 0]
inertia = { ixx = 0.001, iyy = 0.006, izz = 0.006 }
viscous = 1.2
"""

#: Two perpendicular prismatic joints (along z, then x) carrying 3 kg and 2 kg, friction on
#: the second: test_derive's closed form M = diag(5, 2), G = (5 g, 0),
#: F2 = 0.5 dq2 + 0.1 sign(dq2) is of these numbers.
PRISMATIC_XY = b"""
name = "xy"
gravity = [0, 0, -9.8]
[[joints]]
type = "prismatic"
origin = { xyz = [0, 0, 0] }
axis = [0, 0, 1]
mass = 3.0
[[joints]]
type = "prismatic"
origin = { xyz = [0.1, 0, 0] }
axis = [1, 0, 0]
mass = 2.0
viscous = 0.5
coulomb = 0.1
"""

#: A slider of 2 kg (izz 0.15) along the x axis of a massless arm turning about vertical z:
#: test_rnea's closed form tau = (I + m r^2) thdd + 2 m r rdot thdot, f = m rdd - m r thdot^2
#: is of these numbers.
ROTATING_SLIDER = b"""
name = "rp"
gravity = [0, 0, -9.8]
[[joints]]
type = "revolute"
origin = {}
axis = [0, 0, 1]
mass = 0
[[joints]]
type = "prismatic"
origin = {}
axis = [1, 0, 0]
mass = 2.0
inertia = { ixx = 0.1, iyy = 0.1, izz = 0.15 }
"""

# -- one joint ---------------------------------------------------------------------------

#: One revolute joint: a 0.5 m link of 1 kg, its com at the middle, a small inertia, no
#: parameters. test_hostile_names puts hostile descriptions, joint names and parameter names
#: into it (one_joint_toml); test_bench benchmarks it as an arm that is not the book's
#: planar2; test_expressions gives it a mass that is not arithmetic.
ONE_JOINT = """name = "one"
description = "one revolute joint"
gravity = [0, 0, -9.81]

[[joints]]
name = "j1"
type = "revolute"
dh = {a = 0.5, alpha = 0, d = 0, theta = 0}
mass = 1.0
com = [-0.25, 0, 0]
inertia = {ixx = 0.001, iyy = 0.02, izz = 0.02}
"""

#: One joint placed by one general row, a, alpha, d and theta all non-zero parameters;
#: ``{placement}`` is "dh" or "mdh" (a str.format template). test_chain checks the row
#: against the textbooks' matrices and, made prismatic, that the joint moves along z.
JOINT_ROW = """name = "row"
gravity = [0, 0, -9.81]
[parameters]
a = 0.3
alpha = 0.5
d = 0.2
theta = 0.1
[[joints]]
type = "revolute"
{placement} = {{ a = "a", alpha = "alpha", d = "d", theta = "theta" }}
mass = 1
"""

#: One revolute joint placed by an origin's xyz (0.1, 0.2, 0.3) and rpy (0.3, -0.7, 1.9):
#: test_chain checks the placement at q = 0 against those numbers (URDF's convention).
PLACED_JOINT = b"""name = "origin1"
gravity = [0, 0, -9.81]
[[joints]]
type = "revolute"
origin = { xyz = [0.1, 0.2, 0.3], rpy = [0.3, -0.7, 1.9] }
axis = [0, 0, 1]
mass = 1
"""

#: One prismatic joint along the unnormalised axis (1, 2, 2) (of length 3), 1 kg, no
#: inertia given: test_chain checks that q metres move it (q/3, 2q/3, 2q/3); test_spec,
#: with mass 0, that the inertia defaults to zero and a massless body loads.
SLIDER = b"""name = "slider"
gravity = [0, 0, -9.81]
[[joints]]
type = "prismatic"
origin = {}
axis = [1, 2, 2]
mass = 1
"""

#: One revolute joint whose DH row and mass are expressions of constants and parameters:
#: test_spec checks what they parse to (a = 1, alpha = pi/2, mass = m + payload).
EXPRESSION_ARM = b"""
name = "expr"
gravity = [0, 0, "-g"]
[parameters]
g = 9.81
m = 2.0
payload = 0.5
[[joints]]
type = "revolute"
dh = { a = "0.5*sqrt(4)", alpha = "pi/2", d = 0, theta = "-pi/4" }
mass = "m + payload"
"""


#: planar2 as ``ctgen identify -o`` writes it: every number inline, to 17 digits.
#: test_derive derives it with a 50 kg payload (7.5 minutes of trigsimp over decimals,
#: before the bound of ctgen.dynamics.lagrange.simplified).
IDENTIFIED_PLANAR2 = """name = "identified"
gravity = [0.0, -9.8, 0.0]
[[joints]]
name = "theta1"
type = "revolute"
dh = { a = 1.0, alpha = 0.0, d = 0.0, theta = 0.0 }
mass = 1.0073848344151894
com = [-0.01128352943535571, -0.0001121823568581827, -1.7613617377005117e-18]
inertia = { ixx = 0.00832298893624809, iyy = 0.0113913368271793, izz = 0.008213614908956224, ixy = -7.819160972152233e-05, ixz = -3.845138708455568e-18, iyz = 2.4326476543212316e-17 }
viscous = 0.19876031871005562
coulomb = 0.0005305834875148081
armature = 0.0037286989337773054
[[joints]]
name = "theta2"
type = "revolute"
dh = { a = 1.0, alpha = 0.0, d = 0.0, theta = 0.0 }
mass = 1.5039016757898607
com = [-0.002608444329635695, 0.00013655584320468756, 0.0]
inertia = { ixx = 0.003815129570261628, iyy = 7.410358329251743e-05, izz = 0.0038525379557121653, ixy = 8.66381883935191e-06, ixz = 0.0, iyz = 0.0 }
viscous = 0.19966722774271986
coulomb = 0.0008169312135302659
armature = 2.3793356615489382e-06
"""
