"""Targets (ctgen.build.targets): host gcc/clang, aarch64 under qemu against the host,
Cortex-M4F static libraries in double and float, the float-versus-double error of every
generated function, and the generated CMakeLists.txt used by add_subdirectory."""

from __future__ import annotations

import re
import subprocess

import numpy as np
import pytest
from conftest import assert_input_error, have

from ctgen import commands
from ctgen.build import host as build_stage
from ctgen.build import targets
from ctgen.common.errors import BuildError
from ctgen.common.verification import relative_error
from ctgen.simulate.closed_loop import parse_csv

#: float has eps = 6.0e-8. The worst function is fd, whose LDL^T solve amplifies rounding
#: by about cond(M) (below 40 for planar2) over a few dozen flops; 1e-4 bounds that with
#: two orders of margin and is still far below what a wrong formula would give.
FLOAT_TOLERANCE = 1e-4
#: Lambda = (J M^-1 J^T)^-1 amplifies rounding by the condition number of J M^-1 J^T,
#: about cond(J)^2 cond(M): the harness's seeded states come within about 0.01 rad of
#: planar2's stretched-arm singularity, where that is 1e4 (measured 4.2e-4; the task laws
#: themselves, which solve rather than invert, stay below 3e-5).
TASK_INERTIA_FLOAT_TOLERANCE = 1e-2
#: ... and the float build must really round in float: some error above double's level.
DOUBLE_LEVEL = 1e-12

#: The single-precision libm a float build may call: the dynamics' sines and cosines, the
#: task laws' and task references' rotation vectors and exponentials (sqrtf, atan2f, fmaxf, fabsf).
FLOAT_LIBM = {"sinf", "cosf", "sincosf", "sqrtf", "atan2f", "fmaxf", "fabsf"}


def _needs(*tools):
    missing = [t for t in tools if not have(t)]
    return pytest.mark.skipif(bool(missing), reason=f"{', '.join(missing)} not installed")


@pytest.fixture(scope="module")
def planar2_code(planar2_spec):
    from ctgen.codegen import pipeline

    return pipeline.generate(planar2_spec)


@pytest.fixture(scope="module")
def generated(tmp_path_factory, planar2_code):
    folder = tmp_path_factory.mktemp("targets") / "planar2"
    planar2_code.write(folder)
    return folder


def _build(name, real, generated, folder):
    return targets.make_target(targets.TARGETS[name], real, generated, "planar2", folder)


@pytest.fixture(scope="module")
def host_builds(generated, tmp_path_factory):
    root = tmp_path_factory.mktemp("host")
    return {real: _build("host", real, generated, root / real) for real in targets.PRECISIONS}


def _example_csv(built, path):
    targets.run_program(built, built.simulator, ["--csv", str(path)])
    return parse_csv(path.read_text())


def _worst_column_relative(a, b):
    """max |a - b| / max|b| per CSV column, worst column (written here, not imported)."""
    scale = np.abs(b.data).max(axis=0)
    scale[scale == 0] = 1.0
    return (np.abs(a.data - b.data).max(axis=0) / scale).max()


@pytest.mark.parametrize("compiler", ["host-gcc", "host-clang"])
def test_host_compilers_build_strict_and_agree(compiler, generated, host_builds, tmp_path):
    if not have(targets.TARGETS[compiler].cc):
        pytest.skip(f"{targets.TARGETS[compiler].cc} not installed")
    built = _build(compiler, "double", generated, tmp_path / "b")
    assert built.firmware_library.exists() and built.caller.exists()
    mine = _example_csv(built, tmp_path / "mine.csv")
    host = _example_csv(host_builds["double"], tmp_path / "host.csv")
    assert _worst_column_relative(mine, host) <= targets.CROSS_RUN_RTOL["double"]


