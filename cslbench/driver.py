"""``run``: glue a specimen, a material, an integrator and a protocol into a ``Result``."""

from __future__ import annotations

import platform
import time
from dataclasses import fields
from importlib import metadata

import numpy as np
import pandas as pd

from materials.effective import effective_strain, effective_stress

from .results import Result

_PACKAGES = ("cslbench", "jax", "jaxlib", "equinox", "diffrax", "numpy", "scipy", "pandas")


def versions() -> dict:
    """Python and package versions, for metadata."""
    out = {"python": platform.python_version()}
    for pkg in _PACKAGES:
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = None
    return out


def _jsonable(value):
    """Plain-JSON view of law fields: modules as dicts of their fields, small arrays as lists."""
    if hasattr(value, "__dataclass_fields__"):
        return {f.name: _jsonable(getattr(value, f.name)) for f in fields(value)}
    if isinstance(value, (bool, int, float, str)) or value is None:
        return value
    if isinstance(value, (tuple, list)):
        return [_jsonable(v) for v in value]
    arr = np.asarray(value)
    return arr.item() if arr.ndim == 0 else (arr.tolist() if arr.size <= 1000 else f"array{arr.shape}")


def describe_material(material) -> dict:
    """Law name, class, and every field (parameters, chain, solver settings)."""
    return {"name": getattr(material, "name", type(material).__name__), "class": type(material).__name__,
            **_jsonable(material)}


def strut_frame(raw: dict, alpha) -> pd.DataFrame:
    """Tidy table of a strut run: time, components, shear resultants, effective values."""
    strain, stress = raw["strain"], raw["stress"]
    eps, *_, omega = (np.asarray(a) for a in effective_strain(strain, alpha))
    cols = {"time_s": raw["time_s"]}
    for k, c in enumerate("NML"):
        cols[f"strain_{c}"] = strain[:, k]
    for k, c in enumerate("NML"):
        cols[f"stress_{c}_MPa"] = stress[:, k]
    cols["strain_T"] = np.hypot(strain[:, 1], strain[:, 2])
    cols["stress_T_MPa"] = np.hypot(stress[:, 1], stress[:, 2])
    cols["effective_strain"] = eps
    cols["effective_stress_MPa"] = np.asarray(effective_stress(stress, alpha))
    cols["omega_rad"] = omega
    cols["newton_iterations"] = raw["newton_iterations"]
    cols["residual_MPa"] = raw["residual_MPa"]
    return pd.DataFrame(cols)


def run(specimen, material, integrator, protocol, *, progress=None) -> Result:
    """Run ``protocol`` on ``specimen`` with ``material`` advanced by ``integrator``.

    Returns a ``Result`` whose metadata records the law and its parameters, the
    specimen, the protocol, the integrator settings, package versions and wall time.
    Integration errors propagate with the rows computed so far in ``err.partial``.
    """
    start = time.perf_counter()
    raw = integrator.integrate(specimen, material, protocol, progress=progress)
    wall = time.perf_counter() - start
    alpha = getattr(getattr(material, "params", None), "alpha", 1.0)
    data = strut_frame(raw, alpha)
    meta = {
        "law": describe_material(material),
        "specimen": specimen.describe(),
        "protocol": protocol.describe(),
        "integrator": integrator.describe(),
        "versions": versions(),
        "wall_time_s": wall,
        "interrupted": bool(raw.get("interrupted", False)),
    }
    return Result(data, meta)
