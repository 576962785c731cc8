"""A fleet identified at once (``ctgen identify SPEC LOG.csv ...``, ctgen.identify.fleet):
nine UR5s simulated in the C runtime on one ``excite`` trajectory, torques with the
identification docs' noise, each carrying a 0.5 kg tool and viscous friction on every
joint; one has its elbow's friction tripled (worn), one carries 1 kg more. The report
names exactly those two, and a real ``dask scheduler`` with two ``dask worker`` processes
gives the threads' numbers bit for bit. Bad input is one line, nothing written."""

from __future__ import annotations

import contextlib
import io
import json
import os
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, UR5, arm_spec, assert_input_error, robot_data

from ctgen import commands, spec
from ctgen.identify import fleet

ARMS = 9
WORN, HEAVY = 2, 6  # the arms (indices) with a worn elbow and with 1 kg more
VISCOUS = 0.3  # N m s/rad, every joint of every arm (the spec has none)
WORN_JOINT = "elbow_joint"  # joint 3: its base parameter is fv3
WORN_FACTOR = 3.0
TOOL = (0.5, 0.0, 0.0, 0.05)  # kg, m along the last body's z axis (a payload the spec does not know)
EXTRA_MASS = 1.0  # kg on the heavy arm's tool
DURATION = 5.0  # s of log per arm, one period of the trajectory
#: The identification docs' noise (their UR5 example): on the logged positions (rad) and
#: torques (N m), which the controller sees too.
NOISE = {"noise.q": [1e-4], "noise.tau": [0.05], "noise.feedback": True}
CUTOFF = "10"  # Hz, as the docs' UR5 example: the controller's own frequencies pass
PLANAR2_LOG = REPO / "docs" / "examples" / "planar2_log.csv"


def _arm_fields(k: int, trajectory: Path) -> dict:
    """The plant of arm ``k``: the fleet's friction and tool, the worn elbow or the heavier
    tool where it is the worn or the heavy arm; its own noise seed."""
    from ctgen.spec.payload import Payload

    friction = {f"{joint.name}_fv": VISCOUS for joint in arm_spec("ur5").joints}
    if k == WORN:
        friction[f"{WORN_JOINT}_fv"] = WORN_FACTOR * VISCOUS
    tool = (TOOL[0] + (EXTRA_MASS if k == HEAVY else 0.0), *TOOL[1:])
    return {"reference.kind": "csv", "reference.file": str(trajectory), "timing.duration": DURATION,
            "timing.mode": "continuous", "plant.params": friction, "plant.payload": Payload.from_values(tool),
            **NOISE, "noise.seed": k + 1}


@pytest.fixture(scope="module")
def fleet_logs(tmp_path_factory):
    """The UR5's URDF and a folder of the nine arms' logs, ``ur5_<k>.csv``: ``ctgen
    excite``'s optimiser for a 5 s period, 2 iterations (condition number 85 from 717)."""
    from ctgen.identify import excitation
    from ctgen.simulate.closed_loop import simulate_spec
    from ctgen.simulate.options import from_fields

    folder = tmp_path_factory.mktemp("fleet")
    trajectory = folder.parent / "trajectory.csv"
    found = excitation.optimise(arm_spec("ur5"), excitation.Settings(period=DURATION, iterations=2))
    trajectory.write_text(excitation.csv_text(found, 0.001))
    for k in range(ARMS):
        result = simulate_spec(arm_spec("ur5"), from_fields(_arm_fields(k, trajectory)))
        (folder / f"ur5_{k}.csv").write_text(result.csv_text)
    return robot_data(UR5), folder


def _identify_fleet(argv: list, out: Path) -> dict:
    """``ctgen identify`` of ``argv`` writing into ``out``: the report's JSON, the written
    specs' texts by name, and what it printed."""
    out.mkdir()
    printed = io.StringIO()
    with contextlib.redirect_stdout(printed):
        assert commands.main(["identify", *argv, "--cutoff", CUTOFF, "--json", str(out / "fleet.json"),
                              "-o", str(out / "specs")]) == 0
    specs = {p.name: p.read_text() for p in sorted((out / "specs").iterdir())}
    return {"report": json.loads((out / "fleet.json").read_text()), "specs": specs, "printed": printed.getvalue()}


@pytest.fixture(scope="module")
def on_threads(fleet_logs, tmp_path_factory):
    """The fleet's folder identified on this process's threads (the default)."""
    urdf, folder = fleet_logs
    return _identify_fleet([urdf, str(folder)], tmp_path_factory.mktemp("threads") / "out")


def _outliers_by_log(report: dict) -> dict:
    out = {}
    for item in report["outliers"]:
        out.setdefault(item["log"], []).append(item["parameter"])
    return out


