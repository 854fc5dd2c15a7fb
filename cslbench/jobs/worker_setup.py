"""Set-up of the sweeps' local Dask worker processes (``jobs.sweep.Cluster``'s preload)."""


def dask_setup(worker) -> None:
    """Ignore SIGINT: a Ctrl-C reaches the whole process group, and the sweep's own process
    stops the runs and says what was kept, where each worker would print a traceback."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)
