"""ctgen: symbolic computed-torque code generation for robot arms.

Stages, one sub-package each, data flowing one way (import-linter checks it):
``spec`` -> ``dynamics`` -> ``codegen`` -> ``run`` -> ``analysis`` -> ``api`` -> ``commands``,
with ``common`` beneath them all. The Python API (:mod:`ctgen.api`) is re-exported here::

    import ctgen
    lib = ctgen.load("planar2").compile()
    lib.M([0.1, 0.2])
"""

from ctgen.api import (
    GeneratedCode,
    GeneratedLibrary,
    GenerationOptions,
    Payload,
    Report,
    Robot,
    RobustnessResult,
    SimulationOptions,
    SimulationResult,
    builtin_robots,
    load,
)
from ctgen.common.version import __version__

__all__ = ["GeneratedCode", "GeneratedLibrary", "GenerationOptions", "Payload", "Report", "Robot", "RobustnessResult",
           "SimulationOptions", "SimulationResult", "__version__", "builtin_robots", "load"]
