"""``ctgen bench``: figures are printed for every function (no timing is asserted)."""

from __future__ import annotations

import re
import sys

import pytest
from specs import ONE_JOINT

from ctgen import spec
from ctgen.bench import timing
from ctgen.verify import validate


def test_bench_times_every_function_and_the_book_law(planar2_spec, planar2_dir):
    report = timing.run(planar2_spec, calls=2000, generated_dir=planar2_dir, compare=False)
    regressors = ("regressor", "regressor_base", "regressor_sl", "regressor_sl_base", "slotine_li")
    names = {f"planar2_{q}" for q in (*validate.QUANTITIES, *validate.KINEMATICS, *regressors, *validate.DERIVATIVES)}
    assert set(report.ns_per_call) == names
    assert all(ns > 0 for ns in report.ns_per_call.values())
    assert report.instructions["planar2_ct_pd"] > 0
    assert all(report.source_bytes[n] > 0 and report.object_bytes[n] > 0 for n in names)
    # the hand-written law and the generated one compute the same torque at the bench state
    assert report.book_ns is not None and report.book_ns > 0
    assert report.book_generated_ns is not None and report.book_generated_ns > 0
    assert report.book_difference < 1e-12
    assert "generated ct_pd / hand-written book law" in report.table()
    assert re.search(r"slotine_li / ct_pd, time ratio = [0-9.]+ ", report.table())


def test_bench_compares_formulations_and_times_generation(planar2_spec, planar2_dir, monkeypatch):
    monkeypatch.setattr(timing, "pinocchio_prefix", lambda: None)  # the C++ build is minutes long
    report = timing.run(planar2_spec, calls=500, generated_dir=planar2_dir, load=lambda: spec.load("planar2"))
    assert report.formulation == "lagrange"
    assert set(report.other_formulation) == {"ct_pd", "id"} and report.other_formulation["ct_pd"][1] > 0
    times = report.generation
    assert 0 < times.simulate_functions < times.functions == len(report.instructions)
    assert all(s > 0 for s in (times.load, times.derive, times.emit, times.compile_simulate, times.compile_rest,
                               times.warm, times.command_start))
    table = report.table()
    assert "ct_pd (newton-euler)" in table
    assert re.search(r"spec to compiled C, everything simulate links \(\d+ of \d+ functions\): [0-9.]+ s = load "
                     r"[0-9.]+ \+ derive [0-9.]+ \+ emit [0-9.]+ \+ compile -O2 [0-9.]+ s \(\d+ jobs\)", table)
    assert "spec to compiled C, every function: " in table
    assert re.search(r"spec to compiled C with a warm cache \(load, cache lookup, the program simulate runs\): "
                     r"[0-9.]+ s; a ctgen simulate command adds [0-9.]+ s of Python's start and imports", table)
    assert "Pinocchio C++: not timed" in table


def test_bench_of_another_robot_has_no_book_row(tmp_path):
    from ctgen.codegen import pipeline

    arm = spec.parse(ONE_JOINT.encode(), "one.toml")
    assert not timing.is_book_planar2(arm)
    pipeline.generate(arm).write(tmp_path)
    report = timing.run(arm, calls=500, generated_dir=tmp_path, compare=False)
    assert "one_ct_pd" in report.ns_per_call and report.book_ns is None
    assert "one_regressor" in report.ns_per_call and "one_regressor_base" in report.ns_per_call


def test_bench_of_explicit_dynamics_has_no_regressor(tmp_path):
    """egeland3 has no bodies: ctgen_bench is built without the regressor cases."""
    robot = spec.load("egeland3")
    report = timing.run(robot, calls=200, compare=False)
    assert "egeland3_ct_pd" in report.ns_per_call and "egeland3_regressor" not in report.ns_per_call


def test_bench_reports_closed_loop_steps_in_both_plants(planar2_spec, monkeypatch):
    """Steps per second of the same loop in the C runtime and with MuJoCo as the plant,
    side by side; without the mujoco wheel, the row says why it is missing."""
    pytest.importorskip("mujoco")
    monkeypatch.setattr(timing, "RUNTIME_LOOP_STEPS", 2000)
    monkeypatch.setattr(timing, "MUJOCO_LOOP_STEPS", 50)
    report = timing.BenchReport("planar2", 1, "lagrange", {}, {})
    timing.closed_loop_figures(planar2_spec, report)
    assert set(report.closed_loop) == {"runtime", "mujoco", "mujoco physics"}
    assert all(rate > 0 for rate in report.closed_loop.values())
    rows = report.closed_loop_rows()
    assert "C runtime" in rows[0] and "C runtime / MuJoCo = " in rows[1]
    monkeypatch.setitem(sys.modules, "mujoco", None)
    missing = timing.BenchReport("planar2", 1, "lagrange", {}, {})
    timing.closed_loop_figures(planar2_spec, missing)
    assert set(missing.closed_loop) == {"runtime"}
    assert "pip install 'ctgen[mujoco]'" in missing.closed_loop_rows()[1]


