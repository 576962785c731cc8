"""Codegen stage: the function catalog (``functions``: dynamics; ``laws``: control laws;
``linearise``: the linearised closed loop), their ports (``ports``), the C, header and
CMake text (``emit``) and ``pipeline``, which runs them for one spec and one
:class:`~ctgen.codegen.pipeline.GenerationOptions` and returns the result as data."""
