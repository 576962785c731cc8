"""The hand-written C runtime: its own unit tests, strict warnings, sanitizers."""

from __future__ import annotations

import subprocess

import pytest
from conftest import have

from ctgen.build import host
from ctgen.simulate.options import CONTROLLERS, TASK_CONTROLLERS, TASK_REFERENCES

STRICT = "-std=c99 -O2 -Wall -Wextra -Werror -pedantic -Wconversion -Wshadow"
SANITIZE = "-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all"


def _make(target, build_dir, planar2_dir=None, **variables):
    command = ["make", "--no-print-directory", "-C", str(host.runtime_dir()), f"BUILD_DIR={build_dir}"]
    if planar2_dir is not None:
        command += ["ROBOT=planar2", f"GEN_DIR={planar2_dir}"]
    command += [f"{k}={v}" for k, v in variables.items()]
    return subprocess.run([*command, target], capture_output=True, text=True)


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_runtime_unit_tests_pass_warning_free(compiler, tmp_path):
    if not have(compiler):
        pytest.skip(f"{compiler} not installed")
    done = _make("check", tmp_path, CC=compiler, CFLAGS=STRICT)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "warning" not in done.stderr
    assert done.stdout.strip().splitlines()[-1].endswith(" 0 failed")


#: In single precision nothing may pass through double: the generated code casts its
#: literals and calls sinf() (ctgen.codegen.emit.precision_generic), the runtime uses ctgen_sin.
FLOAT_EXTRA = " -Wdouble-promotion"


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("real", ["double", "float"])
def test_generated_code_and_runtime_build_strict_in_double_and_float(compiler, real, tmp_path, planar2_dir):
    """Every program and library of runtime_c with the generated planar2, warning-free."""
    if not have(compiler):
        pytest.skip(f"{compiler} not installed")
    flags = STRICT + (FLOAT_EXTRA if real == "float" else "")
    for target in ("sim", "call", "firmware", "lib"):
        done = _make(target, tmp_path, planar2_dir, CC=compiler, CFLAGS=flags, REAL=real)
        assert done.returncode == 0 and "warning" not in done.stderr, done.stdout + done.stderr
    assert (tmp_path / "ctgen_sim").exists() and (tmp_path / "ctgen_call").exists()
    assert (tmp_path / "libctgen_planar2_firmware.a").exists()


def test_runtime_builds_strict_in_float_with_runtime_parameters(tmp_path):
    """With --symbolic-params the binding initialises its float p from the header's
    <R>_P_NOMINAL: each entry cast to casadi_real, so -Wconversion holds (9.8 is not a float)."""
    from ctgen import spec
    from ctgen.codegen import pipeline

    folder = tmp_path / "planar2"
    options = pipeline.GenerationOptions(symbolic_parameters=True, model_error=True)
    pipeline.generate(spec.load("planar2"), options).write(folder)
    command = ["make", "--no-print-directory", "-C", str(host.runtime_dir()), f"BUILD_DIR={tmp_path / 'build'}",
               "ROBOT=planar2", f"GEN_DIR={folder}", "REAL=float", f"CFLAGS={STRICT}{FLOAT_EXTRA}", "sim", "call"]
    done = subprocess.run(command, capture_output=True, text=True)
    assert done.returncode == 0 and "warning" not in done.stderr, done.stdout + done.stderr


def test_sanitizers_on_runtime_tests_and_simulator(tmp_path, planar2_dir):
    """ASan + UBSan: the unit tests, the command-line checks and the demo run all stay clean."""
    flags = dict(CFLAGS=f"-std=c99 -O1 -g -Wall -Wextra -Werror -pedantic {SANITIZE}", LDFLAGS=SANITIZE)
    check = _make("check", tmp_path / "unit", **flags)
    assert check.returncode == 0, check.stdout + check.stderr
    cli_checks = _make("check-sim", tmp_path / "sim", planar2_dir, **flags)
    assert cli_checks.returncode == 0, cli_checks.stdout + cli_checks.stderr
    for timing in (["--timing", "book"], ["--timing", "sampled", "--sample-period", "0.01"]):
        done = subprocess.run([str(tmp_path / "sim" / "ctgen_sim"), *timing, "--csv", str(tmp_path / "o.csv")],
                              capture_output=True, text=True)
        assert done.returncode == 0 and "runtime error" not in done.stderr, done.stderr


#: Options that exercise every path of the closed loop: saturation, both disturbance
#: terms, and the three timings (the integral laws update z differently in each).
LOOP_VARIANTS = (
    ["--timing", "continuous", "--tau-max", "20,8", "--disturbance", "0.5",
     "--disturbance-amp", "1", "--disturbance-period", "0.3"],
    ["--timing", "book"],
    ["--timing", "sampled", "--sample-period", "0.005"],
)


def _loop_runs(program, tmp_path, t_end, every_variant=True):
    """ctgen_sim command lines: every controller with every variant, or (to keep valgrind's
    run short) each controller with one variant, the variants taking turns."""
    for i, controller in enumerate(CONTROLLERS):
        variants = LOOP_VARIANTS if every_variant else LOOP_VARIANTS[i % len(LOOP_VARIANTS):][:1]
        for j, variant in enumerate(variants):
            # a task-space law tracks a Cartesian reference of planar2's tip: each kind in turn
            task = (["--task-trajectory", TASK_REFERENCES[(i + j) % len(TASK_REFERENCES)], "--q-rest", "0.3,1.2"]
                    if controller in TASK_CONTROLLERS else [])
            yield [str(program), "--controller", controller, "--duration", t_end, *variant, *task,
                   "--csv", str(tmp_path / "o.csv")]


@pytest.mark.parametrize("real", ["double", "float"])
def test_sanitizers_on_every_generated_function_and_controller(real, tmp_path, planar2_dir):
    """ASan + UBSan: ctgen_call evaluates every generated function, ctgen_sim runs every
    controller with saturation, disturbance and each timing."""
    flags = dict(CFLAGS=f"-std=c99 -O1 -g -Wall -Wextra -Werror -pedantic {SANITIZE}", LDFLAGS=SANITIZE, REAL=real)
    for target in ("call", "sim"):
        done = _make(target, tmp_path, planar2_dir, **flags)
        assert done.returncode == 0, done.stdout + done.stderr
    runs = [[str(tmp_path / "ctgen_call"), "50"], *_loop_runs(tmp_path / "ctgen_sim", tmp_path, "0.5")]
    for command in runs:
        done = subprocess.run(command, capture_output=True, text=True)
        assert done.returncode == 0 and "runtime error" not in done.stderr, (command, done.stderr)


@pytest.mark.skipif(not have("valgrind"), reason="valgrind not installed")
def test_every_function_and_controller_is_clean_under_valgrind(tmp_path, planar2_dir):
    for target in ("sim", "call"):
        done = _make(target, tmp_path, planar2_dir, CFLAGS="-std=c99 -O1 -g")
        assert done.returncode == 0, done.stderr
    runs = [[str(tmp_path / "ctgen_call"), "20"],
            *_loop_runs(tmp_path / "ctgen_sim", tmp_path, "0.05", every_variant=False)]
    for command in runs:
        run = subprocess.run(["valgrind", "--error-exitcode=9", "--leak-check=full", "-q", *command],
                             capture_output=True, text=True)
        assert run.returncode == 0, (command, run.stderr)
