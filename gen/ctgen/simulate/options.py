"""Simulate, options: the options of one closed-loop run, as records, checked, and as
``ctgen_sim``'s arguments.

The options the C loop takes are declared once, in the runtime's ``sim_options.h``
(``CTGEN_SIM_OPTIONS(X)``: flag, field, kind, size, scope, metavariable, help). ctgen_sim's
parser expands that table; this module reads it (:data:`SIM_OPTIONS`) and derives from it
the checks of :meth:`SimulationOptions.check` and the arguments of
:meth:`SimulationOptions.arguments`; ``ctgen simulate`` derives its command line from it
(ctgen.commands.simulate). The few options that only prepare a run in Python (the
controller's and the plant's own models) are :data:`PREPARATION_OPTIONS`, in the same form.

An option is a field of a record of :class:`SimulationOptions`, named ``record.field``
(``disturbance.amplitude``); errors here name fields (:class:`OptionError`), and only the
command line maps them to its flags.
"""

from __future__ import annotations

import functools
import math
import re
from dataclasses import dataclass, field, fields, replace

from ctgen.build.host import runtime_dir
from ctgen.codegen.laws import CONTROL_LAWS, DEFAULT_LAW
from ctgen.common.errors import OptionError
from ctgen.dynamics.regressor import standard_count
from ctgen.simulate.example import example_3_4_1
from ctgen.spec.payload import Payload
from ctgen.spec.types import RobotSpec

#: Largest magnitude of any option value (gains, angles, torques): far beyond any arm's,
#: and small enough that products of a few of them stay far from overflow.
MAX_MAGNITUDE = 1e12
#: The logged run is read back into memory for the summary: a larger one needs
#: ``logging.large_output``.
MAX_LOG_MB = 500.0
#: Largest seed of the noise generator (ctgen_sim reads an unsigned 64-bit integer).
MAX_SEED = 2**64 - 1
#: The laws ``law.controller`` takes: the catalog's (ctgen.codegen.laws).
CONTROLLERS = tuple(law.name for law in CONTROL_LAWS)
#: Laws with an integral state, which read ki.
INTEGRAL_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS if law.integral)
#: Laws that track a Cartesian reference of the tip (``reference.task``).
TASK_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS if law.space == "task")
#: Laws that estimate the standard parameters theta on line (their state theta_hat).
ADAPTIVE_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS if law.space == "adaptive")
#: ... of them, those with gains Lambda and Kd of their own (not an adaptive computed
#: torque, whose gains are kp and kv and whose update reads the measured accelerations).
LAMBDA_KD_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS
                              if law.space == "adaptive" and not law.measured_acceleration)
#: Laws with a robust outer loop against a bounded model error (their rho and eps).
ROBUST_CONTROLLERS = tuple(law.name for law in CONTROL_LAWS if law.space == "robust")
#: An option's scope entry (beside the references) for the options of the adaptive laws,
#: of the adaptive laws of Lambda and Kd, and of the robust laws.
ADAPTIVE_SCOPE = "adaptive law"
LAMBDA_KD_SCOPE = "adaptive law of Lambda and Kd"
ROBUST_SCOPE = "robust law"
#: The references of a run, in the order of sim_options.h's S_ bits: joint ones, then the tip's.
JOINT_REFERENCES = ("sine", "quintic", "csv")
TASK_REFERENCES = ("line", "circle", "pose")


# -- the table ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Option:
    """One entry of the options table (see runtime_c/sim_options.h for the columns).

    Attributes
    ----------
    flag : str
        Without ``--``; ctgen_sim's and ctgen simulate's.
    field : str
        ``record.field`` of :class:`SimulationOptions`; empty for an option of ctgen_sim's
        that the program preparing the run sets (``--plant-p``, ``--ctrl-p``,
        ``--mujoco-model``, ``--csv``).
    kind, size : str
        The kind of the values and how many (sim_options.h's KIND and SIZE); the
        preparation options add ASSIGNMENTS (``name=value,...``, repeatable), PAYLOAD
        and SPEC.
    scope : frozenset of str
        The references the option is used with (``sine``, ..., ``pose``), and
        ADAPTIVE_SCOPE or ROBUST_SCOPE for an option of the adaptive or robust laws only.
    meta, help : str
        The metavariable (a CHOICE's ``a|b|c``) and one line of help.
    """

    flag: str
    field: str
    kind: str
    size: str
    scope: frozenset
    meta: str
    help: str

    @property
    def choices(self) -> tuple:
        """A CHOICE's values (in the order of its C enum); a LAW's, the catalog's."""
        if self.kind == "LAW":
            return CONTROLLERS
        return tuple(self.meta.split("|")) if self.kind in ("CHOICE", "SWITCH") else ()


