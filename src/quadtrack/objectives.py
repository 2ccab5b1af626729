"""The names a gain search accepts (:mod:`quadtrack.tuning`), importable without NumPy so that
the command line can offer them at once."""

OBJECTIVES = ("settling", "settling+overshoot", "settling+effort", "tracking")
STEP_OBJECTIVES = OBJECTIVES[:3]  # for step references; "tracking" is for a path
CONSTRAINTS = ("zero-overshoot", "rotor-limits")
SAMPLERS = ("tpe", "cmaes")
