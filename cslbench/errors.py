"""Errors of the bench's jobs that are neither bad input nor a run that could not go on."""


class PhysicsRefused(RuntimeError):
    """The inputs are valid, but the physics refuses them before any step: a load above the
    strength it would be held at, for example.  The command line exits with 3 on it."""


class WorkerFailure(RuntimeError):
    """A run on a Dask worker failed with an error of the code or of its environment (an
    ``AttributeError``, a lost worker), not of the run's inputs or physics: a calibration does
    not keep it as a failed evaluation, which a rerun would read back as the fit's, and stops.
    The command line exits with 3 on it."""
