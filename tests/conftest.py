"""Shared fixtures: a private build cache, the planar2 spec, its generated C and library."""

from __future__ import annotations

import functools
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
INVALID_SPECS = Path(__file__).parent / "specs_invalid"


@pytest.fixture(scope="session", autouse=True)
def private_cache(tmp_path_factory):
    """Every build of the session goes to one fresh cache, never the user's, shared by the
    session's xdist workers (their base folders have one parent), so that an arm is
    generated and compiled once, not once per worker: the cache is content-addressed and
    every entry appears whole (ctgen.common.files.publish_once, atomic renames)."""
    if os.environ.get("PYTEST_XDIST_WORKER"):
        cache = tmp_path_factory.getbasetemp().parent / "ctgen-cache"
        cache.mkdir(exist_ok=True)
    else:
        cache = tmp_path_factory.mktemp("ctgen-cache")
    previous = os.environ.get("CTGEN_CACHE")
    os.environ["CTGEN_CACHE"] = str(cache)
    yield cache
    if previous is None:
        os.environ.pop("CTGEN_CACHE", None)
    else:
        os.environ["CTGEN_CACHE"] = previous


@pytest.fixture(scope="session")
def planar2_spec():
    from ctgen import spec

    return spec.load("planar2")


@pytest.fixture(scope="session")
def planar2_dir(planar2_spec, tmp_path_factory):
    """planar2 generated afresh by the pipeline in this session (not the committed copy)."""
    from ctgen.codegen import pipeline

    folder = tmp_path_factory.mktemp("gen") / "planar2"
    pipeline.generate(planar2_spec).write(folder)
    return folder


@pytest.fixture(scope="session")
def planar2_lib(planar2_dir):
    from ctgen.build import host
    from ctgen.verify import validate

    return host.load_library(planar2_dir, "planar2", validate.QUANTITIES)


def assert_input_error(argv, capsys, message: str, output: Path) -> None:
    """``ctgen argv`` is rejected as bad input: exit status 2 (returned, or raised by
    argparse), one line on stderr containing ``message``, and ``output`` not written."""
    from ctgen import commands

    try:
        status = commands.main(argv)
    except SystemExit as exc:
        status = exc.code
    assert status == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and message in err, err
    assert not output.exists()


def have(tool: str) -> bool:
    return shutil.which(tool) is not None


def ctgen_env() -> dict:
    """Environment for ``python -m ctgen`` subprocesses: this process's, with its private
    build cache (the tests run against the installed package, as a user would)."""
    return dict(os.environ)


def robot_data(relative: str) -> str:
    """Path of a URDF shipped by the example-robot-data wheel (a test dependency)."""
    import importlib.metadata

    root = importlib.metadata.distribution("example-robot-data").locate_file(
        "cmeel.prefix/share/example-robot-data/robots")
    return str(Path(str(root)) / relative)


PANDA = "panda_description/urdf/panda.urdf"
#: Two revolute joints, the smallest arm of example-robot-data.
DOUBLE_PENDULUM = "double_pendulum_description/urdf/double_pendulum_simple.urdf"
UR5 = "ur_description/urdf/ur5_robot.urdf"
#: The URDF arms tests name by a short name: (file under robot_data, tip link or None).
URDF_ARMS = {"panda": (PANDA, "panda_hand"), "ur5": (UR5, None), "double_pendulum": (DOUBLE_PENDULUM, None)}


def arm_spec(name: str, friction: bool = True):
    """The spec of a built-in robot or of a URDF arm of URDF_ARMS, by name."""
    from ctgen import spec

    if name in URDF_ARMS:
        path, tip = URDF_ARMS[name]
        return spec.load(robot_data(path), selection=spec.ChainSelection(tip=tip, friction=friction))
    return spec.load(name)


def planar2_closed_form_jacobian(q, a1: float, a2: float):
    """The tip's geometric J (6, 2) of the planar elbow arm (Lewis et al., Example 2.2-2),
    by hand: rows x, y the derivative of (a1 c1 + a2 c12, a1 s1 + a2 s12), row wz = dq1 + dq2."""
    s1, c1, s12, c12 = np.sin(q[0]), np.cos(q[0]), np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
    return np.array([[-a1 * s1 - a2 * s12, -a2 * s12], [a1 * c1 + a2 * c12, a2 * c12], [0.0, 0.0], [0.0, 0.0],
                     [0.0, 0.0], [1.0, 1.0]])


@functools.lru_cache(maxsize=None)
def own_model_loop(robot: str, symbolic: bool = False):
    """The linearised loop of ``robot``'s controller on its own model, as one CasADi
    Function of (q, dq, ddqr, kp, kv, mc, nc[, p]) -> (A1, A2, F), and the spec."""
    import casadi as ca

    from ctgen import spec
    from ctgen.codegen import linearise, pipeline

    s = spec.load(robot)
    model = pipeline.symbolic_model(s, pipeline.GenerationOptions(symbolic_parameters=symbolic))
    loop = linearise.scaled_own_model(model)
    inputs = [sx for _, sx in loop.inputs] + ([model.p] if model.p is not None else [])
    return ca.Function("loop", inputs, [loop.A1, loop.A2, loop.F]), s
