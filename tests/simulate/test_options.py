"""ctgen.simulate.options: the one table of a run's options (runtime_c/sim_options.h) reaches
all four places by construction: ctgen simulate's command line, the Python checks, the
arguments passed to ctgen_sim and ctgen_sim's own parser; and every option works with
MuJoCo as the plant, the same loop as the runtime's."""

from __future__ import annotations

import argparse
import math
import subprocess

import numpy as np
import pytest
from specs import planar2_with

from ctgen import commands, spec
from ctgen.build import host
from ctgen.build.cache import cached_generation
from ctgen.commands import simulate as simulate_command
from ctgen.common.errors import UsageError
from ctgen.common.run_log import parse_csv
from ctgen.simulate import closed_loop, mujoco_plant
from ctgen.simulate import options as run
from ctgen.spec.payload import Payload

#: The two plants run the same loop (tests/simulate/test_mujoco_plant.py: SAME_LOOP).
SAME_LOOP = 1e-9
#: Short runs: each option is run twice in each plant.
DURATION = 0.05
#: The ctgen_sim options no field sets: Python derives them (plant.params -> --plant-p,
#: model.params -> --ctrl-p, --plant mujoco -> --mujoco-model) or has no use for them
#: (--csv: it reads standard output; --print-reference: it asks for the reference alone,
#: robust_ct's bound reads it).
DRIVER_FLAGS = {"plant-p", "ctrl-p", "mujoco-model", "csv", "print-reference"}
#: Fields a sample value needs another field for (the rules of options.check_rules).
COMPANIONS = {"timing.sample_period": {"timing.mode": "sampled"},
              "disturbance.amplitude": {"disturbance.period": 0.3},
              "disturbance.period": {"disturbance.amplitude": [0.5]},
              "robust.eps": {"robust.rho": 2.0}}
#: The law a run needs to use the options of a kind of law (their scope's entry).
LAW_OF_SCOPE = {run.ADAPTIVE_SCOPE: "slotine_li", run.LAMBDA_KD_SCOPE: "slotine_li", run.ROBUST_SCOPE: "robust_ct"}
#: Sample values chosen by field where the kind alone cannot say: bounds of theta_hat that
#: contain planar2's own values (the estimate starts there).
BY_FIELD = {"adaptation.lower": [-100.0], "adaptation.upper": [100.0]}


def _reference_file(folder) -> str:
    """A CSV reference of a slow cosine, written out by hand."""
    t = [0.01 * k for k in range(21)]
    rows = [[tk, 0.1 * math.cos(tk), -0.1 * math.cos(tk), -0.1 * math.sin(tk), 0.1 * math.sin(tk),
             -0.1 * math.cos(tk), 0.1 * math.cos(tk)] for tk in t]
    path = folder / "reference.csv"
    path.write_text("t,qr1,qr2,dqr1,dqr2,ddqr1,ddqr2\n" + "".join(",".join(map(repr, r)) + "\n" for r in rows))
    return str(path)


def sample(entry: run.Option, folder) -> object:
    """A value of the option other than its default, valid for planar2, by its kind and size."""
    default = run.value(run.SimulationOptions(), entry.field)
    if entry.field in BY_FIELD:
        return BY_FIELD[entry.field]
    if entry.kind in ("CHOICE", "LAW"):
        return next(c for c in entry.choices if c != default and c != "csv") if entry.kind == "CHOICE" else "ct_pid"
    by_kind = {"COUNT": 2, "SEED": 5, "SWITCH": True, "ASSIGNMENTS": {"m2": 1.2}, "PAYLOAD": Payload(0.3),
               "ADAPT": "payload.mass", "RANGES": ["payload.mass=0:0.5"]}
    if entry.kind == "PATH":
        return _reference_file(folder)
    if entry.kind == "SPEC":
        heavy = folder / "heavy.toml"
        heavy.write_text(planar2_with("m2 = 1.0 ", "m2 = 1.3 "))
        return spec.load(str(heavy))
    if entry.kind in by_kind:
        return by_kind[entry.kind]
    number = {"NUMBER": 0.03, "POSITIVE": 0.04, "NONNEGATIVE": 0.001}[entry.kind]
    if entry.kind == "POSITIVE" and entry.size != "ONE":
        number = 30.0  # gains, torque limits
    return {"ONE": number, "JOINTS": [number], "GAINS": [number], "POINT": [number, 0.01, 0.02],
            "THETA": [number]}[entry.size]


def options_with(entry: run.Option, given, duration: float = DURATION) -> run.SimulationOptions:
    """A run of planar2 that uses the option at ``given``: the reference of its scope
    (a task law for a tip reference, a file for csv), its companions."""
    return run.from_fields(fields_with(entry, given, duration))


