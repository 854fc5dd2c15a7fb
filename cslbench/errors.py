"""Errors of the bench's jobs that are neither bad input nor a run that could not go on."""


class PhysicsRefused(RuntimeError):
    """The inputs are valid, but the physics refuses them before any step: a load above the
    strength it would be held at, for example.  The command line exits with 3 on it."""