@_needs("aarch64-linux-gnu-gcc", "qemu-aarch64")
def test_aarch64_simulation_under_qemu_equals_host(generated, host_builds, tmp_path):
    built = _build("aarch64-linux-gnu", "double", generated, tmp_path / "a64")
    machine = subprocess.run(["file", str(built.simulator)], capture_output=True, text=True).stdout \
        if have("file") else "ARM aarch64"
    assert "aarch64" in machine
    cross = _example_csv(built, tmp_path / "a64.csv")
    host = _example_csv(host_builds["double"], tmp_path / "host.csv")
    worst = _worst_column_relative(cross, host)
    print(f"aarch64 (qemu) vs host: worst column-relative difference {worst:.3e} over {cross.data.size} values")
    assert cross.data.shape == (5001, 11)
    assert worst <= targets.CROSS_RUN_RTOL["double"]


@_needs("aarch64-linux-gnu-gcc", "qemu-aarch64")
def test_build_verb_runs_aarch64_and_reports_the_comparison(tmp_path, capsys):
    assert commands.main(["build", "planar2", "--target", "aarch64-linux-gnu", "--run", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "under qemu-aarch64" in out
    assert "aarch64-linux-gnu vs host CSV (host-reference-double.csv): worst relative difference" in out
    assert out.rstrip().endswith("ok") and (tmp_path / "double" / "host-reference-double.csv").exists()


@_needs("arm-none-eabi-gcc")
@pytest.mark.parametrize("real", targets.PRECISIONS)
def test_cortex_m4f_library_sizes_and_calls(real, generated, tmp_path):
    target = targets.TARGETS["cortex-m4f"]
    built = _build("cortex-m4f", real, generated, tmp_path / real)
    sizes = targets.library_sizes(target, built.firmware_library)
    print(f"cortex-m4f {real}: " + ", ".join(f"{k} {v.text}/{v.data}/{v.bss}" for k, v in sizes.items()))
    assert sizes["total"].text == sum(s.text for k, s in sizes.items() if k != "total") > 0
    functions = {f"planar2_{q}.o" for q in build_stage.generated_quantities(generated, "planar2")}
    assert set(sizes) == functions | {"robot_binding.o", "controller_step.o", "trajectory.o", "task_trajectory.o",
                                      "status.o", "total"}  # one object per generated function
    grouped = targets.grouped_sizes(sizes, "planar2")
    assert grouped[f"planar2_*.o ({len(functions)})"].text == sum(sizes[name].text for name in functions)
    calls = targets.external_calls(target, built.firmware_library)
    assert calls["other"] == []  # no libc: no memcpy, no printf, no malloc
    attributes = subprocess.run(["arm-none-eabi-readelf", "-A", str(built.firmware_library)],
                                capture_output=True, text=True).stdout
    assert "Tag_ABI_VFP_args: VFP registers" in attributes and "VFPv4-D16" in attributes
    if real == "float":
        # single precision end to end: float libm, no double soft-float helpers at all
        assert calls["compiler runtime"] == [] and set(calls["libm"]) <= FLOAT_LIBM
    else:
        assert "__aeabi_dmul" in calls["compiler runtime"] and {"sin", "cos"} <= set(calls["libm"])


@_needs("arm-none-eabi-gcc", "qemu-system-arm")
@pytest.mark.parametrize("real", targets.PRECISIONS)
def test_cortex_m4f_simulation_on_qemu_mps2_equals_host(real, generated, host_builds, tmp_path):
    """ctgen_sim linked with newlib (semihosting) runs on QEMU's Cortex-M4 board; its CSV
    agrees with the host's of the same precision (libm differences only)."""
    built = _build("cortex-m4f", real, generated, tmp_path / real)
    cortex = parse_csv(targets.run_program(built, built.simulator, []))
    host = _example_csv(host_builds[real], tmp_path / "host.csv")
    assert cortex.data.shape == host.data.shape == (5001, 11)
    worst = max(np.abs(cortex.block(g) - host.block(g)).max() / np.abs(host.block(g)).max()
                for g in ("q", "dq", "tau"))
    # e = qr - q: judged against the positions it is the difference of
    worst = max(worst, np.abs(cortex.block("e") - host.block("e")).max() / np.abs(host.block("qr")).max())
    print(f"cortex-m4f ({real}, qemu mps2-an386) vs host: worst relative difference {worst:.3e}")
    assert worst <= targets.CROSS_RUN_RTOL[real]
    if real == "float":
        assert worst > 0  # newlib's sinf is not glibc's: a real second implementation ran


@_needs("arm-none-eabi-gcc")
def test_build_verb_prints_both_precisions_for_cortex_m4f(tmp_path, capsys):
    assert commands.main(["build", "planar2", "--target", "cortex-m4f", "--real", "both", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert out.count("  total ") == 2 and "(float)" in out and "(double)" in out
    assert "calls into other: (none)" in out
    # the control loop's image holds fd and the laws, far less than the whole library
    totals = [int(v) for v in re.findall(r"^  total +(\d+)", out, re.MULTILINE)]
    steps = re.findall(r"^  a controller step links (\d+) bytes of text, .*\((\d+) of the (\d+) generated "
                       r"functions: (.*)\)$", out, re.MULTILINE)
    assert len(steps) == 2
    for total, (text, count, of, names) in zip(totals, steps):
        assert 0 < int(text) < total and int(count) == len(names.split()) < int(of)
        assert {"fd", "ct_pd", "ct_pid"} <= set(names.split()) and not {"M", "lin_F", "regressor"} & set(names.split())


def test_float_build_of_every_function_is_close_to_double(host_builds, planar2_dir):
    double = targets.run_program(host_builds["double"], host_builds["double"].caller, ["200"])
    single = targets.run_program(host_builds["float"], host_builds["float"].caller, ["200"])
    errors = targets.call_differences(double, single)
    header = (planar2_dir / "planar2.h").read_text()
    functions = header.split("#define PLANAR2_FUNCTIONS(X) ")[1].splitlines()[0]
    assert {name for name, _ in errors} == {f"planar2_{q[2:-1]}" for q in functions.split()}
    for (name, port), err in errors.items():
        print(f"{name} output {port}: float vs double worst relative error {err:.3e}")
        assert err <= (TASK_INERTIA_FLOAT_TOLERANCE if name.endswith("_Lambda") else FLOAT_TOLERANCE), name
    assert max(errors.values()) > DOUBLE_LEVEL


def test_call_harness_inputs_are_the_same_in_both_precisions(host_builds):
    """The comparison is fair only if both builds see identical inputs: M(q) of the first
    sample agrees to float rounding, which it would not for different q."""
    double = targets.parse_call_output(targets.run_program(host_builds["double"], host_builds["double"].caller, ["3"]))
    single = targets.parse_call_output(targets.run_program(host_builds["float"], host_builds["float"].caller, ["3"]))
    np.testing.assert_allclose(single[("planar2_M", 0)], double[("planar2_M", 0)], rtol=1e-6)


@_needs("cmake")
def test_generated_folder_works_with_add_subdirectory(generated, tmp_path):
    project = tmp_path / "app"
    project.mkdir()
    (project / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(app C)\n"
        f'add_subdirectory("{generated}" planar2)\n'
        "add_executable(app main.c)\ntarget_link_libraries(app PRIVATE ctgen::planar2)\n")
    (project / "main.c").write_text(
        '#include <stdio.h>\n#include "planar2.h"\n'
        "int main(void) {\n"
        "  const casadi_real q[2] = {0.1, 0.2}, dq[2] = {0}, qr[2] = {0.1, 0.2}, z[2] = {0};\n"
        "  const casadi_real *arg[planar2_ct_pd_SZ_ARG] = {q, dq, qr, dq, dq, z, z};\n"
        "  casadi_real tau[2];\n  casadi_real *res[planar2_ct_pd_SZ_RES] = {tau};\n"
        "  if (planar2_ct_pd(arg, res, 0, 0, 0)) return 1;\n"
        '  printf("%.17g %.17g\\n", (double)tau[0], (double)tau[1]);\n  return 0;\n}\n')
    build_dir = tmp_path / "build"
    for command in (["cmake", "-S", str(project), "-B", str(build_dir)],
                    ["cmake", "--build", str(build_dir)]):
        done = subprocess.run(command, capture_output=True, text=True)
        assert done.returncode == 0, done.stdout + done.stderr
    out = subprocess.run([str(build_dir / "app")], capture_output=True, text=True, check=True).stdout
    # at rest on the reference the law is pure gravity compensation, G(q) of the book's eq. (1)
    import reference_planar2 as book

    np.testing.assert_allclose([float(v) for v in out.split()], book.gravity_terms(np.array([0.1, 0.2])),
                               rtol=1e-14)


@_needs("cmake", "arm-none-eabi-gcc")
def test_generated_folder_cross_compiles_for_cortex_m4f_with_cmake(generated, tmp_path):
    project = tmp_path / "fw"
    project.mkdir()
    (project / "CMakeLists.txt").write_text(
        "cmake_minimum_required(VERSION 3.13)\nproject(fw C)\n"
        f'add_subdirectory("{generated}" planar2)\n')
    flags = " ".join(targets.CORTEX_M4F_FLAGS)
    configure = ["cmake", "-S", str(project), "-B", str(tmp_path / "b"), "-DCMAKE_SYSTEM_NAME=Generic",
                 "-DCMAKE_C_COMPILER=arm-none-eabi-gcc", "-DCMAKE_TRY_COMPILE_TARGET_TYPE=STATIC_LIBRARY",
                 f"-DCMAKE_C_FLAGS={flags}", "-DPLANAR2_SINGLE_PRECISION=ON"]
    for command in (configure, ["cmake", "--build", str(tmp_path / "b")]):
        done = subprocess.run(command, capture_output=True, text=True)
        assert done.returncode == 0, done.stdout + done.stderr
    library = tmp_path / "b" / "planar2" / "libplanar2.a"
    undefined = subprocess.run(["arm-none-eabi-nm", "-u", str(library)], capture_output=True, text=True).stdout
    names = {line.split()[1] for line in undefined.splitlines() if line.strip().startswith("U ")}
    assert names and names <= FLOAT_LIBM


@pytest.mark.parametrize("argv, message", [
    (["--target", "riscv"], "invalid choice"),
    (["--target", "host", "--real", "half"], "invalid choice"),
])
def test_bad_build_options_are_one_line_exit_2(tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert_input_error(["build", "planar2", *argv, "-o", str(out)], capsys, message, out)


def test_missing_toolchain_names_the_debian_packages():
    absent = targets.Target("nowhere", "no-such-gcc", "no-such-ar", (), (), None, "size", "gcc-nowhere")
    with pytest.raises(BuildError, match="no-such-gcc, no-such-ar not found .*apt-get install gcc-nowhere"):
        targets.require_tools(absent, run=False)


def _readme_c_blocks():
    import re

    from conftest import REPO

    return re.findall(r"```c\n(.*?)```", (REPO / "README.md").read_text(), re.DOTALL)


@pytest.mark.parametrize("target", ["host", "cortex-m4f"])
@pytest.mark.parametrize("real", targets.PRECISIONS)
def test_readme_firmware_example_builds_and_links(target, real, generated, tmp_path):
    """The README's firmware snippet compiles strict against the firmware library's headers
    and, with a main, links against the library alone (plus libm) for the host."""
    toolchain = targets.TARGETS[target]
    if not have(toolchain.cc):
        pytest.skip(f"{toolchain.cc} not installed")
    snippet = next(block for block in _readme_c_blocks() if "ctgen_controller_step" in block)
    (tmp_path / "control.c").write_text(snippet)
    built = _build(target, real, generated, tmp_path / "lib")

    defines = ["-DCTGEN_ROBOT=planar2", "-DCTGEN_ROBOT_UC=PLANAR2", '-DCTGEN_ROBOT_HEADER="planar2.h"',
               f"-I{build_stage.runtime_dir()}", f"-I{generated}"]
    if real == "float":
        defines += ["-DCTGEN_REAL=float", "-Dcasadi_real=float"]
    compile_ = [toolchain.cc, *targets.TARGET_WARNINGS, *toolchain.cflags, *defines, "-c", "control.c",
                "-o", "control.o"]
    done = subprocess.run(compile_, cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    # linked into an image of its own, the control step pulls in only the functions it
    # calls (fd and the laws of the binding's table), not M, the linearisation or the
    # regressors: the library has one object per function
    (tmp_path / "entry.c").write_text(
        '#include "robot_binding.h"\nint control_init(void);\nint entry(void);\n'
        "int entry(void) { return control_init(); }\n")
    image = [toolchain.cc, *targets.TARGET_WARNINGS, *toolchain.cflags, *defines, "-nostartfiles",
             "-Wl,-e,entry", *(("--specs=nosys.specs",) if toolchain.semihosting else ()),
             "entry.c", "control.o", str(built.firmware_library), "-lm", "-o", "image"]
    done = subprocess.run(image, cwd=tmp_path, capture_output=True, text=True, check=False)
    assert done.returncode == 0, done.stderr
    linked = set(subprocess.run([toolchain.binutil("nm"), "--defined-only", str(tmp_path / "image")], capture_output=True, text=True,
                                check=True).stdout.split())
    assert {"planar2_ct_pid", "planar2_fd"} <= linked
    assert not {"planar2_M", "planar2_lin_F", "planar2_regressor", "planar2_dMu_dq"} & linked
    if target == "host":
        (tmp_path / "main.c").write_text(
            '#include "robot_binding.h"\nint control_init(void);\n'
            "int control_step(ctgen_real, const ctgen_real *, const ctgen_real *, const ctgen_reference *, ctgen_real *);\n"
            "int main(void) {\n  ctgen_reference ref = {{0.1, 0.2}, {0, 0}, {0, 0}};\n"
            "  ctgen_real q[2] = {0.1, 0.2}, dq[2] = {0, 0}, tau[2];\n"
            "  return control_init() || control_step(0, q, dq, &ref, tau) || !(tau[0] > 0);\n}\n")
        link = [toolchain.cc, *defines, "main.c", "control.o", str(built.firmware_library), "-lm", "-o", "app"]
        done = subprocess.run(link, cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        assert subprocess.run([str(tmp_path / "app")]).returncode == 0


def _run_csv(rows) -> str:
    header = "t,q1,q2,dq1,dq2,qr1,qr2,e1,e2,tau1,tau2"
    return "\n".join([header, *(",".join(repr(v) for v in row) for row in rows)]) + "\n"


def test_a_torque_near_zero_is_judged_against_the_arms_torques():
    """UR3 on the Cortex-M4F in float: joint 6's torque peaks at 1.8e-5 N m while the
    others are ~10 N m; a difference of 8.9e-9 N m there is rounding, not a failure."""
    host = [[0.0, 0.1, 0.2, 0.0, 0.0, 0.1, 0.2, 0.0, 0.0, 10.0, 1.8e-5],
            [0.001, 0.1, 0.2, 0.01, 0.0, 0.1, 0.2, 0.0, 0.0, 10.5, 1.7e-5]]
    target = [row[:] for row in host]
    target[1][10] += 8.9e-9
    worst, column, count = targets.column_relative_difference(_run_csv(target), _run_csv(host))
    assert column == "tau2" and count == 22
    assert worst == pytest.approx(8.9e-9 / 10.5, rel=1e-6)  # against max |tau| of the arm
    assert worst < targets.CROSS_RUN_RTOL["float"]


def test_an_error_column_is_judged_against_the_positions():
    host = [[0.0, 1.0, 2.0, 0.0, 0.0, 1.0, 2.0, 1e-9, 0.0, 1.0, 1.0]]
    target = [row[:] for row in host]
    target[0][7] = 2e-9
    worst, column, _ = targets.column_relative_difference(_run_csv(target), _run_csv(host))
    assert column == "e1" and worst == pytest.approx(1e-9 / 2.0)


def test_build_for_the_host_runs_as_a_user_runs_it(tmp_path, capsys):
    """``ctgen build planar2 --target host --run`` failed for everyone: nm's name was
    derived from ``cc`` by replacing "gcc" (issue 23); the verb itself, not a workaround."""
    assert commands.main(["build", "planar2", "--target", "host", "--real", "both", "--run", "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "a controller step links" in out and "ran Example 3.4-1 (double) natively" in out, out
    assert "float vs double" in out, out


# -- the comparison of every generated function, judged on the conditioning --------------


def _call(built, samples, seed=targets.CALL_SEED):
    return targets.run_program(built, built.caller, [str(samples), str(seed)])


def _plant(output: str, function: str, sample: int, factor: float) -> str:
    """``output`` of ctgen_call with every value of one function's port 0 at one sample
    multiplied by ``factor``: a difference as a miscompiled function would make."""
    lines = output.splitlines()
    for i, line in enumerate(lines):
        name, at, port, *values = line.split(",")
        if (name, int(at), int(port)) == (function, sample, 0):
            lines[i] = ",".join([name, at, port, *(repr(float(v) * factor) for v in values)])
            return "\n".join(lines) + "\n"
    raise AssertionError(f"{function} sample {sample} not in the output")


@pytest.mark.parametrize("seed", [targets.CALL_SEED, 7])
def test_call_inputs_are_the_inputs_ctgen_call_evaluates(seed, planar2_code, generated, host_builds):
    """call_inputs reproduces runtime_c/call_main.c's draws: every function evaluated at
    them through ctypes gives ctgen_call's own outputs, in double, to the last bits."""
    outputs = targets.parse_call_output(_call(host_builds["double"], 3, seed))
    inputs = targets.call_inputs(planar2_code.functions, 3, planar2_code.parameters, seed)
    lib = build_stage.load_library(generated, "planar2", planar2_code.quantities)
    for quantity in planar2_code.quantities:
        for sample in range(3):
            for port, value in enumerate(lib[quantity](*inputs[quantity][sample])):
                reference = outputs[(f"planar2_{quantity}", port)][sample]
                assert relative_error(value.ravel(order="F"), reference) <= 1e-14, (quantity, sample, port)


def test_task_conditions_are_the_books(planar2_code, generated):
    """The condition Lambda is judged by, at ctgen_call's inputs, from the book's M and J
    (Lewis et al., typed by hand) rather than from ctgen: the same numbers."""
    import reference_planar2 as book
    from conftest import planar2_closed_form_jacobian

    conditions = targets.task_conditions(generated, "planar2", planar2_code.functions, 50)
    assert set(conditions) == {("planar2_Lambda", 0), ("planar2_osc", 0)}
    expected = []
    for (q,) in targets.call_inputs(planar2_code.functions, 50)["Lambda"]:
        J = planar2_closed_form_jacobian(q, book.A1, book.A2)[:2]  # the task rows x, y
        expected.append(targets.task_condition(J @ np.linalg.solve(book.inertia_matrix(q), J.T)))
    np.testing.assert_allclose(conditions[("planar2_Lambda", 0)], expected, rtol=1e-6)
    assert np.all(conditions[("planar2_osc", 0)] >= 1)


@pytest.fixture(scope="module")
def judged_planar2(planar2_code, generated, host_builds):
    """ctgen_call in double and in float on the host (float against double differs more
    than any target from the host in one precision) and the conditions of its inputs."""
    samples = targets.PRECISION_SAMPLES
    conditions = targets.task_conditions(generated, "planar2", planar2_code.functions, samples)
    return _call(host_builds["double"], samples), _call(host_builds["float"], samples), conditions


def test_well_conditioned_inputs_of_the_task_inertia_are_compared(judged_planar2):
    double, single, conditions = judged_planar2
    (name, worst), judged = targets.compare_calls(double, single, "float", conditions)
    assert worst <= targets.CROSS_RUN_RTOL["float"] and name not in {"planar2_Lambda", "planar2_osc"}
    assert [r.key for r in judged] == [("planar2_Lambda", 0), ("planar2_osc", 0)]
    for result in judged:
        condition = conditions[result.key]
        assert result.passed, result
        assert result.set_aside == int((condition > targets.TASK_CONDITION_MAX).sum())
        assert result.compared + result.set_aside == targets.PRECISION_SAMPLES
        # the planar arm's seeded states come near its stretched-arm singularity, yet most
        # are well conditioned and judged against little more than the plain tolerance
        well = condition <= 100
        assert well.sum() >= 100 and result.compared >= well.sum()
    lines = targets.call_comparison_lines("host float vs double", double, single, "float", conditions)
    assert lines[0].startswith("host float vs double, every generated function at 200 inputs: worst relative "
                               "difference ") and lines[0].endswith("; planar2_Lambda, planar2_osc below) ok")
    assert lines[1].startswith("  planar2_Lambda by cond(J_t M^-1 J_t^T), unit diagonal: 0 of 200 inputs set aside "
                               "as near-singular (cond > 1e+06); nearest its tolerance 0.0001 + 4 eps cond: ")
    assert len(lines) == 3 and all(line.endswith(" ok") for line in lines)


def test_a_planted_difference_in_a_well_conditioned_input_fails(judged_planar2):
    """The set-aside cannot hide a real difference: 1 % in Lambda at its best-conditioned
    input, or 0.1 % in fd at one input, fails the comparison."""
    double, single, conditions = judged_planar2
    best = int(np.argmin(conditions[("planar2_Lambda", 0)]))
    assert targets.allowed_difference("float", conditions[("planar2_Lambda", 0)][best]) < 1e-3
    lines = targets.call_comparison_lines("planted", double, _plant(single, "planar2_Lambda", best, 1.01), "float",
                                          conditions)
    assert lines[0].endswith(" ok") and lines[1].endswith(" FAILED") and lines[2].endswith(" ok")
    assert ": 1.000e-02 at cond " in lines[1]
    lines = targets.call_comparison_lines("planted", double, _plant(single, "planar2_fd", 17, 1.001), "float",
                                          conditions)
    assert lines[0].endswith("(planar2_fd; planar2_Lambda, planar2_osc below) FAILED")
    # a difference of the size of Lambda itself fails at every input, whatever its condition
    wrong = single
    for sample in range(targets.PRECISION_SAMPLES):
        wrong = _plant(wrong, "planar2_osc", sample, 1.5)
    assert targets.compare_calls(double, wrong, "float", conditions)[1][1].passed is False


def test_only_near_singular_inputs_are_set_aside_and_counted():
    """judge_conditioned on known numbers: the input with cond above TASK_CONDITION_MAX is
    set aside and counted, every other one is judged against 1e-4 + 4 eps cond, and a
    non-finite difference at a compared input fails."""
    eps = targets.MACHINE_EPSILON["float"]
    conditions = np.array([10.0, 1e5, 2e6, np.inf, 1e3])
    allowed = 1e-4 + 4 * eps * conditions
    differences = np.array([0.5 * allowed[0], 0.9 * allowed[1], 0.7, np.nan, 0.1 * allowed[4]])
    result = targets.judge_conditioned(differences, conditions, "float", ("r_Lambda", 0))
    assert (result.compared, result.set_aside) == (3, 2) and result.passed
    assert result.worst == pytest.approx(0.9) and result.condition == 1e5
    line = targets.conditioned_line(result, "float")
    assert line.startswith("  r_Lambda by cond(J_t M^-1 J_t^T), unit diagonal: 2 of 5 inputs set aside as "
                           "near-singular (cond > 1e+06); nearest its tolerance 0.0001 + 4 eps cond: 4.301e-02 "
                           "at cond 1.00e+05 (tolerance 4.8e-02) ok")
    differences[1] = 1.1 * allowed[1]
    assert not targets.judge_conditioned(differences, conditions, "float", ("r_Lambda", 0)).passed
    differences[1], differences[4] = 0.0, np.nan
    failed = targets.judge_conditioned(differences, conditions, "float", ("r_Lambda", 0))
    assert not failed.passed and targets.conditioned_line(failed, "float").endswith("FAILED")
    none = targets.judge_conditioned(np.zeros(2), np.array([np.inf, 1e7]), "double", ("r_osc", 0))
    assert (none.compared, none.set_aside) == (0, 2)
    assert targets.conditioned_line(none, "double").endswith("2 of 2 inputs set aside as near-singular "
                                                             "(cond > 1e+06); none compared")
    # in double the same condition allows a million times less
    assert targets.allowed_difference("double", 1e5) == pytest.approx(1e-12 + 4 * 2.220446e-16 * 1e5)


#: The arm of issue 23: ctgen build --target cortex-m4f --real float --run failed on it.
UR3 = "ur_description/urdf/ur3_robot.urdf"


@pytest.mark.slow
@_needs("arm-none-eabi-gcc", "qemu-system-arm")
def test_ur3_float_firmware_agrees_with_the_host_and_a_planted_difference_fails(tmp_path, capsys):
    """Issue 23: the UR3's float build on the Cortex-M4F agreed with the host everywhere
    but in Lambda, which was judged at near-singular states on the plain tolerance
    (4.3e-4 against 1e-4 at cond 1.5e6 unscaled): it passes now, and a 1 % difference in
    Lambda or 0.1 % in M planted into the target's own output still fails."""
    from conftest import robot_data

    from ctgen import spec
    from ctgen.codegen import pipeline

    urdf = robot_data(UR3)
    assert commands.main(["build", urdf, "--tip", "tool0", "--target", "cortex-m4f", "--real", "float", "--run",
                          "-o", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "cortex-m4f vs host, every generated function at 200 inputs: worst relative difference" in out
    assert re.search(r"^  ur3_Lambda by cond\(J_t M\^-1 J_t\^T\), unit diagonal: \d+ of 200 inputs set aside "
                     r"as near-singular \(cond > 1e\+06\); nearest its tolerance .* ok$", out, re.MULTILINE), out
    code = pipeline.generate(spec.load(urdf, selection=spec.ChainSelection(tip="tool0")))
    conditions = targets.task_conditions(tmp_path / "ur3", "ur3", code.functions, targets.PRECISION_SAMPLES)
    target = targets.TargetBuild(targets.TARGETS["cortex-m4f"], "float", tmp_path / "float", "ur3")
    host = targets.TargetBuild(targets.TARGETS["host"], "float", tmp_path / "host-reference-float", "ur3")
    on_host, on_target = _call(host, targets.PRECISION_SAMPLES), _call(target, targets.PRECISION_SAMPLES)
    assert all(line.endswith(" ok") for line in targets.call_comparison_lines("m4f", on_host, on_target, "float",
                                                                              conditions))
    best = int(np.argmin(conditions[("ur3_Lambda", 0)]))
    planted = targets.call_comparison_lines("m4f", on_host, _plant(on_target, "ur3_Lambda", best, 1.01), "float",
                                            conditions)
    assert planted[1].startswith("  ur3_Lambda") and planted[1].endswith(" FAILED")
    planted = targets.call_comparison_lines("m4f", on_host, _plant(on_target, "ur3_M", 3, 1.001), "float", conditions)
    assert planted[0].endswith(" FAILED")
