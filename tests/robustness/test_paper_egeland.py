"""Every numerical claim of Egeland (1986) section 5 next to what ctgen computes (README table).

Each test states the paper's number, ctgen's number and an independent reference for
ctgen's (hand-worked closed forms, the paper's own equations typed into numpy); where
the paper does not reproduce, the test pins down by how much, so that the README's
table cannot silently go stale.
"""

from __future__ import annotations

import numpy as np
import pytest
import reference_egeland3 as paper

from ctgen import spec
from ctgen.robustness import egeland

POINT = np.radians([0.0, 60.0, -60.0])


def _analysis(robot):
    settings = egeland.make_settings(3, [100.0], [20.0], velocity_bound=1.0, velocity_grid=5,
                                        angle_step=1.0, ratio="derived")
    return egeland.analyse(spec.load(robot), settings, ((0, 0),), ((1, 2), (2, 1)))


@pytest.fixture(scope="module")
def printed():
    return _analysis("egeland3")


@pytest.fixture(scope="module")
def corrected():
    return _analysis("egeland3c")


def test_nominal_eigenvalues_are_minus_ten(printed):
    # paper: sigma_1 = sigma_2 = -10 for G = [-100 I | -20 I]  -- reproduces
    assert printed["nominal_eigenvalues"][0] == [[-10.0, 0.0], [-10.0, 0.0]]


def test_mc_entries_at_the_point(printed, corrected):
    # paper: M_C = [[21.7 alpha, 0, 0], [0, 32.77, 10.7 beta], [0, 10.7 beta, 6.7]]
    M_printed, M_corrected = np.array(printed["inertia_error"]["M"]), np.array(corrected["inertia_error"]["M"])
    np.testing.assert_allclose(M_printed, paper.inertia(POINT), rtol=1e-12)
    np.testing.assert_allclose(M_corrected, paper.inertia(POINT, corrected=True), rtol=1e-12)
    # 32.77, 10.7, 6.7 reproduce to the printed digits (both models)
    assert round(M_printed[1, 1], 2) == 32.77
    assert round(M_printed[1, 2], 1) == 10.7 and round(M_printed[2, 2], 1) == 6.7
    # 21.7 does not: the printed eq (46) gives 17.195, the corrected one 21.195 (= 21.2)
    assert M_printed[0, 0] == pytest.approx(17.195) and M_corrected[0, 0] == pytest.approx(21.195)


def test_alpha_matrices(printed):
    # paper: A1 - G1 = 100 (alpha - 1), A2 - G2 = 20 (alpha - 1) in entry (1,1)
    # hand: A1 = M^-1 M_C G1 = -100 alpha, so A1 - G1 = -100 (alpha - 1): the paper's sign is flipped
    alpha = printed["inertia_error"]["alpha"]
    assert alpha["A1_minus_G1_per_unit"][0][0] == pytest.approx(-100.0)
    assert alpha["A2_minus_G2_per_unit"][0][0] == pytest.approx(-20.0)


def test_beta_matrices_reproduce_up_to_sign_and_a_few_percent(printed):
    # paper, slopes in beta (A1 - G1 with "210 - 110 beta" and "200 - 100 beta" on the diagonal,
    # which are 100 + (1 - beta) 110 and 100 + (1 - beta) 100: at beta = 1 they would have to be 0)
    paper_A1 = np.array([[-110.0, 67.0], [320.0, -100.0]])
    paper_A2 = np.array([[-22.0, 13.4], [64.0, -1.0]])  # "1 - beta" in entry (3,3): a factor lost
    beta = printed["inertia_error"]["beta"]
    ours_A1 = -np.array(beta["A1_minus_G1_per_unit"])[1:, 1:]  # the paper's sign
    ours_A2 = -np.array(beta["A2_minus_G2_per_unit"])[1:, 1:]
    np.testing.assert_allclose(ours_A1, [[-108.71, 67.96], [333.87, -108.71]], atol=0.01)
    np.testing.assert_allclose(ours_A2, [[-21.74, 13.59], [66.77, -21.74]], atol=0.01)
    agreement_A1 = np.abs(ours_A1 / paper_A1 - 1)
    agreement_A2 = np.abs(ours_A2 / paper_A2 - 1)
    assert agreement_A1.max() < 0.09 and np.sort(agreement_A1.ravel())[-2] < 0.05
    assert np.sort(agreement_A2.ravel())[-2] < 0.05 and agreement_A2[1, 1] > 10  # the lost factor 22


def test_beta_range(printed):
    # paper: 0.85 < beta < 1.15 from r_i < 10. ctgen: 0.899 < beta < 1.101 (closed form in
    # tests/robustness/test_robustness.py); even the paper's own matrices give 1 -+ 10/95.7 -- does not reproduce
    low, high = printed["inertia_error"]["beta"]["radius"]
    assert low == pytest.approx(0.89896, abs=1e-4) and high == pytest.approx(1.10104, abs=1e-4)
    paper_rows = np.sqrt(np.array([[110.0, 67.0], [320.0, 100.0]]) ** 2 / 100
                         + np.array([[22.0, 13.4], [64.0, 22.0]]) ** 2).sum(axis=1)
    assert 10 / paper_rows.max() == pytest.approx(0.1045, abs=1e-3)


def test_alpha_range(printed):
    # paper: 0.5 < alpha < 2. ctgen: 1 -+ 10/sqrt(500) = 0.553..1.447 -- does not reproduce; the exact
    # eigenvalues are stable for every alpha > 0
    low, high = printed["inertia_error"]["alpha"]["radius"]
    assert (low, high) == pytest.approx((1 - 10 / np.sqrt(500), 1 + 10 / np.sqrt(500)), abs=1e-9)
    assert printed["inertia_error"]["alpha"]["exact"][1] is None


def test_compensation_error_radii(printed, corrected):
    # paper: largest radius 3.0 with link 3 horizontal (30..150 deg), 3.0 for q2 = 90 and
    # q2 + q3 in -60..20 deg, rising to 9.0 at 60 deg. ctgen's worst-case radii are larger:
    horizontal = [d["compensation_error"]["sweeps"]["last_link_horizontal"]["max_radius"] for d in (printed, corrected)]
    vertical = [d["compensation_error"]["sweeps"]["second_link_vertical"]["max_radius"] for d in (printed, corrected)]
    assert horizontal == pytest.approx([10.71, 13.82], abs=0.01)
    assert vertical == pytest.approx([11.58, 11.58], abs=0.01)
    # but the paper's conclusion holds: with Delta n = n every exact eigenvalue stays in Re < 0
    for d in (printed, corrected):
        for sweep in d["compensation_error"]["sweeps"].values():
            assert sweep["exact_test"] and max(sweep["max_real_eigenvalue"]) < -4