_ENTRY = re.compile(r'^\s*X\((\w+), "([a-z0-9-]+)", "([a-z_.]*)", (\w+), (\w+), ([\w |]+), "([^"]*)", "([^"]*)"\)')
_SCOPES = {"S_SINE": ("sine",), "S_QUINTIC": ("quintic",), "S_CSV": ("csv",), "S_LINE": ("line",),
           "S_CIRCLE": ("circle",), "S_POSE": ("pose",), "S_JOINT": JOINT_REFERENCES,
           "S_TASK": TASK_REFERENCES, "S_ANY": JOINT_REFERENCES + TASK_REFERENCES,
           "S_ADAPTIVE": JOINT_REFERENCES + (ADAPTIVE_SCOPE,), "S_ROBUST": JOINT_REFERENCES + (ROBUST_SCOPE,),
           "S_LAMBDA_KD": JOINT_REFERENCES + (LAMBDA_KD_SCOPE,)}


def _scope(text: str) -> frozenset:
    return frozenset(kind for name in text.split("|") for kind in _SCOPES[name.strip()])


@functools.cache
def sim_options() -> tuple[Option, ...]:
    """The table of ``runtime_c/sim_options.h``, in its order (ctgen_sim's ``--help``)."""
    text = (runtime_dir() / "sim_options.h").read_text(encoding="utf-8")
    return tuple(Option(flag, name, kind, size, _scope(scope), meta, help_)
                 for _, flag, name, kind, size, scope, meta, help_ in
                 (m.groups() for m in map(_ENTRY.match, text.splitlines()) if m))


#: The options that prepare a run in Python and reach ctgen_sim as other options: the
#: controller's model (``--ctrl-p``, or a second generated model) and the plant's
#: (``--plant-p``, or MuJoCo's model), and the size guard of the log read back.
PREPARATION_OPTIONS = (
    Option("ctrl-param", "model.params", "ASSIGNMENTS", "ONE", _scope("S_ANY"), "NAME=VALUE[,...]",
           "the controller's model differs from the plant's (repeatable): a spec parameter (a second "
           "parameter set), or a model-error scale mc_ij (entry of M_C) or nc_i (row of N_C; 0 = no "
           "compensation), e.g. mc_23=1.1"),
    Option("controller-spec", "model.spec", "SPEC", "ONE", _scope("S_ANY"), "SPEC",
           "the controller's model is this spec's (e.g. ctgen identify -o's): the same joints and "
           "kinematics, its own masses, inertias, friction and armature; the plant stays SPEC's"),
    Option("plant-param", "plant.params", "ASSIGNMENTS", "ONE", _scope("S_ANY"), "NAME=VALUE[,...]",
           "the simulated plant differs from the controller's model (repeatable): a spec parameter, "
           "payload ones included (payload_mass, payload_cx, ...); the controller keeps the spec's"),
    Option("plant-payload", "plant.payload", "PAYLOAD", "ONE", _scope("S_ANY"), "MASS[,...]",
           "the plant carries this payload, on the spec's payload body (else the last), which the "
           "controller does not know (it keeps the spec's payload, or none)"),
    Option("large-output", "logging.large_output", "SWITCH", "ONE", _scope("S_ANY"), "0|1",
           f"allow a logged run larger than {MAX_LOG_MB:g} MB (it is held in memory)"),
    Option("adapt", "adaptation.adapt", "ADAPT", "ONE", _scope("S_ADAPTIVE"), "NAME[=LO:HI],...",
           "what an adaptive law estimates (the rest of theta_hat stays at the model's): payload, "
           "payload.mass, payload.com, payload.inertia (the payload body's), an entry of theta (m3, fv2, "
           "...) or base (all); LO:HI bounds payload.mass [kg] or an entry, kept by projection "
           "(default payload)"),
    Option("uncertain", "robust.uncertain", "RANGES", "ONE", _scope("S_ROBUST"), "NAME=LO:HI",
           "what robust_ct's bound rho covers (repeatable; the names of ctgen robustness --uncertain: "
           "payload.mass, <link>.mass, spec parameters, ...): rho is the largest model error's acceleration "
           "over that box along the run's reference"),
)


