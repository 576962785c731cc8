"""Python API: the stages behind the command line, as functions and objects that return
data (numpy arrays and dataclasses) instead of printing.

>>> import ctgen
>>> robot = ctgen.load("planar2")                 # built-in, .toml or .urdf
>>> lib = robot.compile()                         # generated and compiled once, cached
>>> M = lib.M([0.1, 0.2])                         # (2, 2) numpy array, kg m^2
>>> run = robot.simulate(ctgen.SimulationOptions(timing=ctgen.Timing(duration=2.0)))
>>> run.block("e").shape                          # tracking errors, one column per joint
(2001, 2)
>>> robot.validate(samples=20).passed
True

Everything here is a thin layer over the stage packages (``ctgen.spec``,
``ctgen.dynamics``, ``ctgen.codegen``, ``ctgen.build``, ``ctgen.simulate``, ``ctgen.verify``,
``ctgen.robustness``), which the command line (``ctgen.commands``) uses too. ``ctgen.identify``
and ``ctgen.bench`` have no wrapper here: use their verbs (``ctgen excite``, ``ctgen identify``,
``ctgen bench``) or their modules.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import casadi as ca

import ctgen.spec
from ctgen.build.cache import cached_generation
from ctgen.build.host import GeneratedLibrary, load_library
from ctgen.codegen.pipeline import GeneratedCode, GenerationOptions, generate, generation_spec, lower_functions
from ctgen.codegen.ports import GeneratedFunction
from ctgen.common.verification import Report
from ctgen.dynamics.lagrange import Dynamics
from ctgen.dynamics.symbolic import display_dynamics
from ctgen.robustness import egeland as robustness_stage
from ctgen.robustness import region as region_stage
from ctgen.robustness.distributed import TLS, Cluster
from ctgen.simulate import mujoco_plant
from ctgen.simulate.closed_loop import SimulationResult, simulate_spec
from ctgen.simulate.example import example_3_4_1
from ctgen.simulate.options import (
    Adaptation,
    ControllerModel,
    Disturbance,
    Initial,
    Law,
    Logging,
    Noise,
    Plant,
    Reference,
    Robust,
    SimulationOptions,
    Timing,
)
from ctgen.spec.payload import Payload
from ctgen.spec.types import ChainSelection, RobotSpec
from ctgen.spec.uncertain import parse_option
from ctgen.verify import audit as audit_stage
from ctgen.verify import derivatives as derivatives_stage
from ctgen.verify import validate as validate_stage
from ctgen.verify.audit import AuditReport

__all__ = ["Adaptation", "ControllerModel", "Disturbance", "GeneratedCode", "GeneratedLibrary", "GenerationOptions", "Initial", "Law", "Logging",
           "Noise", "Payload", "Plant", "Reference", "Report", "Robust", "Robot", "RobustnessResult", "SimulationOptions",
           "SimulationResult", "Timing", "builtin_robots", "load"]


def builtin_robots() -> list[str]:
    """Names of the built-in robot specs."""
    return ctgen.spec.builtin_robots()


def load(reference: str, name: str | None = None, base: str | None = None, tip: str | None = None,
         locks: dict | None = None, friction: bool = True, payload: Payload | tuple | list | None = None) -> Robot:
    """Load and validate a robot spec.

    Parameters
    ----------
    reference : str
        A built-in robot name (``"planar2"``), or a path to a ``.toml`` spec or a ``.urdf``.
    name : str, optional
        Overrides the robot name, the prefix of every generated C symbol.
    base, tip : str, optional
        URDF only: the first and last link of the chain.
    locks : dict of str to float, optional
        URDF only: joints held at a value (rad or m).
    friction : bool
        URDF only: read ``<dynamics damping friction>``.
    payload : Payload or sequence of 1, 4 or 10 floats, optional
        Merged into a body, replacing the spec's ``[payload]``: ``Payload(mass, com,
        inertia, link)``, or the numbers of ``--payload`` (mass, com, inertia; on the last body).

    Raises
    ------
    ctgen.common.errors.SpecError
        For any problem with the file, naming the file, the field and the problem.
    """
    selection = ChainSelection(base=base, tip=tip, locks=dict(locks or {}), friction=friction)
    if payload is not None and not isinstance(payload, Payload):
        payload = Payload.from_values(payload)
    return Robot(ctgen.spec.load(reference, name, selection, payload))


def casadi_functions(spec: RobotSpec, options: GenerationOptions = GenerationOptions()
                     ) -> tuple[list[GeneratedFunction], tuple[tuple[str, float], ...]]:
    """The functions ``ctgen generate`` emits for ``spec`` as CasADi SX Functions, and the
    entries of ``p`` (name, nominal value; empty when the numbers are compiled in).

    The Functions are the ones the C is generated from (:func:`ctgen.codegen.pipeline.lower_functions`
    on :func:`ctgen.codegen.pipeline.generation_spec`), each in its GeneratedFunction with
    its ports; one built in MX (``step_jacobian``, which calls an SX stage function four
    times) is expanded to SX, the same arithmetic in one graph. :meth:`Robot.casadi` and
    ``ctgen export --casadi`` return and write them.
    """
    lowered = lower_functions(generation_spec(spec, options), options)
    functions = [GeneratedFunction(f.quantity, f.function.expand() if f.function.is_a("MXFunction") else f.function,
                                   f.inputs, f.outputs, f.doc) for f in lowered.functions]
    return functions, tuple(zip(lowered.model.parameter_names, lowered.model.parameter_nominal))


@dataclass(frozen=True)
class RobustnessResult:
    """Egeland's analysis of one robot (see ``ctgen.robustness.egeland``).

    Attributes
    ----------
    data : dict
        Every number, as ``ctgen robustness --json`` writes it.
    """

    data: dict

    def text(self) -> str:
        """The summary ``ctgen robustness`` prints."""
        return robustness_stage.summary(self.data)


@dataclass(frozen=True)
class RegionResult:
    """The region analysis of one robot (see ``ctgen.robustness.region``).

    Attributes
    ----------
    data : dict
        Every number, as ``ctgen robustness --uncertain ... --json`` writes it.
    """

    data: dict

    def text(self) -> str:
        """The summary ``ctgen robustness`` prints."""
        return region_stage.summary(self.data)


@dataclass(frozen=True)
class Robot:
    """A loaded robot spec and what ctgen can do with it.

    Attributes
    ----------
    spec : RobotSpec
        The validated spec (name, joints, parameters, ...).
    """

    spec: RobotSpec

    @property
    def name(self) -> str:
        return self.spec.name

    @property
    def nq(self) -> int:
        """Number of joints."""
        return self.spec.nq

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.spec.joints)

    @property
    def parameters(self) -> dict:
        """The spec's named parameters and their nominal values."""
        return dict(self.spec.parameters)

    def dynamics(self) -> Dynamics:
        """M, C, V, G, F, N in sympy (simplified when small), as ``ctgen derive`` prints them."""
        return display_dynamics(self.spec)

    def generate(self, options: GenerationOptions = GenerationOptions()) -> GeneratedCode:
        """The generated C as text and data (nothing written; ``.write(folder)`` writes it).
        With ``options.symbolic_parameters`` a URDF arm's p is its inertial parameters theta
        (ctgen.dynamics.inertial_parameters)."""
        return generate(generation_spec(self.spec, options), options)

    def casadi(self, options: GenerationOptions = GenerationOptions()) -> dict[str, ca.Function]:
        """Every generated quantity as a CasADi SX Function, for use inside CasADi problems
        (``Opti``, ``nlpsol``, ``integrator``), derivatives by CasADi's AD.

        These are the Functions the C is generated from (``ctgen export --casadi`` writes
        them with ``Function.save``): ``f = robot.casadi()["fd"]`` is ``<robot>_fd``, its
        input and output names the ports of the header (``f.name_in()``: ``['q', 'dq',
        'tau']``), each a dense column vector or matrix.

        Parameters
        ----------
        options : GenerationOptions
            As for :meth:`generate`. With ``symbolic_parameters`` every Function takes the
            parameter vector ``p`` last, in :attr:`GeneratedCode.parameters`' order (a URDF
            arm's: its inertial parameters theta); otherwise the numbers are compiled in.

        Returns
        -------
        dict of str to casadi.Function
            By quantity, in header order. Among them, for n joints (SI units: rad or m,
            rad/s or m/s, N m or N, s):

            - ``"M"``: q (n) -> M (n x n), kg m^2; ``"N"``: q, dq (n, n) -> N (n), with
              M(q) qdd + N(q, dq) = tau; ``"G"``, ``"C"`` likewise;
            - ``"fd"``: q, dq, tau -> qdd (n), rad/s^2; ``"id"``: q, dq, qdd -> tau (n);
            - ``"step"``: q, dq, tau, h (n, n, n, 1) -> q_next, dq_next (n, n): one step of
              the C runtime's RK4 of fd with tau held over h (ctgen_rk4_step_mech);
              ``"step_jacobian"``: the same inputs -> d(q_next, dq_next)/d(q, dq) (2n x 2n)
              and /dtau (2n x n), expanded from MX to SX;
            - ``"fk"``: q -> pos (3, m), R (3 x 3); ``"J"``: q -> J (6 x n), and the other
              kinematics of the tip and of ``options.frames``;
            - the control laws (``"ct_pd"``, ``"ct_pid"``, ...), the linearisation and the
              regressors, as the header documents them (docs/c-api.md).

        Raises
        ------
        ctgen.common.errors.SpecError
            As :meth:`generate`.
        """
        functions, _ = casadi_functions(self.spec, options)
        return {f.quantity: f.function for f in functions}

    def compile(self, options: GenerationOptions = GenerationOptions()) -> GeneratedLibrary:
        """Generate and compile (both cached) and bind every generated function.

        Call a function by its quantity: ``lib.M(q)``, ``lib.fd(q, dq, tau)``,
        ``tau, dz = lib.ct_pid(...)``; inputs are array-likes of the port sizes, matrices
        come back as 2-D arrays. With ``options.symbolic_parameters`` each takes ``p`` last.
        """
        folder, code = cached_generation(generation_spec(self.spec, options), options)
        return load_library(Path(folder), self.spec.name, code.quantities)

    def simulate(self, options: SimulationOptions | None = None, plant: str = "runtime",
                 integrator: str = "rk4") -> SimulationResult:
        """The closed loop in the C runtime, or with ``plant="mujoco"`` MuJoCo's physics as
        the plant (``integrator``: rk4, euler, implicit, implicitfast; needs the mujoco
        extra); default options are Example 3.4-1's."""
        options = options if options is not None else SimulationOptions()
        if plant == "mujoco":
            return mujoco_plant.simulate(self.spec, options, integrator)
        if plant != "runtime":
            raise ValueError(f"plant must be 'runtime' or 'mujoco', got {plant!r}")
        return simulate_spec(self.spec, options)

    def validate(self, samples: int = 200, seed: int = 1) -> Report:
        """Every generated function against ctgen's independent references."""
        return validate_stage.validate(self.spec, samples=samples, seed=seed)

    def validate_against_pinocchio(self, samples: int = 1000, seed: int = 1, locks: dict | None = None) -> Report:
        """Every generated function against Pinocchio's algorithms (needs the ``pin`` wheel)."""
        return validate_stage.validate_against_pinocchio(self.spec, samples=samples, seed=seed, locks=locks)

    def derivatives(self, samples: int = 50, seed: int = 1) -> Report:
        """dN/dq, dN/d(dq), d(M u)/dq and lin_F by every route that runs for the arm (ctgen.verify.derivatives: sympy where it is small), compared pairwise."""
        return derivatives_stage.compare(self.spec, samples=samples, seed=seed)

    def audit(self) -> AuditReport:
        """Physical consistency of the model."""
        return audit_stage.run(self.spec)

    def robustness(self, settings: robustness_stage.Settings | None = None,
                   controller: Robot | None = None) -> RobustnessResult:
        """Egeland's (1986) analysis; ``settings`` from
        :func:`ctgen.robustness.egeland.make_settings` (default: the paper's)."""
        if settings is None:
            book = example_3_4_1()
            settings = robustness_stage.make_settings(self.nq, [book.kp], [book.kv])
        alpha, beta = robustness_stage.default_entries(settings)
        data = robustness_stage.analyse(self.spec, settings, alpha, beta,
                                        controller.spec if controller is not None else None)
        return RobustnessResult(data)

    def robustness_region(self, uncertain: tuple = (), kp: float = 100.0, kv: float = 20.0, samples: int = 1024,
                          seed: int = 1, scheduler: str | None = None, workers: int | None = None,
                          tls: TLS | None = None) -> RegionResult:
        """Physical uncertainty over the operating region (``ctgen robustness --uncertain``):
        ``uncertain`` as ``("payload.mass=0:20", ...)``; the region from the spec's limits;
        the sweeps on this process's threads, ``workers`` local Dask processes or the
        cluster at ``scheduler`` (``tls://...`` with the client's ``TLS`` files)."""
        gains = robustness_stage.make_settings(self.nq, [kp], [kv])
        done = region_stage.study(self.spec, [parse_option(t) for t in uncertain], gains.kp, gains.kv,
                                  samples=samples, seed=seed, cluster=Cluster(scheduler, workers, tls))
        return RegionResult(done.result)
