"""forcehet's warnings and exceptions."""


class ConvergenceWarning(UserWarning):
    """A minimisation or relaxation stopped before its convergence test was met."""