def run_options() -> tuple[Option, ...]:
    """Every option that is a field of :class:`SimulationOptions`: the table's, then the
    preparation options."""
    return tuple(o for o in sim_options() if o.field) + PREPARATION_OPTIONS


def option(name: str) -> Option:
    """The option of a field (``law.kp``)."""
    return next(o for o in run_options() if o.field == name)


# -- the records ----------------------------------------------------------------------------


def _book(name: str, vector: bool = False):
    """A default from Example 3.4-1 (ctgen.simulate.example), as a dataclass field factory."""
    if vector:
        return field(default_factory=lambda: [getattr(example_3_4_1(), name)])
    return field(default_factory=lambda: getattr(example_3_4_1(), name))


@dataclass
class Law:
    """The control law and its gains (units of the law: ctgen.codegen.laws); vectors have
    one entry, or one per joint (kp and kv of a task-space law: one or six)."""

    controller: str = DEFAULT_LAW
    kp: list = _book("kp", True)
    kv: list = _book("kv", True)
    ki: list = _book("ki", True)
    tau_max: list | None = None
    kp_null: list | None = None
    kv_null: list | None = None
    damping: float | None = None


@dataclass
class Reference:
    """The reference: a joint one (``kind``) or, for a task-space law, the tip's (``task``)."""

    kind: str = "sine"
    #: None: Example 3.4-1's 0.1 rad about 0, or on an arm with joint limits a sine fitted to
    #: them (ctgen.simulate.reference_fit), chosen when the run is prepared.
    amplitude: list | None = None
    period: float = _book("period")
    phase: list | None = None  # default (i - 1) pi / 2: sin for joint 1, cos for joint 2
    offset: list | None = None  # as amplitude
    q_start: list = _book("q_start", True)
    q_end: list = _book("q_end", True)
    move_time: float = _book("move_time")
    #: ``kind = "csv"``: the file of samples t, qr<i>, dqr<i>, ddqr<i>
    #: (ctgen.simulate.reference_csv).
    file: str | None = None
    task: str | None = None
    #: The posture of a task-space run; None: a posture of greatest manipulability
    #: (ctgen.simulate.posture), found when the run is prepared.
    q_rest: list | None = None
    delta: list | None = None
    rotate: list | None = None
    radius: float | None = None
    circle_period: float | None = None
    normal: list | None = None


@dataclass
class Timing:
    """Simulated time, step and when the controller sees the state (s)."""

    duration: float | None = _book("t_end")  # None: a CSV reference's last t
    step: float = _book("step")
    mode: str = "book"
    sample_period: float | None = None


@dataclass
class Initial:
    """The initial state; None: the reference's at t = 0 (a task run: q_rest, at rest)."""

    q: list | None = None
    dq: list | None = None


@dataclass
class Disturbance:
    """tau_d = constant + amplitude sin(2 pi t / period), N m (M qdd + N + tau_d = tau)."""

    constant: list = field(default_factory=lambda: [0.0])
    amplitude: list | None = None
    period: float | None = None


@dataclass
class Noise:
    """Standard deviations of Gaussian noise on the logged q (rad), dq (rad/s) and tau
    (N m), seeded; ``feedback``: the controller sees the noisy q and dq too."""

    q: list | None = None
    dq: list | None = None
    tau: list | None = None
    seed: int = 1
    feedback: bool = False


@dataclass
class Logging:
    """Every how many steps a row is logged; ``large_output`` allows a log over MAX_LOG_MB."""

    every: int = 1
    large_output: bool = False


