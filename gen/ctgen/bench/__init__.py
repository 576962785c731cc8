"""Bench: nanoseconds per call of the generated functions, beside Pinocchio and its code generation."""
