"""``run``: one specimen, one material, one integrator, one protocol -> one ``Result``.

The same call drives a single strut (``SingleStrut`` + ``StrutControl`` + a strut protocol)
and a lattice (``LatticeSpecimen`` + a lattice integrator + a lattice protocol); every
command and study is a composition over it.
"""

from __future__ import annotations

import platform
import time
from dataclasses import fields
from importlib import metadata

import numpy as np
import pandas as pd

import materials
from integrators import AbstractIntegrator, IntegrationError
from integrators.base import check_inputs
from integrators.interfaces import AbstractProtocol, AbstractSpecimen
from integrators.rows import Rows
from materials.base import check_type

from .io.results import Result
from .specimens import LatticeSpecimen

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


def describe_material(material, name: str | None = None) -> dict:
    """Law name (the registered one when given, else the class's), class, and every field
    (parameters, chain, solver settings)."""
    return {"name": name or type(material).__name__, "class": type(material).__name__, **_jsonable(material)}


def equilibrium_summary(rows) -> dict:
    """The worst of a lattice run's rows on how far they are from equilibrium (``meta.json``
    "equilibrium"): the largest ``residual_ratio`` and ``imbalance_ratio`` (each over the
    largest load so far), the largest imbalance after the peak load, the snap-back events and
    the energy released at them (N·mm)."""
    res = np.asarray(rows["residual_ratio"], dtype=float)
    imb = np.asarray(rows["imbalance_ratio"], dtype=float)
    load = next((np.abs(np.asarray(rows[k], dtype=float)) for k in ("sigma_A_MPa", "load_N") if k in rows), None)
    peak = int(np.argmax(load)) if load is not None and len(load) else 0
    snaps = np.asarray(rows.get("snap_back", np.zeros(len(res))), dtype=float)
    released = np.asarray(rows.get("released_energy_Nmm", np.zeros(len(res))), dtype=float)
    return {
        "worst_residual_ratio": float(res.max()) if len(res) else 0.0,
        "worst_imbalance_ratio": float(imb.max()) if len(imb) else 0.0,
        "worst_imbalance_ratio_after_peak": float(imb[peak:].max()) if len(imb) else 0.0,
        "snap_backs": int(snaps.sum()),
        "snap_back_times_s": [float(t) for t in np.asarray(rows["time_s"])[snaps > 0]],
        "released_energy_Nmm": float(released[-1]) if len(released) else 0.0,
    }


def _result(specimen, material, integrator, protocol, rows: Rows, wall: float, law_name) -> Result:
    data = pd.DataFrame(specimen.table(rows, material))
    meta = {
        "law": describe_material(material, law_name),
        "specimen": specimen.describe(),
        "protocol": protocol.describe(),
        "integrator": integrator.describe(),
        "versions": versions(),
        "wall_time_s": wall,
        "interrupted": bool(rows.interrupted),
        "interrupted_reason": rows.interrupted or None,
    }
    for key in ("dt_s", "time_scale", "damping_per_s"):
        if key in rows.info:
            meta[key] = rows.info[key]
    if "residual_ratio" in rows:
        meta["equilibrium"] = equilibrium_summary(rows)
    snapshots = []
    if rows.snapshots:
        # per-strut fields at the snapshot times: the crack openings (docs/equations.md, Rate-independent CSL) and the
        # fields the integrator measured itself (a load stepper's dissipation per strut)
        k = np.asarray(material.elastic_stiffness(specimen.struts))
        length = np.asarray(specimen.struts.l)
        snapshots = [
            (
                float(s.time_s),
                {"crack_opening_mm": np.asarray(materials.crack_opening(s.strain, s.stress, k, length)), **s.fields},
            )
            for s in rows.snapshots
        ]
    lattice = specimen.data if isinstance(specimen, LatticeSpecimen) else None
    return Result(data, meta, snapshots=snapshots, lattice=lattice, tangents=rows.tangents)


def run(specimen, material, integrator, protocol, *, progress=None, law_name: str | None = None) -> Result:
    """Run ``protocol`` on ``specimen`` with ``material`` advanced by ``integrator``.

    Returns a ``Result``: the tidy table (``specimen.table``), metadata recording the law
    and its parameters, the specimen, the protocol, the integrator settings, package
    versions and wall time, and the per-strut fields at the snapshot times where the
    integrator records them.  ``TypeError`` names an argument of the wrong kind.  An
    integration error propagates with the rows computed so far in ``err.partial`` and, when
    there are at least two, as a ``Result`` in ``err.result``.
    """
    check_type("integrator", integrator, AbstractIntegrator)
    check_inputs(specimen, material, protocol, AbstractSpecimen, AbstractProtocol)
    built_with = protocol.describe().get("alpha")
    if built_with is not None and not np.isclose(float(built_with), float(material.alpha), rtol=1e-12, atol=0.0):
        # a direction protocol maps the effective strain to components with its alpha
        raise ValueError(
            f"the protocol was built with alpha = {float(built_with):g} but the law's alpha is "
            f"{float(material.alpha):g}: build it with alpha=law.alpha (its direction and rate "
            "would otherwise be wrong)"
        )
    start = time.perf_counter()
    try:
        raw = integrator.integrate(specimen, material, protocol, progress=progress)
    except IntegrationError as err:
        if err.partial is not None and len(err.partial) >= 2:
            try:
                err.result = _result(
                    specimen, material, integrator, protocol, err.partial, time.perf_counter() - start, law_name
                )
                err.result.meta["stopped"] = str(err)
            except (KeyError, ValueError, TypeError):  # rows too incomplete for a table
                pass
        raise
    return _result(specimen, material, integrator, protocol, raw, time.perf_counter() - start, law_name)