@dataclass
class Adaptation:
    """The adaptive laws' settings (ctgen.codegen.laws, docs/controllers.md): ``slope``,
    Lambda of s = e' + Lambda e (1/s); ``kd``, Kd (N m s/rad; None: ctgen_sim's default,
    a multiple of the model's M_ii at q0); ``gamma``, the diagonal of Gamma (one, or one
    per entry of theta_hat); ``lower``, ``upper``, bounds of theta_hat kept by projection
    (one per entry, +-inf for none); ``adapt``, which entries adapt (ctgen.simulate.adaptation;
    None: the payload body's ten), resolved into gamma and the bounds when the run is
    prepared."""

    slope: list | None = None
    kd: list | None = None
    gamma: list | None = None
    lower: list | None = None
    upper: list | None = None
    adapt: str | None = None


@dataclass
class Robust:
    """The robust laws' settings (docs/controllers.md): ``rho``, the bound on the model
    error's acceleration (rad/s^2; None: computed from ``uncertain`` when the run is
    prepared, ctgen.simulate.robust), ``eps`` the boundary layer (rad/s; None: ctgen_sim's
    default), ``uncertain`` the box of plant parameters rho covers (``NAME=LO:HI`` strings)."""

    rho: float | None = None
    eps: float | None = None
    uncertain: list | None = None


@dataclass
class ControllerModel:
    """The controller's own model. ``params``: by parameter name, spec parameters (a second
    parameter set) and the model-error scales of ctgen.dynamics.model_error (mc_ij on
    entries of M_C, nc_i on rows of N_C). ``spec``: a second spec's model (the same joints
    and kinematics: ctgen.simulate.controller_model). Neither: the plant's model."""

    params: dict = field(default_factory=dict)
    spec: RobotSpec | None = None


@dataclass
class Plant:
    """The simulated plant's own values: ``params`` of spec parameters by name (payload
    ones included), and a ``payload`` the controller does not know (on the spec's payload
    body, else the last; ``params`` override its numbers)."""

    params: dict = field(default_factory=dict)
    payload: Payload | None = None


