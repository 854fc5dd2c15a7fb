"""The paper's studies, each one command: DIF vs strain rate (``dif``), the notched
specimen's rate effect and rate jumps (``notched``), and lattice creep under sustained
compression against B3 (``creep``), and the paper's sections rerun for two parameter sets side
by side (``paper``); their Dask sweep with its cache (``sweep``) and the code
reference curves (``references``).  The study functions are imported when first used."""

import importlib

_LAZY = {"creep_study": "creep", "dif_study": "dif", "notched_study": "notched", "paper_study": "paper"}

__all__ = sorted(_LAZY)


def __getattr__(name):
    if name not in _LAZY:
        raise AttributeError(f"module 'cslbench.studies' has no attribute {name!r}")
    return getattr(importlib.import_module(f"cslbench.studies.{_LAZY[name]}"), name)