def with_pinocchio_figures(report: timing.BenchReport) -> timing.BenchReport:
    """``report`` with Pinocchio's C++ figures filled in by hand, as pinocchio_figures would."""
    report.pinocchio_ns = {"rnea": 300.0, "crba": 250.0, "fk_J": 400.0, "regressor": 2000.0,
                           "rnea_derivatives": 3000.0, "aba_derivatives": 6000.0}
    report.pinocchio_difference, report.pinocchio_J00, report.generated_J00 = 1e-15, 0.5, 0.5
    report.pinocchio_derivative_differences = {"rnea_derivatives": 2e-15, "aba_derivatives": 3e-15}
    return report


def test_derivative_rows_put_the_generated_derivatives_beside_pinoccios_cpp():
    """One ratio line per derivative, after Pinocchio's other rows: generated / Pinocchio,
    both times, the inverse ratio and the difference of the dq partials."""
    ns = {f"two_{q}": t for q, t in (("ct_pd", 100.0), ("M", 50.0), ("fk", 40.0), ("J", 60.0), ("fk_J", 80.0),
                                      ("regressor", 500.0), ("id_derivatives", 750.0), ("fd_derivatives", 1500.0))}
    table = with_pinocchio_figures(timing.BenchReport("two", 100, "lagrange", ns, {})).table().splitlines()
    rows = [line for line in table if "_derivatives / Pinocchio " in line]
    assert rows == [
        "id_derivatives / Pinocchio computeRNEADerivatives, time ratio = 0.25 (750.0 / 3000.0 ns; Pinocchio / "
        "generated = 4.00; same q and dq; dtau_dq differs by 2.0e-15 relative)",
        "fd_derivatives / Pinocchio computeABADerivatives, time ratio = 0.25 (1500.0 / 6000.0 ns; Pinocchio / "
        "generated = 4.00; same q and dq; ddq_dq differs by 3.0e-15 relative)"]
    assert table.index(rows[0]) > max(i for i, line in enumerate(table) if "computeJointTorqueRegressor" in line)
    # code without the derivatives (generated before them) has no such rows
    older = {k: v for k, v in ns.items() if "derivatives" not in k}
    table = with_pinocchio_figures(timing.BenchReport("two", 100, "lagrange", older, {})).table()
    assert "_derivatives / Pinocchio" not in table and "Pinocchio computeJointTorqueRegressor" in table


@pytest.mark.slow
@pytest.mark.skipif(timing.pinocchio_prefix() is None,
                    reason="needs the pin wheel's C++ build dependencies (the bench extra: cmeel-eigen, urdfdom headers)")
def test_bench_times_pinocchios_cpp_derivatives_beside_the_generated(planar2_spec, planar2_dir):
    """runtime_c/pinocchio_bench (built once into the build cache, about 2 minutes) times
    computeRNEADerivatives and computeABADerivatives; their dq partials are the generated
    ones at the same point, and the ratio lines come out."""
    report = timing.run(planar2_spec, calls=300, generated_dir=planar2_dir)
    assert {"rnea", "crba", "fk_J", "regressor", "rnea_derivatives", "aba_derivatives"} <= set(report.pinocchio_ns)
    assert all(ns > 0 for ns in report.pinocchio_ns.values())
    assert set(report.pinocchio_derivative_differences) == {"rnea_derivatives", "aba_derivatives"}
    assert all(d < 1e-12 for d in report.pinocchio_derivative_differences.values())
    table = report.table()
    for ours, theirs, partial in (("id", "RNEA", "dtau_dq"), ("fd", "ABA", "ddq_dq")):
        assert re.search(rf"{ours}_derivatives / Pinocchio compute{theirs}Derivatives, time ratio = [0-9.]+ "
                         rf"\([0-9.]+ / [0-9.]+ ns; Pinocchio / generated = [0-9.]+; same q and dq; {partial} "
                         r"differs by [0-9.e+-]+ relative\)", table), table


def test_bench_compiles_with_the_flags_of_every_other_build():
    """ctgen_bench links the very objects validate and simulate compiled: the same flags,
    in the same order, are the same cache keys."""
    from ctgen.build import host

    assert host.generated_object_flags({"CFLAGS": timing.BENCH_CFLAGS}) == host.OBJECT_FLAGS
    assert host.generated_object_flags({}) == host.OBJECT_FLAGS
