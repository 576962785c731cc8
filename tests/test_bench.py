"""``ctgen bench``: figures are printed for every function (no timing is asserted)."""

from __future__ import annotations

from gen import bench, validate


def test_bench_times_every_function_and_the_book_law(planar2_spec, planar2_dir):
    report = bench.run(planar2_spec, calls=2000, generated_dir=planar2_dir)
    names = {f"planar2_{q}" for q in validate.QUANTITIES}
    assert set(report.ns_per_call) == names
    assert all(ns > 0 for ns in report.ns_per_call.values())
    assert report.instructions["planar2_ct_pd"] > 0
    # the hand-written law and the generated one compute the same torque at the bench state
    assert report.book_ns is not None and report.book_ns > 0
    assert report.book_difference < 1e-12
    table = report.table()
    assert "generated ct_pd time / hand-written book law time" in table


def test_bench_of_another_robot_has_no_book_row(tmp_path):
    from gen import pipeline, spec

    renamed = spec.load("planar2", name="other2")
    assert not bench.is_book_planar2(spec.parse(b'name = "x"\ngravity = [0, 0, -9.8]\n[[joints]]\n'
                                                b'type = "revolute"\ndh = {a = 1, alpha = 0, d = 0, theta = 0}\n'
                                                b'mass = 1\n', "x.toml"))
    pipeline.generated_sources(renamed, "planar2").write(tmp_path)
    report = bench.run(renamed, calls=500, generated_dir=tmp_path)
    assert "other2_ct_pd" in report.ns_per_call
