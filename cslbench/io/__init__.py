"""Writers and readers: run results (CSV + JSON), VTK files, single-strut failure reproducers,
and the output folder every writer goes through (``output``, free of heavy imports)."""

import importlib

_LAZY = {"Result": "results", "write_vtk": "vtk", "read_reproducer": "reproducer"}


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'cslbench.io' has no attribute {name!r}")
    return getattr(importlib.import_module(f"cslbench.io.{_LAZY[name]}"), name)
