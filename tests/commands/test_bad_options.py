"""Bad command-line values and unwritable outputs: one line on stderr, exit status 2,
nothing written, an existing output unchanged; outputs of one command appear together."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from conftest import ctgen_env

from ctgen import commands


def _rejected(argv, capsys, message: str) -> str:
    try:
        status = commands.main(argv)
    except SystemExit as exc:  # argparse's own errors
        status = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1, err
    assert message in err[0], err[0]
    return err[0]


@pytest.mark.parametrize("options, message", [
    (["--kv", "0"], "--kv: every value must be > 0"),
    (["--wn", "0"], "--kp: every value must be > 0"),
    (["--kp", "-1"], "--kp: every value must be > 0"),
    (["--zeta", "0", "--wn", "10"], "--kv: every value must be > 0"),
    (["--controller", "ct_pid", "--ki", "3000"], "0 < ki < kp kv"),  # kp kv = 2000
    (["--controller", "pid_joint", "--ki", "0"], "--ki: every value must be > 0"),
    (["--step", "10"], "--step: 10 s is longer than --duration 5 s"),
    (["--duration", "1e6"], "--log-every"),  # 1e9 rows of CSV
    (["--amplitude", "1e308"], "--amplitude: every value must be finite"),
    (["--kp", "1,2,3"], "--kp: expected 1 or 2 values"),
    (["--ctrl-param", "m2=1e-320"], "subnormal"),
    (["--ctrl-param", "nonesuch=1"], "no parameter 'nonesuch'"),
])
def test_simulate_refuses_values_no_loop_can_run_with(options, message, tmp_path, capsys):
    csv = tmp_path / "run.csv"
    _rejected(["simulate", "planar2", "--csv", str(csv), *options], capsys, message)
    assert not csv.exists()


def test_a_large_run_may_be_forced_or_thinned(tmp_path, capsys):
    # 2e6 rows would be ~530 MB: refused; logging every 1000th step brings it to 0.5 MB
    _rejected(["simulate", "planar2", "--duration", "2000"], capsys, "--large-output")
    assert commands.main(["simulate", "planar2", "--duration", "2000", "--log-every", "1000",
                          "--csv", str(tmp_path / "thin.csv")]) == 0
    assert len((tmp_path / "thin.csv").read_text().splitlines()) == 2002  # header + rows at 0, 1, ..., 2000 s


@pytest.mark.parametrize("argv, message", [
    (["validate", "planar2", "--samples", "0"], "must be at least 1"),
    (["derivatives", "planar2", "--samples", "0"], "must be at least 1"),
    (["bench", "planar2", "--calls", "0"], "must be at least 1"),
    (["robustness", "egeland3", "--velocity-grid", "100000"], "linearisations"),
    (["robustness", "egeland3", "--angle-step", "1e-6"], "linearisations"),
    (["robustness", "egeland3", "--point", "1e308"], "--point: every angle must be at most"),
    (["robustness", "egeland3", "--kp", "1e308"], "--kp and --kv must be at most"),
    (["robustness", "egeland3", "--velocity-bound", "1e308"], "--velocity-bound must be at most"),
])
def test_other_verbs_refuse_values_that_check_nothing_or_never_finish(argv, message, capsys):
    start = time.perf_counter()
    _rejected(argv, capsys, message)
    assert time.perf_counter() - start < 20  # refused before any work (generation included)


def test_output_paths_are_checked_before_any_work(tmp_path, capsys):
    a_file = tmp_path / "file"
    a_file.write_text("mine")
    cases = [
        (["simulate", "planar2", "--csv", str(tmp_path / "missing" / "x.csv")], "does not exist"),
        (["simulate", "planar2", "--csv", str(tmp_path)], "is a folder"),
        (["simulate", "planar2", "--plot", str(tmp_path / "x.jpg")], "must end in .png"),
        (["simulate", "planar2", "--csv", str(tmp_path / "x.png"), "--plot", str(tmp_path / "x.png")], "same file"),
        (["demo", "--csv", str(a_file / "x.csv")], "does not exist"),
        (["generate", "planar2", "-o", str(a_file)], "exists and is not a folder"),
        (["build", "planar2", "--target", "host", "-o", str(a_file / "sub")], "is a file, not a folder"),
        (["robustness", "egeland3", "--json", str(tmp_path / "no" / "r.json")], "does not exist"),
        (["robustness", "egeland3", "--plot", str(a_file)], "exists and is not a folder"),
        (["derivatives", "planar2", "--json", str(tmp_path)], "is a folder"),
    ]
    for argv, message in cases:
        start = time.perf_counter()
        _rejected(argv, capsys, message)
        assert time.perf_counter() - start < 5, argv  # no generation, no compilation first
    assert a_file.read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_csv_and_plot_appear_together_or_not_at_all(tmp_path, capsys, monkeypatch):
    from ctgen.simulate import plot

    csv, png = tmp_path / "run.csv", tmp_path / "run.png"
    csv.write_text("the previous run\n")

    def broken(result, robot, path):
        raise OSError(28, "No space left on device", str(path))

    monkeypatch.setattr(plot, "errors_and_torques", broken)
    status = commands.main(["simulate", "planar2", "--duration", "0.1", "--csv", str(csv), "--plot", str(png)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "No space left on device" in err[0]
    assert csv.read_text() == "the previous run\n" and not png.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.csv"]  # no temporary left


def test_robustness_json_and_figures_appear_together(tmp_path, capsys, monkeypatch):
    from ctgen.robustness import plot

    def broken(result, paths):
        raise OSError(28, "No space left on device", str(paths[0]))

    monkeypatch.setattr(plot, "figures", broken)
    status = commands.main(["robustness", "egeland3", "--velocity-grid", "2", "--angle-step", "30",
                            "--json", str(tmp_path / "r.json"), "--plot", str(tmp_path / "figs")])
    assert status == 2 and len(capsys.readouterr().err.strip().splitlines()) == 1
    assert not (tmp_path / "r.json").exists()
    assert not (tmp_path / "figs").exists() or not any((tmp_path / "figs").iterdir())


#: Seconds a Ctrl-C'd command may take to answer before it counts as a hang.
INTERRUPT_HANG_LIMIT = 180


def _default_sigint() -> None:
    """In the child before exec: SIGINT at its default disposition. A shell starts a
    background job (``pytest ... &`` from a script) with SIGINT ignored, every process
    below it inherits that, and a Python started with SIGINT ignored leaves it so: the
    Ctrl-C of this test was lost in every such run (the child went on and finished its
    sweep), which looked like a hang under load."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_is_one_line_and_status_130(tmp_path):
    """A sweep of some 30 million linearisations (minutes on two cores, so it cannot end
    first on a fast machine), interrupted once it has surely begun: on a loaded machine
    the derivation before it took more than the 8 s this test first waited."""
    # -X faulthandler: a hang is answered below by SIGABRT, on which the child prints where
    # each of its threads is, so that a failure says where it hung
    process = subprocess.Popen([sys.executable, "-X", "faulthandler", "-m", "ctgen", "robustness", "egeland3",
                                "--velocity-grid", "50"], cwd=tmp_path, env=ctgen_env(), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    time.sleep(20)
    process.send_signal(signal.SIGINT)
    try:
        _, err = process.communicate(timeout=INTERRUPT_HANG_LIMIT)
    except subprocess.TimeoutExpired:
        process.send_signal(signal.SIGABRT)
        _, err = process.communicate(timeout=60)
        pytest.fail(f"no answer {INTERRUPT_HANG_LIMIT} s after SIGINT; the child's threads:\n{err[-6000:]}")
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["ctgen robustness: interrupted"], err


#: A child that imports ctgen.commands (what the ``ctgen`` script does before main), says
#: so on stdout, then runs main: the test's Ctrl-C lands after that, whatever the load.
_AFTER_IMPORT = ("import sys\nimport ctgen.commands\nsys.stdout.write('ready\\n')\nsys.stdout.flush()\n"
                 "sys.exit(ctgen.commands.main(sys.argv[1:]))\n")


#: From 0.05 s: at 0.0 the signal can arrive between the script's "ready" and main's first
#: line (seen under a load of 8 on 2 cores), the window the docstring says is not covered.
@pytest.mark.parametrize("delay", [0.05, 0.1, 0.25, 0.4])
def test_ctrl_c_while_the_verb_is_imported_is_one_line_and_status_130(tmp_path, delay):
    """The first half second of ``ctgen robustness`` imports numpy, sympy, scipy: a Ctrl-C
    there printed tracebacks (the imports ran outside main's handler), or was swallowed by
    a third-party import and the run went on, or ended the process by the signal. What
    comes before main (Python's start and ctgen.commands, which imports nothing heavy) is
    not covered: there Python answers a Ctrl-C itself."""
    process = subprocess.Popen([sys.executable, "-c", _AFTER_IMPORT, "robustness", "planar2", "--uncertain",
                                "payload.mass=0:2"], cwd=tmp_path, env=ctgen_env(), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)
    assert process.stdout.readline() == "ready\n"
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=INTERRUPT_HANG_LIMIT)
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["ctgen robustness: interrupted"], err


