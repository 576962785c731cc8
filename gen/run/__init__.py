"""Run stage: generated code compiled and executed: the build cache (``cache``), compiling
and calling through ctypes (``build``), targets and toolchains (``targets``), closed-loop
simulation in the C runtime (``simulate``, ``plot``) and Example 3.4-1's defaults
(``example``)."""
