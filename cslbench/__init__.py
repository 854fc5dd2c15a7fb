"""cslbench: a bench for meso-scale concrete strut laws (CSL with rate effects and creep).

Pick a law (``materials``, or any registered by name: ``cslbench.registry``), a specimen
(``cslbench.specimens``) and an integrator (``integrators``), build a protocol
(``cslbench.protocols``), and ``run`` them into a ``Result``.

The names below are imported when first used, so that the command line can refuse a bad
option before JAX is loaded; ``materials`` (imported by any of them) enables float64.
"""

import importlib

__version__ = "0.1.0"

_LAZY = {
    "run": "cslbench.driver",
    "Result": "cslbench.io.results",
    "AbstractSpecimen": "cslbench.specimens",
    "LatticeSpecimen": "cslbench.specimens",
    "SingleStrut": "cslbench.specimens",
    "protocols": None,
    "registry": None,
}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'cslbench' has no attribute {name!r}")
    module = _LAZY[name]
    value = (
        importlib.import_module(f"cslbench.{name}")
        if module is None
        else getattr(importlib.import_module(module), name)
    )
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
