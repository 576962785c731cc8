"""Simulate: closed-loop runs in the C runtime, with the generated plant or MuJoCo's, and what they need (references, postures, controller models, plots)."""
