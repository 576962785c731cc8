"""ctgen quickstart: the Python API on the built-in two-link arm ``planar2``.

Run it from anywhere with ctgen installed::

    python docs/examples/quickstart.py

It takes a few seconds: the first run generates and compiles the C (kept in the build
cache, ``$CTGEN_CACHE`` or ``~/.cache/ctgen``), later runs reuse it. Every line it prints
is deterministic. The cells (``# %%``) open as a notebook in VS Code or Jupytext.
"""

# %%
# Everything goes through one import. ``ctgen.load`` takes a built-in robot name, a
# ``.toml`` spec or a ``.urdf`` file and returns a validated ``Robot``.
import tempfile
from pathlib import Path

import numpy as np

import ctgen

robot = ctgen.load("planar2")
print(f"robot {robot.name}: {robot.nq} joints ({', '.join(robot.joint_names)})")
print("parameters: " + ", ".join(f"{name} = {value:g}" for name, value in robot.parameters.items()))

# %%
# ``compile()`` generates the C, compiles it into a shared library and binds every
# generated function by its quantity. Inputs are array-likes of the port sizes; matrices
# come back as 2-D numpy arrays. The convention is M(q) qdd + N(q, dq) = tau.
lib = robot.compile()

q = np.array([0.3, -0.8])      # rad
dq = np.array([0.5, 1.0])      # rad/s
tau = np.array([2.0, -1.0])    # N m


def show(values) -> str:
    """Six decimals, one line: enough to compare with a hand calculation."""
    return np.array2string(np.asarray(values), precision=6, suppress_small=True, separator=", ").replace("\n", "")


# With unit masses and lengths the book's M is [[3 + 2 c2, 1 + c2], [1 + c2, 1]]:
# for q2 = -0.8, c2 = 0.696707, so M11 = 4.393413 and M12 = 1.696707.
print("M(q) =", show(lib.M(q)))                  # kg m^2
print("N(q, dq) =", show(lib.N(q, dq)))          # N m: Coriolis/centrifugal + gravity
print("fd(q, dq, tau) =", show(lib.fd(q, dq, tau)))  # rad/s^2

# %%
# Forward and inverse dynamics are inverses of each other: fd(q, dq, id(q, dq, a)) = a.
# Two exact formulations in double precision agree to rounding, ~1e-15 here, so 1e-12
# is the bound (the same one ``ctgen validate`` uses).
ROUNDING = 1e-12
a = np.array([1.0, -2.0])      # rad/s^2
recovered = lib.fd(q, dq, lib.id(q, dq, a))
print(f"fd(q, dq, id(q, dq, a)) = a within {ROUNDING:g}: {bool(np.abs(recovered - a).max() <= ROUNDING)}")

# %%
# Simulate Lewis et al. Example 3.4-1 in the C runtime: PD computed torque with
# kp = 100, kv = 20 tracking a sine reference. The defaults are the book's; here only
# the duration changes. Tracking errors are columns e1, e2 of the logged run.
run = robot.simulate(ctgen.SimulationOptions(timing=ctgen.Timing(duration=2.0)))
after_transient = run.t >= 1.0
worst = np.abs(run.block("e")[after_transient]).max(axis=0)
print(f"simulated {run.t[-1]:g} s in {len(run.t)} rows; worst |e| after 1 s: "
      + ", ".join(f"e{i + 1} {value:.3e} rad" for i, value in enumerate(worst)))

# %%
# Validate every generated function against independent references (recursive
# Newton-Euler in numpy, identities, finite differences) at 50 seeded random states.
report = robot.validate(samples=50)
print(report.table())

# %%
# Generate the C into a folder of your own: ``<robot>.h``, one ``<robot>_<quantity>.c``
# per function and a ``CMakeLists.txt``, ready to compile into another target. ``generate()`` returns the
# code as data; nothing is written until ``write()``.
code = robot.generate()
print(f"formulation chosen: {code.formulation}; ct_pd is {code.instructions['ct_pd']} SX instructions")
with tempfile.TemporaryDirectory() as tmp:
    written = code.write(Path(tmp) / robot.name)
    sources = [path for path in written if path.suffix == ".c"]
    for path in written:
        if path.suffix != ".c":
            print(f"wrote {path.name} ({len(path.read_text().splitlines())} lines)")
    lines = sum(len(path.read_text().splitlines()) for path in sources)
    print(f"wrote {len(sources)} sources {robot.name}_<quantity>.c, one per function ({lines} lines)")
