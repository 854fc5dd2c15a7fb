"""Errors raised when a run cannot go on; each carries what was computed before it."""


class IntegrationError(RuntimeError):
    """Base class. ``partial`` holds the rows up to the last good step (``rows.Rows``; the
    loop attaches them); ``result`` the ``cslbench.Result`` of those rows once
    ``cslbench.run`` has made one (None before, or when the rows are too few for a table)."""

    def __init__(self, message: str, partial=None):
        super().__init__(message)
        self.partial = partial
        self.result = None


class ConvergenceError(IntegrationError):
    """The stress-controlled components could not be solved for within tolerance."""


class NonFiniteStateError(IntegrationError, FloatingPointError):
    """A stress or state entry became NaN or infinite."""


class RunTooLong(ValueError):
    """A run would take more steps than its integrator's bound (``max_steps``), refused before
    it starts. ``steps`` the steps it would take, ``bound`` the bound, ``dt`` (s) the step; a
    caller that knows which of its own settings set the length re-raises it naming them."""

    def __init__(self, message: str, *, steps: int, bound: int, dt: float):
        super().__init__(message)
        self.steps = steps
        self.bound = bound
        self.dt = dt

    def renamed(self, message: str) -> "RunTooLong":
        """The same refusal in the words of the caller's own settings."""
        return RunTooLong(message, steps=self.steps, bound=self.bound, dt=self.dt)
