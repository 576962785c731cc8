"""Robustness, Monte Carlo: the nonlinear check of a region analysis (``ctgen robustness --monte-carlo K``).

K closed-loop simulations in the C runtime (``ctgen_sim --plant-p --ctrl-p``): the plant's
parameters drawn uniformly from the uncertainty box (the first two runs at the vertices
farthest from the nominal, where the linear analysis is most likely to fail), the
controller's nominal, the reference a sine per joint through the region (offset drawn in
the joint box, amplitude a_i = min(v_i / w, a_max_i / w^2, room to the box's edge), so
that dqr and ddqr stay in their boxes). For each run:

- the nonlinear verdict: ``diverged`` (ctgen_sim stopped on a non-finite state), or
  ``growing`` when the worst |e| of the last third of the run exceeds GROWTH times that of
  the middle third, else ``bounded``;
- the linear verdict along the same reference: the largest exact margin (max Re eig F)
  at REFERENCE_POINTS points of the reference, at the run's parameters (frozen-time
  eigenvalues: stable for a slowly varying reference, not a proof for a fast one);
- agreement: a linear ``unstable`` with a nonlinear ``diverged`` or ``growing``, or a linear
  ``stable`` with ``bounded``.
"""

from __future__ import annotations

import math

import numpy as np

from ctgen.build.cache import cached_generation
from ctgen.codegen.pipeline import GenerationOptions
from ctgen.common.errors import SimulationError
from ctgen.robustness import region as region_stage
from ctgen.robustness import sweep
from ctgen.simulate import closed_loop
from ctgen.simulate.options import Law, Logging, Reference, SimulationOptions, Timing
from ctgen.spec.uncertain import UncertainModel

#: Last-third error above this many times the middle third's: the error grows.
GROWTH = 3.0
#: Points of the reference at which the linear verdict is taken.
REFERENCE_POINTS = 200
#: The reference's angular frequency is at most this (rad/s), and one period is simulated.
MAX_FREQUENCY = 2.0
#: RK4 step (s): 1 ms resolves the closed loop's 10 rad/s poles of the default gains.
STEP = 1e-3


