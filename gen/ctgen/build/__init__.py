"""Build: the generated C and the C runtime compiled, for this machine (through the content-addressed cache) and for the targets."""
