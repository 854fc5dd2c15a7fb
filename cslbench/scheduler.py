"""Whether a Dask scheduler answers at an address (``--scheduler``, ``Cluster(scheduler=...)``).

A module of its own, outside ``cslbench.jobs`` (whose import loads JAX), so that the option
checks refuse a bad address in well under a second; Dask itself is imported only where
something answers at the address.
"""

from __future__ import annotations

SCHEDULER_TIMEOUT_S = 10.0
"""Seconds a connection to a scheduler, and its handshake, may take before the address is refused (s)."""
SCHEMES = ("tcp", "tls", "ws", "wss", "ucx")
"""Dask's protocols whose addresses are ``scheme://host:port`` (none given: tcp)."""
_FORM = "must be an address such as tcp://host:8786"


def _host_port(address: str, name: str) -> tuple[str, str, int]:
    """(scheme, host, port) of ``address``, or ``ValueError`` naming what is wrong with its form."""
    from urllib.parse import urlsplit

    if not address.strip():
        raise ValueError(f"{name} = {address!r} {_FORM}, or be left out for a local cluster")
    if address != address.strip():
        raise ValueError(f"{name} = {address!r} {_FORM} (without spaces)")
    scheme = address.partition("://")[0] if "://" in address else "tcp"
    if scheme not in SCHEMES:
        raise ValueError(f"{name} = {address!r} {_FORM}: its protocol must be one of {list(SCHEMES)}")
    url = urlsplit(address if "://" in address else f"tcp://{address}")
    try:
        host, port = url.hostname, url.port
    except ValueError:
        host = port = None
    if not host or not port:
        raise ValueError(f"{name} = {address!r} {_FORM}")
    if url.path or url.query or url.fragment or url.username is not None:
        raise ValueError(f"{name} = {address!r} {_FORM}: a host and a port, without a path, query or user")
    return scheme, host, port


def _dask_workers(address: str) -> tuple[int | None, str | None]:
    """(number of workers, None) of the Dask scheduler at ``address``, or (None, why not),
    within ``SCHEDULER_TIMEOUT_S`` whatever answers: Dask's client waits without end on a
    server that accepts and never replies, so it runs in a thread that is left behind then."""
    import threading

    out: dict = {}

    def ask():
        from dask.distributed import Client

        try:
            client = Client(address, timeout=SCHEDULER_TIMEOUT_S)
            try:
                out["workers"] = len(client.scheduler_info().get("workers", {}))
            finally:
                client.close()
        except Exception:  # not Dask: its replies read as garbage (a timeout, a huge frame, ...)
            out["error"] = "it does not speak Dask's protocol"

    thread = threading.Thread(target=ask, daemon=True, name="cslbench-scheduler-check")
    thread.start()
    thread.join(SCHEDULER_TIMEOUT_S + 1.0)
    if thread.is_alive():
        return None, f"no Dask handshake within {SCHEDULER_TIMEOUT_S:g} s"
    return out.get("workers"), out.get("error")


def check_scheduler(address: str | None, name: str = "--scheduler") -> None:
    """``ValueError`` naming ``name`` (the option, or ``Cluster``'s argument) unless a Dask
    scheduler with at least one worker answers at ``address`` within ``SCHEDULER_TIMEOUT_S``
    (None: a local cluster, nothing to check)."""
    if address is None:
        return
    if not address.startswith("inproc://"):  # a cluster in this process (processes=False): Dask's to check
        _answers(address, name)
    workers, why = _dask_workers(address)
    if why is not None:
        raise ValueError(f"{name} = {address!r}: what answers there is not a Dask scheduler ({why})")
    if not workers:  # the study's runs would wait for ever
        raise ValueError(
            f"{name} = {address!r}: the scheduler has no workers; start some first (dask worker {address})"
        )


def _answers(address: str, name: str) -> None:
    """``ValueError`` unless something accepts a connection at ``address`` (of the form
    ``scheme://host:port``) and, over tcp, greets it as a Dask scheduler does."""
    import socket

    scheme, host, port = _host_port(address, name)
    try:
        with socket.create_connection((host, port), timeout=SCHEDULER_TIMEOUT_S) as sock:
            if scheme == "tcp":  # a Dask scheduler greets each connection with its handshake
                try:
                    greeted = sock.recv(1) != b""
                except OSError:  # the timeout: a server that waits to be spoken to
                    greeted = False
                if not greeted:
                    raise ValueError(
                        f"{name} = {address!r}: what answers there is not a Dask scheduler (it sent no "
                        f"handshake within {SCHEDULER_TIMEOUT_S:g} s)"
                    )
    except OSError as err:
        raise ValueError(f"{name} = {address!r}: no Dask scheduler answers there ({err.strerror or err})") from None
