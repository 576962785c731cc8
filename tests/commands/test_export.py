"""``ctgen export SPEC --mjcf F``: the arm as MJCF, written atomically, or one line and exit 2."""

from __future__ import annotations

import pytest
from conftest import DOUBLE_PENDULUM, assert_input_error, robot_data

from ctgen import commands

mujoco = pytest.importorskip("mujoco")


def test_a_built_in_chain_exports_and_loads(tmp_path, capsys):
    out = tmp_path / "puma560.xml"
    assert commands.main(["export", "puma560", "--mjcf", str(out), "--step", "0.002"]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    model = mujoco.MjModel.from_xml_path(str(out))
    assert [model.joint(i).name for i in range(model.njnt)] == [f"q{i}" for i in range(1, 7)]
    assert model.opt.timestep == 0.002 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert list(model.opt.gravity) == [0.0, 0.0, -9.81]


def test_a_urdf_exports_as_mujocos_own_mjcf(tmp_path):
    out = tmp_path / "pendulum.xml"
    assert commands.main(["export", robot_data(DOUBLE_PENDULUM), "--mjcf", str(out)]) == 0
    model = mujoco.MjModel.from_xml_path(str(out))
    assert model.nv == 2 and not (tmp_path / "MUJOCO_LOG.TXT").exists()


@pytest.mark.parametrize("argv, message", [
    (["export", "egeland3", "--mjcf", "{out}"], "explicit-dynamics spec has no bodies"),
    (["export", "planar2", "--mjcf", "{folder}/planar2.txt"], "must end in .xml or .mjcf"),
    (["export", "planar2"], "give --mjcf F"),
    (["export", "planar2", "--mjcf", "{folder}/missing/planar2.xml"], "does not exist"),
])
def test_bad_exports_are_one_line_and_write_nothing(argv, message, tmp_path, capsys):
    out = tmp_path / "out.xml"
    argv = [a.format(out=out, folder=tmp_path) for a in argv]
    assert_input_error(argv, capsys, message, out)
    assert list(tmp_path.iterdir()) == []


def test_an_existing_file_survives_a_failed_export(tmp_path, capsys):
    out = tmp_path / "arm.xml"
    out.write_text("keep")
    assert commands.main(["export", "egeland3", "--mjcf", str(out)]) == 2
    assert out.read_text() == "keep"
