"""Analysis, validate: every generated C function against independent numeric references.

References: numeric recursive Newton-Euler (``ctgen.analysis.rnea``, a second formulation), the
identities of rigid-body dynamics (M symmetric positive definite, Mdot - 2C skew,
fd(id(q, dq, a)) = a) and central finite differences for the Jacobians. The generated C
is compiled and called through ctypes at seeded random states.
"""

from __future__ import annotations

import numpy as np

from ctgen.analysis.rnea import NewtonEuler
from ctgen.common.verification import (
    EXACT_TOLERANCE,
    FD_STEP,
    FD_TOLERANCE,
    SCALE_FLOOR,
    Check,
    Report,
    central_difference,
    derivative_error,
    random_states,
    relative_error,
    solve_error,
)
from ctgen.run import build, mujoco_plant
from ctgen.run.cache import cached_generation
from ctgen.spec.types import RobotSpec

QUANTITIES = ("M", "N", "G", "C", "fd", "id", "dN_dq", "dN_ddq", "ct_pd")


def validate(spec: RobotSpec, samples: int = 200, seed: int = 1, generated_dir=None) -> Report:
    """Run every check on the generated C of ``spec``; return the report.

    Parameters
    ----------
    spec : RobotSpec
    samples : int
        Random states per check.
    seed : int
    generated_dir : path, optional
        Where the generated C is; by default it is generated into the build cache.
    """
    if generated_dir is None:
        generated_dir, _ = cached_generation(spec)
    lib = build.load_library(generated_dir, spec.name, QUANTITIES)
    ne = NewtonEuler(spec)
    n = spec.nq
    rne = "recursive Newton-Euler (numpy)"
    checks = {
        "M": Check("M", "RNEA columns id(q,0,e_i) - id(q,0,0)", EXACT_TOLERANCE),
        "N": Check("N", f"{rne}, id(q,dq,0)", EXACT_TOLERANCE),
        "G": Check("G", f"{rne}, id(q,0,0)", EXACT_TOLERANCE),
        "C": Check("C", "C dq = V, RNEA without gravity and friction", EXACT_TOLERANCE),
        "id": Check("id", rne, EXACT_TOLERANCE),
        "fd": Check("fd", "residual of M_rnea qdd = tau - N_rnea", EXACT_TOLERANCE),
        "fd_id": Check("fd", "identity fd(q, dq, id(q, dq, a)) = a, residual", EXACT_TOLERANCE),
        "ct_pd": Check("ct_pd", "M_rnea u + N_rnea, u = ddqr + kv e' + kp e", EXACT_TOLERANCE),
        "dN_dq": Check("dN_dq", "central differences of RNEA N", FD_TOLERANCE),
        "dN_ddq": Check("dN_ddq", "central differences of RNEA N", FD_TOLERANCE),
        "sym": Check("M", "symmetry, |M - M^T| / |M|", EXACT_TOLERANCE),
        "pd": Check("M", "positive definite: 1 if min eig <= 0", 0.0),
        "skew": Check("C", "Mdot - 2C skew (Mdot by central diff.)", FD_TOLERANCE),
    }
    rng = np.random.default_rng(seed + 1)
    for q, dq, qdd, tau in random_states(n, samples, seed):
        M = lib["M"](q)[0]
        M_ref = ne.inertia_matrix(q)
        N_ref = ne.nonlinear_terms(q, dq)
        G_ref = ne.gravity_terms(q)
        checks["M"].record(relative_error(M, M_ref))
        checks["N"].record(relative_error(lib["N"](q, dq)[0], N_ref))
        checks["G"].record(relative_error(lib["G"](q)[0], G_ref))
        C = lib["C"](q, dq)[0]
        V_ref = ne.inverse_dynamics(q, dq, np.zeros(n), gravity=False, friction=False)
        # V sums terms of size |dM/dq| |dq|^2 ~ |M| |dq|^2 that cancel near singular poses
        checks["C"].record(relative_error(C @ dq, V_ref, np.abs(M).max() * np.abs(dq).max() ** 2))
        checks["id"].record(relative_error(lib["id"](q, dq, qdd)[0], ne.inverse_dynamics(q, dq, qdd)))
        checks["fd"].record(solve_error(M_ref, lib["fd"](q, dq, tau)[0], tau - N_ref))
        round_trip = lib["fd"](q, dq, lib["id"](q, dq, qdd)[0])[0]
        checks["fd_id"].record(solve_error(M_ref, round_trip, M_ref @ qdd))
        qr, dqr, ddqr = rng.uniform(-1, 1, (3, n))
        kp, kv = rng.uniform(10, 200, n), rng.uniform(5, 40, n)
        u = ddqr + kv * (dqr - dq) + kp * (qr - q)
        checks["ct_pd"].record(relative_error(lib["ct_pd"](q, dq, qr, dqr, ddqr, kp, kv)[0], M_ref @ u + N_ref))
        checks["dN_dq"].record(derivative_error(
            lib["dN_dq"](q, dq)[0], central_difference(lambda x: ne.nonlinear_terms(x, dq), q), N_ref))
        checks["dN_ddq"].record(derivative_error(
            lib["dN_ddq"](q, dq)[0], central_difference(lambda x: ne.nonlinear_terms(q, x), dq), N_ref))
        checks["sym"].record(relative_error(M, M.T))
        checks["pd"].record(0.0 if np.linalg.eigvalsh(M).min() > 0 else 1.0)
        M_dot = (lib["M"](q + FD_STEP * dq)[0] - lib["M"](q - FD_STEP * dq)[0]) / (2 * FD_STEP)
        S = M_dot - 2 * C
        # relative to the size of Mdot: S + S^T must vanish for skew-symmetric S
        checks["skew"].record(float(np.abs(S + S.T).max() / max(np.abs(M_dot).max(), SCALE_FLOOR)))
    return Report(spec.name, samples, list(checks.values()))