def test_ctgen_commands_imports_nothing_heavy():
    """What runs before main's handler is ctgen.commands' own import: no numpy, sympy,
    casadi or importlib.metadata there (they took half a second, under load more)."""
    done = subprocess.run([sys.executable, "-c", "import sys, ctgen.commands; print(sorted(m for m in "
                           "('numpy', 'sympy', 'casadi', 'scipy', 'importlib.metadata') if m in sys.modules))"],
                          capture_output=True, text=True, env=ctgen_env(), timeout=120)
    assert done.stdout.strip() == "[]", done.stdout + done.stderr


def _children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (Linux's /proc)."""
    from pathlib import Path

    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_ctrl_c_with_local_dask_workers_is_one_line_and_status_130(tmp_path):
    """A terminal's Ctrl-C reaches the whole process group, Dask's worker processes too:
    they printed some seventy lines of tracebacks and log beside ctgen's one. Sent to the
    group once both workers run and the sweep (about 2 million linearisations) has begun."""
    import os

    process = subprocess.Popen([sys.executable, "-m", "ctgen", "robustness", "puma560", "--uncertain",
                                "payload.mass=0:2", "--workers", "2", "--samples", "65536"], cwd=tmp_path,
                               env=ctgen_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                               preexec_fn=_default_sigint, start_new_session=True)
    deadline = time.monotonic() + INTERRUPT_HANG_LIMIT
    while len(_children(process.pid)) < 2 and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.2)
    time.sleep(3)  # the library scattered, chunks running
    assert process.poll() is None, "the run ended before it could be interrupted"
    os.killpg(process.pid, signal.SIGINT)
    _, err = process.communicate(timeout=INTERRUPT_HANG_LIMIT)
    assert process.returncode == 130, err
    assert err.strip().splitlines() == ["ctgen robustness: interrupted"], err


