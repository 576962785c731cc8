"""``ctgen export SPEC --mjcf F --casadi DIR``: the arm as MJCF and its functions as serialized
CasADi Functions, written atomically, or one line and exit 2."""

from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
from conftest import DOUBLE_PENDULUM, REPO, assert_input_error, robot_data

import ctgen
from ctgen import commands
from ctgen.build import host
from ctgen.codegen.pipeline import GenerationOptions


@pytest.fixture(scope="module")
def mujoco():
    return pytest.importorskip("mujoco")


def test_a_built_in_chain_exports_and_loads(tmp_path, capsys, mujoco):
    out = tmp_path / "puma560.xml"
    assert commands.main(["export", "puma560", "--mjcf", str(out), "--step", "0.002"]) == 0
    assert capsys.readouterr().out.strip() == f"wrote {out}"
    model = mujoco.MjModel.from_xml_path(str(out))
    assert [model.joint(i).name for i in range(model.njnt)] == [f"q{i}" for i in range(1, 7)]
    assert model.opt.timestep == 0.002 and model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert list(model.opt.gravity) == [0.0, 0.0, -9.81]


def test_a_urdf_exports_as_mujocos_own_mjcf(tmp_path, mujoco):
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


# -- --casadi DIR ----------------------------------------------------------------------------

#: The generated C (-O2, no fast-math) and CasADi's virtual machine evaluate the same graph,
#: not always in the same order: a few ulps of O(100) numbers.
ROUNDING = 1e-11
#: What the C is compared on: the dynamics, the step and its Jacobian, the kinematics, a law.
C_QUANTITIES = ("M", "N", "fd", "id", "step", "step_jacobian", "fk", "J", "ct_pd", "ct_pid")


def sample_inputs(function: ca.Function, rng) -> list:
    """One random input per port (uniform in [-1, 1]: angles, rates, gains, a step)."""
    return [rng.uniform(-1, 1, function.size_in(i)) for i in range(function.n_in())]


def evaluated(function, inputs) -> list:
    return [np.array(out) for out in function.call([ca.DM(x) for x in inputs])]


@pytest.fixture(scope="module")
def planar2_export(tmp_path_factory):
    folder = tmp_path_factory.mktemp("export") / "planar2-casadi"
    assert commands.main(["export", "planar2", "--casadi", str(folder)]) == 0
    return folder


def test_casadi_writes_every_generated_function_and_an_index(planar2_export, capsys):
    index = json.loads((planar2_export / "index.json").read_text())
    quantities = host.generated_quantities(REPO / "generated" / "planar2", "planar2")  # the header's list
    assert [f["quantity"] for f in index["functions"]] == list(quantities)
    assert index["robot"] == "planar2" and index["parameters"] == [] and index["options"] == []
    assert sorted(p.name for p in planar2_export.iterdir()) == sorted(
        ["index.json", *(f"planar2_{q}.casadi" for q in quantities)])
    step = next(f for f in index["functions"] if f["quantity"] == "step")
    assert step["file"] == "planar2_step.casadi" and step["name"] == "planar2_step"
    assert [(p["name"], p["rows"], p["cols"]) for p in step["inputs"]] == [("q", 2, 1), ("dq", 2, 1), ("tau", 2, 1),
                                                                            ("h", 1, 1)]
    assert [(p["name"], p["rows"], p["cols"]) for p in step["outputs"]] == [("q_next", 2, 1), ("dq_next", 2, 1)]
    assert "(s)" in step["inputs"][3]["doc"]


def test_saved_functions_load_as_the_apis_sx_functions(planar2_export):
    rng = np.random.default_rng(1)
    index = json.loads((planar2_export / "index.json").read_text())
    functions = ctgen.load("planar2").casadi()
    for entry in index["functions"]:
        loaded = ca.Function.load(str(planar2_export / entry["file"]))
        assert loaded.is_a("SXFunction"), entry["quantity"]
        assert loaded.name() == entry["name"]
        assert loaded.name_in() == [p["name"] for p in entry["inputs"]]
        assert loaded.name_out() == [p["name"] for p in entry["outputs"]]
        assert [loaded.size_out(i) for i in range(loaded.n_out())] == [(p["rows"], p["cols"]) for p in entry["outputs"]]
        inputs = sample_inputs(loaded, rng)
        for got, want in zip(evaluated(loaded, inputs), evaluated(functions[entry["quantity"]], inputs)):
            np.testing.assert_array_equal(got, want, err_msg=entry["quantity"])