def fields_with(entry: run.Option, given, duration: float = DURATION) -> dict:
    """The fields of :func:`options_with`."""
    kind = next(k for k in run.JOINT_REFERENCES + run.TASK_REFERENCES if k in entry.scope)
    if entry.field in ("reference.kind", "reference.task") and given in entry.choices:
        kind = given
    fields = {"timing.duration": duration, **COMPANIONS.get(entry.field, {})}
    if kind in run.TASK_REFERENCES:
        fields.update({"law.controller": "ct_task", "reference.task": kind})
    elif kind != "sine":
        fields["reference.kind"] = kind
    fields.update({"law.controller": law for scope, law in LAW_OF_SCOPE.items() if scope in entry.scope})
    fields[entry.field] = given
    if kind == "csv" and entry.field != "reference.file":
        fields["reference.file"] = sample(run.option("reference.file"), FOLDER[0])
    return fields


def command_line(fields: dict) -> list[str]:
    """``ctgen simulate``'s options that give these fields."""
    argv = []
    for name, given in fields.items():
        entry = run.option(name)
        argv += [f"--{entry.flag}", *option_text(entry, given)]
    return argv


def option_text(entry: run.Option, given) -> list[str]:
    """The text after ``--<flag>`` that gives the value (none for a switch)."""
    if entry.kind == "SWITCH":
        return []
    if entry.kind == "ASSIGNMENTS":
        return [",".join(f"{k}={v!r}" for k, v in given.items())]
    if entry.kind == "PAYLOAD":
        return [given.option()]
    if entry.kind == "SPEC":
        return [given.source]
    if entry.kind == "RANGES":
        assert len(given) == 1  # a repeatable flag: one value per --flag
        return [given[0]]
    if entry.kind in ("CHOICE", "LAW", "PATH", "ADAPT"):
        return [str(given)]
    return [run.argument_text(entry, given)]


#: A folder for the files sample() writes (set by the module's fixture).
FOLDER = []


@pytest.fixture(scope="module", autouse=True)
def folder(tmp_path_factory):
    FOLDER[:] = [tmp_path_factory.mktemp("options")]
    return FOLDER[0]


@pytest.fixture(scope="module")
def ctgen_sim(planar2_spec):
    folder, _ = cached_generation(planar2_spec)
    return host.build_runtime_program(folder, "planar2")


def test_every_field_is_an_option_and_every_option_a_field():
    """The records and the table are one list: no field without an option, no option
    without a field except those the driver sets."""
    table = [o.field for o in run.run_options()]
    assert sorted(table) == sorted(run.field_names()) and len(set(table)) == len(table)
    assert {o.flag for o in run.sim_options() if not o.field} == DRIVER_FLAGS
    assert len({o.flag for o in run.run_options()}) == len(table)
    assert all("%" not in o.help and o.help for o in run.run_options())  # argparse formats help with %


def test_ctgen_sim_parses_the_table(ctgen_sim):
    """ctgen_sim's parser is the table's expansion: --help lists every flag in the table's
    order with its help, and each flag is known (a bad value, not an unknown option)."""
    usage = subprocess.run([str(ctgen_sim), "--help"], capture_output=True, text=True, check=True).stdout
    flags = [line.split()[0][2:] for line in usage.splitlines() if line.startswith("  --")]
    assert flags == [o.flag for o in run.sim_options()]
    for entry in run.sim_options():
        assert entry.help in usage
        bad = {"COUNT": "0", "SEED": "-1", "CHOICE": "nonesuch", "LAW": "nonesuch", "SWITCH": "2", "PATH": ""}
        done = subprocess.run([str(ctgen_sim), f"--{entry.flag}", bad.get(entry.kind, "nan")],
                              capture_output=True, text=True)
        assert done.returncode == 2 and done.stderr.startswith(f"ctgen_sim: --{entry.flag}: "), done.stderr


@pytest.mark.parametrize("entry", run.run_options(), ids=lambda o: o.field)
def test_the_command_line_sets_the_field(entry):
    """``ctgen simulate --<flag> TEXT`` sets the option's field to the value TEXT denotes."""
    parser = argparse.ArgumentParser()
    simulate_command.add_arguments(parser)
    given = sample(entry, FOLDER[0])
    argv = ["planar2", f"--{entry.flag}", *option_text(entry, given)]
    settings = simulate_command.simulation_options(parser.parse_args(argv))
    got = run.value(settings, entry.field)
    if entry.kind == "SPEC":
        assert got.source == given.source
    else:
        assert got == given, (got, given)