def reference(box: region_stage.Region, rng: np.random.Generator) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(omega, offset, amplitude, phase) of a sine reference inside the region."""
    moving = (box.velocity > 0) & (box.acceleration > 0)
    # a omega <= v and a omega^2 <= a_max for a = v / omega: omega <= a_max / v
    omega = float(min(MAX_FREQUENCY, *(box.acceleration[moving] / box.velocity[moving]))) if moving.any() \
        else MAX_FREQUENCY
    half = (box.q_high - box.q_low) / 2
    amplitude = np.minimum.reduce([box.velocity / omega, box.acceleration / omega**2, half / 2])
    centre = box.q_low + amplitude + rng.uniform(0, 1, box.n) * np.maximum(2 * half - 2 * amplitude, 0)
    return omega, centre, amplitude, rng.uniform(0, 2 * math.pi, box.n)


def draws(model: UncertainModel, count: int, rng: np.random.Generator) -> np.ndarray:
    """``count`` parameter sets theta: the two vertices farthest from the nominal, then uniform."""
    low = np.array([u.low for u in model.uncertain])
    high = np.array([u.high for u in model.uncertain])
    nominal = model.nominal
    far = np.where(high - nominal >= nominal - low, high, low)
    near = np.where(high - nominal >= nominal - low, low, high)
    first = [far, near][:count]
    rest = low + rng.uniform(0, 1, (max(count - len(first), 0), len(low))) * (high - low)
    return np.vstack([*first, rest]) if len(rest) else np.array(first)


def run(model: UncertainModel, loop: region_stage.Loop, box: region_stage.Region, result: dict, count: int,
        seed: int) -> dict:
    """K simulations and their agreement with the linear verdict (module docstring); JSON-ready,
    with ``summary`` lines for the text output."""
    rng = np.random.default_rng(seed)
    spec = model.spec
    folder, _ = cached_generation(spec, GenerationOptions(symbolic_parameters=True))
    evaluator = sweep.load(sweep.analysis_library(spec))
    runs = []
    for theta in draws(model, count, rng):
        omega, centre, amplitude, phase = reference(box, rng)
        period = 2 * math.pi / omega
        options = SimulationOptions(
            law=Law(kp=loop.kp.tolist(), kv=loop.kv.tolist()),
            reference=Reference(kind="sine", amplitude=amplitude.tolist(), period=period, phase=phase.tolist(),
                                offset=centre.tolist()),
            timing=Timing(duration=period, step=STEP, mode="continuous"), logging=Logging(every=10))
        p = model.plant_parameters(theta)
        extra = closed_loop.RunCode(spec, folder, tuple(float(v) for v in p),
                                 tuple(float(v) for v in model.nominal_p)).arguments()
        t = np.linspace(0, period, REFERENCE_POINTS)
        angle = omega * t[:, None] + phase
        x = np.hstack([centre + amplitude * np.sin(angle), amplitude * omega * np.cos(angle),
                       -amplitude * omega**2 * np.sin(angle)])
        linear = float(region_stage.margins(evaluator, loop, x, np.tile(p, (len(x), 1)))[:, 0].max())
        try:
            sim = closed_loop.run(folder, spec.name, spec.nq, options, extra)
            e = np.abs(sim.block("e"))
            third = len(e) // 3
            worst = float(e.max())
            middle, last = float(e[third:2 * third].max()), float(e[2 * third:].max())
            verdict = "growing" if last > GROWTH * max(middle, 1e-12) else "bounded"
        except SimulationError:
            worst, verdict = math.inf, "diverged"
        linear_verdict = "stable" if linear < -region_stage.EXACT_MARGIN else "unstable"
        runs.append({"parameters": {u.name: float(v) for u, v in zip(model.uncertain, theta)},
                     "worst_error": None if math.isinf(worst) else worst, "nonlinear": verdict,
                     "linear": linear_verdict, "linear_margin": linear,
                     "agree": (linear_verdict == "stable") == (verdict == "bounded")})
    finite = [r["worst_error"] for r in runs if r["worst_error"] is not None]
    agree = sum(r["agree"] for r in runs)
    head = (f"monte carlo: {count} closed-loop simulations in the C runtime (plant from the box, controller "
            f"nominal, sine references through the region): worst |e| {max(finite):.3e} rad" if finite
            else "monte carlo: every run diverged")
    counts = {v: sum(r["nonlinear"] == v for r in runs) for v in ("diverged", "growing", "bounded")}
    unstable = sum(r["linear"] == "unstable" for r in runs)
    lines = [head, (f"  nonlinear: diverged {counts['diverged']}, growing {counts['growing']}, bounded "
                    f"{counts['bounded']}; linear verdict along each reference: unstable {unstable}; "
                    f"agreement {agree} of {count}")]
    for r in runs:
        if not r["agree"]:
            lines.append(f"  disagrees: {r['parameters']}: linear {r['linear']} (margin {r['linear_margin']:.3g}), "
                         f"nonlinear {r['nonlinear']}")
    lines.append("  reading: " + reading(runs))
    return {"runs": runs, "agreement": agree, "count": count, "summary": lines, "reading": reading(runs)}


def reading(runs: list[dict]) -> str:
    """What the runs say about the linear test, in words: where it and the simulations
    disagree, which way (the frozen-time test is neither necessary nor sufficient)."""
    count = len(runs)
    conservative = sum(r["linear"] == "unstable" and r["nonlinear"] == "bounded" for r in runs)
    optimistic = sum(r["linear"] == "stable" and r["nonlinear"] != "bounded" for r in runs)
    if not conservative and not optimistic:
        return f"the linearised test and the simulations agree in all {count} runs"
    parts = []
    if conservative:
        parts.append(f"linearly unstable but bounded in {conservative} of {count} runs: the linearised test is "
                     "conservative there (a frozen-time eigenvalue to the right of the axis for a moment need not "
                     "make the moving loop grow)")
    if optimistic:
        parts.append(f"linearly stable but not bounded in {optimistic} of {count} runs: the nonlinear loop leaves "
                     "the neighbourhood where the linearisation holds; trust the simulations there")
    return "; ".join(parts)