@dataclass
class SimulationOptions:
    """Everything that defines one closed-loop run, as records; defaults are the textbook's
    Example 3.4-1 (ctgen.simulate.example). Torques in N m, times in s, angles in rad.

    A field is named ``record.field`` (:func:`value`, :func:`with_value`); the table of
    sim_options.h and :data:`PREPARATION_OPTIONS` say what each takes.
    """

    law: Law = field(default_factory=Law)
    reference: Reference = field(default_factory=Reference)
    timing: Timing = field(default_factory=Timing)
    initial: Initial = field(default_factory=Initial)
    disturbance: Disturbance = field(default_factory=Disturbance)
    noise: Noise = field(default_factory=Noise)
    logging: Logging = field(default_factory=Logging)
    adaptation: Adaptation = field(default_factory=Adaptation)
    robust: Robust = field(default_factory=Robust)
    model: ControllerModel = field(default_factory=ControllerModel)
    plant: Plant = field(default_factory=Plant)

    @property
    def task(self) -> bool:
        """Whether the law is a task-space law."""
        return self.law.controller in TASK_CONTROLLERS

    @property
    def adaptive(self) -> bool:
        """Whether the law is an adaptive law (its state theta_hat)."""
        return self.law.controller in ADAPTIVE_CONTROLLERS

    @property
    def adaptive_computed_torque(self) -> bool:
        """Whether the law is an adaptive computed torque (an adaptive law whose gains are kp,
        kv and whose update reads the measured accelerations: not one of Lambda and Kd)."""
        return self.adaptive and self.law.controller not in LAMBDA_KD_CONTROLLERS

    @property
    def robust_law(self) -> bool:
        """Whether the law is a robust law (its rho and eps)."""
        return self.law.controller in ROBUST_CONTROLLERS

    def uses(self, entry: Option) -> bool:
        """Whether the run uses option ``entry``: its reference is in the option's scope, and
        the law is of the kind the option is for (adaptive, robust), if any."""
        kinds = {ADAPTIVE_SCOPE: self.adaptive, ROBUST_SCOPE: self.robust_law,
                 LAMBDA_KD_SCOPE: self.law.controller in LAMBDA_KD_CONTROLLERS}
        return self.reference_kind in entry.scope and all(on for kind, on in kinds.items() if kind in entry.scope)

    @property
    def reference_kind(self) -> str:
        """The reference the run follows: ``reference.task`` for a task-space law, else
        ``reference.kind``."""
        return self.reference.task if self.task else self.reference.kind

    def check(self, nq: int) -> None:
        """OptionError, naming the field, for a value no closed loop of ``nq`` joints can
        run with: :meth:`check_values`, then the rules between fields (stable gains,
        MAX_LOG_MB, ...: :func:`check_rules`)."""
        self.check_values(nq)
        check_rules(self, nq)

    def check_values(self, nq: int) -> None:
        """OptionError, naming the field, for a value that is not one of its option's (its
        kind and size), or a value given outside its scope (a sine's amplitude in a
        quintic run)."""
        if not isinstance(self.law.controller, str) or self.law.controller not in CONTROLLERS:
            raise OptionError("law.controller", f"unknown law {self.law.controller!r} (known: {', '.join(CONTROLLERS)})")
        self._check_reference_kind()
        for entry in run_options():
            given = value(self, entry.field)
            if given is not None:
                value_problem(entry, given, nq, self.task)
        self._check_scopes()

    def _check_reference_kind(self) -> None:
        if self.task and self.reference.task is None:
            raise OptionError("law.controller", f"{self.law.controller} tracks the tip: give reference.task "
                                                f"({', '.join(TASK_REFERENCES)})")
        if not self.task and self.reference.task is not None:
            raise OptionError("reference.task", f"needs a task-space law.controller ({', '.join(TASK_CONTROLLERS)})")

    def _check_scopes(self) -> None:
        defaults = SimulationOptions()
        for entry in run_options():
            if not self.uses(entry) and value(self, entry.field) != value(defaults, entry.field):
                raise OptionError(entry.field, f"only used with {scope_text(entry.scope)}")

    def log_bytes(self, nq: int) -> float:
        """About how many bytes of CSV the run logs (rows of 1 + 5 nq numbers of ~24
        characters, 18 more in a task-space run)."""
        rows = self.timing.duration / self.timing.step / self.logging.every + 1
        extra = 18 if self.task else 14 * nq if self.adaptive else 0  # s, and at most 13 nq of theta_hat
        return rows * (1 + 5 * nq + extra) * 24

    def arguments(self, nq: int) -> list[str]:
        """The ``ctgen_sim`` arguments of the run for an arm of ``nq`` joints (checked):
        every field of the table that is given and used with the run's reference; a CSV
        reference's table comes on standard input (closed_loop.run)."""
        self.check(nq)
        args = []
        for entry in sim_options():
            given = value(self, entry.field) if entry.field else None
            if given is None or not self.uses(entry):
                continue
            if entry.field == "reference.file":
                given = "-"
            args += [f"--{entry.flag}", argument_text(entry, given)]
        return args


def value(options: SimulationOptions, name: str):
    """The value of the field ``record.field``."""
    record, _, attribute = name.partition(".")
    return getattr(getattr(options, record), attribute)


def with_value(options: SimulationOptions, name: str, new) -> SimulationOptions:
    """``options`` with the field ``record.field`` set to ``new`` (the others shared)."""
    record, _, attribute = name.partition(".")
    return replace(options, **{record: replace(getattr(options, record), **{attribute: new})})


def from_fields(values: dict) -> SimulationOptions:
    """Example 3.4-1's options with the fields of ``values`` ({``record.field``: value})
    set: ``from_fields({"timing.duration": 2.0, "law.kp": [400.0]})``.

    Raises
    ------
    OptionError
        For a name that is not a field.
    """
    options, known = SimulationOptions(), field_names()
    for name, new in values.items():
        if name not in known:
            raise OptionError(name, f"not a field of SimulationOptions (fields: {', '.join(known)})")
        options = with_value(options, name, new)
    return options


def field_names() -> tuple[str, ...]:
    """Every ``record.field`` of :class:`SimulationOptions`, in declaration order."""
    return tuple(f"{r.name}.{f.name}" for r in fields(SimulationOptions) for f in fields(r.default_factory))


