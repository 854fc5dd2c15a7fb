"""Calibration by inverse analysis through the lattice: targets measured on lattice runs
(``targets``, ``quantities``), their derivatives with respect to the free parameters by
forward-mode JAX through the whole run, and a bounded least-squares fit in
log-parameters (``fit``) with its report (``report``), and the job that runs them and writes
what it found (``job``): ``cslbench calibrate``.  Imported when first used; the names a
calibration can free are checked in ``cslbench.spec.free`` (JAX-free), the values set and
differentiated in ``materials.free``."""

from cslbench import lazy_attributes

_LAZY = {
    "FREEABLE": "cslbench.spec.free",
    "check_free": "cslbench.spec.free",
    "freeable": "cslbench.spec.free",
    "law_tangents": "materials.free",
    "values": "materials.free",
    "with_values": "materials.free",
    "calibrate": "cslbench.calibration.job",
}

__all__ = sorted(_LAZY)


__getattr__ = lazy_attributes("cslbench.calibration", _LAZY, globals())
