"""The region analysis of real arms: the plant/controller linearisation against central
differences of the nonlinear closed loop, the exact interval against Pinocchio, the command."""

from __future__ import annotations

import json
import subprocess
import sys

import casadi as ca
import numpy as np
import pytest
from conftest import PANDA, UR5, assert_input_error, ctgen_env, robot_data

from ctgen import spec
from ctgen.codegen.pipeline import GenerationOptions, symbolic_model
from ctgen.robustness import distributed, region, sweep
from ctgen.spec import uncertain

# Central differences of step 1e-6 on a loop of norm ~1e3: truncation ~1e-9, rounding ~1e-7.
FD_STEP = 1e-6
FD_TOLERANCE = 1e-5
# Two bisections of the same crossing to 2^-40 of 20 kg (ctgen's) and 2^-50 (the test's):
# they agree to the coarser, plus the rounding of two implementations' eigenvalues.
CROSSING_TOLERANCE = 1e-6
KP, KV = 100.0, 20.0
PUMA_UNCERTAIN = ("payload.mass=0:10", "payload.com=0:0.2", "q2.viscous=0:2", "q3.mass=2:8")


@pytest.fixture(scope="module")
def puma():
    model = uncertain.resolve(spec.load("puma560"), [uncertain.parse_option(t) for t in PUMA_UNCERTAIN])
    return model, sweep.load(sweep.analysis_library(model.spec))


def _closed_loop(model):
    """qdd of the nonlinear closed loop, and M, from the model's M and N (no derivatives)."""
    sx = symbolic_model(model.spec, GenerationOptions(symbolic_parameters=True))
    M = ca.Function("M", [sx.q, sx.p], [sx.M])
    N = ca.Function("N", [sx.q, sx.dq, sx.p], [sx.N])

    def qdd(q, dq, qr, dqr, ddqr, p, pc):
        tau = np.asarray(M(q, pc)) @ (ddqr + KV * (dqr - dq) + KP * (qr - q)) + np.asarray(N(q, dq, pc)).ravel()
        return np.linalg.solve(np.asarray(M(q, p)), tau - np.asarray(N(q, dq, p)).ravel())

    return qdd, lambda q, p: np.asarray(M(q, p))


def test_linearisation_is_the_central_difference_of_the_nonlinear_loop(puma):
    """A2 = d(qdd)/d(dq) exactly; A1 = d(qdd)/dq less the term the paper leaves out,
    (d M^-1/dq) r0 with r0 = (M_C - M) ddqr + N_C - N, both by central differences."""
    model, evaluator = puma
    qdd, inertia = _closed_loop(model)
    rng = np.random.default_rng(3)
    n, low = 6, np.array([u.low for u in model.uncertain])
    high = np.array([u.high for u in model.uncertain])
    for _ in range(3):
        q, dq, ddq = rng.uniform(-2, 2, n), rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        p, pc = model.plant_parameters(rng.uniform(low, high)), model.nominal_p
        A1, A2 = evaluator(q, dq, ddq, p[None], np.full(n, KP), np.full(n, KV), pc)
        r0 = inertia(q, p) @ (qdd(q, dq, q, dq, ddq, p, pc) - ddq)  # = tau - N - M ddqr at e = 0
        fd1, fd2 = np.zeros((n, n)), np.zeros((n, n))
        for j in range(n):
            h = np.zeros(n)
            h[j] = FD_STEP
            full = (qdd(q + h, dq, q, dq, ddq, p, pc) - qdd(q - h, dq, q, dq, ddq, p, pc)) / (2 * FD_STEP)
            left_out = (np.linalg.solve(inertia(q + h, p), r0) - np.linalg.solve(inertia(q - h, p), r0)) / (2 * FD_STEP)
            fd1[:, j] = full - left_out
            fd2[:, j] = (qdd(q, dq + h, q, dq, ddq, p, pc) - qdd(q, dq - h, q, dq, ddq, p, pc)) / (2 * FD_STEP)
        np.testing.assert_allclose(A1[0], fd1, atol=FD_TOLERANCE * KP)
        np.testing.assert_allclose(A2[0], fd2, atol=FD_TOLERANCE * KP)