def test_the_report_names_exactly_the_worn_and_the_heavy_arm(on_threads):
    """The worn arm stands out by its fv3 alone, the heavy one by mass parameters and no
    friction; no other arm stands out (K = 5 combined standard deviations)."""
    report = on_threads["report"]
    named = _outliers_by_log(report)
    assert sorted(named) == [f"ur5_{WORN}.csv", f"ur5_{HEAVY}.csv"], named
    assert named[f"ur5_{WORN}.csv"] == ["fv3"]
    heavy = named[f"ur5_{HEAVY}.csv"]
    assert {"mz2R", "mz3R", "mz6"} <= set(heavy) and not any(p.startswith(("fv", "fc")) for p in heavy), heavy
    worn = next(log for log in report["logs"] if log["log"] == f"ur5_{WORN}.csv")
    fv3 = next(p for p in worn["base_parameters"] if p["name"] == "fv3")
    assert abs(fv3["value"] - WORN_FACTOR * VISCOUS) < 5 * fv3["std"], fv3
    median = {p["name"]: p["median"] for p in report["fleet"]["base_parameters"]}
    assert abs(median["fv3"] - VISCOUS) < 5 * fv3["std"] and report["fleet"]["outlier_sigma"] == fleet.OUTLIER_SIGMA
    assert all(set(item) == {"log", "parameter", "sigma"} and item["sigma"] > fleet.OUTLIER_SIGMA
               for item in report["outliers"])
    assert (f"2 of {ARMS} logs stand out: ur5_{WORN}.csv (1 base parameter), ur5_{HEAVY}.csv ({len(heavy)} base "
            "parameters)") in on_threads["printed"]


def test_every_log_gets_its_identified_spec(on_threads):
    """One ``<log stem>.toml`` per log; each loads, and the worn arm's elbow has its friction."""
    assert sorted(on_threads["specs"]) == sorted(f"ur5_{k}.toml" for k in range(ARMS))
    worn = on_threads["specs"][f"ur5_{WORN}.toml"]
    assert worn.splitlines()[0].startswith(f"# Written by ctgen identify --physical: ur5 identified from ur5_{WORN}.csv")


def test_the_written_specs_load_with_the_logs_friction(on_threads, tmp_path):
    for name, text in on_threads["specs"].items():
        path = tmp_path / name
        path.write_text(text)
        robot = spec.load(str(path))
        elbow = next(j for j in robot.joints if j.name == WORN_JOINT)
        expected = WORN_FACTOR * VISCOUS if name == f"ur5_{WORN}.toml" else VISCOUS
        assert abs(float(elbow.viscous) - expected) < 0.05, (name, elbow.viscous)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    from robustness.test_distributed import _dask_cluster

    yield from _dask_cluster(tmp_path_factory)


def test_two_dask_workers_give_the_threads_numbers_exactly(fleet_logs, on_threads, cluster, tmp_path):
    """``--scheduler`` of a real ``dask scheduler`` with two ``dask worker`` processes: the
    same report and the same specs, byte for byte; each worker loaded the shipped regressor
    once and built nothing (its private build cache was never made)."""
    from dask.distributed import Client

    urdf, folder = fleet_logs
    done = _identify_fleet([urdf, *map(str, sorted(folder.glob("*.csv"))), "--scheduler", cluster],
                           tmp_path / "out")
    assert done["report"] == on_threads["report"] and done["specs"] == on_threads["specs"]
    assert f"identified on Dask cluster at {cluster}" in done["printed"]
    with Client(cluster) as client:
        loaded = client.run(lambda: sorted(fleet._LOADED))
        caches = client.run(lambda: os.environ["CTGEN_CACHE"])
    assert len(loaded) == 2 and all(len(v) == 1 for v in loaded.values())
    assert all(not Path(c).exists() for c in caches.values())


# -- the statistics -----------------------------------------------------------------------


def test_the_spread_is_the_median_absolute_deviation_and_ignores_an_odd_arm():
    values = np.array([[1.0], [2.0], [3.0], [4.0], [100.0]])
    median, spread = fleet.robust_spread(values)
    assert median[0] == 3.0 and spread[0] == pytest.approx(fleet.MAD_TO_SIGMA * 1.0)
    deviation = fleet.deviations(values, np.full((5, 1), 0.0), median, spread)
    assert deviation[4, 0] == pytest.approx(97 / fleet.MAD_TO_SIGMA) and deviation[2, 0] == 0


def test_own_std_and_spread_combine():
    values, std = np.array([[0.0, 5.0]]), np.array([[3.0, 3.0]])
    deviation = fleet.deviations(values, std, np.array([0.0, 0.0]), np.array([4.0, 4.0]))
    assert deviation.tolist() == [[0.0, 1.0]]


def test_identical_noise_free_arms_meet_the_floor_not_a_division_by_zero():
    """Zero spread and zero std: the deviation is in SCALE_FLOOR units of the largest
    median, finite, and rounding-sized differences stay far below K."""
    values = np.array([[2.0, 0.0], [2.0, 0.0], [2.0 + 1e-15, 1e-16]])
    median, spread = fleet.robust_spread(values)
    with np.errstate(all="raise"):
        deviation = fleet.deviations(values, np.zeros_like(values), median, spread)
    assert np.all(np.isfinite(deviation)) and deviation.max() < 1e-3


