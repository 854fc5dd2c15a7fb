"""Whether a Dask scheduler answers at an address (``--scheduler``, ``Cluster(scheduler=...)``).

A module of its own, outside ``cslbench.jobs`` (whose import loads JAX), so that the option
checks refuse a bad address in well under a second; Dask itself is imported only where
something answers at the address.
"""

from __future__ import annotations

SCHEDULER_TIMEOUT_S = 10.0
"""Seconds a connection to a scheduler may take before the address is refused (s)."""


def check_scheduler(address: str | None, name: str = "--scheduler") -> None:
    """``ValueError`` naming ``name`` (the option, or ``Cluster``'s argument) unless a Dask
    scheduler answers at ``address`` within ``SCHEDULER_TIMEOUT_S`` (None: a local cluster,
    nothing to check)."""
    if address is None:
        return
    import socket
    from urllib.parse import urlparse

    url = urlparse(address if "://" in address else f"tcp://{address}")
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host = port = None
    if not host or not port:
        raise ValueError(f"{name} = {address!r} must be an address such as tcp://host:8786")
    try:
        with socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S):
            pass
    except OSError as err:
        raise ValueError(f"{name} = {address!r}: no Dask scheduler answers there ({err.strerror or err})") from None
    # something answers: a Dask scheduler only if it speaks Dask's protocol
    from dask.distributed import Client

    try:
        Client(address, timeout=SCHEDULER_TIMEOUT_S).close()
    except Exception as err:  # not Dask: its replies read as garbage (a timeout, a huge frame)
        raise ValueError(
            f"{name} = {address!r}: what answers there is not a Dask scheduler ({type(err).__name__})"
        ) from None