@pytest.mark.parametrize("entry", run.run_options(), ids=lambda o: o.field)
def test_the_python_check_names_the_field(entry):
    """A value that is not one of the option's is refused naming its field, before any
    work; the command line writes it as the flag."""
    bad = {"COUNT": 0, "SEED": -1, "CHOICE": "nonesuch", "LAW": "nonesuch", "SWITCH": "yes", "PATH": "",
           "ASSIGNMENTS": {"m2": math.nan}, "PAYLOAD": Payload(-1.0), "SPEC": "planar2.toml", "ADAPT": "",
           "RANGES": "payload.mass=0:1"}
    number = {"NUMBER": math.nan, "POSITIVE": -1.0, "NONNEGATIVE": -1.0, "BOUND": math.nan}
    value = bad.get(entry.kind, number.get(entry.kind))
    if entry.kind in number and entry.size != "ONE":
        value = [value]
    with pytest.raises(run.OptionError) as caught:
        options_with(entry, value).check(2)
    assert caught.value.field.startswith(entry.field), caught.value
    assert simulate_command.as_flags(str(caught.value)).startswith(f"--{entry.flag}")


@pytest.mark.parametrize("entry", [o for o in run.sim_options() if o.field], ids=lambda o: o.field)
def test_a_value_given_reaches_ctgen_sim(entry):
    """Each field given (and used with the run's reference) is ctgen_sim's option, with
    every digit; one given outside its scope is refused, naming the field."""
    given = sample(entry, FOLDER[0])
    argv = options_with(entry, given).arguments(2)
    flag = f"--{entry.flag}"
    expected = "-" if entry.field == "reference.file" else run.argument_text(entry, given)
    assert argv[argv.index(flag) + 1] == expected
    outside = [k for k in run.JOINT_REFERENCES + run.TASK_REFERENCES if k not in entry.scope]
    if outside and entry.field not in ("reference.kind", "reference.task", "reference.file"):
        elsewhere = run.with_value(options_with(run.option("timing.step"), 0.001), entry.field, given)
        if outside[0] in run.TASK_REFERENCES:
            elsewhere = run.with_value(run.with_value(elsewhere, "law.controller", "ct_task"),
                                       "reference.task", outside[0])
        else:
            elsewhere = run.with_value(elsewhere, "reference.kind", outside[0])
            if outside[0] == "csv":
                elsewhere = run.with_value(elsewhere, "reference.file", sample(run.option("reference.file"),
                                                                                FOLDER[0]))
        with pytest.raises(run.OptionError, match=f"^{entry.field}: only used with"):
            elsewhere.arguments(2)


@pytest.mark.parametrize("entry", run.run_options(), ids=lambda o: o.field)
def test_every_option_runs_with_mujoco_as_the_plant(entry, tmp_path, capsys):
    """The loop is one: ``ctgen simulate --plant mujoco`` takes each option, and the two
    plants' logs agree line for line (task-space, CSV and controller-spec runs among them)."""
    argv = ["simulate", "planar2", *command_line(fields_with(entry, sample(entry, FOLDER[0])))]
    logs = {plant: tmp_path / f"{plant}.csv" for plant in simulate_command.PLANTS}
    for plant, log in logs.items():
        assert commands.main([*argv, "--plant", plant, "--csv", str(log)]) == 0, capsys.readouterr().err
    runtime, mujoco = (parse_csv(log.read_text()) for log in logs.values())
    assert mujoco.columns == runtime.columns
    np.testing.assert_array_equal(mujoco.t, runtime.t)
    worst = np.abs(mujoco.data - runtime.data).max()
    assert worst < SAME_LOOP, worst


def test_the_driver_sets_the_other_options(planar2_spec):
    """--plant-p and --ctrl-p come from plant.params and model.params, --mujoco-model from
    --plant mujoco (the fields with no flag of ctgen_sim's)."""
    options = run.from_fields({"plant.params": {"m2": 1.2}, "model.params": {"m1": 1.1}})
    _, _, code = closed_loop.prepared_run(planar2_spec, options)
    assert code.arguments()[0::2] == ("--plant-p", "--ctrl-p")
    with mujoco_plant.prepared(planar2_spec, options) as plant:
        assert plant.arguments[0::2] == ("--mujoco-model", "--ctrl-p")


def test_a_ctgen_sim_message_names_the_field(planar2_spec):
    """What only ctgen_sim checks (a sample period not a multiple of the step) comes back
    naming the field, and the command line the flag."""
    options = run.from_fields({"timing.mode": "sampled", "timing.sample_period": 0.0015, "timing.duration": 0.1})
    with pytest.raises(UsageError, match=r"^timing.sample_period: 0.0015"):
        closed_loop.simulate_spec(planar2_spec, options)
    assert commands.main(["simulate", "planar2", "--timing", "sampled", "--sample-period", "0.0015"]) == 2
