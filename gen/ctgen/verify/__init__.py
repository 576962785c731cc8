"""Verify: the generated C against independent references (validate, derivatives, audit; the numeric, Pinocchio and MuJoCo references)."""