def test_nominal_plant_is_the_decoupled_loop(puma):
    # hand: p = pc gives A1 = -Kp, A2 = -Kv, the double pole -kv/2 and radii 0
    model, evaluator = puma
    loop = region.Loop.of(np.full(6, KP), np.full(6, KV), model.nominal_p)
    x = np.random.default_rng(1).uniform(-1, 1, (5, 18))
    m = region.margins(evaluator, loop, x, np.tile(model.nominal_p, (5, 1)))
    # a defective double eigenvalue moves by ~sqrt(rounding) = 1e-8 relative
    np.testing.assert_allclose(m[:, 0], -KV / 2, atol=1e-5)
    np.testing.assert_allclose(m[:, 1:], -np.array([10.0, 10 * (np.sqrt(2) - 1)]) * np.ones((5, 1)), atol=1e-9)


def _pinocchio_crossing(path: str, arm, point: dict, high: float) -> float:
    """The first payload mass (kg) at which the loop at ``point`` loses stability, from
    Pinocchio's crba and computeRNEADerivatives on the URDF with the payload appended."""
    import pinocchio as pin

    from ctgen.verify import pinocchio_reference as ref

    base = ref.model_from_urdf(path, arm, {})
    n = base.nv
    q, dq, ddq = (np.array(point[k]) for k in ("q", "dq", "ddqr"))

    def margin(mass):
        plant = ref.model_from_urdf(path, arm, {})
        plant.appendBodyToJoint(plant.getJointId(arm.joints[-1].name),
                                pin.Inertia(mass, np.zeros(3), np.zeros((3, 3))), pin.SE3.Identity())
        terms = []
        for model in (base, plant):
            reference = ref.PinocchioReference(model)
            pin.computeRNEADerivatives(model, reference.data, reference.config(q), dq, ddq)
            terms.append((reference.data.dtau_dq.copy(), reference.data.dtau_dv.copy(), reference.M(q)))
        (cq, cv, MC), (pq, pv, MP) = terms
        F = np.zeros((2 * n, 2 * n))
        F[0::2, 1::2] = np.eye(n)
        F[1::2, 0::2] = np.linalg.solve(MP, cq - pq - MC * KP)  # d(rnea_C - rnea_P)/dq - M_C Kp
        F[1::2, 1::2] = np.linalg.solve(MP, cv - pv - MC * KV)
        return np.linalg.eigvals(F).real.max()

    masses = np.linspace(0, high, 41)
    first = next(i for i, m in enumerate(masses) if margin(m) >= -region.EXACT_MARGIN)
    good, bad = masses[first - 1], masses[first]
    for _ in range(50):
        middle = (good + bad) / 2
        good, bad = (good, middle) if margin(middle) >= -region.EXACT_MARGIN else (middle, bad)
    return bad


def _payload_interval(arm, samples: int):
    model = uncertain.resolve(arm, [uncertain.parse_option("payload.mass=0:20")])
    image = sweep.analysis_library(model.spec)
    loop = region.Loop.of(np.full(arm.nq, KP), np.full(arm.nq, KV), model.nominal_p)
    with distributed.Runner(image) as runner:
        return region.analyse(model, loop, region.make_region(model.spec), samples, 1, runner)


