"""--monte-carlo: closed-loop runs in the C runtime against the linear verdict."""

from __future__ import annotations

import numpy as np
import pytest

from ctgen import spec
from ctgen.robustness import monte_carlo, region
from ctgen.spec import uncertain


def test_draws_start_at_the_far_and_near_vertices():
    model = uncertain.resolve(spec.load("puma560"), [uncertain.parse_option("payload.mass=0:3"),
                                                     uncertain.parse_option("q3.mass=4:5")])
    theta = monte_carlo.draws(model, 5, np.random.default_rng(0))
    np.testing.assert_array_equal(theta[:2], [[3.0, 4.0], [0.0, 5.0]])  # q3's nominal 4.8 is nearer 5
    assert np.all((theta[2:] >= [0, 4]) & (theta[2:] <= [3, 5]))


def test_reference_stays_in_the_region():
    box = region.Region(np.array([-1.0, 0.0]), np.array([1.0, 2.0]), np.array([0.5, 2.0]), np.array([1.0, 1.0]))
    omega, centre, amplitude, _ = monte_carlo.reference(box, np.random.default_rng(2))
    assert np.all(amplitude * omega <= box.velocity + 1e-12) and np.all(amplitude * omega**2 <= box.acceleration + 1e-12)
    assert np.all(centre - amplitude >= box.q_low) and np.all(centre + amplitude <= box.q_high)


@pytest.mark.slow
def test_runs_the_linear_analysis_calls_stable_stay_bounded():
    # payload.mass up to 1 kg is inside the Puma's exact interval (5.9 kg at 1 rad/s): every run
    # must be linearly stable along its reference, and none may diverge or grow
    done = region.study(spec.load("puma560"), [uncertain.parse_option("payload.mass=0:1")], np.full(6, 100.0),
                        np.full(6, 20.0), samples=64)
    check = monte_carlo.run(done.model, done.loop, done.region, done.result, 3, 1)
    assert check["agreement"] == 3
    assert all(r["linear"] == "stable" and r["nonlinear"] == "bounded" for r in check["runs"])
    assert all(0 < r["worst_error"] < np.pi for r in check["runs"])  # a model error: nonzero, finite


def test_the_reading_says_which_way_the_linear_test_erred():
    from ctgen.robustness.monte_carlo import reading

    def run(linear, nonlinear):
        return {"linear": linear, "nonlinear": nonlinear}

    assert reading([run("stable", "bounded")] * 4) == "the linearised test and the simulations agree in all 4 runs"
    text = reading([run("unstable", "bounded")] * 3 + [run("unstable", "diverged")])
    assert text.startswith("linearly unstable but bounded in 3 of 4 runs: the linearised test is conservative")
    assert "linearly stable but not bounded in 1 of 2 runs" in reading([run("stable", "growing"), run("stable", "bounded")])
