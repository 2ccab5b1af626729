"""The names a gain search accepts (:mod:`quadtrack.tuning`), importable without NumPy so that
the command line can offer them at once."""

OBJECTIVES = ("settling", "settling+overshoot", "settling+effort")
CONSTRAINTS = ("zero-overshoot", "rotor-limits")
SAMPLERS = ("tpe", "cmaes")