#: Pinocchio and ctgen are independent double-precision implementations of different
#: algorithms (ABA against an LDL^T solve, for instance), and ctgen snaps URDF angles within
#: 30 ulps of k pi/2: 1e-9 relative is the agreement the issue asks for.
PINOCCHIO_TOLERANCE = 1e-9


def validate_against_pinocchio(spec: RobotSpec, samples: int = 1000, seed: int = 1,
                               locks: dict | None = None) -> Report:
    """Every generated function against Pinocchio's algorithms on the same arm.

    The code is generated without friction, which Pinocchio does not model.
    """
    from ctgen.analysis import pinocchio_reference  # needs the pin wheel

    reference = pinocchio_reference.reference_for(spec, locks)
    frictionless = pinocchio_reference.without_friction(spec)
    folder, _ = cached_generation(frictionless)
    lib = build.load_library(folder, spec.name, QUANTITIES)
    pinocchio = "Pinocchio"
    checks = {
        "M": Check("M", f"{pinocchio} crba", PINOCCHIO_TOLERANCE),
        "N": Check("N", f"{pinocchio} nonLinearEffects", PINOCCHIO_TOLERANCE),
        "G": Check("G", f"{pinocchio} computeGeneralizedGravity", PINOCCHIO_TOLERANCE),
        "id": Check("id", f"{pinocchio} rnea", PINOCCHIO_TOLERANCE),
        "fd": Check("fd", f"{pinocchio} aba", PINOCCHIO_TOLERANCE),
        "ct_pd": Check("ct_pd", f"{pinocchio} rnea(q, dq, ddqr + kv e' + kp e)", PINOCCHIO_TOLERANCE),
        "dN_dq": Check("dN_dq", f"{pinocchio} computeRNEADerivatives dtau_dq", PINOCCHIO_TOLERANCE),
        "dN_ddq": Check("dN_ddq", f"{pinocchio} computeRNEADerivatives dtau_dv", PINOCCHIO_TOLERANCE),
    }
    n = spec.nq
    rng = np.random.default_rng(seed + 1)
    for q, dq, qdd, tau in random_states(n, samples, seed):
        M_ref = reference.M(q)
        checks["M"].record(relative_error(lib["M"](q)[0], M_ref))
        checks["N"].record(relative_error(lib["N"](q, dq)[0], reference.N(q, dq)))
        checks["G"].record(relative_error(lib["G"](q)[0], reference.G(q)))
        checks["id"].record(relative_error(lib["id"](q, dq, qdd)[0], reference.id(q, dq, qdd)))
        checks["fd"].record(relative_error(lib["fd"](q, dq, tau)[0], reference.fd(q, dq, tau)))
        qr, dqr, ddqr = rng.uniform(-1, 1, (3, n))
        kp, kv = rng.uniform(10, 200, n), rng.uniform(5, 40, n)
        u = ddqr + kv * (dqr - dq) + kp * (qr - q)
        checks["ct_pd"].record(relative_error(lib["ct_pd"](q, dq, qr, dqr, ddqr, kp, kv)[0], reference.id(q, dq, u)))
        dN_dq, dN_ddq = reference.dN(q, dq)
        checks["dN_dq"].record(relative_error(lib["dN_dq"](q, dq)[0], dN_dq))
        checks["dN_ddq"].record(relative_error(lib["dN_ddq"](q, dq)[0], dN_ddq))
    return Report(spec.name, samples, list(checks.values()))