LIMITED_ARM = """<robot name="limited">
  <link name="base"/>
  <link name="arm"><inertial><origin xyz="0.5 0 0"/><mass value="2.0"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.01"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/>
    <axis xyz="0 1 0"/><limit lower="-0.05" upper="0.05" effort="5" velocity="1"/></joint>
</robot>
"""


def test_limits_of_the_arm_are_reported(tmp_path, capsys):
    """The book's sine (0.1 rad about 0, given) leaves a +-0.05 rad range; holding 2 kg at
    0.5 m against gravity takes 2 * 9.81 * 0.5 = 9.8 N m > the 5 N m effort limit. Told no
    reference, the run fits its sine into the range (ctgen.simulate.reference_fit) but no
    offset within it holds the weight: only the effort warning is left."""
    path = tmp_path / "limited.urdf"
    path.write_text(LIMITED_ARM)
    assert commands.main(["simulate", str(path), "--duration", "1"]) == 0
    fitted = capsys.readouterr()
    assert "reference about the arm's limits: --offset 0.0 --amplitude 0.0475" in fitted.out
    assert len(fitted.err.strip().splitlines()) == 1 and "exceeds its effort limit 5 N m" in fitted.err
    assert commands.main(["simulate", str(path), "--duration", "1", "--offset", "0", "--amplitude", "0.1"]) == 0
    captured = capsys.readouterr()
    assert "limits: reference outside a joint's range in" in captured.out
    warnings = captured.err.strip().splitlines()
    assert len(warnings) == 2
    assert "leaves joint 1's range [-0.05, 0.05] rad" in warnings[0]
    assert "exceeds its effort limit 5 N m" in warnings[1]
