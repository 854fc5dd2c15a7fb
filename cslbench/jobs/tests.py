"""Any test spec run by the job of its kind: what a study's worker and ``cslbench run`` call."""

from __future__ import annotations

from ..spec import CompareTest, CreepTest, LatticeCreepTest, LatticeTest, StrutTest


def run_test(test, *, out, keep_stopped: bool = False):
    """Run ``test`` (a spec of ``spec.files.KINDS``) into the folder ``out``, writing its
    ``results.csv``, ``meta.json`` and ``spec.toml``; returns what its job returns.
    ``keep_stopped``: a lattice test's ``run_lattice_test(keep_stopped=...)``."""
    if isinstance(test, LatticeTest):
        from .lattice import run_lattice_test

        return run_lattice_test(test, out=out, keep_stopped=keep_stopped)
    if keep_stopped:
        raise ValueError(f"keep_stopped applies to lattice tests only, not to {type(test).__name__}")
    if isinstance(test, LatticeCreepTest):
        from .lattice import run_lattice_creep_test

        return run_lattice_creep_test(test, out=out)
    if isinstance(test, CreepTest):
        from .strut_creep import run_creep_test

        result = run_creep_test(test)
        result.save(out)
        return result
    if isinstance(test, CompareTest):
        from .compare import run_compare_test

        return run_compare_test(test, out)
    if isinstance(test, StrutTest):
        from .strut import run_strut_test

        return run_strut_test(test, out)
    raise TypeError(f"test = {test!r} must be a test spec (cslbench.spec)")
