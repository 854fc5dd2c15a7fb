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


def lazy_attributes(package: str, table: dict, namespace: dict):
    """A module ``__getattr__`` for ``package`` that imports each name of ``table`` ({name:
    the module that holds it, or None: the subpackage ``package.name`` itself}) when first read,
    and keeps it in ``namespace`` (the package's globals)."""

    def __getattr__(name):
        if name not in table:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        module = table[name]
        value = (
            importlib.import_module(f"{package}.{name}")
            if module is None
            else getattr(importlib.import_module(module), name)
        )
        namespace[name] = value
        return value

    return __getattr__


__getattr__ = lazy_attributes("cslbench", _LAZY, globals())


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
