"""ctgen robustness: stability ranges against closed forms, eigenvalues against numpy on the C's F."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from conftest import ctgen_env, own_model_loop
from specs import planar2_with, replaced

from ctgen import spec
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.robustness import egeland

# Boundaries are bisected to 2^-60 of a bracket of width <= 5e-4: far below this.
BOUNDARY_TOLERANCE = 1e-9
# The paper's M at q2 = 60, q3 = -60 deg, worked by hand from eq (45): C3 = 1/2.
M22, M23, M33 = 18.1 + 8.0 + 6.67, 4.0 + 6.67, 6.67


def _settings(n, grid=2, step=30.0):
    return egeland.make_settings(n, [100.0], [20.0], velocity_bound=1.0, velocity_grid=grid,
                                    angle_step=step, ratio="derived")


@pytest.fixture(scope="module")
def egeland3c_result():
    s = spec.load("egeland3c")
    settings = _settings(3)
    return egeland.analyse(s, settings, ((0, 0),), ((1, 2), (2, 1))), s, settings


def test_alpha_ranges_against_closed_forms(egeland3c_result):
    result, _, _ = egeland3c_result
    alpha = result["inertia_error"]["alpha"]
    # hand: r1 = |alpha - 1| (kp + kv^2)^(1/2) = |alpha - 1| sqrt(500)
    half = 10 / np.sqrt(500)
    np.testing.assert_allclose(alpha["radius"], [1 - half, 1 + half], atol=BOUNDARY_TOLERANCE)
    # hand: the rigorous test is r1 < beta(B) = 10 (sqrt 2 - 1)
    half = 10 * (np.sqrt(2) - 1) / np.sqrt(500)
    np.testing.assert_allclose(alpha["rigorous"], [1 - half, 1 + half], atol=BOUNDARY_TOLERANCE)
    # hand: block 1 is lambda^2 + 20 alpha lambda + 100 alpha, stable exactly for alpha > 0
    assert alpha["exact"][0] == pytest.approx(0.0, abs=1e-6) and alpha["exact"][1] is None


def test_beta_ranges_against_closed_forms(egeland3c_result):
    result, _, _ = egeland3c_result
    beta = result["inertia_error"]["beta"]
    # hand: with Delta n = 0, A1 - G1 = -kp (K - I), A2 - G2 = -kv (K - I), K - I = M^-1 (M_C - M),
    # which per unit of (beta - 1) is M^-1 [[0, M23], [M23, 0]] on the lower block
    lower = np.array([[M22, M23], [M23, M33]])
    per_unit = np.linalg.solve(lower, np.array([[0, M23], [M23, 0]]))
    rows = np.sqrt((100 * per_unit) ** 2 / 100 + (20 * per_unit) ** 2).sum(axis=1)
    half = 10 / rows.max()
    np.testing.assert_allclose(beta["radius"], [1 - half, 1 + half], atol=1e-6)
    np.testing.assert_allclose(beta["A1_minus_G1_per_unit"][1][1:], -100 * per_unit[0], rtol=1e-6)
    # hand: K = M^-1 M_C is similar to a symmetric matrix, so the loop (lambda^2 + kv mu lambda
    # + kp mu per eigenvalue mu of K) is stable exactly while M_C is positive definite
    edge = np.sqrt(M22 * M33) / M23
    np.testing.assert_allclose(beta["exact"], [-edge, edge], atol=1e-6)


def test_exact_eigenvalues_are_numpys_eigenvalues_of_the_generated_F(egeland3c_result):
    result, s, settings = egeland3c_result
    library = host.load_library(cached_generation(s)[0], s.name, ("lin_F",))
    box = egeland.velocity_box(3, settings.velocity_bound, settings.velocity_grid)
    expected = []
    for dq in box:
        F = library["lin_F"](settings.point, dq, np.zeros(3), settings.kp, settings.kv, np.ones((3, 3)),
                             np.zeros(3))[0]
        expected.extend(np.linalg.eigvals(F))
    got = np.array([complex(*z) for z in result["compensation_error"]["point"]["eigenvalues"]])
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(np.array(expected)), atol=1e-9)
    assert result["compensation_error"]["point"]["all_eigenvalues_in_rigorous_region"]


def test_json_has_the_documented_fields(egeland3c_result):
    result, _, settings = egeland3c_result
    inertia = result["inertia_error"]
    np.testing.assert_allclose(inertia["point"], np.radians([0, 60, -60]))
    for name in ("alpha", "beta"):
        assert {"radius", "rigorous", "exact"} <= set(inertia[name])
    sweep = result["compensation_error"]["sweeps"]["last_link_horizontal"]
    assert sweep["angle_deg"] == [30.0, 60.0, 90.0, 120.0, 150.0]
    assert np.array(sweep["radius"]).shape == (5, 3)
    json.dumps(result)  # every number is plain JSON


@pytest.mark.parametrize("robot", ["egeland3", "planar2"])
def test_command_writes_json_and_figures(robot, tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "robustness", robot, "--analysis", "egeland", "--json",
                           "out.json", "--plot", "out",
                           "--velocity-grid", "2", "--angle-step", "30"], cwd=tmp_path, capture_output=True,
                          text=True, env=ctgen_env())
    assert done.returncode == 0, done.stderr
    data = json.loads((tmp_path / "out.json").read_text())
    assert data["robot"] == robot and "points per minute" in done.stdout
    pngs = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert pngs == ["fig2_radius_link_horizontal.png", "fig3_inclusion_region.png", "fig4_radius_link_vertical.png"]
    assert all((tmp_path / "out" / p).read_bytes()[:4] == b"\x89PNG" for p in pngs)


@pytest.mark.parametrize("options", [["--kp", "-100"], ["--point", "1,2"], ["--velocity-grid", "1"]])
def test_bad_options_are_one_line_exit_2(options, tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "robustness", "egeland3", *options, "--json", "x.json"],
                          cwd=tmp_path, capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 2 and done.stderr.count("\n") == 1 and "Traceback" not in done.stderr
    assert not (tmp_path / "x.json").exists()


def test_interval_side_bisects_a_known_boundary():
    assert egeland.interval_side(lambda s: s < 1.2345, +1.0) == pytest.approx(1.2345, abs=BOUNDARY_TOLERANCE)
    assert egeland.interval_side(lambda s: s > -3.5, -1.0) == pytest.approx(-3.5, abs=BOUNDARY_TOLERANCE)
    assert egeland.interval_side(lambda s: np.ones_like(s, dtype=bool), +1.0) is None


def test_second_spec_as_the_controller_model_equals_controller_parameters(tmp_path):
    """Two routes to the same mismatch: planar2's controller believing m2 = 1.5 kg, once as a
    second spec (--controller-spec) and once as the controller's parameters pc."""
    heavy = tmp_path / "heavy.toml"
    text = replaced(planar2_with("m2 = 1.0", "m2 = 1.5"), 'name = "planar2"', 'name = "heavy"')
    heavy.write_text(text)
    evaluator = egeland.LoopEvaluator(spec.load("planar2"), spec.load(str(heavy)))
    f, s = own_model_loop("planar2", True)
    p = np.array([v for _, v in s.parameters])
    pc = p.copy()
    pc[[k for k, _ in s.parameters].index("m2")] = 1.5
    rng = np.random.default_rng(8)
    q, dq = rng.uniform(-2, 2, (4, 2)), rng.uniform(-1, 1, (4, 2))
    kp, kv = np.full(2, 100.0), np.full(2, 20.0)
    A1, A2 = evaluator.evaluate(q, dq, kp, kv, np.ones((2, 2)), np.array([1.0, 0.5]))
    for k in range(4):
        a1, a2, _ = (np.asarray(x) for x in f(q[k], dq[k], np.zeros(2), kp, kv, np.ones((2, 2)),
                                              np.array([1.0, 0.5]), pc, p))
        np.testing.assert_allclose(A1[k], a1, rtol=1e-12, atol=1e-10)
        np.testing.assert_allclose(A2[k], a2, rtol=1e-12, atol=1e-10)


def test_controller_spec_with_other_joints_is_exit_2(tmp_path):
    done = subprocess.run([sys.executable, "-m", "ctgen", "robustness", "egeland3c", "--controller-spec", "planar2"],
                          cwd=tmp_path, capture_output=True, text=True, env=ctgen_env())
    assert done.returncode == 2 and "2 joints, the plant 3" in done.stderr and done.stderr.count("\n") == 1
