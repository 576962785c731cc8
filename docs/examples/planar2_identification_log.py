"""Write docs/examples/planar2_log.csv, the logged data of docs/identification.md's worked
example: planar2 carrying 0.5 kg at its tip that the spec does not know (m2 = 1.5 kg
instead of 1.0) and viscous friction 0.2 N m s/rad on both joints, moved along an
excitation trajectory (ctgen excite planar2), torques with seeded noise of 0.02 N m.

    python docs/examples/planar2_identification_log.py
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import sympy as sp

from ctgen import spec
from ctgen.codegen import functions, pipeline
from ctgen.identify import excitation

STEP = 0.01  # s
NOISE = 0.02  # N m

nominal = spec.load("planar2")
joints = [replace(j, viscous=sp.Float(0.2)) for j in nominal.joints]
values = dict(nominal.parameters, m2=1.5)
plant = replace(nominal, joints=tuple(joints), parameters=tuple(values.items()), digest="plant")
inverse = functions.inverse_dynamics_function(pipeline.symbolic_model(plant)).function

trajectory = excitation.optimise(nominal, excitation.Settings(iterations=30))
t = np.arange(round(trajectory.period / STEP) + 1) * STEP
q, dq, ddq = trajectory.sample(t)
tau = np.array(inverse.map(t.size)(q.T, dq.T, ddq.T)).T
tau += np.random.default_rng(1).normal(scale=NOISE, size=tau.shape)
header = "t,q1,q2,dq1,dq2,tau1,tau2"
rows = [",".join(f"{v:.10g}" for v in row) for row in np.hstack([t[:, None], q, dq, tau])]
Path(__file__).with_name("planar2_log.csv").write_text(header + "\n" + "\n".join(rows) + "\n")