# -- checks, by kind and size ---------------------------------------------------------------


def scope_text(scope: frozenset) -> str:
    """The references of a scope as the fields that choose them: ``reference.kind
    quintic or reference.task line or pose``."""
    if LAMBDA_KD_SCOPE in scope:
        return f"an adaptive law.controller of gains Lambda and Kd ({', '.join(LAMBDA_KD_CONTROLLERS)})"
    if ADAPTIVE_SCOPE in scope:
        return f"an adaptive law.controller ({', '.join(ADAPTIVE_CONTROLLERS)})"
    if ROBUST_SCOPE in scope:
        return f"a robust law.controller ({', '.join(ROBUST_CONTROLLERS)})"
    if scope == frozenset(JOINT_REFERENCES):
        return "a joint-space law (not with reference.task)"
    if scope == frozenset(TASK_REFERENCES):
        return "reference.task (a task-space law)"
    parts = []
    for name, kinds in (("reference.kind", JOINT_REFERENCES), ("reference.task", TASK_REFERENCES)):
        chosen = [k for k in kinds if k in scope]
        if chosen:
            listed = chosen[0] if len(chosen) == 1 else f"{', '.join(chosen[:-1])} or {chosen[-1]}"
            parts.append(f"{name} {listed}")
    return " or ".join(parts)


def count_rule(entry: Option, nq: int, task: bool) -> tuple[int, bool]:
    """How many values the option takes in a run of ``nq`` joints, and whether one value
    may stand for all (the table's SIZE)."""
    if entry.size == "GAINS":
        return (6 if task else nq), True
    return {"ONE": (1, False), "JOINTS": (nq, True), "POINT": (3, False),
            "THETA": (standard_count(nq), True)}[entry.size]


def _number_problem(kind: str, v) -> str | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return f"not a number: {v!r}"
    if kind == "BOUND" and math.isinf(v):
        return None
    if not (math.isfinite(v) and abs(v) <= MAX_MAGNITUDE):
        return f"every value must be finite and at most {MAX_MAGNITUDE:g} in magnitude, got {v!r}"
    if kind == "POSITIVE" and not v > 0:
        return f"every value must be > 0, got {v!r}"
    if kind == "NONNEGATIVE" and not v >= 0:
        return f"every value must be >= 0, got {v!r}"
    return None


def value_problem(entry: Option, given, nq: int, task: bool) -> None:
    """OptionError unless ``given`` is a value of ``entry`` (its kind and size) in a run of
    ``nq`` joints (``task``: a task-space law, whose kp and kv are 1 or 6 task gains)."""
    kind, name = entry.kind, entry.field
    if kind in ("NUMBER", "POSITIVE", "NONNEGATIVE", "BOUND"):
        count, broadcast = count_rule(entry, nq, task)
        values = list(given) if entry.size != "ONE" else [given]
        if entry.size != "ONE" and not isinstance(given, (list, tuple)):
            raise OptionError(name, f"expected a list of numbers, got {given!r}")
        expected = (1, count) if broadcast else (count,)
        if len(values) not in expected:
            if task and entry.size == "GAINS":
                raise OptionError(name, f"expected 1 value or 6 task gains (x, y, z, rx, ry, rz), got {len(values)}")
            raise OptionError(name, f"expected {'1 or ' if broadcast else ''}{count} values, got {len(values)}")
        for v in values:
            problem = _number_problem(kind, v)
            if problem:
                raise OptionError(name, problem)
    elif kind == "COUNT" and not (isinstance(given, int) and not isinstance(given, bool) and given >= 1):
        raise OptionError(name, f"must be an integer >= 1, got {given!r}")
    elif kind == "SEED" and not (isinstance(given, int) and not isinstance(given, bool) and 0 <= given <= MAX_SEED):
        raise OptionError(name, f"must be an integer in [0, 2^64), got {given!r}")
    elif kind in ("CHOICE", "LAW") and given not in entry.choices:
        raise OptionError(name, f"expected one of {', '.join(entry.choices)}, got {given!r}")
    elif kind == "SWITCH" and not isinstance(given, bool):
        raise OptionError(name, f"must be True or False, got {given!r}")
    elif kind == "PATH" and not (isinstance(given, str) and given):
        raise OptionError(name, f"must be a non-empty file name, got {given!r}")
    elif kind == "ASSIGNMENTS" and not (isinstance(given, dict)
                                         and all(_number_problem("NUMBER", v) is None for v in given.values())):
        raise OptionError(name, f"must map parameter names to finite numbers, got {given!r}")
    elif kind == "PAYLOAD" and given is not None:
        problem = given.problem() if isinstance(given, Payload) else ("", f"not a Payload: {given!r}")
        if problem:
            raise OptionError(f"{name}.{problem[0]}" if problem[0] else name, problem[1])
    elif kind == "SPEC" and not isinstance(given, RobotSpec):
        raise OptionError(name, f"must be a loaded spec, got {given!r}")
    elif kind == "RANGES" and not (isinstance(given, list) and given and all(isinstance(g, str) for g in given)):
        raise OptionError(name, f"must be a list of NAME=LO:HI strings, got {given!r}")
    elif kind == "ADAPT" and not (isinstance(given, str) and given.strip()):
        raise OptionError(name, f"must name what adapts (e.g. payload.mass=0:5,payload.com), got {given!r}")