def _check_against_pinocchio(path: str, arm, result: dict):
    exact = result["uncertain"]["payload.mass"]["exact"]
    bound = exact["interval"][1]
    # stable down to no payload: the range's end, flagged
    assert exact["holds_to_range_end"] == [True, False] and exact["interval"][0] == 0.0
    assert _pinocchio_crossing(path, arm, exact["worst_point"], 20.0) == pytest.approx(bound, abs=CROSSING_TOLERANCE)
    # and no sample point crosses earlier by Pinocchio's reckoning (the reported point is the worst found)
    x = region.make_region(arm).sample(4, 7)
    for row in x:
        point = dict(zip(("q", "dq", "ddqr"), np.split(row, 3)))
        try:
            assert _pinocchio_crossing(path, arm, point, 20.0) >= bound - CROSSING_TOLERANCE
        except StopIteration:  # stable up to 20 kg at this point
            pass


def test_ur5_payload_interval_against_pinocchio():
    path = robot_data(UR5)
    arm = spec.load(path)
    _check_against_pinocchio(path, arm, _payload_interval(arm, 128))


@pytest.mark.slow
def test_panda_payload_interval_against_pinocchio():
    path = robot_data(PANDA)
    arm = spec.load(path, selection=spec.ChainSelection(tip="panda_hand"))
    _check_against_pinocchio(path, arm, _payload_interval(arm, 128))


def test_command_writes_the_documented_json(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "robustness", "puma560", "--uncertain", "payload.mass=0:10",
                           "--uncertain", "q2.viscous=0:1", "--samples", "64", "--json", "out.json"],
                          cwd=tmp_path, capture_output=True, text=True, env=ctgen_env(), check=False)
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "out.json").read_text())
    for name, (low, high) in (("payload.mass", (0, 10)), ("q2.viscous", (0, 1))):
        for method in region.METHODS:
            entry = data["uncertain"][name][method]
            (lo, hi), (lo_end, hi_end) = entry["interval"], entry["holds_to_range_end"]
            # interval ends are numbers (the range's end where a side holds out to it, flagged:
            # it was null)
            assert lo_end and lo == low and low < hi <= high and (hi == high or not hi_end)
            assert set(entry["worst_point"]) == {"q", "dq", "ddqr"} and len(entry["worst_point"]["q"]) == 6
    exact, rigorous = (data["uncertain"]["payload.mass"][m]["interval"][1] for m in ("exact", "rigorous"))
    assert rigorous < exact  # the rigorous region is conservative
    box = data["box"]["exact"]
    assert set(box["intervals"]) == set(box["holds_to_range_end"]) == {"payload.mass", "q2.viscous"}
    assert 0 < box["scale"] <= 1 and isinstance(box["holds_at_every_vertex"], bool)
    assert "payload.mass (kg)" in done.stdout and "per minute" in done.stdout
    # the Python API is the same analysis
    import ctgen

    api = ctgen.load("puma560").robustness_region(("payload.mass=0:10", "q2.viscous=0:1"), samples=64)
    assert api.data["uncertain"] == data["uncertain"] and api.text().startswith("ctgen robustness puma560")


@pytest.mark.parametrize("options, message", [
    (["--uncertain", "nosuch=0:1"], "not a spec parameter"),
    (["--uncertain", "payload.mass"], "NAME=LO:HI"),
    (["--region", "q9=0:1"], "no joint named"),
    (["--analysis", "egeland", "--uncertain", "payload.mass=0:1"], "region analysis"),
])
def test_bad_options_are_one_line_exit_2(options, message, tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "robustness", "puma560", *options, "--json", "x.json"],
                          cwd=tmp_path, capture_output=True, text=True, env=ctgen_env(), check=False)
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and message in done.stderr, done.stderr
    assert not (tmp_path / "x.json").exists()


def test_a_box_holding_a_plant_without_a_linearisation_is_one_line(tmp_path, capsys):
    """planar2 without its first mass has a singular M(q) stretched out or folded (a
    LinAlgError on NaN from deep in the ray search before): one line naming the plant and q."""
    out = tmp_path / "region.json"
    assert_input_error(["robustness", "planar2", "--uncertain", "theta1.mass=0:2", "--json", str(out)], capsys,
                       "--uncertain: with theta1.mass = 0 the plant's linearised loop is not finite at q = [", out)
