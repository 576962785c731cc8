"""The generated step and step_jacobian: the step bit for bit the C runtime's RK4 of the
generated fd, the Jacobian against central differences of the step."""

from __future__ import annotations

import subprocess

import numpy as np
import pytest
from conftest import REPO, have

from ctgen import spec
from ctgen.build import host
from ctgen.codegen import pipeline
from ctgen.common.verification import FD_TOLERANCE, central_difference, derivative_error

#: A C program that steps seeded states once by the runtime's ctgen_rk4_step_mech (its
#: accel the generated fd with tau held) and once by the generated step, and prints
#: how many of the 2 n results differ in any bit (memcmp) over every sample.
BITWISE_MAIN = r"""
#include <stdio.h>
#include <string.h>
#include "ctgen_runtime.h"
#include "ROBOT.h"

#define NQ ROBOT_NQ_MACRO
typedef struct held { const double *tau; } held;

static int accel(void *ctx, double t, const double *q, const double *dq, double *qdd)
{
    const held *h = (const held *)ctx;
    const double *arg[3];
    double *res[1];
    static casadi_int iw[ROBOT_fd_SZ_IW + 1];
    static double w[ROBOT_fd_SZ_W + 1];
    (void)t;
    arg[0] = q; arg[1] = dq; arg[2] = h->tau; res[0] = qdd;
    return ROBOT_fd(arg, res, iw, w, 0);
}

static unsigned long long s = 88172645463325252ULL;
static double draw(double scale)
{
    s ^= s << 13; s ^= s >> 7; s ^= s << 17;
    return scale * ((double)(s % 2000001ULL) / 1000000.0 - 1.0);
}

int main(void)
{
    static casadi_int iw[ROBOT_step_SZ_IW + 1];
    static double w[ROBOT_step_SZ_W + 1];
    int sample, i, differing = 0;
    for (sample = 0; sample < 500; ++sample) {
        double q[NQ], dq[NQ], tau[NQ], q1[NQ], dq1[NQ], q2[NQ], dq2[NQ];
        double h = 1e-4 + 0.02 * (draw(1.0) + 1.0) / 2.0;
        const double *arg[4];
        double *res[2];
        held ctx;
        for (i = 0; i < NQ; ++i) {
            q[i] = q1[i] = draw(3.0); dq[i] = dq1[i] = draw(2.0); tau[i] = draw(20.0);
        }
        ctx.tau = tau;
        if (ctgen_rk4_step_mech(accel, &ctx, NQ, 0.0, h, q1, dq1) != CTGEN_OK) return 1;
        arg[0] = q; arg[1] = dq; arg[2] = tau; arg[3] = &h; res[0] = q2; res[1] = dq2;
        if (ROBOT_step(arg, res, iw, w, 0) != 0) return 1;
        differing += memcmp(q1, q2, sizeof q1) != 0;
        differing += memcmp(dq1, dq2, sizeof dq1) != 0;
    }
    printf("%d\n", differing);
    return 0;
}
"""


