"""Test specs: a test described once, checked once, written beside its results and run
again from the file (``LatticeTest``, ``LatticeCreepTest``, ``StrutTest``, ``CompareTest``, ``CreepTest``,
``load_spec``, ``spec_from_text``, ``spec_text``).  Imported when first used: the command
line reads ``spec.free`` and ``spec.options`` before JAX loads."""

from cslbench import lazy_attributes

_LAZY = {
    "CompareTest": "cslbench.spec.strut",
    "CreepTest": "cslbench.spec.creep",
    "LatticeCreepTest": "cslbench.spec.creep",
    "LatticeTest": "cslbench.spec.lattice",
    "StrutTest": "cslbench.spec.strut",
    "load_spec": "cslbench.spec.files",
    "spec_from_text": "cslbench.spec.files",
    "spec_text": "cslbench.spec.files",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_attributes("cslbench.spec", _LAZY, globals())
