"""ctgen: symbolic computed-torque code generation for robot arms.

Stages, one sub-package each, data flowing one way (import-linter checks it):
``spec`` -> ``dynamics`` -> ``codegen`` -> ``build`` -> ``simulate`` -> ``verify`` :
``identify`` : ``robustness`` : ``bench`` (one layer of siblings) -> ``api`` -> ``commands``,
with ``common`` beneath them all. The Python API (:mod:`ctgen.api`) is re-exported here::

    import ctgen
    lib = ctgen.load("planar2").compile()
    lib.M([0.1, 0.2])
"""


__all__ = ["Adaptation", "ControllerModel", "Disturbance", "GeneratedCode", "GeneratedLibrary", "GenerationOptions", "Initial", "Law", "Logging",
           "Noise", "Payload", "Plant", "Reference", "Report", "Robust", "Robot", "RobustnessResult", "SimulationOptions",
           "SimulationResult", "Timing", "__version__", "builtin_robots",
           "load"]


def __getattr__(name: str):
    """The API's names, imported from :mod:`ctgen.api` when first used (PEP 562), so that
    importing one stage (``ctgen simulate`` with a warm cache) does not import them all:
    the robustness stage alone (scipy.stats, ...) takes longer than a cached simulation."""
    if name == "__version__":  # not at import: importlib.metadata is a tenth of the command's start
        from ctgen.common.version import __version__

        return __version__
    if name in __all__:
        from ctgen import api

        return getattr(api, name)
    raise AttributeError(f"module 'ctgen' has no attribute {name!r}")


def __dir__():
    return sorted([*globals(), *__all__])