def check_rules(options: SimulationOptions, nq: int) -> None:
    """The rules between fields: what the table's columns cannot say."""
    law, timing = options.law, options.timing
    kp, kv = broadcast(law.kp, nq), broadcast(law.kv, nq)
    if law.controller == "ct_pid":
        if any(i >= p * v for i, p, v in zip(broadcast(law.ki, nq), kp, kv)):
            raise OptionError("law.ki", "ct_pid is stable only for 0 < ki < kp kv (Routh-Hurwitz on "
                                        "e''' + kv e'' + kp e' + ki e = 0)")
    if options.reference_kind == "csv" and options.reference.file is None:
        raise OptionError("reference.file", "needed with reference.kind csv (the file of samples)")
    if (options.disturbance.amplitude is None) != (options.disturbance.period is None):
        raise OptionError("disturbance.amplitude" if options.disturbance.amplitude is None else "disturbance.period",
                          "disturbance.amplitude and disturbance.period go together")
    if timing.sample_period is not None and timing.mode != "sampled":
        raise OptionError("timing.sample_period", "only used with timing.mode sampled")
    if timing.duration is None:
        raise OptionError("timing.duration", "needed unless reference.kind csv gives one")
    if timing.step > timing.duration:
        raise OptionError("timing.step", f"{timing.step:g} s is longer than timing.duration {timing.duration:g} s")
    megabytes = options.log_bytes(nq) / 1e6
    if megabytes > MAX_LOG_MB and not options.logging.large_output:
        raise OptionError("logging.every", f"the logged run would be about {megabytes:.0f} MB (at most "
                                           f"{MAX_LOG_MB:g} MB): log fewer rows, or set logging.large_output")


def broadcast(values: list, n: int) -> list:
    """``values`` for n entries: one value repeated, or the n given."""
    return list(values) * n if len(values) == 1 else list(values)


# -- arguments of ctgen_sim -----------------------------------------------------------------


def option_vector(values) -> str:
    """A vector as ctgen_sim's and ctgen simulate's options take it: every digit kept."""
    return ",".join(repr(float(v)) for v in values)


def argument_text(entry: Option, given) -> str:
    """A checked value as ctgen_sim reads it."""
    if entry.kind == "SWITCH":
        return "1" if given else "0"
    if entry.kind in ("COUNT", "SEED"):
        return str(int(given))
    if entry.kind in ("NUMBER", "POSITIVE", "NONNEGATIVE", "BOUND"):
        return repr(float(given)) if entry.size == "ONE" else option_vector(given)
    return str(given)


def flags_as_fields(message: str) -> str:
    """A ctgen_sim message with its flags written as the fields they set (``--kp:`` ->
    ``law.kp:``); a flag no field sets stays."""
    by_flag = {o.flag: o.field for o in sim_options() if o.field}
    return re.sub(r"--([a-z0-9-]+)", lambda m: by_flag.get(m.group(1), m.group(0)), message)
