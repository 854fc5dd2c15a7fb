"""Calibration by inverse analysis through the lattice: targets measured on lattice runs
(``targets``, ``quantities``), their derivatives with respect to the free parameters by
forward-mode JAX through the whole run (``free``), and a bounded least-squares fit in
log-parameters (``fit``) with its report (``report``): ``cslbench calibrate``.  Imported when
first used (``names`` is JAX-free)."""

import importlib

_LAZY = {
    "FREEABLE": "names",
    "check_free": "names",
    "freeable": "names",
    "law_tangents": "free",
    "values": "free",
    "with_values": "free",
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'cslbench.calibration' has no attribute {name!r}")
    return getattr(importlib.import_module(f"cslbench.calibration.{_LAZY[name]}"), name)