def test_saved_functions_evaluate_as_the_generated_c(planar2_export, planar2_dir):
    rng = np.random.default_rng(2)
    lib = host.load_library(planar2_dir, "planar2", C_QUANTITIES)
    for quantity in C_QUANTITIES:
        loaded = ca.Function.load(str(planar2_export / f"planar2_{quantity}.casadi"))
        inputs = sample_inputs(loaded, rng)
        for got, want in zip(evaluated(loaded, inputs), lib[quantity](*inputs)):
            np.testing.assert_allclose(got.reshape(np.shape(want)), want, rtol=ROUNDING, atol=ROUNDING,
                                       err_msg=quantity)


def test_symbolic_params_take_p_last_and_the_index_lists_it(tmp_path):
    folder = tmp_path / "casadi"
    assert commands.main(["export", "planar2", "--symbolic-params", "--casadi", str(folder)]) == 0
    index = json.loads((folder / "index.json").read_text())
    assert index["options"] == ["--symbolic-params"]
    assert [(p["name"], p["nominal"]) for p in index["parameters"]] == [("m1", 1.0), ("m2", 1.0), ("a1", 1.0),
                                                                        ("a2", 1.0), ("g", 9.8)]
    fd = ca.Function.load(str(folder / "planar2_fd.casadi"))
    assert fd.name_in() == ["q", "dq", "tau", "p"] and fd.size_in(3) == (5, 1)
    fixed = ctgen.load("planar2").casadi()["fd"]
    q, dq, tau = [0.3, -0.8], [0.5, 1.0], [2.0, -1.0]
    nominal = [p["nominal"] for p in index["parameters"]]
    np.testing.assert_allclose(np.array(fd(q, dq, tau, nominal)), np.array(fixed(q, dq, tau)), rtol=0, atol=ROUNDING)
    same = ctgen.load("planar2").casadi(GenerationOptions(symbolic_parameters=True))["step_jacobian"]
    assert same.is_a("SXFunction") and same.name_in()[-1] == "p"


def test_mjcf_and_casadi_in_one_export(tmp_path, capsys):
    out, folder = tmp_path / "planar2.xml", tmp_path / "casadi"
    assert commands.main(["export", "planar2", "--mjcf", str(out), "--casadi", str(folder)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:2] == [f"wrote {out}", f"wrote {folder / 'index.json'}"]
    assert lines[2].startswith(f"wrote {folder / 'planar2'}_<quantity>.casadi, one per function: M N G C fd")
    assert "<mujoco" in out.read_text() and (folder / "planar2_fd.casadi").is_file()


@pytest.mark.parametrize("argv, message", [
    (["export", "planar2", "--symbolic-params", "--mjcf", "{folder}/arm.xml"], "they need --casadi DIR"),
    (["export", "planar2", "--frame", "theta2"], "they need --casadi DIR"),
    (["export", "planar2", "--casadi", "{file}"], "exists and is not a folder"),
    (["export", "planar2", "--casadi", "{file}/casadi"], "is a file, not a folder"),
    (["export", "planar2", "--casadi", "{folder}/out", "--frame", "nowhere"], "nowhere"),
    (["export", "planar2", "--casadi", "{folder}/out", "--formulation", "euler"], "invalid choice"),
    (["export", "planar2", "--casadi", "{folder}/clash"], "'planar2_M.casadi' is a folder"),
])
def test_bad_casadi_exports_are_one_line_and_write_nothing(argv, message, tmp_path, capsys):
    (tmp_path / "file").write_text("keep")
    (tmp_path / "clash" / "planar2_M.casadi").mkdir(parents=True)
    argv = [a.format(folder=tmp_path, file=tmp_path / "file") for a in argv]
    assert_input_error(argv, capsys, message, tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clash", "file"]
    assert [p.name for p in (tmp_path / "clash").iterdir()] == ["planar2_M.casadi"]


@pytest.mark.parametrize("failure, message", [
    (OSError(28, "No space left on device"), "No space left on device"),
    (RuntimeError(".../casadi/core/serializer.cpp:50: Error\nCould not open file"), "CasADi could not save it"),
])
def test_an_existing_folder_survives_a_failed_casadi_export(failure, message, tmp_path, capsys, monkeypatch):
    folder = tmp_path / "casadi"
    folder.mkdir()
    (folder / "index.json").write_text("old index")
    (folder / "notes.txt").write_text("mine")
    saved = []

    def save_then_fail(self, path, *args):
        if len(saved) == 5:
            raise failure
        saved.append(path)
        return original(self, path, *args)

    original = ca.Function.save
    monkeypatch.setattr(ca.Function, "save", save_then_fail)
    assert commands.main(["export", "planar2", "--casadi", str(folder)]) == 2
    err = capsys.readouterr().err
    assert message in err and len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in folder.iterdir()) == ["index.json", "notes.txt"]  # no temporaries either
    assert (folder / "index.json").read_text() == "old index"
