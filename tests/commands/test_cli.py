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