#: MuJoCo's CRBA and RNE and the generated C are exact formulations in double precision
#: (the MIN_MASS/MIN_INERTIA floors of ctgen.codegen.mjcf add 1e-14 at most): rounding.
MUJOCO_TOLERANCE = EXACT_TOLERANCE
#: Forward dynamics is a linear solve on both sides, whose forward error grows with cond(M)
#: (1e4 on wrists with small inertias): the Pinocchio tolerance.
MUJOCO_SOLVE_TOLERANCE = PINOCCHIO_TOLERANCE


def validate_against_mujoco(spec: RobotSpec, samples: int = 200, seed: int = 1) -> Report:
    """M, N, G, id and fd of the generated C against MuJoCo's on the same arm: the
    exported MJCF of a chain spec, a URDF through MuJoCo's own parser
    (ctgen.run.mujoco_plant). Friction off on both sides (MuJoCo's frictionloss is a
    constraint, not ctgen's Fc sign(dq)); armature on both."""
    from ctgen.analysis import pinocchio_reference

    arm = mujoco_plant.mujoco_arm(spec, 1e-3).without_friction()
    with_friction = any(j.viscous != 0 or j.coulomb != 0 for j in spec.joints)
    # an arm without friction keeps its own cache entry (the Panda's C is generated once)
    folder, _ = cached_generation(pinocchio_reference.without_friction(spec) if with_friction else spec)
    lib = build.load_library(folder, spec.name, ("M", "N", "G", "fd", "id"))
    checks = {
        "M": Check("M", "MuJoCo mj_fullM", MUJOCO_TOLERANCE),
        "N": Check("N", "MuJoCo qfrc_bias", MUJOCO_TOLERANCE),
        "G": Check("G", "MuJoCo qfrc_bias at dq = 0", MUJOCO_TOLERANCE),
        "id": Check("id", "MuJoCo mj_inverse", MUJOCO_TOLERANCE),
        "fd": Check("fd", "MuJoCo mj_forward qacc", MUJOCO_SOLVE_TOLERANCE),
    }
    zero = np.zeros(spec.nq)
    for q, dq, qdd, tau in random_states(spec.nq, samples, seed):
        M, bias = arm.terms(q, dq)
        checks["M"].record(relative_error(lib.M(q), M))
        checks["N"].record(relative_error(lib.N(q, dq), bias))
        checks["G"].record(relative_error(lib.G(q), arm.terms(q, zero)[1]))
        checks["id"].record(relative_error(lib.id(q, dq, qdd), arm.inverse(q, dq, qdd)))
        checks["fd"].record(relative_error(lib.fd(q, dq, tau), arm.forward(q, dq, tau)))
    return Report(spec.name, samples, list(checks.values()))
