"""The ``ctgen`` command line, run as a user would, in a fresh working directory."""

from __future__ import annotations

import os
import subprocess
import sys

from conftest import ctgen_env

from ctgen import commands


def _ctgen(args, cwd):
    return subprocess.run([sys.executable, "-m", "ctgen", *args], cwd=cwd, capture_output=True, text=True,
                          env=ctgen_env())


def test_demo_writes_csv_png_and_summary(tmp_path):
    done = _ctgen(["demo"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Example 3.4-1" in done.stdout
    assert "worst |e| for t >= 1 s: e1 1.57" in done.stdout  # (h/2) 0.1 pi = 1.5708e-4 rad
    assert "torque range: tau1 [" in done.stdout
    csv = (tmp_path / "ctgen-demo.csv").read_text().splitlines()
    assert csv[0] == "t,q1,q2,dq1,dq2,qr1,qr2,e1,e2,tau1,tau2"
    assert len(csv) == 5002 and csv[-1].startswith("5,")
    assert (tmp_path / "ctgen-demo.png").read_bytes()[:4] == b"\x89PNG"


def test_demo_output_names(tmp_path):
    done = _ctgen(["demo", "--csv", "a.csv", "--plot", "b.png"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "a.csv").exists() and (tmp_path / "b.png").exists()


def test_validate_exits_0_and_prints_a_table(tmp_path):
    done = _ctgen(["validate", "planar2", "--samples", "50"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "all checks passed" in done.stdout
    for quantity in ("M", "N", "G", "fd", "id", "dN_dq", "dN_ddq", "ct_pd"):
        assert any(line.startswith(f"{quantity} ") for line in done.stdout.splitlines())


def test_generate_defaults_to_generated_robot(tmp_path, capsys):
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        assert commands.main(["generate", "planar2", "--name", "arm2"]) == 0
    finally:
        os.chdir(cwd)
    names = sorted(p.name for p in (tmp_path / "generated" / "arm2").iterdir())
    assert names[:2] == ["CMakeLists.txt", "arm2.h"] and "arm2_M.c" in names and "arm2_ct_pd.c" in names


def test_derive_prints_readable_and_latex(capsys):
    assert commands.main(["derive", "planar2"]) == 0
    text = capsys.readouterr().out
    assert "M =" in text and "cos(q2)" in text and "G =" in text
    assert commands.main(["derive", "planar2", "--latex"]) == 0
    assert "\\cos{\\left(q_{2} \\right)}" in capsys.readouterr().out


def test_unknown_verb_is_exit_2(tmp_path):
    done = _ctgen(["frobnicate"], tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr


def test_lock_takes_a_joint_whose_name_holds_a_comma_or_an_equals_sign():
    """A URDF may name a joint 'elbow,2' or 'a=b': alone in its --lock, the value after the
    last '='; the usual JOINT=VALUE[,...] list is read as before, and the banner's form of
    a selection reads back as the same selection."""
    from ctgen.commands import options
    from ctgen.spec import ChainSelection

    def locks(*values):
        argv = ["generate", "x.urdf"] + [part for v in values for part in ("--lock", v)]
        return options.selection(commands.parser("generate").parse_args(argv)).locks

    assert locks("a=1,b=2") == {"a": 1.0, "b": 2.0}
    assert locks("elbow,2=0.3", "wrist=b=-0.5", "c=1") == {"elbow,2": 0.3, "wrist=b": -0.5, "c": 1.0}
    selection = ChainSelection(locks={"elbow,2": 0.3, "a=b": 1.5})
    import shlex

    argv = [part for option in selection.options() for part in shlex.split(option)]
    assert locks(*argv[1::2]) == selection.locks


def test_a_lock_without_a_number_is_one_line(capsys):
    import pytest

    with pytest.raises(SystemExit) as exit_:
        commands.main(["generate", "x.urdf", "--lock", "elbow,2"])
    assert exit_.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "or one JOINT=NUMBER whose name holds ',' or '='" in err[0]


def test_demo_plot_names_the_law_and_the_joints(tmp_path, monkeypatch):
    """The demo's figure is titled and labelled as simulate's: the law with its gains and
    the joints by name (theta1, theta2), not numbered."""
    from ctgen.simulate import plot

    seen = []
    monkeypatch.setattr(plot, "errors_and_torques", lambda result, labels, path: seen.append(labels)
                        or path.write_bytes(b"\x89PNG"))
    assert commands.main(["demo", "--csv", str(tmp_path / "a.csv"), "--plot", str(tmp_path / "b.png")]) == 0
    (labels,) = seen
    assert isinstance(labels, plot.RunLabels) and labels.law == "ct_pd, kp = [100.0], kv = [20.0]"
    assert [j.name for j in labels.joints] == ["theta1", "theta2"]
