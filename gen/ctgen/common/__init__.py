"""Common: what every stage shares: error types, sympy geometry, atomic file output and
the verification toolkit (relative errors, central differences, checks and reports)."""
