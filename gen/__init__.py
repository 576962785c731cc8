"""ctgen: symbolic computed-torque code generation for robot arms.

Pipeline, one module per stage, data flowing one way:
spec -> model -> derive -> lower -> functions -> emit -> build -> simulate/validate/bench -> cli.
"""

__version__ = "0.1.0"