def test_copies_of_one_log_are_a_fleet_without_outliers(tmp_path, capsys):
    """Three copies of the planar2 example log: the same numbers thrice, spread 0, nobody out."""
    for k in range(3):
        (tmp_path / f"arm{k}.csv").write_bytes(PLANAR2_LOG.read_bytes())
    out = tmp_path / "fleet.json"
    assert commands.main(["identify", "planar2", str(tmp_path), "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    report = json.loads(out.read_text())
    assert report["outliers"] == [] and "no log stands out" in printed
    assert [log["log"] for log in report["logs"]] == ["arm0.csv", "arm1.csv", "arm2.csv"]
    assert all(p["spread"] == 0 for p in report["fleet"]["base_parameters"])
    assert report["logs"][0]["base_parameters"] == report["logs"][2]["base_parameters"]


# -- bad input ----------------------------------------------------------------------------


def _planar2_logs(folder: Path, count: int) -> list[str]:
    paths = []
    for k in range(count):
        path = folder / f"arm{k}.csv"
        path.write_bytes(PLANAR2_LOG.read_bytes())
        paths.append(str(path))
    return paths


@pytest.mark.parametrize("extra, message", [
    (["--payload-only"], "--payload-only takes one log"),
    (["--validate", str(PLANAR2_LOG)], "--validate takes one log"),
    (["-o", "OUT/specs.toml"], "with several logs, a folder"),
    (["--scheduler", "http://x:1"], "is not tcp://HOST:PORT or tls://HOST:PORT"),
    (["--outlier-sigma", "0"], "--outlier-sigma"),
])
def test_fleet_options_that_cannot_be_used_are_one_line(tmp_path, capsys, extra, message):
    logs = _planar2_logs(tmp_path, 3)
    out = tmp_path / "fleet.json"
    extra = [e.replace("OUT", str(tmp_path)) for e in extra]
    assert_input_error(["identify", "planar2", *logs, *extra, "--json", str(out)], capsys, message, out)


def test_too_few_logs_and_twins_are_one_line(tmp_path, capsys):
    out = tmp_path / "fleet.json"
    logs = _planar2_logs(tmp_path, 2)
    assert_input_error(["identify", "planar2", *logs, "--json", str(out)], capsys, "a fleet needs at least 3", out)
    (tmp_path / "other").mkdir()
    twin = tmp_path / "other" / "arm0.csv"
    twin.write_bytes(PLANAR2_LOG.read_bytes())
    assert_input_error(["identify", "planar2", *logs, str(twin), "--json", str(out)], capsys,
                       "two logs named 'arm0'", out)
    (tmp_path / "empty").mkdir()
    assert_input_error(["identify", "planar2", str(tmp_path / "empty"), "--json", str(out)], capsys,
                       "a folder without *.csv files", out)


def test_fleet_options_with_one_log_are_one_line(tmp_path, capsys):
    out = tmp_path / "id.json"
    assert_input_error(["identify", "planar2", str(PLANAR2_LOG), "--workers", "2", "--json", str(out)], capsys,
                       "--workers belongs to a fleet", out)


def test_a_bad_log_of_a_fleet_is_named_and_nothing_is_written(tmp_path, capsys):
    """The third log has a torque that is no number: one line naming it, neither the
    report nor any spec written, the -o folder not made."""
    logs = _planar2_logs(tmp_path, 3)
    lines = Path(logs[2]).read_text().splitlines()
    lines[3] = ",".join(lines[3].split(",")[:-1] + ["x"])
    Path(logs[2]).write_text("\n".join(lines) + "\n")
    out = tmp_path / "fleet.json"
    assert_input_error(["identify", "planar2", *logs, "--json", str(out), "-o", str(tmp_path / "specs")], capsys,
                       f"{logs[2]}: line 4, column tau2: not a number: 'x'", out)
    assert not (tmp_path / "specs").exists()


def test_a_log_the_identification_refuses_is_named(tmp_path, capsys):
    """A log whose joint 2 never moves: refused in the task (as data, the error cannot be
    pickled), raised here naming the log."""
    logs = _planar2_logs(tmp_path, 3)
    rows = [line.split(",") for line in Path(logs[1]).read_text().splitlines()]
    for row in rows[1:]:
        row[2] = "0.5"  # q2 held
        row[4] = "0"  # dq2
    Path(logs[1]).write_text("".join(",".join(row) + "\n" for row in rows))
    out = tmp_path / "fleet.json"
    assert_input_error(["identify", "planar2", *logs, "--json", str(out)], capsys,
                       f"{logs[1]}: the data do not excite", out)


def test_a_report_over_one_of_the_specs_is_one_line(tmp_path, capsys):
    logs = _planar2_logs(tmp_path, 3)
    specs = tmp_path / "specs"
    specs.mkdir()
    assert_input_error(["identify", "planar2", *logs, "-o", str(specs), "--json", str(specs / "arm1.toml")], capsys,
                       "is one of the specs -o writes", specs / "arm1.toml")
    assert list(specs.iterdir()) == []