@pytest.mark.parametrize("robot", ["planar2", "puma560"])
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_the_step_is_the_runtimes_rk4_bit_for_bit(robot, compiler, tmp_path):
    """The committed generated code against runtime_c/rk4.c, both at the build cache's
    flags (strict C99, -O2): no sample differs in any bit, in q or dq."""
    if not have(compiler):
        pytest.skip(f"{compiler} not installed")
    folder = REPO / "generated" / robot
    main = (BITWISE_MAIN.replace("ROBOT_NQ_MACRO", f"{robot.upper()}_NQ").replace("ROBOT", robot))
    (tmp_path / "main.c").write_text(main)
    runtime = host.runtime_dir()
    sources = [tmp_path / "main.c", runtime / "rk4.c", folder / f"{robot}_fd.c", folder / f"{robot}_step.c"]
    program = tmp_path / "bitwise"
    built = subprocess.run([compiler, *host.DEFAULT_CFLAGS, f"-I{runtime}", f"-I{folder}", *map(str, sources),
                            "-lm", "-o", str(program)], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    done = subprocess.run([str(program)], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "0"


def test_a_planted_change_of_the_step_is_seen_bit_for_bit(tmp_path):
    """The comparison can fail: the same program with the 6 of h / 6 moved by one ulp in
    the generated source reports differing samples."""
    folder = REPO / "generated" / "planar2"
    text = (folder / "planar2_step.c").read_text()
    sixth = "a02=((casadi_real)6.);"
    assert sixth in text, "the step divides h by 6 as rk4.c does"
    (tmp_path / "planar2_step.c").write_text(text.replace(sixth, "a02=((casadi_real)6.0000000000000009);", 1))
    (tmp_path / "main.c").write_text(BITWISE_MAIN.replace("ROBOT_NQ_MACRO", "PLANAR2_NQ").replace("ROBOT", "planar2"))
    runtime = host.runtime_dir()
    program = tmp_path / "bitwise"
    subprocess.run(["gcc", *host.DEFAULT_CFLAGS, f"-I{runtime}", f"-I{folder}", str(tmp_path / "main.c"),
                    str(runtime / "rk4.c"), str(folder / "planar2_fd.c"), str(tmp_path / "planar2_step.c"), "-lm",
                    "-o", str(program)], check=True)
    assert int(subprocess.run([str(program)], capture_output=True, text=True, check=True).stdout) > 0


@pytest.mark.parametrize("robot", ["ur5", "stanford"])
def test_step_jacobian_agrees_with_central_differences_of_the_step(robot):
    """The compiled step_jacobian against central differences of the compiled step, at
    seeded states and step lengths, to FD_TOLERANCE (relative to the larger of J and x+)."""
    from conftest import arm_spec

    from ctgen.build.cache import cached_generation

    robot_spec = arm_spec(robot) if robot == "ur5" else spec.load(robot)
    folder, _ = cached_generation(robot_spec)
    lib = host.load_library(folder, robot_spec.name, ("step", "step_jacobian"))
    n = robot_spec.nq
    rng = np.random.default_rng(11)
    for _ in range(10):
        q, dq, tau = rng.uniform(-2, 2, n), rng.uniform(-2, 2, n), rng.uniform(-20, 20, n)
        h = float(rng.uniform(1e-3, 2e-2))

        def step(x, torque):
            return np.concatenate([np.ravel(v) for v in lib["step"](x[:n], x[n:], torque, h)])

        x = np.concatenate([q, dq])
        d_x, d_tau = lib["step_jacobian"](q, dq, tau, h)
        value = step(x, tau)
        assert derivative_error(d_x, central_difference(lambda y: step(y, tau), x), value) < FD_TOLERANCE
        assert derivative_error(d_tau, central_difference(lambda t: step(x, t), tau), value) < FD_TOLERANCE
        assert np.abs(d_x - np.eye(2 * n)).max() > 1e-4  # a step, not the identity


def test_the_header_documents_the_step_and_its_jacobian():
    code = pipeline.generate(spec.load("planar2"))
    step, jacobian = code.function("step"), code.function("step_jacobian")
    assert [p.name for p in step.inputs] == ["q", "dq", "tau", "h"]
    assert [(p.name, p.rows, p.cols) for p in jacobian.outputs] == [("dx_next_dx", 4, 4), ("dx_next_dtau", 4, 2)]
    header = code.files["planar2.h"]
    assert "bit for bit" in header and "chain rule through the four RK4 stages" in header


def test_with_symbolic_parameters_the_step_and_its_jacobian_take_p():
    """planar2 with p and the model-error scales: at the nominal p the step and its
    Jacobian are the compiled-in ones; a heavier link changes both."""
    plain = {f.quantity: f.function for f in pipeline.lower_functions(spec.load("planar2")).functions}
    options = pipeline.GenerationOptions(symbolic_parameters=True, model_error=True)
    lowered = pipeline.lower_functions(spec.load("planar2"), options)
    with_p = {f.quantity: f.function for f in lowered.functions}
    p = np.array(lowered.model.parameter_nominal, float)
    args = (np.array([0.3, -0.4]), np.array([1.0, 0.5]), np.array([5.0, -2.0]), 0.01)
    for quantity in ("step", "step_jacobian"):
        assert with_p[quantity].n_in() == 5 and with_p[quantity].name_in(4) == "p"
        for a, b in zip(plain[quantity](*args), with_p[quantity](*args, p)):
            np.testing.assert_allclose(np.array(b), np.array(a), rtol=1e-14, atol=1e-14)
    heavier = p.copy()
    heavier[lowered.model.parameter_names.index("m2")] *= 2
    assert np.abs(np.array(with_p["step_jacobian"](*args, heavier)[1]) -
                  np.array(plain["step_jacobian"](*args)[1])).max() > 1e-6
